//! FMU states and instances that live side by side, through the C ABI:
//! - fmi2GetFMUstate / fmi2SetFMUstate rewinds exactly: the continuation after a
//!   restore is the first continuation, bit for bit, in every output;
//! - the serialized form round-trips, also into a freshly instantiated FMU, and
//!   bytes that are truncated, corrupted or from another format are refused;
//! - instances are independent: parallel threads give the sequential results,
//!   different parameters do not leak across, freeing one leaves the others be.

#![allow(non_snake_case, non_upper_case_globals)]

mod common;

use std::ptr::null_mut;

use common::{Fmu, int_vr, real_vr};
use driveline_clunk::fmu::exports::*;
use driveline_clunk::fmu::types::*;
use driveline_clunk::fmu::variables::{Causality, VARIABLES, VarType};

// --- one instance --------------------------------------------------------------------

fn outputs_of(var_type: VarType) -> Vec<fmi2ValueReference> {
    VARIABLES.iter().filter(|v| v.causality == Causality::Output && v.var_type() == var_type).map(|v| v.vr).collect()
}

/// Every output, as raw bits: Reals by their f64 bits, Integers and Booleans as they are.
#[derive(Clone, Debug, PartialEq, Eq)]
struct Outputs {
    time: u64,
    reals: Vec<u64>,
    integers: Vec<i32>,
    booleans: Vec<i32>,
}

/// Parameters a run may change before initialisation.
#[derive(Clone, Copy, Debug)]
struct Setup {
    contact_model: i32,
    solver_method: i32,
    initial_engine_speed: f64,
    tip_in_torque: f64,
}

impl Setup {
    const EXACT: Setup = Setup {
        contact_model: 0,
        solver_method: 0,
        initial_engine_speed: 2500.0 * std::f64::consts::PI / 30.0,
        tip_in_torque: 80.0,
    };
    const SMOOTHED: Setup = Setup { contact_model: 1, ..Setup::EXACT };
    /// Exact stepping, whose cached matrices are no part of the state.
    const EXACT_STEPPING: Setup = Setup { solver_method: 2, ..Setup::EXACT };
}

/// Communication step of the master.
const STEP: f64 = 1e-3;
/// Engine torque on the overrun before the tip-in [N.m].
const OVERRUN_TORQUE: f64 = -20.0;
/// The tip-in starts at 5 ms and ramps up over 10 ms: the lashes cross to their
/// drive flanks and impact during the first few tens of steps.
const TIP_IN_START: f64 = 5e-3;
const TIP_IN_RAMP: f64 = 10e-3;

impl Fmu {
    /// Instantiated with `setup`'s parameters and initialised at t = 0.
    fn initialised(name: &str, setup: Setup) -> Fmu {
        let fmu = Fmu::new(name);
        let model = int_vr("contact.model");
        fmu.ok(unsafe { fmi2SetInteger(fmu.c, &model, 1, &setup.contact_model) }, "contact.model");
        let method = int_vr("solver.method");
        fmu.ok(unsafe { fmi2SetInteger(fmu.c, &method, 1, &setup.solver_method) }, "solver.method");
        fmu.ok(
            unsafe { fmi2SetReal(fmu.c, &real_vr("init.engineSpeed"), 1, &setup.initial_engine_speed) },
            "init.engineSpeed",
        );
        fmu.ok(unsafe { fmi2SetReal(fmu.c, &real_vr("engineTorque"), 1, &OVERRUN_TORQUE) }, "engineTorque");
        fmu.ok(unsafe { fmi2SetupExperiment(fmu.c, fmi2False, 0.0, 0.0, fmi2False, 0.0) }, "fmi2SetupExperiment");
        fmu.ok(unsafe { fmi2EnterInitializationMode(fmu.c) }, "fmi2EnterInitializationMode");
        fmu.ok(unsafe { fmi2ExitInitializationMode(fmu.c) }, "fmi2ExitInitializationMode");
        fmu
    }

    fn time(&self) -> f64 {
        let mut t = f64::NAN;
        self.ok(unsafe { fmi2GetReal(self.c, &real_vr("time"), 1, &mut t) }, "fmi2GetReal(time)");
        t
    }

    fn outputs(&self) -> Outputs {
        let reals = outputs_of(VarType::Real);
        let integers = outputs_of(VarType::Integer);
        let booleans = outputs_of(VarType::Boolean);
        let mut r = vec![f64::NAN; reals.len()];
        let mut i = vec![i32::MIN; integers.len()];
        let mut b = vec![i32::MIN; booleans.len()];
        unsafe {
            self.ok(fmi2GetReal(self.c, reals.as_ptr(), reals.len(), r.as_mut_ptr()), "fmi2GetReal(outputs)");
            self.ok(
                fmi2GetInteger(self.c, integers.as_ptr(), integers.len(), i.as_mut_ptr()),
                "fmi2GetInteger(outputs)",
            );
            self.ok(
                fmi2GetBoolean(self.c, booleans.as_ptr(), booleans.len(), b.as_mut_ptr()),
                "fmi2GetBoolean(outputs)",
            );
        }
        assert!(r.iter().all(|x| x.is_finite()), "non-finite output: {r:?}");
        Outputs {
            time: self.time().to_bits(),
            reals: r.iter().map(|x| x.to_bits()).collect(),
            integers: i,
            booleans: b,
        }
    }

    /// `n` steps of the tip-in as a master drives it: at each communication
    /// point the engine torque and its slope over the coming step. Returns
    /// every output after every step.
    fn drive(&self, n: usize, setup: Setup) -> Vec<Outputs> {
        let torque = real_vr("engineTorque");
        let slope = (setup.tip_in_torque - OVERRUN_TORQUE) / TIP_IN_RAMP;
        (0..n)
            .map(|_| {
                let t = self.time();
                let (value, rate) = if t < TIP_IN_START - 1e-12 {
                    (OVERRUN_TORQUE, 0.0)
                } else if t < TIP_IN_START + TIP_IN_RAMP - 1e-12 {
                    (OVERRUN_TORQUE + slope * (t - TIP_IN_START), slope)
                } else {
                    (setup.tip_in_torque, 0.0)
                };
                unsafe {
                    self.ok(fmi2SetReal(self.c, &torque, 1, &value), "fmi2SetReal(engineTorque)");
                    self.ok(fmi2SetRealInputDerivatives(self.c, &torque, 1, &1, &rate), "fmi2SetRealInputDerivatives");
                    self.ok(fmi2DoStep(self.c, t, STEP, fmi2True), "fmi2DoStep");
                }
                self.outputs()
            })
            .collect()
    }

    fn get_state(&self) -> fmi2FMUstate {
        let mut s: fmi2FMUstate = null_mut();
        self.ok(unsafe { fmi2GetFMUstate(self.c, &mut s) }, "fmi2GetFMUstate");
        s
    }

    fn set_state(&self, s: fmi2FMUstate) {
        self.ok(unsafe { fmi2SetFMUstate(self.c, s) }, "fmi2SetFMUstate");
    }

    fn free_state(&self, mut s: fmi2FMUstate) {
        self.ok(unsafe { fmi2FreeFMUstate(self.c, &mut s) }, "fmi2FreeFMUstate");
    }

    fn serialize(&self, s: fmi2FMUstate) -> Vec<u8> {
        let mut size = 0usize;
        self.ok(unsafe { fmi2SerializedFMUstateSize(self.c, s, &mut size) }, "fmi2SerializedFMUstateSize");
        let mut bytes = vec![0u8; size];
        self.ok(
            unsafe { fmi2SerializeFMUstate(self.c, s, bytes.as_mut_ptr() as *mut fmi2Byte, size) },
            "fmi2SerializeFMUstate",
        );
        bytes
    }

    fn try_deserialize(&self, bytes: &[u8]) -> Result<fmi2FMUstate, String> {
        let mut s: fmi2FMUstate = null_mut();
        self.log.lock().unwrap().clear();
        let status = unsafe { fmi2DeSerializeFMUstate(self.c, bytes.as_ptr() as *const fmi2Byte, bytes.len(), &mut s) };
        match status {
            fmi2OK if !s.is_null() => Ok(s),
            fmi2Error if s.is_null() => {
                let log = self.log.lock().unwrap();
                Err(log
                    .iter()
                    .filter(|l| l.status == fmi2Error)
                    .map(|l| l.message.clone())
                    .collect::<Vec<_>>()
                    .join(" | "))
            }
            other => panic!("fmi2DeSerializeFMUstate returned {other} with state {s:?}"),
        }
    }

    fn deserialize(&self, bytes: &[u8]) -> fmi2FMUstate {
        self.try_deserialize(bytes).unwrap_or_else(|e| panic!("fmi2DeSerializeFMUstate refused good bytes: {e}"))
    }
}

/// Steps before a snapshot: 20 ms puts it in the middle of the tip-in transient.
const HISTORY: usize = 20;
/// Steps after it: 40 ms covers the lash crossings and the first impacts.
const CONTINUATION: usize = 40;

/// The continuation carries the transient: the test would prove little if the
/// driveline sat still.
fn assert_eventful(run: &[Outputs]) {
    let impacts = int_vr("lash.finalDrive.impacts");
    let index = outputs_of(VarType::Integer).iter().position(|v| *v == impacts).expect("an output");
    let (first, last) = (run.first().expect("steps"), run.last().expect("steps"));
    assert!(first.reals != last.reals, "the outputs changed along the continuation");
    assert!(last.integers[index] > first.integers[index], "the continuation saw final-drive impacts");
}

// --- get / set ---------------------------------------------------------------------------

fn restore_reproduces_the_continuation(setup: Setup) {
    let fmu = Fmu::initialised("rewind", setup);
    fmu.drive(HISTORY, setup);
    let saved = fmu.get_state();
    let at_snapshot = fmu.outputs();
    let first = fmu.drive(CONTINUATION, setup);
    assert_eventful(&first);
    fmu.set_state(saved);
    assert_eq!(fmu.outputs(), at_snapshot, "the restored state reads as the saved one");
    let second = fmu.drive(CONTINUATION, setup);
    assert_eq!(first, second, "the continuation after fmi2SetFMUstate differs");
    // Restoring again, after running past it once more, still works.
    fmu.set_state(saved);
    assert_eq!(fmu.drive(CONTINUATION, setup), first);
    fmu.free_state(saved);
}

#[test]
fn restoring_a_state_reproduces_the_continuation_bit_for_bit_exact_contacts() {
    restore_reproduces_the_continuation(Setup::EXACT);
}

#[test]
fn restoring_a_state_reproduces_the_continuation_bit_for_bit_smoothed_contacts() {
    restore_reproduces_the_continuation(Setup::SMOOTHED);
}

#[test]
fn restoring_a_state_reproduces_the_continuation_bit_for_bit_exact_stepping() {
    restore_reproduces_the_continuation(Setup::EXACT_STEPPING);
}

#[test]
fn a_state_restored_after_a_tunable_parameter_changed_brings_the_old_value_back() {
    // The other restores keep the parameters and with them the model built
    // from them; this one must rebuild it from the state's parameters.
    let setup = Setup::EXACT;
    let fmu = Fmu::initialised("retuned", setup);
    let oil = real_vr("transaxle.oilTemperature");
    let read_oil = || {
        let mut v = f64::NAN;
        fmu.ok(unsafe { fmi2GetReal(fmu.c, &oil, 1, &mut v) }, "fmi2GetReal oilTemperature");
        v
    };
    fmu.drive(HISTORY, setup);
    let saved = fmu.get_state();
    let saved_oil = read_oil();
    let first = fmu.drive(CONTINUATION, setup);

    fmu.set_state(saved);
    let cold = 250.0;
    assert!((cold - saved_oil).abs() > 30.0, "a clearly different temperature");
    fmu.ok(unsafe { fmi2SetReal(fmu.c, &oil, 1, &cold) }, "fmi2SetReal oilTemperature");
    assert_ne!(fmu.drive(CONTINUATION, setup), first, "the colder oil changes the run");

    fmu.set_state(saved);
    assert_eq!(read_oil(), saved_oil);
    assert_eq!(fmu.drive(CONTINUATION, setup), first, "the continuation after restoring the warm state differs");
    fmu.free_state(saved);
}

#[test]
fn a_reused_state_handle_holds_the_newer_state() {
    let setup = Setup::EXACT;
    let fmu = Fmu::initialised("reuse", setup);
    let mut state = fmu.get_state();
    fmu.drive(HISTORY, setup);
    let reused = state;
    fmu.ok(unsafe { fmi2GetFMUstate(fmu.c, &mut state) }, "fmi2GetFMUstate into the same handle");
    assert_eq!(state, reused, "the importer's handle was updated in place");
    let first = fmu.drive(CONTINUATION, setup);
    fmu.set_state(state);
    assert_eq!(fmu.drive(CONTINUATION, setup), first);
    fmu.free_state(state);
}

#[test]
fn a_state_from_before_initialisation_restores_the_whole_run() {
    let setup = Setup::EXACT;
    let fmu = Fmu::new("before initialisation");
    let contact_model = int_vr("contact.model");
    fmu.ok(unsafe { fmi2SetInteger(fmu.c, &contact_model, 1, &setup.contact_model) }, "contact.model");
    let instantiated = fmu.get_state();
    fmu.ok(unsafe { fmi2SetupExperiment(fmu.c, fmi2False, 0.0, 0.0, fmi2False, 0.0) }, "setup");
    fmu.ok(unsafe { fmi2EnterInitializationMode(fmu.c) }, "enter");
    fmu.ok(unsafe { fmi2ExitInitializationMode(fmu.c) }, "exit");
    let first = fmu.drive(HISTORY, setup);
    fmu.ok(unsafe { fmi2Terminate(fmu.c) }, "terminate");
    fmu.set_state(instantiated);
    // Back in the instantiated state: the run must be initialised again.
    assert_eq!(unsafe { fmi2DoStep(fmu.c, 0.0, STEP, fmi2True) }, fmi2Error);
    fmu.ok(unsafe { fmi2SetupExperiment(fmu.c, fmi2False, 0.0, 0.0, fmi2False, 0.0) }, "setup");
    fmu.ok(unsafe { fmi2EnterInitializationMode(fmu.c) }, "enter");
    fmu.ok(unsafe { fmi2ExitInitializationMode(fmu.c) }, "exit");
    assert_eq!(fmu.drive(HISTORY, setup), first);
    fmu.free_state(instantiated);
}

// --- serialized states ----------------------------------------------------------------------

#[test]
fn a_serialized_state_round_trips_and_continues_identically() {
    let setup = Setup::EXACT;
    let fmu = Fmu::initialised("serialize", setup);
    fmu.drive(HISTORY, setup);
    let saved = fmu.get_state();
    let bytes = fmu.serialize(saved);
    let first = fmu.drive(CONTINUATION, setup);
    assert_eventful(&first);

    let restored = fmu.deserialize(&bytes);
    assert_eq!(fmu.serialize(restored), bytes, "serialize(deserialize(bytes)) gives the same bytes");
    fmu.set_state(restored);
    assert_eq!(fmu.drive(CONTINUATION, setup), first, "the continuation from the deserialized state differs");
    fmu.free_state(restored);
    fmu.free_state(saved);
}

#[test]
fn a_state_deserialized_into_a_fresh_instance_continues_identically() {
    for setup in [Setup::SMOOTHED, Setup::EXACT_STEPPING] {
        state_deserialized_into_a_fresh_instance_continues_identically(setup);
    }
}

/// For exact stepping the fresh instance makes its matrices anew, where the
/// continuation meets each mode, and they are the same as the original's.
fn state_deserialized_into_a_fresh_instance_continues_identically(setup: Setup) {
    let (bytes, first) = {
        let original = Fmu::initialised("original", setup);
        original.drive(HISTORY, setup);
        let saved = original.get_state();
        let bytes = original.serialize(saved);
        (bytes, original.drive(CONTINUATION, setup))
        // The original instance is freed here, before the fresh one exists.
    };
    // A fresh instance, never initialised, with other parameters: the state brings its own.
    let fresh = Fmu::new("fresh");
    fresh.ok(unsafe { fmi2SetReal(fresh.c, &real_vr("inertia.engine"), 1, &0.5) }, "inertia.engine");
    let state = fresh.deserialize(&bytes);
    fresh.set_state(state);
    assert_eq!(fresh.drive(CONTINUATION, setup), first, "the fresh instance's continuation differs");
    assert_eq!(fresh.serialize(state), bytes);
    fresh.free_state(state);
}

/// Offsets of the documented byte format: marker, version u32, layout hash u64,
/// payload length u64, payload, FNV-1a checksum u64 of everything before it.
/// The FMI layer's and the model's format versions.
const VERSIONS_AT: [std::ops::Range<usize>; 2] = [8..12, 12..16];
const LAYOUT_AT: std::ops::Range<usize> = 16..24;
const LENGTH_AT: std::ops::Range<usize> = 24..32;
/// The payload starts with the interface (one byte), then the instance state.
const INSTANCE_STATE_AT: std::ops::Range<usize> = 33..41;

/// Written out here rather than taken from the FMI layer: bytes resealed with
/// it and accepted show that the layer's checksum is the documented FNV-1a.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ u64::from(*b)).wrapping_mul(0x0000_0100_0000_01b3))
}

/// Recomputes the checksum after an edit, so the edit itself is what gets judged.
fn reseal(mut bytes: Vec<u8>) -> Vec<u8> {
    let body = bytes.len() - 8;
    let sum = fnv1a(&bytes[..body]);
    bytes[body..].copy_from_slice(&sum.to_le_bytes());
    bytes
}

fn serialized_mid_run(setup: Setup) -> (Fmu, Vec<u8>) {
    let fmu = Fmu::initialised("bytes", setup);
    fmu.drive(HISTORY, setup);
    let s = fmu.get_state();
    let bytes = fmu.serialize(s);
    fmu.free_state(s);
    (fmu, bytes)
}

#[test]
fn every_truncation_of_a_serialized_state_is_refused() {
    let (fmu, bytes) = serialized_mid_run(Setup::EXACT);
    for len in 0..bytes.len() {
        let e = fmu.try_deserialize(&bytes[..len]).expect_err(&format!("{len} of {} bytes accepted", bytes.len()));
        assert!(e.contains("too short") || e.contains("checksum"), "{len} bytes: {e}");
    }
    // ...and so is one byte too many.
    let mut longer = bytes.clone();
    longer.push(0);
    fmu.try_deserialize(&longer).expect_err("a byte appended");
}

#[test]
fn every_single_corrupted_byte_of_a_serialized_state_is_refused() {
    let (fmu, bytes) = serialized_mid_run(Setup::EXACT);
    // One flipped bit in each bit position, and a byte replaced by its complement.
    for mask in [0x01u8, 0x02, 0x04, 0x08, 0x10, 0x20, 0x40, 0x80, 0xff] {
        for at in 0..bytes.len() {
            let mut corrupted = bytes.clone();
            corrupted[at] ^= mask;
            let e = fmu.try_deserialize(&corrupted).expect_err(&format!("byte {at} ^ {mask:#04x} accepted"));
            assert!(e.contains("checksum") || e.contains("marker"), "byte {at}: {e}");
        }
    }
    // The untouched bytes are still fine.
    let s = fmu.deserialize(&bytes);
    fmu.free_state(s);
}

#[test]
fn a_serialized_state_of_another_format_version_or_layout_is_refused() {
    let (fmu, bytes) = serialized_mid_run(Setup::EXACT);
    for at in VERSIONS_AT {
        let version = u32::from_le_bytes(bytes[at.clone()].try_into().expect("4 bytes"));
        for other in [0, version + 1, u32::MAX] {
            let mut b = bytes.clone();
            b[at.clone()].copy_from_slice(&other.to_le_bytes());
            let e = fmu.try_deserialize(&reseal(b)).expect_err("another format version accepted");
            assert!(e.contains("format version"), "{e}");
        }
    }
    let mut b = bytes.clone();
    b[LAYOUT_AT.start] ^= 1;
    let e = fmu.try_deserialize(&reseal(b)).expect_err("another layout accepted");
    assert!(e.contains("layout"), "{e}");

    let mut b = bytes.clone();
    let len = u64::from_le_bytes(b[LENGTH_AT].try_into().expect("8 bytes"));
    b[LENGTH_AT].copy_from_slice(&(len - 1).to_le_bytes());
    let e = fmu.try_deserialize(&reseal(b)).expect_err("a wrong payload length accepted");
    assert!(e.contains("length"), "{e}");

    let mut b = bytes.clone();
    b[0] = b'X';
    let e = fmu.try_deserialize(&reseal(b)).expect_err("another marker accepted");
    assert!(e.contains("marker"), "{e}");

    // No instance state has bit 0x200.
    let mut b = bytes.clone();
    b[INSTANCE_STATE_AT].copy_from_slice(&0x200u64.to_le_bytes());
    let e = fmu.try_deserialize(&reseal(b)).expect_err("an unknown instance state accepted");
    assert!(e.contains("unknown instance state"), "{e}");

    // A Co-Simulation instance is never saved in a fatal state, nor in a state
    // of the Model Exchange machine (event mode 0x80, continuous time 0x100).
    for state in [0x40u64, 0x80, 0x100] {
        let mut b = bytes.clone();
        b[INSTANCE_STATE_AT].copy_from_slice(&state.to_le_bytes());
        let e = fmu.try_deserialize(&reseal(b)).expect_err(&format!("instance state {state:#x} accepted"));
        assert!(e.contains("cannot have been saved in state"), "{e}");
    }
}

#[test]
fn a_resealed_state_with_a_non_finite_input_is_refused() {
    let setup = Setup::EXACT;
    let fmu = Fmu::initialised("non-finite", setup);
    // A value no other field of the state holds, to find its bytes in the payload.
    let marker_torque = 123.456_789_012_345_f64;
    fmu.ok(unsafe { fmi2SetReal(fmu.c, &real_vr("engineTorque"), 1, &marker_torque) }, "engineTorque");
    fmu.ok(unsafe { fmi2DoStep(fmu.c, 0.0, STEP, fmi2True) }, "fmi2DoStep");
    let s = fmu.get_state();
    let bytes = fmu.serialize(s);
    fmu.free_state(s);
    let pattern = marker_torque.to_le_bytes();
    let places: Vec<usize> =
        (INSTANCE_STATE_AT.start..bytes.len() - 8).filter(|&i| bytes[i..i + 8] == pattern).collect();
    assert!(!places.is_empty(), "the engine torque is in the serialized state");
    for bad in [f64::NAN, f64::INFINITY, 1e9] {
        let mut b = bytes.clone();
        for &at in &places {
            b[at..at + 8].copy_from_slice(&bad.to_le_bytes());
        }
        let e = fmu.try_deserialize(&reseal(b)).expect_err(&format!("engine torque {bad} accepted"));
        assert!(e.contains("serialized state"), "{e}");
    }
}

// --- instances side by side -------------------------------------------------------------------

/// Eight runs that differ: contact model, method (exact stepping for the
/// exact contacts every other time), initial speed and tip-in size.
fn eight_setups() -> Vec<Setup> {
    (0..8)
        .map(|k| Setup {
            contact_model: k % 2,
            solver_method: if k % 4 == 2 { 2 } else { 0 },
            initial_engine_speed: (1500.0 + 250.0 * f64::from(k)) * std::f64::consts::PI / 30.0,
            tip_in_torque: 40.0 + 10.0 * f64::from(k),
        })
        .collect()
}

/// Steps of each concurrent run: 60 ms, through the tip-in and its impacts.
const RUN_STEPS: usize = HISTORY + CONTINUATION;

fn alone(setup: Setup) -> Vec<Outputs> {
    Fmu::initialised("alone", setup).drive(RUN_STEPS, setup)
}

#[test]
fn eight_instances_in_parallel_threads_give_the_sequential_results() {
    let setups = eight_setups();
    let sequential: Vec<Vec<Outputs>> = setups.iter().map(|s| alone(*s)).collect();
    for (k, run) in sequential.iter().enumerate() {
        assert_eventful(run);
        for other in &sequential[..k] {
            assert_ne!(run, other, "the eight setups give eight different runs");
        }
    }
    // Twice, so the threads interleave differently.
    for _ in 0..2 {
        let parallel: Vec<Vec<Outputs>> = std::thread::scope(|scope| {
            let handles: Vec<_> = setups
                .iter()
                .map(|setup| {
                    let setup = *setup;
                    scope.spawn(move || {
                        let fmu = Fmu::initialised("parallel", setup);
                        let mut run = fmu.drive(HISTORY, setup);
                        // FMU states are made and used at the same time in every thread.
                        let saved = fmu.get_state();
                        let bytes = fmu.serialize(saved);
                        let first = fmu.drive(CONTINUATION, setup);
                        let from_bytes = fmu.deserialize(&bytes);
                        fmu.set_state(from_bytes);
                        let again = fmu.drive(CONTINUATION, setup);
                        assert_eq!(first, again, "continuation from a state deserialized in a busy process");
                        fmu.free_state(from_bytes);
                        fmu.free_state(saved);
                        run.extend(first);
                        run
                    })
                })
                .collect();
            handles.into_iter().map(|h| h.join().expect("a thread panicked")).collect()
        });
        assert_eq!(parallel, sequential, "a parallel run differs from its sequential twin");
    }
}

#[test]
fn interleaved_instances_with_different_parameters_do_not_influence_each_other() {
    let setups = eight_setups();
    let (a_setup, b_setup) = (setups[0], setups[5]);
    let (a_alone, b_alone) = (alone(a_setup), alone(b_setup));
    let a = Fmu::initialised("a", a_setup);
    let b = Fmu::initialised("b", b_setup);
    let mut a_run = Vec::new();
    let mut b_run = Vec::new();
    for _ in 0..RUN_STEPS {
        a_run.extend(a.drive(1, a_setup));
        b_run.extend(b.drive(1, b_setup));
    }
    assert_eq!(a_run, a_alone);
    assert_eq!(b_run, b_alone);
}

#[test]
fn freeing_one_instance_does_not_disturb_another() {
    let setups = eight_setups();
    let (a_setup, b_setup) = (setups[2], setups[3]);
    let a_alone = alone(a_setup);
    let a = Fmu::initialised("kept", a_setup);
    let mut a_run = a.drive(HISTORY, a_setup);
    {
        let b = Fmu::initialised("freed", b_setup);
        b.drive(HISTORY, b_setup);
        // b goes with an FMU state it never freed.
        let _left_behind = b.get_state();
    }
    // A state of the kept instance, made after the other was freed, still works.
    let saved = a.get_state();
    let first = a.drive(CONTINUATION, a_setup);
    a.set_state(saved);
    a_run.extend(a.drive(CONTINUATION, a_setup));
    a.free_state(saved);
    assert_eq!(a_run, a_alone);
    assert_eq!(&a_run[HISTORY..], &first[..]);
}
