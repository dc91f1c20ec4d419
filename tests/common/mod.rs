//! What the C-ABI tests share: a logger that records what the FMU reports.

#![allow(dead_code, non_snake_case)]

use std::ffi::{CStr, c_char, c_void};
use std::sync::Mutex;

use driveline_clunk::fmi2::types::*;

#[derive(Clone, Debug)]
pub struct Logged {
    pub status: fmi2Status,
    pub category: String,
    pub message: String,
}

pub type Log = Mutex<Vec<Logged>>;

pub fn text(p: *const c_char) -> String {
    if p.is_null() { String::new() } else { unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned() }
}

/// The standard's logger type, variadic tail included.
type VariadicLogger = unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);

/// Non-variadic stand-in for the variadic FMI logger: the FMU always passes its
/// text as `"%s", text`, and on x86-64 and AArch64 Linux the variadic
/// arguments travel in the registers a plain call uses. The component
/// environment is the instance's own `Log`.
unsafe extern "C" fn record_log(
    env: fmi2ComponentEnvironment,
    _instance: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    message: fmi2String,
    arg: *const c_char,
) {
    // SAFETY: every instance here is created with a live `Log` as its environment.
    let log = unsafe { &*(env as *const Log) };
    let format = text(message);
    let message = if format == "%s" { text(arg) } else { format };
    log.lock().unwrap_or_else(|e| e.into_inner()).push(Logged { status, category: text(category), message });
}

/// Callbacks whose logger appends to `log` (which must outlive the instance).
pub fn callbacks(log: &Log) -> fmi2CallbackFunctions {
    // SAFETY: see `record_log`; the pointer types differ only in the variadic tail.
    let logger: fmi2CallbackLogger = Some(unsafe { std::mem::transmute::<*const c_void, VariadicLogger>(record_log as *const c_void) });
    fmi2CallbackFunctions {
        logger,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: log as *const Log as *mut c_void,
    }
}
