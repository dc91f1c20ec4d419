//! clunk-fmu: the non-linear torsional driveline model for clunk (tip-in /
//! tip-out impact transients) of a front-wheel-drive car with a manual
//! transmission, as a plain Rust library and as an FMI 2.0 Co-Simulation FMU.
//!
//! - [`model`]: elements and the 7-DOF driveline (no FMI inside);
//! - [`solver`]: adaptive embedded Runge–Kutta pairs (RK4(3), Dormand–Prince 5(4)) with event location;
//! - [`linear`]: linearised model, modes, modal damping;
//! - [`simulation`]: a running driveline (model + integrator);
//! - [`fmu`]: the driveline served through the shared FMI 2.0 layer.

pub mod fmu;
pub mod linear;
pub mod metrics;
pub mod model;
pub mod scenarios;
pub mod simulation;
pub mod solver;
