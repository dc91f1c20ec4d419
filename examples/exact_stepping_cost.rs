//! What exact stepping (`solver.method = 2`) costs against RK4(3) in the
//! library, and how much of it is making each contact configuration's
//! matrices: tip-in B and tip-out B, 1 ms steps, 0.6 s, default parameters.
//! Each repetition runs RK4(3), then method 2 from a fresh simulation (its
//! matrices made as configurations are met), then method 2 again from the
//! same start with the matrices kept (`Simulation::rewind` keeps them), then
//! RK4(3) again; ratios are to the mean of the two RK4(3) runs beside them.
//!
//! `cargo run --release --example exact_stepping_cost [-- REPS]` prints the
//! medians and ranges over the repetitions (wall time: the machine may be shared).

use std::time::Instant;

use driveline_clunk::model::params::Params;
use driveline_clunk::scenarios::{Event, Shape, TorqueEvent};
use driveline_clunk::simulation::Simulation;
use driveline_clunk::solver::Method;

const STEP: f64 = 1e-3;
const STOP: f64 = 0.6;
const EVENT_START: f64 = 0.1;

/// The run from `sim`'s start as a master drives it; its wall time [s].
fn drive(sim: &mut Simulation, ev: &TorqueEvent) -> f64 {
    let start = Instant::now();
    ev.drive(sim, STEP, (STOP / STEP).round() as usize, |_| {}).expect("the paper's events integrate");
    start.elapsed().as_secs_f64()
}

fn median_and_range(mut v: Vec<f64>) -> String {
    v.sort_by(f64::total_cmp);
    format!("{:.3} ({:.3} - {:.3})", v[v.len() / 2], v[0], v[v.len() - 1])
}

fn main() {
    let reps: usize = std::env::args().nth(1).and_then(|a| a.parse().ok()).filter(|&n| n > 0).unwrap_or(15);
    for event in [Event::TipIn, Event::TipOut] {
        let ev = TorqueEvent::new(event, Shape::Ramp, EVENT_START);
        let rk = Params { clunk_window_start: EVENT_START, ..Params::default() };
        let exact = Params { solver_method: Method::Exact, ..rk.clone() };
        let (mut t_rk, mut t_cold, mut t_warm, mut r_cold, mut r_warm) = (vec![], vec![], vec![], vec![], vec![]);
        for _ in 0..reps {
            let a = drive(&mut ev.simulation(&rk), &ev);
            let mut sim = ev.simulation(&exact);
            let start = sim.snapshot();
            // Building the simulation is outside the timing, as for RK4(3).
            let cold = drive(&mut sim, &ev);
            sim.rewind(&start);
            let warm = drive(&mut sim, &ev);
            let b = drive(&mut ev.simulation(&rk), &ev);
            let rk_mean = 0.5 * (a + b);
            t_rk.push(rk_mean * 1e3);
            t_cold.push(cold * 1e3);
            t_warm.push(warm * 1e3);
            r_cold.push(cold / rk_mean);
            r_warm.push(warm / rk_mean);
        }
        println!("{event:?}, {reps} repetitions, median (min - max):");
        println!("  RK4(3)                          {} ms", median_and_range(t_rk));
        println!("  method 2, matrices made         {} ms", median_and_range(t_cold));
        println!("  method 2, matrices kept         {} ms", median_and_range(t_warm));
        println!("  method 2 / RK4(3), made         {}", median_and_range(r_cold));
        println!("  method 2 / RK4(3), kept         {}", median_and_range(r_warm));
    }
}
