//! Stålbom's (2008) musculotendon unit and foot–shank model, as FMI 2.0 and FMI 3.0 FMUs
//! for co-simulation and model exchange.
//!
//! The physics is the `dropjump-physics` crate, which knows nothing of FMI; `layer` is the
//! one FMI layer (state machine, checks, serialized state); `fmu` binds each model to its
//! model description; `ffi` holds the C ABIs of FMI 2.0 (`ffi::fmi2`) and FMI 3.0
//! (`ffi::fmi3`) over the layer, the only module allowed `unsafe`. At run time it depends
//! on `dropjump-physics` alone (and that on nothing), so an FMU carries no other code.
#![deny(unsafe_code)]

#[allow(unsafe_code)]
pub mod ffi;
pub mod fmu;
pub mod layer;

/// Which sources this library was built from (a hash of them, `dropjump_modeldesc::source`).
/// Every instance logs it at instantiation (logEvents), which also keeps it in the shared
/// library, where the packager looks for it before it packs a library (never one built from
/// other sources).
pub const BUILD_ID: &str = env!("DROPJUMP_BUILD_ID");
