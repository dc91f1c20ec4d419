//! Illegal use of the C ABI, as a careless or broken importer would commit it:
//! every such call must return fmi2Error (or NULL from fmi2Instantiate), log
//! why through the importer's logger, leave the instance as it was, and never
//! crash. The functions are called straight from `exports`, exactly as a C
//! importer calls them through the shared library.
//!
//! The last test runs random call sequences, good and bad mixed, against a
//! model of the FMI 2.0 Co-Simulation state machine.

#![allow(non_snake_case, non_upper_case_globals)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::ffi::CString;
use std::ptr::{null, null_mut};
use std::sync::{RwLock, RwLockReadGuard, RwLockWriteGuard};

use driveline_clunk::fmu::exports::*;
use driveline_clunk::fmu::GUID;
use driveline_clunk::fmu::types::*;
use driveline_clunk::fmu::variables::{Causality, VARIABLES, VarType, Variability};

// --- bytes allocated and not yet freed, per thread ------------------------------------

/// Counts the heap bytes each thread holds, so a test can prove that freeing
/// instances returns everything they and their FMU states allocated.
struct CountingAllocator;

thread_local! {
    static LIVE_BYTES: Cell<isize> = const { Cell::new(0) };
}

fn count(delta: isize) {
    let _ = LIVE_BYTES.try_with(|b| b.set(b.get() + delta));
}

fn live_bytes_on_this_thread() -> isize {
    LIVE_BYTES.with(|b| b.get())
}

// SAFETY: forwards to the system allocator and only counts.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            count(layout.size() as isize);
        }
        p
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc_zeroed(layout) };
        if !p.is_null() {
            count(layout.size() as isize);
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) };
        count(-(layout.size() as isize));
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            count(new_size as isize - layout.size() as isize);
        }
        p
    }
}

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

// --- handle reuse ----------------------------------------------------------------------

/// A freed instance's address can be handed out again by the next
/// fmi2Instantiate. Tests that call functions with freed handles take this
/// lock exclusively, so no other test's new instance can sit at such an
/// address meanwhile; all other tests share it.
static HANDLE_REUSE: RwLock<()> = RwLock::new(());

fn shared() -> RwLockReadGuard<'static, ()> {
    HANDLE_REUSE.read().unwrap_or_else(|e| e.into_inner())
}

fn exclusive() -> RwLockWriteGuard<'static, ()> {
    HANDLE_REUSE.write().unwrap_or_else(|e| e.into_inner())
}

// --- a recording logger ------------------------------------------------------------------

mod common;
use common::{Log, Logged, callbacks};

fn guid() -> CString {
    CString::new(GUID).expect("the GUID has no NUL")
}

/// Value reference of a variable of the given type, by name.
fn vr(var_type: VarType, name: &str) -> fmi2ValueReference {
    VARIABLES
        .iter()
        .find(|v| v.name == name && v.var_type() == var_type)
        .unwrap_or_else(|| panic!("no {var_type:?} variable {name}"))
        .vr
}

fn real(name: &str) -> fmi2ValueReference {
    vr(VarType::Real, name)
}

/// A value reference no variable of `var_type` has (the table uses small
/// numbers; the search starts far above them).
fn unknown_vr(var_type: VarType) -> fmi2ValueReference {
    (0..).map(|k| 900_000 + k).find(|r| !VARIABLES.iter().any(|v| v.vr == *r && v.var_type() == var_type)).expect("free vr")
}

// --- one instance, as an importer holds it ----------------------------------------------

/// A typical communication step of a master.
const STEP: f64 = 1e-3;
/// Three steps: enough to show a refused call left the instance able to run.
const STEPS_AFTER_REFUSALS: usize = 3;

struct Fmu {
    c: fmi2Component,
    log: Box<Log>,
    freed: bool,
}

/// fmi2Instantiate with everything chosen by the caller; returns the component
/// (maybe NULL) and what was logged.
fn instantiate_raw(name: fmi2String, fmu_type: fmi2Type, guid: fmi2String) -> (fmi2Component, Box<Log>) {
    let log = Box::new(Log::default());
    let functions = callbacks(&log);
    let c = unsafe { fmi2Instantiate(name, fmu_type, guid, c"".as_ptr(), &functions, fmi2False, fmi2False) };
    (c, log)
}

impl Fmu {
    fn new(name: &str) -> Fmu {
        let name = CString::new(name).expect("no NUL");
        let (c, log) = instantiate_raw(name.as_ptr(), fmi2CoSimulation, guid().as_ptr());
        assert!(!c.is_null(), "fmi2Instantiate failed: {:?}", log.lock().unwrap());
        Fmu { c, log, freed: false }
    }

    /// Instantiated, set up at t = 0 without stop time, initialised: in step complete.
    fn initialised(name: &str) -> Fmu {
        let fmu = Fmu::new(name);
        fmu.ok(unsafe { fmi2SetupExperiment(fmu.c, fmi2False, 0.0, 0.0, fmi2False, 0.0) }, "fmi2SetupExperiment");
        fmu.ok(unsafe { fmi2EnterInitializationMode(fmu.c) }, "fmi2EnterInitializationMode");
        fmu.ok(unsafe { fmi2ExitInitializationMode(fmu.c) }, "fmi2ExitInitializationMode");
        fmu
    }

    fn take_log(&self) -> Vec<Logged> {
        std::mem::take(&mut *self.log.lock().unwrap_or_else(|e| e.into_inner()))
    }

    fn ok(&self, status: fmi2Status, what: &str) {
        assert_eq!(status, fmi2OK, "{what} failed; log: {:?}", self.take_log());
    }

    /// The call was refused with fmi2Error, and a message from `function`
    /// containing `needle` reached the logger as an error.
    fn rejected(&self, status: fmi2Status, function: &str, needle: &str) {
        let log = self.take_log();
        assert_eq!(status, fmi2Error, "{function} ({needle}) was not refused; log: {log:?}");
        assert!(
            log.iter().any(|l| l.status == fmi2Error
                && l.category == "logStatusError"
                && l.message.starts_with(function)
                && l.message.contains(needle)),
            "{function}: no logged error containing {needle:?}; log: {log:?}"
        );
    }

    fn set_real(&self, vr: fmi2ValueReference, x: f64) -> fmi2Status {
        unsafe { fmi2SetReal(self.c, &vr, 1, &x) }
    }

    fn get_real(&self, vr: fmi2ValueReference) -> f64 {
        let mut x = f64::NAN;
        self.ok(unsafe { fmi2GetReal(self.c, &vr, 1, &mut x) }, "fmi2GetReal");
        x
    }

    fn get_integer(&self, vr: fmi2ValueReference) -> i32 {
        let mut x = i32::MIN;
        self.ok(unsafe { fmi2GetInteger(self.c, &vr, 1, &mut x) }, "fmi2GetInteger");
        x
    }

    fn time(&self) -> f64 {
        self.get_real(real("time"))
    }

    fn do_step(&self, t: f64, h: f64) -> fmi2Status {
        unsafe { fmi2DoStep(self.c, t, h, fmi2True) }
    }

    /// `n` accepted steps of `h` from the current time.
    fn steps(&self, n: usize, h: f64) {
        for _ in 0..n {
            let t = self.time();
            self.ok(self.do_step(t, h), "fmi2DoStep");
        }
    }

    /// After refused calls the instance still runs: it takes a few good steps.
    fn keeps_stepping(&self) {
        self.steps(STEPS_AFTER_REFUSALS, STEP);
        assert!(self.get_real(real("speed.engine")).is_finite());
    }

    fn get_state(&self) -> fmi2FMUstate {
        let mut s: fmi2FMUstate = null_mut();
        self.ok(unsafe { fmi2GetFMUstate(self.c, &mut s) }, "fmi2GetFMUstate");
        assert!(!s.is_null());
        s
    }

    fn free(&mut self) {
        unsafe { fmi2FreeInstance(self.c) };
        self.freed = true;
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        if !self.freed {
            unsafe { fmi2FreeInstance(self.c) };
        }
    }
}

// --- handles -------------------------------------------------------------------------------

#[test]
fn a_null_component_is_refused_by_every_function() {
    let _guard = shared();
    let c: fmi2Component = null_mut();
    let vr = 0u32;
    let mut real_out = 0.0;
    let mut int_out = 0;
    let mut status_out = fmi2OK;
    let mut string_out: fmi2String = null();
    let mut state: fmi2FMUstate = null_mut();
    let mut size = 0usize;
    let mut event_info = fmi2EventInfo {
        newDiscreteStatesNeeded: 0,
        terminateSimulation: 0,
        nominalsOfContinuousStatesChanged: 0,
        valuesOfContinuousStatesChanged: 0,
        nextEventTimeDefined: 0,
        nextEventTime: 0.0,
    };
    let mut flag = fmi2False;
    let statuses = unsafe {
        [
            ("fmi2SetDebugLogging", fmi2SetDebugLogging(c, fmi2True, 0, null())),
            ("fmi2SetupExperiment", fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0)),
            ("fmi2EnterInitializationMode", fmi2EnterInitializationMode(c)),
            ("fmi2ExitInitializationMode", fmi2ExitInitializationMode(c)),
            ("fmi2Terminate", fmi2Terminate(c)),
            ("fmi2Reset", fmi2Reset(c)),
            ("fmi2GetReal", fmi2GetReal(c, &vr, 1, &mut real_out)),
            ("fmi2GetInteger", fmi2GetInteger(c, &vr, 1, &mut int_out)),
            ("fmi2GetBoolean", fmi2GetBoolean(c, &vr, 1, &mut int_out)),
            ("fmi2GetString", fmi2GetString(c, &vr, 1, &mut string_out)),
            ("fmi2SetReal", fmi2SetReal(c, &vr, 1, &real_out)),
            ("fmi2SetInteger", fmi2SetInteger(c, &vr, 1, &int_out)),
            ("fmi2SetBoolean", fmi2SetBoolean(c, &vr, 1, &int_out)),
            ("fmi2SetString", fmi2SetString(c, &vr, 1, &string_out)),
            ("fmi2GetFMUstate", fmi2GetFMUstate(c, &mut state)),
            ("fmi2SetFMUstate", fmi2SetFMUstate(c, state)),
            ("fmi2FreeFMUstate", fmi2FreeFMUstate(c, &mut state)),
            ("fmi2SerializedFMUstateSize", fmi2SerializedFMUstateSize(c, state, &mut size)),
            ("fmi2SerializeFMUstate", fmi2SerializeFMUstate(c, state, null_mut(), 0)),
            ("fmi2DeSerializeFMUstate", fmi2DeSerializeFMUstate(c, null(), 0, &mut state)),
            ("fmi2GetDirectionalDerivative", fmi2GetDirectionalDerivative(c, null(), 0, null(), 0, null(), null_mut())),
            ("fmi2EnterEventMode", fmi2EnterEventMode(c)),
            ("fmi2NewDiscreteStates", fmi2NewDiscreteStates(c, &mut event_info)),
            ("fmi2EnterContinuousTimeMode", fmi2EnterContinuousTimeMode(c)),
            ("fmi2CompletedIntegratorStep", fmi2CompletedIntegratorStep(c, fmi2True, &mut flag, &mut flag)),
            ("fmi2SetTime", fmi2SetTime(c, 0.0)),
            ("fmi2SetContinuousStates", fmi2SetContinuousStates(c, null(), 0)),
            ("fmi2GetDerivatives", fmi2GetDerivatives(c, null_mut(), 0)),
            ("fmi2GetEventIndicators", fmi2GetEventIndicators(c, null_mut(), 0)),
            ("fmi2GetContinuousStates", fmi2GetContinuousStates(c, null_mut(), 0)),
            ("fmi2GetNominalsOfContinuousStates", fmi2GetNominalsOfContinuousStates(c, null_mut(), 0)),
            ("fmi2SetRealInputDerivatives", fmi2SetRealInputDerivatives(c, null(), 0, null(), null())),
            ("fmi2GetRealOutputDerivatives", fmi2GetRealOutputDerivatives(c, null(), 0, null(), null_mut())),
            ("fmi2DoStep", fmi2DoStep(c, 0.0, STEP, fmi2True)),
            ("fmi2CancelStep", fmi2CancelStep(c)),
            ("fmi2GetStatus", fmi2GetStatus(c, fmi2DoStepStatus, &mut status_out)),
            ("fmi2GetRealStatus", fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &mut real_out)),
            ("fmi2GetIntegerStatus", fmi2GetIntegerStatus(c, fmi2DoStepStatus, &mut int_out)),
            ("fmi2GetBooleanStatus", fmi2GetBooleanStatus(c, fmi2Terminated, &mut flag)),
            ("fmi2GetStringStatus", fmi2GetStringStatus(c, fmi2PendingStatus, &mut string_out)),
        ]
    };
    for (function, status) in statuses {
        assert_eq!(status, fmi2Error, "{function}(NULL, ...)");
    }
    assert!(state.is_null(), "no FMU state was made for a null component");
    // Nothing to free, nothing to crash on.
    unsafe { fmi2FreeInstance(null_mut()) };
}

#[test]
fn a_foreign_pointer_is_refused_without_being_read() {
    let _guard = shared();
    // Looks like memory, but no fmi2Instantiate ever returned it; 512 bytes
    // would hold any header a careless implementation might read.
    let mut not_an_instance = [0u64; 64];
    let c = not_an_instance.as_mut_ptr() as fmi2Component;
    assert_eq!(unsafe { fmi2EnterInitializationMode(c) }, fmi2Error);
    assert_eq!(unsafe { fmi2DoStep(c, 0.0, STEP, fmi2True) }, fmi2Error);
    unsafe { fmi2FreeInstance(c) };
    assert!(not_an_instance.iter().all(|w| *w == 0), "the foreign memory was not written");
}

#[test]
fn an_fmu_state_is_not_an_instance_and_an_instance_is_not_an_fmu_state() {
    let _guard = shared();
    let fmu = Fmu::initialised("kinds");
    let state = fmu.get_state();
    let as_component = state as fmi2Component;
    assert_eq!(unsafe { fmi2DoStep(as_component, 0.0, STEP, fmi2True) }, fmi2Error);
    assert_eq!(unsafe { fmi2Reset(as_component) }, fmi2Error);
    // Freeing a state handle as an instance must neither free nor corrupt it.
    unsafe { fmi2FreeInstance(as_component) };
    fmu.rejected(unsafe { fmi2SetFMUstate(fmu.c, fmu.c as fmi2FMUstate) }, "fmi2SetFMUstate", "not an FMU state of this instance");
    let mut instance_as_state = fmu.c as fmi2FMUstate;
    fmu.rejected(unsafe { fmi2FreeFMUstate(fmu.c, &mut instance_as_state) }, "fmi2FreeFMUstate", "not an FMU state");
    let mut size = 0;
    fmu.rejected(unsafe { fmi2SerializedFMUstateSize(fmu.c, fmu.c as fmi2FMUstate, &mut size) }, "fmi2SerializedFMUstateSize", "not an FMU state");
    // fmi2GetFMUstate handed an instance for reuse makes a new state and leaves the instance alone.
    let mut reuse = fmu.c as fmi2FMUstate;
    fmu.ok(unsafe { fmi2GetFMUstate(fmu.c, &mut reuse) }, "fmi2GetFMUstate");
    assert!(!std::ptr::eq(reuse, fmu.c) && !reuse.is_null(), "a new state, not the instance");
    fmu.keeps_stepping();
    // The state survived all of it.
    fmu.ok(unsafe { fmi2SetFMUstate(fmu.c, state) }, "fmi2SetFMUstate");
    assert_eq!(fmu.time(), 0.0);
    let mut s = state;
    fmu.ok(unsafe { fmi2FreeFMUstate(fmu.c, &mut s) }, "fmi2FreeFMUstate");
    fmu.ok(unsafe { fmi2FreeFMUstate(fmu.c, &mut reuse) }, "fmi2FreeFMUstate");
}

#[test]
fn an_fmu_state_of_another_instance_is_refused() {
    let _guard = shared();
    let a = Fmu::initialised("owner");
    let b = Fmu::initialised("other");
    let state = a.get_state();
    b.rejected(unsafe { fmi2SetFMUstate(b.c, state) }, "fmi2SetFMUstate", "not an FMU state of this instance");
    let mut s = state;
    b.rejected(unsafe { fmi2FreeFMUstate(b.c, &mut s) }, "fmi2FreeFMUstate", "not an FMU state of this instance");
    assert_eq!(s, state, "the importer's handle is left as it was");
    a.ok(unsafe { fmi2SetFMUstate(a.c, state) }, "the owner can still use it");
    a.ok(unsafe { fmi2FreeFMUstate(a.c, &mut s) }, "fmi2FreeFMUstate");
    assert!(s.is_null(), "fmi2FreeFMUstate clears the importer's handle");
}

#[test]
fn freeing_an_instance_twice_does_not_crash_and_its_handle_stays_dead() {
    let _guard = exclusive();
    let mut fmu = Fmu::initialised("double free");
    let c = fmu.c;
    fmu.free();
    unsafe { fmi2FreeInstance(c) };
    unsafe { fmi2FreeInstance(c) };
    assert_eq!(unsafe { fmi2DoStep(c, 0.0, STEP, fmi2True) }, fmi2Error);
    assert_eq!(unsafe { fmi2Reset(c) }, fmi2Error);
    let mut x = 0.0;
    let vr = real("speed.engine");
    assert_eq!(unsafe { fmi2GetReal(c, &vr, 1, &mut x) }, fmi2Error);
    assert!(fmu.take_log().iter().all(|l| l.status < fmi2Error), "a freed instance logs nothing more");
}

/// Makes the allocations the FMU keeps for the life of the process (the live-handle
/// registry's first node, the value-reference index built on first lookup), so a leak
/// measurement that follows sees only what its own calls hold.
fn warm_up_lasting_allocations() {
    let fmu = Fmu::initialised("warm-up");
    fmu.get_real(real("speed.engine"));
}

#[test]
fn freeing_an_instance_frees_the_fmu_states_it_still_holds() {
    let _guard = exclusive();
    warm_up_lasting_allocations();
    let before = live_bytes_on_this_thread();
    {
        let fmu = Fmu::initialised("leaves states behind");
        fmu.keeps_stepping();
        let _kept = fmu.get_state();
        let mut from_bytes: fmi2FMUstate = null_mut();
        let bytes = {
            let s = fmu.get_state();
            let mut size = 0;
            fmu.ok(unsafe { fmi2SerializedFMUstateSize(fmu.c, s, &mut size) }, "size");
            let mut b = vec![0 as fmi2Byte; size];
            fmu.ok(unsafe { fmi2SerializeFMUstate(fmu.c, s, b.as_mut_ptr(), size) }, "serialize");
            b
        };
        fmu.ok(unsafe { fmi2DeSerializeFMUstate(fmu.c, bytes.as_ptr(), bytes.len(), &mut from_bytes) }, "deserialize");
        // The fmu goes out of scope with three FMU states never freed by fmi2FreeFMUstate.
    }
    assert_eq!(live_bytes_on_this_thread(), before, "heap bytes still held after fmi2FreeInstance");
}

// --- fmi2Instantiate ------------------------------------------------------------------------

#[test]
fn instantiate_refuses_a_wrong_guid() {
    let _guard = shared();
    let (c, log) = instantiate_raw(c"wrong guid".as_ptr(), fmi2CoSimulation, c"{00000000-0000-0000-0000-000000000000}".as_ptr());
    assert!(c.is_null());
    let log = log.lock().unwrap();
    assert!(log.iter().any(|l| l.status == fmi2Error && l.message.contains("does not match")), "{log:?}");
}

#[test]
fn instantiate_refuses_a_null_guid() {
    let _guard = shared();
    let (c, log) = instantiate_raw(c"null guid".as_ptr(), fmi2CoSimulation, null());
    assert!(c.is_null());
    assert!(log.lock().unwrap().iter().any(|l| l.status == fmi2Error && l.message.contains("GUID")));
}

#[test]
fn instantiate_refuses_an_unknown_type() {
    let _guard = shared();
    let (c, log) = instantiate_raw(c"unknown type".as_ptr(), 7, guid().as_ptr());
    assert!(c.is_null());
    let log = log.lock().unwrap();
    assert!(log.iter().any(|l| l.status == fmi2Error && l.message.contains("neither fmi2ModelExchange")), "{log:?}");
}

#[test]
fn instantiate_refuses_a_missing_or_empty_instance_name() {
    let _guard = shared();
    for name in [null(), c"".as_ptr()] {
        let (c, log) = instantiate_raw(name, fmi2CoSimulation, guid().as_ptr());
        assert!(c.is_null());
        assert!(log.lock().unwrap().iter().any(|l| l.status == fmi2Error && l.message.contains("instanceName")));
    }
}

#[test]
fn instantiate_refuses_missing_callbacks() {
    let _guard = shared();
    let c = unsafe {
        fmi2Instantiate(c"no callbacks".as_ptr(), fmi2CoSimulation, guid().as_ptr(), c"".as_ptr(), null(), fmi2False, fmi2False)
    };
    assert!(c.is_null());
}

// --- arrays and value references -----------------------------------------------------------

#[test]
fn null_arrays_with_a_nonzero_length_are_refused() {
    let _guard = shared();
    let fmu = Fmu::initialised("null arrays");
    let vr = real("speed.engine");
    let int_vr = vr_int("lash.gear3.contact");
    let input = real("engineTorque");
    let mut x = 0.0;
    let mut i = 0;
    let mut s: fmi2String = null();
    let one = 1.0;
    let order = 1;
    unsafe {
        fmu.rejected(fmi2GetReal(fmu.c, null(), 1, &mut x), "fmi2GetReal", "vr is a null pointer");
        fmu.rejected(fmi2GetReal(fmu.c, &vr, 1, null_mut()), "fmi2GetReal", "value is a null pointer");
        fmu.rejected(fmi2GetInteger(fmu.c, null(), 1, &mut i), "fmi2GetInteger", "vr is a null pointer");
        fmu.rejected(fmi2GetInteger(fmu.c, &int_vr, 1, null_mut()), "fmi2GetInteger", "value is a null pointer");
        fmu.rejected(fmi2GetBoolean(fmu.c, null(), 1, &mut i), "fmi2GetBoolean", "vr is a null pointer");
        fmu.rejected(fmi2GetBoolean(fmu.c, &vr, 1, null_mut()), "fmi2GetBoolean", "value is a null pointer");
        fmu.rejected(fmi2GetString(fmu.c, null(), 1, &mut s), "fmi2GetString", "vr is a null pointer");
        fmu.rejected(fmi2GetString(fmu.c, &vr, 1, null_mut()), "fmi2GetString", "value is a null pointer");
        fmu.rejected(fmi2SetReal(fmu.c, null(), 1, &one), "fmi2SetReal", "vr is a null pointer");
        fmu.rejected(fmi2SetReal(fmu.c, &input, 1, null()), "fmi2SetReal", "value is a null pointer");
        fmu.rejected(fmi2SetInteger(fmu.c, null(), 1, &i), "fmi2SetInteger", "vr is a null pointer");
        fmu.rejected(fmi2SetInteger(fmu.c, &int_vr, 1, null()), "fmi2SetInteger", "value is a null pointer");
        fmu.rejected(fmi2SetBoolean(fmu.c, null(), 1, &i), "fmi2SetBoolean", "vr is a null pointer");
        fmu.rejected(fmi2SetBoolean(fmu.c, &vr, 1, null()), "fmi2SetBoolean", "value is a null pointer");
        fmu.rejected(fmi2SetString(fmu.c, null(), 1, &s), "fmi2SetString", "vr is a null pointer");
        fmu.rejected(fmi2SetString(fmu.c, &vr, 1, null()), "fmi2SetString", "value is a null pointer");
        fmu.rejected(fmi2SetRealInputDerivatives(fmu.c, null(), 1, &order, &one), "fmi2SetRealInputDerivatives", "vr is a null pointer");
        fmu.rejected(fmi2SetRealInputDerivatives(fmu.c, &input, 1, null(), &one), "fmi2SetRealInputDerivatives", "order is a null pointer");
        fmu.rejected(fmi2SetRealInputDerivatives(fmu.c, &input, 1, &order, null()), "fmi2SetRealInputDerivatives", "value is a null pointer");
        fmu.rejected(fmi2SetDebugLogging(fmu.c, fmi2True, 2, null()), "fmi2SetDebugLogging", "categories is a null pointer");
        let null_name: fmi2String = null();
        fmu.rejected(fmi2SetDebugLogging(fmu.c, fmi2True, 1, &null_name), "fmi2SetDebugLogging", "null pointer");
        // Length zero needs no array at all.
        fmu.ok(fmi2GetReal(fmu.c, null(), 0, null_mut()), "fmi2GetReal of nothing");
        fmu.ok(fmi2SetReal(fmu.c, null(), 0, null()), "fmi2SetReal of nothing");
        fmu.ok(fmi2GetString(fmu.c, null(), 0, null_mut()), "fmi2GetString of nothing");
    }
    fmu.keeps_stepping();
}

fn vr_int(name: &str) -> fmi2ValueReference {
    vr(VarType::Integer, name)
}

fn vr_bool(name: &str) -> fmi2ValueReference {
    vr(VarType::Boolean, name)
}

#[test]
fn unknown_value_references_are_refused() {
    let _guard = shared();
    let fmu = Fmu::initialised("unknown vr");
    let (r, i, b) = (unknown_vr(VarType::Real), unknown_vr(VarType::Integer), unknown_vr(VarType::Boolean));
    let mut x = 0.0;
    let mut n = 0;
    let mut s: fmi2String = null();
    unsafe {
        fmu.rejected(fmi2GetReal(fmu.c, &r, 1, &mut x), "fmi2GetReal", "unknown value reference");
        fmu.rejected(fmi2SetReal(fmu.c, &r, 1, &x), "fmi2SetReal", "unknown value reference");
        fmu.rejected(fmi2GetInteger(fmu.c, &i, 1, &mut n), "fmi2GetInteger", "unknown value reference");
        fmu.rejected(fmi2SetInteger(fmu.c, &i, 1, &n), "fmi2SetInteger", "unknown value reference");
        fmu.rejected(fmi2GetBoolean(fmu.c, &b, 1, &mut n), "fmi2GetBoolean", "unknown value reference");
        fmu.rejected(fmi2SetBoolean(fmu.c, &b, 1, &n), "fmi2SetBoolean", "unknown value reference");
        // The FMU has no String variables at all.
        let zero = 0;
        fmu.rejected(fmi2GetString(fmu.c, &zero, 1, &mut s), "fmi2GetString", "unknown value reference");
        fmu.rejected(fmi2SetString(fmu.c, &zero, 1, &s), "fmi2SetString", "unknown value reference");
        fmu.rejected(fmi2SetRealInputDerivatives(fmu.c, &r, 1, &1, &x), "fmi2SetRealInputDerivatives", "unknown value reference");
        // A good and a bad reference in one call: refused as a whole, nothing written.
        let vrs = [real("speed.engine"), r];
        let mut out = [-1.0; 2];
        fmu.rejected(fmi2GetReal(fmu.c, vrs.as_ptr(), 2, out.as_mut_ptr()), "fmi2GetReal", "unknown value reference");
    }
    fmu.keeps_stepping();
}

#[test]
fn a_value_reference_of_another_type_is_refused() {
    let _guard = shared();
    let fmu = Fmu::initialised("wrong types");
    let torque = real("engineTorque");
    let impacts = vr_int("lash.finalDrive.impacts");
    assert!(!VARIABLES.iter().any(|v| v.vr == torque && v.var_type() != VarType::Real), "engineTorque's vr is Real only");
    assert!(!VARIABLES.iter().any(|v| v.vr == impacts && v.var_type() != VarType::Integer), "the impact counter's vr is Integer only");
    let mut n = 0;
    let mut x = 0.0;
    unsafe {
        fmu.rejected(fmi2GetInteger(fmu.c, &torque, 1, &mut n), "fmi2GetInteger", "of type");
        fmu.rejected(fmi2SetInteger(fmu.c, &torque, 1, &n), "fmi2SetInteger", "of type");
        fmu.rejected(fmi2GetBoolean(fmu.c, &torque, 1, &mut n), "fmi2GetBoolean", "of type");
        fmu.rejected(fmi2SetBoolean(fmu.c, &torque, 1, &n), "fmi2SetBoolean", "of type");
        fmu.rejected(fmi2GetReal(fmu.c, &impacts, 1, &mut x), "fmi2GetReal", "of type");
        fmu.rejected(fmi2SetReal(fmu.c, &impacts, 1, &x), "fmi2SetReal", "of type");
    }
    fmu.keeps_stepping();
}

// --- the state machine ---------------------------------------------------------------------

#[test]
fn calls_out_of_order_before_initialisation_are_refused() {
    let _guard = shared();
    let fmu = Fmu::new("out of order");
    let mut x = 0.0;
    let mut status = fmi2OK;
    let vr = real("speed.engine");
    unsafe {
        fmu.rejected(fmi2ExitInitializationMode(fmu.c), "fmi2ExitInitializationMode", "state instantiated");
        fmu.rejected(fmi2DoStep(fmu.c, 0.0, STEP, fmi2True), "fmi2DoStep", "state instantiated");
        fmu.rejected(fmi2Terminate(fmu.c), "fmi2Terminate", "state instantiated");
        fmu.rejected(fmi2GetReal(fmu.c, &vr, 1, &mut x), "fmi2GetReal", "state instantiated");
        fmu.rejected(fmi2GetStatus(fmu.c, fmi2DoStepStatus, &mut status), "fmi2GetStatus", "state instantiated");
        fmu.ok(fmi2EnterInitializationMode(fmu.c), "fmi2EnterInitializationMode");
        fmu.rejected(fmi2EnterInitializationMode(fmu.c), "fmi2EnterInitializationMode", "initialization mode");
        fmu.rejected(fmi2SetupExperiment(fmu.c, fmi2False, 0.0, 0.0, fmi2False, 0.0), "fmi2SetupExperiment", "initialization mode");
        fmu.rejected(fmi2DoStep(fmu.c, 0.0, STEP, fmi2True), "fmi2DoStep", "initialization mode");
        fmu.rejected(fmi2Terminate(fmu.c), "fmi2Terminate", "initialization mode");
        fmu.ok(fmi2ExitInitializationMode(fmu.c), "fmi2ExitInitializationMode");
        fmu.rejected(fmi2ExitInitializationMode(fmu.c), "fmi2ExitInitializationMode", "step complete");
        fmu.rejected(fmi2EnterInitializationMode(fmu.c), "fmi2EnterInitializationMode", "step complete");
    }
    fmu.keeps_stepping();
}

#[test]
fn calls_after_terminate_are_refused_until_reset() {
    let _guard = shared();
    let fmu = Fmu::initialised("terminated");
    fmu.keeps_stepping();
    fmu.ok(unsafe { fmi2Terminate(fmu.c) }, "fmi2Terminate");
    let t = fmu.time();
    let speed_before = fmu.get_real(real("speed.engine"));
    unsafe {
        fmu.rejected(fmi2DoStep(fmu.c, t, STEP, fmi2True), "fmi2DoStep", "state terminated");
        fmu.rejected(fmi2Terminate(fmu.c), "fmi2Terminate", "state terminated");
        fmu.rejected(fmu.set_real(real("engineTorque"), 10.0), "fmi2SetReal", "state terminated");
        fmu.rejected(fmi2SetRealInputDerivatives(fmu.c, &real("engineTorque"), 1, &1, &1.0), "fmi2SetRealInputDerivatives", "state terminated");
        fmu.rejected(fmi2EnterInitializationMode(fmu.c), "fmi2EnterInitializationMode", "state terminated");
        fmu.rejected(fmi2ExitInitializationMode(fmu.c), "fmi2ExitInitializationMode", "state terminated");
        fmu.rejected(fmi2SetupExperiment(fmu.c, fmi2False, 0.0, 0.0, fmi2False, 0.0), "fmi2SetupExperiment", "state terminated");
    }
    // Outputs stay readable after the run, unchanged.
    assert_eq!(fmu.get_real(real("speed.engine")).to_bits(), speed_before.to_bits());
    assert_eq!(fmu.time(), t);
    fmu.ok(unsafe { fmi2Reset(fmu.c) }, "fmi2Reset");
    fmu.ok(unsafe { fmi2SetupExperiment(fmu.c, fmi2False, 0.0, 0.0, fmi2False, 0.0) }, "fmi2SetupExperiment after reset");
    fmu.ok(unsafe { fmi2EnterInitializationMode(fmu.c) }, "fmi2EnterInitializationMode");
    fmu.ok(unsafe { fmi2ExitInitializationMode(fmu.c) }, "fmi2ExitInitializationMode");
    assert_eq!(fmu.time(), 0.0, "a reset run starts over");
    fmu.keeps_stepping();
}

#[test]
fn bad_experiment_setups_are_refused() {
    let _guard = shared();
    let fmu = Fmu::new("setup");
    unsafe {
        fmu.rejected(fmi2SetupExperiment(fmu.c, fmi2False, 0.0, f64::NAN, fmi2False, 0.0), "fmi2SetupExperiment", "startTime");
        fmu.rejected(fmi2SetupExperiment(fmu.c, fmi2False, 0.0, f64::INFINITY, fmi2False, 0.0), "fmi2SetupExperiment", "startTime");
        fmu.rejected(fmi2SetupExperiment(fmu.c, fmi2False, 0.0, 1.0, fmi2True, 0.5), "fmi2SetupExperiment", "stopTime");
        fmu.rejected(fmi2SetupExperiment(fmu.c, fmi2False, 0.0, 0.0, fmi2True, f64::NAN), "fmi2SetupExperiment", "stopTime");
        fmu.rejected(fmi2SetupExperiment(fmu.c, fmi2True, 0.0, 0.0, fmi2False, 0.0), "fmi2SetupExperiment", "tolerance");
        fmu.rejected(fmi2SetupExperiment(fmu.c, fmi2True, -1e-6, 0.0, fmi2False, 0.0), "fmi2SetupExperiment", "tolerance");
        fmu.rejected(fmi2SetupExperiment(fmu.c, fmi2True, f64::NAN, 0.0, fmi2False, 0.0), "fmi2SetupExperiment", "tolerance");
        // An undefined tolerance or stop time may hold anything.
        fmu.ok(fmi2SetupExperiment(fmu.c, fmi2False, f64::NAN, 0.0, fmi2False, f64::NAN), "fmi2SetupExperiment");
    }
}

// --- fmi2DoStep ------------------------------------------------------------------------------

#[test]
fn bad_step_sizes_and_communication_points_are_refused() {
    let _guard = shared();
    let fmu = Fmu::initialised("do step");
    let speed = real("speed.engine");
    let before = fmu.get_real(speed);
    let cases: [(f64, f64, &str); 11] = [
        (0.0, 0.0, "must be > 0"),
        (0.0, -STEP, "must be > 0"),
        (0.0, -0.0, "must be > 0"),
        (0.0, f64::NAN, "must be finite"),
        (0.0, f64::INFINITY, "must be finite"),
        (0.0, f64::NEG_INFINITY, "must be finite"),
        (f64::NAN, STEP, "must be finite"),
        (f64::INFINITY, STEP, "must be finite"),
        (-STEP, STEP, "does not match"),
        (-1.0, STEP, "does not match"),
        (0.5, STEP, "does not match"),
    ];
    for (t, h, needle) in cases {
        fmu.rejected(fmu.do_step(t, h), "fmi2DoStep", needle);
    }
    assert_eq!(fmu.time(), 0.0, "no refused step moved the time");
    assert_eq!(fmu.get_real(speed).to_bits(), before.to_bits(), "no refused step changed the state");
    fmu.keeps_stepping();
    let t = fmu.time();
    // A communication point a whole step behind or ahead is a different time.
    fmu.rejected(fmu.do_step(t - STEP, STEP), "fmi2DoStep", "does not match");
    fmu.rejected(fmu.do_step(t + STEP, STEP), "fmi2DoStep", "does not match");
}

#[test]
fn a_communication_point_off_by_round_off_is_accepted() {
    let _guard = shared();
    let fmu = Fmu::initialised("round-off");
    // 1e-14 s is far below any step a master would take, but above one ulp of
    // 0 and of 1e-3: a master's accumulated time differs by about that much.
    fmu.ok(fmu.do_step(1e-14, STEP), "fmi2DoStep at 1e-14 instead of 0");
    let t = fmu.time();
    fmu.ok(fmu.do_step(t + 1e-14, STEP), "fmi2DoStep 1e-14 after the FMU's time");
    let t = fmu.time();
    fmu.ok(fmu.do_step(t - 1e-14, STEP), "fmi2DoStep 1e-14 before the FMU's time");
    // A master that adds 0.1 ten times reaches 0.9999999999999999, not 1.
    let mut master_time = fmu.time();
    for _ in 0..10 {
        fmu.ok(fmu.do_step(master_time, 0.1), "fmi2DoStep at the master's accumulated time");
        master_time += 0.1;
    }
}

#[test]
fn a_step_past_the_stop_time_is_refused() {
    let _guard = shared();
    let fmu = Fmu::new("stop time");
    // Room for exactly two steps.
    let stop = 2.0 * STEP;
    unsafe {
        fmu.ok(fmi2SetupExperiment(fmu.c, fmi2False, 0.0, 0.0, fmi2True, stop), "fmi2SetupExperiment");
        fmu.ok(fmi2EnterInitializationMode(fmu.c), "enter");
        fmu.ok(fmi2ExitInitializationMode(fmu.c), "exit");
    }
    fmu.steps(2, STEP);
    let t = fmu.time();
    fmu.rejected(fmu.do_step(t, STEP), "fmi2DoStep", "stopTime");
    assert_eq!(fmu.time(), t);
}

// --- setting variables ---------------------------------------------------------------------

#[test]
fn a_fixed_parameter_cannot_be_set_after_initialisation() {
    let _guard = shared();
    let fmu = Fmu::initialised("fixed parameter");
    let inertia = real("inertia.engine");
    let old = fmu.get_real(inertia);
    fmu.rejected(fmu.set_real(inertia, old * 2.0), "fmi2SetReal", "fixed parameter");
    assert_eq!(fmu.get_real(inertia), old, "the fixed parameter kept its value");
    let contact_model = vr_int("contact.model");
    let old_model = fmu.get_integer(contact_model);
    fmu.rejected(unsafe { fmi2SetInteger(fmu.c, &contact_model, 1, &(1 - old_model)) }, "fmi2SetInteger", "fixed parameter");
    assert_eq!(fmu.get_integer(contact_model), old_model);
    let road = vr_bool("road.enabled");
    fmu.rejected(unsafe { fmi2SetBoolean(fmu.c, &road, 1, &fmi2False) }, "fmi2SetBoolean", "fixed parameter");
    fmu.keeps_stepping();
    // A tunable one can.
    let oil = real("transaxle.oilTemperature");
    // 350 K lies inside the declared 220..450 K.
    fmu.ok(fmu.set_real(oil, 350.0), "fmi2SetReal of a tunable parameter");
    assert_eq!(fmu.get_real(oil), 350.0);
    fmu.keeps_stepping();
}

#[test]
fn outputs_calculated_parameters_and_time_cannot_be_set() {
    let _guard = shared();
    let fmu = Fmu::initialised("not settable");
    for name in ["speed.engine", "torque.finalDrive", "ratio.gear3", "time"] {
        let vr = real(name);
        let old = fmu.get_real(vr);
        fmu.rejected(fmu.set_real(vr, old + 1.0), "fmi2SetReal", "cannot be set");
        assert_eq!(fmu.get_real(vr).to_bits(), old.to_bits(), "{name} kept its value");
    }
    let contact = vr_int("lash.finalDrive.contact");
    fmu.rejected(unsafe { fmi2SetInteger(fmu.c, &contact, 1, &0) }, "fmi2SetInteger", "cannot be set");
    let sticking = vr_bool("clutch.sticking");
    fmu.rejected(unsafe { fmi2SetBoolean(fmu.c, &sticking, 1, &fmi2True) }, "fmi2SetBoolean", "cannot be set");
    fmu.rejected(unsafe { fmi2SetRealInputDerivatives(fmu.c, &real("speed.engine"), 1, &1, &0.0) }, "fmi2SetRealInputDerivatives", "not an input");
    fmu.keeps_stepping();
}

#[test]
fn non_finite_and_out_of_range_inputs_are_refused() {
    let _guard = shared();
    let fmu = Fmu::initialised("bad inputs");
    let torque = real("engineTorque");
    // Any in-range value to compare against; the bad ones below lie beyond ±1000 N.m.
    fmu.ok(fmu.set_real(torque, 40.0), "fmi2SetReal(engineTorque)");
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        fmu.rejected(fmu.set_real(torque, bad), "fmi2SetReal", "not a finite number");
        assert_eq!(fmu.get_real(torque), 40.0, "engineTorque kept 40 N.m after {bad}");
    }
    for bad in [1e4, -1e4] {
        fmu.rejected(fmu.set_real(torque, bad), "fmi2SetReal", "allowed range");
        assert_eq!(fmu.get_real(torque), 40.0);
    }
    let drag = real("roadDragTorque");
    fmu.rejected(fmu.set_real(drag, f64::NAN), "fmi2SetReal", "not a finite number");
    for bad in [f64::NAN, f64::INFINITY] {
        fmu.rejected(unsafe { fmi2SetRealInputDerivatives(fmu.c, &torque, 1, &1, &bad) }, "fmi2SetRealInputDerivatives", "not finite");
    }
    fmu.rejected(unsafe { fmi2SetRealInputDerivatives(fmu.c, &torque, 1, &2, &1.0) }, "fmi2SetRealInputDerivatives", "order 2");
    fmu.keeps_stepping();
    assert!(fmu.get_real(real("speed.engine")).is_finite());
}

#[test]
fn out_of_range_parameters_are_refused_and_the_old_value_kept() {
    let _guard = shared();
    let fmu = Fmu::new("bad parameters");
    let cases: [(&str, f64, &str); 8] = [
        ("inertia.engine", -0.1, "allowed range"),
        ("inertia.engine", 0.0, "allowed range"),
        ("inertia.engine", f64::NAN, "not a finite number"),
        ("solver.tolerance", 0.0, "allowed range"),
        ("solver.tolerance", -1e-6, "allowed range"),
        ("contact.sigma", 0.0, "allowed range"),
        ("contact.sigma", -1.0, "allowed range"),
        ("gear3.backlash", f64::INFINITY, "not a finite number"),
    ];
    // Refused in the instantiated state...
    for (name, bad, needle) in cases {
        fmu.rejected(fmu.set_real(real(name), bad), "fmi2SetReal", needle);
    }
    let contact_model = vr_int("contact.model");
    fmu.rejected(unsafe { fmi2SetInteger(fmu.c, &contact_model, 1, &2) }, "fmi2SetInteger", "allowed values");
    let solver_method = vr_int("solver.method");
    fmu.rejected(unsafe { fmi2SetInteger(fmu.c, &solver_method, 1, &-1) }, "fmi2SetInteger", "allowed values");
    fmu.ok(unsafe { fmi2EnterInitializationMode(fmu.c) }, "fmi2EnterInitializationMode");
    let defaults = driveline_clunk::model::params::Params::default();
    assert_eq!(fmu.get_real(real("inertia.engine")), defaults.inertia_engine);
    assert_eq!(fmu.get_real(real("solver.tolerance")), defaults.tolerance);
    assert_eq!(fmu.get_real(real("contact.sigma")), defaults.smoothing_sigma);
    assert_eq!(fmu.get_real(real("gear3.backlash")), defaults.gear3_backlash);
    assert_eq!(fmu.get_integer(contact_model), defaults.contact_model as i32);
    assert_eq!(fmu.get_integer(solver_method), defaults.solver_method as i32);
    // ...and in initialisation mode.
    for (name, bad, needle) in cases {
        let before = fmu.get_real(real(name));
        fmu.rejected(fmu.set_real(real(name), bad), "fmi2SetReal", needle);
        assert_eq!(fmu.get_real(real(name)), before, "{name} kept its value");
    }
    // A batch with one bad value is refused whole.
    let vrs = [real("engineTorque"), real("inertia.engine")];
    // A valid torque and an impossible inertia.
    let values = [12.0, -1.0];
    let torque_before = fmu.get_real(vrs[0]);
    fmu.rejected(unsafe { fmi2SetReal(fmu.c, vrs.as_ptr(), 2, values.as_ptr()) }, "fmi2SetReal", "inertia.engine");
    assert_eq!(fmu.get_real(vrs[0]), torque_before, "the good value of a refused batch was not taken either");
    fmu.ok(unsafe { fmi2ExitInitializationMode(fmu.c) }, "fmi2ExitInitializationMode with the old values");
    fmu.keeps_stepping();
    assert!(fmu.get_real(real("speed.engine")).is_finite());
}

// --- everything else that is not supported --------------------------------------------------

#[test]
fn model_exchange_and_unsupported_functions_are_refused() {
    let _guard = shared();
    let fmu = Fmu::initialised("unsupported");
    let mut x = [0.0; 4];
    let mut flag = fmi2False;
    let mut event_info = fmi2EventInfo {
        newDiscreteStatesNeeded: 0,
        terminateSimulation: 0,
        nominalsOfContinuousStatesChanged: 0,
        valuesOfContinuousStatesChanged: 0,
        nextEventTimeDefined: 0,
        nextEventTime: 0.0,
    };
    let vr = real("speed.engine");
    let mut s: fmi2String = null();
    let mut n = 0;
    unsafe {
        fmu.rejected(fmi2EnterEventMode(fmu.c), "fmi2EnterEventMode", "is a Model Exchange function");
        fmu.rejected(fmi2NewDiscreteStates(fmu.c, &mut event_info), "fmi2NewDiscreteStates", "is a Model Exchange function");
        fmu.rejected(fmi2EnterContinuousTimeMode(fmu.c), "fmi2EnterContinuousTimeMode", "is a Model Exchange function");
        fmu.rejected(fmi2CompletedIntegratorStep(fmu.c, fmi2True, &mut flag, &mut flag), "fmi2CompletedIntegratorStep", "is a Model Exchange function");
        fmu.rejected(fmi2SetTime(fmu.c, 1.0), "fmi2SetTime", "is a Model Exchange function");
        fmu.rejected(fmi2SetContinuousStates(fmu.c, x.as_ptr(), 4), "fmi2SetContinuousStates", "is a Model Exchange function");
        fmu.rejected(fmi2GetDerivatives(fmu.c, x.as_mut_ptr(), 4), "fmi2GetDerivatives", "is a Model Exchange function");
        fmu.rejected(fmi2GetEventIndicators(fmu.c, x.as_mut_ptr(), 4), "fmi2GetEventIndicators", "is a Model Exchange function");
        fmu.rejected(fmi2GetContinuousStates(fmu.c, x.as_mut_ptr(), 4), "fmi2GetContinuousStates", "is a Model Exchange function");
        fmu.rejected(fmi2GetNominalsOfContinuousStates(fmu.c, x.as_mut_ptr(), 4), "fmi2GetNominalsOfContinuousStates", "is a Model Exchange function");
        fmu.rejected(fmi2GetDirectionalDerivative(fmu.c, &vr, 1, &vr, 1, x.as_ptr(), x.as_mut_ptr()), "fmi2GetDirectionalDerivative", "not supported");
        fmu.rejected(fmi2GetRealOutputDerivatives(fmu.c, &vr, 1, &1, x.as_mut_ptr()), "fmi2GetRealOutputDerivatives", "not supported");
        fmu.rejected(fmi2CancelStep(fmu.c), "fmi2CancelStep", "not supported");
        fmu.rejected(fmi2GetStringStatus(fmu.c, fmi2PendingStatus, &mut s), "fmi2GetStringStatus", "not available");
        fmu.rejected(fmi2GetIntegerStatus(fmu.c, fmi2DoStepStatus, &mut n), "fmi2GetIntegerStatus", "not available");
        fmu.rejected(fmi2GetStatus(fmu.c, fmi2PendingStatus, null_mut()), "fmi2GetStatus", "null pointer");
        let mut status = fmi2OK;
        fmu.rejected(fmi2GetStatus(fmu.c, fmi2LastSuccessfulTime, &mut status), "fmi2GetStatus", "not available");
        fmu.rejected(fmi2GetRealStatus(fmu.c, fmi2DoStepStatus, &mut x[0]), "fmi2GetRealStatus", "not available");
        fmu.rejected(fmi2GetRealStatus(fmu.c, fmi2LastSuccessfulTime, null_mut()), "fmi2GetRealStatus", "null pointer");
        fmu.rejected(fmi2GetBooleanStatus(fmu.c, fmi2DoStepStatus, &mut flag), "fmi2GetBooleanStatus", "not available");
        fmu.rejected(fmi2SetDebugLogging(fmu.c, fmi2True, 1, &c"noSuchCategory".as_ptr()), "fmi2SetDebugLogging", "unknown log category");
        // The supported status queries answer.
        fmu.ok(fmi2GetStatus(fmu.c, fmi2DoStepStatus, &mut status), "fmi2GetStatus");
        assert_eq!(status, fmi2OK);
        fmu.ok(fmi2GetBooleanStatus(fmu.c, fmi2Terminated, &mut flag), "fmi2GetBooleanStatus");
        assert_eq!(flag, fmi2False);
    }
    fmu.keeps_stepping();
}

// --- FMU state handles ------------------------------------------------------------------------

#[test]
fn fmu_state_calls_with_bad_pointers_are_refused() {
    let _guard = shared();
    let fmu = Fmu::initialised("state pointers");
    let state = fmu.get_state();
    let mut size = 0usize;
    unsafe {
        fmu.rejected(fmi2GetFMUstate(fmu.c, null_mut()), "fmi2GetFMUstate", "null pointer");
        fmu.rejected(fmi2SetFMUstate(fmu.c, null_mut()), "fmi2SetFMUstate", "null");
        fmu.rejected(fmi2FreeFMUstate(fmu.c, null_mut()), "fmi2FreeFMUstate", "null pointer");
        let mut none: fmi2FMUstate = null_mut();
        fmu.ok(fmi2FreeFMUstate(fmu.c, &mut none), "fmi2FreeFMUstate of a NULL state frees nothing");
        fmu.rejected(fmi2SerializedFMUstateSize(fmu.c, state, null_mut()), "fmi2SerializedFMUstateSize", "null pointer");
        fmu.rejected(fmi2SerializedFMUstateSize(fmu.c, null_mut(), &mut size), "fmi2SerializedFMUstateSize", "null");
        fmu.ok(fmi2SerializedFMUstateSize(fmu.c, state, &mut size), "fmi2SerializedFMUstateSize");
        let mut buffer = vec![0 as fmi2Byte; size + 1];
        fmu.rejected(fmi2SerializeFMUstate(fmu.c, state, buffer.as_mut_ptr(), size - 1), "fmi2SerializeFMUstate", "bytes");
        fmu.rejected(fmi2SerializeFMUstate(fmu.c, state, buffer.as_mut_ptr(), size + 1), "fmi2SerializeFMUstate", "bytes");
        fmu.rejected(fmi2SerializeFMUstate(fmu.c, state, null_mut(), size), "fmi2SerializeFMUstate", "null pointer");
        fmu.ok(fmi2SerializeFMUstate(fmu.c, state, buffer.as_mut_ptr(), size), "fmi2SerializeFMUstate");
        let mut out: fmi2FMUstate = null_mut();
        fmu.rejected(fmi2DeSerializeFMUstate(fmu.c, buffer.as_ptr(), size, null_mut()), "fmi2DeSerializeFMUstate", "null pointer");
        fmu.rejected(fmi2DeSerializeFMUstate(fmu.c, null(), size, &mut out), "fmi2DeSerializeFMUstate", "null pointer");
        fmu.rejected(fmi2DeSerializeFMUstate(fmu.c, buffer.as_ptr(), 0, &mut out), "fmi2DeSerializeFMUstate", "too short");
        // Longer than any real state, and without the marker.
        let garbage = [0x5a as fmi2Byte; 4096];
        fmu.rejected(fmi2DeSerializeFMUstate(fmu.c, garbage.as_ptr(), garbage.len(), &mut out), "fmi2DeSerializeFMUstate", "marker");
        assert!(out.is_null(), "no state came out of refused bytes");
    }
    let mut s = state;
    fmu.ok(unsafe { fmi2FreeFMUstate(fmu.c, &mut s) }, "fmi2FreeFMUstate");
    fmu.keeps_stepping();
}

#[test]
fn a_freed_fmu_state_is_refused() {
    let _guard = shared();
    let fmu = Fmu::initialised("freed state");
    let state = fmu.get_state();
    let mut handle = state;
    fmu.ok(unsafe { fmi2FreeFMUstate(fmu.c, &mut handle) }, "fmi2FreeFMUstate");
    assert!(handle.is_null());
    // Only this instance could have been handed that address again, and it made no new state.
    fmu.rejected(unsafe { fmi2SetFMUstate(fmu.c, state) }, "fmi2SetFMUstate", "freed");
    let mut stale = state;
    fmu.rejected(unsafe { fmi2FreeFMUstate(fmu.c, &mut stale) }, "fmi2FreeFMUstate", "freed");
    let mut size = 0;
    fmu.rejected(unsafe { fmi2SerializedFMUstateSize(fmu.c, state, &mut size) }, "fmi2SerializedFMUstateSize", "freed");
    fmu.keeps_stepping();
}

// --- random call sequences ----------------------------------------------------------------------

mod call_sequences {
    use super::*;
    use proptest::prelude::*;
    use proptest::sample::Index;
    use proptest::test_runner::{Config, TestRunner};
    use std::collections::HashMap;

    /// Random sequences to run; each is short, so together they take seconds.
    const SEQUENCES: u32 = 100_000;
    /// Up to this many random calls per sequence: enough to leave and re-enter
    /// the states of the state machine, short enough to run 100,000 quickly.
    const MAX_CALLS: usize = 24;
    /// Continuous states and event indicators of the model.
    const STATES: usize = 13;
    const INDICATORS: usize = 13;

    #[derive(Clone, Copy, Debug)]
    enum Name {
        Good,
        Empty,
        Null,
    }

    #[derive(Clone, Copy, Debug)]
    enum Guid {
        Good,
        Wrong,
        Null,
    }

    /// Which handle a call is given: the newest live instance, one of those
    /// seen so far (live or not), or a bad one.
    #[derive(Clone, Copy, Debug)]
    enum Target {
        Newest,
        Seen(Index),
        /// An FMU state handle passed where an instance is expected.
        StateAsInstance(Index),
        Null,
        Foreign,
    }

    #[derive(Clone, Copy, Debug)]
    enum StateRef {
        Seen(Index),
        InstanceAsState(Index),
        Null,
        Foreign,
    }

    #[derive(Clone, Copy, Debug)]
    enum Variable {
        EngineTorque,
        RoadDrag,
        FixedParameter,
        TunableParameter,
        Output,
        Time,
        Unknown,
    }

    #[derive(Clone, Copy, Debug)]
    enum When {
        Now,
        /// Off by round-off: accepted.
        Nearly,
        Behind,
        Ahead,
        NotANumber,
    }

    #[derive(Clone, Copy, Debug)]
    enum Corruption {
        None,
        Truncate(Index),
        FlipByte(Index),
    }

    #[derive(Clone, Debug)]
    enum Call {
        Instantiate { name: Name, guid: Guid, fmu_type: fmi2Type },
        Free(Target),
        Setup { target: Target, tolerance: Option<f64>, start: f64, stop: Option<f64> },
        Enter(Target),
        Exit(Target),
        Terminate(Target),
        Reset(Target),
        SetReal { target: Target, variable: Variable, value: f64, null_values: bool },
        GetReal { target: Target, variable: Variable, null_values: bool },
        DoStep { target: Target, when: When, h: f64 },
        GetState { target: Target, reuse: Option<StateRef> },
        SetState { target: Target, state: StateRef },
        FreeState { target: Target, state: StateRef },
        SerializeRoundTrip { target: Target, state: StateRef, into: Target, corruption: Corruption },
        // Model Exchange
        EnterEventMode(Target),
        NewDiscreteStates { target: Target, null_info: bool },
        EnterContinuousTimeMode(Target),
        CompletedIntegratorStep(Target),
        SetTime { target: Target, ahead: f64 },
        SetContinuousStates { target: Target, count: Count, poison: bool },
        GetContinuousStates { target: Target, count: Count },
        GetDerivatives { target: Target, count: Count },
        GetEventIndicators { target: Target, count: Count },
        GetNominals { target: Target, count: Count },
    }

    /// The array length a Model Exchange call is given: the model's, or not.
    #[derive(Clone, Copy, Debug)]
    enum Count {
        Right,
        Short,
        Long,
    }

    impl Count {
        fn of(self, right: usize) -> usize {
            match self {
                Count::Right => right,
                Count::Short => right - 1,
                Count::Long => right + 1,
            }
        }
    }

    /// Mostly values around the engine-torque and inertia ranges (inside and
    /// outside), sometimes non-finite or far out.
    fn finite_or_not() -> impl Strategy<Value = f64> {
        prop_oneof![
            6 => -50.0..50.0f64,
            1 => Just(f64::NAN),
            1 => Just(f64::INFINITY),
            1 => Just(-1e6),
            1 => Just(1e6),
        ]
    }

    /// Mostly steps a master would take, sometimes impossible ones.
    fn step_size() -> impl Strategy<Value = f64> {
        prop_oneof![
            6 => prop_oneof![Just(1e-3), Just(5e-4), Just(2e-4)],
            1 => Just(0.0),
            1 => Just(-1e-3),
            1 => Just(f64::NAN),
            1 => Just(f64::INFINITY),
            // Far past any stop time: refused quickly when a stop time is set,
            // and never sent otherwise (see `run`).
            1 => Just(1e3),
        ]
    }

    /// Mostly the instance being worked on; sometimes an older, perhaps freed,
    /// handle or a bad one.
    fn target() -> impl Strategy<Value = Target> {
        prop_oneof![
            12 => Just(Target::Newest),
            4 => any::<Index>().prop_map(Target::Seen),
            1 => any::<Index>().prop_map(Target::StateAsInstance),
            1 => Just(Target::Null),
            1 => Just(Target::Foreign),
        ]
    }

    /// Mostly a state handle seen before (live or freed), sometimes a bad one.
    fn state_ref() -> impl Strategy<Value = StateRef> {
        prop_oneof![
            10 => any::<Index>().prop_map(StateRef::Seen),
            1 => any::<Index>().prop_map(StateRef::InstanceAsState),
            1 => Just(StateRef::Null),
            1 => Just(StateRef::Foreign),
        ]
    }

    /// Mostly the engine-torque input, the one a master sets every step.
    fn variable() -> impl Strategy<Value = Variable> {
        prop_oneof![
            4 => Just(Variable::EngineTorque),
            1 => Just(Variable::RoadDrag),
            2 => Just(Variable::FixedParameter),
            1 => Just(Variable::TunableParameter),
            1 => Just(Variable::Output),
            1 => Just(Variable::Time),
            1 => Just(Variable::Unknown),
        ]
    }

    /// Mostly the right communication point.
    fn when() -> impl Strategy<Value = When> {
        prop_oneof![
            8 => Just(When::Now),
            1 => Just(When::Nearly),
            1 => Just(When::Behind),
            1 => Just(When::Ahead),
            1 => Just(When::NotANumber),
        ]
    }

    /// Mostly intact bytes, else one truncation or one changed byte.
    fn corruption() -> impl Strategy<Value = Corruption> {
        prop_oneof![
            3 => Just(Corruption::None),
            1 => any::<Index>().prop_map(Corruption::Truncate),
            1 => any::<Index>().prop_map(Corruption::FlipByte),
        ]
    }

    fn count() -> impl Strategy<Value = Count> {
        prop_oneof![8 => Just(Count::Right), 1 => Just(Count::Short), 1 => Just(Count::Long)]
    }

    /// Model Exchange calls, mostly the host's integration loop.
    fn model_exchange_call() -> impl Strategy<Value = Call> {
        prop_oneof![
            2 => target().prop_map(Call::EnterEventMode),
            2 => (target(), prop::bool::weighted(0.05)).prop_map(|(target, null_info)| Call::NewDiscreteStates { target, null_info }),
            2 => target().prop_map(Call::EnterContinuousTimeMode),
            2 => target().prop_map(Call::CompletedIntegratorStep),
            2 => (target(), prop_oneof![6 => Just(1e-4), 1 => Just(f64::NAN), 1 => Just(f64::INFINITY)])
                .prop_map(|(target, ahead)| Call::SetTime { target, ahead }),
            2 => (target(), count(), prop::bool::weighted(0.1))
                .prop_map(|(target, count, poison)| Call::SetContinuousStates { target, count, poison }),
            1 => (target(), count()).prop_map(|(target, count)| Call::GetContinuousStates { target, count }),
            2 => (target(), count()).prop_map(|(target, count)| Call::GetDerivatives { target, count }),
            2 => (target(), count()).prop_map(|(target, count)| Call::GetEventIndicators { target, count }),
            1 => (target(), count()).prop_map(|(target, count)| Call::GetNominals { target, count }),
        ]
    }

    /// The weights favour the calls that move through the state machine and
    /// fmi2DoStep, so sequences get far enough to test the later states.
    fn call() -> impl Strategy<Value = Call> {
        let instantiate = (
            prop_oneof![8 => Just(Name::Good), 1 => Just(Name::Empty), 1 => Just(Name::Null)],
            prop_oneof![8 => Just(Guid::Good), 1 => Just(Guid::Wrong), 1 => Just(Guid::Null)],
            prop_oneof![8 => Just(fmi2CoSimulation), 1 => Just(fmi2ModelExchange), 1 => Just(9)],
        )
            .prop_map(|(name, guid, fmu_type)| Call::Instantiate { name, guid, fmu_type });
        let setup = (
            target(),
            // A tighter tolerance than the default, or an impossible one.
            prop_oneof![3 => Just(None), 1 => Just(Some(1e-7)), 1 => Just(Some(0.0)), 1 => Just(Some(f64::NAN))],
            // Start times at, after and before zero.
            prop_oneof![4 => Just(0.0), 1 => Just(1.5), 1 => Just(-2.0), 1 => Just(f64::NAN)],
            // A stop time a few steps after a zero start, or one before any start here.
            prop_oneof![3 => Just(None), 1 => Just(Some(3e-3)), 1 => Just(Some(-5.0))],
        )
            .prop_map(|(target, tolerance, start, stop)| Call::Setup { target, tolerance, start, stop });
        prop_oneof![
            2 => instantiate,
            1 => target().prop_map(Call::Free),
            3 => setup,
            4 => target().prop_map(Call::Enter),
            4 => target().prop_map(Call::Exit),
            1 => target().prop_map(Call::Terminate),
            1 => target().prop_map(Call::Reset),
            // Now and then (5 %) with a null value array.
            3 => (target(), variable(), finite_or_not(), prop::bool::weighted(0.05))
                .prop_map(|(target, variable, value, null_values)| Call::SetReal { target, variable, value, null_values }),
            2 => (target(), variable(), prop::bool::weighted(0.05))
                .prop_map(|(target, variable, null_values)| Call::GetReal { target, variable, null_values }),
            8 => (target(), when(), step_size()).prop_map(|(target, when, h)| Call::DoStep { target, when, h }),
            // One in five hands a handle back for reuse.
            2 => (target(), prop::option::weighted(0.2, state_ref())).prop_map(|(target, reuse)| Call::GetState { target, reuse }),
            2 => (target(), state_ref()).prop_map(|(target, state)| Call::SetState { target, state }),
            1 => (target(), state_ref()).prop_map(|(target, state)| Call::FreeState { target, state }),
            2 => (target(), state_ref(), target(), corruption())
                .prop_map(|(target, state, into, corruption)| Call::SerializeRoundTrip { target, state, into, corruption }),
            6 => model_exchange_call(),
        ]
    }

    // --- the reference model -----------------------------------------------------------

    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    enum Phase {
        Instantiated,
        Initialization,
        StepComplete,
        StepFailed,
        Terminated,
        EventMode,
        ContinuousTimeMode,
    }

    /// What the model knows of an instance; FMU states hold a copy.
    #[derive(Clone, Debug)]
    struct Model {
        model_exchange: bool,
        phase: Phase,
        /// Start time once set up; the FMU's time while stepping (None after a failed step).
        time: Option<f64>,
        start: f64,
        stop: Option<f64>,
    }

    impl Model {
        fn new(model_exchange: bool) -> Model {
            Model { model_exchange, phase: Phase::Instantiated, time: None, start: 0.0, stop: None }
        }

        /// A Model Exchange instance in one of these phases.
        fn me_in(&self, phases: &[Phase]) -> bool {
            self.model_exchange && phases.contains(&self.phase)
        }
    }

    struct Instance {
        c: fmi2Component,
        log: Box<Log>,
        model: Model,
    }

    struct SavedState {
        owner: fmi2Component,
        model: Model,
    }

    #[derive(Default)]
    struct World {
        /// Every component handle seen, live or freed, in order of first sight.
        seen: Vec<fmi2Component>,
        live: HashMap<usize, Instance>,
        /// Every FMU state handle seen, live or freed.
        seen_states: Vec<fmi2FMUstate>,
        states: HashMap<usize, SavedState>,
        /// Memory no fmi2Instantiate returned, passed as a handle.
        foreign: [u64; 32],
        /// Calls answered with fmi2Error so far.
        refused: Cell<u64>,
    }

    #[derive(Default)]
    struct Coverage {
        calls: u64,
        refused: u64,
        steps_discarded: u64,
        steps_ok: u64,
        states_restored: u64,
        round_trips: u64,
        sequences_that_stepped: u64,
        /// Model Exchange derivative evaluations answered.
        derivatives: u64,
    }

    fn valid_status(s: fmi2Status) -> bool {
        matches!(s, fmi2OK | fmi2Warning | fmi2Discard | fmi2Error | fmi2Fatal)
    }


    impl World {
        fn component(&mut self, t: Target) -> fmi2Component {
            match t {
                Target::Newest => self.seen.iter().rev().copied().find(|c| self.live.contains_key(&(*c as usize))).unwrap_or(null_mut()),
                Target::Seen(i) if !self.seen.is_empty() => self.seen[i.index(self.seen.len())],
                Target::StateAsInstance(i) if !self.seen_states.is_empty() => {
                    self.seen_states[i.index(self.seen_states.len())] as fmi2Component
                }
                Target::Foreign => self.foreign.as_mut_ptr() as fmi2Component,
                _ => null_mut(),
            }
        }

        fn state(&mut self, s: StateRef) -> fmi2FMUstate {
            match s {
                StateRef::Seen(i) if !self.seen_states.is_empty() => self.seen_states[i.index(self.seen_states.len())],
                StateRef::InstanceAsState(i) if !self.seen.is_empty() => self.seen[i.index(self.seen.len())] as fmi2FMUstate,
                StateRef::Foreign => self.foreign.as_mut_ptr() as fmi2FMUstate,
                _ => null_mut(),
            }
        }

        fn model(&self, c: fmi2Component) -> Option<&Model> {
            self.live.get(&(c as usize)).map(|i| &i.model)
        }

        fn model_mut(&mut self, c: fmi2Component) -> Option<&mut Model> {
            self.live.get_mut(&(c as usize)).map(|i| &mut i.model)
        }

        fn owned_state(&self, c: fmi2Component, s: fmi2FMUstate) -> Option<&SavedState> {
            self.states.get(&(s as usize)).filter(|st| st.owner == c && self.live.contains_key(&(c as usize)))
        }

        fn note_instance(&mut self, c: fmi2Component) {
            if !self.seen.contains(&c) {
                self.seen.push(c);
            }
        }

        fn note_state(&mut self, owner: fmi2Component, s: fmi2FMUstate, model: Model) {
            if !self.seen_states.contains(&s) {
                self.seen_states.push(s);
            }
            self.states.insert(s as usize, SavedState { owner, model });
        }

        fn free_instance(&mut self, c: fmi2Component) {
            self.live.remove(&(c as usize));
            self.states.retain(|_, s| s.owner != c);
        }

        /// Takes what instance `c` logged (nothing if it is not live).
        fn take_log(&self, c: fmi2Component) -> Vec<Logged> {
            self.live
                .get(&(c as usize))
                .map(|i| std::mem::take(&mut *i.log.lock().unwrap_or_else(|e| e.into_inner())))
                .unwrap_or_default()
        }

        /// The status is a valid one and the expected one; a live instance that
        /// refused the call logged an error saying so.
        fn expect(&self, c: fmi2Component, status: fmi2Status, expected: fmi2Status, what: &dyn Fn() -> String) -> Result<(), TestCaseError> {
            prop_assert!(valid_status(status), "{}: invalid status {status}", what());
            let log = self.take_log(c);
            if status == fmi2Error {
                self.refused.set(self.refused.get() + 1);
            }
            prop_assert_eq!(status, expected, "{}; log: {:?}", what(), log);
            if status == fmi2Error && self.live.contains_key(&(c as usize)) {
                prop_assert!(log.iter().any(|l| l.status == fmi2Error), "{}: refused without a logged error", what());
            }
            Ok(())
        }
    }

    fn variable_ref(v: Variable) -> fmi2ValueReference {
        match v {
            Variable::EngineTorque => real("engineTorque"),
            Variable::RoadDrag => real("roadDragTorque"),
            Variable::FixedParameter => real("inertia.engine"),
            Variable::TunableParameter => real("transaxle.oilTemperature"),
            Variable::Output => real("speed.engine"),
            Variable::Time => real("time"),
            Variable::Unknown => unknown_vr(VarType::Real),
        }
    }

    /// Would fmi2SetReal accept this value for this variable in this phase?
    /// FMI 2.0 Co-Simulation: inputs and tunable parameters until the run
    /// ends, fixed parameters only before it starts, nothing else ever; the
    /// value must be finite and within the declared range.
    fn set_real_accepted(v: Variable, x: f64, phase: Phase) -> bool {
        let vr = variable_ref(v);
        let Some(var) = VARIABLES.iter().find(|var| var.vr == vr && var.var_type() == VarType::Real) else {
            return false;
        };
        let before_run = matches!(phase, Phase::Instantiated | Phase::Initialization);
        let running = matches!(phase, Phase::StepComplete | Phase::EventMode);
        let settable = match (var.causality, var.variability) {
            (Causality::Input, _) => before_run || running || phase == Phase::ContinuousTimeMode,
            (Causality::Parameter, Variability::Tunable) => before_run || running,
            (Causality::Parameter, _) => before_run,
            _ => false,
        };
        settable && x.is_finite() && var.min.is_none_or(|m| x >= m) && var.max.is_none_or(|m| x <= m)
    }

    /// Runs one sequence, checking every answer against the model. Frees
    /// everything at the end.
    fn run(start: Phase, calls: &[Call], coverage: &mut Coverage) -> Result<(), TestCaseError> {
        let mut w = World::default();
        let result = run_calls(&mut w, start, calls, coverage);
        coverage.refused += w.refused.get();
        for (_, i) in w.live.drain() {
            unsafe { fmi2FreeInstance(i.c) };
        }
        // Every handle seen is dead now.
        for &c in &w.seen {
            prop_assert_eq!(unsafe { fmi2Reset(c) }, fmi2Error, "a freed instance answered");
        }
        result
    }

    fn instantiate(w: &mut World, name: Name, guid: Guid, fmu_type: fmi2Type) -> Result<(), TestCaseError> {
        let log = Box::new(Log::default());
        let functions = callbacks(&log);
        let good_guid = super::guid();
        let name_ptr = match name {
            Name::Good => c"sequence".as_ptr(),
            Name::Empty => c"".as_ptr(),
            Name::Null => null(),
        };
        let guid_ptr = match guid {
            Guid::Good => good_guid.as_ptr(),
            Guid::Wrong => c"{not-this-fmu}".as_ptr(),
            Guid::Null => null(),
        };
        let c = unsafe { fmi2Instantiate(name_ptr, fmu_type, guid_ptr, c"".as_ptr(), &functions, fmi2False, fmi2False) };
        let should_work = matches!((name, guid), (Name::Good, Guid::Good)) && matches!(fmu_type, fmi2CoSimulation | fmi2ModelExchange);
        if should_work {
            prop_assert!(!c.is_null(), "fmi2Instantiate failed: {:?}", log.lock().unwrap());
            prop_assert!(!w.live.contains_key(&(c as usize)), "fmi2Instantiate returned a live instance");
            w.note_instance(c);
            w.live.insert(c as usize, Instance { c, log, model: Model::new(fmu_type == fmi2ModelExchange) });
        } else {
            prop_assert!(c.is_null(), "fmi2Instantiate accepted {name:?} {guid:?} type {fmu_type}");
            prop_assert!(log.lock().unwrap().iter().any(|l| l.status == fmi2Error), "the refusal was logged");
        }
        Ok(())
    }

    /// The calls that take a new instance to `start`, checked like all others.
    fn prefix(start: Phase) -> Vec<Call> {
        let setup = Call::Setup { target: Target::Newest, tolerance: None, start: 0.0, stop: None };
        match start {
            Phase::Instantiated => vec![],
            Phase::Initialization => vec![setup, Call::Enter(Target::Newest)],
            Phase::ContinuousTimeMode => vec![
                setup,
                Call::Enter(Target::Newest),
                Call::Exit(Target::Newest),
                Call::NewDiscreteStates { target: Target::Newest, null_info: false },
                Call::EnterContinuousTimeMode(Target::Newest),
            ],
            _ => vec![setup, Call::Enter(Target::Newest), Call::Exit(Target::Newest)],
        }
    }

    /// What a Model Exchange call with an array of `count` is expected to answer.
    fn me_expected(w: &World, c: fmi2Component, phases: &[Phase], count: Count) -> fmi2Status {
        let ok = w.model(c).is_some_and(|m| m.me_in(phases)) && matches!(count, Count::Right);
        if ok { fmi2OK } else { fmi2Error }
    }

    fn run_calls(w: &mut World, start: Phase, calls: &[Call], coverage: &mut Coverage) -> Result<(), TestCaseError> {
        let model_exchange = matches!(start, Phase::EventMode | Phase::ContinuousTimeMode);
        instantiate(w, Name::Good, Guid::Good, if model_exchange { fmi2ModelExchange } else { fmi2CoSimulation })?;
        let mut stepped = false;
        let prefix = prefix(start);
        coverage.calls += (prefix.len() + calls.len()) as u64;
        for (n, call) in prefix.iter().chain(calls).enumerate() {
            let what = || format!("call {n}: {call:?}");
            match *call {
                Call::Instantiate { name, guid, fmu_type } => instantiate(w, name, guid, fmu_type)?,
                Call::Free(t) => {
                    let c = w.component(t);
                    unsafe { fmi2FreeInstance(c) };
                    w.free_instance(c);
                }
                Call::Setup { target, tolerance, start, stop } => {
                    let c = w.component(target);
                    let status = unsafe {
                        fmi2SetupExperiment(
                            c,
                            i32::from(tolerance.is_some()),
                            tolerance.unwrap_or(0.0),
                            start,
                            i32::from(stop.is_some()),
                            stop.unwrap_or(0.0),
                        )
                    };
                    let valid_args = start.is_finite()
                        && stop.is_none_or(|s| s >= start)
                        && tolerance.is_none_or(|t| t.is_finite() && t > 0.0);
                    let ok = w.model(c).is_some_and(|m| m.phase == Phase::Instantiated) && valid_args;
                    w.expect(c, status, if ok { fmi2OK } else { fmi2Error }, &what)?;
                    if ok {
                        let m = w.model_mut(c).expect("live");
                        m.start = start;
                        m.stop = stop;
                    }
                }
                Call::Enter(t) => {
                    let c = w.component(t);
                    let status = unsafe { fmi2EnterInitializationMode(c) };
                    let ok = w.model(c).is_some_and(|m| m.phase == Phase::Instantiated);
                    w.expect(c, status, if ok { fmi2OK } else { fmi2Error }, &what)?;
                    if ok {
                        w.model_mut(c).expect("live").phase = Phase::Initialization;
                    }
                }
                Call::Exit(t) => {
                    let c = w.component(t);
                    let status = unsafe { fmi2ExitInitializationMode(c) };
                    let ok = w.model(c).is_some_and(|m| m.phase == Phase::Initialization);
                    w.expect(c, status, if ok { fmi2OK } else { fmi2Error }, &what)?;
                    if ok {
                        let m = w.model_mut(c).expect("live");
                        m.phase = if m.model_exchange { Phase::EventMode } else { Phase::StepComplete };
                        m.time = Some(m.start);
                    }
                }
                Call::Terminate(t) => {
                    let c = w.component(t);
                    let status = unsafe { fmi2Terminate(c) };
                    let ok = w.model(c).is_some_and(|m| {
                        matches!(m.phase, Phase::StepComplete | Phase::StepFailed | Phase::EventMode | Phase::ContinuousTimeMode)
                    });
                    w.expect(c, status, if ok { fmi2OK } else { fmi2Error }, &what)?;
                    if ok {
                        w.model_mut(c).expect("live").phase = Phase::Terminated;
                    }
                }
                Call::Reset(t) => {
                    let c = w.component(t);
                    let status = unsafe { fmi2Reset(c) };
                    let ok = w.model(c).is_some();
                    w.expect(c, status, if ok { fmi2OK } else { fmi2Error }, &what)?;
                    if ok {
                        let m = w.model_mut(c).expect("live");
                        *m = Model::new(m.model_exchange);
                    }
                }
                Call::SetReal { target, variable, value, null_values } => {
                    let c = w.component(target);
                    let vr = variable_ref(variable);
                    let status = unsafe { fmi2SetReal(c, &vr, 1, if null_values { null() } else { &value }) };
                    let ok = !null_values && w.model(c).is_some_and(|m| set_real_accepted(variable, value, m.phase));
                    w.expect(c, status, if ok { fmi2OK } else { fmi2Error }, &what)?;
                }
                Call::GetReal { target, variable, null_values } => {
                    let c = w.component(target);
                    let vr = variable_ref(variable);
                    let mut x = f64::NAN;
                    let status = unsafe { fmi2GetReal(c, &vr, 1, if null_values { null_mut() } else { &mut x }) };
                    let ok = !null_values
                        && !matches!(variable, Variable::Unknown)
                        && w.model(c).is_some_and(|m| m.phase != Phase::Instantiated);
                    w.expect(c, status, if ok { fmi2OK } else { fmi2Error }, &what)?;
                    if ok {
                        prop_assert!(x.is_finite(), "{}: read {x}", what());
                    }
                }
                Call::DoStep { target, when, h } => {
                    let c = w.component(target);
                    let model = w.model(c).cloned();
                    // A huge step is only sent when a stop time refuses it; without
                    // one it would be a legal, very long integration.
                    if h > 1.0 && model.as_ref().is_some_and(|m| m.stop.is_none()) {
                        continue;
                    }
                    let now = model.as_ref().and_then(|m| m.time).unwrap_or(0.0);
                    // Round-off, a whole step behind/ahead, or no time at all.
                    let t = match when {
                        When::Now => now,
                        When::Nearly => now + 1e-14,
                        When::Behind => now - 1e-3,
                        When::Ahead => now + 1e-3,
                        When::NotANumber => f64::NAN,
                    };
                    let status = unsafe { fmi2DoStep(c, t, h, fmi2True) };
                    prop_assert!(valid_status(status), "{}: invalid status {status}", what());
                    let allowed = model.as_ref().is_some_and(|m| m.phase == Phase::StepComplete);
                    // The FMU lets a step end within 1e-9 (relative) past the stop time: round-off of the master's sum.
                    let good_args = matches!(when, When::Now | When::Nearly)
                        && h.is_finite()
                        && h > 0.0
                        && model.as_ref().is_some_and(|m| m.stop.is_none_or(|s| t + h <= s + 1e-9 * s.abs().max(1.0)));
                    if allowed && good_args {
                        // The model cannot tell whether the integrator copes: OK or a discarded step.
                        prop_assert!(status == fmi2OK || status == fmi2Discard, "{}: status {status}", what());
                        let m = w.model_mut(c).expect("live");
                        if status == fmi2OK {
                            m.time = Some(t + h);
                            coverage.steps_ok += 1;
                            stepped = true;
                        } else {
                            m.phase = Phase::StepFailed;
                            m.time = None;
                            coverage.steps_discarded += 1;
                        }
                        w.take_log(c);
                    } else {
                        w.expect(c, status, fmi2Error, &what)?;
                    }
                }
                Call::GetState { target, reuse } => {
                    let c = w.component(target);
                    let mut s = reuse.map(|r| w.state(r)).unwrap_or(null_mut());
                    let before = s;
                    let status = unsafe { fmi2GetFMUstate(c, &mut s) };
                    let model = w.model(c).cloned();
                    w.expect(c, status, if model.is_some() { fmi2OK } else { fmi2Error }, &what)?;
                    if let Some(model) = model {
                        prop_assert!(!s.is_null());
                        if w.owned_state(c, before).is_some() {
                            prop_assert_eq!(s, before, "{}: a state of this instance is reused in place", what());
                        }
                        w.note_state(c, s, model);
                    } else {
                        prop_assert_eq!(s, before, "a refused call leaves the handle alone");
                    }
                }
                Call::SetState { target, state } => {
                    let c = w.component(target);
                    let s = w.state(state);
                    let status = unsafe { fmi2SetFMUstate(c, s) };
                    // A state restores only into an instance of its own interface.
                    let same_interface = |m: &Model| w.model(c).is_some_and(|own| own.model_exchange == m.model_exchange);
                    let saved = w.owned_state(c, s).map(|st| st.model.clone()).filter(same_interface);
                    w.expect(c, status, if saved.is_some() { fmi2OK } else { fmi2Error }, &what)?;
                    if let Some(model) = saved {
                        *w.model_mut(c).expect("live") = model;
                        coverage.states_restored += 1;
                    }
                }
                Call::FreeState { target, state } => {
                    let c = w.component(target);
                    let mut s = w.state(state);
                    let before = s;
                    let status = unsafe { fmi2FreeFMUstate(c, &mut s) };
                    let ok = w.model(c).is_some() && (before.is_null() || w.owned_state(c, before).is_some());
                    w.expect(c, status, if ok { fmi2OK } else { fmi2Error }, &what)?;
                    if ok {
                        prop_assert!(s.is_null(), "fmi2FreeFMUstate clears the handle");
                        w.states.remove(&(before as usize));
                    } else {
                        prop_assert_eq!(s, before, "a refused call leaves the handle alone");
                    }
                }
                Call::SerializeRoundTrip { target, state, into, corruption } => {
                    let c = w.component(target);
                    let s = w.state(state);
                    let saved = w.owned_state(c, s).map(|st| st.model.clone());
                    let mut size = 0usize;
                    let status = unsafe { fmi2SerializedFMUstateSize(c, s, &mut size) };
                    w.expect(c, status, if saved.is_some() { fmi2OK } else { fmi2Error }, &what)?;
                    let Some(model) = saved else { continue };
                    let mut bytes = vec![0 as fmi2Byte; size];
                    w.expect(c, unsafe { fmi2SerializeFMUstate(c, s, bytes.as_mut_ptr(), size) }, fmi2OK, &what)?;
                    let intact = match corruption {
                        Corruption::None => true,
                        Corruption::Truncate(i) => {
                            bytes.truncate(i.index(size));
                            false
                        }
                        Corruption::FlipByte(i) => {
                            bytes[i.index(size)] ^= 0x20;
                            false
                        }
                    };
                    let d = w.component(into);
                    let mut out: fmi2FMUstate = null_mut();
                    let status = unsafe { fmi2DeSerializeFMUstate(d, bytes.as_ptr(), bytes.len(), &mut out) };
                    let ok = intact && w.model(d).is_some();
                    w.expect(d, status, if ok { fmi2OK } else { fmi2Error }, &what)?;
                    if ok {
                        prop_assert!(!out.is_null());
                        w.note_state(d, out, model);
                        coverage.round_trips += 1;
                    } else {
                        prop_assert!(out.is_null(), "no state from refused bytes");
                    }
                }
                Call::EnterEventMode(t) => {
                    let c = w.component(t);
                    let status = unsafe { fmi2EnterEventMode(c) };
                    let ok = w.model(c).is_some_and(|m| m.me_in(&[Phase::EventMode, Phase::ContinuousTimeMode]));
                    w.expect(c, status, if ok { fmi2OK } else { fmi2Error }, &what)?;
                    if ok {
                        w.model_mut(c).expect("live").phase = Phase::EventMode;
                    }
                }
                Call::NewDiscreteStates { target, null_info } => {
                    let c = w.component(target);
                    let mut info = fmi2EventInfo {
                        newDiscreteStatesNeeded: 7,
                        terminateSimulation: 7,
                        nominalsOfContinuousStatesChanged: 7,
                        valuesOfContinuousStatesChanged: 7,
                        nextEventTimeDefined: 7,
                        nextEventTime: -1.0,
                    };
                    let status = unsafe { fmi2NewDiscreteStates(c, if null_info { null_mut() } else { &mut info }) };
                    let ok = !null_info && w.model(c).is_some_and(|m| m.me_in(&[Phase::EventMode]));
                    w.expect(c, status, if ok { fmi2OK } else { fmi2Error }, &what)?;
                    if ok {
                        // One update settles the modes, and the model never ends the run.
                        prop_assert_eq!((info.newDiscreteStatesNeeded, info.terminateSimulation), (fmi2False, fmi2False));
                    }
                }
                Call::EnterContinuousTimeMode(t) => {
                    let c = w.component(t);
                    let status = unsafe { fmi2EnterContinuousTimeMode(c) };
                    let ok = w.model(c).is_some_and(|m| m.me_in(&[Phase::EventMode]));
                    w.expect(c, status, if ok { fmi2OK } else { fmi2Error }, &what)?;
                    if ok {
                        w.model_mut(c).expect("live").phase = Phase::ContinuousTimeMode;
                    }
                }
                Call::CompletedIntegratorStep(t) => {
                    let c = w.component(t);
                    let (mut enter, mut terminate) = (7, 7);
                    let status = unsafe { fmi2CompletedIntegratorStep(c, fmi2True, &mut enter, &mut terminate) };
                    let ok = w.model(c).is_some_and(|m| m.me_in(&[Phase::ContinuousTimeMode]));
                    w.expect(c, status, if ok { fmi2OK } else { fmi2Error }, &what)?;
                    if ok {
                        prop_assert!(enter == fmi2True || enter == fmi2False, "enterEventMode {enter}");
                        prop_assert_eq!(terminate, fmi2False);
                    }
                }
                Call::SetTime { target, ahead } => {
                    let c = w.component(target);
                    let now = w.model(c).and_then(|m| m.time).unwrap_or(0.0);
                    let status = unsafe { fmi2SetTime(c, now + ahead) };
                    let ok = ahead.is_finite() && w.model(c).is_some_and(|m| m.me_in(&[Phase::EventMode, Phase::ContinuousTimeMode]));
                    w.expect(c, status, if ok { fmi2OK } else { fmi2Error }, &what)?;
                    if ok {
                        w.model_mut(c).expect("live").time = Some(now + ahead);
                    }
                }
                Call::SetContinuousStates { target, count, poison } => {
                    let c = w.component(target);
                    // The states as they are (or zeros before there are any), one made NaN if poisoned.
                    let mut x = vec![0.0; STATES + 1];
                    unsafe { fmi2GetContinuousStates(c, x.as_mut_ptr(), STATES) };
                    w.take_log(c);
                    if poison {
                        x[3] = f64::NAN;
                    }
                    let status = unsafe { fmi2SetContinuousStates(c, x.as_ptr(), count.of(STATES)) };
                    let expected = if poison { fmi2Error } else { me_expected(w, c, &[Phase::ContinuousTimeMode], count) };
                    w.expect(c, status, expected, &what)?;
                }
                Call::GetContinuousStates { target, count } => {
                    let c = w.component(target);
                    let mut x = vec![0.0; STATES + 1];
                    let status = unsafe { fmi2GetContinuousStates(c, x.as_mut_ptr(), count.of(STATES)) };
                    let phases = [Phase::Initialization, Phase::EventMode, Phase::ContinuousTimeMode, Phase::Terminated];
                    w.expect(c, status, me_expected(w, c, &phases, count), &what)?;
                }
                Call::GetDerivatives { target, count } => {
                    let c = w.component(target);
                    let mut dx = vec![0.0; STATES + 1];
                    let status = unsafe { fmi2GetDerivatives(c, dx.as_mut_ptr(), count.of(STATES)) };
                    let phases = [Phase::EventMode, Phase::ContinuousTimeMode, Phase::Terminated];
                    w.expect(c, status, me_expected(w, c, &phases, count), &what)?;
                    coverage.derivatives += u64::from(status == fmi2OK);
                }
                Call::GetEventIndicators { target, count } => {
                    let c = w.component(target);
                    let mut z = vec![0.0; INDICATORS + 1];
                    let status = unsafe { fmi2GetEventIndicators(c, z.as_mut_ptr(), count.of(INDICATORS)) };
                    let phases = [Phase::Initialization, Phase::EventMode, Phase::ContinuousTimeMode, Phase::Terminated];
                    w.expect(c, status, me_expected(w, c, &phases, count), &what)?;
                }
                Call::GetNominals { target, count } => {
                    let c = w.component(target);
                    let mut x = vec![0.0; STATES + 1];
                    let status = unsafe { fmi2GetNominalsOfContinuousStates(c, x.as_mut_ptr(), count.of(STATES)) };
                    let phases = [Phase::Instantiated, Phase::EventMode, Phase::ContinuousTimeMode, Phase::Terminated];
                    w.expect(c, status, me_expected(w, c, &phases, count), &what)?;
                    if status == fmi2OK {
                        prop_assert!(x[..STATES].iter().all(|n| n.is_finite() && *n > 0.0), "nominals {x:?}");
                    }
                }
            }
        }
        if stepped {
            coverage.sequences_that_stepped += 1;
        }
        Ok(())
    }

    #[test]
    fn random_call_sequences_keep_the_state_machine_consistent() {
        let _guard = exclusive();
        let config = Config {
            cases: SEQUENCES,
            // A failure is shrunk and printed; nothing is written into the source tree.
            failure_persistence: None,
            // Sequences are at most 24 calls: 2,000 shrink steps reach a minimal one.
            max_shrink_iters: 2_000,
            ..Config::default()
        };
        let mut runner = TestRunner::new(config);
        let coverage = std::cell::RefCell::new(Coverage::default());
        warm_up_lasting_allocations();
        let started = std::time::Instant::now();
        // Most sequences start from an initialised instance, where most functions apply.
        let start = prop_oneof![
            1 => Just(Phase::Instantiated),
            1 => Just(Phase::Initialization),
            4 => Just(Phase::StepComplete),
            1 => Just(Phase::EventMode),
            2 => Just(Phase::ContinuousTimeMode),
        ];
        let outcome = runner.run(&(start, prop::collection::vec(call(), 0..=MAX_CALLS)), |(start, calls)| {
            let before = live_bytes_on_this_thread();
            run(start, &calls, &mut coverage.borrow_mut())?;
            let leaked = live_bytes_on_this_thread() - before;
            prop_assert_eq!(leaked, 0, "heap bytes still held after freeing every instance");
            Ok(())
        });
        let elapsed = started.elapsed();
        let coverage = coverage.into_inner();
        if let Err(e) = outcome {
            panic!("{e}");
        }
        eprintln!(
            "{SEQUENCES} sequences, {} calls ({} refused) in {:.1} s: {} sequences stepped, {} steps ({} discarded), \
             {} states restored, {} serialize round trips, {} Model Exchange derivatives",
            coverage.calls,
            coverage.refused,
            elapsed.as_secs_f64(),
            coverage.sequences_that_stepped,
            coverage.steps_ok,
            coverage.steps_discarded,
            coverage.states_restored,
            coverage.round_trips,
            coverage.derivatives
        );
        // Guard against a generator that stopped reaching the interesting states.
        // With these weights about 17 % of the sequences step, 6 % restore a
        // state, 3 % round-trip one and 3 % answer a Model Exchange derivative
        // call; the bounds leave a wide margin.
        assert!(coverage.sequences_that_stepped > u64::from(SEQUENCES) / 10, "too few sequences reached stepping");
        assert!(coverage.states_restored > u64::from(SEQUENCES) / 50, "too few FMU states restored");
        assert!(coverage.round_trips > u64::from(SEQUENCES) / 100, "too few serialize round trips");
        assert!(coverage.derivatives > u64::from(SEQUENCES) / 100, "too few Model Exchange derivatives");
    }
}
