//! The trait the C ABIs call, [`Component`]: an FMU instance with its model type erased, so
//! one library serves every model, for both standards and both interfaces. Its parts, by the
//! calls they serve: [`Values`], [`CoSimulation`], [`ModelExchange`], [`FmuStates`],
//! [`Jacobians`].

use super::calls::{Call, Interface, Standard};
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

/// What fmi2NewDiscreteStates / fmi3UpdateDiscreteStates report.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EventInfo {
    pub terminate_simulation: bool,
    pub values_of_continuous_states_changed: bool,
}

/// An FMU instance with its model type erased: its life cycle, logging and refusals, and
/// through its parts every other call.
pub trait Component: Values + CoSimulation + ModelExchange + FmuStates + Jacobians + Send {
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
    /// Reports a refusal found outside the instance (e.g. a NULL argument in a C layer).
    fn refuse(&mut self, call: Call, message: &str) -> Status;
    /// Reports a refusal of a function of the other standard (named by the caller).
    fn refuse_as(&mut self, function: &str, message: &str) -> Status;
    /// Checks that `call` is allowed now (for the calls a C layer answers itself).
    fn allow_call(&mut self, call: Call) -> Status;
    /// After a panic was caught: the instance accepts only reset, get and free.
    fn poison(&mut self, call: Call);
}

/// The getters and setters of variable values.
pub trait Values {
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
}

/// Co-simulation: steps, input and output derivatives, step status.
pub trait CoSimulation {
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
}

/// Model exchange: time, continuous states, derivatives, event indicators and events.
pub trait ModelExchange {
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
}

/// FMU states: taking, restoring and serializing snapshots of the instance.
pub trait FmuStates {
    fn get_state(&mut self) -> Result<Box<dyn Any + Send>, Status>;
    fn set_state(&mut self, state: &(dyn Any + Send)) -> Status;
    fn update_state(&mut self, state: &mut (dyn Any + Send)) -> Status;
    fn serialize_state(&mut self, state: &(dyn Any + Send)) -> Result<Vec<u8>, Status>;
    fn deserialize_state(&mut self, bytes: &[u8]) -> Result<Box<dyn Any + Send>, Status>;
}

/// Directional and adjoint derivatives: products of the model's Jacobian ∂unknowns/∂knowns.
pub trait Jacobians {
    /// `out[i]` = Σ_j ∂unknowns[i]/∂knowns[j] · seed[j] (fmi2/fmi3GetDirectionalDerivative);
    /// `seed` has one entry per known, `out` one per unknown.
    fn directional_derivative(
        &mut self,
        call: Call,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        out: &mut [f64],
    ) -> Status;
    /// `out[j]` = Σ_i seed[i] · ∂unknowns[i]/∂knowns[j] (fmi3GetAdjointDerivative); `seed`
    /// has one entry per unknown, `out` one per known.
    fn adjoint_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        out: &mut [f64],
    ) -> Status;
}
