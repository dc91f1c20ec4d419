//! engine-ecu: the engine and its control unit on the other side of the
//! driveline's `engineTorque`, for co-simulation with the clunk driveline
//! model (the project's `CONTROL.md`).
//!
//! ```text
//! demand --[ECU task, period T]--> limit --> shaping --(+ damping correction)--> limit --> request
//! request --[combustion delay tau_d]--> [first-order lag tau_e] --> engineTorque
//! ```
//!
//! - [`EngineEcu`]: the running model, with an interface shaped for a
//!   co-simulation wrapper (inputs, advance, outputs, retune, state as numbers);
//! - [`params`]: parameters, defaults with their reasons, validation, and the
//!   table of parameter names and units;
//! - [`model`]: one module per element.
//!
//! Plain Rust: no FMI inside.

mod ecu;
pub mod model;
pub mod params;
mod state;

pub use ecu::{EngineEcu, Inputs, Outputs};
pub use params::{AntiJerkMode, DelayMode, Params};
pub use state::STATE_LAYOUT_VERSION;
