//! The FMI 3.0 C functions, generic over the model. [`crate::export_fmi3!`]
//! exports each under its standard name for one model.
//!
//! The instance is the FMI 2.0 layer's [`Instance`]: its Co-Simulation
//! machine is FMI 3.0's (step complete is step mode; event mode for a model
//! with a clock, at its ticks, when the master asks for it with
//! `eventModeUsed`) and its Model Exchange machine is FMI 3.0's
//! (initialisation, event and continuous-time mode). What differs is the C side, done here: the
//! instantiate functions, `fmi3EnterInitializationMode` taking the
//! experiment, the typed getters and setters with `nValues`, `fmi3DoStep`'s
//! out-arguments, `fmi3UpdateDiscreteStates`, and the event indicators as
//! variables.
//!
//! Each function catches panics, checks the instance pointer against this
//! layer's own live set (an FMI 2.0 handle is refused), checks the state and
//! interface and every pointer before anything changes; a rejected call is
//! logged and returns `fmi3Error` and leaves the instance, and the importer's
//! output arrays, as they were.
//!
//! # Safety
//! Every function's contract is the FMI 3.0 standard's: pointers are the
//! importer's, valid for the lengths it passes. Handles are checked against
//! the live set before use; null arrays of non-zero length are refused.

#![allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]

use std::ffi::{CString, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};

use clunk_fmi2::ffi::{Handle, LiveHandles, c_string, panic_message, slice, slice_mut};
use clunk_fmi2::instance::{CallResult, INSTANCE_MAGIC, Instance, Interface, State, StepEnd};
use clunk_fmi2::logging::Logger;
use clunk_fmi2::model::Model;
use clunk_fmi2::snapshot::{SNAPSHOT_MAGIC, Snapshot};
use clunk_fmi2::types::{fmi2Error, fmi2EventInfo, fmi2False, fmi2OK};

use crate::model_description::event_indicator_vrs;
use crate::types::*;

/// The states in which each function may be called (FMI 3.0 §4.2, §3.2).
pub mod allowed {
    use clunk_fmi2::instance::State::*;
    /// The sets FMI 3.0 shares with FMI 2.0.
    pub use clunk_fmi2::instance::allowed::{
        ANY, GET, INIT, INSTANTIATED, SET_DISCRETE, SET_REAL as SET_FLOAT, STEP, mask,
    };

    pub const TERMINATE: u16 = mask(&[StepComplete, StepFailed, EventMode, ContinuousTimeMode]);
    pub const ENTER_EVENT_MODE: u16 = mask(&[EventMode, ContinuousTimeMode]);
    pub const EVENT: u16 = EventMode as u16;
    pub const CONTINUOUS: u16 = ContinuousTimeMode as u16;
    pub const SET_TIME: u16 = mask(&[EventMode, ContinuousTimeMode]);
    pub const GET_STATES: u16 = mask(&[InitializationMode, EventMode, ContinuousTimeMode, Terminated]);
    pub const GET_NOMINALS: u16 = mask(&[Instantiated, InitializationMode, EventMode, ContinuousTimeMode, Terminated]);
}

static LIVE_HANDLES: LiveHandles = LiveHandles::new();

fn handles() -> std::sync::MutexGuard<'static, std::collections::BTreeMap<usize, Handle>> {
    LIVE_HANDLES.lock()
}

fn is_live_instance(c: fmi3Instance) -> bool {
    LIVE_HANDLES.is_instance(c)
}

fn is_state_of(s: fmi3FMUState, c: fmi3Instance) -> bool {
    LIVE_HANDLES.is_state_of(s, c)
}

/// The message of an error for `function`: the instance's own messages name
/// the FMI 2.0 function they were written for, which this call is not.
fn message_for(function: &str, message: String) -> String {
    if message.starts_with(function) {
        return message;
    }
    let rest = match message.strip_prefix("fmi2") {
        Some(tail) => match tail.find(": ") {
            Some(at) if tail[..at].chars().all(|ch| ch.is_ascii_alphanumeric()) => &tail[at + 2..],
            _ => &message,
        },
        None => &message,
    };
    format!("{function}: {rest}")
}

/// Runs `f` on a live instance in an allowed state; logs and maps errors and panics.
fn call<M: Model>(
    c: fmi3Instance,
    function: &str,
    mask: u16,
    f: impl FnOnce(&mut Instance<M>) -> CallResult,
) -> fmi3Status {
    if !is_live_instance(c) {
        return fmi3Error;
    }
    // SAFETY: `c` is a live instance created by this layer's instantiate (checked above).
    let inst = unsafe { &mut *(c as *mut Instance<M>) };
    if inst.magic != INSTANCE_MAGIC {
        return fmi3Error;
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
            inst.log(fmi2Error, &message_for(function, message));
            fmi3Error
        }
        Err(panic) => {
            let what = panic_message(&*panic);
            inst.core.state = State::Error;
            inst.log(
                fmi2Error,
                &format!("{function}: internal error ({what}); the instance is now in the error state, call fmi3Reset"),
            );
            fmi3Error
        }
    }
}

/// `call` for a function of one interface only.
fn call_for<M: Model>(
    c: fmi3Instance,
    function: &str,
    interface: Interface,
    mask: u16,
    f: impl FnOnce(&mut Instance<M>) -> CallResult,
) -> fmi3Status {
    call::<M>(c, function, allowed::ANY | State::Fatal.bits(), |inst| {
        inst.check_interface(function, interface)?;
        inst.check_state(function, mask)?;
        f(inst)
    })
}

fn out_pointer<T>(p: *mut T, what: &str) -> Result<(), String> {
    if p.is_null() { Err(format!("{what} is a null pointer")) } else { Ok(()) }
}

/// Every variable is a scalar: one value per value reference.
fn check_values(n_vr: usize, n_values: usize) -> Result<(), String> {
    if n_vr != n_values {
        return Err(format!("nValues = {n_values} for {n_vr} value references (every variable is a scalar)"));
    }
    Ok(())
}

/// A function this FMU declares it does not provide; refused in every state.
pub unsafe fn not_supported<M: Model>(c: fmi3Instance, function: &str, why: &str) -> fmi3Status {
    call::<M>(c, function, allowed::ANY, |_| Err(format!("not supported: {why}")))
}

// --- common functions ------------------------------------------------------------

pub fn get_version() -> *const c_char {
    c"3.0".as_ptr()
}

pub unsafe fn set_debug_logging<M: Model>(
    c: fmi3Instance,
    on: fmi3Boolean,
    n: usize,
    categories: *const fmi3String,
) -> fmi3Status {
    call::<M>(c, "fmi3SetDebugLogging", allowed::ANY, |inst| {
        let cats = unsafe { slice(categories, n, "categories") }?;
        let mut names = Vec::with_capacity(cats.len());
        for &p in cats {
            names.push(unsafe { c_string(p) }.ok_or("a category name is a null pointer")?);
        }
        inst.logger.set_debug_logging(on, &names)?;
        Ok(fmi2OK)
    })
}

/// An instance of `interface`, or null with the reason logged.
pub unsafe fn instantiate<M: Model>(
    interface: Interface,
    function: &str,
    instance_name: fmi3String,
    token: fmi3String,
    logging_on: fmi3Boolean,
    environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    refusal: Option<String>,
    (event_mode_used, early_return_allowed): (bool, bool),
) -> fmi3Instance {
    catch_unwind(AssertUnwindSafe(|| {
        let description = M::description();
        let name = unsafe { c_string(instance_name) }.unwrap_or_default();
        let logger =
            Logger::new_fmi3(log_message, environment, CString::new(name.clone()).unwrap_or_default(), logging_on);
        let fail = |msg: String| {
            logger.log(fmi2Error, &format!("{function}: {msg}"));
            std::ptr::null_mut()
        };
        if name.is_empty() {
            return fail("instanceName must be a non-empty string".into());
        }
        if let Some(why) = refusal {
            return fail(why);
        }
        if interface == Interface::ModelExchange && description.model_exchange.is_none() {
            return fail(format!("{} provides Co-Simulation only", description.model_identifier));
        }
        match unsafe { c_string(token) } {
            Some(t) if t == description.guid => {}
            t => {
                return fail(format!("instantiationToken {t:?} does not match this FMU's {}", description.guid));
            }
        }
        logger.log(fmi2OK, &format!("instantiated {name} for {interface:?} (FMI 3.0)"));
        if event_mode_used && M::clock().is_none() {
            return fail("eventModeUsed is true, but the FMU has no event mode".into());
        }
        let mut instance = Instance::<M>::new(logger, interface);
        instance.event_mode_used = event_mode_used;
        instance.early_return_allowed = early_return_allowed;
        let ptr = Box::into_raw(Box::new(instance));
        handles().insert(ptr as usize, Handle::Instance);
        ptr as fmi3Instance
    }))
    .unwrap_or(std::ptr::null_mut())
}

pub unsafe fn free_instance<M: Model>(c: fmi3Instance) {
    let _ = catch_unwind(|| {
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
        inst.logger.trace_call("fmi3FreeInstance");
        inst.magic = 0;
    });
}

pub unsafe fn enter_initialization_mode<M: Model>(
    c: fmi3Instance,
    tolerance_defined: fmi3Boolean,
    tolerance: f64,
    start: f64,
    stop_defined: fmi3Boolean,
    stop: f64,
) -> fmi3Status {
    call::<M>(c, "fmi3EnterInitializationMode", allowed::INSTANTIATED, |inst| {
        // The experiment is taken first: if it is refused, the instance stays instantiated.
        inst.setup_experiment(tolerance_defined.then_some(tolerance), start, stop_defined.then_some(stop))?;
        inst.enter_initialization_mode()
    })
}

pub unsafe fn exit_initialization_mode<M: Model>(c: fmi3Instance) -> fmi3Status {
    call::<M>(c, "fmi3ExitInitializationMode", allowed::INIT, |i| {
        let status = i.exit_initialization_mode()?;
        // Co-Simulation with event mode starts in event mode (FMI 3.0 §4.2).
        if i.interface == Interface::CoSimulation && i.event_mode_used {
            i.core.state = State::EventMode;
        }
        Ok(status)
    })
}

pub unsafe fn enter_event_mode<M: Model>(c: fmi3Instance) -> fmi3Status {
    call::<M>(c, "fmi3EnterEventMode", allowed::ANY, |i| {
        if i.interface == Interface::CoSimulation {
            check_event_mode_used(i, "fmi3EnterEventMode")?;
            i.check_state("fmi3EnterEventMode", allowed::STEP)?;
        } else {
            i.check_state("fmi3EnterEventMode", allowed::ENTER_EVENT_MODE)?;
        }
        i.enter_event_mode()
    })
}

/// Co-Simulation's event mode exists only for an instance that asked for it.
fn check_event_mode_used<M: Model>(i: &Instance<M>, function: &str) -> Result<(), String> {
    if !i.event_mode_used {
        let why =
            if M::clock().is_some() { "eventModeUsed was false at instantiation" } else { "hasEventMode is false" };
        return Err(format!("{function}: {why}: the instance is always in step mode"));
    }
    Ok(())
}

/// `fmi3EnterStepMode` (Co-Simulation with event mode): a tick not handled
/// by `fmi3UpdateDiscreteStates` runs first, so that none is skipped.
pub unsafe fn enter_step_mode<M: Model>(c: fmi3Instance) -> fmi3Status {
    call_for::<M>(c, "fmi3EnterStepMode", Interface::CoSimulation, allowed::ANY, |i| {
        check_event_mode_used(i, "fmi3EnterStepMode")?;
        i.check_state("fmi3EnterStepMode", allowed::EVENT)?;
        i.update_clocked()?;
        i.core.state = State::StepComplete;
        Ok(fmi2OK)
    })
}

/// The value reference of the model's clock, checked.
fn clock_of<M: Model>(vrs: &[fmi3ValueReference]) -> Result<&'static clunk_fmi2::Clock, String> {
    let clock = M::clock();
    for vr in vrs {
        if clock.is_none_or(|k| k.vr != *vr) {
            return Err(format!("unknown clock value reference {vr}"));
        }
    }
    clock.ok_or_else(|| "the FMU has no clocks".to_string())
}

/// `fmi3GetClock`: whether the clock ticks now (in event mode at a tick).
pub unsafe fn get_clock<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    values: *mut fmi3Clock,
) -> fmi3Status {
    call::<M>(c, "fmi3GetClock", allowed::GET, |i| {
        let vrs = unsafe { slice(vr, n, "valueReferences") }?;
        if vrs.is_empty() {
            return Ok(fmi2OK);
        }
        clock_of::<M>(vrs)?;
        let out = unsafe { slice_mut(values as *mut u8, n, "values") }?;
        let active = i.core.state == State::EventMode && i.tick_due();
        out.iter_mut().for_each(|b| *b = u8::from(active));
        Ok(fmi2OK)
    })
}

/// `fmi3SetClock` in event mode: a time-based clock can only be set active
/// at its ticks, and not inactive there.
pub unsafe fn set_clock<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    values: *const fmi3Clock,
) -> fmi3Status {
    call::<M>(c, "fmi3SetClock", allowed::ANY, |i| {
        let vrs = unsafe { slice(vr, n, "valueReferences") }?;
        if vrs.is_empty() {
            return Ok(fmi2OK);
        }
        let clock = clock_of::<M>(vrs)?;
        i.check_state("fmi3SetClock", allowed::EVENT)?;
        let bytes = unsafe { slice(values as *const u8, n, "values") }?;
        let due = i.tick_due();
        for &b in bytes {
            match (b != 0, due) {
                (true, false) => {
                    return Err(format!(
                        "{} ticks only at multiples of its interval from the start; not at t = {} s",
                        clock.name,
                        i.time()
                    ));
                }
                (false, true) => {
                    return Err(format!("{} ticks at t = {} s; it cannot be set inactive there", clock.name, i.time()));
                }
                _ => {}
            }
        }
        Ok(fmi2OK)
    })
}

/// `fmi3GetIntervalDecimal`: the clock's interval, fixed by the parameters
/// (`fmi3IntervalChanged` in initialisation mode, when it becomes known).
pub unsafe fn get_interval_decimal<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    intervals: *mut fmi3Float64,
    qualifiers: *mut fmi3IntervalQualifier,
) -> fmi3Status {
    call::<M>(c, "fmi3GetIntervalDecimal", allowed::GET, |i| {
        let vrs = unsafe { slice(vr, n, "valueReferences") }?;
        if vrs.is_empty() {
            return Ok(fmi2OK);
        }
        clock_of::<M>(vrs)?;
        let out = unsafe { slice_mut(intervals, n, "intervals") }?;
        let q = unsafe { slice_mut(qualifiers, n, "qualifiers") }?;
        let interval = M::clock_interval(&i.core.params);
        let qualifier = if i.core.state == State::InitializationMode { 2 } else { 1 };
        out.iter_mut().for_each(|x| *x = interval);
        q.iter_mut().for_each(|x| *x = qualifier);
        Ok(fmi2OK)
    })
}

/// `fmi3GetShiftDecimal`: the first tick is one interval after the start.
pub unsafe fn get_shift_decimal<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    shifts: *mut fmi3Float64,
) -> fmi3Status {
    call::<M>(c, "fmi3GetShiftDecimal", allowed::GET, |_| {
        let vrs = unsafe { slice(vr, n, "valueReferences") }?;
        if vrs.is_empty() {
            return Ok(fmi2OK);
        }
        clock_of::<M>(vrs)?;
        let out = unsafe { slice_mut(shifts, n, "shifts") }?;
        out.iter_mut().for_each(|x| *x = 0.0);
        Ok(fmi2OK)
    })
}

pub unsafe fn terminate<M: Model>(c: fmi3Instance) -> fmi3Status {
    call::<M>(c, "fmi3Terminate", allowed::TERMINATE, |i| i.terminate())
}

pub unsafe fn reset<M: Model>(c: fmi3Instance) -> fmi3Status {
    call::<M>(c, "fmi3Reset", allowed::ANY, |i| {
        i.reset();
        Ok(fmi2OK)
    })
}

// --- getters and setters -------------------------------------------------------------

pub unsafe fn get_float64<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    value: *mut fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    call::<M>(c, "fmi3GetFloat64", allowed::GET, |i| {
        check_values(n, n_values)?;
        let vrs = unsafe { slice(vr, n, "valueReferences") }?;
        let out = unsafe { slice_mut(value, n, "values") }?;
        let indicators = event_indicator_vrs::<M>();
        // Written to a copy: the importer's array changes only if every value is read.
        let mut values = vec![0.0; n];
        if !vrs.iter().any(|v| indicators.contains(v)) {
            let status = i.get_real(vrs, &mut values)?;
            out.copy_from_slice(&values);
            return Ok(status);
        }
        let mut z = None;
        for (k, (vr, x)) in vrs.iter().zip(values.iter_mut()).enumerate() {
            if indicators.contains(vr) {
                if z.is_none() {
                    if i.interface == Interface::ModelExchange {
                        i.check_state("fmi3GetFloat64 of an event indicator", allowed::GET_STATES)?;
                    }
                    let mut all = vec![0.0; indicators.len()];
                    i.event_indicators_as_variables(&mut all)?;
                    z = Some(all);
                }
                let at = (*vr - indicators.start) as usize;
                *x = z.as_ref().expect("read above")[at];
            } else {
                i.get_real(&vrs[k..=k], std::slice::from_mut(x))?;
            }
        }
        out.copy_from_slice(&values);
        Ok(fmi2OK)
    })
}

pub unsafe fn get_int32<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    value: *mut fmi3Int32,
    n_values: usize,
) -> fmi3Status {
    call::<M>(c, "fmi3GetInt32", allowed::GET, |i| {
        check_values(n, n_values)?;
        let vrs = unsafe { slice(vr, n, "valueReferences") }?;
        let out = unsafe { slice_mut(value, n, "values") }?;
        let mut values = vec![0; n];
        let status = i.get_integer(vrs, &mut values)?;
        out.copy_from_slice(&values);
        Ok(status)
    })
}

pub unsafe fn get_boolean<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    value: *mut fmi3Boolean,
    n_values: usize,
) -> fmi3Status {
    call::<M>(c, "fmi3GetBoolean", allowed::GET, |i| {
        check_values(n, n_values)?;
        let vrs = unsafe { slice(vr, n, "valueReferences") }?;
        // Written as bytes: the importer's array may hold anything before the call.
        let out = unsafe { slice_mut(value as *mut u8, n, "values") }?;
        let mut ints = vec![fmi2False; n];
        let status = i.get_boolean(vrs, &mut ints)?;
        for (b, x) in out.iter_mut().zip(&ints) {
            *b = u8::from(*x != fmi2False);
        }
        Ok(status)
    })
}

pub unsafe fn set_float64<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    value: *const fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    call::<M>(c, "fmi3SetFloat64", allowed::SET_FLOAT, |i| {
        check_values(n, n_values)?;
        let vrs = unsafe { slice(vr, n, "valueReferences") }?;
        let vals = unsafe { slice(value, n, "values") }?;
        i.set_real(vrs, vals)
    })
}

pub unsafe fn set_int32<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    value: *const fmi3Int32,
    n_values: usize,
) -> fmi3Status {
    call::<M>(c, "fmi3SetInt32", allowed::SET_DISCRETE, |i| {
        check_values(n, n_values)?;
        let vrs = unsafe { slice(vr, n, "valueReferences") }?;
        let vals = unsafe { slice(value, n, "values") }?;
        i.set_integer(vrs, vals)
    })
}

pub unsafe fn set_boolean<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    value: *const fmi3Boolean,
    n_values: usize,
) -> fmi3Status {
    call::<M>(c, "fmi3SetBoolean", allowed::SET_DISCRETE, |i| {
        check_values(n, n_values)?;
        let vrs = unsafe { slice(vr, n, "valueReferences") }?;
        // Read as bytes: a C `bool` other than 0 or 1 is not a valid Rust `bool`.
        let bytes = unsafe { slice(value as *const u8, n, "values") }?;
        let ints: Vec<i32> = bytes.iter().map(|&b| i32::from(b != 0)).collect();
        i.set_boolean(vrs, &ints)
    })
}

/// A getter or setter of a type the FMU has no variable of: fine for no value
/// references, else the first one is unknown.
pub unsafe fn no_variables_of_type<M: Model>(
    c: fmi3Instance,
    function: &str,
    type_name: &str,
    vr: *const fmi3ValueReference,
    n: usize,
    mask: u16,
) -> fmi3Status {
    call::<M>(c, function, mask, |_| {
        let vrs = unsafe { slice(vr, n, "valueReferences") }?;
        match vrs.first() {
            None => Ok(fmi2OK),
            Some(v) => Err(format!("unknown value reference {v} (the FMU has no {type_name} variables)")),
        }
    })
}

// --- FMU state ------------------------------------------------------------------------

fn live_snapshot<'a, M: Model>(c: fmi3Instance, s: fmi3FMUState) -> Result<&'a mut Snapshot<M>, String> {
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

unsafe fn store_snapshot<M: Model>(c: fmi3Instance, out: *mut fmi3FMUState, snap: Snapshot<M>) {
    // SAFETY: `out` is non-null (checked by the callers), the importer's variable.
    let existing = unsafe { *out };
    match live_snapshot::<M>(c, existing) {
        Ok(slot) => *slot = snap,
        Err(_) => {
            let ptr = Box::into_raw(Box::new(snap));
            handles().insert(ptr as usize, Handle::State { owner: c as usize });
            unsafe { *out = ptr as fmi3FMUState };
        }
    }
}

pub unsafe fn get_fmu_state<M: Model>(c: fmi3Instance, state: *mut fmi3FMUState) -> fmi3Status {
    call::<M>(c, "fmi3GetFMUState", allowed::ANY, |i| {
        out_pointer(state, "FMUState")?;
        unsafe { store_snapshot(c, state, Snapshot::take(i)) };
        Ok(fmi2OK)
    })
}

pub unsafe fn set_fmu_state<M: Model>(c: fmi3Instance, state: fmi3FMUState) -> fmi3Status {
    call::<M>(c, "fmi3SetFMUState", allowed::ANY, |i| {
        let snap = live_snapshot::<M>(c, state)?;
        snap.restore_into(i)?;
        Ok(fmi2OK)
    })
}

pub unsafe fn free_fmu_state<M: Model>(c: fmi3Instance, state: *mut fmi3FMUState) -> fmi3Status {
    call::<M>(c, "fmi3FreeFMUState", allowed::ANY, |_| {
        out_pointer(state, "FMUState")?;
        // SAFETY: non-null pointer to the importer's handle variable.
        let s = unsafe { *state };
        if s.is_null() {
            return Ok(fmi2OK);
        }
        live_snapshot::<M>(c, s)?;
        handles().remove(&(s as usize));
        // SAFETY: was live, created by Box::into_raw of a Snapshot.
        let mut snap = unsafe { Box::from_raw(s as *mut Snapshot<M>) };
        snap.magic = 0;
        unsafe { *state = std::ptr::null_mut() };
        Ok(fmi2OK)
    })
}

pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: fmi3Instance,
    state: fmi3FMUState,
    size: *mut usize,
) -> fmi3Status {
    call::<M>(c, "fmi3SerializedFMUStateSize", allowed::ANY, |_| {
        let snap = live_snapshot::<M>(c, state)?;
        out_pointer(size, "size")?;
        unsafe { *size = snap.to_bytes().len() };
        Ok(fmi2OK)
    })
}

pub unsafe fn serialize_fmu_state<M: Model>(
    c: fmi3Instance,
    state: fmi3FMUState,
    bytes: *mut fmi3Byte,
    size: usize,
) -> fmi3Status {
    call::<M>(c, "fmi3SerializeFMUState", allowed::ANY, |_| {
        let snap = live_snapshot::<M>(c, state)?;
        let data = snap.to_bytes();
        if size != data.len() {
            return Err(format!("buffer of {size} bytes, the state needs {}", data.len()));
        }
        let out = unsafe { slice_mut(bytes, size, "serializedState") }?;
        out.copy_from_slice(&data);
        Ok(fmi2OK)
    })
}

pub unsafe fn deserialize_fmu_state<M: Model>(
    c: fmi3Instance,
    bytes: *const fmi3Byte,
    size: usize,
    state: *mut fmi3FMUState,
) -> fmi3Status {
    call::<M>(c, "fmi3DeserializeFMUState", allowed::ANY, |_| {
        out_pointer(state, "FMUState")?;
        let data = unsafe { slice(bytes, size, "serializedState") }?;
        let snap = Snapshot::<M>::from_bytes(data)?;
        unsafe { store_snapshot(c, state, snap) };
        Ok(fmi2OK)
    })
}

// --- Model Exchange ------------------------------------------------------------------------

pub unsafe fn update_discrete_states<M: Model>(
    c: fmi3Instance,
    discrete_states_need_update: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    nominals_changed: *mut fmi3Boolean,
    values_changed: *mut fmi3Boolean,
    next_event_time_defined: *mut fmi3Boolean,
    next_event_time: *mut fmi3Float64,
) -> fmi3Status {
    call::<M>(c, "fmi3UpdateDiscreteStates", allowed::ANY, |i| {
        if i.interface == Interface::CoSimulation {
            check_event_mode_used(i, "fmi3UpdateDiscreteStates")?;
        }
        i.check_state("fmi3UpdateDiscreteStates", allowed::EVENT)?;
        out_pointer(discrete_states_need_update, "discreteStatesNeedUpdate")?;
        out_pointer(terminate_simulation, "terminateSimulation")?;
        out_pointer(nominals_changed, "nominalsOfContinuousStatesChanged")?;
        out_pointer(values_changed, "valuesOfContinuousStatesChanged")?;
        out_pointer(next_event_time_defined, "nextEventTimeDefined")?;
        out_pointer(next_event_time, "nextEventTime")?;
        if i.interface == Interface::CoSimulation {
            // The clock's tick, if one is due: the task on the inputs set in event mode.
            let next = i.update_clocked()?;
            // SAFETY: each checked non-null above, the importer's variables.
            unsafe {
                *discrete_states_need_update = false;
                *terminate_simulation = false;
                *nominals_changed = false;
                *values_changed = false;
                *next_event_time_defined = next.is_finite();
                *next_event_time = if next.is_finite() { next } else { 0.0 };
            }
            return Ok(fmi2OK);
        }
        let mut info = fmi2EventInfo {
            newDiscreteStatesNeeded: fmi2False,
            terminateSimulation: fmi2False,
            nominalsOfContinuousStatesChanged: fmi2False,
            valuesOfContinuousStatesChanged: fmi2False,
            nextEventTimeDefined: fmi2False,
            nextEventTime: 0.0,
        };
        let status = i.new_discrete_states(&mut info)?;
        // SAFETY: each checked non-null above, the importer's variables.
        unsafe {
            *discrete_states_need_update = info.newDiscreteStatesNeeded != fmi2False;
            *terminate_simulation = info.terminateSimulation != fmi2False;
            *nominals_changed = info.nominalsOfContinuousStatesChanged != fmi2False;
            *values_changed = info.valuesOfContinuousStatesChanged != fmi2False;
            *next_event_time_defined = info.nextEventTimeDefined != fmi2False;
            *next_event_time = info.nextEventTime;
        }
        Ok(status)
    })
}

pub unsafe fn enter_continuous_time_mode<M: Model>(c: fmi3Instance) -> fmi3Status {
    call_for::<M>(c, "fmi3EnterContinuousTimeMode", Interface::ModelExchange, allowed::EVENT, |i| {
        i.enter_continuous_time_mode()
    })
}

pub unsafe fn completed_integrator_step<M: Model>(
    c: fmi3Instance,
    enter_event_mode: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
) -> fmi3Status {
    call_for::<M>(c, "fmi3CompletedIntegratorStep", Interface::ModelExchange, allowed::CONTINUOUS, |i| {
        out_pointer(enter_event_mode, "enterEventMode")?;
        out_pointer(terminate_simulation, "terminateSimulation")?;
        let event = i.completed_integrator_step()?;
        // SAFETY: both checked non-null above.
        unsafe {
            *enter_event_mode = event;
            *terminate_simulation = false;
        }
        Ok(fmi2OK)
    })
}

pub unsafe fn set_time<M: Model>(c: fmi3Instance, time: f64) -> fmi3Status {
    call_for::<M>(c, "fmi3SetTime", Interface::ModelExchange, allowed::SET_TIME, |i| i.set_time(time))
}

pub unsafe fn set_continuous_states<M: Model>(c: fmi3Instance, x: *const fmi3Float64, nx: usize) -> fmi3Status {
    call_for::<M>(c, "fmi3SetContinuousStates", Interface::ModelExchange, allowed::CONTINUOUS, |i| {
        let x = unsafe { slice(x, nx, "continuousStates") }?;
        i.set_continuous_states(x)
    })
}

pub unsafe fn get_derivatives<M: Model>(c: fmi3Instance, dx: *mut fmi3Float64, nx: usize) -> fmi3Status {
    call_for::<M>(c, "fmi3GetContinuousStateDerivatives", Interface::ModelExchange, allowed::GET_STATES, |i| {
        let dx = unsafe { slice_mut(dx, nx, "derivatives") }?;
        i.get_derivatives(dx)
    })
}

pub unsafe fn get_event_indicators<M: Model>(c: fmi3Instance, z: *mut fmi3Float64, ni: usize) -> fmi3Status {
    call_for::<M>(c, "fmi3GetEventIndicators", Interface::ModelExchange, allowed::GET_STATES, |i| {
        let z = unsafe { slice_mut(z, ni, "eventIndicators") }?;
        i.get_event_indicators(z)
    })
}

pub unsafe fn get_continuous_states<M: Model>(c: fmi3Instance, x: *mut fmi3Float64, nx: usize) -> fmi3Status {
    call_for::<M>(c, "fmi3GetContinuousStates", Interface::ModelExchange, allowed::GET_STATES, |i| {
        let x = unsafe { slice_mut(x, nx, "continuousStates") }?;
        i.get_continuous_states(x)
    })
}

pub unsafe fn get_nominals_of_continuous_states<M: Model>(
    c: fmi3Instance,
    x: *mut fmi3Float64,
    nx: usize,
) -> fmi3Status {
    call_for::<M>(c, "fmi3GetNominalsOfContinuousStates", Interface::ModelExchange, allowed::GET_NOMINALS, |i| {
        let x = unsafe { slice_mut(x, nx, "nominals") }?;
        i.get_nominals(x)
    })
}

pub unsafe fn get_number_of_event_indicators<M: Model>(c: fmi3Instance, n: *mut usize) -> fmi3Status {
    call_for::<M>(c, "fmi3GetNumberOfEventIndicators", Interface::ModelExchange, allowed::ANY, |_| {
        out_pointer(n, "nEventIndicators")?;
        let count = M::description().model_exchange.map_or(0, |me| me.event_indicators);
        // SAFETY: checked non-null above.
        unsafe { *n = count };
        Ok(fmi2OK)
    })
}

pub unsafe fn get_number_of_continuous_states<M: Model>(c: fmi3Instance, n: *mut usize) -> fmi3Status {
    call_for::<M>(c, "fmi3GetNumberOfContinuousStates", Interface::ModelExchange, allowed::ANY, |_| {
        out_pointer(n, "nContinuousStates")?;
        let count = M::description().model_exchange.map_or(0, |me| me.states.len());
        // SAFETY: checked non-null above.
        unsafe { *n = count };
        Ok(fmi2OK)
    })
}

// --- Co-Simulation ----------------------------------------------------------------------------

pub unsafe fn do_step<M: Model>(
    c: fmi3Instance,
    t: f64,
    h: f64,
    event_handling_needed: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    early_return: *mut fmi3Boolean,
    last_successful_time: *mut fmi3Float64,
) -> fmi3Status {
    call_for::<M>(c, "fmi3DoStep", Interface::CoSimulation, allowed::STEP, |i| {
        out_pointer(event_handling_needed, "eventHandlingNeeded")?;
        out_pointer(terminate_simulation, "terminateSimulation")?;
        out_pointer(early_return, "earlyReturn")?;
        out_pointer(last_successful_time, "lastSuccessfulTime")?;
        // Without event mode the step runs to its end or fails; with it, the
        // step ends at the clock's next tick, early if it would pass it.
        let (status, end) =
            if i.event_mode_used { i.do_step_to_tick(t, h)? } else { (i.do_step(t, h)?, StepEnd::default()) };
        // SAFETY: each checked non-null above.
        unsafe {
            *event_handling_needed = end.event;
            *terminate_simulation = false;
            *early_return = end.early;
            *last_successful_time = i.core.last_successful_time;
        }
        Ok(status)
    })
}
