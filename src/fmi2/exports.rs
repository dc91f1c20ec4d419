//! The 44 exported FMI 2.0 functions. Each one: catch panics, check the
//! instance pointer against the live set, check the call is allowed in the
//! current state, check array pointers, then hand over to `Instance`.
//! Errors are logged through the importer's logger and returned as `fmi2Error`;
//! nothing is changed by a rejected call. An FMU state belongs to the instance
//! that made it: other instances reject it, and fmi2FreeInstance frees the
//! states its instance still holds.
//!
//! # Safety
//! Every function's contract is the FMI 2.0 standard's: pointers are the
//! importer's, valid for the lengths it passes. Handles are checked against the
//! live set before use; null arrays are refused.

#![allow(non_snake_case, clippy::missing_safety_doc)]

use std::collections::BTreeMap;
use std::ffi::{CStr, CString, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Mutex;

use super::instance::{CallResult, INSTANCE_MAGIC, Instance, State, allowed};
use super::model_description::GUID;
use super::state::{SNAPSHOT_MAGIC, Snapshot};
use super::types::*;

/// What a live address is: an instance, or an FMU state of the instance that
/// created it (by fmi2GetFMUstate or fmi2DeSerializeFMUstate).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Handle {
    Instance,
    State { owner: usize },
}

/// Addresses of live instances and FMU states and what each one is. Lets every
/// call reject a dangling, foreign or already-freed handle, or a handle of the
/// wrong kind, instead of dereferencing it. It holds only addresses, never
/// model data.
static LIVE_HANDLES: Mutex<BTreeMap<usize, Handle>> = Mutex::new(BTreeMap::new());

fn handles() -> std::sync::MutexGuard<'static, BTreeMap<usize, Handle>> {
    LIVE_HANDLES.lock().unwrap_or_else(|e| e.into_inner())
}

fn is_live_instance(c: fmi2Component) -> bool {
    !c.is_null() && handles().get(&(c as usize)) == Some(&Handle::Instance)
}

fn is_state_of(s: fmi2FMUstate, c: fmi2Component) -> bool {
    !s.is_null() && handles().get(&(s as usize)) == Some(&Handle::State { owner: c as usize })
}

/// Runs `f` on a live instance in an allowed state; logs and maps errors and panics.
fn call(c: fmi2Component, function: &str, mask: u8, f: impl FnOnce(&mut Instance) -> CallResult) -> fmi2Status {
    if !is_live_instance(c) {
        return fmi2Error;
    }
    // SAFETY: `c` is a live instance created by fmi2Instantiate (checked above).
    let inst = unsafe { &mut *(c as *mut Instance) };
    if inst.magic != INSTANCE_MAGIC {
        return fmi2Error;
    }
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        inst.log_call(function);
        inst.check_state(function, mask)?;
        f(inst)
    }));
    // SAFETY: as above; the closure's borrow has ended.
    let inst = unsafe { &mut *(c as *mut Instance) };
    match outcome {
        Ok(Ok(status)) => status,
        Ok(Err(message)) => {
            // Every error names the function that reports it.
            let message = if message.starts_with(function) { message } else { format!("{function}: {message}") };
            inst.log(fmi2Error, &message);
            fmi2Error
        }
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            inst.state = State::Error;
            inst.log(fmi2Error, &format!("{function}: internal error ({what}); the instance is now in the error state, call fmi2Reset"));
            fmi2Error
        }
    }
}

/// A slice from an importer's pointer and length; null is fine only for length 0.
unsafe fn slice<'a, T>(p: *const T, n: usize, what: &str) -> Result<&'a [T], String> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(format!("{what} is a null pointer with length {n}"));
    }
    // SAFETY: the importer promises `n` valid elements behind a non-null `p`.
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

unsafe fn slice_mut<'a, T>(p: *mut T, n: usize, what: &str) -> Result<&'a mut [T], String> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(format!("{what} is a null pointer with length {n}"));
    }
    // SAFETY: as in `slice`.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

unsafe fn c_string(p: fmi2String) -> Option<String> {
    // SAFETY: a non-null fmi2String is a NUL-terminated C string.
    (!p.is_null()).then(|| unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
}

fn not_supported(c: fmi2Component, function: &str, why: &str) -> fmi2Status {
    call(c, function, allowed::ANY, |_| Err(format!("{function} is not supported: {why}")))
}

// --- common functions ------------------------------------------------------------

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    nCategories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    call(c, "fmi2SetDebugLogging", allowed::ANY, |inst| {
        let cats = unsafe { slice(categories, nCategories, "categories") }?;
        let mut names = Vec::with_capacity(cats.len());
        for &p in cats {
            names.push(unsafe { c_string(p) }.ok_or("fmi2SetDebugLogging: a category name is a null pointer")?);
        }
        inst.set_debug_logging(loggingOn != fmi2False, &names)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Instantiate(
    instanceName: fmi2String,
    fmuType: fmi2Type,
    fmuGUID: fmi2String,
    _fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component {
    catch_unwind(|| {
        if functions.is_null() {
            return std::ptr::null_mut();
        }
        // SAFETY: non-null, points to the importer's callback table; copied here.
        let callbacks = unsafe { *functions };
        let name = unsafe { c_string(instanceName) }.unwrap_or_default();
        let c_name = CString::new(name.clone()).unwrap_or_default();
        let inst = Instance::new(c_name, callbacks, loggingOn != fmi2False);
        let fail = |msg: String| {
            inst.log(fmi2Error, &msg);
            std::ptr::null_mut()
        };
        if name.is_empty() {
            return fail("fmi2Instantiate: instanceName must be a non-empty string".into());
        }
        if fmuType != fmi2CoSimulation {
            return fail(format!("fmi2Instantiate: fmuType {fmuType} not supported; DrivelineClunk is Co-Simulation only"));
        }
        match unsafe { c_string(fmuGUID) } {
            Some(g) if g == GUID => {}
            g => return fail(format!("fmi2Instantiate: GUID {g:?} does not match this FMU's {GUID}")),
        }
        inst.log(fmi2OK, &format!("instantiated {name}"));
        let ptr = Box::into_raw(Box::new(inst));
        handles().insert(ptr as usize, Handle::Instance);
        ptr as fmi2Component
    })
    .unwrap_or(std::ptr::null_mut())
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    let _ = catch_unwind(|| {
        // The instance and the FMU states it still owns leave the live set together.
        let owned_states: Vec<usize> = {
            let mut live = handles();
            if live.get(&(c as usize)) != Some(&Handle::Instance) {
                return;
            }
            live.remove(&(c as usize));
            let owned: Vec<usize> =
                live.iter().filter(|&(_, h)| *h == Handle::State { owner: c as usize }).map(|(&a, _)| a).collect();
            owned.iter().for_each(|a| {
                live.remove(a);
            });
            owned
        };
        for s in owned_states {
            // SAFETY: was a live state (just removed from the live set), created by Box::into_raw of a Snapshot.
            unsafe { Box::from_raw(s as *mut Snapshot) }.magic = 0;
        }
        // SAFETY: was a live instance (just removed from the live set), created by Box::into_raw.
        let mut inst = unsafe { Box::from_raw(c as *mut Instance) };
        inst.log_call("fmi2FreeInstance");
        inst.magic = 0;
    });
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    toleranceDefined: fmi2Boolean,
    tolerance: fmi2Real,
    startTime: fmi2Real,
    stopTimeDefined: fmi2Boolean,
    stopTime: fmi2Real,
) -> fmi2Status {
    call(c, "fmi2SetupExperiment", allowed::INSTANTIATED, |inst| {
        inst.setup_experiment(
            (toleranceDefined != fmi2False).then_some(tolerance),
            startTime,
            (stopTimeDefined != fmi2False).then_some(stopTime),
        )
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    call(c, "fmi2EnterInitializationMode", allowed::INSTANTIATED, |i| i.enter_initialization_mode())
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    call(c, "fmi2ExitInitializationMode", allowed::INIT, |i| i.exit_initialization_mode())
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    call(c, "fmi2Terminate", allowed::TERMINATE, |i| i.terminate())
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    call(c, "fmi2Reset", allowed::ANY, |i| {
        i.reset();
        Ok(fmi2OK)
    })
}

// --- getters and setters ------------------------------------------------------------

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetReal(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2Real) -> fmi2Status {
    call(c, "fmi2GetReal", allowed::GET, |i| {
        let vrs = unsafe { slice(vr, nvr, "fmi2GetReal: vr") }?;
        let out = unsafe { slice_mut(value, nvr, "fmi2GetReal: value") }?;
        i.get_real(vrs, out)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetInteger(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2Integer) -> fmi2Status {
    call(c, "fmi2GetInteger", allowed::GET, |i| {
        let vrs = unsafe { slice(vr, nvr, "fmi2GetInteger: vr") }?;
        let out = unsafe { slice_mut(value, nvr, "fmi2GetInteger: value") }?;
        i.get_integer(vrs, out)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBoolean(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2Boolean) -> fmi2Status {
    call(c, "fmi2GetBoolean", allowed::GET, |i| {
        let vrs = unsafe { slice(vr, nvr, "fmi2GetBoolean: vr") }?;
        let out = unsafe { slice_mut(value, nvr, "fmi2GetBoolean: value") }?;
        i.get_boolean(vrs, out)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetString(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2String) -> fmi2Status {
    call(c, "fmi2GetString", allowed::GET, |_| {
        let vrs = unsafe { slice(vr, nvr, "fmi2GetString: vr") }?;
        let _ = unsafe { slice_mut(value, nvr, "fmi2GetString: value") }?;
        match vrs.first() {
            None => Ok(fmi2OK),
            Some(v) => Err(format!("fmi2GetString: unknown value reference {v} (the FMU has no String variables)")),
        }
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetReal(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2Real) -> fmi2Status {
    call(c, "fmi2SetReal", allowed::SET, |i| {
        let vrs = unsafe { slice(vr, nvr, "fmi2SetReal: vr") }?;
        let vals = unsafe { slice(value, nvr, "fmi2SetReal: value") }?;
        i.set_real(vrs, vals)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetInteger(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2Integer) -> fmi2Status {
    call(c, "fmi2SetInteger", allowed::SET, |i| {
        let vrs = unsafe { slice(vr, nvr, "fmi2SetInteger: vr") }?;
        let vals = unsafe { slice(value, nvr, "fmi2SetInteger: value") }?;
        i.set_integer(vrs, vals)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetBoolean(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2Boolean) -> fmi2Status {
    call(c, "fmi2SetBoolean", allowed::SET, |i| {
        let vrs = unsafe { slice(vr, nvr, "fmi2SetBoolean: vr") }?;
        let vals = unsafe { slice(value, nvr, "fmi2SetBoolean: value") }?;
        i.set_boolean(vrs, vals)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetString(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2String) -> fmi2Status {
    call(c, "fmi2SetString", allowed::SET, |_| {
        let vrs = unsafe { slice(vr, nvr, "fmi2SetString: vr") }?;
        let _ = unsafe { slice(value, nvr, "fmi2SetString: value") }?;
        match vrs.first() {
            None => Ok(fmi2OK),
            Some(v) => Err(format!("fmi2SetString: unknown value reference {v} (the FMU has no String variables)")),
        }
    })
}

// --- FMU state ----------------------------------------------------------------------------

/// A live FMU state of instance `c`.
fn live_snapshot<'a>(c: fmi2Component, s: fmi2FMUstate) -> Result<&'a Snapshot, String> {
    if !is_state_of(s, c) {
        return Err("FMU state pointer is null, freed, or not an FMU state of this instance".into());
    }
    // SAFETY: live handle created by Box::into_raw of a Snapshot.
    let snap = unsafe { &*(s as *const Snapshot) };
    if snap.magic != SNAPSHOT_MAGIC {
        return Err("FMU state pointer does not point to an FMU state".into());
    }
    Ok(snap)
}

fn register_snapshot(c: fmi2Component, snap: Snapshot) -> fmi2FMUstate {
    let ptr = Box::into_raw(Box::new(snap));
    handles().insert(ptr as usize, Handle::State { owner: c as usize });
    ptr as fmi2FMUstate
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status {
    call(c, "fmi2GetFMUstate", allowed::SET_STATE, |i| {
        if FMUstate.is_null() {
            return Err("fmi2GetFMUstate: FMUstate is a null pointer".into());
        }
        // SAFETY: non-null out-pointer from the importer.
        let existing = unsafe { *FMUstate };
        if live_snapshot(c, existing).is_ok() {
            // Overwrite a state of this instance that the importer hands back for reuse.
            let snap = Snapshot::take(i);
            // SAFETY: live snapshot handle.
            unsafe { *(existing as *mut Snapshot) = snap };
            return Ok(fmi2OK);
        }
        let ptr = register_snapshot(c, Snapshot::take(i));
        unsafe { *FMUstate = ptr };
        Ok(fmi2OK)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status {
    call(c, "fmi2SetFMUstate", allowed::SET_STATE, |i| {
        let snap = live_snapshot(c, FMUstate).map_err(|e| format!("fmi2SetFMUstate: {e}"))?;
        snap.restore_into(i);
        Ok(fmi2OK)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status {
    call(c, "fmi2FreeFMUstate", allowed::SET_STATE, |_| {
        if FMUstate.is_null() {
            return Err("fmi2FreeFMUstate: FMUstate is a null pointer".into());
        }
        // SAFETY: non-null pointer to the importer's handle variable.
        let s = unsafe { *FMUstate };
        if s.is_null() {
            return Ok(fmi2OK); // nothing to free, as the spec allows
        }
        live_snapshot(c, s).map_err(|e| format!("fmi2FreeFMUstate: {e}"))?;
        handles().remove(&(s as usize));
        // SAFETY: was live, created by Box::into_raw of a Snapshot.
        let mut snap = unsafe { Box::from_raw(s as *mut Snapshot) };
        snap.magic = 0;
        unsafe { *FMUstate = std::ptr::null_mut() };
        Ok(fmi2OK)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(c: fmi2Component, FMUstate: fmi2FMUstate, size: *mut usize) -> fmi2Status {
    call(c, "fmi2SerializedFMUstateSize", allowed::SET_STATE, |_| {
        let snap = live_snapshot(c, FMUstate).map_err(|e| format!("fmi2SerializedFMUstateSize: {e}"))?;
        if size.is_null() {
            return Err("fmi2SerializedFMUstateSize: size is a null pointer".into());
        }
        unsafe { *size = snap.to_bytes().len() };
        Ok(fmi2OK)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializeFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate, serializedState: *mut fmi2Byte, size: usize) -> fmi2Status {
    call(c, "fmi2SerializeFMUstate", allowed::SET_STATE, |_| {
        let snap = live_snapshot(c, FMUstate).map_err(|e| format!("fmi2SerializeFMUstate: {e}"))?;
        let bytes = snap.to_bytes();
        if size != bytes.len() {
            return Err(format!("fmi2SerializeFMUstate: buffer of {size} bytes, the state needs {}", bytes.len()));
        }
        let out = unsafe { slice_mut(serializedState as *mut u8, size, "fmi2SerializeFMUstate: serializedState") }?;
        out.copy_from_slice(&bytes);
        Ok(fmi2OK)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    serializedState: *const fmi2Byte,
    size: usize,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    call(c, "fmi2DeSerializeFMUstate", allowed::SET_STATE, |_| {
        if FMUstate.is_null() {
            return Err("fmi2DeSerializeFMUstate: FMUstate is a null pointer".into());
        }
        let bytes = unsafe { slice(serializedState as *const u8, size, "fmi2DeSerializeFMUstate: serializedState") }?;
        let snap = Snapshot::from_bytes(bytes).map_err(|e| format!("fmi2DeSerializeFMUstate: {e}"))?;
        let existing = unsafe { *FMUstate };
        if live_snapshot(c, existing).is_ok() {
            unsafe { *(existing as *mut Snapshot) = snap };
        } else {
            unsafe { *FMUstate = register_snapshot(c, snap) };
        }
        Ok(fmi2OK)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: fmi2Component,
    _vUnknown_ref: *const fmi2ValueReference,
    _nUnknown: usize,
    _vKnown_ref: *const fmi2ValueReference,
    _nKnown: usize,
    _dvKnown: *const fmi2Real,
    _dvUnknown: *mut fmi2Real,
) -> fmi2Status {
    not_supported(c, "fmi2GetDirectionalDerivative", "providesDirectionalDerivative is false")
}

// --- Model Exchange (not provided: the FMU is Co-Simulation only) ---------------------------

const CS_ONLY: &str = "DrivelineClunk is a Co-Simulation FMU; Model Exchange functions are not provided";

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterEventMode(c: fmi2Component) -> fmi2Status {
    not_supported(c, "fmi2EnterEventMode", CS_ONLY)
}
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2NewDiscreteStates(c: fmi2Component, _eventInfo: *mut fmi2EventInfo) -> fmi2Status {
    not_supported(c, "fmi2NewDiscreteStates", CS_ONLY)
}
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(c: fmi2Component) -> fmi2Status {
    not_supported(c, "fmi2EnterContinuousTimeMode", CS_ONLY)
}
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
    c: fmi2Component,
    _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
    _enterEventMode: *mut fmi2Boolean,
    _terminateSimulation: *mut fmi2Boolean,
) -> fmi2Status {
    not_supported(c, "fmi2CompletedIntegratorStep", CS_ONLY)
}
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetTime(c: fmi2Component, _time: fmi2Real) -> fmi2Status {
    not_supported(c, "fmi2SetTime", CS_ONLY)
}
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetContinuousStates(c: fmi2Component, _x: *const fmi2Real, _nx: usize) -> fmi2Status {
    not_supported(c, "fmi2SetContinuousStates", CS_ONLY)
}
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetDerivatives(c: fmi2Component, _derivatives: *mut fmi2Real, _nx: usize) -> fmi2Status {
    not_supported(c, "fmi2GetDerivatives", CS_ONLY)
}
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetEventIndicators(c: fmi2Component, _eventIndicators: *mut fmi2Real, _ni: usize) -> fmi2Status {
    not_supported(c, "fmi2GetEventIndicators", CS_ONLY)
}
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetContinuousStates(c: fmi2Component, _x: *mut fmi2Real, _nx: usize) -> fmi2Status {
    not_supported(c, "fmi2GetContinuousStates", CS_ONLY)
}
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(c: fmi2Component, _x_nominal: *mut fmi2Real, _nx: usize) -> fmi2Status {
    not_supported(c, "fmi2GetNominalsOfContinuousStates", CS_ONLY)
}

// --- Co-Simulation ----------------------------------------------------------------------------

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *const fmi2Real,
) -> fmi2Status {
    call(c, "fmi2SetRealInputDerivatives", allowed::SET, |i| {
        let vrs = unsafe { slice(vr, nvr, "fmi2SetRealInputDerivatives: vr") }?;
        let orders = unsafe { slice(order, nvr, "fmi2SetRealInputDerivatives: order") }?;
        let vals = unsafe { slice(value, nvr, "fmi2SetRealInputDerivatives: value") }?;
        i.set_input_derivatives(vrs, orders, vals)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    not_supported(c, "fmi2GetRealOutputDerivatives", "maxOutputDerivativeOrder is 0")
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DoStep(
    c: fmi2Component,
    currentCommunicationPoint: fmi2Real,
    communicationStepSize: fmi2Real,
    _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
) -> fmi2Status {
    call(c, "fmi2DoStep", allowed::STEP, |i| i.do_step(currentCommunicationPoint, communicationStepSize))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    not_supported(c, "fmi2CancelStep", "fmi2DoStep always completes before returning (no asynchronous steps)")
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Status) -> fmi2Status {
    call(c, "fmi2GetStatus", allowed::STATUS, |i| {
        if value.is_null() {
            return Err("fmi2GetStatus: value is a null pointer".into());
        }
        let v = match s {
            fmi2DoStepStatus => {
                if i.state == State::StepFailed { fmi2Discard } else { fmi2OK }
            }
            _ => return Err(format!("fmi2GetStatus: status kind {s} not available (only fmi2DoStepStatus)")),
        };
        unsafe { *value = v };
        Ok(fmi2OK)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Real) -> fmi2Status {
    call(c, "fmi2GetRealStatus", allowed::STATUS, |i| {
        if value.is_null() {
            return Err("fmi2GetRealStatus: value is a null pointer".into());
        }
        if s != fmi2LastSuccessfulTime {
            return Err(format!("fmi2GetRealStatus: status kind {s} not available (only fmi2LastSuccessfulTime)"));
        }
        unsafe { *value = i.last_successful_time };
        Ok(fmi2OK)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetIntegerStatus(c: fmi2Component, s: fmi2StatusKind, _value: *mut fmi2Integer) -> fmi2Status {
    call(c, "fmi2GetIntegerStatus", allowed::STATUS, |_| {
        Err(format!("fmi2GetIntegerStatus: status kind {s} not available (no Integer status is defined)"))
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBooleanStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Boolean) -> fmi2Status {
    call(c, "fmi2GetBooleanStatus", allowed::STATUS, |_| {
        if value.is_null() {
            return Err("fmi2GetBooleanStatus: value is a null pointer".into());
        }
        if s != fmi2Terminated {
            return Err(format!("fmi2GetBooleanStatus: status kind {s} not available (only fmi2Terminated)"));
        }
        // The FMU never asks the master to end the run: a failed step can be
        // retried from an earlier FMU state.
        unsafe { *value = fmi2False };
        Ok(fmi2OK)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStringStatus(c: fmi2Component, s: fmi2StatusKind, _value: *mut fmi2String) -> fmi2Status {
    call(c, "fmi2GetStringStatus", allowed::STATUS, |_| {
        Err(format!("fmi2GetStringStatus: status kind {s} not available (no asynchronous steps)"))
    })
}
