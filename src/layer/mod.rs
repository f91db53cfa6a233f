//! The one FMI layer: the state machine, its table of allowed calls, the variable table and
//! the serialized state, shared by the FMI 2.0 and FMI 3.0 C ABIs (`crate::ffi::fmi2`,
//! `crate::ffi::fmi3`), for co-simulation and model exchange.

pub mod calls;
pub mod component;
pub mod instance;
pub mod model;
pub mod state;
pub mod variables;
