//! The variable table of DrivelineClunk: the one place where every FMI variable
//! is declared with its value reference, name, causality, variability, unit,
//! range, description and the Rust data it reads or writes.
//! `modelDescription.xml` is generated from it and the FMI getters and setters
//! dispatch through it. Value references are unique across types: Reals below
//! 100 and from 300, Integers from 100 (outputs) and 1100 (parameters),
//! Booleans from 150 and 1200.

use std::sync::LazyLock;

pub use clunk_fmi2::variables::{Access, Causality, Dependencies, VarType, Variability, Variable, VariableTable};

use super::{Derived, DrivelineFmu, ENGINE_TORQUE, ROAD_DRAG};
use crate::model::driveline::{DRIVE_SHAFT, FINAL_DRIVE, GEAR3, INPUT_SPLINE};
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
            dependencies: Dependencies::On(STATES),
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
            dependencies: Dependencies::On(STATES),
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

/// The continuous states of Model Exchange, in relative coordinates
/// (src/fmu/model_exchange.rs): the six element deflections, their six rates,
/// then the wheel speed.
pub const STATES: &[&str] = &STATE_NAMES;
const STATE_NAMES: [&str; 13] = [
    "clutch.deflection",
    "lash.inputSpline.displacement",
    "lash.gear3.displacement",
    "outputShaft.deflection",
    "lash.finalDrive.displacement",
    "lash.driveShaft.displacement",
    "der(clutch.deflection)",
    "der(lash.inputSpline.displacement)",
    "der(lash.gear3.displacement)",
    "der(outputShaft.deflection)",
    "der(lash.finalDrive.displacement)",
    "der(lash.driveShaft.displacement)",
    "speed.wheels",
];
/// Their derivatives, in the same order.
pub const DERIVATIVES: &[&str] = &[
    "der(clutch.deflection)",
    "der(lash.inputSpline.displacement)",
    "der(lash.gear3.displacement)",
    "der(outputShaft.deflection)",
    "der(lash.finalDrive.displacement)",
    "der(lash.driveShaft.displacement)",
    "der(clutch.deflection,2)",
    "der(lash.inputSpline.displacement,2)",
    "der(lash.gear3.displacement,2)",
    "der(outputShaft.deflection,2)",
    "der(lash.finalDrive.displacement,2)",
    "der(lash.driveShaft.displacement,2)",
    "der(speed.wheels)",
];

/// The states and one input.
const fn states_and(input: &'static str) -> [&'static str; 14] {
    let mut all = [input; 14];
    let mut i = 0;
    while i < STATE_NAMES.len() {
        all[i] = STATE_NAMES[i];
        i += 1;
    }
    all
}

/// What depends directly on an input besides the states: the engine torque
/// acts on the engine and, through the clutch friction while it sticks, on the
/// hub; the extra road drag acts on the wheels.
const STATES_AND_ENGINE_TORQUE: &[&str] = &states_and("engineTorque");
const STATES_AND_ROAD_DRAG: &[&str] = &states_and("roadDragTorque");
/// Counters and metrics accumulate over the run: no direct dependency.
const ACCUMULATED: &[&str] = &[];

/// `v` with its direct dependencies stated. What accumulates over the run
/// (no direct dependency) starts from zero: no initial dependency either.
const fn depends_on(mut v: V, on: &'static [&'static str]) -> V {
    v.dependencies = Dependencies::On(on);
    if on.is_empty() {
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
const INPUTS: &[&str] = &["engineTorque", "roadDragTorque"];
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
const ROAD: Dependencies = Dependencies::OnParametersAnd(&["roadDragTorque"]);

/// `v` as a local variable: not one of the outputs.
const fn local(mut v: V) -> V {
    v.causality = Causality::Local;
    v
}

/// `v` as the derivative of the rate state `state`, moving with `on`.
const fn rate_derivative(v: V, state: &'static str, on: &'static [&'static str]) -> V {
    derivative(depends_on(v, on), state)
}

/// `v` as the derivative of the continuous state `state`.
const fn derivative(mut v: V, state: &'static str) -> V {
    v.causality = Causality::Local;
    v.derivative_of = Some(state);
    v
}

const POS: Option<f64> = Some(0.0);

/// Speed ratio from the engine to the differential, alpha_G alpha_D.
fn overall_ratio(p: &Params) -> f64 {
    p.ratio_gear3() * p.ratio_final_drive()
}

pub static VARIABLES: &[V] = &[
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
    // --- outputs: speeds -------------------------------------------------------
    at_start(real_out!(10, "speed.engine", "rad/s", "Engine + flywheel speed", |o, p| o.speed[0]), RIGID_START),
    at_start(real_out!(11, "speed.clutchHub", "rad/s", "Clutch hub speed", |o, p| o.speed[1]), RIGID_START),
    at_start(real_out!(12, "speed.inputShaft", "rad/s", "Input shaft speed", |o, p| o.speed[2]), RIGID_START),
    at_start(
        real_out!(13, "speed.outputShaftA", "rad/s", "Output shaft speed at the 3rd-gear wheel", |o, p| o.speed[3]),
        RIGID_START,
    ),
    at_start(
        real_out!(14, "speed.outputShaftB", "rad/s", "Output shaft speed at the final-drive pinion", |o, p| o.speed[4]),
        RIGID_START,
    ),
    at_start(
        real_out!(15, "speed.differential", "rad/s", "Differential (final-drive wheel) speed", |o, p| o.speed[5]),
        RIGID_START,
    ),
    at_start(real_out!(16, "speed.wheels", "rad/s", "Wheel speed", |o, p| o.speed[6]), RIGID_START),
    at_start(
        real_out!(17, "speed.engine_rpm", "rpm", "Engine speed in revolutions per minute", |o, p| o.speed[0] * 30.0
            / std::f64::consts::PI),
        RIGID_START,
    ),
    at_start(
        real_out!(18, "vehicleSpeed", "m/s", "Vehicle speed (wheel speed times tyre radius)", |o, p| o.speed[6]
            * p.tyre_radius),
        RIGID_START,
    ),
    at_start(
        real_out!(
            19,
            "speedReferred.differential",
            "rad/s",
            "Differential speed referred to the engine, alpha_G alpha_D w_DF",
            |o, p| o.speed[5] * overall_ratio(p)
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
        real_out!(31, "torque.clutch", "N.m", "Clutch damper torque T_C = T_S + T_H", |o, p| o.loads.element[0]),
        STATES_AND_ENGINE_TORQUE,
    ),
    depends_on(
        real_out!(32, "torque.clutchFriction", "N.m", "Clutch hysteresis (friction) torque T_H", |o, p| o
            .loads
            .clutch_friction),
        STATES_AND_ENGINE_TORQUE,
    ),
    real_out!(33, "torque.inputSpline", "N.m", "Input hub-spline torque T_IS", |o, p| o.loads.element[1]),
    real_out!(34, "force.gear3", "N", "3rd-gear mesh force F_G along the line of action", |o, p| o.loads.element[2]),
    real_out!(35, "torque.outputShaft", "N.m", "Output shaft torque T_OS", |o, p| o.loads.element[3]),
    real_out!(36, "force.finalDrive", "N", "Final-drive mesh force F_D", |o, p| o.loads.element[4]),
    real_out!(37, "torque.finalDrive", "N.m", "Final-drive torque on the differential R_DF F_D", |o, p| o
        .loads
        .element[4]
        * p.final_drive_radius_wheel),
    real_out!(38, "torque.driveShaft", "N.m", "Drive-shaft (spline + half-shafts) torque T_DS", |o, p| o.loads.element
        [5]),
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
        real_out!(50, "accel.engine", "rad/s2", "Engine + flywheel angular acceleration", |o, p| o.loads.accel[0]),
        STATES_AND_ENGINE_TORQUE,
    ),
    real_out!(51, "accel.differential", "rad/s2", "Differential angular acceleration", |o, p| o.loads.accel[5]),
    // --- outputs: deflections ----------------------------------------------------
    real_out!(60, "clutch.deflection", "rad", "Clutch damper deflection theta_EF - theta_C", |o, p| o
        .clutch_deflection),
    real_out!(
        61,
        "lash.inputSpline.displacement",
        "rad",
        "Relative displacement across the hub spline theta_C - theta_IS",
        |o, p| o.lash_displacement[INPUT_SPLINE]
    ),
    real_out!(
        62,
        "lash.gear3.displacement",
        "m",
        "Relative displacement across the 3rd gear R_3I theta_IS - R_3O theta_OSa",
        |o, p| o.lash_displacement[GEAR3]
    ),
    real_out!(
        63,
        "lash.finalDrive.displacement",
        "m",
        "Relative displacement across the final drive R_FD theta_OSb - R_DF theta_DF",
        |o, p| o.lash_displacement[FINAL_DRIVE]
    ),
    real_out!(
        64,
        "lash.driveShaft.displacement",
        "rad",
        "Relative displacement across the drive shaft theta_DF - theta_WV",
        |o, p| o.lash_displacement[DRIVE_SHAFT]
    ),
    real_out!(
        65,
        "displacement.inputShaftToDifferential",
        "rad",
        "theta_IS - alpha_G alpha_D theta_DF (paper Figure 7e), from the deflections in between",
        |o, p| o.lash_displacement[GEAR3] / p.gear3_radius_input
            + p.ratio_gear3()
                * (o.output_shaft_deflection + o.lash_displacement[FINAL_DRIVE] / p.final_drive_radius_pinion)
    ),
    real_out!(66, "outputShaft.deflection", "rad", "Output shaft twist theta_OSa - theta_OSb", |o, p| o
        .output_shaft_deflection),
    // --- derivatives of the continuous states (Model Exchange) ----------------------
    at_start(
        derivative(
            depends_on(
                real_out!(80, "der(clutch.deflection)", "rad/s", "Rate of the clutch damper deflection", |o, p| o
                    .loads
                    .rates[0]),
                &["der(clutch.deflection)"],
            ),
            "clutch.deflection",
        ),
        RIGID_START,
    ),
    at_start(
        derivative(
            depends_on(
                real_out!(
                    81,
                    "der(lash.inputSpline.displacement)",
                    "rad/s",
                    "Rate of the hub-spline displacement",
                    |o, p| o.loads.rates[1]
                ),
                &["der(lash.inputSpline.displacement)"],
            ),
            "lash.inputSpline.displacement",
        ),
        RIGID_START,
    ),
    at_start(
        derivative(
            depends_on(
                real_out!(
                    82,
                    "der(lash.gear3.displacement)",
                    "m/s",
                    "Rate of the 3rd-gear mesh displacement",
                    |o, p| o.loads.rates[2]
                ),
                &["der(lash.gear3.displacement)"],
            ),
            "lash.gear3.displacement",
        ),
        RIGID_START,
    ),
    at_start(
        derivative(
            depends_on(
                real_out!(83, "der(outputShaft.deflection)", "rad/s", "Rate of the output shaft twist", |o, p| o
                    .loads
                    .rates[3]),
                &["der(outputShaft.deflection)"],
            ),
            "outputShaft.deflection",
        ),
        RIGID_START,
    ),
    at_start(
        derivative(
            depends_on(
                real_out!(
                    84,
                    "der(lash.finalDrive.displacement)",
                    "m/s",
                    "Rate of the final-drive mesh displacement",
                    |o, p| o.loads.rates[4]
                ),
                &["der(lash.finalDrive.displacement)"],
            ),
            "lash.finalDrive.displacement",
        ),
        RIGID_START,
    ),
    at_start(
        derivative(
            depends_on(
                real_out!(
                    85,
                    "der(lash.driveShaft.displacement)",
                    "rad/s",
                    "Rate of the drive-shaft displacement",
                    |o, p| o.loads.rates[5]
                ),
                &["der(lash.driveShaft.displacement)"],
            ),
            "lash.driveShaft.displacement",
        ),
        RIGID_START,
    ),
    local(depends_on(
        real_out!(86, "der(speed.engine)", "rad/s2", "Engine + flywheel angular acceleration", |o, p| o.loads.accel[0]),
        STATES_AND_ENGINE_TORQUE,
    )),
    local(depends_on(
        real_out!(87, "der(speed.clutchHub)", "rad/s2", "Clutch hub angular acceleration", |o, p| o.loads.accel[1]),
        STATES_AND_ENGINE_TORQUE,
    )),
    local(real_out!(88, "der(speed.inputShaft)", "rad/s2", "Input shaft angular acceleration", |o, p| o.loads.accel[2])),
    local(real_out!(
        89,
        "der(speed.outputShaftA)",
        "rad/s2",
        "Output shaft (3rd-gear part) angular acceleration",
        |o, p| o.loads.accel[3]
    )),
    local(real_out!(
        90,
        "der(speed.outputShaftB)",
        "rad/s2",
        "Output shaft (pinion part) angular acceleration",
        |o, p| o.loads.accel[4]
    )),
    local(real_out!(91, "der(speed.differential)", "rad/s2", "Differential angular acceleration", |o, p| o
        .loads
        .accel[5])),
    derivative(
        depends_on(
            real_out!(92, "der(speed.wheels)", "rad/s2", "Wheels + vehicle angular acceleration", |o, p| o.loads.accel
                [6]),
            STATES_AND_ROAD_DRAG,
        ),
        "speed.wheels",
    ),
    // Second derivatives of the deflections: the derivatives of the rate states
    // (the engine torque reaches the engine and hub, the road drag the wheels).
    rate_derivative(
        real_out!(93, "der(clutch.deflection,2)", "rad/s2", "Rate of the clutch damper deflection's rate", |o, p| o
            .rate_derivatives[0]),
        "der(clutch.deflection)",
        STATES_AND_ENGINE_TORQUE,
    ),
    rate_derivative(
        real_out!(
            94,
            "der(lash.inputSpline.displacement,2)",
            "rad/s2",
            "Rate of the hub-spline displacement's rate",
            |o, p| o.rate_derivatives[1]
        ),
        "der(lash.inputSpline.displacement)",
        STATES_AND_ENGINE_TORQUE,
    ),
    rate_derivative(
        real_out!(
            95,
            "der(lash.gear3.displacement,2)",
            "m/s2",
            "Rate of the 3rd-gear mesh displacement's rate",
            |o, p| o.rate_derivatives[2]
        ),
        "der(lash.gear3.displacement)",
        STATES,
    ),
    rate_derivative(
        real_out!(96, "der(outputShaft.deflection,2)", "rad/s2", "Rate of the output shaft twist's rate", |o, p| o
            .rate_derivatives[3]),
        "der(outputShaft.deflection)",
        STATES,
    ),
    rate_derivative(
        real_out!(
            97,
            "der(lash.finalDrive.displacement,2)",
            "m/s2",
            "Rate of the final-drive mesh displacement's rate",
            |o, p| o.rate_derivatives[4]
        ),
        "der(lash.finalDrive.displacement)",
        STATES,
    ),
    rate_derivative(
        real_out!(
            98,
            "der(lash.driveShaft.displacement,2)",
            "rad/s2",
            "Rate of the drive-shaft displacement's rate",
            |o, p| o.rate_derivatives[5]
        ),
        "der(lash.driveShaft.displacement)",
        STATES_AND_ROAD_DRAG,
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
    // --- integer outputs -----------------------------------------------------------
    int_out!(
        110,
        "lash.inputSpline.contact",
        Some(-1.0),
        Some(1.0),
        "Hub-spline contact: -1 coast flank, 0 free, +1 drive flank",
        |o| o.contact[INPUT_SPLINE].as_i32()
    ),
    int_out!(
        111,
        "lash.gear3.contact",
        Some(-1.0),
        Some(1.0),
        "3rd-gear contact: -1 coast flank, 0 free, +1 drive flank",
        |o| o.contact[GEAR3].as_i32()
    ),
    int_out!(
        112,
        "lash.finalDrive.contact",
        Some(-1.0),
        Some(1.0),
        "Final-drive contact: -1 coast flank, 0 free, +1 drive flank",
        |o| o.contact[FINAL_DRIVE].as_i32()
    ),
    int_out!(
        113,
        "lash.driveShaft.contact",
        Some(-1.0),
        Some(1.0),
        "Drive-shaft spline contact: -1 coast flank, 0 free, +1 drive flank",
        |o| o.contact[DRIVE_SHAFT].as_i32()
    ),
    depends_on(
        int_out!(
            120,
            "lash.inputSpline.impacts",
            Some(0.0),
            None,
            "Contact closings (impacts) across the hub spline since the start",
            |o| sat(o.impacts.count[INPUT_SPLINE])
        ),
        ACCUMULATED,
    ),
    depends_on(
        int_out!(
            121,
            "lash.gear3.impacts",
            Some(0.0),
            None,
            "Contact closings (impacts) in the 3rd gear since the start",
            |o| sat(o.impacts.count[GEAR3])
        ),
        ACCUMULATED,
    ),
    depends_on(
        int_out!(
            122,
            "lash.finalDrive.impacts",
            Some(0.0),
            None,
            "Contact closings (impacts) in the final drive since the start",
            |o| sat(o.impacts.count[FINAL_DRIVE])
        ),
        ACCUMULATED,
    ),
    depends_on(
        int_out!(
            123,
            "lash.driveShaft.impacts",
            Some(0.0),
            None,
            "Contact closings (impacts) across the drive-shaft spline since the start",
            |o| sat(o.impacts.count[DRIVE_SHAFT])
        ),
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
        dependencies: Dependencies::On(STATES),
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

fn sat(v: u32) -> i32 {
    i32::try_from(v).unwrap_or(i32::MAX)
}

fn sat64(v: u64) -> i32 {
    i32::try_from(v).unwrap_or(i32::MAX)
}

pub static TABLE: LazyLock<VariableTable<DrivelineFmu>> = LazyLock::new(|| VariableTable::new(VARIABLES));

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
    fn the_table_indexes_with_unique_names_and_value_references() {
        // VariableTable::new stops on a duplicate name or reference.
        assert_eq!(TABLE.variables.len(), VARIABLES.len());
        for v in VARIABLES {
            assert_eq!(TABLE.find(v.vr).map(|w| w.name), Some(v.name));
        }
    }

    #[test]
    fn defaults_lie_in_their_ranges() {
        let p = Params::default();
        for v in VARIABLES {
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
        for v in VARIABLES {
            if let Access::RealParam { get, set } = v.access {
                let mut p = Params::default();
                let x = get(&p) * 0.5 + 0.123;
                set(&mut p, x);
                assert_eq!(get(&p), x, "{}", v.name);
                // ...and nothing else: every other parameter keeps its default
                let d = Params::default();
                for w in VARIABLES {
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
