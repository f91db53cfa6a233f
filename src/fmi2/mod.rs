//! The FMI 2.0 co-simulation layer shared by every model of the project.

pub mod ffi;
pub mod instance;
pub mod state;
pub mod variables;
