//! What the C-ABI tests share: the FMI layer's recording logger.

#![allow(dead_code)]

pub use clunk_fmi2::conformance::recorder::{Log, Logged, callbacks};
