//! The ECU task runs on its own grid whatever the caller's step, and the
//! engine torque between task instants is exact: outputs at a given time do
//! not depend on how the caller got there.

mod common;

use common::{TaskRecord, fixed_delay, run_master, steady};
use engine_ecu::{EngineEcu, Inputs, Params};

#[test]
fn a_task_at_the_step_end_runs_in_that_step_with_the_inputs_held_since_its_start() {
    let p = fixed_delay(0.012, 0);
    let mut ecu = EngineEcu::new(&p, 0.0, &steady(0.0, 2500.0)).unwrap();
    ecu.advance_to(0.045).unwrap();
    ecu.set_inputs(&steady(50.0, 2500.0)).unwrap();
    ecu.advance_to(0.05).unwrap();
    // The task at exactly 0.05 ran in the step ending there, on 50 N·m.
    assert_eq!(ecu.outputs().torque_request, 50.0);
    assert_eq!(ecu.tasks_run(), 6);
    // A demand set at 0.05 is for the next task.
    ecu.set_inputs(&steady(70.0, 2500.0)).unwrap();
    ecu.advance_to(0.0599).unwrap();
    assert_eq!(ecu.outputs().torque_request, 50.0);
    ecu.advance_to(0.06).unwrap();
    assert_eq!(ecu.outputs().torque_request, 70.0);
    // Advancing to the same time again runs nothing.
    ecu.advance_to(0.06).unwrap();
    assert_eq!(ecu.tasks_run(), 7);
}

#[test]
fn a_master_summing_its_step_neither_skips_nor_repeats_a_task() {
    // 1 ms summed a thousand times is 1 - 7e-15 s (below the grid) or above
    // it depending on the count; each 10th step must run exactly one task.
    let mut ecu = EngineEcu::new(&Params::default(), 0.0, &steady(0.0, 2500.0)).unwrap();
    let mut t = 0.0;
    for i in 1..=5000 {
        t += 0.001;
        let before = ecu.tasks_run();
        ecu.advance_to(t).unwrap();
        assert_eq!(ecu.tasks_run() - before, u64::from(i % 10 == 0), "step {i} at t = {t:e}");
    }
    assert_eq!(ecu.tasks_run(), 501);
}

/// Inputs that change at every task and drive every element: the demand
/// crosses the lash band back and forth, the engine speed swings (so the
/// delay varies and the damping acts). A master sets, at time `t`, the inputs
/// meant for the first task after `t` — the same values for every step grid
/// finer than the task period.
fn inputs_for_next_task(t: f64, period: f64) -> Inputs {
    let k = (t / period + 1e-6).floor() + 1.0;
    let demand = 60.0 * (0.07 * k).sin() + 10.0 * (0.9 * k).cos();
    let engine = 2500.0 * engine_ecu::params::RPM + 15.0 * (0.4 * k).sin();
    let wheels = 2500.0 * engine_ecu::params::RPM / common::GEAR_RATIO + 0.5 * (0.25 * k).cos();
    Inputs { torque_demand: demand, engine_speed: engine, wheel_speed: wheels }
}

/// Requests per task and the engine torque at every 1.7 ms, for step `h`.
fn run(p: &Params, h: f64) -> (Vec<TaskRecord>, Vec<(f64, f64)>) {
    let period = p.ecu_period;
    let mut ecu = EngineEcu::new(p, 0.0, &inputs_for_next_task(-period, period)).unwrap();
    let checks: Vec<f64> = (1..=470).map(|i| i as f64 * 0.0017).collect();
    let mut torque_at_checks = Vec::new();
    let tasks = run_master(
        &mut ecu,
        h,
        0.8,
        &checks,
        |t| inputs_for_next_task(t, period),
        |e| {
            if checks.contains(&e.time()) {
                torque_at_checks.push((e.time(), e.outputs().engine_torque));
            }
        },
    );
    (tasks, torque_at_checks)
}

#[test]
fn requests_and_engine_torque_do_not_depend_on_the_callers_step() {
    for (mode, delay_mode) in [(3, 0), (0, 1), (1, 0), (2, 1)] {
        let p = Params { anti_jerk_mode: mode, delay_mode, ..Params::default() };
        let (reference, reference_torque) = run(&p, p.ecu_period);
        assert_eq!(reference.len(), 80);
        assert!(reference.windows(2).all(|w| w[1].task == w[0].task + 1));
        for h in [0.001, 0.00037, 0.0025, 0.0073] {
            let (tasks, torque) = run(&p, h);
            // Bit for bit: the same task instants with the same inputs, and the
            // build-up evaluated from the same segments.
            assert_eq!(tasks, reference, "mode {mode}, h = {h}");
            assert_eq!(torque.len(), reference_torque.len());
            for (a, b) in torque.iter().zip(&reference_torque) {
                assert_eq!(a.0, b.0);
                assert_eq!(a.1.to_bits(), b.1.to_bits(), "mode {mode}, h = {h}, t = {}", a.0);
            }
        }
    }
}

#[test]
fn the_build_up_matches_the_superposed_step_responses_for_any_step() {
    // With a fixed delay, request k is released at t_k + tau_d; the lag's
    // response is the sum of the step responses of the release jumps,
    // x(t) = r_0 + sum_j (r_j - r_(j-1)) (1 - exp(-(t - t_j - tau_d) / tau_e)),
    // a formula other than the model's segment recurrence.
    let p = fixed_delay(0.012, 3);
    for h in [0.001, 0.00037, 0.01] {
        let (tasks, torque) = run(&p, h);
        let ecu = EngineEcu::new(&p, 0.0, &inputs_for_next_task(-p.ecu_period, p.ecu_period)).unwrap();
        let r0 = ecu.outputs().torque_request;
        for &(t, x) in &torque {
            let mut expected = r0;
            let mut previous = r0;
            for rec in &tasks {
                let release = ecu.task_instant(rec.task) + p.delay_fixed;
                if release > t {
                    break;
                }
                expected += (rec.request - previous) * (1.0 - (-(t - release) / p.build_up_time_constant).exp());
                previous = rec.request;
            }
            // Rounding: up to 80 terms, each within a few ulps (1.4e-14) of
            // a jump below 100 N·m, bound 1e-12 N·m (4e-14 seen).
            assert!((x - expected).abs() < 1e-12, "h = {h}, t = {t}: {x} vs {expected}");
        }
    }
}
