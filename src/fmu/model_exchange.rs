//! DrivelineClunk under Model Exchange: the host integrates the 13 continuous
//! states; the FMU gives derivatives in the current discrete modes and the
//! exact contact model's switching functions as event indicators, and updates
//! the modes (lash contacts, clutch stage, stick/slip) in event mode. Between
//! events the modes are frozen, as they are between the located events of the
//! Co-Simulation integrator, so a host that locates the zero crossings follows
//! the same trajectory.

use clunk_fmi2::EventUpdate;

use crate::metrics::PulsePhase;
use crate::model::driveline::N_STATES;
use crate::model::{Driveline, Params};
use crate::simulation::Simulation;
use crate::solver::{HybridSystem, MAX_EVENTS};

/// The event indicator of the final drive's impact pulse, after the switching
/// functions: a host that samples the pulse only at its own steps (an output
/// grid of milliseconds, against a pulse of 0.1–0.2 ms) is stopped at the
/// pulse's first maximum and at its turn after it, where Q1 and Q3 are read.
pub const PULSE_INDICATOR: usize = Driveline::EVENT_COUNT;
pub const EVENT_INDICATORS: usize = PULSE_INDICATOR + 1;

/// The impact pulse's indicator: while the pulse rises, the rate of
/// `|R_DF F_D|` (it crosses zero at the first maximum); while it falls, minus
/// that rate (it crosses zero where the contact holds and the torque turns up
/// again); 1 with no pulse open.
/// `dy` is the derivative at the current point, if the caller has it.
fn pulse_indicator(sim: &Simulation, dy: Option<&[f64; N_STATES]>) -> f64 {
    let (t, y) = (sim.solver.t, &sim.solver.y);
    let sign = match sim.plant.metrics.pulse_phase(t) {
        PulsePhase::Closed => return 1.0,
        PulsePhase::Rising => 1.0,
        PulsePhase::Falling => -1.0,
    };
    let rate = match dy {
        Some(dy) => sim.plant.pulse_torque_rate(y, dy),
        None => sim.plant.pulse_torque_rate(y, &derivative(sim)),
    };
    sign * rate
}

pub fn continuous_states(sim: &Simulation, x: &mut [f64]) {
    x.copy_from_slice(sim.state());
}

pub fn set_continuous_states(sim: &mut Simulation, x: &[f64]) {
    sim.solver.y.copy_from_slice(x);
    sim.solver.invalidate_derivative();
}

pub fn set_time(sim: &mut Simulation, t: f64) {
    sim.solver.t = t;
    sim.solver.invalidate_derivative();
}

fn derivative(sim: &Simulation) -> [f64; N_STATES] {
    let mut dy = [0.0; N_STATES];
    sim.plant.rhs(sim.solver.t, &sim.solver.y, &mut dy);
    dy
}

pub fn derivatives(sim: &mut Simulation, dx: &mut [f64]) {
    dx.copy_from_slice(&derivative(sim));
    sim.solver.stats.rhs_evaluations += 1;
}

/// The switching functions, and the sign each must have in the current modes.
fn switching(sim: &Simulation) -> ([f64; MAX_EVENTS], [f64; MAX_EVENTS], usize) {
    let (t, y) = (sim.solver.t, &sim.solver.y);
    let (mut g, mut s) = ([1.0; MAX_EVENTS], [1.0; MAX_EVENTS]);
    let n = sim.plant.event_count();
    if n > 0 {
        sim.plant.events(t, y, &mut g);
        sim.plant.expected_signs(t, y, &mut s);
    }
    (g, s, n)
}

/// The smoothed contact model has no switching functions; their indicators
/// stay at 1 and never cross. The impact pulse's is there in both models.
pub fn event_indicators(sim: &mut Simulation, z: &mut [f64]) {
    let mut g = [1.0; MAX_EVENTS];
    let n = sim.plant.event_count();
    if n > 0 {
        sim.plant.events(sim.solver.t, &sim.solver.y, &mut g);
    }
    z.fill(1.0);
    z[..n].copy_from_slice(&g[..n]);
    z[PULSE_INDICATOR] = pulse_indicator(sim, None);
}

/// The first switching function whose sign disagrees with the modes, among
/// those not yet switched at this event.
fn crossed(sim: &Simulation, switched: &[bool; MAX_EVENTS]) -> Option<usize> {
    let (g, s, n) = switching(sim);
    (0..n).find(|&i| !switched[i] && g[i] * s[i] < 0.0)
}

/// Nominal sizes, the scales the built-in integrator controls its error on:
/// each deflection's own (its lash plus what 100 N·m deflects it), and 1 rad/s
/// for the speeds. A host's absolute tolerance (fmpy and most hosts take the
/// relative tolerance times the nominal) then fits both, and a speed of
/// hundreds of rad/s does not loosen the control of the bodies' relative motion.
pub fn nominals(params: &Params, x: &mut [f64]) {
    let driveline = crate::model::Driveline::new(params);
    for (i, v) in x.iter_mut().enumerate() {
        *v = driveline.error_scale(i);
    }
}

/// Event mode: every switching function that crossed switches its mode, each
/// at most once (a mode just entered may sit on its own switching surface, as
/// a slip that starts from zero relative speed), and a switch may make others
/// cross (a lash closing can make the clutch friction slip); impacts and
/// metrics see the event.
pub fn update_discrete_states(sim: &mut Simulation) -> EventUpdate {
    let (t, y) = (sim.solver.t, sim.solver.y);
    let pulse_turned = pulse_indicator(sim, None) < 0.0;
    let mut switched = [false; MAX_EVENTS];
    while let Some(index) = crossed(sim, &switched) {
        sim.plant.on_event(t, &y, index);
        sim.solver.stats.events += 1;
        switched[index] = true;
    }
    if switched.contains(&true) || pulse_turned {
        let dy = derivative(sim);
        sim.plant.on_step_with_derivative(t, &y, &dy);
        if pulse_turned {
            sim.plant.metrics.pulse_turned(t);
        }
        sim.solver.invalidate_derivative();
    }
    EventUpdate::default()
}

/// An accepted host step: impacts of the smoothed model and the clunk metrics
/// sample it. Asks for event mode if a switching function has crossed (for a
/// host that does not locate them).
pub fn completed_integrator_step(sim: &mut Simulation) -> bool {
    let (t, y) = (sim.solver.t, sim.solver.y);
    let dy = derivative(sim);
    sim.plant.on_step_with_derivative(t, &y, &dy);
    sim.solver.stats.accepted_steps += 1;
    crossed(sim, &[false; MAX_EVENTS]).is_some() || pulse_indicator(sim, Some(&dy)) < 0.0
}
