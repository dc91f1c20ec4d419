//! The 7-DOF non-linear driveline (MODEL.md §2–5): the elements composed into
//! equations of motion.
//!
//! State (13): the six element deflections `d_C, d_IS, x_G, d_OS, x_D, d_DS`
//! (rad, rad, m, rad, m, rad) and the seven body speeds `w_EF … w_WV` (rad/s).
//! Absolute angles never enter the dynamics; carrying deflections keeps the
//! error control meaningful on lash-sized quantities for any length of run.

use super::clutch::{ClutchDamper, Stage};
use super::drag::TransaxleDrag;
use super::lash::{Contact, Lash};
use super::params::{ContactModel, DampingModel, Params};
use super::road_load::{Road, RoadLoad};
use crate::linear;

pub const N_BODIES: usize = 7;
pub const N_STATES: usize = 13;
/// Index of the first speed in the state.
pub const SPEED: usize = 6;
/// Lash elements, in order along the chain.
pub const LASH_NAMES: [&str; 4] = ["inputSpline", "gear3", "finalDrive", "driveShaft"];
pub const INPUT_SPLINE: usize = 0;
pub const GEAR3: usize = 1;
pub const FINAL_DRIVE: usize = 2;
pub const DRIVE_SHAFT: usize = 3;
/// Deflection index of each lash element in the state.
const LASH_STATE: [usize; 4] = [1, 2, 4, 5];

/// Clutch friction state of the exact model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Friction {
    /// Engine and hub turn together; friction carries whatever keeps them so.
    Stick,
    /// Slipping; the sign of the relative speed `w_EF − w_C`.
    Slip(i8),
}

/// Discrete modes of the exact model (fixed between located events).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Modes {
    pub lash: [Contact; 4],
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
    pub element: [f64; 6],
    /// Transaxle drags T_D1 (IS), T_D2 (OSb), T_D3 (DF).
    pub drag: [f64; 3],
    /// Road load at the wheels T_D4, including the `roadDragTorque` input.
    pub road: f64,
    /// Body accelerations [rad/s²].
    pub accel: [f64; N_BODIES],
    /// Rates of the six deflections (rad/s or m/s).
    pub rates: [f64; 6],
}

impl Loads {
    /// The state derivative these loads give: deflection rates, then body
    /// accelerations.
    #[inline(always)]
    pub fn write_derivatives(&self, dy: &mut [f64; N_STATES]) {
        dy[..6].copy_from_slice(&self.rates);
        dy[SPEED..].copy_from_slice(&self.accel);
    }
}

#[derive(Clone, Debug)]
pub struct Driveline {
    pub params: Params,
    inertia: [f64; N_BODIES],
    inv_inertia: [f64; N_BODIES],
    pub clutch: ClutchDamper,
    pub lashes: [Lash; 4],
    k_os: f64,
    r3i: f64,
    r3o: f64,
    rfd: f64,
    rdf: f64,
    drag: TransaxleDrag,
    /// Reference drags times the oil-temperature factor (constant between retunes).
    drag_reference: [f64; 3],
    road: RoadLoad,
    /// Constant modal damping matrix by columns, padded to 8 rows so the
    /// product with the speeds runs in whole SIMD lanes (zero for element damping).
    damping: [[f64; 8]; N_BODIES],
    /// Whether element dampers are the damping model.
    element_dampers: bool,
    /// Element damper coefficients, per element (zero for modal damping).
    element_damping: [f64; 6],
    model: ContactModel,
    sigma: f64,
    friction_velocity_scale: f64,
    error_scale: [f64; N_STATES],
}

impl Driveline {
    pub fn new(p: &Params) -> Self {
        let inertia = p.inertias();
        let clutch = ClutchDamper {
            k11: p.clutch_k11,
            k21: p.clutch_k21,
            k12: p.clutch_k12,
            k22: p.clutch_k22,
            phi11: p.clutch_phi11,
            phi12: p.clutch_phi12,
            h1: p.clutch_h1,
            h2: p.clutch_h2,
        };
        let lashes = [
            Lash { stiffness: p.input_spline_stiffness, half_play: p.input_spline_lash },
            Lash { stiffness: p.gear3_stiffness, half_play: p.gear3_backlash },
            Lash { stiffness: p.final_drive_stiffness, half_play: p.final_drive_backlash },
            Lash { stiffness: p.drive_shaft_stiffness, half_play: p.drive_shaft_lash },
        ];
        let mut damping = [[0.0; 8]; N_BODIES];
        let mut element_damping = [0.0; 6];
        match p.damping_model {
            DampingModel::ModalConstant => {
                let c = linear::modal_damping(p, p.damping_ratio);
                for (j, column) in damping.iter_mut().enumerate() {
                    for (i, v) in column.iter_mut().take(N_BODIES).enumerate() {
                        *v = c[(i, j)];
                    }
                }
            }
            DampingModel::ElementContact => {
                // zeta of critical for the element's own two-body oscillator:
                // c = 2 zeta sqrt(k m_e), 1/m_e = sum a_i² / I_i along its coordinate.
                for (e, (k, a)) in linear::element_rows(p).iter().enumerate() {
                    let inv_m: f64 = (0..N_BODIES).map(|i| a[i] * a[i] / inertia[i]).sum();
                    element_damping[e] = 2.0 * p.damping_ratio * (k / inv_m).sqrt();
                }
            }
        }
        let drag = TransaxleDrag {
            reference_temperature: p.drag_reference_temperature,
            temperature_coefficient: p.drag_temperature_coefficient,
            reference_speed: p.drag_reference_speed,
            a1: p.drag_a1,
            a2: p.drag_a2,
            a3: p.drag_a3,
        };
        let oil = drag.temperature_factor(p.oil_temperature);
        let ag = p.ratio_gear3();
        let agd = ag * p.ratio_final_drive();
        // Deflection of each element under 100 N·m engine torque, plus its lash:
        // the size against which the relative tolerance is applied.
        let t = 100.0;
        let error_scale = [
            t / p.clutch_k21 + p.clutch_phi11,
            t / p.input_spline_stiffness + p.input_spline_lash,
            t / p.gear3_radius_input / p.gear3_stiffness + p.gear3_backlash,
            t * ag / p.output_shaft_stiffness,
            t * ag / p.final_drive_radius_pinion / p.final_drive_stiffness + p.final_drive_backlash,
            t * agd / p.drive_shaft_stiffness + p.drive_shaft_lash,
            1.0,
            1.0,
            1.0,
            1.0,
            1.0,
            1.0,
            1.0,
        ];
        Driveline {
            params: p.clone(),
            inertia,
            inv_inertia: inertia.map(|i| 1.0 / i),
            clutch,
            lashes,
            k_os: p.output_shaft_stiffness,
            r3i: p.gear3_radius_input,
            r3o: p.gear3_radius_output,
            rfd: p.final_drive_radius_pinion,
            rdf: p.final_drive_radius_wheel,
            drag,
            drag_reference: [p.drag_input_shaft * oil, p.drag_output_shaft * oil, p.drag_differential * oil],
            road: RoadLoad::new(&Road {
                enabled: p.road_load_enabled,
                mass: p.vehicle_mass,
                tyre_radius: p.tyre_radius,
                rolling_coefficient: p.rolling_coefficient,
                drag_area: p.drag_area,
                air_density: p.air_density,
                grade: p.road_grade,
                brake_torque: p.brake_torque,
            }),
            damping,
            element_damping,
            element_dampers: p.damping_model == DampingModel::ElementContact,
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

    /// Rates of the six deflections from the body speeds.
    #[inline]
    fn deflection_rates(&self, w: &[f64]) -> [f64; 6] {
        [
            w[0] - w[1],
            w[1] - w[2],
            self.r3i * w[2] - self.r3o * w[3],
            w[3] - w[4],
            self.rfd * w[4] - self.rdf * w[5],
            w[5] - w[6],
        ]
    }

    /// Smoothed indicator of contact (1 in contact, 0 in the clearance).
    #[inline]
    fn contact_weight(&self, l: usize, d: f64, modes: &Modes) -> f64 {
        let lash = &self.lashes[l];
        match self.model {
            ContactModel::Exact => f64::from(modes.lash[l] != Contact::Free || lash.half_play == 0.0),
            ContactModel::Smoothed => {
                if lash.half_play == 0.0 {
                    return 1.0;
                }
                let s = self.sigma / lash.half_play;
                use super::smoothing::xi;
                0.5 * (1.0 + xi(d - lash.half_play, s)) + 0.5 * (1.0 - xi(d + lash.half_play, s))
            }
        }
    }

    /// All loads and accelerations at `(t, y)` in `modes`.
    #[inline(always)]
    pub fn evaluate(&self, t: f64, y: &[f64; N_STATES], modes: &Modes, inputs: &Inputs) -> Loads {
        let w = &y[SPEED..];
        let rates = self.deflection_rates(w);
        let mut element = [0.0; 6];
        let clutch_elastic;
        match self.model {
            ContactModel::Exact => {
                clutch_elastic = self.clutch.elastic_in(y[0], modes.stage);
                for l in 0..4 {
                    element[LASH_STATE[l]] = self.lashes[l].load_in(y[LASH_STATE[l]], modes.lash[l]);
                }
            }
            ContactModel::Smoothed => {
                clutch_elastic = self.clutch.elastic_smoothed(y[0], self.sigma);
                for l in 0..4 {
                    element[LASH_STATE[l]] = self.lashes[l].load_smoothed(y[LASH_STATE[l]], self.sigma);
                }
            }
        }
        element[0] = clutch_elastic;
        element[3] = self.k_os * y[3];
        if self.element_dampers {
            element[0] += self.element_damping[0] * rates[0];
            element[3] += self.element_damping[3] * rates[3];
            for l in 0..4 {
                let e = LASH_STATE[l];
                element[e] += self.element_damping[e] * rates[e] * self.contact_weight(l, y[e], modes);
            }
        }

        let factor = self.drag.speed_factor(w[0]);
        let drag = [
            TransaxleDrag::torque(self.drag_reference[0], factor, w[2]),
            TransaxleDrag::torque(self.drag_reference[1], factor, w[4]),
            TransaxleDrag::torque(self.drag_reference[2], factor, w[5]),
        ];
        let road = self.road.torque(w[6]) + inputs.road_drag_at(t);
        let engine_torque = inputs.engine_torque_at(t);

        // Body torques without the clutch friction.
        let [tc, tis, fg, tos, fd, tds] = element;
        let mut tau = [
            engine_torque - tc,
            tc - tis,
            tis - self.r3i * fg - drag[0],
            self.r3o * fg - tos,
            tos - self.rfd * fd - drag[1],
            self.rdf * fd - tds - drag[2],
            tds - road,
        ];
        let mut damping = [0.0; 8];
        for (column, wj) in self.damping.iter().zip(w) {
            for (d, c) in damping.iter_mut().zip(column) {
                *d += c * wj;
            }
        }
        for (ti, d) in tau.iter_mut().zip(damping) {
            *ti -= d;
        }

        let friction = match self.model {
            ContactModel::Smoothed => {
                self.clutch.friction_smoothed(y[0], rates[0], self.sigma, self.friction_velocity_scale)
            }
            ContactModel::Exact => match modes.friction {
                Friction::Slip(s) => self.friction_capacity(modes) * f64::from(s),
                Friction::Stick => self.sticking_friction(&tau),
            },
        };
        tau[0] -= friction;
        tau[1] += friction;
        element[0] += friction;

        let mut accel = [0.0; N_BODIES];
        for i in 0..N_BODIES {
            accel[i] = tau[i] * self.inv_inertia[i];
        }
        Loads { engine_torque, clutch_elastic, clutch_friction: friction, element, drag, road, accel, rates }
    }

    /// Friction torque that keeps engine and hub at equal acceleration, given the
    /// other torques on them: `T_H = (I_C tau_EF − I_EF tau_C) / (I_EF + I_C)`.
    #[inline]
    fn sticking_friction(&self, tau: &[f64; N_BODIES]) -> f64 {
        (self.inertia[1] * tau[0] - self.inertia[0] * tau[1]) / (self.inertia[0] + self.inertia[1])
    }

    /// Friction needed to stick at `(t, y)` and the friction capacity `H/2` there.
    pub fn stick_demand(&self, t: f64, y: &[f64; N_STATES], modes: &Modes, inputs: &Inputs) -> (f64, f64) {
        let stick = Modes { friction: Friction::Stick, ..*modes };
        let loads = self.evaluate(t, y, &stick, inputs);
        (loads.clutch_friction, self.friction_capacity(modes))
    }

    /// The clutch friction's magnitude while slipping, `H/2` of the stage.
    #[inline]
    fn friction_capacity(&self, modes: &Modes) -> f64 {
        0.5 * self.clutch.hysteresis_in(modes.stage)
    }

    #[inline(always)]
    pub fn derivatives(&self, t: f64, y: &[f64; N_STATES], modes: &Modes, inputs: &Inputs, dy: &mut [f64; N_STATES]) {
        self.evaluate(t, y, modes, inputs).write_derivatives(dy);
    }

    /// Modes consistent with a state (exact model); friction sticks when the
    /// relative speed is zero and the demand is within capacity.
    pub fn modes_of(&self, t: f64, y: &[f64; N_STATES], inputs: &Inputs) -> Modes {
        let lash = std::array::from_fn(|l| {
            let lash = &self.lashes[l];
            let d = y[LASH_STATE[l]];
            if lash.half_play == 0.0 {
                if d >= 0.0 { Contact::Drive } else { Contact::Coast }
            } else {
                lash.contact_of(d)
            }
        });
        let stage = self.clutch.stage_of(y[0]);
        let v = y[SPEED] - y[SPEED + 1];
        let mut modes = Modes { lash, stage, friction: Friction::Slip(if v >= 0.0 { 1 } else { -1 }) };
        if self.clutch.has_hysteresis() && v == 0.0 {
            modes.friction = Friction::Stick;
            self.resolve_friction(t, y, &mut modes, inputs);
        }
        modes
    }

    /// Leaves stick if the friction demand exceeds the capacity.
    pub fn resolve_friction(&self, t: f64, y: &[f64; N_STATES], modes: &mut Modes, inputs: &Inputs) {
        if modes.friction == Friction::Stick {
            let (demand, capacity) = self.stick_demand(t, y, modes, inputs);
            if demand > capacity {
                modes.friction = Friction::Slip(1);
            } else if demand < -capacity {
                modes.friction = Friction::Slip(-1);
            }
        }
    }

    /// Contact state of each lash as reported to the user.
    pub fn contacts(&self, y: &[f64; N_STATES], modes: &Modes) -> [Contact; 4] {
        match self.model {
            ContactModel::Exact => {
                std::array::from_fn(|l| if self.lashes[l].half_play == 0.0 { Contact::Drive } else { modes.lash[l] })
            }
            ContactModel::Smoothed => std::array::from_fn(|l| self.lashes[l].contact_of(y[LASH_STATE[l]])),
        }
    }

    /// Kinetic energy of the seven bodies [J].
    pub fn kinetic_energy(&self, y: &[f64; N_STATES]) -> f64 {
        (0..N_BODIES).map(|i| 0.5 * self.inertia[i] * y[SPEED + i] * y[SPEED + i]).sum()
    }

    /// Elastic energy of the exact laws [J] (clutch curve, lashes, output shaft).
    pub fn elastic_energy(&self, y: &[f64; N_STATES]) -> f64 {
        self.clutch.elastic_energy(y[0])
            + 0.5 * self.k_os * y[3] * y[3]
            + (0..4).map(|l| self.lashes[l].energy(y[LASH_STATE[l]])).sum::<f64>()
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
        let rates = self.deflection_rates(w);
        for e in 0..6 {
            let c = self.element_damping[e];
            if c != 0.0 {
                let active = match e {
                    0 | 3 => 1.0,
                    _ => {
                        let l = LASH_STATE.iter().position(|&s| s == e).expect("a lash element");
                        self.contact_weight(l, y[e], modes)
                    }
                };
                p += c * rates[e] * rates[e] * active;
            }
        }
        p
    }

    /// Relative displacement across lash `l` (rad or m).
    pub fn lash_displacement(&self, y: &[f64; N_STATES], l: usize) -> f64 {
        y[LASH_STATE[l]]
    }

    // --- switching functions of the exact model ---------------------------
    // 0..8: lash l at [d − b, d + b]; 8..11: clutch at [phi12, 0, phi11];
    // 11..13: friction (slip: s·(w_EF − w_C); stick: capacity ∓ demand).

    pub const EVENT_COUNT: usize = 13;

    pub fn switching(&self, t: f64, y: &[f64; N_STATES], modes: &Modes, inputs: &Inputs, g: &mut [f64]) {
        self.switching_with(y, modes, g, || self.stick_demand(t, y, modes, inputs).0);
    }

    /// Derivatives and switching functions at one point, from one evaluation of
    /// the loads: when the clutch sticks, the friction the derivatives need is
    /// the demand its switching functions compare with the capacity.
    #[inline(always)]
    pub fn derivatives_and_switching(&self, t: f64, y: &[f64; N_STATES], modes: &Modes, inputs: &Inputs, dy: &mut [f64; N_STATES], g: &mut [f64]) {
        let loads = self.evaluate(t, y, modes, inputs);
        loads.write_derivatives(dy);
        self.switching_with(y, modes, g, || loads.clutch_friction);
    }

    /// The switching functions, with `stick_demand` giving the friction needed
    /// to stick (called only when the clutch sticks).
    #[inline(always)]
    fn switching_with(&self, y: &[f64; N_STATES], modes: &Modes, g: &mut [f64], stick_demand: impl FnOnce() -> f64) {
        for l in 0..4 {
            let lash = &self.lashes[l];
            if lash.half_play == 0.0 {
                g[2 * l] = 1.0;
                g[2 * l + 1] = 1.0;
            } else {
                let [a, b] = lash.switching(y[LASH_STATE[l]]);
                g[2 * l] = a;
                g[2 * l + 1] = b;
            }
        }
        let [a, b, c] = self.clutch.switching(y[0]);
        g[8] = a;
        g[9] = b;
        g[10] = c;
        if !self.clutch.has_hysteresis() {
            g[11] = 1.0;
            g[12] = 1.0;
            return;
        }
        match modes.friction {
            Friction::Slip(s) => {
                g[11] = f64::from(s) * (y[SPEED] - y[SPEED + 1]);
                g[12] = 1.0;
            }
            Friction::Stick => {
                let (demand, capacity) = (stick_demand(), self.friction_capacity(modes));
                g[11] = capacity - demand;
                g[12] = capacity + demand;
            }
        }
    }

    pub fn expected_signs(&self, modes: &Modes, s: &mut [f64]) {
        for l in 0..4 {
            let (a, b) = match modes.lash[l] {
                Contact::Drive => (1.0, 1.0),
                Contact::Free => (-1.0, 1.0),
                Contact::Coast => (-1.0, -1.0),
            };
            let rigid = self.lashes[l].half_play == 0.0;
            s[2 * l] = if rigid { 1.0 } else { a };
            s[2 * l + 1] = if rigid { 1.0 } else { b };
        }
        let (a, b, c) = match modes.stage {
            Stage::NegativeSecond => (-1.0, -1.0, -1.0),
            Stage::NegativeFirst => (1.0, -1.0, -1.0),
            Stage::PositiveFirst => (1.0, 1.0, -1.0),
            Stage::PositiveSecond => (1.0, 1.0, 1.0),
        };
        s[8] = a;
        s[9] = b;
        s[10] = c;
        s[11] = 1.0;
        s[12] = 1.0;
    }

    /// Mode change for a crossing of switching function `index`. Returns the
    /// lash whose contact closed (an impact), if any.
    pub fn switch(&self, t: f64, y: &[f64; N_STATES], modes: &mut Modes, inputs: &Inputs, index: usize) -> Option<usize> {
        let mut impact = None;
        match index {
            0..8 => {
                let l = index / 2;
                let upper = index % 2 == 0;
                let old = modes.lash[l];
                modes.lash[l] = match (upper, old) {
                    (true, Contact::Drive) => Contact::Free,
                    (true, _) => Contact::Drive,
                    (false, Contact::Coast) => Contact::Free,
                    (false, _) => Contact::Coast,
                };
                if old == Contact::Free {
                    impact = Some(l);
                }
            }
            8 => {
                modes.stage =
                    if modes.stage == Stage::NegativeSecond { Stage::NegativeFirst } else { Stage::NegativeSecond }
            }
            9 => {
                modes.stage =
                    if modes.stage == Stage::NegativeFirst { Stage::PositiveFirst } else { Stage::NegativeFirst }
            }
            10 => {
                modes.stage =
                    if modes.stage == Stage::PositiveFirst { Stage::PositiveSecond } else { Stage::PositiveFirst }
            }
            11 | 12 => match modes.friction {
                Friction::Slip(_) => {
                    // Relative speed reached zero: stick if the friction can hold.
                    modes.friction = Friction::Stick;
                }
                Friction::Stick => modes.friction = Friction::Slip(if index == 11 { 1 } else { -1 }),
            },
            _ => {}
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
        let w = &y[SPEED..];
        let factor = self.drag.speed_factor(w[0]);
        let drag = [
            TransaxleDrag::torque(self.drag_reference[0], factor, w[2]),
            TransaxleDrag::torque(self.drag_reference[1], factor, w[4]),
            TransaxleDrag::torque(self.drag_reference[2], factor, w[5]),
        ];
        let road = self.road.torque(w[6]) + inputs.road_drag_at(t0);
        let te = inputs.engine_torque_at(t0);
        // Rigid motion: engine acceleration a, body i at a·n_i. Power balance:
        let resisting = drag[0] * n[2] + drag[1] * n[4] + drag[2] * n[5] + road * n[6];
        let inertia_ref: f64 = (0..N_BODIES).map(|i| self.inertia[i] * n[i] * n[i]).sum();
        let a = (te - resisting) / inertia_ref;
        let acc: [f64; N_BODIES] = std::array::from_fn(|i| a * n[i]);
        let tc = te - self.inertia[0] * acc[0];
        let tis = tc - self.inertia[1] * acc[1];
        let fg = (tis - drag[0] - self.inertia[2] * acc[2]) / self.r3i;
        let tos = self.r3o * fg - self.inertia[3] * acc[3];
        let fd = (tos - drag[1] - self.inertia[4] * acc[4]) / self.rfd;
        let tds = self.rdf * fd - drag[2] - self.inertia[5] * acc[5];
        y[0] = self.clutch.deflection_for(tc);
        y[1] = self.lashes[INPUT_SPLINE].displacement_for(tis);
        y[2] = self.lashes[GEAR3].displacement_for(fg);
        y[3] = tos / self.k_os;
        y[4] = self.lashes[FINAL_DRIVE].displacement_for(fd);
        y[5] = self.lashes[DRIVE_SHAFT].displacement_for(tds);
        if self.model == ContactModel::Smoothed {
            self.refine_for_smoothed_laws(&mut y, [tc, tis, fg, tos, fd, tds]);
        }
        y
    }

    /// Newton on each smoothed law so it carries exactly the quasi-static load.
    fn refine_for_smoothed_laws(&self, y: &mut [f64; N_STATES], loads: [f64; 6]) {
        let law = |e: usize, d: f64| -> f64 {
            match e {
                0 => self.clutch.elastic_smoothed(d, self.sigma),
                3 => self.k_os * d,
                _ => {
                    let l = [0, 0, 1, 0, 2, 3][e];
                    self.lashes[l].load_smoothed(d, self.sigma)
                }
            }
        };
        for e in 0..6 {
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
