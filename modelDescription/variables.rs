//! The variable table of DrivelineClunk: the one place where every FMI variable
//! is declared with its value reference, name, causality, variability, unit,
//! range, description and the Rust data it reads or writes.
//! `modelDescription.xml` is generated from it and the FMI getters and setters
//! dispatch through it. Value references are unique across types: Reals below
//! 100 and from 300, Integers from 100 (outputs) and 1100 (parameters),
//! Booleans from 150 and 1200. What the layout generates takes a block of
//! `BLOCK` references per kind: Reals from 200, Integers from 110.

use std::sync::LazyLock;

pub use clunk_fmi2::variables::{Access, Causality, Dependencies, VarType, Variability, Variable, VariableTable};

use super::model_exchange::WHEEL_SPEED;
use super::{Derived, DrivelineFmu, ENGINE_TORQUE, ROAD_DRAG};
use crate::model::driveline::N_STATES;
use crate::model::layout::{
    BODY_NAMES, CLUTCH, DIFFERENTIAL, DRIVE_SHAFT, ELEMENT_COORDINATES, ELEMENTS, ENGINE, ENGINE_TORQUE_BODY,
    FINAL_DRIVE, GEAR3, INPUT_SPLINE, Kind, LASH_ELEMENTS, LASH_NAMES, LASH_NOUNS, N_BODIES, N_ELEMENTS, N_LASHES,
    OUTPUT_SHAFT, ROAD_DRAG_BODY, SHAFT_NAMES, WHEELS, kind,
};
use crate::model::params::{ContactModel, DampingModel, Method, ParameterSet, Params};
use crate::simulation::Observation;

pub type V = Variable<DrivelineFmu>;

const P: Causality = Causality::Parameter;
const FIXED: Variability = Variability::Fixed;
const TUNABLE: Variability = Variability::Tunable;

macro_rules! real_param {
    ($vr:expr, $name:expr, $field:ident, $var:expr, $unit:expr, $min:expr, $max:expr, $desc:expr) => {
        V {
            name: $name,
            vr: $vr,
            causality: P,
            variability: $var,
            unit: $unit,
            min: $min,
            max: $max,
            description: $desc,
            access: Access::RealParam { get: |p: &Params| p.$field, set: |p: &mut Params, v: f64| p.$field = v },
            dependencies: Dependencies::Unstated,
            initial_dependencies: Dependencies::Unstated,
            derivative_of: None,
        }
    };
}

macro_rules! real_out {
    ($vr:expr, $name:expr, $unit:expr, $desc:expr, |$o:ident, $p:ident| $e:expr) => {
        V {
            name: $name,
            vr: $vr,
            causality: Causality::Output,
            variability: Variability::Continuous,
            unit: $unit,
            min: None,
            max: None,
            description: $desc,
            access: Access::RealOutput(|$o: &Observation, $p: &Params| {
                let _ = &$p;
                $e
            }),
            dependencies: Dependencies::OnStatesAnd(&[]),
            initial_dependencies: Dependencies::OnParametersAnd(INPUTS),
            derivative_of: None,
        }
    };
}

macro_rules! int_out {
    ($vr:expr, $name:expr, $min:expr, $max:expr, $desc:expr, |$o:ident| $e:expr) => {
        V {
            name: $name,
            vr: $vr,
            causality: Causality::Output,
            variability: Variability::Discrete,
            unit: "",
            min: $min,
            max: $max,
            description: $desc,
            access: Access::IntOutput(|$o: &Observation| $e),
            dependencies: Dependencies::OnStatesAnd(&[]),
            initial_dependencies: Dependencies::OnParametersAnd(INPUTS),
            derivative_of: None,
        }
    };
}

macro_rules! calculated {
    ($vr:expr, $name:expr, $unit:expr, $desc:expr, |$d:ident, $p:ident| $e:expr) => {
        V {
            name: $name,
            vr: $vr,
            causality: Causality::CalculatedParameter,
            variability: Variability::Fixed,
            unit: $unit,
            min: None,
            max: None,
            description: $desc,
            access: Access::RealCalculated(|$d: &Derived, $p: &Params| {
                let _ = (&$d, &$p);
                $e
            }),
            dependencies: Dependencies::Unstated,
            initial_dependencies: Dependencies::OnParametersAnd(&[]),
            derivative_of: None,
        }
    };
}

/// The inputs by name, as the table declares them below.
const ENGINE_TORQUE_INPUT: &str = "engineTorque";
const ROAD_DRAG_INPUT: &str = "roadDragTorque";

/// What depends directly on an input besides the states (see `acting_inputs`).
const STATES_AND_ENGINE_TORQUE: Dependencies = Dependencies::OnStatesAnd(&[ENGINE_TORQUE_INPUT]);
const STATES_AND_ROAD_DRAG: Dependencies = Dependencies::OnStatesAnd(&[ROAD_DRAG_INPUT]);
/// Counters and metrics accumulate over the run: no direct dependency.
const ACCUMULATED: Dependencies = Dependencies::On(&[]);

/// `v` with its direct dependencies stated. What accumulates over the run
/// (no direct dependency) starts from zero: no initial dependency either.
const fn depends_on(mut v: V, on: Dependencies) -> V {
    v.dependencies = on;
    if let Dependencies::On(&[]) = on {
        v.initial_dependencies = Dependencies::On(&[]);
    }
    v
}

/// `v` with what it depends on at initialisation stated.
const fn at_start(mut v: V, on: Dependencies) -> V {
    v.initial_dependencies = on;
    v
}

/// The knowns of the quasi-static start (`Simulation::new`): the inputs at
/// the start time, through every element law, inertia, drag and the road
/// load, with every parameter (`Dependencies::OnParametersAnd`).
const INPUTS: &[&str] = &[ENGINE_TORQUE_INPUT, ROAD_DRAG_INPUT];
/// The start moves the bodies rigidly at `init.engineSpeed`, each at its
/// speed through the ratios: the speeds, and the rates of the deflections
/// between them, depend on these alone (`parameterSet` may replace them).
const RIGID_START: Dependencies = Dependencies::On(&[
    "init.engineSpeed",
    "gear3.radiusInput",
    "gear3.radiusOutput",
    "finalDrive.radiusPinion",
    "finalDrive.radiusWheel",
    "vehicle.tyreRadius",
    "parameterSet",
]);
/// Loads from the start's speeds (drags) or the road alone.
const PARAMETERS_ONLY: Dependencies = Dependencies::OnParametersAnd(&[]);
const ROAD: Dependencies = Dependencies::OnParametersAnd(&[ROAD_DRAG_INPUT]);

const POS: Option<f64> = Some(0.0);

/// Speed ratio from the engine to the differential, alpha_G alpha_D.
fn overall_ratio(p: &Params) -> f64 {
    p.ratio_gear3() * p.ratio_final_drive()
}

static LISTED: &[V] = &[
    V::time(),
    // --- inputs ---------------------------------------------------------------
    V {
        name: "engineTorque",
        vr: 1,
        causality: Causality::Input,
        variability: Variability::Continuous,
        unit: "N.m",
        min: Some(-1000.0),
        max: Some(1000.0),
        description: "Mean engine torque on the engine + flywheel (firing pulses not modelled)",
        access: Access::Input { slot: ENGINE_TORQUE, start: -20.0 },
        dependencies: Dependencies::Unstated,
        initial_dependencies: Dependencies::Unstated,
        derivative_of: None,
    },
    V {
        name: "roadDragTorque",
        vr: 2,
        causality: Causality::Input,
        variability: Variability::Continuous,
        unit: "N.m",
        min: Some(-1.0e5),
        max: Some(1.0e5),
        description: "Extra resisting torque at the wheels, added to the internal road-load model",
        access: Access::Input { slot: ROAD_DRAG, start: 0.0 },
        dependencies: Dependencies::Unstated,
        initial_dependencies: Dependencies::Unstated,
        derivative_of: None,
    },
    at_start(
        real_out!(17, "speed.engine_rpm", "rpm", "Engine speed in revolutions per minute", |o, p| o.speed[ENGINE]
            * 30.0
            / std::f64::consts::PI),
        RIGID_START,
    ),
    at_start(
        real_out!(18, "vehicleSpeed", "m/s", "Vehicle speed (wheel speed times tyre radius)", |o, p| o.speed[WHEELS]
            * p.tyre_radius),
        RIGID_START,
    ),
    at_start(
        real_out!(
            19,
            "speedReferred.differential",
            "rad/s",
            "Differential speed referred to the engine, alpha_G alpha_D w_DF",
            |o, p| o.speed[DIFFERENTIAL] * overall_ratio(p)
        ),
        RIGID_START,
    ),
    // --- outputs: loads --------------------------------------------------------
    at_start(
        depends_on(
            real_out!(
                30,
                "torque.engine",
                "N.m",
                "Engine torque applied (input, interpolated within a step)",
                |o, p| o.loads.engine_torque
            ),
            STATES_AND_ENGINE_TORQUE,
        ),
        Dependencies::On(&["engineTorque"]),
    ),
    depends_on(
        real_out!(31, "torque.clutch", "N.m", "Clutch damper torque T_C = T_S + T_H", |o, p| o.loads.element[CLUTCH]),
        STATES_AND_ENGINE_TORQUE,
    ),
    depends_on(
        real_out!(32, "torque.clutchFriction", "N.m", "Clutch hysteresis (friction) torque T_H", |o, p| o
            .loads
            .clutch_friction),
        STATES_AND_ENGINE_TORQUE,
    ),
    real_out!(33, "torque.inputSpline", "N.m", "Input hub-spline torque T_IS", |o, p| o.loads.element
        [LASH_ELEMENTS[INPUT_SPLINE]]),
    real_out!(34, "force.gear3", "N", "3rd-gear mesh force F_G along the line of action", |o, p| o.loads.element
        [LASH_ELEMENTS[GEAR3]]),
    real_out!(35, "torque.outputShaft", "N.m", "Output shaft torque T_OS", |o, p| o.loads.element[OUTPUT_SHAFT]),
    real_out!(36, "force.finalDrive", "N", "Final-drive mesh force F_D", |o, p| o.loads.element
        [LASH_ELEMENTS[FINAL_DRIVE]]),
    real_out!(37, "torque.finalDrive", "N.m", "Final-drive torque on the differential R_DF F_D", |o, p| o
        .loads
        .element[LASH_ELEMENTS[FINAL_DRIVE]]
        * p.final_drive_radius_wheel),
    real_out!(38, "torque.driveShaft", "N.m", "Drive-shaft (spline + half-shafts) torque T_DS", |o, p| o.loads.element
        [LASH_ELEMENTS[DRIVE_SHAFT]]),
    at_start(
        real_out!(39, "drag.inputShaft", "N.m", "Transaxle drag on the input shaft T_D1", |o, p| o.loads.drag[0]),
        PARAMETERS_ONLY,
    ),
    at_start(
        real_out!(40, "drag.outputShaft", "N.m", "Transaxle drag on the output shaft T_D2", |o, p| o.loads.drag[1]),
        PARAMETERS_ONLY,
    ),
    at_start(
        real_out!(41, "drag.differential", "N.m", "Transaxle drag on the differential T_D3", |o, p| o.loads.drag[2]),
        PARAMETERS_ONLY,
    ),
    at_start(
        real_out!(42, "drag.engineReferred", "N.m", "Transaxle drag referred to the engine T_RT", |o, p| o.loads.drag
            [0]
            + o.loads.drag[1] / p.ratio_gear3()
            + o.loads.drag[2] / overall_ratio(p)),
        PARAMETERS_ONLY,
    ),
    at_start(
        depends_on(
            real_out!(
                43,
                "torque.roadLoad",
                "N.m",
                "Road load at the wheels T_D4 (internal model + roadDragTorque)",
                |o, p| o.loads.road
            ),
            STATES_AND_ROAD_DRAG,
        ),
        ROAD,
    ),
    depends_on(
        real_out!(50, "accel.engine", "rad/s2", "Engine + flywheel angular acceleration", |o, p| o.loads.accel[ENGINE]),
        STATES_AND_ENGINE_TORQUE,
    ),
    real_out!(51, "accel.differential", "rad/s2", "Differential angular acceleration", |o, p| o.loads.accel
        [DIFFERENTIAL]),
    // --- outputs: deflections ----------------------------------------------------
    real_out!(
        65,
        "displacement.inputShaftToDifferential",
        "rad",
        "theta_IS - alpha_G alpha_D theta_DF (paper Figure 7e), from the deflections in between",
        |o, p| o.deflection[LASH_ELEMENTS[GEAR3]] / p.gear3_radius_input
            + p.ratio_gear3()
                * (o.deflection[OUTPUT_SHAFT] + o.deflection[LASH_ELEMENTS[FINAL_DRIVE]] / p.final_drive_radius_pinion)
    ),
    // --- outputs: clunk metrics (definitions in crate::metrics) ---------------------
    depends_on(
        real_out!(
            70,
            "clunk.Q1",
            "rpm",
            "Q1: largest speed change of the engine-referred differential over a final-drive impact pulse (at most clunk.impactWindow)",
            |o, p| o.metrics.q1()
        ),
        ACCUMULATED,
    ),
    depends_on(
        real_out!(
            71,
            "clunk.Q2",
            "rad/s2",
            "Q2: peak-to-peak differential acceleration since clunk.windowStart",
            |o, p| o.metrics.q2()
        ),
        ACCUMULATED,
    ),
    depends_on(
        real_out!(
            72,
            "clunk.Q3",
            "N.m",
            "Q3: largest first peak of the final-drive torque |R_DF F_D| over an impact pulse (at most clunk.impactWindow)",
            |o, p| o.metrics.q3()
        ),
        ACCUMULATED,
    ),
    depends_on(
        int_out!(
            140,
            "clunk.Q4",
            Some(0.0),
            Some(4.0),
            "Q4: nature of the final-drive impacts: 0 none, 1 S(1), 2 S(m), 3 D(1), 4 D(m)",
            |o| o.metrics.q4() as i32
        ),
        ACCUMULATED,
    ),
    depends_on(
        int_out!(141, "clunk.impacts", Some(0.0), None, "Final-drive impacts since clunk.windowStart", |o| sat(o
            .metrics
            .impacts())),
        ACCUMULATED,
    ),
    depends_on(
        int_out!(130, "solver.steps", Some(0.0), None, "Accepted integration steps since the start", |o| sat64(
            o.stats.accepted_steps
        )),
        ACCUMULATED,
    ),
    depends_on(
        int_out!(131, "solver.rhsEvaluations", Some(0.0), None, "Right-hand-side evaluations since the start", |o| {
            sat64(o.stats.rhs_evaluations)
        }),
        ACCUMULATED,
    ),
    depends_on(
        int_out!(132, "solver.events", Some(0.0), None, "Located switching events since the start", |o| sat64(
            o.stats.events
        )),
        ACCUMULATED,
    ),
    V {
        name: "clutch.sticking",
        vr: 150,
        causality: Causality::Output,
        variability: Variability::Discrete,
        unit: "",
        min: None,
        max: None,
        description: "Clutch damper friction sticking (exact contact model)",
        access: Access::BoolOutput(|o: &Observation| o.clutch_sticking),
        dependencies: Dependencies::OnStatesAnd(&[]),
        // The quasi-static start has the clutch friction sticking, whatever the knowns.
        initial_dependencies: Dependencies::On(&[]),
        derivative_of: None,
    },
    // --- calculated parameters -------------------------------------------------------
    calculated!(300, "inertia.wheelsVehicle", "kg.m2", "Wheels + vehicle inertia I_WV = I_wheels + m r_w^2", |d, p| p
        .inertia_wheels_vehicle()),
    calculated!(301, "ratio.gear3", "1", "3rd-gear ratio alpha_G = R_3O / R_3I", |d, p| p.ratio_gear3()),
    calculated!(302, "ratio.finalDrive", "1", "Final-drive ratio alpha_D = R_DF / R_FD", |d, p| p.ratio_final_drive()),
    calculated!(310, "modal.f1", "Hz", "1st elastic natural frequency of the linearised model (surging)", |d, p| d
        .modal_frequencies_hz[0]),
    calculated!(311, "modal.f2", "Hz", "2nd elastic natural frequency (gearbox mode)", |d, p| d.modal_frequencies_hz
        [1]),
    calculated!(312, "modal.f3", "Hz", "3rd elastic natural frequency (clutch-hub mode)", |d, p| d
        .modal_frequencies_hz[2]),
    calculated!(313, "modal.f4", "Hz", "4th elastic natural frequency", |d, p| d.modal_frequencies_hz[3]),
    calculated!(314, "modal.f5", "Hz", "5th elastic natural frequency", |d, p| d.modal_frequencies_hz[4]),
    calculated!(315, "modal.f6", "Hz", "6th elastic natural frequency", |d, p| d.modal_frequencies_hz[5]),
    // --- the named parameter set: first among the parameters, so that a restored FMU
    // state applies the set before the individual values saved with it -------------------
    V {
        name: "parameterSet",
        vr: 1103,
        causality: P,
        variability: FIXED,
        unit: "",
        min: Some(0.0),
        max: Some(1.0),
        description: "Named parameter set: 0 calibrated defaults (Table 1), 1 paper transients (also fitted to the clunk metrics of the paper's Tables 3 and 4). Setting it replaces the set's fitted values (final-drive stiffness and backlash, 3rd-gear backlash, both spline lashes, clutch.k11, k12, H1, H2, the three transaxle drags, damping.contactRatio): set it before individual values. Start values are the defaults'",
        access: Access::IntParam {
            get: |p: &Params| p.parameter_set as i32,
            set: |p: &mut Params, v: i32| ParameterSet::from_index(v).unwrap_or(ParameterSet::Calibrated).apply(p),
        },
        dependencies: Dependencies::Unstated,
        initial_dependencies: Dependencies::Unstated,
        derivative_of: None,
    },
    // --- parameters: inertias ---------------------------------------------------------
    real_param!(
        1000,
        "inertia.engine",
        inertia_engine,
        FIXED,
        "kg.m2",
        Some(1e-4),
        Some(10.0),
        "Engine + flywheel inertia I_EF"
    ),
    real_param!(
        1001,
        "inertia.clutchHub",
        inertia_clutch_hub,
        FIXED,
        "kg.m2",
        Some(1e-6),
        Some(1.0),
        "Clutch hub + driven disc inertia I_C"
    ),
    real_param!(
        1002,
        "inertia.inputShaft",
        inertia_input_shaft,
        FIXED,
        "kg.m2",
        Some(1e-6),
        Some(1.0),
        "Input shaft + speed gears inertia I_IS"
    ),
    real_param!(
        1003,
        "inertia.outputShaftA",
        inertia_output_shaft_a,
        FIXED,
        "kg.m2",
        Some(1e-6),
        Some(1.0),
        "Output shaft part at the 3rd-gear wheel I_OSa"
    ),
    real_param!(
        1004,
        "inertia.outputShaftB",
        inertia_output_shaft_b,
        FIXED,
        "kg.m2",
        Some(1e-6),
        Some(1.0),
        "Output shaft part at the final-drive pinion I_OSb"
    ),
    real_param!(
        1005,
        "inertia.differential",
        inertia_differential,
        FIXED,
        "kg.m2",
        Some(1e-5),
        Some(10.0),
        "Differential + final-drive wheel inertia I_DF"
    ),
    real_param!(
        1006,
        "inertia.wheels",
        inertia_wheels,
        FIXED,
        "kg.m2",
        POS,
        Some(100.0),
        "Rotating inertia of the four wheels"
    ),
    real_param!(1007, "vehicle.mass", vehicle_mass, FIXED, "kg", Some(1.0), Some(1.0e5), "Vehicle mass"),
    real_param!(
        1008,
        "vehicle.tyreRadius",
        tyre_radius,
        FIXED,
        "m",
        Some(0.05),
        Some(2.0),
        "Dynamic tyre rolling radius r_w"
    ),
    // --- clutch damper ------------------------------------------------------------------
    real_param!(
        1010,
        "clutch.k11",
        clutch_k11,
        FIXED,
        "N.m/rad",
        Some(1e-3),
        Some(1e6),
        "1st-stage (pre-damper) stiffness, positive side kC11"
    ),
    real_param!(
        1011,
        "clutch.k21",
        clutch_k21,
        FIXED,
        "N.m/rad",
        Some(1e-3),
        Some(1e6),
        "2nd-stage stiffness, positive side kC21"
    ),
    real_param!(
        1012,
        "clutch.k12",
        clutch_k12,
        FIXED,
        "N.m/rad",
        Some(1e-3),
        Some(1e6),
        "1st-stage stiffness, negative side kC12"
    ),
    real_param!(
        1013,
        "clutch.k22",
        clutch_k22,
        FIXED,
        "N.m/rad",
        Some(1e-3),
        Some(1e6),
        "2nd-stage stiffness, negative side kC22"
    ),
    real_param!(
        1014,
        "clutch.phi11",
        clutch_phi11,
        FIXED,
        "rad",
        Some(1e-6),
        Some(1.0),
        "Stage transition angle, positive side phi11"
    ),
    real_param!(
        1015,
        "clutch.phi12",
        clutch_phi12,
        FIXED,
        "rad",
        Some(-1.0),
        Some(-1e-6),
        "Stage transition angle, negative side phi12"
    ),
    real_param!(
        1016,
        "clutch.H1",
        clutch_h1,
        FIXED,
        "N.m",
        POS,
        Some(1e3),
        "Hysteresis (friction loop width) in the 1st stage H1"
    ),
    real_param!(1017, "clutch.H2", clutch_h2, FIXED, "N.m", POS, Some(1e3), "Hysteresis in the 2nd stage H2"),
    real_param!(
        1018,
        "clutch.frictionVelocityScale",
        friction_velocity_scale,
        FIXED,
        "rad/s",
        Some(1e-9),
        Some(10.0),
        "Smoothed contact model only: relative speed v_eps of sign(v) ~ (2/pi) atan(v / v_eps) in the friction"
    ),
    // --- lashes and contacts ----------------------------------------------------------------
    real_param!(
        1020,
        "inputSpline.stiffness",
        input_spline_stiffness,
        FIXED,
        "N.m/rad",
        Some(1.0),
        Some(1e9),
        "Hub-spline contact stiffness k_IS"
    ),
    real_param!(
        1021,
        "inputSpline.lash",
        input_spline_lash,
        FIXED,
        "rad",
        POS,
        Some(0.2),
        "Hub-spline lash, half the free play b_IS"
    ),
    real_param!(
        1022,
        "gear3.stiffness",
        gear3_stiffness,
        FIXED,
        "N/m",
        Some(1e3),
        Some(1e11),
        "3rd-gear mesh stiffness k_G"
    ),
    real_param!(
        1023,
        "gear3.backlash",
        gear3_backlash,
        FIXED,
        "m",
        POS,
        Some(1e-2),
        "3rd-gear backlash, half the free play b_G"
    ),
    real_param!(
        1024,
        "gear3.radiusInput",
        gear3_radius_input,
        FIXED,
        "m",
        Some(1e-3),
        Some(1.0),
        "3rd-gear input wheel base radius R_3I"
    ),
    real_param!(
        1025,
        "gear3.radiusOutput",
        gear3_radius_output,
        FIXED,
        "m",
        Some(1e-3),
        Some(1.0),
        "3rd-gear output wheel base radius R_3O"
    ),
    real_param!(
        1026,
        "outputShaft.stiffness",
        output_shaft_stiffness,
        FIXED,
        "N.m/rad",
        Some(1.0),
        Some(1e9),
        "Output shaft torsional stiffness k_OS"
    ),
    real_param!(
        1027,
        "finalDrive.stiffness",
        final_drive_stiffness,
        FIXED,
        "N/m",
        Some(1e3),
        Some(1e11),
        "Final-drive mesh stiffness k_D"
    ),
    real_param!(
        1028,
        "finalDrive.backlash",
        final_drive_backlash,
        FIXED,
        "m",
        POS,
        Some(1e-2),
        "Final-drive backlash, half the free play b_D"
    ),
    real_param!(
        1029,
        "finalDrive.radiusPinion",
        final_drive_radius_pinion,
        FIXED,
        "m",
        Some(1e-3),
        Some(1.0),
        "Final-drive pinion base radius R_FD"
    ),
    real_param!(
        1030,
        "finalDrive.radiusWheel",
        final_drive_radius_wheel,
        FIXED,
        "m",
        Some(1e-3),
        Some(1.0),
        "Final-drive wheel base radius R_DF"
    ),
    real_param!(
        1031,
        "driveShaft.stiffness",
        drive_shaft_stiffness,
        FIXED,
        "N.m/rad",
        Some(1.0),
        Some(1e9),
        "Drive-shaft spline + half-shafts stiffness k_DS"
    ),
    real_param!(
        1032,
        "driveShaft.lash",
        drive_shaft_lash,
        FIXED,
        "rad",
        POS,
        Some(0.2),
        "Drive-shaft spline lash, half the free play b_DS"
    ),
    // --- transaxle drag ------------------------------------------------------------------------
    real_param!(
        1040,
        "transaxle.dragInputShaft",
        drag_input_shaft,
        FIXED,
        "N.m",
        POS,
        Some(100.0),
        "Reference drag on the input shaft T_D0,1"
    ),
    real_param!(
        1041,
        "transaxle.dragOutputShaft",
        drag_output_shaft,
        FIXED,
        "N.m",
        POS,
        Some(100.0),
        "Reference drag on the output shaft T_D0,2"
    ),
    real_param!(
        1042,
        "transaxle.dragDifferential",
        drag_differential,
        FIXED,
        "N.m",
        POS,
        Some(100.0),
        "Reference drag on the differential T_D0,3"
    ),
    real_param!(
        1043,
        "transaxle.oilTemperature",
        oil_temperature,
        TUNABLE,
        "K",
        Some(220.0),
        Some(450.0),
        "Gearbox oil temperature"
    ),
    real_param!(
        1044,
        "transaxle.referenceTemperature",
        drag_reference_temperature,
        FIXED,
        "K",
        Some(220.0),
        Some(450.0),
        "Oil temperature at which the temperature factor of the drag is 1"
    ),
    real_param!(
        1045,
        "transaxle.temperatureCoefficient",
        drag_temperature_coefficient,
        FIXED,
        "1/K",
        Some(0.0),
        Some(0.2),
        "d in g_Gamma = exp(-d (T - T_ref))"
    ),
    real_param!(
        1046,
        "transaxle.referenceSpeed",
        drag_reference_speed,
        FIXED,
        "rad/s",
        Some(1.0),
        Some(2000.0),
        "Engine speed at which the speed factor of the drag is 1"
    ),
    real_param!(
        1047,
        "transaxle.a1",
        drag_a1,
        FIXED,
        "1",
        POS,
        Some(10.0),
        "Constant part a1 of g_Omega = a1 + a2 s + a3 s^2"
    ),
    real_param!(1048, "transaxle.a2", drag_a2, FIXED, "1", POS, Some(10.0), "Linear part a2 of g_Omega"),
    real_param!(1049, "transaxle.a3", drag_a3, FIXED, "1", POS, Some(10.0), "Quadratic part a3 of g_Omega"),
    // --- road load -----------------------------------------------------------------------------
    real_param!(
        1050,
        "road.rollingCoefficient",
        rolling_coefficient,
        FIXED,
        "1",
        POS,
        Some(0.1),
        "Rolling resistance coefficient"
    ),
    real_param!(1051, "road.dragArea", drag_area, FIXED, "m2", POS, Some(10.0), "Aerodynamic drag area C_d A"),
    real_param!(1052, "road.airDensity", air_density, FIXED, "kg/m3", POS, Some(2.0), "Air density"),
    real_param!(
        1053,
        "road.grade",
        road_grade,
        TUNABLE,
        "rad",
        Some(-0.5),
        Some(0.5),
        "Road grade angle, positive uphill"
    ),
    real_param!(1054, "road.brakeTorque", brake_torque, TUNABLE, "N.m", POS, Some(1e4), "Brake torque at the wheels"),
    // --- damping and numerics --------------------------------------------------------------------
    real_param!(
        1060,
        "damping.ratio",
        damping_ratio,
        FIXED,
        "1",
        POS,
        Some(1.0),
        "Viscous damping ratio zeta (modal or per element)"
    ),
    real_param!(
        1064,
        "damping.contactRatio",
        contact_damping_ratio,
        FIXED,
        "1",
        POS,
        Some(1.0),
        "Contact dampers on the four lashes on top of the damping model, acting only in contact: ratio of critical damping of each lash's two-body oscillator (0: none, the paper's model)"
    ),
    real_param!(
        1061,
        "contact.sigma",
        smoothing_sigma,
        FIXED,
        "1",
        Some(1.0),
        Some(1e12),
        "Smoothed contact model only: sigma of (2/pi) atan(sigma x), x normalised by the element clearance"
    ),
    real_param!(
        1062,
        "solver.tolerance",
        tolerance,
        FIXED,
        "1",
        Some(1e-12),
        Some(1e-2),
        "Relative error tolerance of the integrator"
    ),
    real_param!(
        1065,
        "solver.fixedStep",
        fixed_step,
        FIXED,
        "s",
        Some(0.0),
        Some(1e-3),
        "Real-time mode: a fixed internal step, each communication step split evenly into steps of at most this, accepted without error control, with at most 4 located events per step (0 = adaptive stepping under solver.tolerance, the default). Must be inside the method's stability limit (about 9.6e-5 s for RK4(3) with the default parameters)"
    ),
    real_param!(
        1063,
        "init.engineSpeed",
        initial_engine_speed,
        FIXED,
        "rad/s",
        Some(0.0),
        Some(1200.0),
        "Engine speed of the consistent initial state"
    ),
    real_param!(
        1070,
        "clunk.windowStart",
        clunk_window_start,
        TUNABLE,
        "s",
        POS,
        None,
        "Time from which the clunk metrics are measured (set it to the start of the torque event); the default 0 s measures from the start of the run"
    ),
    real_param!(
        1071,
        "clunk.impactWindow",
        clunk_impact_window,
        FIXED,
        "s",
        Some(1e-5),
        Some(1.0),
        "Longest impact pulse: Q1 and Q3 are taken over each pulse, ended here at the latest"
    ),
    V {
        name: "contact.model",
        vr: 1100,
        causality: P,
        variability: FIXED,
        unit: "",
        min: Some(0.0),
        max: Some(1.0),
        description: "Contact laws: 0 exact piecewise with located switching points, 1 smoothed with sigma (paper)",
        access: Access::IntParam {
            get: |p: &Params| p.contact_model as i32,
            set: |p: &mut Params, v: i32| {
                p.contact_model = if v == 0 { ContactModel::Exact } else { ContactModel::Smoothed }
            },
        },
        dependencies: Dependencies::Unstated,
        initial_dependencies: Dependencies::Unstated,
        derivative_of: None,
    },
    V {
        name: "damping.model",
        vr: 1101,
        causality: P,
        variability: FIXED,
        unit: "",
        min: Some(0.0),
        max: Some(1.0),
        description: "Damping: 0 constant modal matrix of the linearised model (paper), 1 element dampers acting in contact only",
        access: Access::IntParam {
            get: |p: &Params| p.damping_model as i32,
            set: |p: &mut Params, v: i32| {
                p.damping_model = if v == 0 { DampingModel::ModalConstant } else { DampingModel::ElementContact }
            },
        },
        dependencies: Dependencies::Unstated,
        initial_dependencies: Dependencies::Unstated,
        derivative_of: None,
    },
    V {
        name: "solver.method",
        vr: 1102,
        causality: P,
        variability: FIXED,
        unit: "",
        min: Some(0.0),
        max: Some(2.0),
        description: "Integration method: 0 RK4(3), 4 right-hand sides per step; 1 Dormand-Prince 5(4), 6 per step, the faster from about 1e-7 down; 2 exact stepping of each contact configuration's linear dynamics (exact contact model with modal damping; otherwise RK4(3))",
        access: Access::IntParam {
            get: |p: &Params| p.solver_method as i32,
            set: |p: &mut Params, v: i32| {
                p.solver_method = match v {
                    0 => Method::Rk43,
                    1 => Method::Dopri5,
                    _ => Method::Exact,
                }
            },
        },
        dependencies: Dependencies::Unstated,
        initial_dependencies: Dependencies::Unstated,
        derivative_of: None,
    },
    V {
        name: "road.enabled",
        vr: 1200,
        causality: P,
        variability: FIXED,
        unit: "",
        min: None,
        max: None,
        description: "Internal road-load model on (roadDragTorque is always added)",
        access: Access::BoolParam {
            get: |p: &Params| p.road_load_enabled,
            set: |p: &mut Params, v: bool| p.road_load_enabled = v,
        },
        dependencies: Dependencies::Unstated,
        initial_dependencies: Dependencies::Unstated,
        derivative_of: None,
    },
];

// --- what the layout generates: per body, per element, per lash ----------------------
// Names and texts are made once, when the table is first read, and live as long
// as the process (the FMI layer holds `&'static str`s).

fn leak(s: String) -> &'static str {
    Box::leak(s.into_boxed_str())
}

fn capitalised(s: &str) -> String {
    let mut c = s.chars();
    c.next().map_or_else(String::new, |first| first.to_uppercase().chain(c).collect())
}

/// The variable name of element `e`'s coordinate, a continuous state.
fn coordinate_name(e: usize) -> String {
    match kind(e) {
        Kind::Clutch => "clutch.deflection".into(),
        Kind::Shaft(s) => format!("{}.deflection", SHAFT_NAMES[s]),
        Kind::Lash(l) => format!("lash.{}.displacement", LASH_NAMES[l]),
    }
}

fn speed_name(b: usize) -> String {
    format!("speed.{}", BODY_NAMES[b].name)
}

/// Unit of the `order`-th time derivative of element `e`'s coordinate: along
/// the line of action at a gear mesh, an angle otherwise.
fn coordinate_unit(e: usize, order: usize) -> &'static str {
    let units = if ELEMENTS[e].mesh { ["m", "m/s", "m/s2"] } else { ["rad", "rad/s", "rad/s2"] };
    units[order]
}

/// The inputs that move what acts on these bodies directly, besides the
/// states: the engine torque acts on its body and, through the clutch's
/// friction while it sticks, on the body the clutch drives; the road drag on
/// the wheels.
fn acting_inputs(bodies: &[usize]) -> Dependencies {
    let mut inputs = Vec::new();
    if bodies.iter().any(|&b| b == ENGINE_TORQUE_BODY || b == ELEMENTS[CLUTCH].driven) {
        inputs.push(ENGINE_TORQUE_INPUT);
    }
    if bodies.contains(&ROAD_DRAG_BODY) {
        inputs.push(ROAD_DRAG_INPUT);
    }
    Dependencies::OnStatesAnd(inputs.leak())
}

/// The continuous states of Model Exchange, in relative coordinates
/// (src/fmu/model_exchange.rs): each element's coordinate, then their rates,
/// then the wheel speed.
pub static STATES: LazyLock<Vec<&'static str>> = LazyLock::new(|| {
    let coordinates = (0..N_ELEMENTS).map(coordinate_name);
    let rates = (0..N_ELEMENTS).map(|e| format!("der({})", coordinate_name(e)));
    let states: Vec<_> = coordinates.chain(rates).chain([speed_name(WHEELS)]).map(leak).collect();
    assert_eq!((states.len(), WHEEL_SPEED), (N_STATES, 2 * N_ELEMENTS), "the states as Model Exchange orders them");
    states
});

/// Their derivatives, in the same order: a rate state's is `der(<coordinate>,2)`.
pub static DERIVATIVES: LazyLock<Vec<&'static str>> = LazyLock::new(|| {
    let rates = (0..N_ELEMENTS).map(|e| format!("der({})", coordinate_name(e)));
    let second = (0..N_ELEMENTS).map(|e| format!("der({},2)", coordinate_name(e)));
    rates.chain(second).chain([format!("der({})", speed_name(WHEELS))]).map(leak).collect()
});

/// A continuous output read from entry `index` of an observed array.
fn real_output_at(
    vr: u32,
    name: String,
    unit: &'static str,
    description: String,
    get: fn(&Observation, &Params, usize) -> f64,
    index: usize,
) -> V {
    V {
        name: leak(name),
        vr,
        causality: Causality::Output,
        variability: Variability::Continuous,
        unit,
        min: None,
        max: None,
        description: leak(description),
        access: Access::RealOutputAt { get, index },
        dependencies: Dependencies::OnStatesAnd(&[]),
        initial_dependencies: Dependencies::OnParametersAnd(INPUTS),
        derivative_of: None,
    }
}

/// `v` as the derivative of the continuous state `state`, a local variable.
fn derivative(mut v: V, state: String) -> V {
    v.causality = Causality::Local;
    v.derivative_of = Some(leak(state));
    v
}

/// References for generated variables: one block per kind, one reference per
/// body, element or lash, with room for a layout that grows.
const BLOCK: u32 = 10;
const SPEEDS: u32 = 200;
const ACCELERATIONS: u32 = SPEEDS + BLOCK;
const COORDINATES: u32 = ACCELERATIONS + BLOCK;
const RATES: u32 = COORDINATES + BLOCK;
const RATES_OF_RATES: u32 = RATES + BLOCK;
const CONTACTS: u32 = 110;
const IMPACTS: u32 = CONTACTS + BLOCK;
const _: () = assert!(
    N_BODIES as u32 <= BLOCK
        && N_ELEMENTS as u32 <= BLOCK
        && N_LASHES as u32 <= BLOCK
        && RATES_OF_RATES + BLOCK <= 300
        && IMPACTS + BLOCK <= 130
);

/// Reference `index` of the block from `first`.
fn in_block(first: u32, index: usize) -> u32 {
    first + index as u32
}

/// Speeds and body accelerations.
fn per_body() -> Vec<V> {
    let mut vars = Vec::new();
    for (b, body) in BODY_NAMES.iter().enumerate() {
        let speed = real_output_at(
            in_block(SPEEDS, b),
            speed_name(b),
            "rad/s",
            format!("{} speed", capitalised(body.noun)),
            |o, _, b| o.speed[b],
            b,
        );
        vars.push(at_start(speed, RIGID_START));
    }
    for (b, body) in BODY_NAMES.iter().enumerate() {
        let mut accel = real_output_at(
            in_block(ACCELERATIONS, b),
            format!("der({})", speed_name(b)),
            "rad/s2",
            format!("{} angular acceleration", capitalised(body.noun)),
            |o, _, b| o.loads.accel[b],
            b,
        );
        accel.dependencies = acting_inputs(&[b]);
        accel.causality = Causality::Local;
        // Of the speeds, only the wheels' is a state of Model Exchange.
        vars.push(if b == WHEELS { derivative(accel, speed_name(b)) } else { accel });
    }
    vars
}

/// Element coordinates, their rates and the rates' rates.
fn per_element() -> Vec<V> {
    let mut vars = Vec::new();
    for (e, c) in ELEMENT_COORDINATES.iter().enumerate() {
        let name = coordinate_name(e);
        let description = format!("{} {}", capitalised(c.noun), c.definition);
        vars.push(real_output_at(
            in_block(COORDINATES, e),
            name,
            coordinate_unit(e, 0),
            description,
            |o, _, e| o.deflection[e],
            e,
        ));
    }
    for (e, c) in ELEMENT_COORDINATES.iter().enumerate() {
        let name = format!("der({})", coordinate_name(e));
        let rate = real_output_at(
            in_block(RATES, e),
            name.clone(),
            coordinate_unit(e, 1),
            format!("Rate of the {}", c.noun),
            |o, _, e| o.loads.rates[e],
            e,
        );
        // A rate is a state of its own: the coordinate's derivative is it alone.
        let rate = depends_on(rate, Dependencies::On(vec![leak(name)].leak()));
        vars.push(at_start(derivative(rate, coordinate_name(e)), RIGID_START));
    }
    for (e, c) in ELEMENT_COORDINATES.iter().enumerate() {
        let joint = ELEMENTS[e];
        let mut second = real_output_at(
            in_block(RATES_OF_RATES, e),
            format!("der({},2)", coordinate_name(e)),
            coordinate_unit(e, 2),
            format!("Rate of the {}'s rate", c.noun),
            |o, _, e| o.rate_derivatives[e],
            e,
        );
        second.dependencies = acting_inputs(&[joint.driving, joint.driven]);
        vars.push(derivative(second, format!("der({})", coordinate_name(e))));
    }
    vars
}

/// Contact states and impact counts.
fn per_lash() -> Vec<V> {
    let int_output = |vr: u32, name: String, min: f64, max: Option<f64>, description: String, get, l| V {
        name: leak(name),
        vr,
        causality: Causality::Output,
        variability: Variability::Discrete,
        unit: "",
        min: Some(min),
        max,
        description: leak(description),
        access: Access::IntOutputAt { get, index: l },
        dependencies: Dependencies::OnStatesAnd(&[]),
        initial_dependencies: Dependencies::OnParametersAnd(INPUTS),
        derivative_of: None,
    };
    let contacts = (0..N_LASHES).map(|l| {
        int_output(
            in_block(CONTACTS, l),
            format!("lash.{}.contact", LASH_NAMES[l]),
            -1.0,
            Some(1.0),
            format!("Contact across the {}: -1 coast flank, 0 free, +1 drive flank", LASH_NOUNS[l]),
            |o: &Observation, l| o.contact[l].as_i32(),
            l,
        )
    });
    let impacts = (0..N_LASHES).map(|l| {
        let v = int_output(
            in_block(IMPACTS, l),
            format!("lash.{}.impacts", LASH_NAMES[l]),
            0.0,
            None,
            format!("Contact closings (impacts) across the {} since the start", LASH_NOUNS[l]),
            |o: &Observation, l| sat(o.impacts.count[l]),
            l,
        );
        depends_on(v, ACCUMULATED)
    });
    contacts.chain(impacts).collect()
}

/// The whole table: time and the inputs first, then what the layout
/// generates, then the rest as listed (outputs, then parameters).
pub static VARIABLES: LazyLock<Vec<V>> = LazyLock::new(|| {
    let (head, rest) = LISTED.split_at(1 + INPUTS.len());
    [head.to_vec(), per_body(), per_element(), per_lash(), rest.to_vec()].concat()
});

fn sat(v: u32) -> i32 {
    i32::try_from(v).unwrap_or(i32::MAX)
}

fn sat64(v: u64) -> i32 {
    i32::try_from(v).unwrap_or(i32::MAX)
}

pub static TABLE: LazyLock<VariableTable<DrivelineFmu>> = LazyLock::new(|| VariableTable::new(&VARIABLES));

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn q4_is_described_with_the_metrics_own_labels() {
        use crate::metrics::ImpactNature;
        let v = VARIABLES.iter().find(|v| v.name == "clunk.Q4").unwrap();
        let listed: Vec<String> = (1..=4).map(|code| format!("{code} {}", ImpactNature::label_of_code(code))).collect();
        assert!(v.description.ends_with(&format!("0 none, {}", listed.join(", "))), "{}", v.description);
    }

    #[test]
    fn every_elastic_mode_has_its_frequency() {
        use crate::model::layout::N_ELASTIC_MODES;
        let listed: Vec<&str> = VARIABLES.iter().filter(|v| v.name.starts_with("modal.f")).map(|v| v.name).collect();
        let expected: Vec<String> = (1..=N_ELASTIC_MODES).map(|m| format!("modal.f{m}")).collect();
        assert_eq!(listed, expected);
    }

    #[test]
    fn the_table_indexes_with_unique_names_and_value_references() {
        // VariableTable::new stops on a duplicate name or reference.
        assert_eq!(TABLE.variables.len(), VARIABLES.len());
        for v in VARIABLES.iter() {
            assert_eq!(TABLE.find(v.vr).map(|w| w.name), Some(v.name));
        }
    }

    #[test]
    fn defaults_lie_in_their_ranges() {
        let p = Params::default();
        for v in VARIABLES.iter() {
            let value = match v.access {
                Access::RealParam { get, .. } => get(&p),
                Access::IntParam { get, .. } => f64::from(get(&p)),
                Access::Input { start, .. } => start,
                _ => continue,
            };
            assert!(v.min.is_none_or(|m| value >= m) && v.max.is_none_or(|m| value <= m), "{} = {value}", v.name);
        }
    }

    #[test]
    fn the_parameter_set_selector_applies_its_set_and_comes_before_the_values() {
        let selector = VARIABLES.iter().position(|v| v.name == "parameterSet").expect("declared");
        let Access::IntParam { get, set } = VARIABLES[selector].access else { panic!("an Integer parameter") };
        let mut p = Params::default();
        set(&mut p, 1);
        assert_eq!((get(&p), &p), (1, &crate::model::parameter_sets::paper_transients()));
        set(&mut p, 0);
        assert_eq!((get(&p), &p), (0, &Params::default()));
        // A restored FMU state sets the parameters in table order: the set
        // first, then every value saved with it, an individual override included.
        let first_value = VARIABLES
            .iter()
            .position(|v| matches!(v.access, Access::RealParam { .. } | Access::BoolParam { .. }))
            .expect("parameters");
        assert!(selector < first_value);
    }

    #[test]
    fn every_real_parameter_setter_writes_what_its_getter_reads() {
        for v in VARIABLES.iter() {
            if let Access::RealParam { get, set } = v.access {
                let mut p = Params::default();
                let x = get(&p) * 0.5 + 0.123;
                set(&mut p, x);
                assert_eq!(get(&p), x, "{}", v.name);
                // ...and nothing else: every other parameter keeps its default
                let d = Params::default();
                for w in VARIABLES.iter() {
                    if let Access::RealParam { get: g2, .. } = w.access
                        && w.name != v.name
                    {
                        assert_eq!(g2(&p), g2(&d), "setting {} changed {}", v.name, w.name);
                    }
                }
            }
        }
    }
}
