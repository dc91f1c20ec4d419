//! The elements of the torque path, each with its own law and tests:
//! the ECU task schedule, lash-zone shaping, surge damping, torque limits,
//! the combustion delay and the torque build-up. [`crate::EngineEcu`] composes
//! them.

pub mod build_up;
pub mod damping;
pub mod delay;
pub mod limits;
pub mod shaping;
pub mod task;
