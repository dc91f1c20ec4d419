//! DrivelineClunk as an FMU: the driveline [`Simulation`] served through the
//! shared FMI 2.0 layer (`clunk_fmi2`). This module holds only what is the
//! driveline's own: its description, its variable table, how its inputs reach
//! the simulation, and how a simulation is written into an FMU state.

mod model_exchange;
pub mod parameter_values;
mod state;
#[path = "../../modelDescription/variables.rs"]
pub mod variables;

use std::sync::LazyLock;

use clunk_fmi2::{DefaultExperiment, Description, EventUpdate, InputValues, Model, ModelExchangeInfo};

use crate::model::layout::{ENGINE, FINAL_DRIVE, LASH_ELEMENTS, N_ELASTIC_MODES};
use crate::model::{Inputs, Params};
use crate::simulation::{Observation, Simulation, SimulationState};

pub use clunk_fmi2::types;

pub const MODEL_IDENTIFIER: &str = "DrivelineClunk";
/// Changes whenever the variable table or the parameters change (see build.rs).
pub const GUID: &str = env!("DRIVELINE_CLUNK_GUID");

/// The driveline model as the FMI layer sees it.
pub struct DrivelineFmu;

/// Calculated parameters that need the linearised model, computed once per
/// parameter set.
#[derive(Clone, Debug)]
pub struct Derived {
    pub modal_frequencies_hz: [f64; N_ELASTIC_MODES],
}

static DESCRIPTION: LazyLock<Description> = LazyLock::new(|| Description {
    model_identifier: MODEL_IDENTIFIER,
    guid: GUID,
    version: env!("CARGO_PKG_VERSION"),
    summary: "Non-linear 7-DOF torsional driveline of a front-wheel-drive car in 3rd gear for clunk (tip-in / tip-out) transients: two-stage clutch damper with hysteresis, hub-spline, gear and drive-shaft lashes, transaxle drag and road load",
    documentation: r#"<p>Non-linear 7-DOF torsional model of a front-wheel-drive driveline in 3rd gear for clunk
(tip-in / tip-out impact transients): engine + flywheel, clutch hub, input shaft, output shaft (two parts),
differential, wheels + vehicle; an asymmetric two-stage clutch damper with hysteresis, the input hub-spline
and drive-shaft spline lashes, the 3rd-gear and final-drive backlashes, transaxle drag and road load;
5 % modal damping. Co-Simulation with an internal adaptive integrator (RK4(3) by default, Dormand&ndash;Prince 5(4)
with <code>solver.method</code> = 1, exact stepping of each contact configuration's linear dynamics with
<code>solver.method</code> = 2) that locates every contact and stage switch. Inputs may be ramped inside a step with <code>fmi2SetRealInputDerivatives</code> (order 1).</p>
<p>Real-time mode (hardware-in-the-loop masters): <code>solver.fixedStep</code> = 3.125e-5 s (1/32 ms, the step its
accuracy is stated at; 0 = adaptive, the default). Each <code>fmi2DoStep</code> is split evenly into fixed RK steps of at
most that length, accepted without error control; at most 4 events are located per fixed step, each within 12
switching-function evaluations; no heap allocation and no logging after initialisation. Over a 60 s cycle of
repeated tip-ins and tip-outs the clunk metrics Q1&ndash;Q3 of the paper's six events stay within 0.6 % of the adaptive
run. A step beyond the method's stability limit is refused at <code>fmi2ExitInitializationMode</code>.</p>
<p>Model Exchange: 13 continuous states in relative coordinates (the six element deflections, their six rates
<code>der(&lt;deflection&gt;)</code> and the wheel speed), so a host's relative tolerance controls the relative motion
impacts are made of, with nominal values sized to each; 14 event indicators: the exact contact model's 13 switching functions (each lash flank, each clutch
stage boundary, clutch stick/slip), and the final drive's impact pulse (its first maximum, and its turn where the
contact holds). The contact modes and stick/slip are discrete states updated in event mode; impacts and the clunk
metrics are updated at events and completed integrator steps, and the pulse's indicator makes Q1 and Q3 independent
of where the host's steps fall. The smoothed contact model has no switching functions (their indicators stay at
1).</p>
<p>Angles are in rad, lashes are <em>half</em> the total free play (contact when |d| &gt; b). Integer contact
outputs: -1 coast flank, 0 free, +1 drive flank.</p>
<p>Two named parameter sets, chosen with <code>parameterSet</code>: 0 the calibrated defaults (the paper's Table 1;
the model description's start values), 1 "paper transients", which also reproduces the clunk magnitudes of the
paper's Tables 3 and 4 (lash sizes, pre-damper rates, hysteresis, drags, contact damping
<code>damping.contactRatio</code> and the final-drive mesh stiffness fitted; see docs/paper/README.md). Setting
<code>parameterSet</code> replaces those values: set it before any individual parameter.</p>"#,
    // The tolerance is for a Model Exchange host's integrator. It is the default
    // solver.tolerance, so a Co-Simulation master that passes it on to
    // fmi2SetupExperiment changes nothing (only a tighter request does).
    default_experiment: DefaultExperiment {
        start_time: 0.0,
        stop_time: 0.6,
        step_size: 0.001,
        tolerance: Some(crate::model::params::DEFAULT_TOLERANCE),
    },
    can_interpolate_inputs: true,
    model_exchange: Some(ModelExchangeInfo {
        states: &variables::STATES,
        derivatives: &variables::DERIVATIVES,
        event_indicators: model_exchange::EVENT_INDICATORS,
    }),
    state_marker: *b"DCLKSTAT",
    // 4: a slip carries the relative speed it started from.
    state_version: 4,
});

/// Input slots of the variable table.
pub const ENGINE_TORQUE: usize = 0;
pub const ROAD_DRAG: usize = 1;

fn model_inputs(i: &InputValues) -> Inputs {
    Inputs {
        engine_torque: i.value[ENGINE_TORQUE],
        engine_torque_rate: i.rate[ENGINE_TORQUE],
        road_drag: i.value[ROAD_DRAG],
        road_drag_rate: i.rate[ROAD_DRAG],
        reference_time: i.reference_time,
    }
}

impl Model for DrivelineFmu {
    type Params = Params;
    type Derived = Derived;
    type Observation = Observation;
    type Simulation = Simulation;
    type SimulationState = SimulationState;

    fn description() -> &'static Description {
        &DESCRIPTION
    }

    fn variables() -> &'static clunk_fmi2::variables::VariableTable<Self> {
        &variables::TABLE
    }

    fn check_parameters(p: &Params) -> Result<(), String> {
        if p.clutch_phi12 >= 0.0 || p.clutch_phi11 <= 0.0 {
            return Err("parameter check: clutch.phi12 < 0 < clutch.phi11 is required".into());
        }
        Ok(())
    }

    fn derive(p: &Params) -> Derived {
        Derived { modal_frequencies_hz: crate::linear::modes(p).elastic_frequencies_hz() }
    }

    fn same_derived(old: &Params, new: &Params) -> bool {
        crate::linear::same_modes(old, new)
    }

    /// The model's own `solver.tolerance` governs accuracy; a master's
    /// tolerance is taken only as a tighter request.
    fn request_tolerance(p: &mut Params, tolerance: f64) -> Option<String> {
        (tolerance < p.tolerance).then(|| {
            p.tolerance = tolerance.max(1e-12);
            format!("solver.tolerance tightened to {} by fmi2SetupExperiment", p.tolerance)
        })
    }

    fn start(p: &Params, t0: f64, inputs: &InputValues) -> Result<Simulation, String> {
        if let Some(problem) = crate::simulation::fixed_step_problem(p) {
            return Err(problem);
        }
        Ok(Simulation::new(p, t0, model_inputs(inputs)))
    }

    fn started(sim: &Simulation, p: &Params) -> String {
        let o = sim.observe();
        format!(
            "engine {:.1} rpm, engine torque {} N.m, final-drive torque {:.2} N.m, contacts {:?}",
            o.speed[ENGINE] * 30.0 / std::f64::consts::PI,
            o.loads.engine_torque,
            o.loads.element[LASH_ELEMENTS[FINAL_DRIVE]] * p.final_drive_radius_wheel,
            o.contact.map(|c| c.as_i32())
        )
    }

    fn time(sim: &Simulation) -> f64 {
        sim.time()
    }

    fn set_inputs(sim: &mut Simulation, inputs: &InputValues) -> Result<(), String> {
        sim.set_inputs(model_inputs(inputs));
        Ok(())
    }

    fn advance(sim: &mut Simulation, t_end: f64) -> Result<(), String> {
        sim.advance_to(t_end).map_err(|e| e.to_string())
    }

    fn observe(sim: &Simulation, _p: &Params) -> Observation {
        sim.observe()
    }

    fn retune(sim: &mut Simulation, p: &Params) -> Result<(), String> {
        sim.retune(p);
        Ok(())
    }

    fn snapshot(sim: &Simulation) -> SimulationState {
        sim.snapshot()
    }

    fn restore(p: &Params, s: &SimulationState, reusable: Option<Simulation>) -> Simulation {
        match reusable {
            Some(mut sim) => {
                sim.rewind(s);
                sim
            }
            None => Simulation::restore(p, s),
        }
    }

    fn write_state(s: &SimulationState, out: &mut clunk_fmi2::snapshot::Writer) {
        state::write(s, out);
    }

    fn read_state(input: &mut clunk_fmi2::snapshot::Reader, _p: &Params) -> Result<SimulationState, String> {
        state::read(input)
    }

    /// The modes change only in event mode, where the friction's switching
    /// functions see the new inputs.
    fn set_inputs_frozen(sim: &mut Simulation, inputs: &InputValues) -> Result<(), String> {
        sim.plant.inputs = model_inputs(inputs);
        sim.solver.invalidate_derivative();
        Ok(())
    }

    fn continuous_states(sim: &Simulation, x: &mut [f64]) {
        model_exchange::continuous_states(sim, x);
    }

    fn set_continuous_states(sim: &mut Simulation, x: &[f64]) -> Result<(), String> {
        model_exchange::set_continuous_states(sim, x);
        Ok(())
    }

    fn set_time(sim: &mut Simulation, t: f64) {
        model_exchange::set_time(sim, t);
    }

    fn derivatives(sim: &mut Simulation, dx: &mut [f64]) {
        model_exchange::derivatives(sim, dx);
    }

    fn event_indicators(sim: &mut Simulation, z: &mut [f64]) {
        model_exchange::event_indicators(sim, z);
    }

    fn nominals(p: &Params, x: &mut [f64]) {
        model_exchange::nominals(p, x);
    }

    fn update_discrete_states(sim: &mut Simulation) -> EventUpdate {
        model_exchange::update_discrete_states(sim)
    }

    fn completed_integrator_step(sim: &mut Simulation) -> bool {
        model_exchange::completed_integrator_step(sim)
    }
}

/// The FMI 2.0 functions of DrivelineClunk, under their standard names.
pub mod exports {
    #![allow(non_snake_case, clippy::missing_safety_doc)]
    clunk_fmi2::export_fmi2!(super::DrivelineFmu);
}

/// The FMI 3.0 functions of DrivelineClunk, under their standard names (the
/// `fmi3` prefix keeps them apart from the FMI 2.0 ones in the same library).
pub mod exports_fmi3 {
    #![allow(non_snake_case, clippy::missing_safety_doc)]
    clunk_fmi3::export_fmi3!(super::DrivelineFmu);
}

/// `modelDescription.xml` of DrivelineClunk's FMI 3.0 edition.
pub fn model_description_fmi3_xml() -> String {
    clunk_fmi3::model_description::xml::<DrivelineFmu>()
}

/// `modelDescription.xml` of DrivelineClunk.
pub fn model_description_xml() -> String {
    clunk_fmi2::model_description::xml::<DrivelineFmu>()
}

/// `documentation/index.html` of DrivelineClunk.
pub fn documentation_html() -> String {
    clunk_fmi2::model_description::documentation_html::<DrivelineFmu>()
}

/// The instance behind a component handle, for tests that inspect it.
pub type Instance = clunk_fmi2::instance::Instance<DrivelineFmu>;
