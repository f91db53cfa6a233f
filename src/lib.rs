//! Stålbom's (2008) musculotendon unit and foot–shank model, as FMI 2.0 co-simulation FMUs.
pub mod curves;
pub mod musculotendon;
pub mod ode;
