//! One FMU instance, [`Instance`]: the state machine around a [`Model`] and its argument
//! checks, for FMI 2.0 and 3.0, co-simulation and model exchange. Safe Rust: the C ABIs
//! live in `crate::ffi`. The layer knows nothing of muscles. This file holds the instance,
//! its logger, the checks every call shares and the life cycle; the other calls are in
//! `values`, `co_simulation`, `model_exchange` and `fmu_state`.

mod co_simulation;
mod derivatives;
mod fmu_state;
mod model_exchange;
mod values;

use super::component::{
    CoSimulation, Component, EventInfo, FmuStates, ModelExchange, Status, Values,
};
use super::model::{Model, StepError};

use super::calls::{Call, Interface, Phase, Standard};
use super::variables::{Kind, Variable};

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
    /// Which value references a derivative request may name, as bit sets.
    jacobian_roles: derivatives::Roles,
    model: M,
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
            jacobian_roles: derivatives::Roles::of::<M>(interface, standard),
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
        match phase.way_out(standard) {
            Some(way) => {
                self.refuse_with(call, format_args!("not allowed in state {phase:?}: {way}"))
            }
            None => self.refuse_with(call, format_args!("not allowed in state {phase:?}")),
        }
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
                None => {
                    return self.report(Status::Error, C, &format!("unknown log category {c:?}"))
                }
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
