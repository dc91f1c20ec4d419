//! The interface a co-simulation wrapper relies on: a quiet start, the
//! limits and their flag, validation that leaves the model unchanged,
//! retuning, and a state that round-trips bit for bit.

mod common;

use common::{GEAR_RATIO, fixed_delay, steady};
use engine_ecu::params::{Access, PARAMETERS, RPM, Variability};
use engine_ecu::{EngineEcu, Inputs, Params};

/// A run that exercises every element: demand steps through the band and
/// into the limits, engine speed swinging (delay varies, damping acts).
fn busy_inputs(t: f64) -> Inputs {
    let demand = if t < 0.1 {
        -20.0
    } else if t < 0.4 {
        80.0
    } else if t < 0.6 {
        170.0
    } else {
        -20.0
    };
    let w0 = 2500.0 * RPM;
    Inputs {
        torque_demand: demand,
        engine_speed: w0 + 20.0 * (47.0 * t).sin() + 150.0 * (t - 0.5).max(0.0),
        wheel_speed: w0 / GEAR_RATIO + 0.3 * (13.0 * t).cos(),
    }
}

fn busy_params() -> Params {
    Params { anti_jerk_mode: 3, ecu_period: 0.001, ..Params::default() }
}

#[test]
fn constant_inputs_from_the_start_give_constant_outputs() {
    for mode in 0..4 {
        for (demand, rpm) in [(-20.0, 2500.0), (80.0, 2500.0), (5.0, 900.0), (200.0, 4000.0)] {
            let p = Params { anti_jerk_mode: mode, ..Params::default() };
            let inputs = steady(demand, rpm);
            let mut ecu = EngineEcu::new(&p, 0.3, &inputs).unwrap();
            let start = ecu.outputs();
            assert_eq!(start.engine_torque, demand.clamp(p.torque_min, p.torque_max));
            for n in 1..=1000 {
                ecu.set_inputs(&inputs).unwrap();
                ecu.advance_to(0.3 + n as f64 * 0.00137).unwrap();
                assert_eq!(ecu.outputs(), start, "mode {mode}, {demand} N·m, step {n}");
            }
        }
    }
}

#[test]
fn the_request_is_limited_and_flagged() {
    let p = Params { high_pass_frequency: 0.0, ..fixed_delay(0.012, 2) };
    let mut ecu = EngineEcu::new(&p, 0.0, &steady(0.0, 2500.0)).unwrap();
    let mut check = |inputs: Inputs, request: f64, clamped: bool| {
        ecu.set_inputs(&inputs).unwrap();
        ecu.advance_to(ecu.time() + 0.3).unwrap();
        let o = ecu.outputs();
        assert_eq!((o.torque_request, o.request_clamped), (request, clamped), "{inputs:?}");
        // Settled: after the next task (10 ms) and the delay (12 ms), the lag's
        // remainder over 0.278 s, exp(-55) of at most 200 N·m, is below half
        // an ulp of the request.
        assert_eq!(o.engine_torque, request, "{inputs:?}");
    };
    check(steady(100.0, 2500.0), 100.0, false);
    check(steady(300.0, 2500.0), 150.0, true);
    check(steady(150.0, 2500.0), 150.0, false);
    check(steady(-100.0, 2500.0), -40.0, true);
    // Within the range, but the damping correction (engine 2 rad/s ahead of
    // the wheels: -6 N·m) pushes the request below the motoring torque.
    let mut ahead = steady(-38.0, 2500.0);
    ahead.engine_speed += 2.0;
    check(ahead, -40.0, true);
    ahead.torque_demand = 10.0;
    check(ahead, 4.0, false);
}

#[test]
fn an_unreachable_demand_builds_up_towards_the_limit_not_through_it() {
    // The clamp sits before the delay: from 100 N·m, a 300 N·m demand is a
    // 150 N·m request, and the torque approaches it as 150 - 50 exp(-t/tau_e)
    // (a clamp after the lag would reach 150 in tau_e ln 4 with a kink).
    let p = fixed_delay(0.012, 0);
    let mut ecu = EngineEcu::new(&p, 0.0, &steady(100.0, 2500.0)).unwrap();
    ecu.set_inputs(&steady(300.0, 2500.0)).unwrap();
    let release = ecu.task_instant(1) + 0.012;
    for dt in [0.001, 0.005, 0.01, 0.02] {
        ecu.advance_to(release + dt).unwrap();
        let expected = 150.0 - 50.0 * (-dt / p.build_up_time_constant).exp();
        // Rounding as in the delay tests: 2e-13 N·m.
        assert!((ecu.outputs().engine_torque - expected).abs() < 2e-13, "dt = {dt}");
        assert!(ecu.outputs().request_clamped);
    }
}

#[test]
fn invalid_parameters_are_refused_with_the_parameter_named() {
    let inputs = steady(0.0, 2500.0);
    let refused = |p: &Params, word: &str| {
        let err = EngineEcu::new(p, 0.0, &inputs).unwrap_err();
        assert!(err.contains(word), "{word}: {err}");
    };
    for info in &PARAMETERS {
        if let Access::Real { set, .. } = info.access {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut p = Params::default();
                set(&mut p, bad);
                refused(&p, info.name);
            }
        }
    }
    refused(&Params { anti_jerk_mode: 4, ..Params::default() }, "antiJerk.mode");
    refused(&Params { anti_jerk_mode: -1, ..Params::default() }, "antiJerk.mode");
    refused(&Params { delay_mode: 2, ..Params::default() }, "engine.delayMode");
    refused(&Params { ecu_period: 0.0, ..Params::default() }, "ecu.period");
    refused(&Params { ecu_period: -0.01, ..Params::default() }, "ecu.period");
    refused(&Params { rate_band: 0.0, ..Params::default() }, "antiJerk.rateBand");
    refused(&Params { damping_gain: -1.0, ..Params::default() }, "antiJerk.dampingGain");
    refused(&Params { torque_min: 150.0, ..Params::default() }, "engine.torqueMin");
    refused(&Params { gear_ratio: 0.0, ..Params::default() }, "antiJerk.gearRatio");
    let err = EngineEcu::new(&Params::default(), f64::NAN, &inputs).unwrap_err();
    assert!(err.contains("start time"), "{err}");
    let err = EngineEcu::new(&Params::default(), 0.0, &steady(f64::NAN, 2500.0)).unwrap_err();
    assert!(err.contains("driver.torqueDemand"), "{err}");
}

/// A model in the middle of the busy run.
fn busy_model() -> EngineEcu {
    let mut ecu = EngineEcu::new(&busy_params(), 0.0, &busy_inputs(0.0)).unwrap();
    for n in 1..=1234 {
        ecu.set_inputs(&busy_inputs(ecu.time())).unwrap();
        ecu.advance_to(n as f64 * 3.7e-4).unwrap();
    }
    ecu
}

#[test]
fn rejected_inputs_times_and_retunes_leave_the_model_unchanged() {
    let mut ecu = busy_model();
    let before = ecu.clone();
    let values = ecu.state_values();
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        for i in 0..3 {
            let mut inputs = busy_inputs(ecu.time());
            match i {
                0 => inputs.torque_demand = bad,
                1 => inputs.engine_speed = bad,
                _ => inputs.wheel_speed = bad,
            }
            let err = ecu.set_inputs(&inputs).unwrap_err();
            assert!(err.contains(["driver.torqueDemand", "speed.engine", "speed.wheels"][i]), "{err}");
        }
    }
    assert!(ecu.advance_to(f64::NAN).is_err());
    assert!(ecu.advance_to(f64::INFINITY).is_err());
    let err = ecu.advance_to(ecu.time() - 1e-6).unwrap_err();
    assert!(err.contains("before the model time"), "{err}");
    for info in PARAMETERS.iter().filter(|i| i.variability == Variability::Fixed) {
        let mut p = busy_params();
        match info.access {
            Access::Real { get, set } => {
                let v = get(&p);
                set(&mut p, v * 1.5 + 1.0)
            }
            Access::Integer { get, set } => {
                let v = get(&p);
                set(&mut p, 1 - v)
            }
        }
        let err = ecu.retune(&p).unwrap_err();
        assert!(err.contains(info.name) && err.contains("fixed"), "{err}");
    }
    let err = ecu.retune(&Params { anti_jerk_mode: 7, ..busy_params() }).unwrap_err();
    assert!(err.contains("antiJerk.mode"), "{err}");
    let err = ecu.retune(&Params { rate_fast: f64::NAN, ..busy_params() }).unwrap_err();
    assert!(err.contains("antiJerk.rateFast"), "{err}");
    assert_eq!(ecu, before);
    assert_eq!(ecu.state_values(), values);
}

#[test]
fn a_retune_takes_effect_at_the_next_task() {
    // Shaping switched on mid-run: the step after it is rate-limited.
    let p = fixed_delay(0.012, 0);
    let mut ecu = EngineEcu::new(&p, 0.0, &steady(-20.0, 2500.0)).unwrap();
    ecu.advance_to(0.1).unwrap();
    let shaped = Params { anti_jerk_mode: 1, ..p.clone() };
    ecu.retune(&shaped).unwrap();
    assert_eq!(ecu.outputs().torque_request, -20.0);
    ecu.set_inputs(&steady(-40.0, 2500.0)).unwrap();
    ecu.advance_to(0.11).unwrap();
    // Outside the band, the fast rate: 30 N·m per 10 ms, so -40 is reached.
    assert_eq!(ecu.outputs().torque_request, -40.0);
    ecu.set_inputs(&steady(80.0, 2500.0)).unwrap();
    ecu.advance_to(0.12).unwrap();
    let expected = -40.0 + 3000.0 * 0.01;
    assert!((ecu.outputs().torque_request - expected).abs() < 1e-12);
    // And off again: the demand passes at the next task.
    ecu.retune(&p).unwrap();
    ecu.advance_to(0.13).unwrap();
    assert_eq!(ecu.outputs().torque_request, 80.0);
}

#[test]
fn a_restored_state_continues_bit_for_bit() {
    let original = busy_model();
    let values = original.state_values();
    assert!(values.len() > 20, "requests on their way are part of the state");
    let restored = EngineEcu::from_state_values(&busy_params(), &values).unwrap();
    assert_eq!(restored, original);
    let mut runs = [original.clone(), restored, original];
    // All three through the rest of the busy run, with retunes on the way.
    for n in 1235..=3000 {
        for ecu in &mut runs {
            if n == 2000 {
                ecu.retune(&Params { damping_gain: 5.0, ..busy_params() }).unwrap();
            }
            ecu.set_inputs(&busy_inputs(ecu.time())).unwrap();
            ecu.advance_to(n as f64 * 3.7e-4).unwrap();
        }
        let [a, b, c] = &runs;
        let bits = |e: &EngineEcu| e.state_values().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(a), bits(b), "step {n}");
        assert_eq!(bits(a), bits(c), "step {n}");
        assert_eq!(a.outputs(), b.outputs());
    }
}

#[test]
fn inconsistent_states_are_refused() {
    let p = busy_params();
    let good = busy_model().state_values();
    let refused = |values: &[f64], word: &str| {
        let err = EngineEcu::from_state_values(&p, values).unwrap_err();
        assert!(err.contains(word), "{word}: {err}");
    };
    let with = |i: usize, v: f64| {
        let mut values = good.clone();
        values[i] = v;
        values
    };
    refused(&good[..19], "at least 20");
    refused(&good[..good.len() - 1], "expected for");
    refused(&with(0, 2.0), "layout version");
    refused(&with(5, f64::NAN), "finite");
    refused(&with(3, 12.5), "next task");
    refused(&with(3, good[3] + 3.0), "task schedule");
    refused(&with(1, good[1] + 0.01), "task schedule");
    refused(&with(8, -1.0), "post-band");
    refused(&with(13, 0.5), "clamped");
    refused(&with(15, good[1] + 1.0), "build-up segment");
    // The first request on its way: released already, or made by a task to come.
    refused(&with(21, good[1]), "cannot be on its way");
    refused(&with(20, good[3]), "cannot be on its way");
    // Two requests swapped.
    let mut swapped = good.clone();
    swapped[20..23].copy_from_slice(&good[23..26]);
    swapped[23..26].copy_from_slice(&good[20..23]);
    refused(&swapped, "cannot be on its way");
    // A state under parameters it cannot have come from (a 10 ms task).
    let err = EngineEcu::from_state_values(&Params { ecu_period: 0.01, ..p.clone() }, &good).unwrap_err();
    assert!(err.contains("task schedule") || err.contains("cannot be on its way"), "{err}");
    let err = EngineEcu::from_state_values(&Params { anti_jerk_mode: 9, ..p.clone() }, &good).unwrap_err();
    assert!(err.contains("antiJerk.mode"), "{err}");
    assert!(EngineEcu::from_state_values(&p, &good).is_ok());
}
