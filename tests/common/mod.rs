//! DrivelineClunk as the root tests drive it through its C ABI: one instance
//! with a recording logger, variables by name, the calls a master makes, and
//! checks that show the FMU's log when a call fails.
// Each test file uses its own part of the harness.
#![allow(dead_code)]

use std::ffi::CString;

use driveline_clunk::fmu::GUID;
use driveline_clunk::fmu::exports::*;
use driveline_clunk::fmu::types::*;
use driveline_clunk::fmu::variables::{VARIABLES, VarType};

pub use clunk_fmi2::conformance::recorder::{Log, Logged, callbacks};

/// The value reference of the variable `name` of type `var_type`.
pub fn vr(name: &str, var_type: VarType) -> fmi2ValueReference {
    VARIABLES
        .iter()
        .find(|v| v.name == name && v.var_type() == var_type)
        .unwrap_or_else(|| panic!("no {var_type:?} variable {name}"))
        .vr
}

pub fn real_vr(name: &str) -> fmi2ValueReference {
    vr(name, VarType::Real)
}

pub fn int_vr(name: &str) -> fmi2ValueReference {
    vr(name, VarType::Integer)
}

pub struct Fmu {
    pub c: fmi2Component,
    pub log: Box<Log>,
}

// SAFETY: an instance is used by one thread at a time, which FMI 2.0 allows
// (it only forbids concurrent calls on the same instance).
unsafe impl Send for Fmu {}

impl Fmu {
    /// `fmi2Instantiate` with the recording logger; panics with the log if refused.
    pub fn instantiate(name: &str, fmu_type: fmi2Type, logging_on: bool) -> Fmu {
        let log = Box::new(Log::default());
        let functions = callbacks(&log);
        let name = CString::new(name).expect("no NUL");
        let guid = CString::new(GUID).expect("no NUL");
        let on = if logging_on { fmi2True } else { fmi2False };
        let c =
            unsafe { fmi2Instantiate(name.as_ptr(), fmu_type, guid.as_ptr(), c"".as_ptr(), &functions, fmi2False, on) };
        assert!(!c.is_null(), "fmi2Instantiate: {:?}", log.lock().unwrap());
        Fmu { c, log }
    }

    /// A Co-Simulation instance, logging off.
    pub fn new(name: &str) -> Fmu {
        Fmu::instantiate(name, fmi2CoSimulation, false)
    }

    /// Set up at t = 0 without a stop time, in initialisation mode.
    pub fn enter_initialization(&self) {
        self.ok(unsafe { fmi2SetupExperiment(self.c, fmi2False, 0.0, 0.0, fmi2False, 0.0) }, "fmi2SetupExperiment");
        self.ok(unsafe { fmi2EnterInitializationMode(self.c) }, "fmi2EnterInitializationMode");
    }

    pub fn exit_initialization(&self) {
        self.ok(unsafe { fmi2ExitInitializationMode(self.c) }, "fmi2ExitInitializationMode");
    }

    /// Set up at t = 0 and initialised with the parameters set so far.
    pub fn initialise(&self) {
        self.enter_initialization();
        self.exit_initialization();
    }

    pub fn take_log(&self) -> Vec<Logged> {
        std::mem::take(&mut *self.log.lock().unwrap_or_else(|e| e.into_inner()))
    }

    pub fn ok(&self, status: fmi2Status, what: &str) {
        assert_eq!(status, fmi2OK, "{what} failed; log: {:?}", self.take_log());
    }

    pub fn set_real(&self, name: &str, x: f64) -> fmi2Status {
        unsafe { fmi2SetReal(self.c, &real_vr(name), 1, &x) }
    }

    pub fn get_real(&self, name: &str) -> f64 {
        let mut x = f64::NAN;
        self.ok(unsafe { fmi2GetReal(self.c, &real_vr(name), 1, &mut x) }, name);
        x
    }

    pub fn set_integer(&self, name: &str, x: i32) -> fmi2Status {
        unsafe { fmi2SetInteger(self.c, &int_vr(name), 1, &x) }
    }

    pub fn get_integer(&self, name: &str) -> i32 {
        let mut x = i32::MIN;
        self.ok(unsafe { fmi2GetInteger(self.c, &int_vr(name), 1, &mut x) }, name);
        x
    }

    /// The input `name` and its first derivative, as a master that interpolates sets them.
    pub fn set_ramped_input(&self, name: &str, (value, rate): (f64, f64)) {
        self.ok(self.set_real(name, value), name);
        let order = 1;
        self.ok(unsafe { fmi2SetRealInputDerivatives(self.c, &real_vr(name), 1, &order, &rate) }, name);
    }

    pub fn do_step(&self, t: f64, h: f64) -> fmi2Status {
        unsafe { fmi2DoStep(self.c, t, h, fmi2True) }
    }

    /// The instance's FMU state, serialised (`fmi2GetFMUstate`, then `fmi2SerializeFMUstate`).
    pub fn serialized(&self) -> Vec<u8> {
        let mut state: fmi2FMUstate = std::ptr::null_mut();
        let mut size = 0usize;
        self.ok(unsafe { fmi2GetFMUstate(self.c, &mut state) }, "fmi2GetFMUstate");
        self.ok(unsafe { fmi2SerializedFMUstateSize(self.c, state, &mut size) }, "fmi2SerializedFMUstateSize");
        let mut bytes = vec![0u8; size];
        let status = unsafe { fmi2SerializeFMUstate(self.c, state, bytes.as_mut_ptr() as *mut fmi2Byte, size) };
        self.ok(status, "fmi2SerializeFMUstate");
        self.ok(unsafe { fmi2FreeFMUstate(self.c, &mut state) }, "fmi2FreeFMUstate");
        bytes
    }

    /// Sets the serialised FMU state `bytes` (`fmi2DeSerializeFMUstate`, then `fmi2SetFMUstate`).
    pub fn restore(&self, bytes: &[u8]) {
        let mut state: fmi2FMUstate = std::ptr::null_mut();
        let status =
            unsafe { fmi2DeSerializeFMUstate(self.c, bytes.as_ptr() as *const fmi2Byte, bytes.len(), &mut state) };
        self.ok(status, "fmi2DeSerializeFMUstate");
        self.ok(unsafe { fmi2SetFMUstate(self.c, state) }, "fmi2SetFMUstate");
        self.ok(unsafe { fmi2FreeFMUstate(self.c, &mut state) }, "fmi2FreeFMUstate");
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.c) };
    }
}
