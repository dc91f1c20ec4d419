//! DrivelineClunk under Model Exchange: the host integrates 13 continuous
//! states in relative coordinates ([`RATE`]); the FMU gives derivatives in the current discrete modes and the
//! exact contact model's switching functions as event indicators, and updates
//! the modes (lash contacts, clutch stage, stick/slip) in event mode. Between
//! events the modes are frozen, as they are between the located events of the
//! Co-Simulation integrator, so a host that locates the zero crossings follows
//! the same trajectory.
//!
//! Two rules make the events independent of how a host locates them:
//! - as FMI 2.0 says, an indicator at exactly zero is on the `z ≤ 0` side: a
//!   mode expecting `z > 0` switches there ([`on_expected_side`]);
//! - a mode entered at a surface starts with its indicator off it: the
//!   indicators carry the elements' hysteresis (`Driveline::indicators`), so
//!   a host that restarts its integrator there (and CVODE, which ignores a
//!   root function that is zero at its start) still sees the next crossing.

use clunk_fmi2::EventUpdate;

use crate::metrics::PulsePhase;
use crate::model::driveline::{N_STATES, SPEED};
use crate::model::layout::{N_ELEMENTS, WHEELS};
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
/// `|R_DF F_D|` (it reaches zero at the first maximum); while it falls, minus
/// that rate (it reaches zero where the contact holds and the torque turns up
/// again); 1 with no pulse open. The pulse turns where it is `≤ 0`.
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

/// The states a host integrates are the driveline's in relative coordinates:
/// the six element deflections, their six rates from `RATE` on, and the wheel
/// speed last. A host controls each state's error relatively; on the body
/// speeds themselves (50–300 rad/s) a relative tolerance of 1e-4 allows errors
/// of the size of the relative motion an impact is made of (fmusim's default:
/// Q1–Q3 3–10 % off). The deflection rates are that motion, so the same
/// tolerance controls it to its own size.
pub const RATE: usize = N_ELEMENTS;
pub const WHEEL_SPEED: usize = 2 * N_ELEMENTS;
const _: () = assert!(WHEEL_SPEED + 1 == N_STATES && SPEED == RATE);

pub fn continuous_states(sim: &Simulation, x: &mut [f64]) {
    let y = sim.state();
    x[..RATE].copy_from_slice(&y[..SPEED]);
    x[RATE..WHEEL_SPEED].copy_from_slice(&sim.plant.driveline.deflection_rates(&y[SPEED..]));
    x[WHEEL_SPEED] = y[SPEED + WHEELS];
}

pub fn set_continuous_states(sim: &mut Simulation, x: &[f64]) {
    let speeds = sim.plant.driveline.speeds_from_rates(&x[RATE..WHEEL_SPEED], x[WHEEL_SPEED]);
    let y = &mut sim.solver.y;
    y[..SPEED].copy_from_slice(&x[..RATE]);
    y[SPEED..].copy_from_slice(&speeds);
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
    let dy = derivative(sim);
    dx[..RATE].copy_from_slice(&dy[..SPEED]);
    dx[RATE..WHEEL_SPEED].copy_from_slice(&sim.plant.driveline.deflection_rates(&dy[SPEED..]));
    dx[WHEEL_SPEED] = dy[SPEED + WHEELS];
    sim.solver.stats.rhs_evaluations += 1;
}

/// Whether indicator value `z` is on the side sign `s` says, with FMI 2.0's
/// rule that `z = 0` belongs to `z ≤ 0`.
pub fn on_expected_side(z: f64, s: f64) -> bool {
    if s > 0.0 { z > 0.0 } else { z <= 0.0 }
}

/// The indicators of the modes, and the sign each must have in the current modes.
fn mode_indicators(sim: &Simulation) -> ([f64; MAX_EVENTS], [f64; MAX_EVENTS], usize) {
    let (t, y) = (sim.solver.t, &sim.solver.y);
    let (mut z, mut s) = ([1.0; MAX_EVENTS], [1.0; MAX_EVENTS]);
    let n = sim.plant.event_count();
    if n > 0 {
        sim.plant.indicators(t, y, &mut z);
        sim.plant.expected_signs(t, y, &mut s);
    }
    (z, s, n)
}

/// The smoothed contact model has no switching functions; their indicators
/// stay at 1 and never cross. The impact pulse's is there in both models.
pub fn event_indicators(sim: &mut Simulation, z: &mut [f64]) {
    let (modes, _, n) = mode_indicators(sim);
    z.fill(1.0);
    z[..n].copy_from_slice(&modes[..n]);
    z[PULSE_INDICATOR] = pulse_indicator(sim, None);
}

/// The first mode indicator on the other side from its mode's, among those
/// not yet switched at this event.
fn crossed(sim: &Simulation, switched: &[bool; MAX_EVENTS]) -> Option<usize> {
    let (z, s, n) = mode_indicators(sim);
    (0..n).find(|&i| !switched[i] && !on_expected_side(z[i], s[i]))
}

/// Nominal sizes: each deflection's own scale (its lash plus what 100 N·m
/// deflects it), each rate's at 1 rad/s of the element's driving body, and
/// 1 rad/s for the wheel speed. A host's absolute tolerance (fmpy, fmusim and
/// most hosts take the relative tolerance times the nominal) then fits each.
pub fn nominals(params: &Params, x: &mut [f64]) {
    let driveline = Driveline::new(params);
    for (i, v) in x[..RATE].iter_mut().enumerate() {
        *v = driveline.error_scale(i);
    }
    for (e, v) in x[RATE..WHEEL_SPEED].iter_mut().enumerate() {
        *v = driveline.rate_scale(e);
    }
    x[WHEEL_SPEED] = driveline.error_scale(SPEED + WHEELS);
}

/// Event mode: every switching function that crossed switches its mode, each
/// at most once (a mode just entered may sit on its own switching surface, as
/// a slip that starts from zero relative speed), and a switch may make others
/// cross (a lash closing can make the clutch friction slip); impacts and
/// metrics see the event. Every event update reports changed continuous
/// states (their values are the same): the flag on which a host
/// re-initialises its integrator, and fmusim does only then. A mode switch
/// makes the derivatives jump; at an input event the inputs may have turned
/// (a ramp's start), which the FMU cannot tell from a value. A restart costs a
/// few small steps; history carried across the input ramps' corners cost a
/// host restarting only at mode switches 9 % of Q3 in tip-out B at rtol 1e-6,
/// 43 % in tip-in B at 1e-5 (tests/python/test_strict_hosts.py).
pub fn update_discrete_states(sim: &mut Simulation) -> EventUpdate {
    let (t, y) = (sim.solver.t, sim.solver.y);
    let pulse_turned = !on_expected_side(pulse_indicator(sim, None), 1.0);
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
    EventUpdate { values_of_continuous_states_changed: true, ..EventUpdate::default() }
}

/// An accepted host step: impacts of the smoothed model and the clunk metrics
/// sample it. Asks for event mode if a switching function has crossed (for a
/// host that does not locate them).
pub fn completed_integrator_step(sim: &mut Simulation) -> bool {
    let (t, y) = (sim.solver.t, sim.solver.y);
    let dy = derivative(sim);
    sim.plant.on_step_with_derivative(t, &y, &dy);
    sim.solver.stats.accepted_steps += 1;
    crossed(sim, &[false; MAX_EVENTS]).is_some() || !on_expected_side(pulse_indicator(sim, Some(&dy)), 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::clutch::{STAGE_HYSTERESIS, Stage};
    use crate::model::driveline::{CLUTCH_EVENTS, FINAL_DRIVE};
    use crate::model::lash::{Contact, FLANK_HYSTERESIS};
    use crate::model::layout::{CLUTCH, LASH_ELEMENTS};
    use crate::model::{Inputs, Params};

    #[test]
    fn zero_is_on_the_non_positive_side() {
        assert!(!on_expected_side(0.0, 1.0) && !on_expected_side(-0.0, 1.0));
        assert!(on_expected_side(0.0, -1.0) && on_expected_side(-0.0, -1.0));
        assert!(on_expected_side(f64::MIN_POSITIVE, 1.0) && !on_expected_side(f64::MIN_POSITIVE, -1.0));
        assert!(!on_expected_side(-f64::MIN_POSITIVE, 1.0) && on_expected_side(-f64::MIN_POSITIVE, -1.0));
    }

    /// Puts the driveline at state `y` in its own coordinates (body speeds).
    fn place(sim: &mut Simulation, y: &[f64; N_STATES]) {
        sim.solver.y = *y;
        sim.solver.invalidate_derivative();
    }

    /// The host's states are the deflections, their rates and the wheel
    /// speed; set back, they give the driveline's state; their derivatives
    /// are the rates and the rates' rates.
    #[test]
    fn the_host_integrates_relative_coordinates() {
        let p = Params::default();
        let mut sim = Simulation::new(&p, 0.0, Inputs::constant(80.0, 0.0));
        let mut y = sim.solver.y;
        for (i, v) in y.iter_mut().enumerate() {
            *v += 1e-4 * (i as f64 - 6.0); // off the rigid start, so every rate is non-zero
        }
        place(&mut sim, &y);
        let d = sim.plant.driveline.clone();
        let mut x = [0.0; N_STATES];
        continuous_states(&sim, &mut x);
        assert_eq!(x[..RATE], y[..SPEED]);
        assert_eq!(x[RATE..WHEEL_SPEED], d.deflection_rates(&y[SPEED..]));
        assert_eq!(x[WHEEL_SPEED], y[SPEED + WHEELS]);
        let (mut dx, dy) = ([0.0; N_STATES], derivative(&sim));
        derivatives(&mut sim, &mut dx);
        assert_eq!(dx[..RATE], x[RATE..WHEEL_SPEED], "a deflection's derivative is its rate, a state");
        assert_eq!(dx[RATE..WHEEL_SPEED], d.deflection_rates(&dy[SPEED..]));
        set_continuous_states(&mut sim, &x);
        for (i, (back, want)) in sim.solver.y.iter().zip(&y).enumerate() {
            // The speeds come back through the chain's ratios: a few roundings.
            assert!((back - want).abs() <= 1e-12 * want.abs().max(1.0), "state {i}: {back} against {want}");
        }
        let mut n = [0.0; N_STATES];
        nominals(&p, &mut n);
        assert!(n.iter().all(|v| v.is_finite() && *v > 0.0));
        assert_eq!(n[RATE + CLUTCH], 1.0, "a coaxial element's rate at 1 rad/s");
        assert_eq!(n[RATE + LASH_ELEMENTS[FINAL_DRIVE]], p.final_drive_radius_pinion, "a mesh's, in m/s");
    }

    fn indicators(sim: &mut Simulation) -> [f64; EVENT_INDICATORS] {
        let mut z = [0.0; EVENT_INDICATORS];
        event_indicators(sim, &mut z);
        z
    }

    /// A host that lands exactly on a root: the clutch in its positive first
    /// stage at the deflection where that stage's indicator is exactly 0.
    #[test]
    fn an_indicator_exactly_at_zero_switches_its_mode() {
        let p = Params::default();
        let mut sim = Simulation::new(&p, 0.0, Inputs::constant(0.0, 0.0));
        let boundary = CLUTCH_EVENTS + 1;
        let offset = STAGE_HYSTERESIS * p.clutch_phi11.min(-p.clutch_phi12);
        sim.plant.modes.stage = Stage::PositiveFirst;
        let mut y = sim.solver.y;
        y[CLUTCH] = -offset;
        place(&mut sim, &y);
        assert_eq!(indicators(&mut sim)[boundary], 0.0);
        assert!(completed_integrator_step(&mut sim), "the step check sees the event at zero");
        let update = update_discrete_states(&mut sim);
        assert_eq!(sim.plant.modes.stage, Stage::NegativeFirst);
        assert!(update.values_of_continuous_states_changed, "a restart is asked for");
        // The stage entered starts 2 offsets inside itself.
        assert_eq!(indicators(&mut sim)[boundary], -2.0 * offset);
        // Nothing more to switch: a second update leaves the modes.
        let modes = sim.plant.modes;
        update_discrete_states(&mut sim);
        assert_eq!(sim.plant.modes, modes);
    }

    /// A final drive opening at its flank: the host stops at the first point
    /// where the drive flank's indicator is not positive; the free flight
    /// starts with its re-closing indicator strictly negative.
    #[test]
    fn a_lash_opened_at_its_flank_restarts_off_it() {
        let p = Params::default();
        let mut sim = Simulation::new(&p, 0.0, Inputs::constant(80.0, 0.0));
        assert_eq!(sim.plant.modes.lash[FINAL_DRIVE], Contact::Drive);
        let (upper, e) = (2 * FINAL_DRIVE, LASH_ELEMENTS[FINAL_DRIVE]);
        let offset = FLANK_HYSTERESIS * p.final_drive_backlash;
        // Bisection in the deflection to the first float with the indicator <= 0.
        let mut y = sim.solver.y;
        let (mut inside, mut beyond) = (p.final_drive_backlash * 2.0, 0.0);
        for _ in 0..200 {
            let mid = 0.5 * (inside + beyond);
            if mid == inside || mid == beyond {
                break;
            }
            y[e] = mid;
            place(&mut sim, &y);
            if indicators(&mut sim)[upper] > 0.0 { inside = mid } else { beyond = mid }
        }
        y[e] = beyond;
        place(&mut sim, &y);
        assert!(indicators(&mut sim)[upper] <= 0.0);
        assert!(update_discrete_states(&mut sim).values_of_continuous_states_changed);
        assert_eq!(sim.plant.modes.lash[FINAL_DRIVE], Contact::Free);
        let z = indicators(&mut sim)[upper];
        assert!(z < -1.99 * offset, "the re-closing indicator starts at {z}, not below -2 offsets");
        // Moved back beyond the flank and its offset, the contact closes again.
        y[e] = p.final_drive_backlash + 3.0 * offset;
        place(&mut sim, &y);
        assert!(indicators(&mut sim)[upper] > 0.0);
        update_discrete_states(&mut sim);
        assert_eq!(sim.plant.modes.lash[FINAL_DRIVE], Contact::Drive);
    }
}
