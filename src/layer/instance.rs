//! The one home of the FMI state machine and its argument checks, for FMI 2.0 and 3.0,
//! co-simulation and model exchange. Safe Rust: the C ABIs live in `crate::ffi`.
//! The layer knows nothing of muscles; a model is anything that implements [`Model`].

use super::calls::{Call, Interface, Phase, Standard};
use super::state;
use super::variables::{Causality, Kind, ModelInfo, Variable};
use std::any::Any;

/// The status codes of FMI 2.0 and 3.0 (the same), in their C order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    Ok = 0,
    Warning = 1,
    Discard = 2,
    Error = 3,
    Fatal = 4,
}

/// Why a step did not complete.
#[derive(Debug, Clone, PartialEq)]
pub enum StepError {
    /// The step would leave the model's domain; the state is as before the step.
    Discard(String),
    Error(String),
    /// The model reached the end of what it simulates at time `at` inside the step, stopped
    /// there and wants the simulation to end: fmi2Discard with fmi2Terminated true and
    /// fmi2LastSuccessfulTime = `at` (FMI 2.0, section 4.2.3).
    Ended {
        at: f64,
        why: String,
    },
}

/// What a model says at an event (model exchange's discrete-state update).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct EventOutcome {
    /// The model has ended the simulation (e.g. at lift-off); why, for the log.
    pub terminate: Option<String>,
    /// A problem the master should hear of, with the update completed.
    pub warning: Option<String>,
}

/// A simulation model behind the FMI layer. Value references passed in are already
/// checked: they name a variable of this model of the right type that may be set now.
pub trait Model: Clone + Send + 'static {
    fn info() -> &'static ModelInfo;
    /// A model at the start values of its model description.
    fn new() -> Self;
    fn get_real(&mut self, vr: u32) -> f64;
    /// Refuses a value with a message that names it, also (after initialization, where
    /// outputs are readable at once) one that would make an output non-finite; the model is
    /// unchanged on refusal, so the layer sets a single value in place.
    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), String>;
    fn get_integer(&mut self, _vr: u32) -> i32 {
        0
    }
    fn get_boolean(&mut self, _vr: u32) -> bool {
        false
    }
    /// Like `set_real`.
    fn set_boolean(&mut self, vr: u32, value: bool) -> Result<(), String> {
        Err(format!("value reference {vr}: cannot set {value}"))
    }
    /// Whether the model has ended the simulation ([`StepError::Ended`]); restored with
    /// its state, so fmi2GetBooleanStatus(fmi2Terminated) follows the state.
    fn terminated(&self) -> bool {
        false
    }
    /// Like `set_real`.
    fn set_integer(&mut self, vr: u32, value: i32) -> Result<(), String> {
        Err(format!("value reference {vr}: cannot set {value}"))
    }
    /// The relative tolerance of the model's own integration (co-simulation), from the
    /// master's experiment set-up; refused like `set_real`.
    fn set_tolerance(&mut self, tolerance: f64) -> Result<(), String>;
    /// Leaves initialization mode: the model checks its parameters together and computes
    /// its initial state. `interface` says who integrates it from now on. (The time is the
    /// layer's alone: a model is given it where it integrates, in `do_step`.)
    fn exit_initialization(&mut self, interface: Interface) -> Result<(), String>;
    /// The first time derivative of a real input, valid from the current time on. Refuses
    /// with the model unchanged: the layer calls it on the model itself.
    fn set_input_derivative(&mut self, vr: u32, value: f64) -> Result<(), String>;
    /// The first time derivative of a real input as last set (FMI 3.0 reads it back).
    fn input_derivative(&self, vr: u32) -> f64;
    /// The first time derivative of a real output at the current time.
    fn output_derivative(&mut self, vr: u32) -> Result<f64, String>;
    /// Advances from `t` to `t + h`; `Ok(Some(warning))` completes the step with a warning.
    /// A step that would end with a non-finite output is a Discard. On error the model must
    /// be as it was before the call, except after [`StepError::Ended`], where it is at its end.
    fn do_step(&mut self, t: f64, h: f64) -> Result<Option<String>, StepError>;

    // Model exchange. The slices have one entry per state (`info().states`) or event
    // indicator (`info().event_indicators`); the layer checks the lengths.

    /// The continuous states now.
    fn continuous_states(&mut self, x: &mut [f64]);
    /// Takes new continuous states from the master's integrator; refuses states outside the
    /// model's domain (finite values are checked by the layer) with the model unchanged.
    fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), String>;
    /// The states' time derivatives now; an error where the state has left the domain.
    fn derivatives(&mut self, dx: &mut [f64]) -> Result<(), String>;
    /// The states' nominal magnitudes.
    fn nominals(&self, x: &mut [f64]) {
        x.fill(1.0);
    }
    /// The event indicators: the variables `info().event_indicators` names.
    fn event_indicators(&mut self, z: &mut [f64]) {
        for (slot, &r) in z.iter_mut().zip(Self::info().event_indicators) {
            *slot = self.get_real(r);
        }
    }
    /// An event: the model updates its discrete state at the current state.
    fn update_discrete_states(&mut self) -> Result<EventOutcome, String> {
        Ok(EventOutcome::default())
    }

    fn write_state(&self, out: &mut state::Writer);
    fn read_state(&mut self, input: &mut state::Reader) -> Result<(), String>;
    /// The first Real output or local that is not finite, as "name = value". The layer checks
    /// it where a model's own calls do not (exiting initialization, deserializing). The
    /// default reads each one through `get_real`; a model may answer faster.
    fn non_finite_output(&mut self) -> Option<String> {
        first_non_finite_output(self)
    }
}

/// The first Real output or local of `model` that is not finite, read through `get_real`.
pub fn first_non_finite_output<M: Model>(model: &mut M) -> Option<String> {
    M::info().real_outputs().find_map(|v| {
        let x = model.get_real(v.vr);
        (!x.is_finite()).then(|| format!("{} = {x}", v.name))
    })
}

/// The log categories of every model description of this project.
pub const CATEGORIES: [&str; 6] = [
    "logEvents",
    "logStatusWarning",
    "logStatusDiscard",
    "logStatusError",
    "logStatusFatal",
    "logAll",
];

/// Where messages go: the master's logger, as a safe callback.
pub type LogSink = Box<dyn FnMut(Status, &str, &str) + Send>;

struct Logger {
    sink: LogSink,
    enabled: [bool; CATEGORIES.len()],
    /// FMI 2.0: problems are reported even with logging off (the logger "should" not be
    /// called then, §2.1.5); FMI 3.0: it "must not" be (§2.3.1), so nothing is.
    problems_always: bool,
}

impl Logger {
    /// Problems always (FMI 2.0); events and traces only when asked for.
    fn logs(&self, status: Status, category: usize) -> bool {
        let always = self.problems_always
            && matches!(
                status,
                Status::Warning | Status::Discard | Status::Error | Status::Fatal
            );
        always || self.enabled[category] || self.enabled[5]
    }

    fn log(&mut self, status: Status, category: usize, message: &str) {
        if self.logs(status, category) {
            (self.sink)(status, CATEGORIES[category], message);
        }
    }
}

fn category_of(status: Status) -> usize {
    match status {
        Status::Ok => 0,
        Status::Warning => 1,
        Status::Discard => 2,
        Status::Error => 3,
        Status::Fatal => 4,
    }
}

/// The Integer calls (FMI 2.0 for both kinds, FMI 3.0's Int32) or the Enumeration ones
/// (FMI 3.0's Int64).
fn integer_kind(call: Call) -> Kind {
    match call {
        Call::GetEnumeration | Call::SetEnumeration => Kind::Enumeration,
        _ => Kind::Integer,
    }
}

/// What a state snapshot holds: the model and the layer's own state.
#[derive(Clone)]
struct Snapshot<M> {
    model: M,
    phase: Phase,
    time: f64,
    /// The interface of the instance it was taken from: a state belongs to it (its model is
    /// integrated by the FMU or by the master).
    interface: Interface,
    /// The time of the last event (model exchange), before which time may not go.
    event_time: f64,
}

/// What fmi2NewDiscreteStates / fmi3UpdateDiscreteStates report.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EventInfo {
    pub terminate_simulation: bool,
    pub values_of_continuous_states_changed: bool,
}

/// One FMU instance: the state machine around a model.
pub struct Instance<M: Model> {
    logger: Logger,
    phase: Phase,
    /// The one clock of the instance: the communication point (co-simulation) or the time
    /// the master set (model exchange). The independent variable reads it.
    time: f64,
    last_successful_time: f64,
    interface: Interface,
    standard: Standard,
    /// FMI 3.0: the master allows fmi3DoStep to return early (fmi3InstantiateCoSimulation).
    early_return_allowed: bool,
    /// Whether the last step ended before its end time (the model ended the simulation).
    returned_early: bool,
    /// Model exchange, FMI 3.0: time may not go back before the start or the last event.
    event_time: f64,
    model: M,
}

/// An instance with its model type erased, so one library serves every model.
pub trait Component: Send {
    fn interface(&self) -> Interface;
    fn standard(&self) -> Standard;
    /// Whether an error is logged now (FMI 3.0: only with its category on).
    fn logs_errors(&self) -> bool;
    fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Status;
    /// fmi2SetupExperiment; FMI 3.0 passes the same with fmi3EnterInitializationMode.
    fn setup_experiment(&mut self, tolerance: Option<f64>, start: f64, stop: Option<f64>)
        -> Status;
    fn enter_initialization_mode(&mut self) -> Status;
    fn exit_initialization_mode(&mut self) -> Status;
    fn terminate(&mut self) -> Status;
    fn reset(&mut self) -> Status;
    fn get_real(&mut self, vr: &[u32], out: &mut [f64]) -> Status;
    fn get_integer(&mut self, call: Call, vr: &[u32], out: &mut [i32]) -> Status;
    fn get_boolean(&mut self, vr: &[u32], out: &mut [i32]) -> Status;
    fn get_string_count(&mut self, vr: &[u32]) -> Status;
    fn set_real(&mut self, vr: &[u32], values: &[f64]) -> Status;
    fn set_integer(&mut self, call: Call, vr: &[u32], values: &[i32]) -> Status;
    /// Values 0 and 1 (fmi2False/fmi2True, FMI 3.0's false/true); others are refused.
    fn set_boolean(&mut self, vr: &[u32], values: &[i32]) -> Status;
    fn set_string_count(&mut self, vr: &[u32]) -> Status;
    /// A getter or setter of a type the model has no variables of (FMI 3.0's Float32,
    /// Int8, ..., Binary, Clock): the phase is checked, any value reference refused.
    fn no_variables(&mut self, call: Call, vr: &[u32]) -> Status;
    fn set_real_input_derivatives(&mut self, vr: &[u32], order: &[i32], values: &[f64]) -> Status;
    fn get_real_output_derivatives(&mut self, vr: &[u32], order: &[i32], out: &mut [f64])
        -> Status;
    fn do_step(&mut self, t: f64, h: f64) -> Status;
    /// fmi2GetRealStatus(fmi2LastSuccessfulTime).
    fn last_successful_time(&mut self) -> (Status, f64);
    /// fmi2GetBooleanStatus(fmi2Terminated).
    fn terminated(&mut self) -> (Status, bool);
    /// After a step, for fmi3DoStep's results: terminated, returned early, last successful time.
    fn step_result(&self) -> (bool, bool, f64);
    /// FMI 3.0: whether the master allows an early return from fmi3DoStep.
    fn allow_early_return(&mut self, allowed: bool);
    /// fmi2Get*Status is allowed after initialization only (FMI 2.0, section 4.2.4).
    fn allow_status(&mut self, call: Call) -> Status;
    // Model exchange.
    fn number_of_states(&self) -> usize;
    fn number_of_event_indicators(&self) -> usize;
    fn set_time(&mut self, t: f64) -> Status;
    fn set_continuous_states(&mut self, x: &[f64]) -> Status;
    fn get_continuous_states(&mut self, x: &mut [f64]) -> Status;
    fn get_derivatives(&mut self, dx: &mut [f64]) -> Status;
    fn get_event_indicators(&mut self, z: &mut [f64]) -> Status;
    fn get_nominals(&mut self, x: &mut [f64]) -> Status;
    fn enter_event_mode(&mut self) -> Status;
    fn new_discrete_states(&mut self) -> (Status, EventInfo);
    fn enter_continuous_time_mode(&mut self) -> Status;
    /// (status, enter event mode, terminate simulation).
    fn completed_integrator_step(&mut self) -> (Status, bool, bool);
    fn get_state(&mut self) -> Result<Box<dyn Any + Send>, Status>;
    fn set_state(&mut self, state: &(dyn Any + Send)) -> Status;
    fn update_state(&mut self, state: &mut (dyn Any + Send)) -> Status;
    fn serialize_state(&mut self, state: &(dyn Any + Send)) -> Result<Vec<u8>, Status>;
    fn deserialize_state(&mut self, bytes: &[u8]) -> Result<Box<dyn Any + Send>, Status>;
    /// Reports a refusal found outside the instance (e.g. a NULL argument in a C layer).
    fn refuse(&mut self, call: Call, message: &str) -> Status;
    /// Reports a refusal of a function of the other standard (named by the caller).
    fn refuse_as(&mut self, function: &str, message: &str) -> Status;
    /// Checks that `call` is allowed now (for the calls a C layer answers itself).
    fn allow_call(&mut self, call: Call) -> Status;
    /// After a panic was caught: the instance accepts only reset, get and free.
    fn poison(&mut self, call: Call);
}

impl<M: Model> Instance<M> {
    pub fn new(sink: LogSink, logging_on: bool, interface: Interface, standard: Standard) -> Self {
        let mut instance = Instance {
            logger: Logger {
                sink,
                enabled: [logging_on; CATEGORIES.len()],
                problems_always: standard == Standard::Fmi2,
            },
            phase: Phase::Instantiated,
            time: 0.0,
            last_successful_time: 0.0,
            interface,
            standard,
            early_return_allowed: false,
            returned_early: false,
            event_time: 0.0,
            model: M::new(),
        };
        if logging_on {
            let built = format!(
                "{}: {} ({})",
                match standard {
                    Standard::Fmi2 => "fmi2Instantiate",
                    Standard::Fmi3 => match interface {
                        Interface::CoSimulation => "fmi3InstantiateCoSimulation",
                        Interface::ModelExchange => "fmi3InstantiateModelExchange",
                    },
                },
                M::info().identifier,
                crate::BUILD_ID
            );
            instance.logger.log(Status::Ok, 0, &built);
        }
        instance
    }

    pub fn model(&self) -> &M {
        &self.model
    }

    fn name(&self, call: Call) -> &'static str {
        call.name(self.standard)
    }

    /// Logs `message` of `call` at `status` (a refusal, a failure or a warning) and returns
    /// `status`; off the hot path of every call, which only checks.
    #[cold]
    #[inline(never)]
    fn report(&mut self, status: Status, call: Call, message: &str) -> Status {
        let function = self.name(call);
        self.logger.log(
            status,
            category_of(status),
            &format!("{function}: {message}"),
        );
        status
    }

    fn event(&mut self, message: &str) {
        self.logger.log(Status::Ok, 0, message);
    }

    // The checks below are inlined into every call; a refusal formats its message only in
    // the cold `refuse_with`, so the calls that pass (all of them, in a working master)
    // carry none of the formatting.

    #[cold]
    #[inline(never)]
    fn refuse_with(&mut self, call: Call, why: std::fmt::Arguments) -> Status {
        self.report(Status::Error, call, &why.to_string())
    }

    /// Runs a call's checks and work, which stop at the first refusal or failure: its status,
    /// or Ok.
    #[inline]
    fn answer(&mut self, body: impl FnOnce(&mut Self) -> Result<(), Status>) -> Status {
        body(self).err().unwrap_or(Status::Ok)
    }

    /// Refuses a call outside the phases the standard allows it in (the table of `calls`).
    #[inline]
    fn allow(&mut self, call: Call) -> Result<(), Status> {
        if call
            .allowed_in(self.interface, self.standard)
            .contains(self.phase)
        {
            Ok(())
        } else {
            Err(self.refuse_phase(call))
        }
    }

    #[cold]
    #[inline(never)]
    fn refuse_phase(&mut self, call: Call) -> Status {
        let phase = self.phase;
        let interface = self.interface;
        let none = super::calls::Phases::of(&[]);
        let standard = self.standard;
        if call.allowed_in(Interface::CoSimulation, standard) == none
            && call.allowed_in(Interface::ModelExchange, standard) == none
        {
            return self.refuse_with(call, format_args!("not provided by this FMU"));
        }
        if call.allowed_in(interface, standard) == none {
            let what = match interface {
                Interface::CoSimulation => "a co-simulation",
                Interface::ModelExchange => "a model-exchange",
            };
            return self.refuse_with(call, format_args!("not available in {what} instance"));
        }
        self.refuse_with(call, format_args!("not allowed in state {phase:?}"))
    }

    #[inline]
    fn lookup(&mut self, call: Call, vr: u32, kind: Kind) -> Result<&'static Variable, Status> {
        match M::info().variable_of(vr, kind, self.standard == Standard::Fmi2) {
            Some(v) => Ok(v),
            None => {
                Err(self.refuse_with(call, format_args!("unknown {kind:?} value reference {vr}")))
            }
        }
    }

    #[inline]
    fn check_lengths(&mut self, call: Call, a: usize, b: usize) -> Result<(), Status> {
        if a == b {
            Ok(())
        } else {
            Err(self.refuse_with(call, format_args!("{a} value references but {b} values")))
        }
    }

    #[inline]
    fn check_count(&mut self, call: Call, n: usize, expected: usize) -> Result<(), Status> {
        if n == expected {
            Ok(())
        } else {
            Err(self.refuse_with(
                call,
                format_args!("{n} values but the model has {expected}"),
            ))
        }
    }

    #[inline]
    fn check_settable(&mut self, call: Call, v: &Variable) -> Result<(), Status> {
        if v.settable_in(self.phase) {
            Ok(())
        } else {
            let phase = self.phase;
            Err(self.refuse_with(
                call,
                format_args!(
                    "{} ({:?}, {:?}) cannot be set in state {phase:?}",
                    v.name, v.causality, v.variability
                ),
            ))
        }
    }

    /// Sets values one by one after checking all of them, so a refused call changes nothing.
    fn set_values<T: Copy + std::fmt::Debug>(
        &mut self,
        call: Call,
        kind: Kind,
        vr: &[u32],
        values: &[T],
        mut apply: impl FnMut(&mut M, u32, T) -> Result<(), String>,
    ) -> Status {
        self.answer(|this| {
            this.allow(call)?;
            this.check_lengths(call, vr.len(), values.len())?;
            for &r in vr {
                let v = this.lookup(call, r, kind)?;
                this.check_settable(call, v)?;
            }
            this.apply_all(call, vr, values, &mut apply)
        })
    }

    /// Applies checked values one by one, all or none. `apply` refuses a single value without
    /// changing the model, so only several values need a copy to fall back to.
    fn apply_all<T: Copy>(
        &mut self,
        call: Call,
        vr: &[u32],
        values: &[T],
        mut apply: impl FnMut(&mut M, u32, T) -> Result<(), String>,
    ) -> Result<(), Status> {
        if let ([r], [x]) = (vr, values) {
            return apply(&mut self.model, *r, *x)
                .map_err(|why| self.report(Status::Error, call, &why));
        }
        let mut candidate = self.model.clone();
        for (&r, &x) in vr.iter().zip(values) {
            if let Err(why) = apply(&mut candidate, r, x) {
                return Err(self.report(Status::Error, call, &why));
            }
        }
        self.model = candidate;
        Ok(())
    }

    fn get_values<T>(
        &mut self,
        call: Call,
        kind: Kind,
        vr: &[u32],
        out: &mut [T],
        mut read: impl FnMut(&mut M, &Variable, f64) -> T,
    ) -> Status {
        self.answer(|this| {
            this.allow(call)?;
            this.check_lengths(call, vr.len(), out.len())?;
            for &r in vr {
                this.lookup(call, r, kind)?;
            }
            let time = this.time;
            let fmi2 = this.standard == Standard::Fmi2;
            for (&r, slot) in vr.iter().zip(out.iter_mut()) {
                let v = M::info()
                    .variable_of(r, kind, fmi2)
                    .expect("looked up above");
                *slot = read(&mut this.model, v, time);
            }
            Ok(())
        })
    }

    #[inline]
    fn check_order(&mut self, call: Call, order: &[i32]) -> Result<(), Status> {
        match order.iter().find(|&&o| o != 1) {
            Some(o) => Err(self.refuse_with(
                call,
                format_args!("derivative order {o} is not supported (only 1)"),
            )),
            None => Ok(()),
        }
    }

    /// Says why a step from `t` over `h` is refused (its checks pass in every working master).
    #[cold]
    #[inline(never)]
    fn refuse_step(&mut self, t: f64, h: f64) -> Status {
        let why = if !(h > 0.0) || !h.is_finite() {
            format!("communicationStepSize = {h} must be positive and finite")
        } else if !((t - self.time).abs() <= 1e-9 * (1.0 + self.time.abs())) {
            format!(
                "currentCommunicationPoint = {t} is not the current time {}",
                self.time
            )
        } else {
            format!(
                "communicationStepSize = {h:e} is below the resolution of the time {:e}: t + h == t",
                self.time
            )
        };
        self.report(Status::Error, Call::DoStep, &why)
    }

    fn snapshot(&self) -> Snapshot<M> {
        Snapshot {
            model: self.model.clone(),
            phase: self.phase,
            time: self.time,
            interface: self.interface,
            event_time: self.event_time,
        }
    }

    fn downcast<'a>(
        &mut self,
        call: Call,
        state: &'a (dyn Any + Send),
    ) -> Result<&'a Snapshot<M>, Status> {
        state.downcast_ref::<Snapshot<M>>().ok_or_else(|| {
            self.report(
                Status::Error,
                call,
                &format!(
                    "the FMU state was not made by a {} instance",
                    M::info().identifier
                ),
            )
        })
    }

    /// Reads a vector of the model (states, derivatives, ...) after the phase and length checks.
    fn read_vector(
        &mut self,
        call: Call,
        out: &mut [f64],
        expected: usize,
        read: impl FnOnce(&mut M, &mut [f64]) -> Result<(), String>,
    ) -> Status {
        self.answer(|this| {
            this.allow(call)?;
            this.check_count(call, out.len(), expected)?;
            read(&mut this.model, out).map_err(|why| this.report(Status::Error, call, &why))?;
            match out.iter().position(|x| !x.is_finite()) {
                Some(i) => Err(this.refuse_with(
                    call,
                    format_args!(
                        "entry {i} is {}: the state has left the model's domain",
                        out[i]
                    ),
                )),
                None => Ok(()),
            }
        })
    }

    /// Whether an FMI 3.0 call names an input-derivative variable (`der(l_MT)`, ...).
    #[inline]
    fn names_input_derivative(&self, vr: &[u32]) -> bool {
        self.standard == Standard::Fmi3
            && !M::info().input_derivatives.is_empty()
            && vr.iter().any(|&r| M::info().derivative_of(r).is_some())
    }

    /// fmi3GetFloat64 with input derivatives among the value references.
    #[cold]
    fn get_reals_with_input_derivatives(&mut self, vr: &[u32], out: &mut [f64]) -> Status {
        const C: Call = Call::GetReal;
        self.answer(|this| {
            this.allow(C)?;
            this.check_lengths(C, vr.len(), out.len())?;
            for &r in vr {
                if M::info().derivative_of(r).is_none() {
                    this.lookup(C, r, Kind::Real)?;
                }
            }
            let time = this.time;
            for (&r, slot) in vr.iter().zip(out.iter_mut()) {
                *slot = match M::info().derivative_of(r) {
                    Some(input) => this.model.input_derivative(input),
                    None => match M::info().variable(r, Kind::Real) {
                        Some(v) if v.causality == Causality::Independent => time,
                        _ => this.model.get_real(r),
                    },
                };
            }
            Ok(())
        })
    }

    /// fmi3SetFloat64 with input derivatives among the value references: each derivative
    /// is set where its input may be set, as fmi2SetRealInputDerivatives would set it.
    #[cold]
    fn set_reals_with_input_derivatives(&mut self, vr: &[u32], values: &[f64]) -> Status {
        const C: Call = Call::SetReal;
        self.answer(|this| {
            this.allow(C)?;
            this.check_lengths(C, vr.len(), values.len())?;
            for &r in vr {
                let target = M::info().derivative_of(r).unwrap_or(r);
                let v = this.lookup(C, target, Kind::Real)?;
                this.check_settable(C, v)?;
            }
            this.apply_all(C, vr, values, |m, r, x| match M::info().derivative_of(r) {
                Some(input) => m.set_input_derivative(input, x),
                None => m.set_real(r, x),
            })
        })
    }

    /// A setter naming continuous states in continuous-time mode (FMI 2.0 §3.2.3 condition 5,
    /// FMI 3.0 §3.2.1 allow it): each state is set as fmi2SetContinuousStates would set it,
    /// the others kept; the rest like any input.
    #[cold]
    fn set_reals_with_states(&mut self, vr: &[u32], values: &[f64]) -> Status {
        const C: Call = Call::SetReal;
        self.answer(|this| {
            this.allow(C)?;
            this.check_lengths(C, vr.len(), values.len())?;
            let info = M::info();
            for (&r, &x) in vr.iter().zip(values) {
                let v = this.lookup(C, r, Kind::Real)?;
                if !info.states.contains(&r) {
                    this.check_settable(C, v)?;
                } else if !x.is_finite() {
                    return Err(this.refuse_with(
                        C,
                        format_args!("{} = {x} is not finite; the state is kept", v.name),
                    ));
                }
            }
            let n = info.states.len();
            this.apply_all(C, vr, values, |m, r, x| {
                match info.states.iter().position(|&s| s == r) {
                    Some(i) => {
                        let mut states = vec![0.0; n];
                        m.continuous_states(&mut states);
                        states[i] = x;
                        m.set_continuous_states(&states)
                    }
                    None => m.set_real(r, x),
                }
            })
        })
    }

    /// Ends initialization in the phase the interface continues in.
    fn initialized_phase(&self) -> Phase {
        match self.interface {
            Interface::CoSimulation => Phase::StepMode,
            Interface::ModelExchange => Phase::EventMode,
        }
    }
}

impl<M: Model> Component for Instance<M> {
    fn interface(&self) -> Interface {
        self.interface
    }

    fn standard(&self) -> Standard {
        self.standard
    }

    fn logs_errors(&self) -> bool {
        self.logger.logs(Status::Error, category_of(Status::Error))
    }

    fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Status {
        const C: Call = Call::SetDebugLogging;
        if let Err(s) = self.allow(C) {
            return s;
        }
        if categories.is_empty() {
            self.logger.enabled = [on; CATEGORIES.len()];
            return Status::Ok;
        }
        let mut enabled = self.logger.enabled;
        for c in categories {
            match CATEGORIES.iter().position(|k| k == c) {
                Some(i) => enabled[i] = on,
                None => return self.report(Status::Error, C, &format!("unknown log category {c:?}")),
            }
        }
        self.logger.enabled = enabled;
        Status::Ok
    }

    fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Status {
        // FMI 3.0 passes the experiment to fmi3EnterInitializationMode.
        let c = match self.standard {
            Standard::Fmi2 => Call::SetupExperiment,
            Standard::Fmi3 => Call::EnterInitializationMode,
        };
        if let Err(s) = self.allow(c) {
            return s;
        }
        if !start.is_finite() {
            return self.report(
                Status::Error,
                c,
                &format!("startTime = {start} is not finite"),
            );
        }
        if let Some(stop) = stop {
            if !(stop >= start) {
                return self.report(
                    Status::Error,
                    c,
                    &format!("stopTime = {stop} is before startTime = {start}"),
                );
            }
        }
        if let Some(tol) = tolerance {
            if let Err(why) = self.model.set_tolerance(tol) {
                return self.report(Status::Error, c, &why);
            }
        }
        self.time = start;
        self.last_successful_time = start;
        Status::Ok
    }

    fn enter_initialization_mode(&mut self) -> Status {
        match self.allow(Call::EnterInitializationMode) {
            Ok(()) => {
                self.phase = Phase::InitializationMode;
                Status::Ok
            }
            Err(s) => s,
        }
    }

    fn exit_initialization_mode(&mut self) -> Status {
        const C: Call = Call::ExitInitializationMode;
        if let Err(s) = self.allow(C) {
            return s;
        }
        let mut candidate = self.model.clone();
        let exited = candidate
            .exit_initialization(self.interface)
            .and_then(|()| match candidate.non_finite_output() {
                Some(bad) => Err(format!("the start values and parameters give {bad}")),
                None => Ok(()),
            });
        match exited {
            Ok(()) => {
                self.model = candidate;
                self.phase = self.initialized_phase();
                self.event_time = self.time;
                self.event(&format!("initialized at t = {}", self.time));
                Status::Ok
            }
            Err(why) => self.report(Status::Error, C, &why),
        }
    }

    fn terminate(&mut self) -> Status {
        match self.allow(Call::Terminate) {
            Ok(()) => {
                self.phase = Phase::Terminated;
                Status::Ok
            }
            Err(s) => s,
        }
    }

    fn reset(&mut self) -> Status {
        self.model = M::new();
        self.phase = Phase::Instantiated;
        self.time = 0.0;
        self.last_successful_time = 0.0;
        self.event_time = 0.0;
        self.returned_early = false;
        Status::Ok
    }

    fn get_real(&mut self, vr: &[u32], out: &mut [f64]) -> Status {
        if self.names_input_derivative(vr) {
            return self.get_reals_with_input_derivatives(vr, out);
        }
        self.get_values(Call::GetReal, Kind::Real, vr, out, |m, v, time| {
            if v.causality == Causality::Independent {
                time
            } else {
                m.get_real(v.vr)
            }
        })
    }

    fn get_integer(&mut self, call: Call, vr: &[u32], out: &mut [i32]) -> Status {
        let kind = integer_kind(call);
        self.get_values(call, kind, vr, out, |m, v, _| m.get_integer(v.vr))
    }

    fn get_boolean(&mut self, vr: &[u32], out: &mut [i32]) -> Status {
        self.get_values(Call::GetBoolean, Kind::Boolean, vr, out, |m, v, _| {
            m.get_boolean(v.vr) as i32
        })
    }

    fn get_string_count(&mut self, vr: &[u32]) -> Status {
        let mut none: Vec<()> = vr.iter().map(|_| ()).collect();
        self.get_values(Call::GetString, Kind::String, vr, &mut none, |_, _, _| ())
    }

    fn set_real(&mut self, vr: &[u32], values: &[f64]) -> Status {
        if self.names_input_derivative(vr) {
            return self.set_reals_with_input_derivatives(vr, values);
        }
        if self.phase == Phase::ContinuousTimeMode
            && vr.iter().any(|r| M::info().states.contains(r))
        {
            return self.set_reals_with_states(vr, values);
        }
        self.set_values(Call::SetReal, Kind::Real, vr, values, |m, r, x| {
            m.set_real(r, x)
        })
    }

    fn set_integer(&mut self, call: Call, vr: &[u32], values: &[i32]) -> Status {
        let kind = integer_kind(call);
        self.set_values(call, kind, vr, values, |m, r, x| m.set_integer(r, x))
    }

    fn no_variables(&mut self, call: Call, vr: &[u32]) -> Status {
        self.answer(|this| {
            this.allow(call)?;
            match vr.first() {
                Some(r) => Err(this.refuse_with(
                    call,
                    format_args!(
                        "unknown value reference {r}: the model has no variable of this type"
                    ),
                )),
                None => Ok(()),
            }
        })
    }

    fn set_boolean(&mut self, vr: &[u32], values: &[i32]) -> Status {
        let (no, yes) = match self.standard {
            Standard::Fmi2 => ("fmi2False", "fmi2True"),
            Standard::Fmi3 => ("fmi3False", "fmi3True"),
        };
        self.set_values(
            Call::SetBoolean,
            Kind::Boolean,
            vr,
            values,
            |m, r, x| match x {
                0 | 1 => m.set_boolean(r, x == 1),
                _ => Err(format!(
                    "{} = {x} is neither {no} (0) nor {yes} (1)",
                    M::info().variable(r, Kind::Boolean).map_or("?", |v| v.name)
                )),
            },
        )
    }

    fn set_string_count(&mut self, vr: &[u32]) -> Status {
        let none: Vec<()> = vr.iter().map(|_| ()).collect();
        self.set_values(Call::SetString, Kind::String, vr, &none, |_, r, _| {
            Err(format!("no String {r}"))
        })
    }

    fn set_real_input_derivatives(&mut self, vr: &[u32], order: &[i32], values: &[f64]) -> Status {
        const C: Call = Call::SetInputDerivatives;
        self.answer(|this| {
            this.allow(C)?;
            this.check_lengths(C, vr.len(), values.len())?;
            this.check_lengths(C, vr.len(), order.len())?;
            this.check_order(C, order)?;
            for &r in vr {
                let v = this.lookup(C, r, Kind::Real)?;
                if v.causality != Causality::Input {
                    return Err(this.refuse_with(C, format_args!("{} is not an input", v.name)));
                }
            }
            this.apply_all(C, vr, values, |m, r, x| m.set_input_derivative(r, x))
        })
    }

    fn get_real_output_derivatives(
        &mut self,
        vr: &[u32],
        order: &[i32],
        out: &mut [f64],
    ) -> Status {
        const C: Call = Call::GetOutputDerivatives;
        self.answer(|this| {
            this.allow(C)?;
            this.check_lengths(C, vr.len(), out.len())?;
            this.check_lengths(C, vr.len(), order.len())?;
            this.check_order(C, order)?;
            for &r in vr {
                this.lookup(C, r, Kind::Real)?;
            }
            for (&r, slot) in vr.iter().zip(out.iter_mut()) {
                match this.model.output_derivative(r) {
                    Ok(d) if d.is_finite() => *slot = d,
                    Ok(d) => {
                        return Err(this.refuse_with(
                            C,
                            format_args!(
                                "the derivative of value reference {r} is {d}: an input derivative is too large"
                            ),
                        ))
                    }
                    Err(why) => return Err(this.report(Status::Error, C, &why)),
                }
            }
            Ok(())
        })
    }

    fn do_step(&mut self, t: f64, h: f64) -> Status {
        const C: Call = Call::DoStep;
        if let Err(s) = self.allow(C) {
            return s;
        }
        // The master's time is the instance's (to rounding), the step positive, finite and
        // large enough to move the time.
        let positive = h > 0.0 && h.is_finite();
        let now = (t - self.time).abs() <= 1e-9 * (1.0 + self.time.abs());
        if !(positive && now && self.time + h != self.time) {
            return self.refuse_step(t, h);
        }
        // A model is unchanged by a step that fails and discards one that would end with a
        // non-finite output (the contract of Model::do_step).
        self.returned_early = false;
        let fmi3 = self.standard == Standard::Fmi3;
        match self.model.do_step(self.time, h) {
            Ok(warning) => {
                // The model stepped from the layer's time, not the master's (they agree to
                // the tolerance of the check above), so both clocks stay the same.
                self.time += h;
                self.last_successful_time = self.time;
                match warning {
                    Some(w) => self.report(Status::Warning, C, &w),
                    None => Status::Ok,
                }
            }
            // FMI 2.0 enters "step failed"; after fmi3Discard the state is as before the
            // call and the master may go on, e.g. with a shorter step (FMI 3.0 §4.2.1).
            Err(StepError::Discard(why)) => {
                if !fmi3 {
                    self.phase = Phase::StepDiscarded;
                }
                self.report(Status::Discard, C, &why)
            }
            Err(StepError::Error(why)) => self.report(Status::Error, C, &why),
            // The model ended the simulation inside the step, at `at`. FMI 2.0: fmi2Discard
            // with fmi2Terminated (§4.2.3); FMI 3.0: fmi3OK with terminateSimulation, and an
            // early return where the master allows it (§4.2.1).
            Err(StepError::Ended { at, why }) => {
                self.time = at;
                self.last_successful_time = at;
                if fmi3 {
                    self.returned_early = self.early_return_allowed;
                    self.event(&format!("{}: {why}", self.name(C)));
                    Status::Ok
                } else {
                    self.phase = Phase::StepDiscarded;
                    self.report(Status::Discard, C, &why)
                }
            }
        }
    }

    fn last_successful_time(&mut self) -> (Status, f64) {
        match self.allow_status(Call::GetRealStatus) {
            Status::Ok => (Status::Ok, self.last_successful_time),
            s => (s, f64::NAN),
        }
    }

    fn terminated(&mut self) -> (Status, bool) {
        match self.allow_status(Call::GetBooleanStatus) {
            Status::Ok => (Status::Ok, self.model.terminated()),
            s => (s, false),
        }
    }

    fn step_result(&self) -> (bool, bool, f64) {
        (
            self.model.terminated(),
            self.returned_early,
            self.last_successful_time,
        )
    }

    fn allow_early_return(&mut self, allowed: bool) {
        self.early_return_allowed = allowed;
    }

    fn allow_status(&mut self, call: Call) -> Status {
        self.answer(|this| this.allow(call))
    }

    fn number_of_states(&self) -> usize {
        M::info().states.len()
    }

    fn number_of_event_indicators(&self) -> usize {
        M::info().event_indicators.len()
    }

    fn set_time(&mut self, t: f64) -> Status {
        const C: Call = Call::SetTime;
        if let Err(s) = self.allow(C) {
            return s;
        }
        if !t.is_finite() {
            return self.refuse_with(C, format_args!("time = {t} is not finite"));
        }
        if self.standard == Standard::Fmi3 && t < self.event_time {
            let since = self.event_time;
            return self.refuse_with(
                C,
                format_args!("time = {t} is before the start or the last event, t = {since}"),
            );
        }
        self.time = t;
        self.last_successful_time = t;
        Status::Ok
    }

    fn set_continuous_states(&mut self, x: &[f64]) -> Status {
        const C: Call = Call::SetContinuousStates;
        self.answer(|this| {
            this.allow(C)?;
            this.check_count(C, x.len(), M::info().states.len())?;
            if let Some(i) = x.iter().position(|v| !v.is_finite()) {
                let name = M::info()
                    .variable(M::info().states[i], Kind::Real)
                    .map_or("?", |v| v.name);
                return Err(this.refuse_with(
                    C,
                    format_args!("{name} = {} is not finite; the state is kept", x[i]),
                ));
            }
            this.model
                .set_continuous_states(x)
                .map_err(|why| this.report(Status::Error, C, &format!("{why}; the state is kept")))
        })
    }

    fn get_continuous_states(&mut self, x: &mut [f64]) -> Status {
        let n = M::info().states.len();
        self.read_vector(Call::GetContinuousStates, x, n, |m, x| {
            m.continuous_states(x);
            Ok(())
        })
    }

    fn get_derivatives(&mut self, dx: &mut [f64]) -> Status {
        let n = M::info().states.len();
        self.read_vector(Call::GetDerivatives, dx, n, |m, dx| m.derivatives(dx))
    }

    fn get_event_indicators(&mut self, z: &mut [f64]) -> Status {
        let n = M::info().event_indicators.len();
        self.read_vector(Call::GetEventIndicators, z, n, |m, z| {
            m.event_indicators(z);
            Ok(())
        })
    }

    fn get_nominals(&mut self, x: &mut [f64]) -> Status {
        let n = M::info().states.len();
        self.read_vector(Call::GetNominals, x, n, |m, x| {
            m.nominals(x);
            Ok(())
        })
    }

    fn enter_event_mode(&mut self) -> Status {
        match self.allow(Call::EnterEventMode) {
            Ok(()) => {
                self.phase = Phase::EventMode;
                self.event_time = self.time;
                Status::Ok
            }
            Err(s) => s,
        }
    }

    fn new_discrete_states(&mut self) -> (Status, EventInfo) {
        const C: Call = Call::NewDiscreteStates;
        if let Err(s) = self.allow(C) {
            return (s, EventInfo::default());
        }
        let was_terminated = self.model.terminated();
        match self.model.update_discrete_states() {
            Ok(outcome) => {
                let info = EventInfo {
                    terminate_simulation: outcome.terminate.is_some() || self.model.terminated(),
                    values_of_continuous_states_changed: false,
                };
                if let Some(why) = outcome.terminate.filter(|_| !was_terminated) {
                    self.event(&format!("t = {}: {why}", self.time));
                }
                let status = match outcome.warning {
                    Some(w) => self.report(Status::Warning, C, &w),
                    None => Status::Ok,
                };
                (status, info)
            }
            Err(why) => (self.report(Status::Error, C, &why), EventInfo::default()),
        }
    }

    fn enter_continuous_time_mode(&mut self) -> Status {
        match self.allow(Call::EnterContinuousTimeMode) {
            Ok(()) => {
                self.phase = Phase::ContinuousTimeMode;
                Status::Ok
            }
            Err(s) => s,
        }
    }

    fn completed_integrator_step(&mut self) -> (Status, bool, bool) {
        match self.allow(Call::CompletedIntegratorStep) {
            Ok(()) => (Status::Ok, false, self.model.terminated()),
            Err(s) => (s, false, false),
        }
    }

    fn get_state(&mut self) -> Result<Box<dyn Any + Send>, Status> {
        self.allow(Call::GetFmuState)?;
        Ok(Box::new(self.snapshot()))
    }

    fn set_state(&mut self, state: &(dyn Any + Send)) -> Status {
        const C: Call = Call::SetFmuState;
        self.answer(|this| {
            this.allow(C)?;
            let s = this.downcast(C, state)?.clone();
            if s.interface != this.interface {
                let (theirs, ours) = (s.interface, this.interface);
                return Err(this.refuse_with(
                    C,
                    format_args!(
                        "the FMU state is of a {theirs:?} instance, this is a {ours:?} one"
                    ),
                ));
            }
            this.model = s.model;
            this.phase = s.phase;
            this.time = s.time;
            this.last_successful_time = s.time;
            this.event_time = s.event_time;
            Ok(())
        })
    }

    fn update_state(&mut self, state: &mut (dyn Any + Send)) -> Status {
        const C: Call = Call::GetFmuState;
        if let Err(s) = self.allow(C) {
            return s;
        }
        let snapshot = self.snapshot();
        match state.downcast_mut::<Snapshot<M>>() {
            Some(s) => {
                *s = snapshot;
                Status::Ok
            }
            None => self.report(
                Status::Error,
                C,
                "the FMU state to update belongs to another model",
            ),
        }
    }

    fn serialize_state(&mut self, state: &(dyn Any + Send)) -> Result<Vec<u8>, Status> {
        self.allow(Call::SerializeFmuState)?;
        let s = self.downcast(Call::SerializeFmuState, state)?;
        let mut w = state::Writer::new(M::info());
        w.put_u8(s.phase.code());
        w.put_u8(s.interface as u8);
        w.put_f64(s.event_time);
        w.put_f64(s.time);
        s.model.write_state(&mut w);
        Ok(w.finish())
    }

    fn deserialize_state(&mut self, bytes: &[u8]) -> Result<Box<dyn Any + Send>, Status> {
        const C: Call = Call::DeserializeFmuState;
        self.allow(C)?;
        let parsed = (|| {
            let mut r = state::Reader::open(M::info(), bytes)?;
            let code = r.get_u8()?;
            let phase = Phase::from_code(code)
                .ok_or_else(|| format!("unknown instance state code {code}"))?;
            let interface = match r.get_u8()? {
                0 => Interface::CoSimulation,
                1 => Interface::ModelExchange,
                other => return Err(format!("unknown interface code {other}")),
            };
            if !super::calls::phases_of(interface).contains(phase) {
                return Err(format!("a {interface:?} instance has no state {phase:?}"));
            }
            let event_time = r.get_f64()?;
            let time = r.get_f64()?;
            if !time.is_finite() || !(event_time <= time) {
                return Err(format!(
                    "the serialized FMU state holds the time {time} (last event {event_time})"
                ));
            }
            let mut model = M::new();
            model.read_state(&mut r)?;
            r.end()?;
            if !matches!(phase, Phase::Instantiated | Phase::InitializationMode) {
                if let Some(bad) = model.non_finite_output() {
                    return Err(format!("the serialized FMU state gives {bad}"));
                }
            }
            Ok::<_, String>(Snapshot {
                model,
                phase,
                time,
                interface,
                event_time,
            })
        })();
        match parsed {
            Ok(s) => Ok(Box::new(s)),
            Err(why) => Err(self.report(Status::Error, C, &why)),
        }
    }

    fn refuse(&mut self, call: Call, message: &str) -> Status {
        self.report(Status::Error, call, message)
    }

    fn refuse_as(&mut self, function: &str, message: &str) -> Status {
        self.logger.log(
            Status::Error,
            category_of(Status::Error),
            &format!("{function}: {message}"),
        );
        Status::Error
    }

    fn allow_call(&mut self, call: Call) -> Status {
        self.answer(|this| this.allow(call))
    }

    fn poison(&mut self, call: Call) {
        self.phase = Phase::Error;
        let reset = match self.standard {
            Standard::Fmi2 => "call fmi2Reset or fmi2FreeInstance",
            Standard::Fmi3 => "call fmi3Reset or fmi3FreeInstance",
        };
        self.report(
            Status::Error,
            call,
            &format!("internal error (caught panic); {reset}"),
        );
    }
}
