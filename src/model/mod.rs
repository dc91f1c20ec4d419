//! The physics: elements, their composition into the driveline, parameters.
//! Plain Rust, no FMI.

pub mod clutch;
pub mod drag;
pub mod driveline;
pub mod elements;
pub mod lash;
pub mod layout;
pub mod parameter_sets;
pub mod params;
pub mod road_load;
pub mod shaft;
pub mod smoothing;

pub use driveline::{Driveline, Inputs, Loads, Modes};
pub use params::{ContactModel, DampingModel, ParameterSet, Params};
