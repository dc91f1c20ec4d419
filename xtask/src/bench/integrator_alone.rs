//! The integrator's own work per step, measured on a system whose right-hand
//! side costs a few nanoseconds.

use std::hint::black_box;

use driveline_clunk::model::driveline::{N_STATES, SPEED};
use driveline_clunk::model::{Driveline, Params};
use driveline_clunk::solver::{HybridSystem, Integrator, MAX_EVENTS};

use super::clock::Clock;
use super::stats::summary;
use super::{DT, steps};

/// Six undamped oscillators up to the driveline's stiffest frequency and a drift:
/// the integrator's own cost on 13 states with a right-hand side of a few
/// nanoseconds, and 13 switching functions that are evaluated but never fire.
struct TrivialPlant;

const TRIVIAL_OMEGA: f64 = 30_000.0;

impl HybridSystem<N_STATES> for TrivialPlant {
    #[inline(never)]
    fn rhs(&self, _t: f64, y: &[f64; N_STATES], dy: &mut [f64; N_STATES]) {
        for i in 0..6 {
            let w = TRIVIAL_OMEGA * (0.5 + 0.1 * i as f64);
            dy[i] = y[6 + i];
            dy[6 + i] = -w * w * y[i];
        }
        dy[12] = 1.0;
    }
    fn event_count(&self) -> usize {
        Driveline::EVENT_COUNT
    }
    fn events(&self, _t: f64, y: &[f64; N_STATES], g: &mut [f64; MAX_EVENTS]) {
        for (j, v) in g.iter_mut().take(Driveline::EVENT_COUNT).enumerate() {
            *v = 10.0 + y[j % 12];
        }
    }
    #[inline(never)]
    fn rhs_and_events(&self, t: f64, y: &[f64; N_STATES], dy: &mut [f64; N_STATES], g: &mut [f64; MAX_EVENTS]) {
        self.rhs(t, y, dy);
        self.events(t, y, g);
    }
    fn expected_signs(&self, _t: f64, _y: &[f64; N_STATES], s: &mut [f64; MAX_EVENTS]) {
        s.fill(1.0);
    }
    fn error_scale(&self, _i: usize) -> f64 {
        1e-3
    }
    fn relative_weight(&self, i: usize) -> f64 {
        if i < SPEED { 1.0 } else { 0.0 }
    }
}

/// The integrator alone: time per step of `TrivialPlant` over the benchmark's
/// grid at its stability limit, and its right-hand side as a dependent chain
/// [s]; medians of `reps`.
pub struct IntegratorAlone {
    pub per_step: f64,
    pub rhs: f64,
    pub rhs_per_step: f64,
}

impl IntegratorAlone {
    /// Time per step beyond its right-hand sides [s].
    pub fn own_work(&self) -> f64 {
        self.per_step - self.rhs_per_step * self.rhs
    }
}

pub fn integrator_alone(reps: usize) -> Result<IntegratorAlone, String> {
    let Params { solver_method: method, tolerance, .. } = Params::default();
    let mut y0 = [0.0; N_STATES];
    y0[..6].fill(1e-4);
    let (mut per_step, mut rhs) = (vec![], vec![]);
    let mut rhs_per_step = 0.0;
    for _ in 0..reps {
        let mut solver = Integrator::new(method, 0.0, y0, tolerance);
        // As the model's step limit: 97 % of the stability limit of the fastest oscillator.
        solver.h_max = 0.97 * method.stability_radius(0.0) / TRIVIAL_OMEGA;
        let mut plant = TrivialPlant;
        let clock = Clock::start();
        for k in 1..=steps() {
            solver.advance(&mut plant, k as f64 * DT).map_err(|e| format!("integrator alone: {e}"))?;
        }
        let wall = clock.read().wall;
        let s = solver.stats;
        let trials = (s.accepted_steps + s.rejected_steps) as f64;
        per_step.push(wall / trials);
        rhs_per_step = s.rhs_evaluations as f64 / trials;

        let (mut y, mut dy) = (y0, [0.0; N_STATES]);
        let zero = black_box(0.0);
        let n = 200_000;
        let clock = Clock::start();
        for _ in 0..n {
            TrivialPlant.rhs(0.0, &y, &mut dy);
            for i in 0..N_STATES {
                y[i] += zero * dy[i];
            }
        }
        rhs.push(clock.read().wall / n as f64);
    }
    Ok(IntegratorAlone { per_step: summary(per_step).median, rhs: summary(rhs).median, rhs_per_step })
}
