//! The FMI 2.0 Co-Simulation adapter: a thin layer over [`crate::simulation`].

pub mod exports;
pub mod instance;
pub mod model_description;
pub mod state;
pub mod types;
/// The variable table lives beside the generated model description it defines.
#[path = "../../modelDescription/variables.rs"]
pub mod variables;
