//! A running driveline: the model, its modes and inputs, the integrator, and
//! what is observed along the way. The FMI layer drives this; so can any Rust
//! program.

use crate::metrics::ClunkMetrics;
use crate::model::driveline::FINAL_DRIVE;
use crate::model::driveline::{Friction, N_STATES, SPEED};
use crate::model::lash::Contact;
use crate::model::layout::{
    CLUTCH, DIFFERENTIAL, DRAG_BODIES, ELEMENTS, ENGINE_TORQUE_BODY, N_BODIES, N_ELEMENTS, N_LASHES, ROAD_DRAG_BODY,
};
use crate::model::params::DampingModel;
use crate::model::{ContactModel, Driveline, Inputs, Loads, Modes, Params};
use crate::solver::{HybridSystem, Integrator, MAX_EVENTS, Method, SolverError, Stats};

/// Impacts seen on each lash: a closing of the contact on either flank.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ImpactCounts {
    pub count: [u32; N_LASHES],
}

/// The model with its discrete state, as the integrator sees it.
/// Why `solver.fixedStep` cannot run with these parameters, if it cannot: the
/// real-time mode steps the explicit RK methods at the fixed step, so that
/// step must be inside their stability limit on the stiffest mode.
pub fn fixed_step_problem(params: &Params) -> Option<String> {
    let h = params.fixed_step;
    if h == 0.0 {
        return None;
    }
    if params.solver_method == Method::Exact {
        return Some("solver.fixedStep needs solver.method 0 (RK4(3)) or 1 (Dormand-Prince 5(4))".into());
    }
    let limit = stability_step_limit(params);
    (h > limit).then(|| {
        format!(
            "solver.fixedStep = {h:e} s is beyond the stability limit {limit:.3e} s of solver.method {} on the stiffest mode",
            params.solver_method as i32
        )
    })
}

#[derive(Clone, Debug)]
pub struct Plant {
    pub driveline: Driveline,
    pub modes: Modes,
    pub inputs: Inputs,
    pub impacts: ImpactCounts,
    pub metrics: ClunkMetrics,
    /// Contact states after the last accepted step (smoothed model bookkeeping).
    last_contacts: [Contact; N_LASHES],
    /// Engine-referred differential speed per rad/s, in rpm.
    referred_rpm: f64,
    final_drive_radius: f64,
}

impl Plant {
    /// Lash `l` closed at `t` on `flank`; the final drive's impacts are the
    /// clunk metrics' too.
    fn impact(&mut self, l: usize, t: f64, flank: Contact) {
        self.impacts.count[l] += 1;
        if l == FINAL_DRIVE {
            self.metrics.impact(t, flank.as_i32() as i8);
        }
    }

    /// Rate of change of `|R_DF F_D|` at `y` moving along `dy` [N·m/s], from
    /// the load's own rate (analytic within the current modes, so it has no
    /// plateaus of exact zeros as a difference quotient has); at zero torque,
    /// the rate of its magnitude either way.
    pub fn pulse_torque_rate(&self, y: &[f64; N_STATES], dy: &[f64; N_STATES]) -> f64 {
        let torque = self.driveline.lash_load(FINAL_DRIVE, y, &self.modes);
        let rate = self.driveline.lash_load_rate(FINAL_DRIVE, y, dy, &self.modes) * self.final_drive_radius;
        if torque == 0.0 { rate.abs() } else { torque.signum() * rate }
    }

    /// Model Exchange's event indicators at `(t, y)`: the switching functions
    /// with the elements' hysteresis (see [`Driveline::indicators`]).
    pub fn indicators(&self, t: f64, y: &[f64; N_STATES], z: &mut [f64; MAX_EVENTS]) {
        self.driveline.indicators(t, y, &self.modes, &self.inputs, z);
    }

    /// Samples the clunk metrics at a step end. The final-drive load is the
    /// one the outputs report (`Loads::element`), so under element damping its
    /// contact damper is in Q3 as it is in `torque.finalDrive`.
    fn sample_metrics(&mut self, t: f64, y: &[f64; N_STATES], accel_differential: f64) {
        let speed = y[SPEED + DIFFERENTIAL] * self.referred_rpm;
        let torque = self.driveline.lash_load(FINAL_DRIVE, y, &self.modes) * self.final_drive_radius;
        self.metrics.sample(t, speed, accel_differential, torque);
    }
}

impl HybridSystem<N_STATES> for Plant {
    /// Inlined into the integrator's stages (with `rhs_and_events`): as a call,
    /// each of a step's four evaluations would make the step loop store and
    /// reload its live vector registers, all of which a call may clobber.
    #[inline(always)]
    fn rhs(&self, t: f64, y: &[f64; N_STATES], dy: &mut [f64; N_STATES]) {
        self.driveline.derivatives(t, y, &self.modes, &self.inputs, dy);
    }

    fn event_count(&self) -> usize {
        match self.driveline.contact_model() {
            ContactModel::Exact => Driveline::EVENT_COUNT,
            ContactModel::Smoothed => 0,
        }
    }

    fn events(&self, t: f64, y: &[f64; N_STATES], g: &mut [f64; MAX_EVENTS]) {
        self.driveline.switching(t, y, &self.modes, &self.inputs, g);
    }

    #[inline(always)]
    fn rhs_and_events(&self, t: f64, y: &[f64; N_STATES], dy: &mut [f64; N_STATES], g: &mut [f64; MAX_EVENTS]) {
        self.driveline.derivatives_and_switching(t, y, &self.modes, &self.inputs, dy, g);
    }

    fn expected_signs(&self, _t: f64, _y: &[f64; N_STATES], s: &mut [f64; MAX_EVENTS]) {
        self.driveline.expected_signs(&self.modes, s);
    }

    fn on_event(&mut self, t: f64, y: &[f64; N_STATES], index: usize) {
        if let Some(l) = self.driveline.switch(t, y, &mut self.modes, &self.inputs, index) {
            self.impact(l, t, self.modes.lash[l]);
        }
        self.last_contacts = self.driveline.contacts(y, &self.modes);
    }

    fn on_step_with_derivative(&mut self, t: f64, y: &[f64; N_STATES], dy: &[f64; N_STATES]) {
        if self.driveline.contact_model() == ContactModel::Smoothed {
            let (before, now) = (self.last_contacts, self.driveline.contacts(y, &self.modes));
            for (l, (&was, &is)) in before.iter().zip(&now).enumerate() {
                if is != Contact::Free && is != was {
                    self.impact(l, t, is);
                }
            }
            self.last_contacts = now;
        }
        self.sample_metrics(t, y, dy[SPEED + DIFFERENTIAL]);
    }

    /// The modes' key: each lash's contact, the clutch stage and the friction
    /// state (stick, or the slip's direction), which fix the linear part.
    fn linear_mode(&self) -> Option<u64> {
        if !self.driveline.is_piecewise_linear() {
            return None;
        }
        let m = &self.modes;
        let friction = match m.friction {
            Friction::Stick => 0,
            Friction::Slip { direction, .. } => 1 + u64::from(direction > 0),
        };
        let lashes = m.lash.iter().fold(0u64, |k, c| 3 * k + (c.as_i32() + 1) as u64);
        Some((lashes * 4 + m.stage as u64) * 3 + friction)
    }

    /// An open final-drive impact pulse is sampled every 1/16 of exact
    /// stepping's interval (about 4 µs, against a pulse of 100-200 µs), so
    /// its peak (Q3) and the speed change over it (Q1) are the pulse's.
    fn samples_per_interval(&self, t: f64) -> usize {
        if self.metrics.pulse_phase(t) == crate::metrics::PulsePhase::Closed { 1 } else { 16 }
    }

    fn linear_part(&self, y: &[f64; N_STATES], dy: &mut [f64; N_STATES], g: &mut [f64; MAX_EVENTS]) {
        let modes = match self.modes.friction {
            Friction::Slip { direction, .. } => Modes { friction: Friction::slip(direction, 0.0), ..self.modes },
            Friction::Stick => self.modes,
        };
        let inputs = Inputs::constant(0.0, 0.0);
        self.driveline.linear_derivatives(0.0, y, &modes, &inputs, dy);
        self.driveline.switching(0.0, y, &modes, &inputs, g);
    }

    #[inline]
    fn error_scale(&self, i: usize) -> f64 {
        self.driveline.error_scale(i)
    }

    #[inline]
    fn relative_weight(&self, i: usize) -> f64 {
        // Speeds are controlled absolutely: the vehicle's speed is no reason to
        // let the bodies' relative motion be less accurate.
        if i < SPEED { 1.0 } else { 0.0 }
    }
}

/// Largest step the explicit method takes: 97 % of its stability limit on the
/// stiffest mode of the linearised driveline (every contact closed, the
/// stiffest clutch stage), which has the modal damping ratio, and up to the
/// contact dampers' ratio more with them (the smallest limit over that range
/// of damping ratios). The error controller would find that limit by itself,
/// by overshooting it and rejecting the step about one time in twelve. Not set
/// for element dampers, whose modes' damping is not the parameter's.
pub fn stability_step_limit(params: &Params) -> f64 {
    if params.damping_model != DampingModel::ModalConstant {
        return f64::INFINITY;
    }
    let stiffest_clutch = params.clutch_k11.max(params.clutch_k12).max(params.clutch_k21).max(params.clutch_k22);
    let stiffest = Params { clutch_k21: stiffest_clutch, ..params.clone() };
    let omega_max = crate::linear::modes(&stiffest).omega[N_BODIES - 1];
    let method = params.solver_method;
    let (zeta, extra) = (params.damping_ratio, params.contact_damping_ratio);
    let radius = if extra > 0.0 {
        (0..=16).map(|i| method.stability_radius(zeta + extra * f64::from(i) / 16.0)).fold(f64::INFINITY, f64::min)
    } else {
        method.stability_radius(zeta)
    };
    let limit = 0.97 * radius / omega_max;
    if !(limit.is_finite() && limit > 0.0) {
        return f64::INFINITY;
    }
    if method == Method::Exact {
        // The sampling interval of exact stepping: that bound, shortened to
        // divide a millisecond, so that steps of a power of two intervals
        // meet communication points of whole (or half, quarter...) milliseconds.
        1e-3 / (1e-3 / limit).ceil()
    } else {
        limit
    }
}

#[derive(Clone, Debug)]
pub struct Simulation {
    pub plant: Plant,
    pub solver: Integrator<N_STATES>,
}

/// Everything a user can read off the driveline at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Observation {
    pub time: f64,
    /// Body speeds EF, C, IS, OSa, OSb, DF, WV [rad/s].
    pub speed: [f64; N_BODIES],
    pub loads: Loads,
    /// Rates of the deflection rates `loads.rates` [rad/s², or m/s² at a mesh].
    pub rate_derivatives: [f64; N_ELEMENTS],
    /// Deflection of each element (rad, or m at a mesh): across a lash, the
    /// relative displacement.
    pub deflection: [f64; N_ELEMENTS],
    /// Contact of each lash (IS, G, D, DS).
    pub contact: [Contact; N_LASHES],
    pub clutch_sticking: bool,
    pub impacts: ImpactCounts,
    pub metrics: ClunkMetrics,
    pub stats: Stats,
}

/// Everything needed to continue a simulation exactly, besides its parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct SimulationState {
    pub t: f64,
    pub y: [f64; N_STATES],
    /// Derivative at `(t, y)` if the integrator holds a valid one.
    pub k1: Option<[f64; N_STATES]>,
    pub h: f64,
    pub err_old: f64,
    pub stats: Stats,
    pub modes: Modes,
    pub inputs: Inputs,
    pub impacts: ImpactCounts,
    pub metrics: ClunkMetrics,
    pub last_contacts: [Contact; N_LASHES],
}

impl SimulationState {
    /// The integrator where the snapshot left it, with the given settings.
    fn integrator(&self, method: Method, rtol: f64, h_max: f64) -> Integrator<N_STATES> {
        let mut solver =
            Integrator::from_parts(method, self.t, self.y, self.k1, self.h, self.err_old, rtol, self.stats);
        solver.h_max = h_max;
        solver
    }
}

impl Plant {
    fn assemble(
        driveline: Driveline,
        params: &Params,
        modes: Modes,
        inputs: Inputs,
        impacts: ImpactCounts,
        metrics: ClunkMetrics,
        last_contacts: [Contact; N_LASHES],
    ) -> Plant {
        let referred_rpm = params.ratio_gear3() * params.ratio_final_drive() * 30.0 / std::f64::consts::PI;
        Plant {
            driveline,
            modes,
            inputs,
            impacts,
            metrics,
            last_contacts,
            referred_rpm,
            final_drive_radius: params.final_drive_radius_wheel,
        }
    }
}

impl Simulation {
    /// A simulation at `t0` in the consistent quasi-static state for `inputs`.
    pub fn new(params: &Params, t0: f64, inputs: Inputs) -> Self {
        let driveline = Driveline::new(params);
        let y0 = driveline.quasi_static_state(params.initial_engine_speed, t0, &inputs);
        let modes = driveline.initial_modes(t0, &y0, &inputs);
        let last_contacts = driveline.contacts(&y0, &modes);
        let metrics = ClunkMetrics::new(params.clunk_window_start, params.clunk_impact_window);
        let plant = Plant::assemble(driveline, params, modes, inputs, ImpactCounts::default(), metrics, last_contacts);
        let mut solver = Integrator::new(params.solver_method, t0, y0, params.tolerance);
        solver.h_max = stability_step_limit(params);
        solver.fixed_step = params.fixed_step;
        Simulation { plant, solver }
    }

    pub fn time(&self) -> f64 {
        self.solver.t
    }

    pub fn state(&self) -> &[f64; N_STATES] {
        &self.solver.y
    }

    pub fn stats(&self) -> Stats {
        self.solver.stats
    }

    /// New input values (and rates) from now on. A change invalidates the
    /// integrator's last derivative; constant inputs set again cost nothing.
    pub fn set_inputs(&mut self, inputs: Inputs) {
        let old = &self.plant.inputs;
        let constant_and_unchanged = inputs.engine_torque_rate == 0.0
            && inputs.road_drag_rate == 0.0
            && old.engine_torque_rate == 0.0
            && old.road_drag_rate == 0.0
            && inputs.engine_torque == old.engine_torque
            && inputs.road_drag == old.road_drag;
        if !constant_and_unchanged && inputs != *old {
            self.plant.inputs = inputs;
            self.solver.invalidate_derivative();
            if self.plant.driveline.contact_model() == ContactModel::Exact {
                let (t, y) = (self.solver.t, self.solver.y);
                self.plant.driveline.resolve_friction(t, &y, &mut self.plant.modes, &self.plant.inputs);
            }
        }
    }

    pub fn advance_to(&mut self, t_end: f64) -> Result<(), SolverError> {
        self.solver.advance(&mut self.plant, t_end)
    }

    pub fn observe(&self) -> Observation {
        let (t, y) = (self.solver.t, &self.solver.y);
        let d = &self.plant.driveline;
        let loads = d.evaluate(t, y, &self.plant.modes, &self.plant.inputs);
        Observation {
            time: t,
            speed: std::array::from_fn(|i| y[SPEED + i]),
            rate_derivatives: d.deflection_rates(&loads.accel),
            loads,
            deflection: std::array::from_fn(|e| y[e]),
            contact: d.contacts(y, &self.plant.modes),
            clutch_sticking: self.plant.modes.friction == Friction::Stick,
            impacts: self.plant.impacts,
            metrics: self.plant.metrics,
            stats: self.solver.stats,
        }
    }

    /// Kinetic energy of the bodies plus elastic energy of the exact laws [J].
    pub fn stored_energy(&self) -> f64 {
        let d = &self.plant.driveline;
        d.kinetic_energy(self.state()) + d.elastic_energy(self.state())
    }

    /// Net power into the stored energy [W]: the engine's, minus what the
    /// transaxle drag, road load, viscous damping and clutch friction take.
    /// Its integral over a run is the change of `stored_energy` (energy audit).
    pub fn net_power(&self) -> f64 {
        let o = self.observe();
        let w = o.speed;
        let clutch = ELEMENTS[CLUTCH];
        let drag: f64 = DRAG_BODIES.iter().zip(o.loads.drag).map(|(&b, d)| d * w[b]).sum();
        o.loads.engine_torque * w[ENGINE_TORQUE_BODY]
            - drag
            - o.loads.road * w[ROAD_DRAG_BODY]
            - o.loads.clutch_friction * (w[clutch.driving] - w[clutch.driven])
            - self.plant.driveline.damping_power(self.state(), &self.plant.modes)
    }

    pub fn snapshot(&self) -> SimulationState {
        let (t, y, h, err_old, stats, k1) = self.solver.parts();
        SimulationState {
            t,
            y: *y,
            k1,
            h,
            err_old,
            stats,
            modes: self.plant.modes,
            inputs: self.plant.inputs,
            impacts: self.plant.impacts,
            metrics: self.plant.metrics,
            last_contacts: self.plant.last_contacts,
        }
    }

    /// Rebuilds a simulation from parameters and a snapshot taken with them.
    pub fn restore(params: &Params, s: &SimulationState) -> Self {
        let driveline = Driveline::new(params);
        let plant = Plant::assemble(driveline, params, s.modes, s.inputs, s.impacts, s.metrics, s.last_contacts);
        let mut solver = s.integrator(params.solver_method, params.tolerance, stability_step_limit(params));
        solver.fixed_step = params.fixed_step;
        Simulation { plant, solver }
    }

    /// This simulation moved back to a snapshot taken with the parameters it
    /// was built with: the same as `restore` with them, without rebuilding the
    /// model laws and the step limit (most of a restore's time).
    pub fn rewind(&mut self, s: &SimulationState) {
        let plant = &mut self.plant;
        (plant.modes, plant.inputs, plant.impacts, plant.metrics, plant.last_contacts) =
            (s.modes, s.inputs, s.impacts, s.metrics, s.last_contacts);
        let mut solver = s.integrator(self.solver.method, self.solver.rtol, self.solver.h_max);
        solver.fixed_step = self.solver.fixed_step;
        solver.adopt_cache(&mut self.solver);
        self.solver = solver;
    }

    /// A tunable parameter changed: rebuild the model laws, keep the state.
    pub fn retune(&mut self, params: &Params) {
        self.plant.driveline = self.plant.driveline.retuned(params);
        self.plant.metrics.window_start = params.clunk_window_start;
        self.solver.invalidate_derivative();
    }
}

#[cfg(test)]
mod tests;
