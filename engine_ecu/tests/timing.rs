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

/// What a ticked run gives: each task's instant and record, and the engine
/// torque at every communication point.
type TickedRun = (Vec<(f64, TaskRecord)>, Vec<(f64, f64)>);

/// A master that ends a step at every task instant (an FMI 3.0 clock tick),
/// sets the inputs of that instant there and then runs the task; otherwise
/// it steps by `h`. Returns each task's instant and what it produced, and the
/// engine torque at every communication point.
fn run_ticked(p: &Params, h: f64, inputs: impl Fn(f64) -> Inputs) -> TickedRun {
    let mut ecu = EngineEcu::new(p, 0.0, &inputs(0.0)).unwrap();
    let (mut tasks, mut torque) = (Vec::new(), Vec::new());
    let (mut k, mut t) = (0u64, 0.0);
    while t < 0.3 - 1e-12 {
        let grid = (k + 1) as f64 * h;
        let t_end = grid.min(ecu.next_task_instant()).min(0.3);
        ecu.set_inputs(&inputs(t)).unwrap();
        ecu.advance_to_task(t_end).unwrap();
        t = t_end;
        if t == grid {
            k += 1;
        }
        if ecu.task_due() {
            ecu.set_inputs(&inputs(t)).unwrap();
            ecu.run_due_task().unwrap();
            let o = ecu.outputs();
            let record = TaskRecord {
                task: ecu.tasks_run() - 1,
                request: o.torque_request,
                delta: o.delta_torque,
                delay: o.combustion_delay,
                clamped: o.request_clamped,
            };
            tasks.push((t, record));
        }
        torque.push((t, ecu.outputs().engine_torque));
    }
    (tasks, torque)
}

#[test]
fn a_master_stopping_at_the_task_instants_runs_each_at_k_periods_on_the_inputs_of_that_instant() {
    let p = Params { anti_jerk_mode: 3, ..Params::default() };
    // A demand ramp and an engine-speed surge: every task sees other inputs.
    let inputs = |t: f64| {
        let mut u = steady(-20.0 + 400.0 * t, 2500.0);
        u.engine_speed += 5.0 * (2.0 * std::f64::consts::PI * 12.0 * t).sin();
        u
    };
    let (ticked_1ms, torque_1ms) = run_ticked(&p, 1e-3, inputs);
    let (ticked_3ms, torque_3ms) = run_ticked(&p, 3e-3, inputs);
    assert_eq!(ticked_3ms.len(), 30);
    for (k, (t, record)) in ticked_3ms.iter().enumerate() {
        // The instant of task k is computed from k: exactly k·period.
        assert_eq!(*t, (k + 1) as f64 * p.ecu_period, "task {}", k + 1);
        assert_eq!(record.task, k as u64 + 1);
    }
    // The same instants, the same inputs: the same tasks, bit for bit.
    assert_eq!(ticked_1ms, ticked_3ms);
    // The engine torque at the common points (multiples of 3 ms, and the ticks).
    for (t, x) in &torque_3ms {
        if let Some((_, y)) = torque_1ms.iter().find(|(s, _)| s == t) {
            // Exact between tasks (a closed form from the release instants):
            // only the evaluation's rounding, 1e-12 of the 150 N·m range.
            assert!((x - y).abs() <= 150.0 * 1e-12, "engine torque at {t}: {x} vs {y}");
        }
    }
    // A plain master samples the inputs at its step starts: at 3 ms it
    // gives the task at 10 ms the inputs of 9 ms, and other requests.
    let mut ecu = EngineEcu::new(&p, 0.0, &inputs(0.0)).unwrap();
    let mut t = 0.0;
    for k in 1..=4 {
        ecu.set_inputs(&inputs(t)).unwrap();
        t = k as f64 * 3e-3;
        ecu.advance_to(t).unwrap();
    }
    assert_ne!(ecu.outputs().torque_request, ticked_3ms[0].1.request);
}

#[test]
fn a_step_past_a_task_instant_is_refused_and_a_due_task_runs_once() {
    let p = Params::default();
    let mut ecu = EngineEcu::new(&p, 0.0, &steady(0.0, 2500.0)).unwrap();
    assert!(ecu.advance_to_task(0.012).unwrap_err().contains("passes the task instant 0.01"));
    assert_eq!(ecu.time(), 0.0, "nothing changed");
    assert!(ecu.run_due_task().unwrap_err().contains("no task is due"));
    ecu.advance_to_task(0.01).unwrap();
    assert!(ecu.task_due());
    assert_eq!(ecu.tasks_run(), 1, "the task at 10 ms waits for its inputs");
    ecu.set_inputs(&steady(50.0, 2500.0)).unwrap();
    ecu.run_due_task().unwrap();
    assert_eq!((ecu.tasks_run(), ecu.outputs().torque_request), (2, 50.0));
    assert!(!ecu.task_due());
    assert!(ecu.run_due_task().is_err());
}
