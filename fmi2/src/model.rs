//! What a model gives the FMI layer: its description, its variable table, and
//! a running simulation the layer drives. Everything FMI (handles, states,
//! logging, dispatch, FMU states, the model description) is the layer's.

use crate::snapshot::{Reader, Writer};
use crate::variables::{MAX_INPUTS, VariableTable};

/// The `DefaultExperiment` of the model description.
#[derive(Clone, Copy, Debug)]
pub struct DefaultExperiment {
    pub start_time: f64,
    pub stop_time: f64,
    pub step_size: f64,
    /// The relative tolerance a host's integrator should use, if the model
    /// declares one (Model Exchange: the host integrates).
    pub tolerance: Option<f64>,
}

/// What Model Exchange needs beyond Co-Simulation.
#[derive(Clone, Copy, Debug)]
pub struct ModelExchangeInfo {
    /// The continuous states, by variable name, in the order of
    /// `fmi2GetContinuousStates`.
    pub states: &'static [&'static str],
    /// The derivatives, by variable name, in the same order.
    pub derivatives: &'static [&'static str],
    pub event_indicators: usize,
}

/// The model's fixed facts: identity, texts, capabilities.
#[derive(Clone, Copy, Debug)]
pub struct Description {
    pub model_identifier: &'static str,
    pub guid: &'static str,
    pub version: &'static str,
    /// One sentence for the model description's `description` attribute.
    pub summary: &'static str,
    /// HTML paragraphs for `documentation/index.html`, above the variable table.
    pub documentation: &'static str,
    pub default_experiment: DefaultExperiment,
    /// Whether inputs may be ramped within a step (`fmi2SetRealInputDerivatives`).
    pub can_interpolate_inputs: bool,
    /// `Some` if the model can also be instantiated for Model Exchange.
    pub model_exchange: Option<ModelExchangeInfo>,
    /// First 8 bytes of a serialised FMU state: which model it belongs to.
    pub state_marker: [u8; 8],
    /// Version of the model's own part of a serialised FMU state.
    pub state_version: u32,
}

/// The inputs as the instance holds them: values by slot, their first
/// derivatives, and the time the derivatives count from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InputValues {
    pub value: [f64; MAX_INPUTS],
    pub rate: [f64; MAX_INPUTS],
    pub reference_time: f64,
}

/// What happened in an event-mode update (`fmi2NewDiscreteStates`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EventUpdate {
    pub values_of_continuous_states_changed: bool,
    pub nominals_of_continuous_states_changed: bool,
    pub terminate_simulation: bool,
    pub next_event_time: Option<f64>,
}

/// FMI 3.0: a model's periodic task as a time-based clock, an input clock
/// with a fixed interval that a master with event mode sets at each tick.
#[derive(Clone, Copy, Debug)]
pub struct Clock {
    pub name: &'static str,
    pub vr: u32,
    pub description: &'static str,
    /// The interval the default parameters give [s] (the model description's).
    pub default_interval: f64,
    /// The variables the task computes, by name: clocked by this clock.
    pub clocked: &'static [&'static str],
}

/// A model the layer can serve as an FMU. `Simulation` is the running model;
/// `SimulationState` is everything needed to continue it exactly.
pub trait Model: Sized + 'static {
    type Params: Clone + PartialEq + Default + Send + 'static;
    /// Computed from the parameters when a calculated parameter is read; cached
    /// until the parameters change.
    type Derived: Clone + Send + 'static;
    /// What the outputs are read from at one instant; cached until the state
    /// or the inputs change.
    type Observation: Copy + Send + 'static;
    type Simulation: Send + 'static;
    type SimulationState: Clone + Send + 'static;

    fn description() -> &'static Description;
    fn variables() -> &'static VariableTable<Self>;

    /// Consistency of the parameter set beyond each variable's range.
    fn check_parameters(_params: &Self::Params) -> Result<(), String> {
        Ok(())
    }
    fn derive(params: &Self::Params) -> Self::Derived;
    /// Whether `derive` gives the same for both parameter sets, so a retune
    /// keeps the calculated parameters instead of deriving them again.
    fn same_derived(_old: &Self::Params, _new: &Self::Params) -> bool {
        false
    }
    /// A master's tolerance from `fmi2SetupExperiment`; returns a message for
    /// the log if it changed a parameter.
    fn request_tolerance(_params: &mut Self::Params, _tolerance: f64) -> Option<String> {
        None
    }

    /// The simulation at `t0` for these parameters and inputs.
    fn start(params: &Self::Params, t0: f64, inputs: &InputValues) -> Result<Self::Simulation, String>;
    /// A line for the log once initialised.
    fn started(sim: &Self::Simulation, params: &Self::Params) -> String;
    fn time(sim: &Self::Simulation) -> f64;
    /// New inputs from now on (each already checked against its declared range).
    fn set_inputs(sim: &mut Self::Simulation, inputs: &InputValues) -> Result<(), String>;
    /// Co-Simulation: advance to `t_end`. An error leaves the simulation at its
    /// last good time (`time`), and the step is discarded.
    fn advance(sim: &mut Self::Simulation, t_end: f64) -> Result<(), String>;
    fn observe(sim: &Self::Simulation, params: &Self::Params) -> Self::Observation;
    /// A tunable parameter changed during the run; an error leaves the
    /// simulation as it was.
    fn retune(sim: &mut Self::Simulation, params: &Self::Params) -> Result<(), String>;

    fn snapshot(sim: &Self::Simulation) -> Self::SimulationState;
    /// The simulation of a snapshot; `reusable` is this instance's current
    /// simulation when it was built with the same parameters.
    fn restore(
        params: &Self::Params,
        state: &Self::SimulationState,
        reusable: Option<Self::Simulation>,
    ) -> Self::Simulation;
    fn write_state(state: &Self::SimulationState, out: &mut Writer);
    /// Reads what `write_state` wrote, checking every value.
    fn read_state(input: &mut Reader, params: &Self::Params) -> Result<Self::SimulationState, String>;

    // --- FMI 3.0 clock (called only when `clock()` is `Some`) ---

    /// The model's task as a clock, if it has one.
    fn clock() -> Option<&'static Clock> {
        None
    }
    /// The clock's interval for these parameters [s].
    fn clock_interval(_params: &Self::Params) -> f64 {
        0.0
    }
    /// Advance to `t_end` as `advance` does, but leave a tick reached at
    /// `t_end` to `tick`; an end past the next tick is an error and changes
    /// nothing.
    fn advance_to_tick(sim: &mut Self::Simulation, t_end: f64) -> Result<(), String> {
        Self::advance(sim, t_end)
    }
    /// The time of the next tick not yet run.
    fn next_tick(_sim: &Self::Simulation) -> f64 {
        f64::INFINITY
    }
    /// Whether the next tick is at `t`, to the model's tolerance.
    fn ticks_at(_sim: &Self::Simulation, _t: f64) -> bool {
        false
    }
    /// Whether a tick has been reached and not yet run.
    fn tick_due(_sim: &Self::Simulation) -> bool {
        false
    }
    /// Runs the due tick on the current inputs.
    fn tick(_sim: &mut Self::Simulation) -> Result<(), String> {
        Err("the model has no clock".into())
    }

    // --- Model Exchange (called only when `description().model_exchange` is set) ---

    /// New inputs in continuous-time mode: the discrete states stay as they
    /// are (relations are frozen until the next event).
    fn set_inputs_frozen(sim: &mut Self::Simulation, inputs: &InputValues) -> Result<(), String> {
        Self::set_inputs(sim, inputs)
    }
    fn continuous_states(_sim: &Self::Simulation, _x: &mut [f64]) {}
    /// New continuous states (finite, checked by the layer).
    fn set_continuous_states(_sim: &mut Self::Simulation, _x: &[f64]) -> Result<(), String> {
        Err("Model Exchange is not supported".into())
    }
    fn set_time(_sim: &mut Self::Simulation, _t: f64) {}
    fn derivatives(_sim: &mut Self::Simulation, _dx: &mut [f64]) {}
    fn event_indicators(_sim: &mut Self::Simulation, _z: &mut [f64]) {}
    fn nominals(_params: &Self::Params, _x: &mut [f64]) {}
    /// Event mode: update the discrete states to the continuous ones.
    fn update_discrete_states(_sim: &mut Self::Simulation) -> EventUpdate {
        EventUpdate::default()
    }
    /// The host accepted an integrator step at the current time and states;
    /// returns whether an event must be handled now.
    fn completed_integrator_step(_sim: &mut Self::Simulation) -> bool {
        false
    }
}
