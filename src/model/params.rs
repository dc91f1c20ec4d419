//! Physical and numerical parameters of the 7-DOF driveline (docs/model.md §2–6).
//!
//! Units are SI throughout: rad, rad/s, N·m, N, m, kg, kg·m², K. Angles of
//! lashes are *half* the total free play (contact when `|d| > b`).
//!
//! Default values describe a medium front-wheel-drive car in 3rd gear
//! (about 1400 kg, tyre radius 0.3 m, 3rd-gear ratio 1.3, final drive 4).
//! The inertias and stiffnesses are calibrated to the paper's Table 1 modal data
//! (see `crate::linear::calibration`); each value's plausibility argument sits
//! next to it.

pub use super::parameter_sets::ParameterSet;
pub use crate::solver::Method;

use super::layout::N_BODIES;

/// How lash and clutch-stage discontinuities are represented.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ContactModel {
    /// Exact piecewise-linear laws; every switching point (lash flank, clutch
    /// stage, friction stick/slip) is located by the integrator.
    Exact = 0,
    /// The paper's form: every `sign` replaced by `(2/pi) atan(sigma x)`.
    Smoothed = 1,
}

/// How viscous damping enters the equations of motion.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DampingModel {
    /// Paper-literal: one constant matrix giving `damping_ratio` in every elastic
    /// mode of the linearised model (contacts closed, clutch 2nd stage), kept
    /// also while lashes are open.
    ModalConstant = 0,
    /// One damper per element, acting only while its lash is in contact; each
    /// gives `damping_ratio` of critical damping of its own two-body oscillator.
    ElementContact = 1,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Params {
    // --- inertias [kg·m²] -------------------------------------------------
    /// Engine (crank train) + flywheel, I_EF.
    pub inertia_engine: f64,
    /// Clutch hub and driven disc, I_C.
    pub inertia_clutch_hub: f64,
    /// Input shaft with its speed gears, I_IS.
    pub inertia_input_shaft: f64,
    /// Output shaft part carrying the 3rd-gear wheel, I_OSa.
    pub inertia_output_shaft_a: f64,
    /// Output shaft part carrying the final-drive pinion, I_OSb.
    pub inertia_output_shaft_b: f64,
    /// Differential with the final-drive wheel, I_DF.
    pub inertia_differential: f64,
    /// Rotating inertia of the four wheels (the vehicle's translational
    /// inertia `m r_w²` is added to it to form I_WV).
    pub inertia_wheels: f64,
    /// Vehicle mass [kg].
    pub vehicle_mass: f64,
    /// Dynamic tyre rolling radius r_w [m].
    pub tyre_radius: f64,

    // --- clutch damper (two stages each side, hysteresis) -----------------
    /// 1st-stage (pre-damper) stiffness, positive side, kC11 [N·m/rad].
    pub clutch_k11: f64,
    /// 2nd-stage stiffness, positive side, kC21 [N·m/rad].
    pub clutch_k21: f64,
    /// 1st-stage stiffness, negative side, kC12 [N·m/rad].
    pub clutch_k12: f64,
    /// 2nd-stage stiffness, negative side, kC22 [N·m/rad].
    pub clutch_k22: f64,
    /// Stage transition angle, positive side, phi11 > 0 [rad].
    pub clutch_phi11: f64,
    /// Stage transition angle, negative side, phi12 < 0 [rad].
    pub clutch_phi12: f64,
    /// Hysteresis (full width of the friction loop) in the 1st stage, H1 [N·m].
    pub clutch_h1: f64,
    /// Hysteresis in the 2nd stage, H2 [N·m].
    pub clutch_h2: f64,

    // --- lashes and contact stiffnesses ------------------------------------
    /// Input hub-spline contact stiffness k_IS [N·m/rad].
    pub input_spline_stiffness: f64,
    /// Input hub-spline lash, half the free play b_IS [rad].
    pub input_spline_lash: f64,
    /// 3rd-gear mesh stiffness k_G [N/m].
    pub gear3_stiffness: f64,
    /// 3rd-gear backlash along the line of action, half the free play b_G [m].
    pub gear3_backlash: f64,
    /// 3rd-gear input (driving) wheel base radius R_3I [m].
    pub gear3_radius_input: f64,
    /// 3rd-gear output (driven) wheel base radius R_3O [m].
    pub gear3_radius_output: f64,
    /// Output shaft torsional stiffness between its two parts k_OS [N·m/rad].
    pub output_shaft_stiffness: f64,
    /// Final-drive mesh stiffness k_D [N/m].
    pub final_drive_stiffness: f64,
    /// Final-drive backlash, half the free play b_D [m].
    pub final_drive_backlash: f64,
    /// Final-drive pinion base radius R_FD [m].
    pub final_drive_radius_pinion: f64,
    /// Final-drive (differential) wheel base radius R_DF [m].
    pub final_drive_radius_wheel: f64,
    /// Drive-shaft spline + both half-shafts stiffness k_DS [N·m/rad].
    pub drive_shaft_stiffness: f64,
    /// Drive-shaft spline lash, half the free play b_DS [rad].
    pub drive_shaft_lash: f64,

    // --- transaxle drag: T_Di = T_D0,i g_Gamma(oil) g_Omega(engine speed) --
    /// Reference drag on the input shaft T_D0,1 [N·m].
    pub drag_input_shaft: f64,
    /// Reference drag on the output shaft T_D0,2 [N·m].
    pub drag_output_shaft: f64,
    /// Reference drag on the differential T_D0,3 [N·m].
    pub drag_differential: f64,
    /// Gearbox oil temperature [K].
    pub oil_temperature: f64,
    /// Oil temperature at which g_Gamma = 1 [K].
    pub drag_reference_temperature: f64,
    /// Viscosity-temperature coefficient d of g_Gamma = exp(-d (T - T_ref)) [1/K].
    pub drag_temperature_coefficient: f64,
    /// Engine speed at which g_Omega = 1 [rad/s].
    pub drag_reference_speed: f64,
    /// g_Omega = a1 + a2 s + a3 s², s = engine speed / reference speed.
    pub drag_a1: f64,
    pub drag_a2: f64,
    pub drag_a3: f64,

    // --- road load: T_D4 = r_w (rolling + aero + grade) + brake -------------
    /// Internal road-load model on (the `roadDragTorque` input is always added).
    pub road_load_enabled: bool,
    /// Rolling resistance coefficient [-].
    pub rolling_coefficient: f64,
    /// Aerodynamic drag area C_d A [m²].
    pub drag_area: f64,
    /// Air density [kg/m³].
    pub air_density: f64,
    /// Road grade angle, positive uphill [rad].
    pub road_grade: f64,
    /// Brake torque at the wheels [N·m].
    pub brake_torque: f64,

    // --- damping -----------------------------------------------------------
    pub damping_model: DampingModel,
    /// Modal (or element) viscous damping ratio zeta [-].
    pub damping_ratio: f64,
    /// Contact dampers on the four lashes, on top of the damping model: this
    /// ratio of critical damping of each lash's own two-body oscillator,
    /// acting only in contact (0: none, the paper's model). It sets how much
    /// of an impact's energy the tooth or spline contact dissipates, and so
    /// whether the flanks bounce apart after it [-].
    pub contact_damping_ratio: f64,

    // --- numerics ----------------------------------------------------------
    pub contact_model: ContactModel,
    /// Smoothing factor sigma of `(2/pi) atan(sigma x)`, x a displacement
    /// normalised by the element's own clearance (lash, stage angle) [-].
    pub smoothing_sigma: f64,
    /// Relative speed below which the smoothed clutch friction is viscous:
    /// `sign(v)` becomes `(2/pi) atan(v / v_eps)` [rad/s].
    pub friction_velocity_scale: f64,
    /// Relative error tolerance of the integrator [-].
    pub tolerance: f64,
    /// Integration method: RK4(3) (default, cheapest at the default tolerance,
    /// where the stiffest mode bounds the step) or DOPRI5 (for tight tolerances).
    pub solver_method: Method,
    /// The real-time mode's fixed internal step [s]; 0 (the default) steps
    /// adaptively under `tolerance`.
    pub fixed_step: f64,
    /// Engine speed of the consistent initial state [rad/s].
    pub initial_engine_speed: f64,

    // --- clunk metrics (crate::metrics) -------------------------------------
    /// Time from which the clunk metrics are measured [s].
    pub clunk_window_start: f64,
    /// Longest impact pulse over which Q1 and Q3 are taken [s].
    pub clunk_impact_window: f64,

    /// The named set the fitted fields were last taken from
    /// ([`ParameterSet::apply`]); individual values set since then are kept.
    pub parameter_set: ParameterSet,
}

/// Standard gravity [m/s²].
pub const GRAVITY: f64 = 9.80665;

/// The real-time mode's documented step (`solver.fixedStep`) [s]: 32 steps
/// per millisecond, a third of the RK4(3) stability limit on the stiffest mode, the
/// step its accuracy is stated and measured at.
pub const REAL_TIME_STEP: f64 = 1e-3 / 32.0;

/// The integrator's default relative tolerance (`solver.tolerance`), also the
/// model description's `DefaultExperiment` tolerance for a host's integrator.
pub const DEFAULT_TOLERANCE: f64 = 1.0e-6;

impl Default for Params {
    fn default() -> Self {
        Params {
            // A 1.6–2.0 l four-cylinder crank train with a single-mass
            // flywheel and clutch cover is 0.15–0.25 kg·m².
            inertia_engine: 0.1910,
            // Clutch hub + driven disc: 0.003–0.008 kg·m².
            inertia_clutch_hub: 0.005661,
            // Input shaft, its gears and the unloaded gears it drives: 0.002–0.006.
            inertia_input_shaft: 0.004880,
            // 3rd/4th output wheels, synchro hubs, idle 4th input wheel: 0.002–0.006.
            inertia_output_shaft_a: 0.005496,
            // Final-drive pinion with its shaft end: 0.0005–0.002 kg·m².
            inertia_output_shaft_b: 0.001085,
            // Differential cage + crown wheel + side gears: 0.02–0.06 kg·m².
            inertia_differential: 0.02543,
            // Four 15-16" wheels with tyres, about 0.8 kg·m² each.
            inertia_wheels: 3.2,
            vehicle_mass: 1400.0,
            tyre_radius: 0.30,

            // Paper Table 5: kC21 = kC22 = 1800 N·m/rad, pre-damper 5..50,
            // phi = ±5°. Hysteresis of production dampers: a fraction of a N·m
            // in the pre-damper, several N·m in the main stage.
            clutch_k11: 50.0,
            clutch_k21: 1800.0,
            clutch_k12: 50.0,
            clutch_k22: 1800.0,
            clutch_phi11: 5.0_f64.to_radians(),
            clutch_phi12: -5.0_f64.to_radians(),
            clutch_h1: 0.5,
            clutch_h2: 6.0,

            // Hub-spline contact; Table 1's clutch-hub mode (329 Hz, hub
            // against the input shaft) needs a soft spline of order 1.5e4.
            input_spline_stiffness: 1.474e4,
            input_spline_lash: 0.15_f64.to_radians(),
            // Spur/helical mesh stiffness 1e8–5e8 N/m; backlash 0.05–0.15 mm
            // total along the line of action.
            gear3_stiffness: 2.946e8,
            gear3_backlash: 0.04e-3,
            gear3_radius_input: 0.035,
            gear3_radius_output: 0.0455,
            // Output shaft of 30–35 mm over ~0.1 m: 0.6e5–1.5e5 N·m/rad.
            output_shaft_stiffness: 1.000e5,
            // Final-drive helical mesh, wider than the speed gears: 3e8–1e9 N/m.
            final_drive_stiffness: 5.740e8,
            final_drive_backlash: 0.05e-3,
            final_drive_radius_pinion: 0.030,
            final_drive_radius_wheel: 0.120,
            // Two half-shafts of 25–30 mm diameter with CV joints in parallel.
            drive_shaft_stiffness: 1.585e4,
            drive_shaft_lash: 0.3_f64.to_radians(),

            // About 3 N·m referred to the engine at 2500 rpm and 80 °C.
            drag_input_shaft: 1.0,
            drag_output_shaft: 1.0,
            drag_differential: 2.0,
            oil_temperature: 353.15,
            drag_reference_temperature: 353.15,
            drag_temperature_coefficient: 0.02,
            drag_reference_speed: 2500.0 * std::f64::consts::PI / 30.0,
            drag_a1: 0.3,
            drag_a2: 0.5,
            drag_a3: 0.2,

            road_load_enabled: true,
            rolling_coefficient: 0.012,
            drag_area: 0.65,
            air_density: 1.2,
            road_grade: 0.0,
            brake_torque: 0.0,

            damping_model: DampingModel::ModalConstant,
            damping_ratio: 0.05,
            contact_damping_ratio: 0.0,

            contact_model: ContactModel::Exact,
            smoothing_sigma: 1.0e5,
            friction_velocity_scale: 1.0e-2,
            tolerance: DEFAULT_TOLERANCE,
            solver_method: Method::Rk43,
            fixed_step: 0.0,
            initial_engine_speed: 2500.0 * std::f64::consts::PI / 30.0,
            clunk_window_start: 0.0,
            // An upper bound only: final-drive contact pulses last 0.1–0.2 ms and
            // end by themselves (see crate::metrics).
            clunk_impact_window: 0.005,
            parameter_set: ParameterSet::Calibrated,
        }
    }
}

impl Params {
    /// 3rd-gear speed ratio alpha_G = R_3O / R_3I.
    pub fn ratio_gear3(&self) -> f64 {
        self.gear3_radius_output / self.gear3_radius_input
    }
    /// Final-drive speed ratio alpha_D = R_DF / R_FD.
    pub fn ratio_final_drive(&self) -> f64 {
        self.final_drive_radius_wheel / self.final_drive_radius_pinion
    }
    /// Wheels + vehicle inertia I_WV = I_wheels + m r_w².
    pub fn inertia_wheels_vehicle(&self) -> f64 {
        self.inertia_wheels + self.vehicle_mass * self.tyre_radius * self.tyre_radius
    }
    /// Body inertias in the order EF, C, IS, OSa, OSb, DF, WV.
    pub fn inertias(&self) -> [f64; N_BODIES] {
        [
            self.inertia_engine,
            self.inertia_clutch_hub,
            self.inertia_input_shaft,
            self.inertia_output_shaft_a,
            self.inertia_output_shaft_b,
            self.inertia_differential,
            self.inertia_wheels_vehicle(),
        ]
    }
    /// Speed of each body per unit engine speed in rigid motion:
    /// 1, 1, 1, 1/alpha_G, 1/alpha_G, 1/(alpha_G alpha_D), 1/(alpha_G alpha_D).
    pub fn rigid_speed_ratios(&self) -> [f64; N_BODIES] {
        let g = 1.0 / self.ratio_gear3();
        let d = g / self.ratio_final_drive();
        [1.0, 1.0, 1.0, g, g, d, d]
    }
}
