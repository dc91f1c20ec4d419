//! The FMI 2.0 C functions, generic over the model. [`crate::export_fmi2!`]
//! exports each under its standard name for one model.
//!
//! Each one: catch panics, check the instance pointer against the live set,
//! check the call is allowed in the current state and interface, check array
//! pointers, then hand over to [`Instance`]. Errors are logged through the
//! importer's logger and returned as `fmi2Error`; nothing is changed by a
//! rejected call. An FMU state belongs to the instance that made it: other
//! instances reject it, and fmi2FreeInstance frees the states its instance
//! still holds.
//!
//! # Safety
//! Every function's contract is the FMI 2.0 standard's: pointers are the
//! importer's, valid for the lengths it passes. Handles are checked against the
//! live set before use; null arrays are refused.

#![allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]

use std::ffi::{CString, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};

use crate::ffi::{Handle, LiveHandles, c_string, panic_message, slice, slice_mut};
use crate::instance::{CallResult, INSTANCE_MAGIC, Instance, Interface, State, allowed, fmi2_bool};
use crate::logging::Logger;
use crate::model::Model;
use crate::snapshot::{SNAPSHOT_MAGIC, Snapshot};
use crate::types::*;

static LIVE_HANDLES: LiveHandles = LiveHandles::new();

fn handles() -> std::sync::MutexGuard<'static, std::collections::BTreeMap<usize, Handle>> {
    LIVE_HANDLES.lock()
}

fn is_live_instance(c: fmi2Component) -> bool {
    LIVE_HANDLES.is_instance(c)
}

fn is_state_of(s: fmi2FMUstate, c: fmi2Component) -> bool {
    LIVE_HANDLES.is_state_of(s, c)
}

/// Runs `f` on a live instance in an allowed state; logs and maps errors and panics.
fn call<M: Model>(
    c: fmi2Component,
    function: &str,
    mask: u16,
    f: impl FnOnce(&mut Instance<M>) -> CallResult,
) -> fmi2Status {
    if !is_live_instance(c) {
        return fmi2Error;
    }
    // SAFETY: `c` is a live instance created by fmi2Instantiate (checked above).
    let inst = unsafe { &mut *(c as *mut Instance<M>) };
    if inst.magic != INSTANCE_MAGIC {
        return fmi2Error;
    }
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        inst.logger.trace_call(function);
        inst.check_state(function, mask)?;
        f(inst)
    }));
    // SAFETY: as above; the closure's borrow has ended.
    let inst = unsafe { &mut *(c as *mut Instance<M>) };
    match outcome {
        Ok(Ok(status)) => status,
        Ok(Err(message)) => {
            // Every error names the function that reports it.
            let message = if message.starts_with(function) { message } else { format!("{function}: {message}") };
            inst.log(fmi2Error, &message);
            fmi2Error
        }
        Err(panic) => {
            let what = panic_message(&*panic);
            inst.core.state = State::Error;
            inst.log(
                fmi2Error,
                &format!("{function}: internal error ({what}); the instance is now in the error state, call fmi2Reset"),
            );
            fmi2Error
        }
    }
}

/// `call` for a function of one interface only.
fn call_for<M: Model>(
    c: fmi2Component,
    function: &str,
    interface: Interface,
    mask: u16,
    f: impl FnOnce(&mut Instance<M>) -> CallResult,
) -> fmi2Status {
    call::<M>(c, function, allowed::ANY | State::Fatal.bits(), |inst| {
        inst.check_interface(function, interface)?;
        inst.check_state(function, mask)?;
        f(inst)
    })
}

fn out_pointer<T>(p: *mut T, function: &str, what: &str) -> Result<(), String> {
    if p.is_null() { Err(format!("{function}: {what} is a null pointer")) } else { Ok(()) }
}

fn not_supported<M: Model>(c: fmi2Component, function: &str, why: &str) -> fmi2Status {
    call::<M>(c, function, allowed::ANY, |_| Err(format!("{function} is not supported: {why}")))
}

// --- common functions ------------------------------------------------------------

pub fn get_types_platform() -> *const c_char {
    c"default".as_ptr()
}

pub fn get_version() -> *const c_char {
    c"2.0".as_ptr()
}

pub unsafe fn set_debug_logging<M: Model>(
    c: fmi2Component,
    on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    call::<M>(c, "fmi2SetDebugLogging", allowed::ANY, |inst| {
        let cats = unsafe { slice(categories, n, "categories") }?;
        let mut names = Vec::with_capacity(cats.len());
        for &p in cats {
            names.push(unsafe { c_string(p) }.ok_or("fmi2SetDebugLogging: a category name is a null pointer")?);
        }
        inst.logger.set_debug_logging(on != fmi2False, &names)?;
        Ok(fmi2OK)
    })
}

pub unsafe fn instantiate<M: Model>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    guid: fmi2String,
    functions: *const fmi2CallbackFunctions,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    catch_unwind(|| {
        if functions.is_null() {
            return std::ptr::null_mut();
        }
        let description = M::description();
        // SAFETY: non-null, points to the importer's callback table; copied here.
        let callbacks = unsafe { *functions };
        let name = unsafe { c_string(instance_name) }.unwrap_or_default();
        let logger = Logger::new(callbacks, CString::new(name.clone()).unwrap_or_default(), logging_on != fmi2False);
        let fail = |msg: String| {
            logger.log(fmi2Error, &msg);
            std::ptr::null_mut()
        };
        if name.is_empty() {
            return fail("fmi2Instantiate: instanceName must be a non-empty string".into());
        }
        let interface = match fmu_type {
            fmi2CoSimulation => Interface::CoSimulation,
            fmi2ModelExchange if description.model_exchange.is_some() => Interface::ModelExchange,
            fmi2ModelExchange => {
                return fail(format!(
                    "fmi2Instantiate: {} is a Co-Simulation FMU; Model Exchange is not provided",
                    description.model_identifier
                ));
            }
            other => {
                return fail(format!(
                    "fmi2Instantiate: fmuType {other} is neither fmi2ModelExchange (0) nor fmi2CoSimulation (1)"
                ));
            }
        };
        match unsafe { c_string(guid) } {
            Some(g) if g == description.guid => {}
            g => return fail(format!("fmi2Instantiate: GUID {g:?} does not match this FMU's {}", description.guid)),
        }
        logger.log(fmi2OK, &format!("instantiated {name} for {interface:?}"));
        let ptr = Box::into_raw(Box::new(Instance::<M>::new(logger, interface)));
        handles().insert(ptr as usize, Handle::Instance);
        ptr as fmi2Component
    })
    .unwrap_or(std::ptr::null_mut())
}

pub unsafe fn free_instance<M: Model>(c: fmi2Component) {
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
            unsafe { Box::from_raw(s as *mut Snapshot<M>) }.magic = 0;
        }
        // SAFETY: was a live instance (just removed from the live set), created by Box::into_raw.
        let mut inst = unsafe { Box::from_raw(c as *mut Instance<M>) };
        inst.logger.trace_call("fmi2FreeInstance");
        inst.magic = 0;
    });
}

pub unsafe fn setup_experiment<M: Model>(
    c: fmi2Component,
    tol_defined: fmi2Boolean,
    tol: f64,
    start: f64,
    stop_defined: fmi2Boolean,
    stop: f64,
) -> fmi2Status {
    call::<M>(c, "fmi2SetupExperiment", allowed::INSTANTIATED, |inst| {
        inst.setup_experiment(
            (tol_defined != fmi2False).then_some(tol),
            start,
            (stop_defined != fmi2False).then_some(stop),
        )
    })
}

pub unsafe fn enter_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    call::<M>(c, "fmi2EnterInitializationMode", allowed::INSTANTIATED, |i| i.enter_initialization_mode())
}

pub unsafe fn exit_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    call::<M>(c, "fmi2ExitInitializationMode", allowed::INIT, |i| i.exit_initialization_mode())
}

pub unsafe fn terminate<M: Model>(c: fmi2Component) -> fmi2Status {
    call::<M>(c, "fmi2Terminate", allowed::TERMINATE, |i| i.terminate())
}

pub unsafe fn reset<M: Model>(c: fmi2Component) -> fmi2Status {
    call::<M>(c, "fmi2Reset", allowed::ANY, |i| {
        i.reset();
        Ok(fmi2OK)
    })
}

// --- getters and setters -------------------------------------------------------------

pub unsafe fn get_real<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    call::<M>(c, "fmi2GetReal", allowed::GET, |i| {
        let vrs = unsafe { slice(vr, n, "fmi2GetReal: vr") }?;
        let out = unsafe { slice_mut(value, n, "fmi2GetReal: value") }?;
        i.get_real(vrs, out)
    })
}

pub unsafe fn get_integer<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    call::<M>(c, "fmi2GetInteger", allowed::GET, |i| {
        let vrs = unsafe { slice(vr, n, "fmi2GetInteger: vr") }?;
        let out = unsafe { slice_mut(value, n, "fmi2GetInteger: value") }?;
        i.get_integer(vrs, out)
    })
}

pub unsafe fn get_boolean<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    call::<M>(c, "fmi2GetBoolean", allowed::GET, |i| {
        let vrs = unsafe { slice(vr, n, "fmi2GetBoolean: vr") }?;
        let out = unsafe { slice_mut(value, n, "fmi2GetBoolean: value") }?;
        i.get_boolean(vrs, out)
    })
}

pub unsafe fn get_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    call::<M>(c, "fmi2GetString", allowed::GET, |_| {
        let vrs = unsafe { slice(vr, n, "fmi2GetString: vr") }?;
        let _ = unsafe { slice_mut(value, n, "fmi2GetString: value") }?;
        no_strings("fmi2GetString", vrs)
    })
}

pub unsafe fn set_real<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    call::<M>(c, "fmi2SetReal", allowed::SET_REAL, |i| {
        let vrs = unsafe { slice(vr, n, "fmi2SetReal: vr") }?;
        let vals = unsafe { slice(value, n, "fmi2SetReal: value") }?;
        i.set_real(vrs, vals)
    })
}

pub unsafe fn set_integer<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    call::<M>(c, "fmi2SetInteger", allowed::SET_DISCRETE, |i| {
        let vrs = unsafe { slice(vr, n, "fmi2SetInteger: vr") }?;
        let vals = unsafe { slice(value, n, "fmi2SetInteger: value") }?;
        i.set_integer(vrs, vals)
    })
}

pub unsafe fn set_boolean<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    call::<M>(c, "fmi2SetBoolean", allowed::SET_DISCRETE, |i| {
        let vrs = unsafe { slice(vr, n, "fmi2SetBoolean: vr") }?;
        let vals = unsafe { slice(value, n, "fmi2SetBoolean: value") }?;
        i.set_boolean(vrs, vals)
    })
}

pub unsafe fn set_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *const fmi2String,
) -> fmi2Status {
    call::<M>(c, "fmi2SetString", allowed::SET_DISCRETE, |_| {
        let vrs = unsafe { slice(vr, n, "fmi2SetString: vr") }?;
        let _ = unsafe { slice(value, n, "fmi2SetString: value") }?;
        no_strings("fmi2SetString", vrs)
    })
}

fn no_strings(function: &str, vrs: &[fmi2ValueReference]) -> CallResult {
    match vrs.first() {
        None => Ok(fmi2OK),
        Some(v) => Err(format!("{function}: unknown value reference {v} (the FMU has no String variables)")),
    }
}

// --- FMU state ------------------------------------------------------------------------

/// A live FMU state of instance `c`.
fn live_snapshot<'a, M: Model>(c: fmi2Component, s: fmi2FMUstate) -> Result<&'a mut Snapshot<M>, String> {
    if !is_state_of(s, c) {
        return Err("FMU state pointer is null, freed, or not an FMU state of this instance".into());
    }
    // SAFETY: live handle created by Box::into_raw of a Snapshot of this model.
    let snap = unsafe { &mut *(s as *mut Snapshot<M>) };
    if snap.magic != SNAPSHOT_MAGIC {
        return Err("FMU state pointer does not point to an FMU state".into());
    }
    Ok(snap)
}

/// Stores `snap` in the importer's handle variable: over the state it already
/// names if that is one of this instance's (reuse), else in a new one.
unsafe fn store_snapshot<M: Model>(c: fmi2Component, out: *mut fmi2FMUstate, snap: Snapshot<M>) {
    // SAFETY: `out` is non-null (checked by the callers), the importer's variable.
    let existing = unsafe { *out };
    match live_snapshot::<M>(c, existing) {
        Ok(slot) => *slot = snap,
        Err(_) => {
            let ptr = Box::into_raw(Box::new(snap));
            handles().insert(ptr as usize, Handle::State { owner: c as usize });
            unsafe { *out = ptr as fmi2FMUstate };
        }
    }
}

pub unsafe fn get_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    call::<M>(c, "fmi2GetFMUstate", allowed::FMU_STATE, |i| {
        out_pointer(state, "fmi2GetFMUstate", "FMUstate")?;
        unsafe { store_snapshot(c, state, Snapshot::take(i)) };
        Ok(fmi2OK)
    })
}

pub unsafe fn set_fmu_state<M: Model>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    call::<M>(c, "fmi2SetFMUstate", allowed::FMU_STATE, |i| {
        let snap = live_snapshot::<M>(c, state).map_err(|e| format!("fmi2SetFMUstate: {e}"))?;
        snap.restore_into(i)?;
        Ok(fmi2OK)
    })
}

pub unsafe fn free_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    call::<M>(c, "fmi2FreeFMUstate", allowed::FMU_STATE, |_| {
        out_pointer(state, "fmi2FreeFMUstate", "FMUstate")?;
        // SAFETY: non-null pointer to the importer's handle variable.
        let s = unsafe { *state };
        if s.is_null() {
            return Ok(fmi2OK); // nothing to free, as the spec allows
        }
        live_snapshot::<M>(c, s).map_err(|e| format!("fmi2FreeFMUstate: {e}"))?;
        handles().remove(&(s as usize));
        // SAFETY: was live, created by Box::into_raw of a Snapshot.
        let mut snap = unsafe { Box::from_raw(s as *mut Snapshot<M>) };
        snap.magic = 0;
        unsafe { *state = std::ptr::null_mut() };
        Ok(fmi2OK)
    })
}

pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    call::<M>(c, "fmi2SerializedFMUstateSize", allowed::FMU_STATE, |_| {
        let snap = live_snapshot::<M>(c, state).map_err(|e| format!("fmi2SerializedFMUstateSize: {e}"))?;
        out_pointer(size, "fmi2SerializedFMUstateSize", "size")?;
        unsafe { *size = snap.to_bytes().len() };
        Ok(fmi2OK)
    })
}

pub unsafe fn serialize_fmu_state<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    bytes: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    call::<M>(c, "fmi2SerializeFMUstate", allowed::FMU_STATE, |_| {
        let snap = live_snapshot::<M>(c, state).map_err(|e| format!("fmi2SerializeFMUstate: {e}"))?;
        let data = snap.to_bytes();
        if size != data.len() {
            return Err(format!("fmi2SerializeFMUstate: buffer of {size} bytes, the state needs {}", data.len()));
        }
        let out = unsafe { slice_mut(bytes as *mut u8, size, "fmi2SerializeFMUstate: serializedState") }?;
        out.copy_from_slice(&data);
        Ok(fmi2OK)
    })
}

pub unsafe fn deserialize_fmu_state<M: Model>(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    call::<M>(c, "fmi2DeSerializeFMUstate", allowed::FMU_STATE, |_| {
        out_pointer(state, "fmi2DeSerializeFMUstate", "FMUstate")?;
        let data = unsafe { slice(bytes as *const u8, size, "fmi2DeSerializeFMUstate: serializedState") }?;
        let snap = Snapshot::<M>::from_bytes(data).map_err(|e| format!("fmi2DeSerializeFMUstate: {e}"))?;
        unsafe { store_snapshot(c, state, snap) };
        Ok(fmi2OK)
    })
}

pub unsafe fn get_directional_derivative<M: Model>(c: fmi2Component) -> fmi2Status {
    not_supported::<M>(c, "fmi2GetDirectionalDerivative", "providesDirectionalDerivative is false")
}

// --- Model Exchange ------------------------------------------------------------------------

pub unsafe fn enter_event_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    call_for::<M>(c, "fmi2EnterEventMode", Interface::ModelExchange, allowed::ENTER_EVENT_MODE, |i| {
        i.enter_event_mode()
    })
}

pub unsafe fn new_discrete_states<M: Model>(c: fmi2Component, info: *mut fmi2EventInfo) -> fmi2Status {
    call_for::<M>(c, "fmi2NewDiscreteStates", Interface::ModelExchange, allowed::EVENT, |i| {
        out_pointer(info, "fmi2NewDiscreteStates", "eventInfo")?;
        // SAFETY: non-null, the importer's event-info structure.
        let mut update = unsafe { *info };
        let status = i.new_discrete_states(&mut update)?;
        unsafe { *info = update };
        Ok(status)
    })
}

pub unsafe fn enter_continuous_time_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    call_for::<M>(c, "fmi2EnterContinuousTimeMode", Interface::ModelExchange, allowed::EVENT, |i| {
        i.enter_continuous_time_mode()
    })
}

pub unsafe fn completed_integrator_step<M: Model>(
    c: fmi2Component,
    _no_set_prior: fmi2Boolean,
    enter_event_mode: *mut fmi2Boolean,
    terminate_simulation: *mut fmi2Boolean,
) -> fmi2Status {
    call_for::<M>(c, "fmi2CompletedIntegratorStep", Interface::ModelExchange, allowed::CONTINUOUS, |i| {
        out_pointer(enter_event_mode, "fmi2CompletedIntegratorStep", "enterEventMode")?;
        out_pointer(terminate_simulation, "fmi2CompletedIntegratorStep", "terminateSimulation")?;
        let event = i.completed_integrator_step()?;
        unsafe {
            *enter_event_mode = fmi2_bool(event);
            *terminate_simulation = fmi2False;
        }
        Ok(fmi2OK)
    })
}

pub unsafe fn set_time<M: Model>(c: fmi2Component, time: f64) -> fmi2Status {
    call_for::<M>(c, "fmi2SetTime", Interface::ModelExchange, allowed::SET_TIME, |i| i.set_time(time))
}

pub unsafe fn set_continuous_states<M: Model>(c: fmi2Component, x: *const fmi2Real, nx: usize) -> fmi2Status {
    call_for::<M>(c, "fmi2SetContinuousStates", Interface::ModelExchange, allowed::CONTINUOUS, |i| {
        let x = unsafe { slice(x, nx, "fmi2SetContinuousStates: x") }?;
        i.set_continuous_states(x)
    })
}

pub unsafe fn get_derivatives<M: Model>(c: fmi2Component, dx: *mut fmi2Real, nx: usize) -> fmi2Status {
    call_for::<M>(c, "fmi2GetDerivatives", Interface::ModelExchange, allowed::GET_DERIVATIVES, |i| {
        let dx = unsafe { slice_mut(dx, nx, "fmi2GetDerivatives: derivatives") }?;
        i.get_derivatives(dx)
    })
}

pub unsafe fn get_event_indicators<M: Model>(c: fmi2Component, z: *mut fmi2Real, ni: usize) -> fmi2Status {
    call_for::<M>(c, "fmi2GetEventIndicators", Interface::ModelExchange, allowed::GET_STATES, |i| {
        let z = unsafe { slice_mut(z, ni, "fmi2GetEventIndicators: eventIndicators") }?;
        i.get_event_indicators(z)
    })
}

pub unsafe fn get_continuous_states<M: Model>(c: fmi2Component, x: *mut fmi2Real, nx: usize) -> fmi2Status {
    call_for::<M>(c, "fmi2GetContinuousStates", Interface::ModelExchange, allowed::GET_STATES, |i| {
        let x = unsafe { slice_mut(x, nx, "fmi2GetContinuousStates: x") }?;
        i.get_continuous_states(x)
    })
}

pub unsafe fn get_nominals_of_continuous_states<M: Model>(c: fmi2Component, x: *mut fmi2Real, nx: usize) -> fmi2Status {
    call_for::<M>(c, "fmi2GetNominalsOfContinuousStates", Interface::ModelExchange, allowed::GET_NOMINALS, |i| {
        let x = unsafe { slice_mut(x, nx, "fmi2GetNominalsOfContinuousStates: x_nominal") }?;
        i.get_nominals(x)
    })
}

// --- Co-Simulation ----------------------------------------------------------------------------

pub unsafe fn set_real_input_derivatives<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    order: *const fmi2Integer,
    value: *const fmi2Real,
) -> fmi2Status {
    call_for::<M>(c, "fmi2SetRealInputDerivatives", Interface::CoSimulation, allowed::SET_INPUT_DERIVATIVES, |i| {
        let vrs = unsafe { slice(vr, n, "fmi2SetRealInputDerivatives: vr") }?;
        let orders = unsafe { slice(order, n, "fmi2SetRealInputDerivatives: order") }?;
        let vals = unsafe { slice(value, n, "fmi2SetRealInputDerivatives: value") }?;
        i.set_input_derivatives(vrs, orders, vals)
    })
}

pub unsafe fn get_real_output_derivatives<M: Model>(c: fmi2Component) -> fmi2Status {
    not_supported::<M>(c, "fmi2GetRealOutputDerivatives", "maxOutputDerivativeOrder is 0")
}

pub unsafe fn do_step<M: Model>(c: fmi2Component, t: f64, h: f64) -> fmi2Status {
    call_for::<M>(c, "fmi2DoStep", Interface::CoSimulation, allowed::STEP, |i| i.do_step(t, h))
}

pub unsafe fn cancel_step<M: Model>(c: fmi2Component) -> fmi2Status {
    not_supported::<M>(c, "fmi2CancelStep", "fmi2DoStep always completes before returning (no asynchronous steps)")
}

pub unsafe fn get_status<M: Model>(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2Status) -> fmi2Status {
    call_for::<M>(c, "fmi2GetStatus", Interface::CoSimulation, allowed::STATUS, |i| {
        out_pointer(value, "fmi2GetStatus", "value")?;
        let v = match kind {
            fmi2DoStepStatus => {
                if i.core.state == State::StepFailed {
                    fmi2Discard
                } else {
                    fmi2OK
                }
            }
            _ => return Err(format!("fmi2GetStatus: status kind {kind} not available (only fmi2DoStepStatus)")),
        };
        unsafe { *value = v };
        Ok(fmi2OK)
    })
}

pub unsafe fn get_real_status<M: Model>(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2Real) -> fmi2Status {
    call_for::<M>(c, "fmi2GetRealStatus", Interface::CoSimulation, allowed::STATUS, |i| {
        out_pointer(value, "fmi2GetRealStatus", "value")?;
        if kind != fmi2LastSuccessfulTime {
            return Err(format!("fmi2GetRealStatus: status kind {kind} not available (only fmi2LastSuccessfulTime)"));
        }
        unsafe { *value = i.core.last_successful_time };
        Ok(fmi2OK)
    })
}

pub unsafe fn get_integer_status<M: Model>(c: fmi2Component, kind: fmi2StatusKind) -> fmi2Status {
    call_for::<M>(c, "fmi2GetIntegerStatus", Interface::CoSimulation, allowed::STATUS, |_| {
        Err(format!("fmi2GetIntegerStatus: status kind {kind} not available (no Integer status is defined)"))
    })
}

pub unsafe fn get_boolean_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    call_for::<M>(c, "fmi2GetBooleanStatus", Interface::CoSimulation, allowed::STATUS, |_| {
        out_pointer(value, "fmi2GetBooleanStatus", "value")?;
        if kind != fmi2Terminated {
            return Err(format!("fmi2GetBooleanStatus: status kind {kind} not available (only fmi2Terminated)"));
        }
        // The FMU never asks the master to end the run: a failed step can be
        // retried from an earlier FMU state.
        unsafe { *value = fmi2False };
        Ok(fmi2OK)
    })
}

pub unsafe fn get_string_status<M: Model>(c: fmi2Component, kind: fmi2StatusKind) -> fmi2Status {
    call_for::<M>(c, "fmi2GetStringStatus", Interface::CoSimulation, allowed::STATUS, |_| {
        Err(format!("fmi2GetStringStatus: status kind {kind} not available (no asynchronous steps)"))
    })
}
