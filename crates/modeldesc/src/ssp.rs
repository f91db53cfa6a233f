//! What an SSP 1.0 system structure needs of one FMU (SSP 1.0 §5.3.2, connectors; §5.4,
//! parameter values): its inputs and outputs, its parameters' start values, its units and its
//! default experiment, read off a checked FMI 2.0 description.

use crate::fmi2::{Attributes, Description};

/// One variable, as far as the SSD and SSV need it.
#[derive(Debug, Clone, PartialEq)]
pub struct ScalarVariable {
    pub name: String,
    pub causality: String,
    /// Real, Integer, Boolean, String or Enumeration.
    pub kind: String,
    pub unit: Option<String>,
    pub start: Option<String>,
}

/// A unit definition: its name and the attributes of its `BaseUnit` (kg, m, s, factor, ...).
#[derive(Debug, Clone, PartialEq)]
pub struct Unit {
    pub name: String,
    pub base: Attributes,
}

/// What the SSD needs to know of one FMU.
#[derive(Debug, Clone, PartialEq)]
pub struct Interface {
    pub identifier: String,
    pub variables: Vec<ScalarVariable>,
    pub units: Vec<Unit>,
    /// startTime, stopTime, stepSize of the DefaultExperiment, as written.
    pub default_experiment: Option<(String, String, String)>,
}

impl Interface {
    /// The interface of a checked description; a DefaultExperiment without a stop time or a
    /// step size is refused (an SSP master needs both).
    pub fn of(d: &Description) -> Result<Interface, String> {
        let get =
            |a: &Attributes, key: &str| a.iter().find(|(k, _)| k == key).map(|(_, v)| v.clone());
        let default_experiment = match &d.default_experiment {
            Some(a) => Some((
                get(a, "startTime").unwrap_or_else(|| "0".into()),
                get(a, "stopTime").ok_or("DefaultExperiment has no stopTime")?,
                get(a, "stepSize").ok_or("DefaultExperiment has no stepSize")?,
            )),
            None => None,
        };
        Ok(Interface {
            identifier: d.identifier.clone(),
            variables: d
                .vars
                .iter()
                .map(|v| ScalarVariable {
                    name: v.name.clone(),
                    causality: v.causality.clone(),
                    kind: v.kind.clone(),
                    unit: v.unit.clone(),
                    start: v.start.clone(),
                })
                .collect(),
            units: d
                .unit_definitions
                .iter()
                .map(|u| Unit {
                    name: u.name.clone(),
                    base: u.base_unit.clone().unwrap_or_default(),
                })
                .collect(),
            default_experiment,
        })
    }

    /// Reads, checks and takes the interface of an FMI 2.0 model description.
    pub fn read(xml: &str) -> Result<Interface, String> {
        Interface::of(&crate::fmi2::read(xml)?)
    }

    pub fn variable(&self, name: &str) -> Option<&ScalarVariable> {
        self.variables.iter().find(|v| v.name == name)
    }

    pub fn unit(&self, name: &str) -> Option<&Unit> {
        self.units.iter().find(|u| u.name == name)
    }

    /// The connectors of a component: every input and output the SSP type system can carry.
    /// Enumerations are left out (libcosim refuses enumeration connectors outright).
    pub fn connectors(&self) -> impl Iterator<Item = &ScalarVariable> {
        self.variables.iter().filter(|v| {
            matches!(v.causality.as_str(), "input" | "output") && v.kind != "Enumeration"
        })
    }

    /// The parameters the SSV sets: every parameter with a start value, except enumerations
    /// (libcosim aborts on `ssv:Enumeration`), which keep their start values.
    pub fn parameters(&self) -> impl Iterator<Item = &ScalarVariable> {
        self.variables
            .iter()
            .filter(|v| v.causality == "parameter" && v.start.is_some() && v.kind != "Enumeration")
    }
}
