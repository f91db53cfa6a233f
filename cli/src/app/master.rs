//! A small co-simulation master on the `fmi` crate: it opens `.fmu` files, loads their
//! shared libraries and drives them only through the C API, like any other master. [`Fmu`]
//! is what the drop jump needs of one instance; [`Slave`] is the FMI 2.0 one (the `fmi`
//! crate's safe FMI 2.0 instance has no calls for input and output derivatives, so this
//! wraps its raw bindings: this module is the master's thin FFI layer), `master3::Slave3`
//! the FMI 3.0 one.

use fmi::fmi2::binding as raw;
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::schema::ScalarVariableElement;
use fmi::traits::FmiImport;
use std::ffi::CString;
use std::path::Path;

pub struct Slave {
    name: String,
    import: Fmi2Import,
    binding: raw::Fmi2Binding,
    component: raw::fmi2Component,
    _callbacks: Box<raw::fmi2CallbackFunctions>,
    /// Initialized and never refused with fmi2Error or fmi2Fatal: then fmi2Terminate is
    /// called before the instance is freed (after an error FMI 2.0 allows only freeing).
    terminable: std::cell::Cell<bool>,
}

/// One co-simulation instance as the drop jump drives it, FMI 2.0 or 3.0.
pub trait Fmu {
    fn var(&self, name: &str) -> Result<Var, String>;
    fn has(&self, name: &str) -> bool;
    fn setup(&mut self, start: f64) -> Result<(), String>;
    fn enter_initialization(&mut self) -> Result<(), String>;
    fn exit_initialization(&mut self) -> Result<(), String>;
    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), String>;
    /// Integers, enumerations and (as 0 or 1) Booleans.
    fn set_integer(&mut self, vr: u32, value: i32) -> Result<(), String>;
    fn get_boolean(&mut self, vr: u32) -> Result<bool, String>;
    /// Integers and enumerations.
    fn get_integer(&mut self, vr: u32) -> Result<i32, String>;
    /// Reads `vrs` into `out` (same length).
    fn get_reals(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), String>;
    fn get_real(&mut self, vr: u32) -> Result<f64, String> {
        let mut x = [0.0];
        self.get_reals(&[vr], &mut x)?;
        Ok(x[0])
    }
    fn set_input_derivative(&mut self, vr: u32, value: f64) -> Result<(), String>;
    fn output_derivative(&mut self, vr: u32) -> Result<f64, String>;
    /// Back to the state after instantiation, every variable at its start.
    fn reset(&mut self) -> Result<(), String>;
    /// One step; `Some(time)` if the slave ended the simulation inside it at `time`.
    fn do_step(&mut self, t: f64, h: f64) -> Result<Option<f64>, String>;
}

/// Any [`Fmu`] as the drop jump's loop (`dropjump_coupling`) drives it.
pub struct Driven<'a>(pub &'a mut dyn Fmu);

impl dropjump_coupling::Port for Driven<'_> {
    type Error = String;
    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), String> {
        self.0.set_real(vr, value)
    }
    fn get_real(&mut self, vr: u32) -> Result<f64, String> {
        self.0.get_real(vr)
    }
    fn get_reals(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), String> {
        self.0.get_reals(vrs, out)
    }
    fn set_input_derivative(&mut self, vr: u32, value: f64) -> Result<(), String> {
        self.0.set_input_derivative(vr, value)
    }
    fn output_derivative(&mut self, vr: u32) -> Result<f64, String> {
        self.0.output_derivative(vr)
    }
    fn exit_initialization(&mut self) -> Result<(), String> {
        self.0.exit_initialization()
    }
    fn do_step(&mut self, t: f64, h: f64) -> Result<Option<f64>, String> {
        self.0.do_step(t, h)
    }
}

/// A variable of a slave, by name: its value reference and whether it is Integer-like.
#[derive(Debug, Clone, Copy)]
pub struct Var {
    pub vr: u32,
    pub integer: bool,
    pub boolean: bool,
}

impl Slave {
    /// Unpacks `path`, loads its co-simulation binary and instantiates it.
    pub fn load(path: &Path, instance_name: &str) -> Result<Slave, String> {
        let import: Fmi2Import =
            fmi::import::from_path(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let md = import.model_description();
        let cs = md
            .co_simulation
            .as_ref()
            .ok_or_else(|| format!("{}: not a co-simulation FMU", path.display()))?;
        let binding = import
            .binding(&cs.model_identifier)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        let callbacks = Box::new(raw::fmi2CallbackFunctions {
            logger: Some(raw::logger::callback_logger_handler),
            allocateMemory: Some(libc_calloc),
            freeMemory: Some(libc_free),
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        });
        let name = CString::new(instance_name).map_err(|e| e.to_string())?;
        let guid = CString::new(md.guid.as_str()).map_err(|e| e.to_string())?;
        let resources =
            CString::new(import.canonical_resource_path_string()).map_err(|e| e.to_string())?;
        // SAFETY: all strings are NUL-terminated and outlive the call; the callbacks box
        // lives as long as the instance.
        let component = unsafe {
            binding.fmi2Instantiate(
                name.as_ptr(),
                raw::fmi2Type_fmi2CoSimulation,
                guid.as_ptr(),
                resources.as_ptr(),
                &*callbacks,
                0,
                0,
            )
        };
        if component.is_null() {
            return Err(format!("{}: fmi2Instantiate returned NULL", path.display()));
        }
        Ok(Slave {
            name: instance_name.to_string(),
            import,
            binding,
            component,
            _callbacks: callbacks,
            terminable: std::cell::Cell::new(false),
        })
    }

    fn check(&self, status: raw::fmi2Status, what: &str) -> Result<(), String> {
        self.check_with(status, || what.to_string())
    }

    /// [`Slave::check`] with the call's description made only for an error: formatting it
    /// for every successful call was a quarter of a drop jump's time.
    fn check_with(
        &self,
        status: raw::fmi2Status,
        what: impl FnOnce() -> String,
    ) -> Result<(), String> {
        if status == raw::fmi2Status_fmi2OK || status == raw::fmi2Status_fmi2Warning {
            Ok(())
        } else {
            let what = what();
            if status != raw::fmi2Status_fmi2Discard {
                self.terminable.set(false);
            }
            let name = match status {
                raw::fmi2Status_fmi2Discard => "fmi2Discard",
                raw::fmi2Status_fmi2Error => "fmi2Error",
                raw::fmi2Status_fmi2Fatal => "fmi2Fatal",
                raw::fmi2Status_fmi2Pending => "fmi2Pending",
                _ => "an unknown status",
            };
            Err(match take_problem() {
                Some(why) => format!("{}: {what} returned {name}: {why}", self.name),
                None => format!("{}: {what} returned {name}", self.name),
            })
        }
    }

    fn is_boolean(&self, vr: u32) -> bool {
        self.import
            .model_description()
            .model_variables
            .variables
            .iter()
            .any(|v| v.value_reference == vr && matches!(v.elem, ScalarVariableElement::Boolean(_)))
    }
}

impl Fmu for Slave {
    fn var(&self, name: &str) -> Result<Var, String> {
        let v = self
            .import
            .model_description()
            .model_variable_by_name(name)
            .map_err(|_| format!("{} has no variable {name}", self.name))?;
        // A Boolean goes through set_integer as 0 or 1 (`--set contactEvents=1`).
        let integer = matches!(
            v.elem,
            ScalarVariableElement::Integer(_)
                | ScalarVariableElement::Enumeration
                | ScalarVariableElement::Boolean(_)
        );
        Ok(Var {
            vr: v.value_reference,
            integer,
            boolean: matches!(v.elem, ScalarVariableElement::Boolean(_)),
        })
    }

    fn has(&self, name: &str) -> bool {
        self.import
            .model_description()
            .model_variable_by_name(name)
            .is_ok()
    }

    fn setup(&mut self, start: f64) -> Result<(), String> {
        // SAFETY: component from fmi2Instantiate of this binding.
        let s = unsafe {
            self.binding
                .fmi2SetupExperiment(self.component, 0, 0.0, start, 0, 0.0)
        };
        self.check(s, "fmi2SetupExperiment")
    }

    fn enter_initialization(&mut self) -> Result<(), String> {
        let s = unsafe { self.binding.fmi2EnterInitializationMode(self.component) };
        self.check(s, "fmi2EnterInitializationMode")
    }

    fn exit_initialization(&mut self) -> Result<(), String> {
        let s = unsafe { self.binding.fmi2ExitInitializationMode(self.component) };
        self.check(s, "fmi2ExitInitializationMode")?;
        self.terminable.set(true);
        Ok(())
    }

    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), String> {
        let s = unsafe { self.binding.fmi2SetReal(self.component, &vr, 1, &value) };
        self.check_with(s, || format!("fmi2SetReal(vr {vr} = {value})"))
    }

    fn set_integer(&mut self, vr: u32, value: i32) -> Result<(), String> {
        if self.is_boolean(vr) {
            let s = unsafe { self.binding.fmi2SetBoolean(self.component, &vr, 1, &value) };
            return self.check_with(s, || format!("fmi2SetBoolean(vr {vr} = {value})"));
        }
        let s = unsafe { self.binding.fmi2SetInteger(self.component, &vr, 1, &value) };
        self.check_with(s, || format!("fmi2SetInteger(vr {vr} = {value})"))
    }

    fn get_boolean(&mut self, vr: u32) -> Result<bool, String> {
        let mut x = 0;
        let s = unsafe { self.binding.fmi2GetBoolean(self.component, &vr, 1, &mut x) };
        self.check(s, "fmi2GetBoolean")?;
        Ok(x != 0)
    }

    fn get_integer(&mut self, vr: u32) -> Result<i32, String> {
        let mut x = 0;
        let s = unsafe { self.binding.fmi2GetInteger(self.component, &vr, 1, &mut x) };
        self.check(s, "fmi2GetInteger")?;
        Ok(x)
    }

    /// Reads `vrs` into `out` (same length).
    fn get_reals(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), String> {
        assert_eq!(vrs.len(), out.len());
        let s = unsafe {
            self.binding
                .fmi2GetReal(self.component, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
        };
        self.check(s, "fmi2GetReal")
    }

    fn set_input_derivative(&mut self, vr: u32, value: f64) -> Result<(), String> {
        let s = unsafe {
            self.binding
                .fmi2SetRealInputDerivatives(self.component, &vr, 1, &1, &value)
        };
        self.check(s, "fmi2SetRealInputDerivatives")
    }

    fn output_derivative(&mut self, vr: u32) -> Result<f64, String> {
        let mut x = 0.0;
        let s = unsafe {
            self.binding
                .fmi2GetRealOutputDerivatives(self.component, &vr, 1, &1, &mut x)
        };
        self.check(s, "fmi2GetRealOutputDerivatives")?;
        Ok(x)
    }

    /// fmi2Reset: back to the state after fmi2Instantiate, every variable at its start.
    fn reset(&mut self) -> Result<(), String> {
        let s = unsafe { self.binding.fmi2Reset(self.component) };
        self.check(s, "fmi2Reset")?;
        self.terminable.set(false);
        Ok(())
    }

    /// One step; `Some(time)` if the slave ended the simulation inside it (fmi2Discard with
    /// fmi2Terminated true, FMI 2.0 section 4.2.3) at fmi2LastSuccessfulTime = `time`.
    fn do_step(&mut self, t: f64, h: f64) -> Result<Option<f64>, String> {
        let s = unsafe { self.binding.fmi2DoStep(self.component, t, h, 1) };
        if s == raw::fmi2Status_fmi2Discard {
            let mut terminated = 0;
            let b = unsafe {
                self.binding.fmi2GetBooleanStatus(
                    self.component,
                    raw::fmi2StatusKind_fmi2Terminated,
                    &mut terminated,
                )
            };
            if b == raw::fmi2Status_fmi2OK && terminated != 0 {
                let mut at = f64::NAN;
                let r = unsafe {
                    self.binding.fmi2GetRealStatus(
                        self.component,
                        raw::fmi2StatusKind_fmi2LastSuccessfulTime,
                        &mut at,
                    )
                };
                self.check(r, "fmi2GetRealStatus(fmi2LastSuccessfulTime)")?;
                return Ok(Some(at));
            }
        }
        self.check_with(s, || format!("fmi2DoStep(t = {t}, h = {h})"))?;
        Ok(None)
    }
}

/// Prints what the FMUs log (through the `fmi` crate's logger callback) on stderr, one line
/// per message: instance, status, message. Problems are always logged by these FMUs.
struct FmuMessages;

impl log::Log for FmuMessages {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }
    fn log(&self, record: &log::Record) {
        // The fmi crate's FMI 2.0 logger names the instance (module "logger"); its FMI 3.0
        // one has no instance name, only the category (module "fmu").
        let who = match record.module_path() {
            Some("logger") => record.target(),
            Some("fmu") => "fmi3",
            _ => return,
        };
        // The fmi crate maps fmi2OK to Info and fmi2Discard to Trace (FMI 3.0: Warn).
        let status = match record.level() {
            log::Level::Error => "error",
            log::Level::Warn => "warning",
            log::Level::Trace => "discard",
            _ => "ok",
        };
        let message = record.args().to_string();
        eprintln!("{who} [{status}] {message}");
        if status != "ok" {
            PROBLEM.with(|p| *p.borrow_mut() = Some(message));
        }
    }
    fn flush(&self) {}
}

thread_local! {
    /// The last warning, discard or error an FMU logged on this thread: the FMU says why it
    /// refuses a call while the call runs, on the caller's thread, so the master's error for
    /// that call takes it as its reason (heel contact at t, the knee constraint, …).
    static PROBLEM: std::cell::RefCell<Option<String>> = const { std::cell::RefCell::new(None) };
}

/// The message an FMU logged on this thread for the call that just failed, if any.
pub fn take_problem() -> Option<String> {
    PROBLEM.with(|p| p.borrow_mut().take())
}

/// Sends the FMUs' log messages to stderr, for the rest of the process.
pub fn print_fmu_messages() {
    if log::set_logger(&FmuMessages).is_ok() {
        log::set_max_level(log::LevelFilter::Trace);
    }
}

impl Drop for Slave {
    fn drop(&mut self) {
        // SAFETY: the component is terminated (where FMI 2.0 allows it) and freed once, here.
        unsafe {
            if self.terminable.get() {
                self.binding.fmi2Terminate(self.component);
            }
            self.binding.fmi2FreeInstance(self.component)
        };
    }
}

unsafe extern "C" fn libc_calloc(n: usize, size: usize) -> *mut std::ffi::c_void {
    // These FMUs declare canNotUseMemoryManagementFunctions; a zeroed Vec leak would do,
    // but the standard wants calloc semantics, so ask the C library.
    unsafe extern "C" {
        fn calloc(n: usize, size: usize) -> *mut std::ffi::c_void;
    }
    unsafe { calloc(n, size) }
}

unsafe extern "C" fn libc_free(p: *mut std::ffi::c_void) {
    unsafe extern "C" {
        fn free(p: *mut std::ffi::c_void);
    }
    unsafe { free(p) }
}
