//! The variable table of EngineEcu: the one place where every FMI variable is
//! declared with its value reference, causality, variability, range and the
//! Rust data it reads or writes. The parameters take their names, units,
//! kinds, ranges, descriptions and fields from the model's own parameter
//! table (`crate::params::PARAMETERS`); here they get their value references.

use std::sync::LazyLock;

pub use clunk_fmi2::Clock;
pub use clunk_fmi2::variables::{Access, Causality, Dependencies, VarType, Variability, Variable, VariableTable};

use super::{ENGINE_SPEED, EngineEcuFmu, Observation, TORQUE_DEMAND, WHEEL_SPEED};
use crate::params::{self, PARAMETERS, ParameterInfo, Params};

pub type V = Variable<EngineEcuFmu>;

/// 2500 rpm, the scenarios' engine speed, and the wheel speed it gives in
/// 3rd gear (overall ratio 5.2): the inputs a master starts from.
const START_ENGINE_SPEED: f64 = 2500.0 * params::RPM;
const START_WHEEL_SPEED: f64 = START_ENGINE_SPEED / 5.2;

/// The ECU's outputs come from its own state (the build-up, the last task):
/// none depends directly on an input, so a master may run it first.
const FROM_STATE: &[&str] = &[];

const fn same(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

/// The model's parameter entry of this name (a missing name stops the build).
const fn info(name: &str) -> ParameterInfo {
    let mut i = 0;
    while i < PARAMETERS.len() {
        if same(PARAMETERS[i].name, name) {
            return PARAMETERS[i];
        }
        i += 1;
    }
    panic!("not a parameter of the model");
}

/// A parameter with its value reference; the rest is the model's entry.
const fn parameter(vr: u32, name: &str) -> V {
    let p = info(name);
    V {
        name: p.name,
        vr,
        causality: Causality::Parameter,
        variability: match p.variability {
            params::Variability::Fixed => Variability::Fixed,
            params::Variability::Tunable => Variability::Tunable,
        },
        unit: p.unit,
        min: Some(p.min),
        max: Some(p.max),
        description: p.description,
        access: match p.access {
            params::Access::Real { get, set } => Access::RealParam { get, set },
            params::Access::Integer { get, set } => Access::IntParam { get, set },
        },
        dependencies: Dependencies::Unstated,
        initial_dependencies: Dependencies::Unstated,
        derivative_of: None,
    }
}

const fn input(
    vr: u32,
    name: &'static str,
    slot: usize,
    start: f64,
    (min, max): (f64, f64),
    unit: &'static str,
    description: &'static str,
) -> V {
    V {
        name,
        vr,
        causality: Causality::Input,
        variability: Variability::Continuous,
        unit,
        min: Some(min),
        max: Some(max),
        description,
        access: Access::Input { slot, start },
        dependencies: Dependencies::Unstated,
        initial_dependencies: Dependencies::Unstated,
        derivative_of: None,
    }
}

const fn output(
    vr: u32,
    name: &'static str,
    variability: Variability,
    unit: &'static str,
    description: &'static str,
    access: Access<EngineEcuFmu>,
) -> V {
    V {
        name,
        vr,
        causality: Causality::Output,
        variability,
        unit,
        min: None,
        max: None,
        description,
        access,
        dependencies: Dependencies::On(FROM_STATE),
        initial_dependencies: Dependencies::Unstated,
        derivative_of: None,
    }
}

pub static VARIABLES: &[V] = &[
    V::time(),
    // --- inputs -------------------------------------------------------------------------
    input(
        1,
        "driver.torqueDemand",
        TORQUE_DEMAND,
        -20.0,
        (-1000.0, 1000.0),
        "N.m",
        "What the pedal asks of the engine (mean torque); the ECU reads it at its task instants",
    ),
    input(
        2,
        "speed.engine",
        ENGINE_SPEED,
        START_ENGINE_SPEED,
        (-2000.0, 2000.0),
        "rad/s",
        "Crankshaft speed from the driveline (sets the combustion delay and feeds surge damping)",
    ),
    input(
        3,
        "speed.wheels",
        WHEEL_SPEED,
        START_WHEEL_SPEED,
        (-1000.0, 1000.0),
        "rad/s",
        "Wheel speed from the driveline (ABS sensor), for surge damping",
    ),
    // --- outputs ------------------------------------------------------------------------
    output(
        10,
        "engineTorque",
        Variability::Continuous,
        "N.m",
        "Mean engine torque delivered to the flywheel, to the driveline",
        Access::RealOutput(|o: &Observation, _: &Params| o.outputs.engine_torque),
    ),
    output(
        11,
        "ecu.torqueRequest",
        Variability::Discrete,
        "N.m",
        "The request after the anti-jerk functions and the limits, before the combustion delay (held since the last task)",
        Access::RealOutput(|o: &Observation, _: &Params| o.outputs.torque_request),
    ),
    output(
        12,
        "antiJerk.deltaTorque",
        Variability::Discrete,
        "N.m",
        "The surge-damping correction at the last task (0 when damping is off)",
        Access::RealOutput(|o: &Observation, _: &Params| o.outputs.delta_torque),
    ),
    output(
        13,
        "engine.combustionDelay",
        Variability::Discrete,
        "s",
        "Combustion delay of the latest request, from its task to its release",
        Access::RealOutput(|o: &Observation, _: &Params| o.outputs.combustion_delay),
    ),
    output(
        100,
        "ecu.tasks",
        Variability::Discrete,
        "",
        "ECU task instants run since the start, the one at the start time included",
        Access::IntOutput(|o: &Observation| i32::try_from(o.tasks).unwrap_or(i32::MAX)),
    ),
    output(
        150,
        "ecu.requestClamped",
        Variability::Discrete,
        "",
        "At the last task the demand or the request lay outside the engine's torque range and was limited",
        Access::BoolOutput(|o: &Observation| o.outputs.request_clamped),
    ),
    // --- parameters: the ECU task and the engine (fixed) -----------------------------------
    parameter(1000, "ecu.period"),
    parameter(1001, "engine.delayMode"),
    parameter(1002, "engine.delayAngle"),
    parameter(1003, "engine.delayFixed"),
    parameter(1004, "engine.delayMinSpeed"),
    parameter(1005, "engine.buildUpTimeConstant"),
    parameter(1006, "engine.torqueMax"),
    parameter(1007, "engine.torqueMin"),
    // --- parameters: the anti-jerk calibration (tunable) ----------------------------------
    parameter(1008, "antiJerk.mode"),
    parameter(1009, "antiJerk.bandOffset"),
    parameter(1010, "antiJerk.bandHalfWidth"),
    parameter(1011, "antiJerk.rateFast"),
    parameter(1012, "antiJerk.rateBand"),
    parameter(1013, "antiJerk.ratePostBand"),
    parameter(1014, "antiJerk.postBandDuration"),
    parameter(1015, "antiJerk.dampingGain"),
    parameter(1016, "antiJerk.dampingLimit"),
    parameter(1017, "antiJerk.gearRatio"),
    parameter(1018, "antiJerk.highPassFrequency"),
];

/// The ECU task as an FMI 3.0 time-based clock with a fixed interval
/// (`ecu.period`), and the outputs each tick computes. `engineTorque` is not
/// among them: the build-up moves it between ticks.
pub static TASK_CLOCK: Clock = Clock {
    name: "ecu.task",
    vr: 2000,
    description: "The ECU task: ticks every ecu.period from the start; the master sets it in event mode, and the task runs on the inputs of that instant",
    default_interval: 0.01,
    clocked: &[
        "ecu.torqueRequest",
        "antiJerk.deltaTorque",
        "engine.combustionDelay",
        "ecu.tasks",
        "ecu.requestClamped",
    ],
};

pub static TABLE: LazyLock<VariableTable<EngineEcuFmu>> = LazyLock::new(|| VariableTable::new(VARIABLES));

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_parameter_of_the_model_is_a_variable_once() {
        assert_eq!(TABLE.variables.len(), VARIABLES.len(), "the table indexes with unique names and references");
        for p in &PARAMETERS {
            assert_eq!(VARIABLES.iter().filter(|v| v.name == p.name).count(), 1, "{}", p.name);
        }
    }

    #[test]
    fn the_task_clock_is_the_default_period_and_clocks_discrete_outputs() {
        assert_eq!(TASK_CLOCK.default_interval, Params::default().ecu_period);
        for name in TASK_CLOCK.clocked {
            let v = TABLE.by_name(name).expect("a variable");
            assert_eq!((v.causality, v.variability), (Causality::Output, Variability::Discrete), "{name}");
        }
        assert!(VARIABLES.iter().all(|v| v.vr != TASK_CLOCK.vr));
    }

    #[test]
    fn defaults_lie_in_their_ranges() {
        let d = Params::default();
        for v in VARIABLES {
            let x = match v.access {
                Access::RealParam { get, .. } => get(&d),
                Access::IntParam { get, .. } => f64::from(get(&d)),
                Access::Input { start, .. } => start,
                _ => continue,
            };
            assert!(v.check_range(x, "default").is_ok(), "{} = {x}", v.name);
        }
    }

    #[test]
    fn the_declared_ranges_are_inside_what_the_model_accepts() {
        // Each parameter at each end of its range, the others at their defaults.
        for v in VARIABLES {
            for end in [v.min, v.max].into_iter().flatten() {
                let mut p = Params::default();
                match v.access {
                    Access::RealParam { set, .. } => set(&mut p, end),
                    Access::IntParam { set, .. } => set(&mut p, end as i32),
                    _ => continue,
                }
                assert_eq!(params::validate(&p), Ok(()), "{} = {end}", v.name);
            }
        }
    }
}
