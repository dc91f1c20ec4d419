//! The 7-DOF non-linear driveline (docs/model.md §2–7): bodies and elements
//! composed into equations of motion. The elements' laws, modes and switching
//! are theirs; this module adds the bodies' inertias, the external loads and
//! the modal damping, and routes each element's load to the bodies it joins.
//!
//! State (13): the six element deflections `d_C, d_IS, x_G, d_OS, x_D, d_DS`
//! (rad, rad, m, rad, m, rad) and the seven body speeds `w_EF … w_WV` (rad/s).
//! Absolute angles never enter the dynamics; carrying deflections keeps the
//! error control meaningful on lash-sized quantities for any length of run.

use super::clutch::{ClutchDamper, Stage};
use super::drag::TransaxleDrag;
use super::elements::Elements;
use super::lash::Contact;
use super::layout::{
    Arms, CLUTCH, DRAG_BODIES, ELEMENTS, ENGINE, ENGINE_TORQUE_BODY, LASH_ELEMENTS, N_DRAGS, N_ELEMENTS,
    ROAD_DRAG_BODY, SHAFT_ELEMENTS, WHEELS,
};
use super::params::{ContactModel, DampingModel, Params};
use super::road_load::{Road, RoadLoad};
use crate::linear;

pub use super::clutch::Friction;
pub use super::layout::{
    DRIVE_SHAFT, FINAL_DRIVE, GEAR3, INPUT_SPLINE, LASH_NAMES, N_BODIES, N_LASHES, N_STATES, SPEED,
};

/// Discrete modes of the exact model (fixed between located events).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Modes {
    pub lash: [Contact; N_LASHES],
    pub stage: Stage,
    pub friction: Friction,
}

/// Inputs, linear in time from `reference_time` (FMI input derivatives).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inputs {
    pub engine_torque: f64,
    pub engine_torque_rate: f64,
    pub road_drag: f64,
    pub road_drag_rate: f64,
    pub reference_time: f64,
}

impl Inputs {
    pub fn constant(engine_torque: f64, road_drag: f64) -> Self {
        Inputs { engine_torque, engine_torque_rate: 0.0, road_drag, road_drag_rate: 0.0, reference_time: 0.0 }
    }
    #[inline]
    pub fn engine_torque_at(&self, t: f64) -> f64 {
        self.engine_torque + self.engine_torque_rate * (t - self.reference_time)
    }
    #[inline]
    pub fn road_drag_at(&self, t: f64) -> f64 {
        self.road_drag + self.road_drag_rate * (t - self.reference_time)
    }
}

/// Every load in the driveline at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Loads {
    pub engine_torque: f64,
    /// Clutch elastic torque T_S and friction torque T_H (both act on the hub).
    pub clutch_elastic: f64,
    pub clutch_friction: f64,
    /// Interfacial load of each element: T_C, T_IS, F_G, T_OS, F_D, T_DS
    /// (element dampers included when they are the damping model).
    pub element: [f64; N_ELEMENTS],
    /// Transaxle drags T_D1 (IS), T_D2 (OSb), T_D3 (DF).
    pub drag: [f64; N_DRAGS],
    /// Road load at the wheels T_D4, including the `roadDragTorque` input.
    pub road: f64,
    /// Body accelerations [rad/s²].
    pub accel: [f64; N_BODIES],
    /// Rates of the six deflections (rad/s or m/s).
    pub rates: [f64; N_ELEMENTS],
}

impl Loads {
    /// The state derivative these loads give: deflection rates, then body
    /// accelerations.
    #[inline(always)]
    pub fn write_derivatives(&self, dy: &mut [f64; N_STATES]) {
        dy[..SPEED].copy_from_slice(&self.rates);
        dy[SPEED..].copy_from_slice(&self.accel);
    }
}

/// First switching function of the clutch; the lashes' come before it.
pub const CLUTCH_EVENTS: usize = N_LASHES * super::lash::Lash::EVENT_COUNT;

/// Rows of the padded damping matrix: the bodies rounded up to whole lanes of
/// four, so a body added to the layout is never left out of the product.
const DAMPING_ROWS: usize = N_BODIES.next_multiple_of(4);

#[derive(Clone, Debug)]
pub struct Driveline {
    pub params: Params,
    inertia: [f64; N_BODIES],
    inv_inertia: [f64; N_BODIES],
    pub elements: Elements,
    /// The elements' kinematics, in element order.
    arms: [Arms; N_ELEMENTS],
    drag: TransaxleDrag,
    /// Reference drags times the oil-temperature factor (constant between retunes).
    drag_reference: [f64; N_DRAGS],
    road: RoadLoad,
    /// Constant modal damping matrix by columns, padded to `DAMPING_ROWS` so
    /// the product with the speeds runs in whole SIMD lanes (zero for element damping).
    damping: [[f64; DAMPING_ROWS]; N_BODIES],
    /// Whether element dampers act: they are the damping model, or the lashes
    /// have contact dampers on top of the modal matrix.
    element_dampers: bool,
    model: ContactModel,
    sigma: f64,
    friction_velocity_scale: f64,
    error_scale: [f64; N_STATES],
}

impl Driveline {
    pub fn new(p: &Params) -> Self {
        Self::build(p, None)
    }

    /// The driveline under new parameters, keeping what they leave unchanged:
    /// a tunable parameter (grade, brake, oil temperature) set mid-run does not
    /// solve the eigenproblem of the modal damping again.
    pub fn retuned(&self, p: &Params) -> Self {
        if Self::only_road_and_oil_differ(&self.params, p) {
            let mut d = self.clone();
            d.set_road_and_oil(p);
            d.params = p.clone();
            return d;
        }
        Self::build(p, Some(self))
    }

    /// The parameters differ at most in those that only the road load and the
    /// drag's temperature factor read: the tunable grade, brake and oil temperature.
    fn only_road_and_oil_differ(old: &Params, new: &Params) -> bool {
        let same_otherwise = Params {
            road_grade: new.road_grade,
            brake_torque: new.brake_torque,
            oil_temperature: new.oil_temperature,
            ..old.clone()
        };
        same_otherwise == *new
    }

    /// The road load and the drags' reference values for `p`.
    fn set_road_and_oil(&mut self, p: &Params) {
        self.drag_reference = Self::drag_reference(&self.drag, p);
        self.road = Self::road_load(p);
    }

    /// Reference drags times the oil-temperature factor.
    fn drag_reference(drag: &TransaxleDrag, p: &Params) -> [f64; N_DRAGS] {
        let oil = drag.temperature_factor(p.oil_temperature);
        [p.drag_input_shaft * oil, p.drag_output_shaft * oil, p.drag_differential * oil]
    }

    fn road_load(p: &Params) -> RoadLoad {
        RoadLoad::new(&Road {
            enabled: p.road_load_enabled,
            mass: p.vehicle_mass,
            tyre_radius: p.tyre_radius,
            rolling_coefficient: p.rolling_coefficient,
            drag_area: p.drag_area,
            air_density: p.air_density,
            grade: p.road_grade,
            brake_torque: p.brake_torque,
        })
    }

    fn build(p: &Params, previous: Option<&Driveline>) -> Self {
        let inertia = p.inertias();
        let mut elements = Elements::new(p);
        let mut damping = [[0.0; DAMPING_ROWS]; N_BODIES];
        // Element dampers: a ratio of critical for the element's own two-body
        // oscillator, c = 2 zeta sqrt(k m_e), 1/m_e = sum a_i² / I_i along its
        // coordinate. The model's ratio for every element under element
        // damping; the contact ratio is added on the lashes under either model.
        let rows = linear::element_rows(p);
        let element_ratio = |e: usize| {
            let own = if p.damping_model == DampingModel::ElementContact { p.damping_ratio } else { 0.0 };
            own + if LASH_ELEMENTS.contains(&e) { p.contact_damping_ratio } else { 0.0 }
        };
        let element_dampers = (0..N_ELEMENTS).any(|e| element_ratio(e) > 0.0);
        let same_modal_damping = |d: &&Driveline| {
            d.params.damping_model == p.damping_model
                && d.params.damping_ratio == p.damping_ratio
                && linear::same_modes(&d.params, p)
        };
        if let Some(d) = previous.filter(same_modal_damping) {
            damping = d.damping;
        } else if p.damping_model == DampingModel::ModalConstant {
            let c = linear::modal_damping(p, p.damping_ratio);
            for (j, column) in damping.iter_mut().enumerate() {
                for (i, v) in column.iter_mut().take(N_BODIES).enumerate() {
                    *v = c[(i, j)];
                }
            }
        }
        if element_dampers || p.damping_model == DampingModel::ElementContact {
            let c: [f64; N_ELEMENTS] = std::array::from_fn(|e| {
                let (k, a) = &rows[e];
                let inv_m: f64 = (0..N_BODIES).map(|i| a[i] * a[i] / inertia[i]).sum();
                2.0 * element_ratio(e) * (k / inv_m).sqrt()
            });
            elements.set_damping(c);
        }
        let drag = TransaxleDrag {
            reference_temperature: p.drag_reference_temperature,
            temperature_coefficient: p.drag_temperature_coefficient,
            reference_speed: p.drag_reference_speed,
            a1: p.drag_a1,
            a2: p.drag_a2,
            a3: p.drag_a3,
        };
        // Deflections against their elements' scales, speeds absolutely.
        let mut error_scale = [1.0; N_STATES];
        error_scale[..SPEED].copy_from_slice(&Elements::deflection_scales(p));
        let arms = elements.arms();
        debug_assert!(
            ELEMENTS.iter().zip(&arms).all(|(j, a)| j.mesh || *a == Arms::COAXIAL),
            "coaxial elements have arms 1"
        );
        Driveline {
            params: p.clone(),
            inertia,
            inv_inertia: inertia.map(|i| 1.0 / i),
            arms,
            elements,
            drag_reference: Self::drag_reference(&drag, p),
            drag,
            road: Self::road_load(p),
            damping,
            element_dampers: element_dampers || p.damping_model == DampingModel::ElementContact,
            model: p.contact_model,
            sigma: p.smoothing_sigma,
            friction_velocity_scale: p.friction_velocity_scale,
            error_scale,
        }
    }

    pub fn contact_model(&self) -> ContactModel {
        self.model
    }

    pub fn error_scale(&self, i: usize) -> f64 {
        self.error_scale[i]
    }

    pub fn clutch(&self) -> &ClutchDamper {
        &self.elements.clutch
    }

    /// Rate of element `e`'s deflection from the body speeds.
    #[inline(always)]
    fn deflection_rate(&self, e: usize, w: &[f64]) -> f64 {
        let joint = ELEMENTS[e];
        if joint.mesh {
            self.arms[e].rate(w[joint.driving], w[joint.driven])
        } else {
            w[joint.driving] - w[joint.driven]
        }
    }

    /// Rates of the six deflections from the body speeds; from the body
    /// accelerations, the rates' own rates.
    pub fn deflection_rates(&self, w: &[f64]) -> [f64; N_ELEMENTS] {
        std::array::from_fn(|e| self.deflection_rate(e, w))
    }

    /// The body speeds that give these deflection rates at this wheel speed:
    /// the chain walked back from the wheels (the inverse of `deflection_rates`).
    pub fn speeds_from_rates(&self, rates: &[f64], wheels: f64) -> [f64; N_BODIES] {
        let mut w = [0.0; N_BODIES];
        w[WHEELS] = wheels;
        for e in (0..N_ELEMENTS).rev() {
            let (joint, arms) = (ELEMENTS[e], self.arms[e]);
            w[joint.driving] = if joint.mesh {
                (rates[e] + arms.driven * w[joint.driven]) / arms.driving
            } else {
                rates[e] + w[joint.driven]
            };
        }
        w
    }

    /// The rate of element `e`'s deflection when its driving body turns at
    /// 1 rad/s against a still driven body (rad/s, or m/s at a mesh): the scale
    /// of the relative motion its impacts are made of.
    pub fn rate_scale(&self, e: usize) -> f64 {
        self.arms[e].driving
    }

    /// Element `e`'s load as torques on its driving and driven bodies.
    #[inline(always)]
    fn body_torques(&self, e: usize, load: f64) -> (f64, f64) {
        if ELEMENTS[e].mesh { (self.arms[e].driving * load, self.arms[e].driven * load) } else { (load, load) }
    }

    /// Relative speed across the clutch, `w_EF − w_C`.
    #[inline(always)]
    fn clutch_slip_speed(y: &[f64; N_STATES]) -> f64 {
        y[SPEED + ELEMENTS[CLUTCH].driving] - y[SPEED + ELEMENTS[CLUTCH].driven]
    }

    /// Interfacial load of lash `l` at `y` in `modes`: the value `evaluate`
    /// reports among the element loads, computed by the same function.
    #[inline(always)]
    pub fn lash_load(&self, l: usize, y: &[f64; N_STATES], modes: &Modes) -> f64 {
        if self.element_dampers {
            let v = self.deflection_rate(LASH_ELEMENTS[l], &y[SPEED..]);
            self.lash_load_at::<true>(l, y, v, modes)
        } else {
            // undamped, the law does not depend on the rate
            self.lash_load_at::<false>(l, y, 0.0, modes)
        }
    }

    /// Rate of lash `l`'s interfacial load at `y` moving along `dy`, in `modes`
    /// (see [`Lash::load_rate`](super::lash::Lash::load_rate)).
    pub fn lash_load_rate(&self, l: usize, y: &[f64; N_STATES], dy: &[f64; N_STATES], modes: &Modes) -> f64 {
        let (e, lash) = (LASH_ELEMENTS[l], &self.elements.lashes[l]);
        let v = self.deflection_rate(e, &y[SPEED..]);
        let accel = self.deflection_rate(e, &dy[SPEED..]);
        // Without element dampers the lashes' damping is zero (`Driveline::new`).
        lash.load_rate(self.model, y[e], v, accel, modes.lash[l], self.sigma)
    }

    /// Lash `l`'s load at deflection rate `v`, with its contact damper if `DAMPED`.
    #[inline(always)]
    fn lash_load_at<const DAMPED: bool>(&self, l: usize, y: &[f64; N_STATES], v: f64, modes: &Modes) -> f64 {
        let (e, lash, contact) = (LASH_ELEMENTS[l], &self.elements.lashes[l], modes.lash[l]);
        let elastic = lash.elastic_load(self.model, y[e], contact, self.sigma);
        if DAMPED { elastic + lash.damper(self.model, elastic, y[e], v, self.sigma) } else { elastic }
    }

    /// Every element's load but the clutch friction, with the element dampers
    /// if `DAMPED` (a constant, so the choice is made once per evaluation).
    #[inline(always)]
    fn element_loads<const DAMPED: bool>(
        &self,
        y: &[f64; N_STATES],
        rates: &[f64; N_ELEMENTS],
        clutch_elastic: f64,
        modes: &Modes,
    ) -> [f64; N_ELEMENTS] {
        let el = &self.elements;
        let mut element = [0.0; N_ELEMENTS];
        element[CLUTCH] = clutch_elastic;
        for (s, &e) in SHAFT_ELEMENTS.iter().enumerate() {
            element[e] = el.shafts[s].elastic(y[e]);
        }
        if DAMPED {
            element[CLUTCH] += el.clutch.damper(rates[CLUTCH]);
            for (s, &e) in SHAFT_ELEMENTS.iter().enumerate() {
                element[e] += el.shafts[s].damper(rates[e]);
            }
        }
        for (l, &e) in LASH_ELEMENTS.iter().enumerate() {
            element[e] = self.lash_load_at::<DAMPED>(l, y, rates[e], modes);
        }
        element
    }

    /// External torques on the bodies: transaxle drags and road load.
    #[inline(always)]
    fn external_loads(&self, t: f64, w: &[f64], inputs: &Inputs) -> ([f64; N_DRAGS], f64) {
        let factor = self.drag.speed_factor(w[ENGINE]);
        let drag = std::array::from_fn(|i| TransaxleDrag::torque(self.drag_reference[i], factor, w[DRAG_BODIES[i]]));
        (drag, self.road.torque(w[ROAD_DRAG_BODY]) + inputs.road_drag_at(t))
    }

    /// All loads and accelerations at `(t, y)` in `modes`.
    #[inline(always)]
    pub fn evaluate(&self, t: f64, y: &[f64; N_STATES], modes: &Modes, inputs: &Inputs) -> Loads {
        let w = &y[SPEED..];
        let rates: [f64; N_ELEMENTS] = std::array::from_fn(|e| self.deflection_rate(e, w));
        let el = &self.elements;
        let clutch_elastic = match self.model {
            ContactModel::Exact => el.clutch.elastic_in(y[CLUTCH], modes.stage),
            ContactModel::Smoothed => el.clutch.elastic_smoothed(y[CLUTCH], self.sigma),
        };
        let mut element = if self.element_dampers {
            self.element_loads::<true>(y, &rates, clutch_elastic, modes)
        } else {
            self.element_loads::<false>(y, &rates, clutch_elastic, modes)
        };

        let (drag, road) = self.external_loads(t, w, inputs);
        let engine_torque = inputs.engine_torque_at(t);

        // Body torques without the clutch friction: each element's load drives
        // its driven body and holds back its driving one, through its arms.
        // The sums start from -0.0, which adds nothing, not even a sign to a zero.
        let mut tau = [-0.0; N_BODIES];
        tau[ENGINE_TORQUE_BODY] = engine_torque;
        for (e, joint) in ELEMENTS.iter().enumerate() {
            tau[joint.driven] += self.body_torques(e, element[e]).1;
        }
        for (e, joint) in ELEMENTS.iter().enumerate() {
            tau[joint.driving] -= self.body_torques(e, element[e]).0;
        }
        for (&body, d) in DRAG_BODIES.iter().zip(drag) {
            tau[body] -= d;
        }
        tau[ROAD_DRAG_BODY] -= road;
        let mut damping = [0.0; DAMPING_ROWS];
        for (column, wj) in self.damping.iter().zip(w) {
            for (d, c) in damping.iter_mut().zip(column) {
                *d += c * wj;
            }
        }
        for (ti, d) in tau.iter_mut().zip(damping) {
            *ti -= d;
        }

        let clutch = ELEMENTS[CLUTCH];
        let friction = match self.model {
            ContactModel::Smoothed => {
                el.clutch.friction_smoothed(y[CLUTCH], rates[CLUTCH], self.sigma, self.friction_velocity_scale)
            }
            ContactModel::Exact => el.clutch.friction_in(modes.stage, modes.friction, || {
                ClutchDamper::sticking_friction(
                    tau[clutch.driving],
                    tau[clutch.driven],
                    self.inertia[clutch.driving],
                    self.inertia[clutch.driven],
                )
            }),
        };
        tau[clutch.driving] -= friction;
        tau[clutch.driven] += friction;
        element[CLUTCH] += friction;

        let mut accel = [0.0; N_BODIES];
        for i in 0..N_BODIES {
            accel[i] = tau[i] * self.inv_inertia[i];
        }
        Loads { engine_torque, clutch_elastic, clutch_friction: friction, element, drag, road, accel, rates }
    }

    /// Whether the exact laws are linear in the state within each mode apart
    /// from the external loads: no contact damper, whose limit to the elastic
    /// load is a law of its own inside a mode.
    pub fn is_piecewise_linear(&self) -> bool {
        self.model == ContactModel::Exact && !self.element_dampers
    }

    /// The derivative without the transaxle drags and the road load: affine in
    /// the state within the modes when [`is_piecewise_linear`](Self::is_piecewise_linear)
    /// (the sticking clutch's friction reads only the engine's and the hub's
    /// torques, which no external load acts on).
    pub fn linear_derivatives(
        &self,
        t: f64,
        y: &[f64; N_STATES],
        modes: &Modes,
        inputs: &Inputs,
        dy: &mut [f64; N_STATES],
    ) {
        let loads = self.evaluate(t, y, modes, inputs);
        loads.write_derivatives(dy);
        for (&body, d) in DRAG_BODIES.iter().zip(loads.drag) {
            dy[SPEED + body] += d * self.inv_inertia[body];
        }
        dy[SPEED + ROAD_DRAG_BODY] += loads.road * self.inv_inertia[ROAD_DRAG_BODY];
    }

    /// Friction needed to stick at `(t, y)` and the friction capacity `H/2` there.
    pub fn stick_demand(&self, t: f64, y: &[f64; N_STATES], modes: &Modes, inputs: &Inputs) -> (f64, f64) {
        let stick = Modes { friction: Friction::Stick, ..*modes };
        let loads = self.evaluate(t, y, &stick, inputs);
        (loads.clutch_friction, self.elements.clutch.friction_capacity(modes.stage))
    }

    #[inline(always)]
    pub fn derivatives(&self, t: f64, y: &[f64; N_STATES], modes: &Modes, inputs: &Inputs, dy: &mut [f64; N_STATES]) {
        self.evaluate(t, y, modes, inputs).write_derivatives(dy);
    }

    /// Modes consistent with a state (exact model); friction sticks when the
    /// relative speed is zero and the demand is within capacity.
    pub fn modes_of(&self, t: f64, y: &[f64; N_STATES], inputs: &Inputs) -> Modes {
        let lash = std::array::from_fn(|l| self.elements.lashes[l].mode_of(y[LASH_ELEMENTS[l]]));
        let (stage, friction) = self.elements.clutch.modes_of(y[CLUTCH], Self::clutch_slip_speed(y));
        let mut modes = Modes { lash, stage, friction };
        self.resolve_friction(t, y, &mut modes, inputs);
        modes
    }

    /// Modes of a quasi-static start: those of the state, with the clutch
    /// sticking (the start is a rigid motion) unless the demand exceeds its
    /// capacity.
    pub fn initial_modes(&self, t0: f64, y0: &[f64; N_STATES], inputs: &Inputs) -> Modes {
        let mut modes = self.modes_of(t0, y0, inputs);
        if self.model == ContactModel::Exact && self.elements.clutch.has_hysteresis() {
            modes.friction = Friction::Stick;
            self.resolve_friction(t0, y0, &mut modes, inputs);
        }
        modes
    }

    /// Leaves stick if the friction demand exceeds the capacity.
    pub fn resolve_friction(&self, t: f64, y: &[f64; N_STATES], modes: &mut Modes, inputs: &Inputs) {
        if modes.friction == Friction::Stick {
            let (demand, _) = self.stick_demand(t, y, modes, inputs);
            modes.friction =
                self.elements.clutch.resolve(modes.stage, modes.friction, demand, Self::clutch_slip_speed(y));
        }
    }

    /// Contact state of each lash as reported to the user.
    pub fn contacts(&self, y: &[f64; N_STATES], modes: &Modes) -> [Contact; N_LASHES] {
        std::array::from_fn(|l| {
            self.elements.lashes[l].reported_contact(self.model, y[LASH_ELEMENTS[l]], modes.lash[l])
        })
    }

    /// Kinetic energy of the seven bodies [J].
    pub fn kinetic_energy(&self, y: &[f64; N_STATES]) -> f64 {
        (0..N_BODIES).map(|i| 0.5 * self.inertia[i] * y[SPEED + i] * y[SPEED + i]).sum()
    }

    /// Elastic energy of the exact laws [J] (clutch curve, lashes, output shaft).
    pub fn elastic_energy(&self, y: &[f64; N_STATES]) -> f64 {
        self.elements.elastic_energy(&y[..SPEED])
    }

    /// Power dissipated by viscous damping (modal matrix or element dampers) [W].
    pub fn damping_power(&self, y: &[f64; N_STATES], modes: &Modes) -> f64 {
        let w = &y[SPEED..];
        let mut p = 0.0;
        for j in 0..N_BODIES {
            for i in 0..N_BODIES {
                p += w[i] * self.damping[j][i] * w[j];
            }
        }
        let el = &self.elements;
        let rate = |e: usize| self.deflection_rate(e, w);
        p += el.clutch.damping_power(rate(CLUTCH));
        for (s, &e) in SHAFT_ELEMENTS.iter().enumerate() {
            p += el.shafts[s].damping_power(rate(e));
        }
        for (l, &e) in LASH_ELEMENTS.iter().enumerate() {
            p += el.lashes[l].damping_power(self.model, y[e], rate(e), modes.lash[l], self.sigma);
        }
        p
    }

    // --- switching functions of the exact model ---------------------------
    // 0..8: lash l's at 2l, 2l + 1; 8..13: the clutch's.

    pub const EVENT_COUNT: usize = CLUTCH_EVENTS + ClutchDamper::EVENT_COUNT;

    pub fn switching(&self, t: f64, y: &[f64; N_STATES], modes: &Modes, inputs: &Inputs, g: &mut [f64]) {
        self.switching_with(y, modes, g, || self.stick_demand(t, y, modes, inputs).0);
    }

    /// Derivatives and switching functions at one point, from one evaluation of
    /// the loads: when the clutch sticks, the friction the derivatives need is
    /// the demand its switching functions compare with the capacity.
    #[inline(always)]
    pub fn derivatives_and_switching(
        &self,
        t: f64,
        y: &[f64; N_STATES],
        modes: &Modes,
        inputs: &Inputs,
        dy: &mut [f64; N_STATES],
        g: &mut [f64],
    ) {
        let loads = self.evaluate(t, y, modes, inputs);
        loads.write_derivatives(dy);
        self.switching_with(y, modes, g, || loads.clutch_friction);
    }

    /// The switching functions, with `stick_demand` giving the friction needed
    /// to stick (called only when the clutch sticks).
    #[inline(always)]
    fn switching_with(&self, y: &[f64; N_STATES], modes: &Modes, g: &mut [f64], stick_demand: impl FnOnce() -> f64) {
        for (l, &e) in LASH_ELEMENTS.iter().enumerate() {
            let [a, b] = self.elements.lashes[l].switching(y[e]);
            g[2 * l] = a;
            g[2 * l + 1] = b;
        }
        let clutch = self.elements.clutch.switching(
            y[CLUTCH],
            Self::clutch_slip_speed(y),
            modes.stage,
            modes.friction,
            stick_demand,
        );
        g[CLUTCH_EVENTS..Self::EVENT_COUNT].copy_from_slice(&clutch);
    }

    /// Model Exchange's event indicators: the switching functions with each
    /// lash's flank and the clutch's stage hysteresis, so a mode entered on a
    /// surface starts with its indicator off it. The friction functions are the
    /// switching functions themselves (they carry their own margins,
    /// [`SLIP_END_OFFSET`](super::clutch::SLIP_END_OFFSET) and the sticking limit's).
    pub fn indicators(&self, t: f64, y: &[f64; N_STATES], modes: &Modes, inputs: &Inputs, z: &mut [f64]) {
        self.switching(t, y, modes, inputs, z);
        for (l, &e) in LASH_ELEMENTS.iter().enumerate() {
            let [a, b] = self.elements.lashes[l].indicators(y[e], modes.lash[l]);
            z[2 * l] = a;
            z[2 * l + 1] = b;
        }
        let stage = self.elements.clutch.stage_indicators(y[CLUTCH], modes.stage);
        z[CLUTCH_EVENTS..CLUTCH_EVENTS + 3].copy_from_slice(&stage);
    }

    pub fn expected_signs(&self, modes: &Modes, s: &mut [f64]) {
        for l in 0..N_LASHES {
            let [a, b] = self.elements.lashes[l].expected_signs(modes.lash[l]);
            s[2 * l] = a;
            s[2 * l + 1] = b;
        }
        s[CLUTCH_EVENTS..Self::EVENT_COUNT].copy_from_slice(&ClutchDamper::expected_signs(modes.stage));
    }

    /// Mode change for a crossing of switching function `index`. Returns the
    /// lash whose contact closed (an impact), if any.
    pub fn switch(
        &self,
        t: f64,
        y: &[f64; N_STATES],
        modes: &mut Modes,
        inputs: &Inputs,
        index: usize,
    ) -> Option<usize> {
        let mut impact = None;
        if index < CLUTCH_EVENTS {
            let l = index / 2;
            let closed;
            (modes.lash[l], closed) = self.elements.lashes[l].cross(modes.lash[l], index % 2);
            if closed {
                impact = Some(l);
            }
        } else if index < Self::EVENT_COUNT {
            (modes.stage, modes.friction) =
                ClutchDamper::cross(modes.stage, modes.friction, index - CLUTCH_EVENTS, Self::clutch_slip_speed(y));
        }
        self.resolve_friction(t, y, modes, inputs);
        impact
    }

    /// Quasi-static state for the inputs at `t0` and an engine speed: all bodies
    /// at speeds matched through the ratios, accelerating together under the net
    /// torque; every element deflected to carry the load it transmits in that
    /// rigid motion; lashes closed on the loaded flank; clutch friction sticking.
    pub fn quasi_static_state(&self, engine_speed: f64, t0: f64, inputs: &Inputs) -> [f64; N_STATES] {
        let n = self.params.rigid_speed_ratios();
        let mut y = [0.0; N_STATES];
        for i in 0..N_BODIES {
            y[SPEED + i] = engine_speed * n[i];
        }
        let (drag, road) = self.external_loads(t0, &y[SPEED..], inputs);
        let te = inputs.engine_torque_at(t0);
        // Rigid motion: engine acceleration a, body i at a·n_i. Power balance:
        let resisting = DRAG_BODIES.iter().zip(drag).fold(0.0, |r, (&b, d)| r + d * n[b]) + road * n[ROAD_DRAG_BODY];
        let inertia_ref: f64 = (0..N_BODIES).map(|i| self.inertia[i] * n[i] * n[i]).sum();
        let a = (te - resisting) / inertia_ref;
        // Along the chain, each element carries what its driving body receives,
        // less what that body's drag and acceleration take.
        let mut external = [0.0; N_BODIES];
        for (&b, d) in DRAG_BODIES.iter().zip(drag) {
            external[b] = d;
        }
        let mut loads = [0.0; N_ELEMENTS];
        let mut received = te;
        for (e, joint) in ELEMENTS.iter().enumerate() {
            let b = joint.driving;
            loads[e] = (received - external[b] - self.inertia[b] * (a * n[b])) / self.arms[e].driving;
            received = self.arms[e].driven * loads[e];
        }
        let d = self.elements.displacements_for(&loads);
        y[..SPEED].copy_from_slice(&d);
        if self.model == ContactModel::Smoothed {
            self.refine_for_smoothed_laws(&mut y, loads);
        }
        y
    }

    /// Newton on each smoothed law so it carries exactly the quasi-static load.
    fn refine_for_smoothed_laws(&self, y: &mut [f64; N_STATES], loads: [f64; N_ELEMENTS]) {
        let law = |e: usize, d: f64| self.elements.elastic_smoothed(e, d, self.sigma);
        for e in 0..N_ELEMENTS {
            let mut d = y[e];
            for _ in 0..50 {
                let r = law(e, d) - loads[e];
                let step = 1e-7 * self.error_scale[e];
                let slope = (law(e, d + step) - law(e, d - step)) / (2.0 * step);
                if slope <= 0.0 || !slope.is_finite() {
                    break;
                }
                let delta = r / slope;
                d -= delta;
                if delta.abs() < 1e-15 * self.error_scale[e] {
                    break;
                }
            }
            y[e] = d;
        }
    }
}

#[cfg(test)]
mod tests;
