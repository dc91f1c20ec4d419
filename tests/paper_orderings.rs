//! The orderings the paper's parametric studies find, on the library
//! simulation (no FMU): Tables 3 and 4 (torque shape) and Table 5 (clutch
//! pre-damper against main stage). Defaults are the calibrated parameters;
//! nothing here is tuned to the paper. `cargo xtask report` prints the values.

use driveline_clunk::metrics::ClunkMetrics;
use driveline_clunk::model::Params;
use driveline_clunk::scenarios::{Event, Shape, TorqueEvent};

const START: f64 = 0.1;
/// Long enough for the surge-driven re-impacts (up to ~0.3 s after the event).
const AFTER: f64 = 0.5;
const GAMMA: f64 = 1800.0;

/// Runs `event` from its quasi-static start with 1 ms communication steps,
/// the metrics measured from the event start; returns them at the end.
fn metrics(p: &Params, event: Event, shape: Shape) -> ClunkMetrics {
    let mut p = p.clone();
    p.clunk_window_start = START;
    let ev = TorqueEvent::new(event, shape, START);
    let mut sim = ev.simulation(&p);
    let dt = 1e-3;
    ev.drive(&mut sim, dt, ((START + AFTER) / dt).round() as usize, |_| {}).expect("integration succeeds");
    sim.observe().metrics
}

fn q123(m: &ClunkMetrics) -> [f64; 3] {
    [m.q1(), m.q2(), m.q3()]
}

#[test]
fn smoother_torque_shapes_give_milder_clunk() {
    // Paper Tables 3 and 4: Q1, Q2, Q3 fall from A (step) to B (ramp) to C
    // (exponential), tip-in and tip-out.
    let p = Params::default();
    for event in [Event::TipIn, Event::TipOut] {
        let q: Vec<[f64; 3]> =
            [Shape::Step, Shape::Ramp, Shape::Exponential].iter().map(|&s| q123(&metrics(&p, event, s))).collect();
        for i in 0..3 {
            assert!(
                q[0][i] > q[1][i] && q[1][i] > q[2][i],
                "{event:?}: Q{} for A, B, C = {:.1}, {:.1}, {:.1} (all: {q:?})",
                i + 1,
                q[0][i],
                q[1][i],
                q[2][i]
            );
        }
    }
}

#[test]
fn clunk_is_more_sensitive_to_the_pre_damper_than_to_the_main_stage() {
    // Paper Table 5 (tip-out B, no hysteresis): changing kC11 = kC12 from 5 to
    // 50 N·m/rad moves Q1–Q3 more than changing kC21 = kC22 from 0.5 gamma to
    // 2 gamma, at either kC11.
    let run = |k11: f64, g: f64| {
        let p = Params {
            clutch_h1: 0.0,
            clutch_h2: 0.0,
            clutch_k11: k11,
            clutch_k12: k11,
            clutch_k21: g * GAMMA,
            clutch_k22: g * GAMMA,
            ..Params::default()
        };
        q123(&metrics(&p, Event::TipOut, Shape::Ramp))
    };
    let (soft, stiff) = (run(5.0, 1.0), run(50.0, 1.0));
    let main_stage = [(run(5.0, 0.5), run(5.0, 2.0)), (run(50.0, 0.5), run(50.0, 2.0))];
    for i in 0..3 {
        let by_pre_damper = (soft[i] - stiff[i]).abs();
        let by_main_stage = main_stage.iter().map(|(a, b)| (a[i] - b[i]).abs()).fold(0.0, f64::max);
        assert!(
            by_pre_damper > by_main_stage,
            "Q{}: kC11 5 -> 50 changes it by {by_pre_damper:.2}, kC21 0.5 -> 2 gamma by {by_main_stage:.2} \
             (kC11 5: {soft:?}, 50: {stiff:?}, kC21 sweeps: {main_stage:?})",
            i + 1
        );
    }
}
