//! One FMU instance of a model: the FMI 2.0 state machines of Co-Simulation
//! (spec Figure 8) and Model Exchange (Figure 6), and the variable get/set
//! dispatch over the model's table. No pointers in here; `abi` does the C side.

use crate::logging::{Category, Logger};
use crate::model::{InputValues, Model};
use crate::types::*;
use crate::variables::{Access, Causality, MAX_INPUTS, VarType, Variability, Variable};

/// Which interface the instance was created for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interface {
    ModelExchange,
    CoSimulation,
}

/// The states of both state machines, one bit each for call masks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum State {
    Instantiated = 1 << 0,
    InitializationMode = 1 << 1,
    StepComplete = 1 << 2,
    StepFailed = 1 << 3,
    Terminated = 1 << 4,
    Error = 1 << 5,
    Fatal = 1 << 6,
    EventMode = 1 << 7,
    ContinuousTimeMode = 1 << 8,
}

const ALL_STATES: [State; 9] = [
    State::Instantiated,
    State::InitializationMode,
    State::StepComplete,
    State::StepFailed,
    State::Terminated,
    State::Error,
    State::Fatal,
    State::EventMode,
    State::ContinuousTimeMode,
];

impl State {
    pub fn name(self) -> &'static str {
        match self {
            State::Instantiated => "instantiated",
            State::InitializationMode => "initialization mode",
            State::StepComplete => "step complete",
            State::StepFailed => "step failed",
            State::Terminated => "terminated",
            State::Error => "error",
            State::Fatal => "fatal",
            State::EventMode => "event mode",
            State::ContinuousTimeMode => "continuous-time mode",
        }
    }
    pub fn bits(self) -> u16 {
        self as u16
    }
    /// Whether `fmi2GetFMUstate` can be called in this state of an instance of
    /// `interface`: a state of the other interface's machine, or `Fatal`, cannot.
    pub fn can_be_saved_in(self, interface: Interface) -> bool {
        use State::*;
        match interface {
            Interface::CoSimulation => {
                matches!(self, Instantiated | InitializationMode | StepComplete | StepFailed | Terminated | Error)
            }
            Interface::ModelExchange => {
                matches!(self, Instantiated | InitializationMode | EventMode | ContinuousTimeMode | Terminated | Error)
            }
        }
    }
    pub fn from_bits(b: u16) -> Option<State> {
        ALL_STATES.into_iter().find(|s| s.bits() == b)
    }
}

/// Masks of the states in which each function may be called (FMI 2.0 §3.2.3 and §4.2.4).
pub mod allowed {
    use super::State::*;
    pub const fn mask(states: &[super::State]) -> u16 {
        let mut m = 0;
        let mut i = 0;
        while i < states.len() {
            m |= states[i] as u16;
            i += 1;
        }
        m
    }
    /// Every state but fatal.
    pub const ANY: u16 = mask(&[
        Instantiated,
        InitializationMode,
        StepComplete,
        StepFailed,
        Terminated,
        Error,
        EventMode,
        ContinuousTimeMode,
    ]);
    pub const INSTANTIATED: u16 = Instantiated as u16;
    pub const INIT: u16 = InitializationMode as u16;
    pub const STEP: u16 = StepComplete as u16;
    pub const SET_REAL: u16 = mask(&[Instantiated, InitializationMode, StepComplete, EventMode, ContinuousTimeMode]);
    pub const SET_DISCRETE: u16 = mask(&[Instantiated, InitializationMode, StepComplete, EventMode]);
    pub const SET_INPUT_DERIVATIVES: u16 = mask(&[Instantiated, InitializationMode, StepComplete]);
    pub const GET: u16 =
        mask(&[InitializationMode, StepComplete, StepFailed, Terminated, Error, EventMode, ContinuousTimeMode]);
    pub const TERMINATE: u16 = mask(&[StepComplete, StepFailed, EventMode, ContinuousTimeMode]);
    pub const STATUS: u16 = mask(&[StepComplete, StepFailed, Terminated]);
    pub const FMU_STATE: u16 = ANY;
    pub const ENTER_EVENT_MODE: u16 = mask(&[EventMode, ContinuousTimeMode]);
    pub const EVENT: u16 = EventMode as u16;
    pub const CONTINUOUS: u16 = ContinuousTimeMode as u16;
    pub const SET_TIME: u16 = mask(&[EventMode, ContinuousTimeMode]);
    pub const GET_STATES: u16 = mask(&[InitializationMode, EventMode, ContinuousTimeMode, Terminated]);
    pub const GET_DERIVATIVES: u16 = mask(&[EventMode, ContinuousTimeMode, Terminated]);
    pub const GET_NOMINALS: u16 = mask(&[Instantiated, EventMode, ContinuousTimeMode, Terminated]);
}

/// Magic at the start of a live instance, cleared on free.
pub const INSTANCE_MAGIC: u64 = 0x4643_4c4b_494e_5354;

/// Relative tolerance when comparing a communication point with the FMU's time:
/// masters accumulate step sizes in floating point (0.1 + 0.2 ≠ 0.3).
const TIME_MATCH_TOLERANCE: f64 = 1e-9;

pub type CallResult = Result<fmi2Status, String>;

/// What of an instance an FMU state brings back besides the simulation: where
/// it is in the state machine, its parameters, inputs and times.
#[derive(Clone)]
pub struct Core<P> {
    pub state: State,
    pub params: P,
    pub inputs: [f64; MAX_INPUTS],
    pub input_rates: [f64; MAX_INPUTS],
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub last_successful_time: f64,
}

impl<P: Default> Core<P> {
    /// As `fmi2Instantiate` leaves it: default parameters, the inputs at their starts.
    pub fn initial(inputs: [f64; MAX_INPUTS]) -> Self {
        Core {
            state: State::Instantiated,
            params: P::default(),
            inputs,
            input_rates: [0.0; MAX_INPUTS],
            start_time: 0.0,
            stop_time: None,
            last_successful_time: 0.0,
        }
    }
}

pub struct Instance<M: Model> {
    pub magic: u64,
    pub logger: Logger,
    pub interface: Interface,
    pub core: Core<M::Params>,
    pub sim: Option<M::Simulation>,
    observation: Option<M::Observation>,
    /// Inputs set since the simulation last saw them.
    inputs_pending: bool,
    derived: Option<M::Derived>,
    /// FMI 3.0 Co-Simulation with event mode: the master enters event mode
    /// at the clock's ticks (`eventModeUsed` of the instantiation).
    pub event_mode_used: bool,
    /// FMI 3.0: `fmi3DoStep` may end at a tick before the step's end.
    pub early_return_allowed: bool,
}

/// How an FMI 3.0 Co-Simulation step with event mode ended.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StepEnd {
    /// A clock tick was reached at the time returned: the master enters event mode.
    pub event: bool,
    /// The step ended there, before its end.
    pub early: bool,
}

impl<M: Model> Instance<M> {
    pub fn new(logger: Logger, interface: Interface) -> Self {
        Instance {
            magic: INSTANCE_MAGIC,
            logger,
            interface,
            core: Core::initial(M::variables().input_starts()),
            sim: None,
            observation: None,
            inputs_pending: false,
            derived: None,
            event_mode_used: false,
            early_return_allowed: false,
        }
    }

    /// Back to the state right after `fmi2Instantiate`, keeping logging settings.
    pub fn reset(&mut self) {
        self.core = Core::initial(M::variables().input_starts());
        self.sim = None;
        self.invalidate_caches();
        self.inputs_pending = false;
    }

    /// Nothing cached is valid any more, and the inputs are handed to the
    /// simulation again before it is used (after a restore).
    pub fn invalidate_caches(&mut self) {
        self.observation = None;
        self.derived = None;
        self.inputs_pending = true;
    }

    pub fn log(&self, status: fmi2Status, message: &str) {
        self.logger.log(status, message);
    }

    pub fn log_event(&self, message: impl FnOnce() -> String) {
        self.logger.log_with(fmi2OK, Category::Events, message);
    }

    // --- state machine -------------------------------------------------------------

    pub fn check_state(&self, function: &str, mask: u16) -> Result<(), String> {
        if self.core.state.bits() & mask == 0 {
            return Err(format!("{function} must not be called in state {}", self.core.state.name()));
        }
        Ok(())
    }

    /// Refuses a function of the other interface, by name.
    pub fn check_interface(&self, function: &str, interface: Interface) -> Result<(), String> {
        if self.interface != interface {
            let (this, other) = match interface {
                Interface::CoSimulation => ("Model Exchange", "Co-Simulation"),
                Interface::ModelExchange => ("Co-Simulation", "Model Exchange"),
            };
            return Err(format!("{function} is a {other} function; this instance was instantiated for {this}"));
        }
        Ok(())
    }

    pub fn setup_experiment(&mut self, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> CallResult {
        if !start.is_finite() {
            return Err(format!("fmi2SetupExperiment: startTime {start} is not finite"));
        }
        if let Some(stop) = stop
            && !(stop.is_finite() && stop >= start)
        {
            return Err(format!("fmi2SetupExperiment: stopTime {stop} must be finite and >= startTime {start}"));
        }
        if let Some(tol) = tolerance {
            if !(tol.is_finite() && tol > 0.0) {
                return Err(format!("fmi2SetupExperiment: tolerance {tol} must be finite and > 0"));
            }
            let mut params = self.core.params.clone();
            if let Some(message) = M::request_tolerance(&mut params, tol) {
                self.take_parameters(params)?;
                self.log_event(|| message);
            }
        }
        self.core.start_time = start;
        self.core.stop_time = stop;
        Ok(fmi2OK)
    }

    pub fn enter_initialization_mode(&mut self) -> CallResult {
        self.core.state = State::InitializationMode;
        self.sim = None;
        self.observation = None;
        Ok(fmi2OK)
    }

    pub fn exit_initialization_mode(&mut self) -> CallResult {
        self.ensure_simulation()?;
        if self.logger.is_on(Category::Events) {
            let sim = self.sim.as_ref().expect("built above");
            let message =
                format!("initialised at t = {} s: {}", self.core.start_time, M::started(sim, &self.core.params));
            self.log_event(|| message);
        }
        self.core.last_successful_time = self.core.start_time;
        self.core.state = match self.interface {
            Interface::CoSimulation => State::StepComplete,
            Interface::ModelExchange => State::EventMode,
        };
        Ok(fmi2OK)
    }

    /// Builds the simulation from the parameters if needed (initialisation mode).
    fn ensure_simulation(&mut self) -> Result<(), String> {
        if self.sim.is_none() {
            self.validate(&self.core.params)?;
            let inputs = self.input_values(self.core.start_time);
            self.sim = Some(M::start(&self.core.params, self.core.start_time, &inputs)?);
            self.observation = None;
            self.inputs_pending = false;
        }
        Ok(())
    }

    fn input_values(&self, reference_time: f64) -> InputValues {
        InputValues { value: self.core.inputs, rate: self.core.input_rates, reference_time }
    }

    pub fn terminate(&mut self) -> CallResult {
        self.core.state = State::Terminated;
        Ok(fmi2OK)
    }

    /// Every parameter in its declared range, and the set consistent as a whole.
    pub fn validate(&self, p: &M::Params) -> Result<(), String> {
        M::variables().check_parameter_ranges(p)?;
        M::check_parameters(p)
    }

    // --- Co-Simulation -------------------------------------------------------------

    pub fn do_step(&mut self, t: f64, h: f64) -> CallResult {
        let t_end = self.check_step(t, h)?;
        self.advance_step(t, t_end, M::advance)
    }

    /// FMI 3.0 Co-Simulation with event mode: a step that ends at the clock's
    /// next tick if it reaches it, early if it would pass it (if allowed;
    /// else refused), with the tick left to event mode.
    pub fn do_step_to_tick(&mut self, t: f64, h: f64) -> Result<(fmi2Status, StepEnd), String> {
        let t_end = self.check_step(t, h)?;
        let sim = self.sim.as_ref().expect("checked by check_step");
        if M::tick_due(sim) {
            return Err("fmi2DoStep: the clock tick at this time has not been handled in event mode".into());
        }
        let tick = M::next_tick(sim);
        // A tick within the model's own tolerance of the end is reached there.
        let mut end = t_end;
        let mut early = false;
        if tick < t_end && !M::ticks_at(sim, t_end) {
            if !self.early_return_allowed {
                return Err(format!(
                    "fmi2DoStep: the step from {t} s to {t_end} s passes the clock tick at {tick} s; with \
                     eventModeUsed the step must end there, or earlyReturnAllowed be true"
                ));
            }
            end = tick;
            early = true;
        }
        let status = self.advance_step(t, end, M::advance_to_tick)?;
        let sim = self.sim.as_ref().expect("checked by check_step");
        Ok((status, StepEnd { event: M::tick_due(sim), early }))
    }

    /// Event mode of FMI 3.0 Co-Simulation: runs the clock's due tick on the
    /// inputs set so far; returns the time of the next one.
    pub fn update_clocked(&mut self) -> Result<f64, String> {
        self.apply_inputs()?;
        let sim = self.sim.as_mut().ok_or("no simulation (internal state lost)")?;
        if M::tick_due(sim) {
            M::tick(sim)?;
            self.observation = None;
            let sim = self.sim.as_ref().expect("checked above");
            let (t, n) = (M::time(sim), M::next_tick(sim));
            self.log_event(|| format!("clock tick at t = {t} s; the next at {n} s"));
        }
        Ok(M::next_tick(self.sim.as_ref().expect("checked above")))
    }

    /// Whether the clock ticks at the current time and has not run yet.
    pub fn tick_due(&self) -> bool {
        self.sim.as_ref().is_some_and(M::tick_due)
    }

    /// Checks a step's arguments against the instance; returns its end.
    fn check_step(&self, t: f64, h: f64) -> Result<f64, String> {
        if !t.is_finite() || !h.is_finite() {
            return Err(format!(
                "fmi2DoStep: currentCommunicationPoint {t} and communicationStepSize {h} must be finite"
            ));
        }
        if h <= 0.0 {
            return Err(format!("fmi2DoStep: communicationStepSize must be > 0, got {h}"));
        }
        let now = M::time(self.sim.as_ref().ok_or("fmi2DoStep: no simulation (internal state lost)")?);
        if (t - now).abs() > TIME_MATCH_TOLERANCE * now.abs().max(1.0) {
            return Err(format!(
                "fmi2DoStep: currentCommunicationPoint {t} does not match the FMU's time {now} (difference {:e} s)",
                t - now
            ));
        }
        let t_end = t + h;
        if let Some(stop) = self.core.stop_time
            && t_end > stop + TIME_MATCH_TOLERANCE * stop.abs().max(1.0)
        {
            return Err(format!(
                "fmi2DoStep: step to {t_end} s passes the stopTime {stop} s set in fmi2SetupExperiment"
            ));
        }
        Ok(t_end)
    }

    /// Advances a checked step by `advance`; a model error discards the step.
    fn advance_step(
        &mut self,
        t: f64,
        t_end: f64,
        advance: fn(&mut M::Simulation, f64) -> Result<(), String>,
    ) -> CallResult {
        self.inputs_pending = true;
        self.apply_inputs()?;
        self.observation = None;
        let sim = self.sim.as_mut().expect("checked by check_step");
        let result = advance(sim, t_end);
        let reached = M::time(sim);
        self.core.last_successful_time = reached;
        match result {
            Ok(()) => Ok(fmi2OK),
            Err(e) => {
                // The simulation stopped at its last good time, a valid state.
                self.core.state = State::StepFailed;
                self.log(
                    fmi2Discard,
                    &format!("fmi2DoStep from {t} s to {t_end} s: {e}; the state is kept at t = {reached} s"),
                );
                Ok(fmi2Discard)
            }
        }
    }

    // --- Model Exchange ------------------------------------------------------------

    /// The running simulation with the latest inputs, built first in
    /// initialisation mode.
    fn me_simulation(&mut self, function: &str) -> Result<&mut M::Simulation, String> {
        if self.core.state == State::InitializationMode {
            self.ensure_simulation()?;
        }
        self.apply_inputs()?;
        self.sim.as_mut().ok_or_else(|| format!("{function}: no simulation before initialisation"))
    }

    fn check_count(function: &str, what: &str, given: usize, expected: usize) -> Result<(), String> {
        if given != expected {
            return Err(format!("{function}: {what} = {given}, the model has {expected}"));
        }
        Ok(())
    }

    fn me_info(&self) -> crate::model::ModelExchangeInfo {
        M::description().model_exchange.expect("a Model Exchange instance exists only for a Model Exchange model")
    }

    pub fn set_time(&mut self, t: f64) -> CallResult {
        if !t.is_finite() {
            return Err(format!("fmi2SetTime: time {t} is not finite"));
        }
        let sim = self.me_simulation("fmi2SetTime")?;
        M::set_time(sim, t);
        self.observation = None;
        Ok(fmi2OK)
    }

    pub fn set_continuous_states(&mut self, x: &[f64]) -> CallResult {
        Self::check_count("fmi2SetContinuousStates", "nx", x.len(), self.me_info().states.len())?;
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(format!(
                "fmi2SetContinuousStates: state {} ({}) = {} is not finite",
                i,
                self.me_info().states[i],
                x[i]
            ));
        }
        let sim = self.me_simulation("fmi2SetContinuousStates")?;
        M::set_continuous_states(sim, x)?;
        self.observation = None;
        Ok(fmi2OK)
    }

    pub fn get_continuous_states(&mut self, x: &mut [f64]) -> CallResult {
        Self::check_count("fmi2GetContinuousStates", "nx", x.len(), self.me_info().states.len())?;
        M::continuous_states(self.me_simulation("fmi2GetContinuousStates")?, x);
        Ok(fmi2OK)
    }

    pub fn get_derivatives(&mut self, dx: &mut [f64]) -> CallResult {
        Self::check_count("fmi2GetDerivatives", "nx", dx.len(), self.me_info().states.len())?;
        M::derivatives(self.me_simulation("fmi2GetDerivatives")?, dx);
        Ok(fmi2OK)
    }

    pub fn get_event_indicators(&mut self, z: &mut [f64]) -> CallResult {
        Self::check_count("fmi2GetEventIndicators", "ni", z.len(), self.me_info().event_indicators)?;
        M::event_indicators(self.me_simulation("fmi2GetEventIndicators")?, z);
        Ok(fmi2OK)
    }

    /// The event indicators at the current state in either interface (FMI 3.0
    /// declares them as variables, which a Co-Simulation master may read too).
    /// A Co-Simulation instance evaluates them on a copy of its simulation, so
    /// its own integrator is left exactly as it was.
    pub fn event_indicators_as_variables(&mut self, z: &mut [f64]) -> CallResult {
        if self.interface == Interface::ModelExchange {
            return self.get_event_indicators(z);
        }
        let expected = M::description().model_exchange.map_or(0, |me| me.event_indicators);
        Self::check_count("event indicators", "count", z.len(), expected)?;
        if self.core.state == State::InitializationMode {
            self.ensure_simulation()?;
        }
        self.apply_inputs()?;
        let sim = self.sim.as_ref().ok_or("event indicators are available only after initialisation")?;
        let mut copy = M::restore(&self.core.params, &M::snapshot(sim), None);
        M::event_indicators(&mut copy, z);
        Ok(fmi2OK)
    }

    pub fn get_nominals(&mut self, x: &mut [f64]) -> CallResult {
        Self::check_count("fmi2GetNominalsOfContinuousStates", "nx", x.len(), self.me_info().states.len())?;
        M::nominals(&self.core.params, x);
        Ok(fmi2OK)
    }

    pub fn enter_event_mode(&mut self) -> CallResult {
        self.core.state = State::EventMode;
        Ok(fmi2OK)
    }

    pub fn new_discrete_states(&mut self, info: &mut fmi2EventInfo) -> CallResult {
        let sim = self.me_simulation("fmi2NewDiscreteStates")?;
        let update = M::update_discrete_states(sim);
        self.observation = None;
        info.newDiscreteStatesNeeded = fmi2False;
        info.terminateSimulation = fmi2_bool(update.terminate_simulation);
        info.nominalsOfContinuousStatesChanged = fmi2_bool(update.nominals_of_continuous_states_changed);
        info.valuesOfContinuousStatesChanged = fmi2_bool(update.values_of_continuous_states_changed);
        info.nextEventTimeDefined = fmi2_bool(update.next_event_time.is_some());
        info.nextEventTime = update.next_event_time.unwrap_or(0.0);
        Ok(fmi2OK)
    }

    pub fn enter_continuous_time_mode(&mut self) -> CallResult {
        self.core.state = State::ContinuousTimeMode;
        Ok(fmi2OK)
    }

    /// Returns whether the host must enter event mode now.
    pub fn completed_integrator_step(&mut self) -> Result<bool, String> {
        let sim = self.me_simulation("fmi2CompletedIntegratorStep")?;
        let event = M::completed_integrator_step(sim);
        self.core.last_successful_time = M::time(sim);
        self.observation = None;
        Ok(event)
    }

    // --- variables -------------------------------------------------------------------

    fn observation(&mut self) -> Result<M::Observation, String> {
        if let Some(o) = self.observation {
            return Ok(o);
        }
        if self.core.state == State::InitializationMode {
            self.ensure_simulation()?;
        }
        self.apply_inputs()?;
        let sim = self.sim.as_ref().ok_or("outputs are available only after initialisation")?;
        let o = M::observe(sim, &self.core.params);
        self.observation = Some(o);
        Ok(o)
    }

    fn derived(&mut self) -> &M::Derived {
        self.derived.get_or_insert_with(|| M::derive(&self.core.params))
    }

    pub fn time(&self) -> f64 {
        self.sim.as_ref().map_or(self.core.start_time, M::time)
    }

    pub fn get_real(&mut self, vrs: &[fmi2ValueReference], values: &mut [f64]) -> CallResult {
        let table = M::variables();
        for (vr, out) in vrs.iter().zip(values.iter_mut()) {
            let v = table.lookup(VarType::Real, *vr, "fmi2GetReal")?;
            *out = match v.access {
                Access::Time => self.time(),
                Access::Input { slot, .. } => self.core.inputs[slot],
                Access::RealParam { get, .. } => get(&self.core.params),
                Access::RealCalculated(f) => {
                    let params = self.core.params.clone();
                    f(self.derived(), &params)
                }
                Access::RealOutput(f) => {
                    let o = self.observation()?;
                    f(&o, &self.core.params)
                }
                Access::RealOutputAt { get, index } => {
                    let o = self.observation()?;
                    get(&o, &self.core.params, index)
                }
                _ => unreachable!("a Real lookup returns Real variables"),
            };
        }
        Ok(fmi2OK)
    }

    pub fn get_integer(&mut self, vrs: &[fmi2ValueReference], values: &mut [i32]) -> CallResult {
        let table = M::variables();
        for (vr, out) in vrs.iter().zip(values.iter_mut()) {
            let v = table.lookup(VarType::Integer, *vr, "fmi2GetInteger")?;
            *out = match v.access {
                Access::IntParam { get, .. } => get(&self.core.params),
                Access::IntOutput(f) => f(&self.observation()?),
                Access::IntOutputAt { get, index } => get(&self.observation()?, index),
                _ => unreachable!("an Integer lookup returns Integer variables"),
            };
        }
        Ok(fmi2OK)
    }

    pub fn get_boolean(&mut self, vrs: &[fmi2ValueReference], values: &mut [i32]) -> CallResult {
        let table = M::variables();
        for (vr, out) in vrs.iter().zip(values.iter_mut()) {
            let v = table.lookup(VarType::Boolean, *vr, "fmi2GetBoolean")?;
            let b = match v.access {
                Access::BoolParam { get, .. } => get(&self.core.params),
                Access::BoolOutput(f) => f(&self.observation()?),
                _ => unreachable!("a Boolean lookup returns Boolean variables"),
            };
            *out = fmi2_bool(b);
        }
        Ok(fmi2OK)
    }

    /// May this variable be set now? (FMI 2.0 §3.2.3, §4.2.4.)
    fn check_settable(&self, v: &Variable<M>, function: &str) -> Result<(), String> {
        let before_run = matches!(self.core.state, State::Instantiated | State::InitializationMode);
        match v.causality {
            Causality::Input => Ok(()),
            Causality::Parameter if before_run => Ok(()),
            Causality::Parameter if v.variability == Variability::Tunable => {
                if self.core.state == State::ContinuousTimeMode {
                    Err(format!(
                        "{function}: the tunable parameter {} can be set in event mode, not in continuous-time mode",
                        v.name
                    ))
                } else {
                    Ok(())
                }
            }
            Causality::Parameter => Err(format!(
                "{function}: {} is a fixed parameter; it can be set only before fmi2ExitInitializationMode",
                v.name
            )),
            _ => Err(format!("{function}: {} is {:?} and cannot be set", v.name, v.causality)),
        }
    }

    /// All values are checked before any is taken, so a rejected call changes nothing.
    pub fn set_real(&mut self, vrs: &[fmi2ValueReference], values: &[f64]) -> CallResult {
        let table = M::variables();
        for (vr, x) in vrs.iter().zip(values) {
            let v = table.lookup(VarType::Real, *vr, "fmi2SetReal")?;
            self.check_settable(v, "fmi2SetReal")?;
            v.check_range(*x, "fmi2SetReal")?;
        }
        let mut candidate = None::<M::Params>;
        let (mut inputs, mut rates, mut inputs_set) = (self.core.inputs, self.core.input_rates, false);
        for (vr, x) in vrs.iter().zip(values) {
            match table.lookup(VarType::Real, *vr, "fmi2SetReal")?.access {
                Access::RealParam { set, .. } => set(candidate.get_or_insert_with(|| self.core.params.clone()), *x),
                Access::Input { slot, .. } => {
                    inputs[slot] = *x;
                    // A new value restarts the input's interpolation from it.
                    rates[slot] = 0.0;
                    inputs_set = true;
                }
                _ => {}
            }
        }
        if let Some(p) = candidate {
            // Each value set was range-checked above and the rest were valid:
            // only the consistency across parameters is left to check.
            M::check_parameters(&p)?;
            self.take_parameters(p)?;
        }
        if inputs_set {
            self.core.inputs = inputs;
            self.core.input_rates = rates;
            self.refresh_inputs();
        }
        Ok(fmi2OK)
    }

    pub fn set_integer(&mut self, vrs: &[fmi2ValueReference], values: &[i32]) -> CallResult {
        let table = M::variables();
        let mut p = self.core.params.clone();
        for (vr, x) in vrs.iter().zip(values) {
            let v = table.lookup(VarType::Integer, *vr, "fmi2SetInteger")?;
            self.check_settable(v, "fmi2SetInteger")?;
            let Access::IntParam { set, .. } = v.access else { unreachable!("only parameters are settable") };
            if v.check_range(f64::from(*x), "fmi2SetInteger").is_err() {
                return Err(format!("fmi2SetInteger: {} = {x} rejected: allowed values {}", v.name, v.range_text()));
            }
            set(&mut p, *x);
        }
        self.validate(&p)?;
        self.take_parameters(p)?;
        Ok(fmi2OK)
    }

    pub fn set_boolean(&mut self, vrs: &[fmi2ValueReference], values: &[i32]) -> CallResult {
        let table = M::variables();
        let mut p = self.core.params.clone();
        for (vr, x) in vrs.iter().zip(values) {
            let v = table.lookup(VarType::Boolean, *vr, "fmi2SetBoolean")?;
            self.check_settable(v, "fmi2SetBoolean")?;
            let Access::BoolParam { set, .. } = v.access else { unreachable!("only parameters are settable") };
            set(&mut p, *x != fmi2False);
        }
        self.validate(&p)?;
        self.take_parameters(p)?;
        Ok(fmi2OK)
    }

    /// Takes a checked parameter set; if the simulation refuses it, nothing changes.
    fn take_parameters(&mut self, p: M::Params) -> Result<(), String> {
        if p == self.core.params {
            return Ok(());
        }
        match self.core.state {
            // Before the run starts the model is rebuilt from scratch.
            State::Instantiated | State::InitializationMode => self.sim = None,
            // A tunable parameter changed mid-run: new laws, same state.
            _ => {
                if let Some(sim) = self.sim.as_mut() {
                    M::retune(sim, &p)?;
                }
            }
        }
        if !M::same_derived(&self.core.params, &p) {
            self.derived = None;
        }
        self.core.params = p;
        self.observation = None;
        Ok(())
    }

    pub fn set_input_derivatives(&mut self, vrs: &[fmi2ValueReference], orders: &[i32], values: &[f64]) -> CallResult {
        let table = M::variables();
        let mut new_rates = self.core.input_rates;
        for ((vr, order), x) in vrs.iter().zip(orders).zip(values) {
            let v = table.lookup(VarType::Real, *vr, "fmi2SetRealInputDerivatives")?;
            let Access::Input { slot, .. } = v.access else {
                return Err(format!("fmi2SetRealInputDerivatives: {} is not an input", v.name));
            };
            if !M::description().can_interpolate_inputs {
                return Err(
                    "fmi2SetRealInputDerivatives: this FMU does not interpolate inputs (canInterpolateInputs is false)"
                        .into(),
                );
            }
            if *order != 1 {
                return Err(format!(
                    "fmi2SetRealInputDerivatives: order {order} for {} not supported (inputs are interpolated linearly: order 1 only)",
                    v.name
                ));
            }
            if !x.is_finite() {
                return Err(format!("fmi2SetRealInputDerivatives: derivative of {} = {x} is not finite", v.name));
            }
            new_rates[slot] = *x;
        }
        self.core.input_rates = new_rates;
        self.refresh_inputs();
        Ok(fmi2OK)
    }

    /// Inputs changed. They reach a running simulation at the next output read
    /// or step (`apply_inputs`), so a SetReal + SetRealInputDerivatives pair
    /// costs the simulation one restart, not two.
    fn refresh_inputs(&mut self) {
        self.observation = None;
        if matches!(self.core.state, State::Instantiated | State::InitializationMode) {
            self.sim = None;
            return;
        }
        self.inputs_pending = true;
    }

    fn apply_inputs(&mut self) -> Result<(), String> {
        if !self.inputs_pending {
            return Ok(());
        }
        if let Some(t) = self.sim.as_ref().map(M::time) {
            let inputs = self.input_values(t);
            let sim = self.sim.as_mut().expect("checked above");
            match self.interface {
                Interface::CoSimulation => M::set_inputs(sim, &inputs)?,
                Interface::ModelExchange => M::set_inputs_frozen(sim, &inputs)?,
            }
        }
        self.inputs_pending = false;
        Ok(())
    }
}

pub fn fmi2_bool(b: bool) -> fmi2Boolean {
    if b { fmi2True } else { fmi2False }
}
