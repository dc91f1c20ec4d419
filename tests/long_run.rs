//! A minute of driving: repeated tip-in / tip-out cycles stay finite, keep the
//! energy balance, and cost the same per cycle at the end as at the start.

use std::time::Instant;

use driveline_clunk::model::driveline::SPEED;
use driveline_clunk::model::{Inputs, Params};
use driveline_clunk::scenarios::{Event, Shape, TorqueEvent};
use driveline_clunk::simulation::Simulation;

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
    let energy = |sim: &Simulation| {
        let d = &sim.plant.driveline;
        d.kinetic_energy(sim.state()) + d.elastic_energy(sim.state())
    };
    // Net power: engine, minus drags, road, damping and clutch friction.
    let power = |sim: &Simulation| {
        let o = sim.observe();
        let w = o.speed;
        o.loads.engine_torque * w[0]
            - o.loads.drag[0] * w[2]
            - o.loads.drag[1] * w[4]
            - o.loads.drag[2] * w[5]
            - o.loads.road * w[6]
            - o.loads.clutch_friction * (w[0] - w[1])
            - sim.plant.driveline.damping_power(sim.state(), &sim.plant.modes)
    };
    let e0 = energy(&sim);
    let dt = 1e-5;
    let steps_per_cycle = (CYCLE / dt).round() as usize;
    let mut work = 0.0;
    let mut gross = 0.0;
    let mut p_prev = power(&sim);
    let mut cycle_times = Vec::new();
    for c in 0..CYCLES {
        let start = Instant::now();
        for k in 0..steps_per_cycle {
            let t = (c * steps_per_cycle + k) as f64 * dt;
            let (u, du) = engine_torque(t);
            sim.set_inputs(Inputs { engine_torque: u, engine_torque_rate: du, road_drag: 0.0, road_drag_rate: 0.0, reference_time: t });
            sim.advance_to(t + dt).expect("integration succeeds");
            let p_now = power(&sim);
            work += 0.5 * (p_prev + p_now) * dt;
            gross += 0.5 * (p_prev.abs() + p_now.abs()) * dt;
            p_prev = p_now;
        }
        cycle_times.push(start.elapsed().as_secs_f64());
        assert!(sim.state().iter().all(|x| x.is_finite()), "cycle {c}");
    }
    let o = sim.observe();
    assert!(o.impacts.count[2] >= 2 * CYCLES as u32, "every tip-in and tip-out crosses the final drive");
    assert!((o.time - CYCLE * CYCLES as f64).abs() < 1e-9);
    assert!(o.speed[SPEED - SPEED] > 0.0);

    // Energy: what the state holds changed by the net work done on it. The
    // trapezoidal rule at 10 µs over kinks at every contact switch and friction
    // stick/slip bounds the mismatch; 1e-4 of the gross energy flow leaves a
    // margin of several over what was measured.
    let de = energy(&sim) - e0;
    assert!((de - work).abs() < 1e-4 * gross, "dE {de} J, net work {work} J, gross flow {gross} J");

    // Cost per cycle at the end is that at the start (no growth of any history):
    // medians of the first and last five cycles, 50 % margin for machine noise.
    let median = |v: &[f64]| {
        let mut v = v.to_vec();
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (early, late) = (median(&cycle_times[1..6]), median(&cycle_times[CYCLES - 5..]));
    assert!(late < 1.5 * early, "cycle time grew from {early} s to {late} s");
}
