//! EngineEcu as an FMU: the engine and its control unit served through the
//! shared FMI 2.0 layer (`clunk_fmi2`) and the FMI 3.0 layer over it
//! (`clunk_fmi3`), Co-Simulation only. This module holds
//! only what is the model's own: its description, its variable table, how the
//! inputs reach it, and how it is written into an FMU state.

#[path = "../../modelDescription/variables.rs"]
pub mod variables;

use clunk_fmi2::snapshot::{Reader, Writer};
use clunk_fmi2::{DefaultExperiment, Description, InputValues, Model};

use crate::{EngineEcu, Inputs, Outputs, Params};

pub use clunk_fmi2::types;

pub const MODEL_IDENTIFIER: &str = "EngineEcu";
/// Changes whenever the variable table, the parameters or the state layout change (see build.rs).
pub const GUID: &str = env!("ENGINE_ECU_GUID");

/// Input slots of the variable table.
pub const TORQUE_DEMAND: usize = 0;
pub const ENGINE_SPEED: usize = 1;
pub const WHEEL_SPEED: usize = 2;

/// Longest FMU state accepted on deserialisation: the state layout's header
/// and three values per request on its way, for the largest delay line.
const MAX_STATE_VALUES: u64 = 20 + 3 * crate::model::delay::MAX_DELAY_LINE_ENTRIES as u64;

/// The model as the FMI layer sees it.
pub struct EngineEcuFmu;

/// What the outputs are read from.
#[derive(Clone, Copy, Debug)]
pub struct Observation {
    pub outputs: Outputs,
    pub tasks: u64,
}

static DESCRIPTION: Description = Description {
    model_identifier: MODEL_IDENTIFIER,
    guid: GUID,
    version: env!("CARGO_PKG_VERSION"),
    summary: "Mean-value engine with its control unit for co-simulation with a driveline: ECU task at its own period, anti-jerk lash-zone shaping and active surge damping, combustion delay, torque build-up and limits",
    documentation: r#"<p>The engine and its control unit on the other side of a driveline's <code>engineTorque</code>.
The ECU task runs at <code>ecu.period</code> (default 10 ms) at instants k&middot;period from the start, whatever
the master's communication step, and holds its request between them. Its inputs are read at the task instants as
the master last set them (no input derivatives). The torque path:</p>
<pre>demand --[ECU task]--> limit --> lash-zone shaping --(+ surge damping)--> limit --> request
request --[combustion delay]--> [first-order build-up] --> engineTorque</pre>
<p><code>antiJerk.mode</code>: 0 off, 1 lash-zone shaping (a rate limiter on the demand, slow inside a band around
the torque at which the driveline torque changes sign), 2 active surge damping
(&minus;K<sub>d</sub>(&omega;<sub>e</sub> &minus; i&middot;&omega;<sub>w</sub>), high-passed, limited), 3 both.
The combustion delay is a crank angle at the engine speed of the task (180&deg;: 12 ms at 2500 rpm) or a fixed
time. Fixed parameters describe the engine and the task; the anti-jerk calibration is tunable mid-run and takes
effect at the next task. No output depends directly on an input, so a Gauss&ndash;Seidel master may run this FMU
first.</p>"#,
    default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 0.6, step_size: 0.001, tolerance: None },
    can_interpolate_inputs: false,
    model_exchange: None,
    state_marker: *b"ECUSTATE",
    state_version: 1,
};

fn model_inputs(i: &InputValues) -> Inputs {
    Inputs {
        torque_demand: i.value[TORQUE_DEMAND],
        engine_speed: i.value[ENGINE_SPEED],
        wheel_speed: i.value[WHEEL_SPEED],
    }
}

impl Model for EngineEcuFmu {
    type Params = Params;
    type Derived = ();
    type Observation = Observation;
    type Simulation = EngineEcu;
    type SimulationState = EngineEcu;

    fn description() -> &'static Description {
        &DESCRIPTION
    }

    fn variables() -> &'static clunk_fmi2::variables::VariableTable<Self> {
        &variables::TABLE
    }

    fn check_parameters(p: &Params) -> Result<(), String> {
        crate::params::validate(p).map_err(|e| format!("parameter check: {e}"))
    }

    fn derive(_p: &Params) {}

    fn start(p: &Params, t0: f64, inputs: &InputValues) -> Result<EngineEcu, String> {
        EngineEcu::new(p, t0, &model_inputs(inputs))
    }

    fn started(ecu: &EngineEcu, _p: &Params) -> String {
        let o = ecu.outputs();
        format!(
            "engine torque {} N.m, request {} N.m, combustion delay {:.2} ms, ECU task every {} ms",
            o.engine_torque,
            o.torque_request,
            o.combustion_delay * 1e3,
            ecu.params().ecu_period * 1e3
        )
    }

    fn time(ecu: &EngineEcu) -> f64 {
        ecu.time()
    }

    fn set_inputs(ecu: &mut EngineEcu, inputs: &InputValues) -> Result<(), String> {
        ecu.set_inputs(&model_inputs(inputs))
    }

    fn advance(ecu: &mut EngineEcu, t_end: f64) -> Result<(), String> {
        ecu.advance_to(t_end)
    }

    fn observe(ecu: &EngineEcu, _p: &Params) -> Observation {
        Observation { outputs: ecu.outputs(), tasks: ecu.tasks_run() }
    }

    fn retune(ecu: &mut EngineEcu, p: &Params) -> Result<(), String> {
        ecu.retune(p)
    }

    fn clock() -> Option<&'static clunk_fmi2::Clock> {
        Some(&variables::TASK_CLOCK)
    }

    fn clock_interval(p: &Params) -> f64 {
        p.ecu_period
    }

    fn advance_to_tick(ecu: &mut EngineEcu, t_end: f64) -> Result<(), String> {
        ecu.advance_to_task(t_end)
    }

    fn next_tick(ecu: &EngineEcu) -> f64 {
        ecu.next_task_instant()
    }

    fn ticks_at(ecu: &EngineEcu, t: f64) -> bool {
        ecu.task_at(t)
    }

    fn tick_due(ecu: &EngineEcu) -> bool {
        ecu.task_due()
    }

    fn tick(ecu: &mut EngineEcu) -> Result<(), String> {
        ecu.run_due_task()
    }

    fn snapshot(ecu: &EngineEcu) -> EngineEcu {
        ecu.clone()
    }

    fn restore(_p: &Params, state: &EngineEcu, _reusable: Option<EngineEcu>) -> EngineEcu {
        state.clone()
    }

    fn write_state(state: &EngineEcu, out: &mut Writer) {
        let values = state.state_values();
        out.u64(values.len() as u64);
        out.f64s(&values);
    }

    fn read_state(input: &mut Reader, p: &Params) -> Result<EngineEcu, String> {
        let n = input.u64()?;
        if n > MAX_STATE_VALUES {
            return Err(format!("{n} state values: at most {MAX_STATE_VALUES} expected"));
        }
        let values = (0..n).map(|_| input.f64()).collect::<Result<Vec<f64>, String>>()?;
        EngineEcu::from_state_values(p, &values)
    }
}

/// The FMI 2.0 functions of EngineEcu, under their standard names.
pub mod exports {
    #![allow(non_snake_case, clippy::missing_safety_doc)]
    clunk_fmi2::export_fmi2!(super::EngineEcuFmu);
}

/// The FMI 3.0 functions of EngineEcu, under their standard names (the
/// `fmi3` prefix keeps them apart from the FMI 2.0 ones in the same library).
pub mod exports_fmi3 {
    #![allow(non_snake_case, clippy::missing_safety_doc)]
    clunk_fmi3::export_fmi3!(super::EngineEcuFmu);
}

/// `modelDescription.xml` of EngineEcu's FMI 3.0 edition.
pub fn model_description_fmi3_xml() -> String {
    clunk_fmi3::model_description::xml::<EngineEcuFmu>()
}

/// `modelDescription.xml` of EngineEcu.
pub fn model_description_xml() -> String {
    clunk_fmi2::model_description::xml::<EngineEcuFmu>()
}

/// `documentation/index.html` of EngineEcu.
pub fn documentation_html() -> String {
    clunk_fmi2::model_description::documentation_html::<EngineEcuFmu>()
}
