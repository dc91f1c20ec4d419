//! A minute of driving: repeated tip-in / tip-out cycles stay finite, keep the
//! energy balance, and cost the same per cycle at the end as at the start:
//! the same work (right-hand sides) and no heap allocation once running, so
//! nothing grows with the run. Counted, not timed: a timed test fails on a
//! busy machine.

use driveline_clunk::model::{Inputs, Params};
use driveline_clunk::scenarios::{Event, Shape, TorqueEvent, engine_inputs};
use driveline_clunk::simulation::Simulation;

clunk_fmi2::counting_allocator!();

/// Median of the first five cycles after the first, and of the last five.
fn early_and_late(per_cycle: &[u64]) -> (u64, u64) {
    let median = |v: &[u64]| {
        let mut v = v.to_vec();
        v.sort_unstable();
        v[v.len() / 2]
    };
    (median(&per_cycle[1..6]), median(&per_cycle[per_cycle.len() - 5..]))
}

/// One cycle: tip-in at 0.5 s, tip-out at 1.5 s, 2 s long.
const CYCLE: f64 = 2.0;
const CYCLES: usize = 30;

fn engine_torque(t: f64) -> (f64, f64) {
    let local = t % CYCLE;
    let cycle_start = t - local;
    if local < 1.5 {
        TorqueEvent::new(Event::TipIn, Shape::Ramp, cycle_start + 0.5).torque(t)
    } else {
        TorqueEvent::new(Event::TipOut, Shape::Ramp, cycle_start + 1.5).torque(t)
    }
}

#[test]
fn a_minute_of_tip_in_tip_out_cycles() {
    // With the brake and grade at zero the car gains speed over the cycles;
    // a road-load and friction-laden run is the realistic case.
    let p = Params::default();
    let mut sim = Simulation::new(&p, 0.0, Inputs::constant(engine_torque(0.0).0, 0.0));
    let e0 = sim.stored_energy();
    let dt = 1e-5;
    let steps_per_cycle = (CYCLE / dt).round() as usize;
    let mut work = 0.0;
    let mut gross = 0.0;
    let mut p_prev = sim.net_power();
    let (mut rhs_per_cycle, mut allocations_per_cycle) = (Vec::with_capacity(CYCLES), Vec::with_capacity(CYCLES));
    for c in 0..CYCLES {
        let (rhs_before, allocations_before) = (sim.stats().rhs_evaluations, allocations_on_this_thread());
        for k in 0..steps_per_cycle {
            let t = (c * steps_per_cycle + k) as f64 * dt;
            sim.set_inputs(engine_inputs(t, engine_torque(t)));
            sim.advance_to(t + dt).expect("integration succeeds");
            let p_now = sim.net_power();
            work += 0.5 * (p_prev + p_now) * dt;
            gross += 0.5 * (p_prev.abs() + p_now.abs()) * dt;
            p_prev = p_now;
        }
        rhs_per_cycle.push(sim.stats().rhs_evaluations - rhs_before);
        allocations_per_cycle.push(allocations_on_this_thread() - allocations_before);
        assert!(sim.state().iter().all(|x| x.is_finite()), "cycle {c}");
    }
    let o = sim.observe();
    assert!(o.impacts.count[2] >= 2 * CYCLES as u32, "every tip-in and tip-out crosses the final drive");
    assert!((o.time - CYCLE * CYCLES as f64).abs() < 1e-9);
    assert!(o.speed[0] > 0.0, "the engine still turns");

    // Energy: what the state holds changed by the net work done on it. The
    // trapezoidal rule at 10 µs over kinks at every contact switch and friction
    // stick/slip bounds the mismatch; 1e-4 of the gross energy flow leaves a
    // margin of several over what was measured.
    let de = sim.stored_energy() - e0;
    assert!((de - work).abs() < 1e-4 * gross, "dE {de} J, net work {work} J, gross flow {gross} J");

    // Cost per cycle at the end is that at the start: no allocation at all
    // once running (no growing history), and the right-hand sides of a cycle
    // within 10 % (the car gains some speed over the minute: not every cycle
    // is the same).
    assert!(allocations_per_cycle.iter().all(|&a| a == 0), "allocations per cycle: {allocations_per_cycle:?}");
    let (early, late) = early_and_late(&rhs_per_cycle);
    assert!(10 * late.abs_diff(early) < early, "right-hand sides per cycle: {rhs_per_cycle:?}");
}

/// The same minute through the exported C functions, as a master drives it:
/// 60,000 communication steps of 1 ms with the torque ramped by input derivatives.
#[test]
fn a_minute_of_cycles_through_the_c_abi() {
    use driveline_clunk::fmu::GUID;
    use driveline_clunk::fmu::exports::*;
    use driveline_clunk::fmu::types::*;
    use driveline_clunk::fmu::variables::{VARIABLES, VarType};

    let vr = |name: &str| VARIABLES.iter().find(|v| v.name == name && v.var_type() == VarType::Real).expect(name).vr;
    let vr_int =
        |name: &str| VARIABLES.iter().find(|v| v.name == name && v.var_type() == VarType::Integer).expect(name).vr;
    let callbacks = fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    let guid = std::ffi::CString::new(GUID).unwrap();
    let outputs: Vec<u32> = VARIABLES
        .iter()
        .filter(|v| v.var_type() == VarType::Real && v.causality == driveline_clunk::fmu::variables::Causality::Output)
        .map(|v| v.vr)
        .collect();
    let mut values = vec![0.0; outputs.len()];
    unsafe {
        let c = fmi2Instantiate(c"long".as_ptr(), fmi2CoSimulation, guid.as_ptr(), c"".as_ptr(), &callbacks, 0, 0);
        assert!(!c.is_null());
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
        let torque = [vr("engineTorque")];
        let dt = 1e-3;
        let steps_per_cycle = (CYCLE / dt).round() as usize;
        let rhs_evaluations = [vr_int("solver.rhsEvaluations")];
        let rhs_now = || {
            let mut n = 0;
            assert_eq!(fmi2GetInteger(c, rhs_evaluations.as_ptr(), 1, &mut n), fmi2OK);
            n as u64
        };
        let (mut rhs_per_cycle, mut allocations_per_cycle) = (Vec::with_capacity(CYCLES), Vec::with_capacity(CYCLES));
        for cyc in 0..CYCLES {
            let (rhs_before, allocations_before) = (rhs_now(), allocations_on_this_thread());
            for k in 0..steps_per_cycle {
                let t = (cyc * steps_per_cycle + k) as f64 * dt;
                let (u, du) = engine_torque(t);
                assert_eq!(fmi2SetReal(c, torque.as_ptr(), 1, &u), fmi2OK);
                assert_eq!(fmi2SetRealInputDerivatives(c, torque.as_ptr(), 1, &1, &du), fmi2OK);
                assert_eq!(fmi2DoStep(c, t, dt, 1), fmi2OK, "step at {t} s");
            }
            allocations_per_cycle.push(allocations_on_this_thread() - allocations_before);
            rhs_per_cycle.push(rhs_now() - rhs_before);
            assert_eq!(fmi2GetReal(c, outputs.as_ptr(), outputs.len(), values.as_mut_ptr()), fmi2OK);
            assert!(values.iter().all(|v| v.is_finite()), "cycle {cyc}: a non-finite output");
        }
        let mut impacts = 0;
        assert_eq!(fmi2GetInteger(c, [vr_int("lash.finalDrive.impacts")].as_ptr(), 1, &mut impacts), fmi2OK);
        assert!(impacts >= 2 * CYCLES as i32);
        let mut time = 0.0;
        assert_eq!(fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &mut time), fmi2OK);
        assert!((time - CYCLE * CYCLES as f64).abs() < 1e-9);
        assert_eq!(fmi2Terminate(c), fmi2OK);
        fmi2FreeInstance(c);
        // A step's cost must not grow with the run: 60,000 setter and DoStep
        // calls allocate nothing, and a cycle's work stays within 10 %.
        assert!(allocations_per_cycle.iter().all(|&a| a == 0), "allocations per cycle: {allocations_per_cycle:?}");
        let (early, late) = early_and_late(&rhs_per_cycle);
        assert!(10 * late.abs_diff(early) < early, "right-hand sides per cycle: {rhs_per_cycle:?}");
    }
}
