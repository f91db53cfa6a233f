//! The physics of Stålbom's (2008) drop jump, in plain Rust: the Hill-type curves
//! (`curves`), the musculotendon unit with its step (`musculotendon`), the one-degree-of-
//! freedom foot–shank leg with its step and contact events (`foot_shank`), the embedded
//! Runge–Kutta pairs both steps integrate with (`ode`), the named muscle sets from the
//! literature (`muscle_sets`) and a planar jumper with ankle, knee and hip and the paths of
//! nine muscle groups (`jumper`). It knows nothing of FMI and depends on nothing but
//! nalgebra (the jumper's mass matrix): the FMU library binds these models to their model
//! descriptions, and the CLI draws from them.
pub mod curves;
pub mod foot_shank;
pub mod jumper;
pub mod muscle_sets;
pub mod musculotendon;
pub mod ode;
