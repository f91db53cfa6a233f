//! Reads, checks and derives the model descriptions of the dropjump-fmu FMUs: the FMI 2.0
//! text in `modelDescription/*.xml` is the one source of each FMU's interface; this crate
//! parses it and refuses a wrong edit with a message ([`fmi2`]), derives the FMI 3.0
//! description ([`fmi3`]) and the SSP connectors and parameters ([`ssp`]), and hashes the
//! library's sources ([`source`]). The library's build script and the command line both use
//! it, so the library need not be linked to know its interface; it depends on quick-xml only.

pub mod fmi2;
pub mod fmi3;
pub mod source;
pub mod ssp;
pub mod xml;

pub use fmi2::{read, Description, Var};
