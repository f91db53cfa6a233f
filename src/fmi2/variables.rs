//! The FMI 2.0 variable table that build.rs generates from each model description.

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Real,
    /// Integer and Enumeration variables (both go through fmi2Get/SetInteger).
    Integer,
    Boolean,
    String,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
    Independent,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Variable {
    pub name: &'static str,
    pub vr: u32,
    pub kind: Kind,
    pub causality: Causality,
    pub variability: Variability,
    /// Start value (Integer, Enumeration and Boolean as f64), if the XML gives one.
    pub start: Option<f64>,
}

/// Everything the FMI layer knows of a model without knowing the model.
#[derive(Debug)]
pub struct ModelInfo {
    pub identifier: &'static str,
    pub guid: &'static str,
    pub model_description: &'static str,
    pub variables: &'static [Variable],
}

impl ModelInfo {
    pub fn variable(&self, vr: u32, kind: Kind) -> Option<&'static Variable> {
        let matches = |v: &&Variable| v.vr == vr && v.kind == kind;
        // The tables list value references in order from 0, so the index is the first guess.
        let variables: &'static [Variable] = self.variables;
        variables
            .get(vr as usize)
            .filter(matches)
            .or_else(|| variables.iter().find(matches))
    }
    /// The Real outputs and locals: everything a master can read of a model's result.
    pub fn real_outputs(&self) -> impl Iterator<Item = &'static Variable> {
        let variables: &'static [Variable] = self.variables;
        variables.iter().filter(|v| {
            v.kind == Kind::Real && matches!(v.causality, Causality::Output | Causality::Local)
        })
    }
    pub fn by_name(&self, name: &str) -> Option<&'static Variable> {
        self.variables.iter().find(|v| v.name == name)
    }
}

/// Where in the FMI 2.0 co-simulation state machine an instance is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    Instantiated,
    InitializationMode,
    StepComplete,
    /// After a step returned fmi2Discard: outputs may be read, the step may not be retried.
    StepFailed,
    Terminated,
    /// After an internal failure: only get, reset and free are allowed.
    Error,
}

impl Variable {
    /// May `fmi2Set*` change this variable in `phase` (FMI 2.0, section 4.2.4)?
    pub fn settable_in(&self, phase: Phase) -> bool {
        match phase {
            Phase::Instantiated | Phase::InitializationMode => {
                self.variability != Variability::Constant
                    && (self.causality == Causality::Input
                        || self.causality == Causality::Parameter)
            }
            Phase::StepComplete => {
                self.causality == Causality::Input
                    || (self.causality == Causality::Parameter
                        && self.variability == Variability::Tunable)
            }
            _ => false,
        }
    }
}
