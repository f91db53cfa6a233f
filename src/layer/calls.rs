//! The states an instance moves through and which call each state allows: one table, a set
//! of phases per call and interface type, for both standards (as Reference-FMUs'
//! `MASK_fmi2*`/`MASK_fmi3*`). The layer asks [`Call::allowed`]; the C ABIs name a call by
//! [`Call::name`], never by a string of their own.

/// Where in the state machine an instance is: the union of FMI 2.0's and FMI 3.0's states
/// for co-simulation and model exchange (FMI 2.0 "step complete" is FMI 3.0's Step Mode,
/// "step failed" its Step Discarded).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    Instantiated,
    InitializationMode,
    /// Model exchange: discrete states are updated here.
    EventMode,
    /// Model exchange: the master integrates the continuous states.
    ContinuousTimeMode,
    /// Co-simulation between steps.
    StepMode,
    /// After a step returned Discard: outputs may be read, the step may not be retried.
    StepDiscarded,
    Terminated,
    /// After an internal failure: only get, reset and free are allowed.
    Error,
}

impl Phase {
    pub const ALL: [Phase; 8] = [
        Phase::Instantiated,
        Phase::InitializationMode,
        Phase::EventMode,
        Phase::ContinuousTimeMode,
        Phase::StepMode,
        Phase::StepDiscarded,
        Phase::Terminated,
        Phase::Error,
    ];
    /// The phase as one bit of a set of phases ([`Phases`]).
    pub const fn bit(self) -> u16 {
        1 << self as u16
    }
    /// The code of the phase in a serialized state.
    pub fn code(self) -> u8 {
        self as u8
    }
    pub fn from_code(code: u8) -> Option<Phase> {
        Phase::ALL.get(code as usize).copied()
    }
    /// What leads on from a phase a master may not know how to leave, for a refusal there to
    /// name. After FMI 2.0's fmi2Discard (§4.2.3, state "stepFailed") no input and no step is
    /// taken until an FMU state is restored or the instance reset; FMI 3.0 stays in Step Mode
    /// after fmi3Discard (§4.2.1) and never enters this phase.
    pub fn way_out(self, standard: Standard) -> Option<String> {
        match self {
            Phase::StepDiscarded => Some(format!(
                "after a discarded step only {} (back to an FMU state got before the step) or \
                 {} (back to instantiated) goes on, {} ends the run; outputs can still be read",
                Call::SetFmuState.name(standard),
                Call::Reset.name(standard),
                Call::Terminate.name(standard),
            )),
            _ => None,
        }
    }
}

/// FMI 2.0 or FMI 3.0: which names the messages use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Standard {
    Fmi2,
    Fmi3,
}

/// Co-simulation (the FMU integrates) or model exchange (the master does); the codes are
/// those of the serialized state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interface {
    CoSimulation = 0,
    ModelExchange = 1,
}

/// A set of phases.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Phases(u16);

impl Phases {
    pub const fn of(phases: &[Phase]) -> Phases {
        let mut bits = 0;
        let mut i = 0;
        while i < phases.len() {
            bits |= phases[i].bit();
            i += 1;
        }
        Phases(bits)
    }
    pub const fn contains(self, phase: Phase) -> bool {
        self.0 & phase.bit() != 0
    }
    const NONE: Phases = Phases(0);
}

use Phase::*;

/// FMI 2.0 §2.1.3: after an error a master may restore an earlier FMU state.
const ANY: Phases = ANY_BUT_ERROR.or(Phases::of(&[Error]));
const ANY_BUT_ERROR: Phases = Phases::of(&[
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    StepMode,
    StepDiscarded,
    Terminated,
]);
/// Where values can be read: from initialization on, also after an error (FMI 2.0, 4.2.4).
const READABLE: Phases = Phases::of(&[
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    StepMode,
    StepDiscarded,
    Terminated,
    Error,
]);
/// Where a setter may be called at all; which variable it may set is `Variable::settable_in`.
const SETTABLE: Phases = Phases::of(&[
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    StepMode,
]);
const INITIALIZED_CS: Phases = Phases::of(&[StepMode, StepDiscarded, Terminated]);
/// Directional and adjoint derivatives: wherever the unknowns have values (FMI 2.0, section
/// 3.2.3 and 4.2.4's tables; FMI 3.0, section 2.3).
const DERIVATIVES_CS: Phases = Phases::of(&[
    InitializationMode,
    StepMode,
    StepDiscarded,
    Terminated,
    Error,
]);
const DERIVATIVES_ME: Phases = Phases::of(&[
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    Terminated,
    Error,
]);
const ME_EVALUATE: Phases = Phases::of(&[EventMode, ContinuousTimeMode, Terminated, Error]);

macro_rules! calls {
    ($($call:ident: $fmi2:literal, $fmi3:literal, cs = $cs:expr, me = $me:expr;)*) => {
        /// Every call of the FMI layer.
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub enum Call { $($call),* }

        impl Call {
            /// Every call, in declaration order (`Call::X as usize` is its index).
            pub const ALL: &'static [Call] = &[$(Call::$call),*];

            /// The C function's name in `standard` ("" where that standard has none).
            pub const fn name(self, standard: Standard) -> &'static str {
                match (self, standard) {
                    $((Call::$call, Standard::Fmi2) => $fmi2,
                      (Call::$call, Standard::Fmi3) => $fmi3,)*
                }
            }
            /// The phases the call is allowed in, for an instance of `interface`.
            pub const fn allowed(self, interface: Interface) -> Phases {
                match (self, interface) {
                    $((Call::$call, Interface::CoSimulation) => $cs,
                      (Call::$call, Interface::ModelExchange) => $me,)*
                }
            }
        }
    };
}

calls! {
    SetDebugLogging: "fmi2SetDebugLogging", "fmi3SetDebugLogging", cs = ANY, me = ANY;
    SetupExperiment: "fmi2SetupExperiment", "", cs = Phases::of(&[Instantiated]), me = Phases::of(&[Instantiated]);
    EnterInitializationMode: "fmi2EnterInitializationMode", "fmi3EnterInitializationMode", cs = Phases::of(&[Instantiated]), me = Phases::of(&[Instantiated]);
    ExitInitializationMode: "fmi2ExitInitializationMode", "fmi3ExitInitializationMode", cs = Phases::of(&[InitializationMode]), me = Phases::of(&[InitializationMode]);
    Terminate: "fmi2Terminate", "fmi3Terminate", cs = Phases::of(&[StepMode, StepDiscarded]), me = Phases::of(&[EventMode, ContinuousTimeMode]);
    Reset: "fmi2Reset", "fmi3Reset", cs = Phases::of(&[Instantiated, InitializationMode, StepMode, StepDiscarded, Terminated, Error]), me = Phases::of(&[Instantiated, InitializationMode, EventMode, ContinuousTimeMode, Terminated, Error]);
    GetReal: "fmi2GetReal", "fmi3GetFloat64", cs = READABLE, me = READABLE;
    GetInteger: "fmi2GetInteger", "fmi3GetInt32", cs = READABLE, me = READABLE;
    GetEnumeration: "fmi2GetInteger", "fmi3GetInt64", cs = READABLE, me = READABLE;
    GetBoolean: "fmi2GetBoolean", "fmi3GetBoolean", cs = READABLE, me = READABLE;
    GetString: "fmi2GetString", "fmi3GetString", cs = READABLE, me = READABLE;
    SetReal: "fmi2SetReal", "fmi3SetFloat64", cs = SETTABLE, me = SETTABLE;
    SetInteger: "fmi2SetInteger", "fmi3SetInt32", cs = SETTABLE, me = SETTABLE;
    SetEnumeration: "fmi2SetInteger", "fmi3SetInt64", cs = SETTABLE, me = SETTABLE;
    SetBoolean: "fmi2SetBoolean", "fmi3SetBoolean", cs = SETTABLE, me = SETTABLE;
    SetString: "fmi2SetString", "fmi3SetString", cs = SETTABLE, me = SETTABLE;
    GetFloat32: "", "fmi3GetFloat32", cs = READABLE, me = READABLE;
    SetFloat32: "", "fmi3SetFloat32", cs = SETTABLE, me = SETTABLE;
    GetInt8: "", "fmi3GetInt8", cs = READABLE, me = READABLE;
    SetInt8: "", "fmi3SetInt8", cs = SETTABLE, me = SETTABLE;
    GetUInt8: "", "fmi3GetUInt8", cs = READABLE, me = READABLE;
    SetUInt8: "", "fmi3SetUInt8", cs = SETTABLE, me = SETTABLE;
    GetInt16: "", "fmi3GetInt16", cs = READABLE, me = READABLE;
    SetInt16: "", "fmi3SetInt16", cs = SETTABLE, me = SETTABLE;
    GetUInt16: "", "fmi3GetUInt16", cs = READABLE, me = READABLE;
    SetUInt16: "", "fmi3SetUInt16", cs = SETTABLE, me = SETTABLE;
    GetUInt32: "", "fmi3GetUInt32", cs = READABLE, me = READABLE;
    SetUInt32: "", "fmi3SetUInt32", cs = SETTABLE, me = SETTABLE;
    GetUInt64: "", "fmi3GetUInt64", cs = READABLE, me = READABLE;
    SetUInt64: "", "fmi3SetUInt64", cs = SETTABLE, me = SETTABLE;
    GetBinary: "", "fmi3GetBinary", cs = READABLE, me = READABLE;
    SetBinary: "", "fmi3SetBinary", cs = SETTABLE, me = SETTABLE;
    GetClock: "", "fmi3GetClock", cs = READABLE, me = READABLE;
    SetClock: "", "fmi3SetClock", cs = SETTABLE, me = SETTABLE;
    SetInputDerivatives: "fmi2SetRealInputDerivatives", "fmi3SetFloat64", cs = Phases::of(&[Instantiated, InitializationMode, StepMode]), me = Phases::NONE;
    GetOutputDerivatives: "fmi2GetRealOutputDerivatives", "fmi3GetOutputDerivatives", cs = Phases::of(&[StepMode, StepDiscarded, Terminated, Error]), me = Phases::NONE;
    DoStep: "fmi2DoStep", "fmi3DoStep", cs = Phases::of(&[StepMode]), me = Phases::NONE;
    GetStatus: "fmi2GetStatus", "", cs = INITIALIZED_CS, me = Phases::NONE;
    GetRealStatus: "fmi2GetRealStatus", "", cs = INITIALIZED_CS, me = Phases::NONE;
    GetIntegerStatus: "fmi2GetIntegerStatus", "", cs = INITIALIZED_CS, me = Phases::NONE;
    GetBooleanStatus: "fmi2GetBooleanStatus", "", cs = INITIALIZED_CS, me = Phases::NONE;
    GetStringStatus: "fmi2GetStringStatus", "", cs = INITIALIZED_CS, me = Phases::NONE;
    GetFmuState: "fmi2GetFMUstate", "fmi3GetFMUState", cs = ANY, me = ANY;
    SetFmuState: "fmi2SetFMUstate", "fmi3SetFMUState", cs = ANY, me = ANY;
    FreeFmuState: "fmi2FreeFMUstate", "fmi3FreeFMUState", cs = ANY, me = ANY;
    SerializedFmuStateSize: "fmi2SerializedFMUstateSize", "fmi3SerializedFMUStateSize", cs = ANY, me = ANY;
    SerializeFmuState: "fmi2SerializeFMUstate", "fmi3SerializeFMUState", cs = ANY, me = ANY;
    DeserializeFmuState: "fmi2DeSerializeFMUstate", "fmi3DeserializeFMUState", cs = ANY, me = ANY;
    EnterEventMode: "fmi2EnterEventMode", "fmi3EnterEventMode", cs = Phases::NONE, me = Phases::of(&[EventMode, ContinuousTimeMode]);
    NewDiscreteStates: "fmi2NewDiscreteStates", "fmi3UpdateDiscreteStates", cs = Phases::NONE, me = Phases::of(&[EventMode]);
    EnterContinuousTimeMode: "fmi2EnterContinuousTimeMode", "fmi3EnterContinuousTimeMode", cs = Phases::NONE, me = Phases::of(&[EventMode]);
    CompletedIntegratorStep: "fmi2CompletedIntegratorStep", "fmi3CompletedIntegratorStep", cs = Phases::NONE, me = Phases::of(&[ContinuousTimeMode]);
    SetTime: "fmi2SetTime", "fmi3SetTime", cs = Phases::NONE, me = Phases::of(&[EventMode, ContinuousTimeMode]);
    SetContinuousStates: "fmi2SetContinuousStates", "fmi3SetContinuousStates", cs = Phases::NONE, me = Phases::of(&[ContinuousTimeMode]);
    GetDerivatives: "fmi2GetDerivatives", "fmi3GetContinuousStateDerivatives", cs = Phases::NONE, me = Phases::of(&[InitializationMode, EventMode, ContinuousTimeMode, Terminated, Error]);
    GetEventIndicators: "fmi2GetEventIndicators", "fmi3GetEventIndicators", cs = Phases::NONE, me = Phases::of(&[InitializationMode, EventMode, ContinuousTimeMode, Terminated, Error]);
    GetContinuousStates: "fmi2GetContinuousStates", "fmi3GetContinuousStates", cs = Phases::NONE, me = Phases::of(&[InitializationMode, EventMode, ContinuousTimeMode, Terminated, Error]);
    GetNominals: "fmi2GetNominalsOfContinuousStates", "fmi3GetNominalsOfContinuousStates", cs = Phases::NONE, me = ME_EVALUATE.or(Phases::of(&[Instantiated, InitializationMode]));
    GetNumberOfStates: "", "fmi3GetNumberOfContinuousStates", cs = Phases::NONE, me = ANY_BUT_ERROR;
    GetNumberOfEventIndicators: "", "fmi3GetNumberOfEventIndicators", cs = Phases::NONE, me = ANY_BUT_ERROR;
    EnterConfigurationMode: "", "fmi3EnterConfigurationMode", cs = Phases::NONE, me = Phases::NONE;
    EnterStepMode: "", "fmi3EnterStepMode", cs = Phases::NONE, me = Phases::NONE;
    GetNumberOfVariableDependencies: "", "fmi3GetNumberOfVariableDependencies", cs = Phases::NONE, me = Phases::NONE;
    GetVariableDependencies: "", "fmi3GetVariableDependencies", cs = Phases::NONE, me = Phases::NONE;
    AdjointDerivative: "", "fmi3GetAdjointDerivative", cs = DERIVATIVES_CS, me = DERIVATIVES_ME;
    ExitConfigurationMode: "", "fmi3ExitConfigurationMode", cs = Phases::NONE, me = Phases::NONE;
    GetIntervalDecimal: "", "fmi3GetIntervalDecimal", cs = Phases::NONE, me = Phases::NONE;
    GetIntervalFraction: "", "fmi3GetIntervalFraction", cs = Phases::NONE, me = Phases::NONE;
    GetShiftDecimal: "", "fmi3GetShiftDecimal", cs = Phases::NONE, me = Phases::NONE;
    GetShiftFraction: "", "fmi3GetShiftFraction", cs = Phases::NONE, me = Phases::NONE;
    SetIntervalDecimal: "", "fmi3SetIntervalDecimal", cs = Phases::NONE, me = Phases::NONE;
    SetIntervalFraction: "", "fmi3SetIntervalFraction", cs = Phases::NONE, me = Phases::NONE;
    SetShiftDecimal: "", "fmi3SetShiftDecimal", cs = Phases::NONE, me = Phases::NONE;
    SetShiftFraction: "", "fmi3SetShiftFraction", cs = Phases::NONE, me = Phases::NONE;
    EvaluateDiscreteStates: "", "fmi3EvaluateDiscreteStates", cs = Phases::NONE, me = Phases::NONE;
    ActivateModelPartition: "", "fmi3ActivateModelPartition", cs = Phases::NONE, me = Phases::NONE;
    CancelStep: "fmi2CancelStep", "", cs = Phases::NONE, me = Phases::NONE;
    DirectionalDerivative: "fmi2GetDirectionalDerivative", "fmi3GetDirectionalDerivative", cs = DERIVATIVES_CS, me = DERIVATIVES_ME;
}

/// The phases an instance of `interface` can be in.
pub const fn phases_of(interface: Interface) -> Phases {
    match interface {
        Interface::CoSimulation => Phases::of(&[
            Instantiated,
            InitializationMode,
            StepMode,
            StepDiscarded,
            Terminated,
            Error,
        ]),
        Interface::ModelExchange => Phases::of(&[
            Instantiated,
            InitializationMode,
            EventMode,
            ContinuousTimeMode,
            Terminated,
            Error,
        ]),
    }
}

impl Call {
    /// The phases the call is allowed in for an instance of `interface` under `standard`:
    /// the table above, where both standards agree, with FMI 3.0's narrower lists (FMI 3.0,
    /// sections 2.3 and 3.2) and FMI 2.0's (section 3.2.3) where they differ.
    pub const fn allowed_in(self, interface: Interface, standard: Standard) -> Phases {
        use Standard::*;
        match (self, interface, standard) {
            // FMI 2.0 ME: only Real inputs are set in continuous-time mode (condition 5).
            (
                Call::SetInteger | Call::SetEnumeration | Call::SetBoolean | Call::SetString,
                Interface::ModelExchange,
                Fmi2,
            ) => Phases::of(&[Instantiated, InitializationMode, EventMode]),
            // A model with states sets its time in continuous-time mode only (FMI 2.0 condition
            // 8, FMI 3.0 3.2.1).
            (Call::SetTime, Interface::ModelExchange, _) => Phases::of(&[ContinuousTimeMode]),
            (Call::EnterEventMode, Interface::ModelExchange, Fmi3) => {
                Phases::of(&[ContinuousTimeMode])
            }
            (Call::GetNominals, Interface::ModelExchange, Fmi3) => {
                ME_EVALUATE.or(Phases::of(&[InitializationMode]))
            }
            (
                Call::GetNumberOfStates | Call::GetNumberOfEventIndicators,
                Interface::ModelExchange,
                Fmi3,
            ) => Phases::of(&[Instantiated, EventMode]),
            _ => self.allowed(interface),
        }
    }
}

impl Phases {
    pub const fn or(self, other: Phases) -> Phases {
        Phases(self.0 | other.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn model_exchange_calls_are_refused_in_co_simulation_and_the_reverse() {
        for phase in Phase::ALL {
            for call in [
                Call::SetTime,
                Call::GetDerivatives,
                Call::SetContinuousStates,
            ] {
                assert!(!call.allowed(Interface::CoSimulation).contains(phase));
            }
            for call in [
                Call::DoStep,
                Call::SetInputDerivatives,
                Call::GetOutputDerivatives,
            ] {
                assert!(!call.allowed(Interface::ModelExchange).contains(phase));
            }
        }
        assert!(Call::DoStep
            .allowed(Interface::CoSimulation)
            .contains(Phase::StepMode));
        assert!(Call::GetDerivatives
            .allowed(Interface::ModelExchange)
            .contains(Phase::ContinuousTimeMode));
        assert!(!Call::GetDerivatives
            .allowed(Interface::ModelExchange)
            .contains(Phase::Instantiated));
    }
}
