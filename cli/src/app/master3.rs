//! The master's FMI 3.0 co-simulation slave on the `fmi` crate's FMI 3.0 import: the same
//! calls as the FMI 2.0 [`super::master::Slave`], the FMI 3.0 way. Input derivatives are
//! FMI 3.0 input variables whose `derivative` attribute names the input.

use super::master::{Fmu, Var};
use fmi::fmi3::import::Fmi3Import;
use fmi::fmi3::instance::InstanceCS;
use fmi::fmi3::schema::{AbstractVariableTrait, Causality, Variable};
use fmi::fmi3::{CoSimulation, Common, Fmi3Model, GetSet};
use fmi::traits::FmiImport;
use std::collections::HashMap;
use std::path::Path;

pub struct Slave3 {
    name: String,
    instance: InstanceCS,
    /// name → variable.
    vars: HashMap<String, Var>,
    /// Input value reference → the value reference of its derivative input.
    derivative_of: HashMap<u32, u32>,
    /// Enumeration value references (read and set as Int64).
    enumerations: Vec<u32>,
    start: f64,
    /// Initialized and never refused with an error: then fmi3Terminate comes before the free.
    terminable: bool,
}

impl Slave3 {
    /// Unpacks `path`, loads its binary and instantiates it for co-simulation.
    pub fn load(path: &Path, instance_name: &str) -> Result<Slave3, String> {
        let import: Fmi3Import =
            fmi::import::from_path(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let md = import.model_description();
        let mut vars = HashMap::new();
        let mut derivative_of = HashMap::new();
        let mut enumerations = Vec::new();
        for v in &md.model_variables.variables {
            let (name, vr) = {
                let a: &dyn AbstractVariableTrait = match v {
                    Variable::Float64(x) => x,
                    Variable::Int32(x) => x,
                    Variable::Int64(x) => x,
                    Variable::Boolean(x) => x,
                    _ => continue,
                };
                (a.name().to_string(), a.value_reference())
            };
            let var = match v {
                Variable::Float64(x) => {
                    if let (Some(of), Causality::Input) = (x.derivative(), x.causality()) {
                        derivative_of.insert(of, vr);
                    }
                    Var {
                        vr,
                        integer: false,
                        boolean: false,
                    }
                }
                Variable::Int32(_) => Var {
                    vr,
                    integer: true,
                    boolean: false,
                },
                Variable::Int64(_) => {
                    enumerations.push(vr);
                    Var {
                        vr,
                        integer: true,
                        boolean: false,
                    }
                }
                _ => Var {
                    vr,
                    integer: true,
                    boolean: true,
                },
            };
            vars.insert(name, var);
        }
        // The fmi crate's FMI 3.0 schema (0.8) has no Enumeration variables: read them from
        // the description itself (read and set as Int64).
        let xml = std::fs::read_to_string(import.archive_path().join("modelDescription.xml"))
            .map_err(|e| format!("{}: modelDescription.xml: {e}", path.display()))?;
        dropjump_modeldesc::xml::for_each_element(&xml, |parent, name, attributes| {
            if (parent, name) == ("ModelVariables", "Enumeration") {
                let get = |key: &str| attributes.iter().find(|(k, _)| k == key).map(|(_, v)| v);
                if let (Some(name), Some(vr)) = (get("name"), get("valueReference")) {
                    let vr: u32 = vr.parse().map_err(|_| format!("bad valueReference {vr}"))?;
                    enumerations.push(vr);
                    vars.insert(
                        name.clone(),
                        Var {
                            vr,
                            integer: true,
                            boolean: false,
                        },
                    );
                }
            }
            Ok(())
        })
        .map_err(|e| format!("{}: {e}", path.display()))?;
        let mut instance = import
            .instantiate_cs(instance_name, false, false, false, false, &[])
            .map_err(|e| format!("{}: fmi3InstantiateCoSimulation: {e}", path.display()))?;
        // FMI 3.0 logs nothing unless asked: the problems, as the FMI 2.0 FMUs report them.
        instance
            .set_debug_logging(
                true,
                &[
                    "logStatusWarning",
                    "logStatusDiscard",
                    "logStatusError",
                    "logStatusFatal",
                ],
            )
            .map_err(|e| format!("{}: fmi3SetDebugLogging: {e:?}", path.display()))?;
        Ok(Slave3 {
            name: instance_name.to_string(),
            instance,
            vars,
            derivative_of,
            enumerations,
            start: 0.0,
            terminable: false,
        })
    }

    fn check<T>(&mut self, r: Result<T, fmi::fmi3::Fmi3Error>, what: &str) -> Result<T, String> {
        r.map_err(|e| {
            if !matches!(e, fmi::fmi3::Fmi3Error::Discard) {
                self.terminable = false;
            }
            format!("{}: {what} returned {e:?}", self.name)
        })
    }
}

impl Fmu for Slave3 {
    fn var(&self, name: &str) -> Result<Var, String> {
        self.vars
            .get(name)
            .copied()
            .ok_or_else(|| format!("{} has no variable {name}", self.name))
    }

    fn has(&self, name: &str) -> bool {
        self.vars.contains_key(name)
    }

    /// FMI 3.0 passes the start time to fmi3EnterInitializationMode.
    fn setup(&mut self, start: f64) -> Result<(), String> {
        self.start = start;
        Ok(())
    }

    fn enter_initialization(&mut self) -> Result<(), String> {
        let r = self
            .instance
            .enter_initialization_mode(None, self.start, None);
        self.check(r, "fmi3EnterInitializationMode").map(|_| ())
    }

    fn exit_initialization(&mut self) -> Result<(), String> {
        let r = self.instance.exit_initialization_mode();
        self.check(r, "fmi3ExitInitializationMode")?;
        self.terminable = true;
        Ok(())
    }

    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), String> {
        let r = self.instance.set_float64(&[vr], &[value]);
        self.check(r, &format!("fmi3SetFloat64(vr {vr} = {value})"))
            .map(|_| ())
    }

    fn set_integer(&mut self, vr: u32, value: i32) -> Result<(), String> {
        let boolean = self.vars.values().any(|v| v.vr == vr && v.boolean);
        let r = if boolean {
            self.instance.set_boolean(&[vr], &[value != 0])
        } else if self.enumerations.contains(&vr) {
            self.instance.set_int64(&[vr], &[value as i64])
        } else {
            self.instance.set_int32(&[vr], &[value])
        };
        self.check(r, &format!("fmi3Set(vr {vr} = {value})"))
            .map(|_| ())
    }

    fn get_boolean(&mut self, vr: u32) -> Result<bool, String> {
        let mut x = [false];
        let r = self.instance.get_boolean(&[vr], &mut x);
        self.check(r, "fmi3GetBoolean")?;
        Ok(x[0])
    }

    fn get_integer(&mut self, vr: u32) -> Result<i32, String> {
        if self.enumerations.contains(&vr) {
            let mut x = [0i64];
            let r = self.instance.get_int64(&[vr], &mut x);
            self.check(r, "fmi3GetInt64")?;
            return i32::try_from(x[0])
                .map_err(|_| format!("{}: vr {vr} = {} is beyond 32 bits", self.name, x[0]));
        }
        let mut x = [0i32];
        let r = self.instance.get_int32(&[vr], &mut x);
        self.check(r, "fmi3GetInt32")?;
        Ok(x[0])
    }

    fn get_reals(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), String> {
        let r = self.instance.get_float64(vrs, out);
        self.check(r, "fmi3GetFloat64").map(|_| ())
    }

    fn set_input_derivative(&mut self, vr: u32, value: f64) -> Result<(), String> {
        let d = *self.derivative_of.get(&vr).ok_or_else(|| {
            format!(
                "{}: value reference {vr} has no derivative input",
                self.name
            )
        })?;
        let r = self.instance.set_float64(&[d], &[value]);
        self.check(r, &format!("fmi3SetFloat64(der of vr {vr} = {value})"))
            .map(|_| ())
    }

    fn output_derivative(&mut self, vr: u32) -> Result<f64, String> {
        let mut x = [0.0];
        let r = self.instance.get_output_derivatives(&[vr], &[1], &mut x);
        self.check(r, "fmi3GetOutputDerivatives")?;
        Ok(x[0])
    }

    fn reset(&mut self) -> Result<(), String> {
        let r = self.instance.reset();
        self.check(r, "fmi3Reset")?;
        self.terminable = false;
        Ok(())
    }

    /// One step; `Some(time)` if the slave ended the simulation inside it (terminateSimulation,
    /// at lastSuccessfulTime).
    fn do_step(&mut self, t: f64, h: f64) -> Result<Option<f64>, String> {
        let (mut event, mut terminate, mut early, mut last) = (false, false, false, f64::NAN);
        let r = self.instance.do_step(
            t,
            h,
            true,
            &mut event,
            &mut terminate,
            &mut early,
            &mut last,
        );
        // FMI 3.0: the slave ends the simulation with terminateSimulation (fmi3OK at lift-off).
        self.check(r, &format!("fmi3DoStep(t = {t}, h = {h})"))?;
        Ok(terminate.then_some(last))
    }
}

impl Drop for Slave3 {
    fn drop(&mut self) {
        if self.terminable {
            let _ = self.instance.terminate();
        }
    }
}
