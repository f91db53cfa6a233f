//! The C ABI of FMI 2.0, co-simulation and model exchange, over the one FMI layer.
//!
//! Every export turns raw pointers into checked slices and forwards to the safe [`Component`]
//! behind the component (found through the registry of `ffi`, panics caught there).

use super::{self as ffi, c_str, null_arg, slice, slice_mut};
use crate::layer::calls::{Call, Interface, Standard};
use crate::layer::component::{Component, Status};
use std::ffi::{c_char, c_int, c_uint, c_void, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

pub type Fmi2Component = *mut c_void;
pub type Fmi2Status = c_int;
pub type Fmi2Boolean = c_int;
pub type Fmi2FmuState = *mut c_void;
/// The header's enums fmi2Type and fmi2StatusKind: C passes an enum as its `int`-sized
/// integer, and every constant of these fits in `c_int` with the same bits.
pub type Fmi2Type = c_int;
pub type Fmi2StatusKind = c_int;
type Logger = Option<
    unsafe extern "C" fn(*mut c_void, *const c_char, Fmi2Status, *const c_char, *const c_char, ...),
>;

/// fmi2CallbackFunctions, copied at instantiation (the master's struct may not outlive it).
#[repr(C)]
#[derive(Clone, Copy)]
pub struct CallbackFunctions {
    pub logger: Logger,
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    pub step_finished: Option<unsafe extern "C" fn(*mut c_void, Fmi2Status)>,
    pub component_environment: *mut c_void,
}

/// fmi2EventInfo.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct EventInfo {
    pub new_discrete_states_needed: Fmi2Boolean,
    pub terminate_simulation: Fmi2Boolean,
    pub nominals_of_continuous_states_changed: Fmi2Boolean,
    pub values_of_continuous_states_changed: Fmi2Boolean,
    pub next_event_time_defined: Fmi2Boolean,
    pub next_event_time: f64,
}

const FMI2_MODEL_EXCHANGE: Fmi2Type = 0;
const FMI2_COSIMULATION: Fmi2Type = 1;

/// The master's logger and environment pointer, as one value the instance may own.
struct MasterLogger {
    logger: Logger,
    environment: *mut c_void,
    name: CString,
}

// SAFETY: the environment pointer is only handed back to the master's own logger, never
// read by us. An instance logs from the thread that calls it; a refused call logs from its
// own thread, which may run beside another thread's call only where the master calls one
// instance from two threads at once (then it is told so), or two instances sharing a logger
// (which the standard allows, so such a logger is the master's to make thread-safe).
unsafe impl Send for MasterLogger {}
unsafe impl Sync for MasterLogger {}

impl MasterLogger {
    fn log(&self, status: Status, category: &str, message: &str) {
        let Some(logger) = self.logger else { return };
        let clean = |s: &str| CString::new(s.replace('\0', " ")).unwrap_or_default();
        let (category, message) = (clean(category), clean(message));
        // SAFETY: a variadic C logger called with a "%s" format and one C string argument,
        // so no '%' in the message is ever read as a format.
        unsafe {
            logger(
                self.environment,
                self.name.as_ptr(),
                status as Fmi2Status,
                category.as_ptr(),
                c"%s".as_ptr(),
                message.as_ptr(),
            )
        };
    }
}

/// Runs `f` on the FMI 2.0 component behind `c` (see [`ffi::with`]).
fn with(c: Fmi2Component, call: Call, f: impl FnOnce(&mut dyn Component) -> Status) -> Fmi2Status {
    ffi::with(c, Standard::Fmi2, call, f) as Fmi2Status
}

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// # Safety
/// Arguments as the FMI 2.0 standard defines them.
#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: *const c_char,
    fmu_type: Fmi2Type,
    fmu_guid: *const c_char,
    _resource_location: *const c_char,
    functions: *const CallbackFunctions,
    _visible: Fmi2Boolean,
    logging_on: Fmi2Boolean,
) -> Fmi2Component {
    let made = catch_unwind(AssertUnwindSafe(|| {
        if functions.is_null() {
            return std::ptr::null_mut();
        }
        // SAFETY: non-NULL, points to the master's callback struct; copied here.
        let callbacks = unsafe { *functions };
        let name = unsafe { c_str(instance_name) };
        let logger = MasterLogger {
            logger: callbacks.logger,
            environment: callbacks.component_environment,
            name: CString::new(name.unwrap_or("?")).unwrap_or_default(),
        };
        let refuse = |message: String| {
            logger.log(
                Status::Error,
                "logStatusError",
                &format!("fmi2Instantiate: {message}"),
            );
            std::ptr::null_mut()
        };
        if name.is_none() {
            return refuse("instanceName is NULL or not UTF-8".into());
        }
        let interface = match fmu_type {
            FMI2_COSIMULATION => Interface::CoSimulation,
            FMI2_MODEL_EXCHANGE => Interface::ModelExchange,
            _ => {
                return refuse(format!(
                    "fmuType = {fmu_type} is neither fmi2ModelExchange (0) nor fmi2CoSimulation (1)"
                ))
            }
        };
        let Some(guid) = (unsafe { c_str(fmu_guid) }) else {
            return refuse("fmuGUID is NULL".into());
        };
        let logger = std::sync::Arc::new(logger);
        let shared = logger.clone();
        let refusal_log: ffi::RefusalLog =
            Box::new(move |status, category, message| shared.log(status, category, message));
        let sink = Box::new(move |status: Status, category: &str, message: &str| {
            logger.log(status, category, message)
        });
        match crate::fmu::instantiate(guid, sink, logging_on != 0, interface, Standard::Fmi2) {
            Ok(component) => ffi::register(component, refusal_log),
            Err(mut sink) => {
                let known = crate::fmu::guids().join(", ");
                sink(
                    Status::Error,
                    "logStatusError",
                    &format!(
                        "fmi2Instantiate: fmuGUID {guid} matches no model of this library ({known})"
                    ),
                );
                std::ptr::null_mut()
            }
        }
    }));
    made.unwrap_or(std::ptr::null_mut())
}

/// # Safety
/// `c` from fmi2Instantiate, or NULL.
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: Fmi2Component) {
    let _ = catch_unwind(AssertUnwindSafe(|| ffi::unregister(c)));
}

/// # Safety
/// Arguments as the FMI 2.0 standard defines them.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: Fmi2Component,
    logging_on: Fmi2Boolean,
    n: usize,
    categories: *const *const c_char,
) -> Fmi2Status {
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
/// `c` from fmi2Instantiate.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: Fmi2Component,
    tolerance_defined: Fmi2Boolean,
    tolerance: f64,
    start_time: f64,
    stop_time_defined: Fmi2Boolean,
    stop_time: f64,
) -> Fmi2Status {
    let tol = (tolerance_defined != 0).then_some(tolerance);
    let stop = (stop_time_defined != 0).then_some(stop_time);
    with(c, Call::SetupExperiment, |s| {
        s.setup_experiment(tol, start_time, stop)
    })
}

macro_rules! simple {
    ($name:ident, $call:ident, $method:ident) => {
        /// # Safety
        /// `c` from fmi2Instantiate.
        #[no_mangle]
        pub unsafe extern "C" fn $name(c: Fmi2Component) -> Fmi2Status {
            with(c, Call::$call, |s| s.$method())
        }
    };
}

simple!(
    fmi2EnterInitializationMode,
    EnterInitializationMode,
    enter_initialization_mode
);
simple!(
    fmi2ExitInitializationMode,
    ExitInitializationMode,
    exit_initialization_mode
);
simple!(fmi2Terminate, Terminate, terminate);
simple!(fmi2Reset, Reset, reset);
simple!(fmi2EnterEventMode, EnterEventMode, enter_event_mode);
simple!(
    fmi2EnterContinuousTimeMode,
    EnterContinuousTimeMode,
    enter_continuous_time_mode
);

/// fmi2Get*/fmi2Set* of one type: `$slice` reads the value array (`slice_mut` for a getter).
macro_rules! values {
    ($name:ident, $call:ident, $ptr:ty, $slice:ident, $method:ident) => {
        /// # Safety
        /// Arrays of `n` elements, as the FMI 2.0 standard defines them.
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            c: Fmi2Component,
            vr: *const c_uint,
            n: usize,
            value: $ptr,
        ) -> Fmi2Status {
            const C: Call = Call::$call;
            with(c, C, |s| {
                match unsafe { (slice(vr, n), $slice(value, n)) } {
                    (Some(vr), Some(value)) => s.$method(vr, value),
                    _ => null_arg(s, C, "vr or value"),
                }
            })
        }
    };
}

values!(fmi2GetReal, GetReal, *mut f64, slice_mut, get_real);
values!(
    fmi2GetInteger,
    GetInteger,
    *mut c_int,
    slice_mut,
    get_integer_of
);
values!(
    fmi2GetBoolean,
    GetBoolean,
    *mut Fmi2Boolean,
    slice_mut,
    get_boolean
);
values!(fmi2SetReal, SetReal, *const f64, slice, set_real);
values!(
    fmi2SetInteger,
    SetInteger,
    *const c_int,
    slice,
    set_integer_of
);
values!(
    fmi2SetBoolean,
    SetBoolean,
    *const Fmi2Boolean,
    slice,
    set_boolean
);

/// FMI 2.0's Integer calls serve Integer and Enumeration variables alike.
trait IntegerCalls {
    fn get_integer_of(&mut self, vr: &[u32], out: &mut [i32]) -> Status;
    fn set_integer_of(&mut self, vr: &[u32], values: &[i32]) -> Status;
}

impl IntegerCalls for dyn Component + '_ {
    fn get_integer_of(&mut self, vr: &[u32], out: &mut [i32]) -> Status {
        self.get_integer(Call::GetInteger, vr, out)
    }
    fn set_integer_of(&mut self, vr: &[u32], values: &[i32]) -> Status {
        self.set_integer(Call::SetInteger, vr, values)
    }
}

/// # Safety
/// Arrays of `n` elements. These models have no String variables.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: Fmi2Component,
    vr: *const c_uint,
    n: usize,
    _value: *mut *const c_char,
) -> Fmi2Status {
    const C: Call = Call::GetString;
    with(c, C, |s| match unsafe { slice(vr, n) } {
        Some(vr) => s.get_string_count(vr),
        None => null_arg(s, C, "vr"),
    })
}

/// # Safety
/// Arrays of `n` elements. These models have no String variables.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: Fmi2Component,
    vr: *const c_uint,
    n: usize,
    _value: *const *const c_char,
) -> Fmi2Status {
    const C: Call = Call::SetString;
    with(c, C, |s| match unsafe { slice(vr, n) } {
        Some(vr) => s.set_string_count(vr),
        None => null_arg(s, C, "vr"),
    })
}

/// fmi2SetRealInputDerivatives and fmi2GetRealOutputDerivatives, likewise.
macro_rules! derivatives {
    ($name:ident, $call:ident, $ptr:ty, $slice:ident, $method:ident) => {
        /// # Safety
        /// Arrays of `n` elements.
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            c: Fmi2Component,
            vr: *const c_uint,
            n: usize,
            order: *const c_int,
            value: $ptr,
        ) -> Fmi2Status {
            const C: Call = Call::$call;
            with(c, C, |s| {
                match unsafe { (slice(vr, n), slice(order, n), $slice(value, n)) } {
                    (Some(vr), Some(order), Some(value)) => s.$method(vr, order, value),
                    _ => null_arg(s, C, "vr, order or value"),
                }
            })
        }
    };
}

derivatives!(
    fmi2SetRealInputDerivatives,
    SetInputDerivatives,
    *const f64,
    slice,
    set_real_input_derivatives
);
derivatives!(
    fmi2GetRealOutputDerivatives,
    GetOutputDerivatives,
    *mut f64,
    slice_mut,
    get_real_output_derivatives
);

/// # Safety
/// `c` from fmi2Instantiate.
#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: Fmi2Component,
    t: f64,
    h: f64,
    _no_set_prior: Fmi2Boolean,
) -> Fmi2Status {
    with(c, Call::DoStep, |s| s.do_step(t, h))
}

/// # Safety
/// `c` from fmi2Instantiate.
#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: Fmi2Component) -> Fmi2Status {
    const C: Call = Call::CancelStep;
    with(c, C, |s| {
        s.refuse(C, "no step is pending: fmi2DoStep is synchronous")
    })
}

/// # Safety
/// `c` from fmi2Instantiate; `value` writable.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: Fmi2Component,
    kind: Fmi2StatusKind,
    value: *mut f64,
) -> Fmi2Status {
    const C: Call = Call::GetRealStatus;
    with(c, C, |s| {
        if value.is_null() {
            return null_arg(s, C, "value");
        }
        if kind != 2 {
            return s.refuse(
                C,
                &format!("status kind {kind}: only fmi2LastSuccessfulTime (2) is a Real status"),
            );
        }
        let (status, t) = s.last_successful_time();
        if status == Status::Ok {
            // SAFETY: non-NULL, the master's.
            unsafe { *value = t };
        }
        status
    })
}

/// # Safety
/// `c` from fmi2Instantiate; `value` writable.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: Fmi2Component,
    kind: Fmi2StatusKind,
    value: *mut Fmi2Boolean,
) -> Fmi2Status {
    const C: Call = Call::GetBooleanStatus;
    with(c, C, |s| {
        if value.is_null() {
            return null_arg(s, C, "value");
        }
        if kind != 3 {
            return s.refuse(
                C,
                &format!("status kind {kind}: only fmi2Terminated (3) is a Boolean status"),
            );
        }
        let (status, terminated) = s.terminated();
        if status == Status::Ok {
            // SAFETY: non-NULL, the master's.
            unsafe { *value = terminated as Fmi2Boolean };
        }
        status
    })
}

macro_rules! no_status {
    ($name:ident, $call:ident, $ty:ty) => {
        /// # Safety
        /// `c` from fmi2Instantiate.
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            c: Fmi2Component,
            kind: Fmi2StatusKind,
            _value: $ty,
        ) -> Fmi2Status {
            with(c, Call::$call, |s| {
                s.refuse(
                    Call::$call,
                    &format!("status kind {kind} is not available: steps never pend"),
                )
            })
        }
    };
}

no_status!(fmi2GetStatus, GetStatus, *mut Fmi2Status);
no_status!(fmi2GetIntegerStatus, GetIntegerStatus, *mut c_int);
no_status!(fmi2GetStringStatus, GetStringStatus, *mut *const c_char);

// --- Model exchange ---------------------------------------------------------------------

/// # Safety
/// `c` from fmi2Instantiate.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetTime(c: Fmi2Component, time: f64) -> Fmi2Status {
    with(c, Call::SetTime, |s| s.set_time(time))
}

/// fmi2SetContinuousStates and the vector getters of model exchange.
macro_rules! vector {
    ($name:ident, $call:ident, $ptr:ty, $slice:ident, $method:ident) => {
        /// # Safety
        /// An array of `n` elements.
        #[no_mangle]
        pub unsafe extern "C" fn $name(c: Fmi2Component, x: $ptr, n: usize) -> Fmi2Status {
            const C: Call = Call::$call;
            with(c, C, |s| match unsafe { $slice(x, n) } {
                Some(x) => s.$method(x),
                None => null_arg(s, C, "the array"),
            })
        }
    };
}

vector!(
    fmi2SetContinuousStates,
    SetContinuousStates,
    *const f64,
    slice,
    set_continuous_states
);
vector!(
    fmi2GetContinuousStates,
    GetContinuousStates,
    *mut f64,
    slice_mut,
    get_continuous_states
);
vector!(
    fmi2GetDerivatives,
    GetDerivatives,
    *mut f64,
    slice_mut,
    get_derivatives
);
vector!(
    fmi2GetEventIndicators,
    GetEventIndicators,
    *mut f64,
    slice_mut,
    get_event_indicators
);
vector!(
    fmi2GetNominalsOfContinuousStates,
    GetNominals,
    *mut f64,
    slice_mut,
    get_nominals
);

/// # Safety
/// `info` writable.
#[no_mangle]
pub unsafe extern "C" fn fmi2NewDiscreteStates(
    c: Fmi2Component,
    info: *mut EventInfo,
) -> Fmi2Status {
    const C: Call = Call::NewDiscreteStates;
    with(c, C, |s| {
        if info.is_null() {
            return null_arg(s, C, "fmi2EventInfo");
        }
        let (status, event) = s.new_discrete_states();
        if status <= Status::Warning {
            let out = EventInfo {
                terminate_simulation: event.terminate_simulation as Fmi2Boolean,
                values_of_continuous_states_changed: event.values_of_continuous_states_changed
                    as Fmi2Boolean,
                ..EventInfo::default()
            };
            // SAFETY: non-NULL, the master's.
            unsafe { *info = out };
        }
        status
    })
}

/// # Safety
/// `enter_event_mode` and `terminate_simulation` writable.
#[no_mangle]
pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
    c: Fmi2Component,
    _no_set_prior: Fmi2Boolean,
    enter_event_mode: *mut Fmi2Boolean,
    terminate_simulation: *mut Fmi2Boolean,
) -> Fmi2Status {
    unsafe {
        ffi::completed_integrator_step(c, Standard::Fmi2, enter_event_mode, terminate_simulation)
            as Fmi2Status
    }
}

// --- FMU states (the same calls as FMI 3.0's, in `ffi`) ---------------------------------

/// # Safety
/// `state` writable; it receives a state this library owns until fmi2FreeFMUstate.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: Fmi2Component, state: *mut Fmi2FmuState) -> Fmi2Status {
    unsafe { ffi::get_fmu_state(c, Standard::Fmi2, state) as Fmi2Status }
}

/// # Safety
/// `state` from fmi2GetFMUstate or fmi2DeSerializeFMUstate of this library.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: Fmi2Component, state: Fmi2FmuState) -> Fmi2Status {
    ffi::set_fmu_state(c, Standard::Fmi2, state) as Fmi2Status
}

/// # Safety
/// `state` points to a state of this library, or to NULL.
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(
    c: Fmi2Component,
    state: *mut Fmi2FmuState,
) -> Fmi2Status {
    unsafe { ffi::free_fmu_state(c, Standard::Fmi2, state) as Fmi2Status }
}

/// # Safety
/// `state` from this library; `size` writable.
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: Fmi2Component,
    state: Fmi2FmuState,
    size: *mut usize,
) -> Fmi2Status {
    unsafe { ffi::serialized_size(c, Standard::Fmi2, state, size) as Fmi2Status }
}

/// # Safety
/// `bytes` holds `size` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: Fmi2Component,
    state: Fmi2FmuState,
    bytes: *mut c_char,
    size: usize,
) -> Fmi2Status {
    unsafe { ffi::serialize(c, Standard::Fmi2, state, bytes as *mut u8, size) as Fmi2Status }
}

/// # Safety
/// `bytes` holds `size` bytes; `state` writable.
#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: Fmi2Component,
    bytes: *const c_char,
    size: usize,
    state: *mut Fmi2FmuState,
) -> Fmi2Status {
    unsafe { ffi::deserialize(c, Standard::Fmi2, bytes as *const u8, size, state) as Fmi2Status }
}

/// # Safety
/// `unknown` and `dv_unknown` hold `n_unknown` elements, `known` and `dv_known` `n_known`.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: Fmi2Component,
    unknown: *const c_uint,
    n_unknown: usize,
    known: *const c_uint,
    n_known: usize,
    dv_known: *const f64,
    dv_unknown: *mut f64,
) -> Fmi2Status {
    unsafe {
        ffi::derivative(
            c,
            Standard::Fmi2,
            Call::DirectionalDerivative,
            (unknown, n_unknown),
            (known, n_known),
            (dv_known, n_known),
            (dv_unknown, n_unknown),
        ) as Fmi2Status
    }
}
