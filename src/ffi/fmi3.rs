//! The C ABI of FMI 3.0, co-simulation and model exchange, over the one FMI layer.
//!
//! Every export turns raw pointers into checked slices and forwards to the safe [`Component`]
//! behind the instance (found through the registry of `ffi`, panics caught there). The models
//! have Float64, Int32, Enumeration (Int64) and Boolean variables; the getters and setters
//! of the other types check the state and refuse any value reference.

use super::{self as ffi, c_str, null_arg, slice, slice_mut};
use crate::layer::calls::{Call, Interface, Standard};
use crate::layer::component::{Component, Status};
use std::ffi::{c_char, c_void, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

pub type Fmi3Instance = *mut c_void;
pub type Fmi3Status = i32;
/// C99 `bool`, taken as a byte: a master passing another value than 0 or 1 is refused, not
/// undefined behaviour.
pub type Fmi3Boolean = u8;
pub type Fmi3FmuState = *mut c_void;
pub type Fmi3ValueReference = u32;
/// The header's enums fmi3DependencyKind and fmi3IntervalQualifier, as C passes an enum: its
/// `int`-sized integer (every constant fits in `i32` with the same bits).
pub type Fmi3DependencyKind = i32;
pub type Fmi3IntervalQualifier = i32;
type LogMessage =
    Option<unsafe extern "C" fn(*mut c_void, Fmi3Status, *const c_char, *const c_char)>;
/// fmi3IntermediateUpdateCallback: the environment, the time, four Booleans
/// (intermediateVariableSetRequested, intermediateVariableGetAllowed,
/// intermediateStepFinished, canReturnEarly) and the two results.
type IntermediateUpdate = Option<
    unsafe extern "C" fn(
        *mut c_void,
        f64,
        Fmi3Boolean,
        Fmi3Boolean,
        Fmi3Boolean,
        Fmi3Boolean,
        *mut Fmi3Boolean,
        *mut f64,
    ),
>;
/// fmi3ClockUpdateCallback.
type ClockUpdate = Option<unsafe extern "C" fn(*mut c_void)>;
/// fmi3LockPreemptionCallback and fmi3UnlockPreemptionCallback, which take no arguments.
type PreemptionLock = Option<unsafe extern "C" fn()>;

/// The master's logger and environment pointer, as one value the instance may own.
struct MasterLogger {
    logger: LogMessage,
    environment: *mut c_void,
}

// SAFETY: as for FMI 2.0's (`super::fmi2`): the environment pointer is only handed back to
// the master's own logger.
unsafe impl Send for MasterLogger {}
unsafe impl Sync for MasterLogger {}

impl MasterLogger {
    fn log(&self, status: Status, category: &str, message: &str) {
        let Some(logger) = self.logger else { return };
        let clean = |s: &str| CString::new(s.replace('\0', " ")).unwrap_or_default();
        let (category, message) = (clean(category), clean(message));
        // SAFETY: the master's logger, called with two C strings that live through the call.
        unsafe {
            logger(
                self.environment,
                status as Fmi3Status,
                category.as_ptr(),
                message.as_ptr(),
            )
        };
    }
}

/// Runs `f` on the FMI 3.0 component behind `c` (see [`ffi::with`]).
fn with(c: Fmi3Instance, call: Call, f: impl FnOnce(&mut dyn Component) -> Status) -> Fmi3Status {
    ffi::with(c, Standard::Fmi3, call, f) as Fmi3Status
}

/// FMI 3.0 passes the number of values beside the number of value references; for the
/// scalar variables of these models they are the same.
fn scalar_counts(
    s: &mut dyn Component,
    call: Call,
    nvr: usize,
    n_values: usize,
) -> Result<(), Status> {
    if nvr == n_values {
        Ok(())
    } else {
        Err(s.refuse(
            call,
            &format!("{nvr} value references but nValues = {n_values}: every variable is a scalar"),
        ))
    }
}

/// The arrays of a getter: as many values as value references, neither NULL.
///
/// # Safety
/// `vr` and `values` as the FMI 3.0 standard defines them.
unsafe fn values_out<'a, T>(
    s: &mut dyn Component,
    call: Call,
    (vr, nvr): (*const Fmi3ValueReference, usize),
    (values, n_values): (*mut T, usize),
) -> Result<(&'a [Fmi3ValueReference], &'a mut [T]), Status> {
    scalar_counts(s, call, nvr, n_values)?;
    match unsafe { (slice(vr, nvr), slice_mut(values, nvr)) } {
        (Some(vr), Some(values)) => Ok((vr, values)),
        _ => Err(null_arg(s, call, "valueReferences or values")),
    }
}

/// The arrays of a setter, checked as [`values_out`] checks a getter's.
///
/// # Safety
/// `vr` and `values` as the FMI 3.0 standard defines them.
unsafe fn values_in<'a, T>(
    s: &mut dyn Component,
    call: Call,
    (vr, nvr): (*const Fmi3ValueReference, usize),
    (values, n_values): (*const T, usize),
) -> Result<(&'a [Fmi3ValueReference], &'a [T]), Status> {
    scalar_counts(s, call, nvr, n_values)?;
    match unsafe { (slice(vr, nvr), slice(values, nvr)) } {
        (Some(vr), Some(values)) => Ok((vr, values)),
        _ => Err(null_arg(s, call, "valueReferences or values")),
    }
}

#[no_mangle]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

/// What fmi3InstantiateCoSimulation adds to the arguments both interfaces take.
struct CoSimulationOptions {
    event_mode_used: bool,
    early_return_allowed: bool,
}

unsafe fn instantiate(
    instance_name: *const c_char,
    token: *const c_char,
    logging_on: Fmi3Boolean,
    environment: *mut c_void,
    log_message: LogMessage,
    interface: Interface,
    cs: Option<CoSimulationOptions>,
) -> Fmi3Instance {
    let function = match interface {
        Interface::CoSimulation => "fmi3InstantiateCoSimulation",
        Interface::ModelExchange => "fmi3InstantiateModelExchange",
    };
    let made = catch_unwind(AssertUnwindSafe(|| {
        let logger = MasterLogger {
            logger: log_message,
            environment,
        };
        let refuse = |message: String| {
            logger.log(
                Status::Error,
                "logStatusError",
                &format!("{function}: {message}"),
            );
            std::ptr::null_mut()
        };
        // §2.3.1: a non-empty string with at least one character that is not white space.
        match unsafe { c_str(instance_name) } {
            None => return refuse("instanceName is NULL or not UTF-8".into()),
            Some(name) if name.trim().is_empty() => {
                return refuse(format!("instanceName {name:?} is empty or white space"))
            }
            Some(_) => {}
        }
        if cs.as_ref().is_some_and(|o| o.event_mode_used) {
            return refuse(
                "eventModeUsed is true, but these FMUs have no event mode in co-simulation (hasEventMode = false)"
                    .into(),
            );
        }
        let Some(token) = (unsafe { c_str(token) }) else {
            return refuse("instantiationToken is NULL".into());
        };
        let logger = std::sync::Arc::new(logger);
        let shared = logger.clone();
        let refusal_log: ffi::RefusalLog =
            Box::new(move |status, category, message| shared.log(status, category, message));
        let sink = Box::new(move |status: Status, category: &str, message: &str| {
            logger.log(status, category, message)
        });
        match crate::fmu::instantiate(token, sink, logging_on != 0, interface, Standard::Fmi3) {
            Ok(mut component) => {
                component.allow_early_return(cs.is_some_and(|o| o.early_return_allowed));
                ffi::register(component, refusal_log)
            }
            Err(mut sink) => {
                let known = crate::fmu::guids().join(", ");
                sink(
                    Status::Error,
                    "logStatusError",
                    &format!(
                        "{function}: instantiationToken {token} matches no model of this library ({known})"
                    ),
                );
                std::ptr::null_mut()
            }
        }
    }));
    made.unwrap_or(std::ptr::null_mut())
}

/// # Safety
/// Arguments as the FMI 3.0 standard defines them.
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    instance_name: *const c_char,
    instantiation_token: *const c_char,
    _resource_path: *const c_char,
    _visible: Fmi3Boolean,
    logging_on: Fmi3Boolean,
    instance_environment: *mut c_void,
    log_message: LogMessage,
) -> Fmi3Instance {
    unsafe {
        instantiate(
            instance_name,
            instantiation_token,
            logging_on,
            instance_environment,
            log_message,
            Interface::ModelExchange,
            None,
        )
    }
}

/// # Safety
/// Arguments as the FMI 3.0 standard defines them. These FMUs have no event mode in
/// co-simulation (eventModeUsed must be false) and no intermediate updates; they return
/// early from fmi3DoStep only where it ends the simulation (lift-off), if allowed.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    instance_name: *const c_char,
    instantiation_token: *const c_char,
    _resource_path: *const c_char,
    _visible: Fmi3Boolean,
    logging_on: Fmi3Boolean,
    event_mode_used: Fmi3Boolean,
    early_return_allowed: Fmi3Boolean,
    _required_intermediate_variables: *const Fmi3ValueReference,
    _n_required_intermediate_variables: usize,
    instance_environment: *mut c_void,
    log_message: LogMessage,
    _intermediate_update: IntermediateUpdate,
) -> Fmi3Instance {
    unsafe {
        instantiate(
            instance_name,
            instantiation_token,
            logging_on,
            instance_environment,
            log_message,
            Interface::CoSimulation,
            Some(CoSimulationOptions {
                event_mode_used: event_mode_used != 0,
                early_return_allowed: early_return_allowed != 0,
            }),
        )
    }
}

/// # Safety
/// Arguments as the FMI 3.0 standard defines them. These FMUs are not for scheduled
/// execution: NULL, with a message.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    _instance_name: *const c_char,
    _instantiation_token: *const c_char,
    _resource_path: *const c_char,
    _visible: Fmi3Boolean,
    _logging_on: Fmi3Boolean,
    instance_environment: *mut c_void,
    log_message: LogMessage,
    _clock_update: ClockUpdate,
    _lock_preemption: PreemptionLock,
    _unlock_preemption: PreemptionLock,
) -> Fmi3Instance {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        MasterLogger {
            logger: log_message,
            environment: instance_environment,
        }
        .log(
            Status::Error,
            "logStatusError",
            "fmi3InstantiateScheduledExecution: these FMUs support co-simulation and model exchange only",
        )
    }));
    std::ptr::null_mut()
}

/// # Safety
/// `c` from an fmi3Instantiate function, or NULL.
#[no_mangle]
pub unsafe extern "C" fn fmi3FreeInstance(c: Fmi3Instance) {
    let _ = catch_unwind(AssertUnwindSafe(|| ffi::unregister(c)));
}

/// # Safety
/// Arguments as the FMI 3.0 standard defines them.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    c: Fmi3Instance,
    logging_on: Fmi3Boolean,
    n: usize,
    categories: *const *const c_char,
) -> Fmi3Status {
    const C: Call = Call::SetDebugLogging;
    with(c, C, |s| {
        let Some(ptrs) = (unsafe { slice(categories, n) }) else {
            return null_arg(s, C, "categories");
        };
        let names: Option<Vec<&str>> = ptrs.iter().map(|&p| unsafe { c_str(p) }).collect();
        match names {
            Some(names) => s.set_debug_logging(logging_on != 0, &names),
            None => null_arg(s, C, "a category name"),
        }
    })
}

/// # Safety
/// `c` from an fmi3Instantiate function.
#[no_mangle]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    c: Fmi3Instance,
    tolerance_defined: Fmi3Boolean,
    tolerance: f64,
    start_time: f64,
    stop_time_defined: Fmi3Boolean,
    stop_time: f64,
) -> Fmi3Status {
    let tol = (tolerance_defined != 0).then_some(tolerance);
    let stop = (stop_time_defined != 0).then_some(stop_time);
    with(c, Call::EnterInitializationMode, |s| {
        match s.setup_experiment(tol, start_time, stop) {
            Status::Ok => s.enter_initialization_mode(),
            refused => refused,
        }
    })
}

macro_rules! simple {
    ($name:ident, $call:ident, $method:ident) => {
        /// # Safety
        /// `c` from an fmi3Instantiate function.
        #[no_mangle]
        pub unsafe extern "C" fn $name(c: Fmi3Instance) -> Fmi3Status {
            with(c, Call::$call, |s| s.$method())
        }
    };
}

simple!(
    fmi3ExitInitializationMode,
    ExitInitializationMode,
    exit_initialization_mode
);
simple!(fmi3Terminate, Terminate, terminate);
simple!(fmi3Reset, Reset, reset);
simple!(fmi3EnterEventMode, EnterEventMode, enter_event_mode);
simple!(
    fmi3EnterContinuousTimeMode,
    EnterContinuousTimeMode,
    enter_continuous_time_mode
);

/// The calls these FMUs do not provide (configuration mode, step mode's event mode, clocks,
/// scheduled execution's partitions): refused, naming the call.
macro_rules! refused {
    ($name:ident, $call:ident $(, $arg:ident : $ty:ty)*) => {
        /// # Safety
        /// `c` from an fmi3Instantiate function.
        #[no_mangle]
        pub unsafe extern "C" fn $name(c: Fmi3Instance $(, $arg: $ty)*) -> Fmi3Status {
            $(let _ = $arg;)*
            with(c, Call::$call, |s| s.allow_call(Call::$call))
        }
    };
}

refused!(fmi3EnterConfigurationMode, EnterConfigurationMode);
refused!(fmi3ExitConfigurationMode, ExitConfigurationMode);
refused!(fmi3EnterStepMode, EnterStepMode);
refused!(fmi3EvaluateDiscreteStates, EvaluateDiscreteStates);
refused!(fmi3ActivateModelPartition, ActivateModelPartition, _clock: Fmi3ValueReference, _time: f64);
refused!(fmi3GetNumberOfVariableDependencies, GetNumberOfVariableDependencies, _vr: Fmi3ValueReference, _n: *mut usize);
refused!(
    fmi3GetVariableDependencies,
    GetVariableDependencies,
    _dependent: Fmi3ValueReference,
    _element_indices: *mut usize,
    _independents: *mut Fmi3ValueReference,
    _independent_indices: *mut usize,
    _kinds: *mut Fmi3DependencyKind,
    _n: usize
);
refused!(fmi3GetIntervalDecimal, GetIntervalDecimal, _vr: *const Fmi3ValueReference, _n: usize, _intervals: *mut f64, _qualifiers: *mut Fmi3IntervalQualifier);
refused!(fmi3GetIntervalFraction, GetIntervalFraction, _vr: *const Fmi3ValueReference, _n: usize, _counters: *mut u64, _resolutions: *mut u64, _qualifiers: *mut Fmi3IntervalQualifier);
refused!(fmi3GetShiftDecimal, GetShiftDecimal, _vr: *const Fmi3ValueReference, _n: usize, _shifts: *mut f64);
refused!(fmi3GetShiftFraction, GetShiftFraction, _vr: *const Fmi3ValueReference, _n: usize, _counters: *mut u64, _resolutions: *mut u64);
refused!(fmi3SetIntervalDecimal, SetIntervalDecimal, _vr: *const Fmi3ValueReference, _n: usize, _intervals: *const f64);
refused!(fmi3SetIntervalFraction, SetIntervalFraction, _vr: *const Fmi3ValueReference, _n: usize, _counters: *const u64, _resolutions: *const u64);
refused!(fmi3SetShiftDecimal, SetShiftDecimal, _vr: *const Fmi3ValueReference, _n: usize, _shifts: *const f64);
refused!(fmi3SetShiftFraction, SetShiftFraction, _vr: *const Fmi3ValueReference, _n: usize, _counters: *const u64, _resolutions: *const u64);
/// # Safety
/// Each array holds the number of elements given with it (`sensitivity` writable).
#[no_mangle]
pub unsafe extern "C" fn fmi3GetDirectionalDerivative(
    c: Fmi3Instance,
    unknowns: *const Fmi3ValueReference,
    n_unknowns: usize,
    knowns: *const Fmi3ValueReference,
    n_knowns: usize,
    seed: *const f64,
    n_seed: usize,
    sensitivity: *mut f64,
    n_sensitivity: usize,
) -> Fmi3Status {
    unsafe {
        ffi::derivative(
            c,
            Standard::Fmi3,
            Call::DirectionalDerivative,
            (unknowns, n_unknowns),
            (knowns, n_knowns),
            (seed, n_seed),
            (sensitivity, n_sensitivity),
        ) as Fmi3Status
    }
}

/// # Safety
/// Each array holds the number of elements given with it (`sensitivity` writable).
#[no_mangle]
pub unsafe extern "C" fn fmi3GetAdjointDerivative(
    c: Fmi3Instance,
    unknowns: *const Fmi3ValueReference,
    n_unknowns: usize,
    knowns: *const Fmi3ValueReference,
    n_knowns: usize,
    seed: *const f64,
    n_seed: usize,
    sensitivity: *mut f64,
    n_sensitivity: usize,
) -> Fmi3Status {
    unsafe {
        ffi::derivative(
            c,
            Standard::Fmi3,
            Call::AdjointDerivative,
            (unknowns, n_unknowns),
            (knowns, n_knowns),
            (seed, n_seed),
            (sensitivity, n_sensitivity),
        ) as Fmi3Status
    }
}

// --- Values ------------------------------------------------------------------------------

/// # Safety
/// Arrays as the FMI 3.0 standard defines them.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetFloat64(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    values: *mut f64,
    n_values: usize,
) -> Fmi3Status {
    const C: Call = Call::GetReal;
    with(c, C, |s| {
        match unsafe { values_out(s, C, (vr, nvr), (values, n_values)) } {
            Ok((vr, values)) => s.get_real(vr, values),
            Err(refused) => refused,
        }
    })
}

/// # Safety
/// Arrays as the FMI 3.0 standard defines them.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetFloat64(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    values: *const f64,
    n_values: usize,
) -> Fmi3Status {
    const C: Call = Call::SetReal;
    with(c, C, |s| {
        match unsafe { values_in(s, C, (vr, nvr), (values, n_values)) } {
            Ok((vr, values)) => s.set_real(vr, values),
            Err(refused) => refused,
        }
    })
}

/// Int32 and Int64 (Enumeration) values, through the layer's i32 integers.
macro_rules! integers {
    ($get:ident, $set:ident, $get_call:ident, $set_call:ident, $ty:ty) => {
        /// # Safety
        /// Arrays as the FMI 3.0 standard defines them.
        #[no_mangle]
        pub unsafe extern "C" fn $get(
            c: Fmi3Instance,
            vr: *const Fmi3ValueReference,
            nvr: usize,
            values: *mut $ty,
            n_values: usize,
        ) -> Fmi3Status {
            const C: Call = Call::$get_call;
            with(c, C, |s| {
                match unsafe { values_out(s, C, (vr, nvr), (values, n_values)) } {
                    Ok((vr, values)) => {
                        let mut read = vec![0i32; vr.len()];
                        let status = s.get_integer(C, vr, &mut read);
                        if status <= Status::Warning {
                            for (slot, x) in values.iter_mut().zip(read) {
                                *slot = x as $ty;
                            }
                        }
                        status
                    }
                    Err(refused) => refused,
                }
            })
        }

        /// # Safety
        /// Arrays as the FMI 3.0 standard defines them.
        #[no_mangle]
        pub unsafe extern "C" fn $set(
            c: Fmi3Instance,
            vr: *const Fmi3ValueReference,
            nvr: usize,
            values: *const $ty,
            n_values: usize,
        ) -> Fmi3Status {
            const C: Call = Call::$set_call;
            with(c, C, |s| {
                match unsafe { values_in(s, C, (vr, nvr), (values, n_values)) } {
                    Ok((vr, values)) => {
                        let narrow: Option<Vec<i32>> =
                            values.iter().map(|&x| i32::try_from(x).ok()).collect();
                        match narrow {
                            Some(narrow) => s.set_integer(C, vr, &narrow),
                            None => s.refuse(
                                C,
                                "a value is outside the range of the variables (32 bits)",
                            ),
                        }
                    }
                    Err(refused) => refused,
                }
            })
        }
    };
}

integers!(fmi3GetInt32, fmi3SetInt32, GetInteger, SetInteger, i32);
integers!(
    fmi3GetInt64,
    fmi3SetInt64,
    GetEnumeration,
    SetEnumeration,
    i64
);

/// # Safety
/// Arrays as the FMI 3.0 standard defines them.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetBoolean(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    values: *mut Fmi3Boolean,
    n_values: usize,
) -> Fmi3Status {
    const C: Call = Call::GetBoolean;
    with(c, C, |s| {
        match unsafe { values_out(s, C, (vr, nvr), (values, n_values)) } {
            Ok((vr, values)) => {
                let mut read = vec![0i32; vr.len()];
                let status = s.get_boolean(vr, &mut read);
                if status <= Status::Warning {
                    for (slot, x) in values.iter_mut().zip(read) {
                        *slot = x as Fmi3Boolean;
                    }
                }
                status
            }
            Err(refused) => refused,
        }
    })
}

/// # Safety
/// Arrays as the FMI 3.0 standard defines them.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetBoolean(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    values: *const Fmi3Boolean,
    n_values: usize,
) -> Fmi3Status {
    const C: Call = Call::SetBoolean;
    with(c, C, |s| {
        match unsafe { values_in(s, C, (vr, nvr), (values, n_values)) } {
            Ok((vr, values)) => {
                let wide: Vec<i32> = values.iter().map(|&x| x as i32).collect();
                s.set_boolean(vr, &wide)
            }
            Err(refused) => refused,
        }
    })
}

/// Getters and setters of the types the models have no variables of.
macro_rules! absent {
    ($name:ident, $call:ident, $($arg:ident : $ty:ty),*) => {
        /// # Safety
        /// Arrays as the FMI 3.0 standard defines them.
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            c: Fmi3Instance,
            vr: *const Fmi3ValueReference,
            nvr: usize
            $(, $arg: $ty)*
        ) -> Fmi3Status {
            $(let _ = $arg;)*
            const C: Call = Call::$call;
            with(c, C, |s| match unsafe { slice(vr, nvr) } {
                Some(vr) => s.no_variables(C, vr),
                None => null_arg(s, C, "valueReferences"),
            })
        }
    };
}

absent!(fmi3GetFloat32, GetFloat32, _values: *mut f32, _n: usize);
absent!(fmi3SetFloat32, SetFloat32, _values: *const f32, _n: usize);
absent!(fmi3GetInt8, GetInt8, _values: *mut i8, _n: usize);
absent!(fmi3SetInt8, SetInt8, _values: *const i8, _n: usize);
absent!(fmi3GetUInt8, GetUInt8, _values: *mut u8, _n: usize);
absent!(fmi3SetUInt8, SetUInt8, _values: *const u8, _n: usize);
absent!(fmi3GetInt16, GetInt16, _values: *mut i16, _n: usize);
absent!(fmi3SetInt16, SetInt16, _values: *const i16, _n: usize);
absent!(fmi3GetUInt16, GetUInt16, _values: *mut u16, _n: usize);
absent!(fmi3SetUInt16, SetUInt16, _values: *const u16, _n: usize);
absent!(fmi3GetUInt32, GetUInt32, _values: *mut u32, _n: usize);
absent!(fmi3SetUInt32, SetUInt32, _values: *const u32, _n: usize);
absent!(fmi3GetUInt64, GetUInt64, _values: *mut u64, _n: usize);
absent!(fmi3SetUInt64, SetUInt64, _values: *const u64, _n: usize);
absent!(fmi3GetString, GetString, _values: *mut *const c_char, _n: usize);
absent!(fmi3SetString, SetString, _values: *const *const c_char, _n: usize);
absent!(fmi3GetBinary, GetBinary, _sizes: *mut usize, _values: *mut *const u8, _n: usize);
absent!(fmi3SetBinary, SetBinary, _sizes: *const usize, _values: *const *const u8, _n: usize);
absent!(fmi3GetClock, GetClock, _values: *mut Fmi3Boolean);
absent!(fmi3SetClock, SetClock, _values: *const Fmi3Boolean);

// --- Co-simulation --------------------------------------------------------------------------

/// # Safety
/// Arrays of `nvr` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetOutputDerivatives(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    nvr: usize,
    orders: *const i32,
    values: *mut f64,
    n_values: usize,
) -> Fmi3Status {
    const C: Call = Call::GetOutputDerivatives;
    with(c, C, |s| {
        if let Err(refused) = scalar_counts(s, C, nvr, n_values) {
            return refused;
        }
        match unsafe { (slice(vr, nvr), slice(orders, nvr), slice_mut(values, nvr)) } {
            (Some(vr), Some(orders), Some(values)) => {
                s.get_real_output_derivatives(vr, orders, values)
            }
            _ => null_arg(s, C, "valueReferences, orders or values"),
        }
    })
}

/// # Safety
/// The four result pointers writable.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn fmi3DoStep(
    c: Fmi3Instance,
    t: f64,
    h: f64,
    _no_set_prior: Fmi3Boolean,
    event_handling_needed: *mut Fmi3Boolean,
    terminate_simulation: *mut Fmi3Boolean,
    early_return: *mut Fmi3Boolean,
    last_successful_time: *mut f64,
) -> Fmi3Status {
    const C: Call = Call::DoStep;
    with(c, C, |s| {
        if event_handling_needed.is_null()
            || terminate_simulation.is_null()
            || early_return.is_null()
            || last_successful_time.is_null()
        {
            return null_arg(
                s,
                C,
                "eventHandlingNeeded, terminateSimulation, earlyReturn or lastSuccessfulTime",
            );
        }
        let status = s.do_step(t, h);
        let (terminated, early, last) = s.step_result();
        // SAFETY: non-NULL, the master's.
        unsafe {
            *event_handling_needed = 0;
            *early_return = early as Fmi3Boolean;
            *terminate_simulation = terminated as Fmi3Boolean;
            *last_successful_time = last;
        }
        status
    })
}

// --- Model exchange ------------------------------------------------------------------------

/// # Safety
/// `c` from an fmi3Instantiate function.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetTime(c: Fmi3Instance, time: f64) -> Fmi3Status {
    with(c, Call::SetTime, |s| s.set_time(time))
}

macro_rules! vector {
    ($name:ident, $call:ident, $ptr:ty, $slice:ident, $method:ident) => {
        /// # Safety
        /// An array of `n` elements.
        #[no_mangle]
        pub unsafe extern "C" fn $name(c: Fmi3Instance, x: $ptr, n: usize) -> Fmi3Status {
            const C: Call = Call::$call;
            with(c, C, |s| match unsafe { $slice(x, n) } {
                Some(x) => s.$method(x),
                None => null_arg(s, C, "the array"),
            })
        }
    };
}

vector!(
    fmi3SetContinuousStates,
    SetContinuousStates,
    *const f64,
    slice,
    set_continuous_states
);
vector!(
    fmi3GetContinuousStates,
    GetContinuousStates,
    *mut f64,
    slice_mut,
    get_continuous_states
);
vector!(
    fmi3GetContinuousStateDerivatives,
    GetDerivatives,
    *mut f64,
    slice_mut,
    get_derivatives
);
vector!(
    fmi3GetEventIndicators,
    GetEventIndicators,
    *mut f64,
    slice_mut,
    get_event_indicators
);
vector!(
    fmi3GetNominalsOfContinuousStates,
    GetNominals,
    *mut f64,
    slice_mut,
    get_nominals
);

macro_rules! count {
    ($name:ident, $call:ident, $method:ident) => {
        /// # Safety
        /// `n` writable.
        #[no_mangle]
        pub unsafe extern "C" fn $name(c: Fmi3Instance, n: *mut usize) -> Fmi3Status {
            const C: Call = Call::$call;
            with(c, C, |s| {
                if n.is_null() {
                    return null_arg(s, C, "the count");
                }
                match s.allow_call(C) {
                    Status::Ok => {
                        // SAFETY: non-NULL, the master's.
                        unsafe { *n = s.$method() };
                        Status::Ok
                    }
                    refused => refused,
                }
            })
        }
    };
}

count!(
    fmi3GetNumberOfContinuousStates,
    GetNumberOfStates,
    number_of_states
);
count!(
    fmi3GetNumberOfEventIndicators,
    GetNumberOfEventIndicators,
    number_of_event_indicators
);

/// # Safety
/// The six result pointers writable.
#[no_mangle]
pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
    c: Fmi3Instance,
    discrete_states_need_update: *mut Fmi3Boolean,
    terminate_simulation: *mut Fmi3Boolean,
    nominals_changed: *mut Fmi3Boolean,
    values_changed: *mut Fmi3Boolean,
    next_event_time_defined: *mut Fmi3Boolean,
    next_event_time: *mut f64,
) -> Fmi3Status {
    const C: Call = Call::NewDiscreteStates;
    with(c, C, |s| {
        if [
            discrete_states_need_update,
            terminate_simulation,
            nominals_changed,
            values_changed,
            next_event_time_defined,
        ]
        .iter()
        .any(|p| p.is_null())
            || next_event_time.is_null()
        {
            return null_arg(s, C, "a result pointer");
        }
        let (status, event) = s.new_discrete_states();
        if status <= Status::Warning {
            // SAFETY: non-NULL, the master's.
            unsafe {
                *discrete_states_need_update = 0;
                *terminate_simulation = event.terminate_simulation as Fmi3Boolean;
                *nominals_changed = 0;
                *values_changed = event.values_of_continuous_states_changed as Fmi3Boolean;
                *next_event_time_defined = 0;
                *next_event_time = 0.0;
            }
        }
        status
    })
}

/// # Safety
/// `enter_event_mode` and `terminate_simulation` writable.
#[no_mangle]
pub unsafe extern "C" fn fmi3CompletedIntegratorStep(
    c: Fmi3Instance,
    _no_set_prior: Fmi3Boolean,
    enter_event_mode: *mut Fmi3Boolean,
    terminate_simulation: *mut Fmi3Boolean,
) -> Fmi3Status {
    unsafe {
        ffi::completed_integrator_step(c, Standard::Fmi3, enter_event_mode, terminate_simulation)
            as Fmi3Status
    }
}

// --- FMU states (the same calls as FMI 2.0's, in `ffi`) ---------------------------------

/// # Safety
/// `state` writable; it receives a state this library owns until fmi3FreeFMUState.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetFMUState(c: Fmi3Instance, state: *mut Fmi3FmuState) -> Fmi3Status {
    unsafe { ffi::get_fmu_state(c, Standard::Fmi3, state) as Fmi3Status }
}

/// # Safety
/// `state` from this library.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetFMUState(c: Fmi3Instance, state: Fmi3FmuState) -> Fmi3Status {
    ffi::set_fmu_state(c, Standard::Fmi3, state) as Fmi3Status
}

/// # Safety
/// `state` points to a state of this library, or to NULL.
#[no_mangle]
pub unsafe extern "C" fn fmi3FreeFMUState(c: Fmi3Instance, state: *mut Fmi3FmuState) -> Fmi3Status {
    unsafe { ffi::free_fmu_state(c, Standard::Fmi3, state) as Fmi3Status }
}

/// # Safety
/// `state` from this library; `size` writable.
#[no_mangle]
pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
    c: Fmi3Instance,
    state: Fmi3FmuState,
    size: *mut usize,
) -> Fmi3Status {
    unsafe { ffi::serialized_size(c, Standard::Fmi3, state, size) as Fmi3Status }
}

/// # Safety
/// `bytes` holds `size` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn fmi3SerializeFMUState(
    c: Fmi3Instance,
    state: Fmi3FmuState,
    bytes: *mut u8,
    size: usize,
) -> Fmi3Status {
    unsafe { ffi::serialize(c, Standard::Fmi3, state, bytes, size) as Fmi3Status }
}

/// # Safety
/// `bytes` holds `size` bytes; `state` writable.
#[no_mangle]
pub unsafe extern "C" fn fmi3DeserializeFMUState(
    c: Fmi3Instance,
    bytes: *const u8,
    size: usize,
    state: *mut Fmi3FmuState,
) -> Fmi3Status {
    unsafe { ffi::deserialize(c, Standard::Fmi3, bytes, size, state) as Fmi3Status }
}
