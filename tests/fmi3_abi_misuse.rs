//! The FMI 3.0 functions misused, as a careless importer would: null pointers,
//! calls in the wrong state or of the other interface, unknown or mistyped
//! value references. Each such call returns fmi3Error (or NULL from an
//! instantiate function), logs why, and leaves the instance in its last good
//! state: a run with the bad calls mixed in ends exactly where a clean run
//! ends. The functions are called straight from `exports_fmi3`, as a C
//! importer calls them through the shared library.

#![allow(non_snake_case)]

use std::ffi::{CStr, CString, c_void};
use std::ptr::{null, null_mut};
use std::sync::Mutex;

use clunk_fmi3::model_description::event_indicator_vrs;
use clunk_fmi3::types::*;
use driveline_clunk::fmu::exports_fmi3::*;
use driveline_clunk::fmu::variables::{VARIABLES, VarType};
use driveline_clunk::fmu::{DrivelineFmu, GUID};

/// What the importer's logger received: (status, category, message).
type Log = Mutex<Vec<(fmi3Status, String, String)>>;

unsafe extern "C" fn record(environment: *mut c_void, status: fmi3Status, category: fmi3String, message: fmi3String) {
    // SAFETY: the environment is the `Log` each test passes at instantiation;
    // category and message are NUL-terminated strings by the FMI 3.0 contract.
    let log = unsafe { &*(environment as *const Log) };
    let text = |p: fmi3String| unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned();
    log.lock().unwrap().push((status, text(category), text(message)));
}

fn errors(log: &Log) -> Vec<String> {
    log.lock().unwrap().iter().filter(|(s, ..)| *s == fmi3Error).map(|(_, _, m)| m.clone()).collect()
}

fn token() -> CString {
    CString::new(GUID).unwrap()
}

fn vr(var_type: VarType, name: &str) -> fmi3ValueReference {
    VARIABLES.iter().find(|v| v.name == name && v.var_type() == var_type).unwrap_or_else(|| panic!("no {name}")).vr
}

fn co_simulation(log: &Log) -> fmi3Instance {
    let c = unsafe {
        fmi3InstantiateCoSimulation(
            c"cs".as_ptr(),
            token().as_ptr(),
            null(),
            false,
            false,
            false,
            false,
            null(),
            0,
            log as *const Log as *mut c_void,
            Some(record),
            None,
        )
    };
    assert!(!c.is_null());
    c
}

fn model_exchange(log: &Log) -> fmi3Instance {
    let c = unsafe {
        fmi3InstantiateModelExchange(
            c"me".as_ptr(),
            token().as_ptr(),
            null(),
            false,
            false,
            log as *const Log as *mut c_void,
            Some(record),
        )
    };
    assert!(!c.is_null());
    c
}

fn initialise(c: fmi3Instance) {
    unsafe {
        assert_eq!(fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0), fmi3OK);
        assert_eq!(fmi3ExitInitializationMode(c), fmi3OK);
    }
}

struct StepOutcome {
    status: fmi3Status,
    last_successful_time: f64,
}

fn step(c: fmi3Instance, t: f64, h: f64) -> StepOutcome {
    let (mut event, mut terminate, mut early, mut last) = (true, true, true, f64::NAN);
    let status = unsafe { fmi3DoStep(c, t, h, false, &mut event, &mut terminate, &mut early, &mut last) };
    if status == fmi3OK {
        assert!(!event && !terminate && !early, "no event mode, no early return");
    }
    StepOutcome { status, last_successful_time: last }
}

fn get(c: fmi3Instance, vrs: &[fmi3ValueReference]) -> Vec<f64> {
    let mut out = vec![f64::NAN; vrs.len()];
    assert_eq!(unsafe { fmi3GetFloat64(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), out.len()) }, fmi3OK);
    out
}

/// Everything a run leaves behind that the misuse could have disturbed.
fn observed(c: fmi3Instance) -> (Vec<f64>, Vec<i32>) {
    let reals: Vec<_> = ["time", "speed.engine", "speed.wheels", "torque.finalDrive", "engineTorque"]
        .iter()
        .map(|n| vr(VarType::Real, n))
        .collect();
    let integers = [vr(VarType::Integer, "lash.finalDrive.impacts"), vr(VarType::Integer, "solver.events")];
    let mut ints = vec![0; integers.len()];
    assert_eq!(unsafe { fmi3GetInt32(c, integers.as_ptr(), integers.len(), ints.as_mut_ptr(), ints.len()) }, fmi3OK);
    (get(c, &reals), ints)
}

/// A tip-in over 0.2 s in 1 ms steps; `misuse` runs before every step.
fn tip_in_run(log: &Log, mut misuse: impl FnMut(fmi3Instance, f64)) -> (Vec<f64>, Vec<i32>) {
    let c = co_simulation(log);
    initialise(c);
    let torque = vr(VarType::Real, "engineTorque");
    let h = 1e-3;
    for k in 0..200 {
        let t = k as f64 * h;
        let value = if t < 0.1 { -20.0 } else { 80.0 };
        assert_eq!(unsafe { fmi3SetFloat64(c, &torque, 1, &value, 1) }, fmi3OK);
        misuse(c, t);
        let outcome = step(c, t, h);
        assert_eq!(outcome.status, fmi3OK, "step at {t} s");
        assert_eq!(outcome.last_successful_time, t + h);
    }
    let result = observed(c);
    unsafe { fmi3FreeInstance(c) };
    result
}

#[test]
fn bad_calls_change_nothing_and_the_run_ends_where_a_clean_one_does() {
    let clean_log = Log::default();
    let clean = tip_in_run(&clean_log, |_, _| {});
    assert!(errors(&clean_log).is_empty());

    let log = Log::default();
    let speed = vr(VarType::Real, "speed.engine");
    let torque = vr(VarType::Real, "engineTorque");
    let impacts = vr(VarType::Integer, "lash.finalDrive.impacts");
    let contact_model = vr(VarType::Integer, "contact.model");
    let mut bad_calls = 0;
    let misused = tip_in_run(&log, |c, t| unsafe {
        let mut x = [7.0; 2];
        let mut n = [7; 1];
        let mut b = [true; 1];
        let (mut flag, mut last) = (false, 0.0);
        let outcomes = [
            // Unknown, mistyped and mismatched value references; the output array is kept.
            fmi3GetFloat64(c, [speed, 99_999].as_ptr(), 2, x.as_mut_ptr(), 2),
            fmi3GetFloat64(c, [impacts].as_ptr(), 1, x.as_mut_ptr(), 1),
            fmi3GetFloat64(c, [speed].as_ptr(), 1, x.as_mut_ptr(), 2),
            fmi3GetInt32(c, [speed].as_ptr(), 1, n.as_mut_ptr(), 1),
            fmi3GetBoolean(c, [speed].as_ptr(), 1, b.as_mut_ptr(), 1),
            fmi3GetFloat32(c, [speed].as_ptr(), 1, null_mut(), 1),
            // Null arrays.
            fmi3GetFloat64(c, null(), 1, x.as_mut_ptr(), 1),
            fmi3GetFloat64(c, [speed].as_ptr(), 1, null_mut(), 1),
            fmi3SetFloat64(c, [torque].as_ptr(), 1, null(), 1),
            // A good value next to a bad one: neither is taken.
            fmi3SetFloat64(c, [torque, speed].as_ptr(), 2, [1234.0, 1.0].as_ptr(), 2),
            fmi3SetFloat64(c, [torque].as_ptr(), 1, [f64::NAN].as_ptr(), 1),
            // A fixed parameter after initialisation.
            fmi3SetInt32(c, [contact_model].as_ptr(), 1, [1].as_ptr(), 1),
            // The wrong state or interface.
            fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0),
            fmi3ExitInitializationMode(c),
            fmi3EnterContinuousTimeMode(c),
            fmi3SetTime(c, t),
            fmi3UpdateDiscreteStates(c, &mut flag, &mut flag, &mut flag, &mut flag, &mut flag, &mut last),
            fmi3GetEventIndicators(c, x.as_mut_ptr(), 1),
            fmi3EnterStepMode(c),
            // A step from the wrong time, or with an out-argument missing.
            step(c, t + 0.5, 1e-3).status,
            step(c, t, -1e-3).status,
            fmi3DoStep(c, t, 1e-3, false, null_mut(), &mut flag, &mut flag, &mut last),
            fmi3DoStep(c, t, 1e-3, false, &mut flag, &mut flag, &mut flag, null_mut()),
            // FMU states that are not this instance's.
            fmi3SetFMUState(c, null_mut()),
            fmi3SetFMUState(c, c),
            fmi3GetFMUState(c, null_mut()),
            fmi3SerializedFMUStateSize(c, null_mut(), &mut 0),
            fmi3DeserializeFMUState(c, [1u8, 2, 3].as_ptr(), 3, &mut null_mut()),
            fmi3SetDebugLogging(c, true, 1, [c"noSuchCategory".as_ptr()].as_ptr()),
        ];
        for (k, status) in outcomes.iter().enumerate() {
            assert_eq!(*status, fmi3Error, "bad call {k} at t = {t}");
        }
        assert_eq!(x, [7.0; 2], "a refused getter wrote into the importer's array");
        // Reading the event indicators is allowed in Co-Simulation too, and
        // leaves the run as it was (the comparison with the clean run below).
        let indicators: Vec<_> = event_indicator_vrs::<DrivelineFmu>().collect();
        assert!(get(c, &indicators).iter().all(|z| z.is_finite()));
        assert_eq!(n, [7], "a refused getter wrote into the importer's array");
        bad_calls += outcomes.len();
    });
    assert_eq!(misused, clean, "the bad calls changed the run");
    assert!(errors(&log).len() >= bad_calls, "every refused call is logged");
    assert!(errors(&log).iter().all(|m| m.starts_with("fmi3")), "each message names its function");
}

#[test]
fn null_stale_and_foreign_handles_are_refused() {
    let log = Log::default();
    unsafe {
        assert_eq!(fmi3ExitInitializationMode(null_mut()), fmi3Error);
        assert_eq!(fmi3Terminate(0x1000 as fmi3Instance), fmi3Error);
        let c = co_simulation(&log);
        fmi3FreeInstance(c);
        assert_eq!(fmi3Reset(c), fmi3Error, "a freed instance");
        fmi3FreeInstance(c); // twice: ignored
        fmi3FreeInstance(null_mut());
        // An FMI 2.0 instance of the same library is not an FMI 3.0 one.
        let functions = clunk_fmi2::types::fmi2CallbackFunctions {
            logger: None,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: null_mut(),
        };
        let two = driveline_clunk::fmu::exports::fmi2Instantiate(
            c"two".as_ptr(),
            clunk_fmi2::types::fmi2CoSimulation,
            token().as_ptr(),
            null(),
            &functions,
            0,
            0,
        );
        assert!(!two.is_null());
        assert_eq!(fmi3EnterInitializationMode(two, false, 0.0, 0.0, false, 0.0), fmi3Error);
        driveline_clunk::fmu::exports::fmi2FreeInstance(two);
    }
}

#[test]
fn instantiation_refuses_bad_arguments_with_a_reason() {
    let log = Log::default();
    let env = &log as *const Log as *mut c_void;
    let wrong = c"{00000000-0000-0000-0000-000000000000}";
    unsafe {
        let cs = |name: fmi3String, token: fmi3String, event_mode: bool| {
            fmi3InstantiateCoSimulation(
                name,
                token,
                null(),
                false,
                false,
                event_mode,
                false,
                null(),
                0,
                env,
                Some(record),
                None,
            )
        };
        assert!(cs(null(), token().as_ptr(), false).is_null(), "no name");
        assert!(cs(c"".as_ptr(), token().as_ptr(), false).is_null(), "empty name");
        assert!(cs(c"x".as_ptr(), null(), false).is_null(), "no token");
        assert!(cs(c"x".as_ptr(), wrong.as_ptr(), false).is_null(), "another FMU's token");
        assert!(cs(c"x".as_ptr(), token().as_ptr(), true).is_null(), "event mode asked of an FMU without it");
        assert!(
            fmi3InstantiateModelExchange(c"x".as_ptr(), wrong.as_ptr(), null(), false, false, env, Some(record))
                .is_null()
        );
        assert!(
            fmi3InstantiateScheduledExecution(
                c"x".as_ptr(),
                token().as_ptr(),
                null(),
                false,
                false,
                env,
                Some(record),
                None,
                None,
                None
            )
            .is_null()
        );
        // Without a logger the refusal is silent, but still a refusal.
        assert!(
            fmi3InstantiateCoSimulation(
                c"x".as_ptr(),
                null(),
                null(),
                false,
                false,
                false,
                false,
                null(),
                0,
                env,
                None,
                None
            )
            .is_null()
        );
    }
    // Each refusal with a logger says why; without one it is silent.
    assert_eq!(errors(&log).len(), 7, "{:?}", errors(&log));
}

#[test]
fn a_restored_fmu_state_replays_the_run_bit_for_bit() {
    let log = Log::default();
    let c = co_simulation(&log);
    initialise(c);
    let torque = vr(VarType::Real, "engineTorque");
    unsafe {
        let mut state = null_mut();
        for k in 0..100 {
            assert_eq!(step(c, k as f64 * 1e-3, 1e-3).status, fmi3OK);
        }
        assert_eq!(fmi3GetFMUState(c, &mut state), fmi3OK);
        let mut size = 0;
        assert_eq!(fmi3SerializedFMUStateSize(c, state, &mut size), fmi3OK);
        let mut bytes = vec![0u8; size];
        assert_eq!(fmi3SerializeFMUState(c, state, bytes.as_mut_ptr(), size - 1), fmi3Error, "short buffer");
        assert_eq!(fmi3SerializeFMUState(c, state, bytes.as_mut_ptr(), size), fmi3OK);
        let run_on = |c| {
            assert_eq!(fmi3SetFloat64(c, &torque, 1, &80.0, 1), fmi3OK);
            for k in 100..150 {
                assert_eq!(step(c, k as f64 * 1e-3, 1e-3).status, fmi3OK);
            }
            observed(c)
        };
        let first = run_on(c);
        assert_eq!(fmi3SetFMUState(c, state), fmi3OK);
        assert_eq!(run_on(c), first, "restored in memory");
        let mut copy = null_mut();
        assert_eq!(fmi3DeserializeFMUState(c, bytes.as_ptr(), size, &mut copy), fmi3OK);
        assert_eq!(fmi3SetFMUState(c, copy), fmi3OK);
        assert_eq!(run_on(c), first, "restored from bytes");
        bytes[size / 2] ^= 1;
        let mut corrupt = null_mut();
        assert_eq!(fmi3DeserializeFMUState(c, bytes.as_ptr(), size, &mut corrupt), fmi3Error, "a flipped bit");
        assert!(corrupt.is_null());
        assert_eq!(fmi3FreeFMUState(c, &mut state), fmi3OK);
        assert_eq!(fmi3SetFMUState(c, state), fmi3Error, "freed");
        assert_eq!(fmi3FreeFMUState(c, &mut copy), fmi3OK);
        fmi3FreeInstance(c);
    }
    assert_eq!(errors(&log).len(), 3);
}

#[test]
fn model_exchange_calls_check_counts_and_read_the_indicators_as_variables() {
    let log = Log::default();
    let c = model_exchange(&log);
    let me = <DrivelineFmu as clunk_fmi2::Model>::description().model_exchange.unwrap();
    unsafe {
        let (mut nx, mut nz) = (0, 0);
        assert_eq!(fmi3GetNumberOfContinuousStates(c, &mut nx), fmi3OK);
        assert_eq!(fmi3GetNumberOfEventIndicators(c, &mut nz), fmi3OK);
        assert_eq!((nx, nz), (me.states.len(), me.event_indicators));
        assert_eq!(fmi3DoStep(c, 0.0, 1e-3, false, &mut false, &mut false, &mut false, &mut 0.0), fmi3Error);
        initialise(c);
        let mut z = vec![0.0; nz];
        assert_eq!(fmi3GetEventIndicators(c, z.as_mut_ptr(), nz - 1), fmi3Error, "one short");
        assert_eq!(fmi3GetEventIndicators(c, z.as_mut_ptr(), nz), fmi3OK);
        let vrs: Vec<_> = event_indicator_vrs::<DrivelineFmu>().collect();
        assert_eq!(get(c, &vrs), z, "the indicators as variables are fmi3GetEventIndicators'");
        let mut x = vec![0.0; nx];
        assert_eq!(fmi3GetContinuousStates(c, x.as_mut_ptr(), nx), fmi3OK);
        assert_eq!(fmi3SetContinuousStates(c, x.as_ptr(), nx), fmi3Error, "not in event mode");
        let (mut a, mut b, mut d, mut e, mut f, mut next) = (true, true, true, true, true, 0.0);
        assert_eq!(fmi3UpdateDiscreteStates(c, &mut a, &mut b, &mut d, &mut e, null_mut(), &mut next), fmi3Error);
        assert_eq!(fmi3UpdateDiscreteStates(c, &mut a, &mut b, &mut d, &mut e, &mut f, &mut next), fmi3OK);
        assert!(!a && !b, "settled, and no end asked for");
        assert_eq!(fmi3EnterContinuousTimeMode(c), fmi3OK);
        let mut bad = x.clone();
        bad[0] = f64::INFINITY;
        assert_eq!(fmi3SetContinuousStates(c, bad.as_ptr(), nx), fmi3Error, "not finite");
        let mut after = vec![0.0; nx];
        assert_eq!(fmi3GetContinuousStates(c, after.as_mut_ptr(), nx), fmi3OK);
        assert_eq!(after, x, "the refused states were not taken");
        fmi3FreeInstance(c);
    }
    assert_eq!(errors(&log).len(), 5);
}
