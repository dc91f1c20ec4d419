//! One FMU instance: the FMI 2.0 Co-Simulation state machine, logging, and the
//! variable get/set dispatch over the variable table. No C types leak in here
//! beyond status codes; `exports` does the pointer work.

use std::ffi::CString;

use super::types::*;
use super::variables::{Access, Causality, VarType, Variable, Variability, find};
use crate::model::Inputs;
use crate::model::params::Params;
use crate::simulation::{Observation, Simulation};

/// FMI 2.0 Co-Simulation states (spec Figure 8), one bit each for call masks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum State {
    Instantiated = 1 << 0,
    InitializationMode = 1 << 1,
    StepComplete = 1 << 2,
    StepFailed = 1 << 3,
    Terminated = 1 << 4,
    Error = 1 << 5,
    Fatal = 1 << 6,
}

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
        }
    }
    pub fn from_bits(b: u8) -> Option<State> {
        [
            State::Instantiated,
            State::InitializationMode,
            State::StepComplete,
            State::StepFailed,
            State::Terminated,
            State::Error,
            State::Fatal,
        ]
        .into_iter()
        .find(|s| *s as u8 == b)
    }
}

/// Masks of the states in which a function may be called.
pub mod allowed {
    use super::State::*;
    pub const ANY: u8 = Instantiated as u8
        | InitializationMode as u8
        | StepComplete as u8
        | StepFailed as u8
        | Terminated as u8
        | Error as u8;
    pub const INSTANTIATED: u8 = Instantiated as u8;
    pub const INIT: u8 = InitializationMode as u8;
    pub const STEP: u8 = StepComplete as u8;
    pub const SET: u8 = Instantiated as u8 | InitializationMode as u8 | StepComplete as u8;
    pub const GET: u8 =
        InitializationMode as u8 | StepComplete as u8 | StepFailed as u8 | Terminated as u8 | Error as u8;
    pub const TERMINATE: u8 = StepComplete as u8 | StepFailed as u8;
    pub const STATUS: u8 = StepComplete as u8 | StepFailed as u8 | Terminated as u8;
    pub const SET_STATE: u8 = ANY;
}

/// Log categories declared in the model description.
pub const LOG_CATEGORIES: [(&str, &str); 4] = [
    ("logEvents", "Initialisation, state changes and switching events"),
    ("logStatusWarning", "Messages with status fmi2Warning"),
    ("logStatusError", "Messages with status fmi2Error, fmi2Discard or fmi2Fatal"),
    ("logAll", "Everything, including every call"),
];
const CAT_EVENTS: usize = 0;
const CAT_WARNING: usize = 1;
const CAT_ERROR: usize = 2;
const CAT_ALL: usize = 3;

/// Magic at the start of a live instance, cleared on free.
pub const INSTANCE_MAGIC: u64 = 0x4443_4c4b_494e_5354;

pub struct Instance {
    pub magic: u64,
    pub name: CString,
    callbacks: fmi2CallbackFunctions,
    pub logging_on: bool,
    categories: [bool; 4],
    pub state: State,
    pub params: Params,
    pub inputs: [f64; 2],
    pub input_rates: [f64; 2],
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub sim: Option<Simulation>,
    pub last_successful_time: f64,
    observation: Option<Observation>,
    /// Inputs set since the simulation last saw them.
    inputs_pending: bool,
    /// Modal frequencies cached for the current parameters.
    modal_cache: Option<[f64; 6]>,
}

pub type CallResult = Result<fmi2Status, String>;

/// Relative tolerance when comparing a communication point with the FMU's time:
/// masters accumulate step sizes in floating point (0.1 + 0.2 ≠ 0.3).
const TIME_MATCH_TOLERANCE: f64 = 1e-9;

impl Instance {
    pub fn new(name: CString, callbacks: fmi2CallbackFunctions, logging_on: bool) -> Self {
        let inputs = input_starts();
        Instance {
            magic: INSTANCE_MAGIC,
            name,
            callbacks,
            logging_on,
            categories: [logging_on; 4],
            state: State::Instantiated,
            params: Params::default(),
            inputs,
            input_rates: [0.0; 2],
            start_time: 0.0,
            stop_time: None,
            sim: None,
            last_successful_time: 0.0,
            observation: None,
            inputs_pending: false,
            modal_cache: None,
        }
    }

    /// Back to the state right after `fmi2Instantiate`, keeping logging settings.
    pub fn reset(&mut self) {
        self.state = State::Instantiated;
        self.params = Params::default();
        self.inputs = input_starts();
        self.input_rates = [0.0; 2];
        self.start_time = 0.0;
        self.stop_time = None;
        self.sim = None;
        self.last_successful_time = 0.0;
        self.observation = None;
        self.inputs_pending = false;
        self.modal_cache = None;
    }

    /// After a state restore: nothing cached is valid, and the inputs are
    /// handed to the restored simulation again before it is used.
    pub fn invalidate_caches(&mut self) {
        self.observation = None;
        self.modal_cache = None;
        self.inputs_pending = true;
    }

    // --- logging -------------------------------------------------------------

    pub fn log(&self, status: fmi2Status, message: &str) {
        let category = match status {
            fmi2OK => CAT_EVENTS,
            fmi2Warning => CAT_WARNING,
            _ => CAT_ERROR,
        };
        // Errors always reach the logger; the rest only when asked for.
        let wanted = status >= fmi2Discard || (self.logging_on && (self.categories[category] || self.categories[CAT_ALL]));
        if !wanted {
            return;
        }
        let Some(logger) = self.callbacks.logger else { return };
        let cat = CString::new(LOG_CATEGORIES[category].0).unwrap_or_default();
        let msg = CString::new(message.replace('\0', " ")).unwrap_or_default();
        // SAFETY: the logger was supplied by the importer for this instance; the
        // message goes through "%s" so no importer-side formatting is applied to it.
        unsafe {
            logger(self.callbacks.componentEnvironment, self.name.as_ptr(), status, cat.as_ptr(), c"%s".as_ptr(), msg.as_ptr());
        }
    }

    pub fn log_call(&self, function: &str) {
        if self.logging_on && self.categories[CAT_ALL] {
            self.log(fmi2OK, &format!("{function}()"));
        }
    }

    pub fn set_debug_logging(&mut self, on: bool, categories: &[String]) -> CallResult {
        if categories.is_empty() {
            self.logging_on = on;
            self.categories = [on; 4];
            return Ok(fmi2OK);
        }
        let mut idx = Vec::new();
        for c in categories {
            match LOG_CATEGORIES.iter().position(|(n, _)| n == c) {
                Some(i) => idx.push(i),
                None => {
                    let known: Vec<&str> = LOG_CATEGORIES.iter().map(|c| c.0).collect();
                    return Err(format!("unknown log category \"{c}\"; known: {}", known.join(", ")));
                }
            }
        }
        self.logging_on = self.logging_on || on;
        for i in idx {
            self.categories[i] = on;
        }
        Ok(fmi2OK)
    }

    // --- state machine -----------------------------------------------------------

    pub fn check_state(&self, function: &str, mask: u8) -> Result<(), String> {
        if self.state as u8 & mask == 0 {
            return Err(format!("{function} must not be called in state {}", self.state.name()));
        }
        Ok(())
    }

    pub fn setup_experiment(&mut self, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> CallResult {
        if !start.is_finite() {
            return Err(format!("fmi2SetupExperiment: startTime {start} is not finite"));
        }
        if let Some(stop) = stop {
            if !(stop.is_finite() && stop >= start) {
                return Err(format!("fmi2SetupExperiment: stopTime {stop} must be finite and >= startTime {start}"));
            }
        }
        if let Some(tol) = tolerance {
            // The model's own `solver.tolerance` parameter governs accuracy; a
            // master's tolerance is accepted only as a tighter request.
            if !(tol.is_finite() && tol > 0.0) {
                return Err(format!("fmi2SetupExperiment: tolerance {tol} must be finite and > 0"));
            }
            if tol < self.params.tolerance {
                self.params.tolerance = tol.max(1e-12);
                self.log(fmi2OK, &format!("solver.tolerance tightened to {} by fmi2SetupExperiment", self.params.tolerance));
            }
        }
        self.start_time = start;
        self.stop_time = stop;
        Ok(fmi2OK)
    }

    pub fn enter_initialization_mode(&mut self) -> CallResult {
        self.state = State::InitializationMode;
        self.sim = None;
        self.observation = None;
        Ok(fmi2OK)
    }

    pub fn exit_initialization_mode(&mut self) -> CallResult {
        self.ensure_simulation()?;
        let sim = self.sim.as_ref().expect("built above");
        let o = sim.observe();
        self.log(
            fmi2OK,
            &format!(
                "initialised at t = {} s: engine {:.1} rpm, engine torque {} N.m, final-drive torque {:.2} N.m, contacts {:?}",
                self.start_time,
                o.speed[0] * 30.0 / std::f64::consts::PI,
                o.loads.engine_torque,
                o.loads.element[4] * self.params.final_drive_radius_wheel,
                o.contact.map(|c| c.as_i32())
            ),
        );
        self.last_successful_time = self.start_time;
        self.state = State::StepComplete;
        Ok(fmi2OK)
    }

    /// Builds the simulation from the parameters if needed (initialisation mode).
    fn ensure_simulation(&mut self) -> Result<(), String> {
        if self.sim.is_none() {
            validate_parameters(&self.params)?;
            let inputs = self.model_inputs(self.start_time);
            self.sim = Some(Simulation::new(&self.params, self.start_time, inputs));
            self.observation = None;
        }
        Ok(())
    }

    fn model_inputs(&self, reference_time: f64) -> Inputs {
        Inputs {
            engine_torque: self.inputs[0],
            engine_torque_rate: self.input_rates[0],
            road_drag: self.inputs[1],
            road_drag_rate: self.input_rates[1],
            reference_time,
        }
    }

    pub fn terminate(&mut self) -> CallResult {
        self.state = State::Terminated;
        Ok(fmi2OK)
    }

    pub fn do_step(&mut self, t: f64, h: f64) -> CallResult {
        if !t.is_finite() || !h.is_finite() {
            return Err(format!("fmi2DoStep: currentCommunicationPoint {t} and communicationStepSize {h} must be finite"));
        }
        if h <= 0.0 {
            return Err(format!("fmi2DoStep: communicationStepSize must be > 0, got {h}"));
        }
        let now = self.sim.as_ref().ok_or("fmi2DoStep: no simulation (internal state lost)")?.time();
        if (t - now).abs() > TIME_MATCH_TOLERANCE * now.abs().max(1.0) {
            return Err(format!(
                "fmi2DoStep: currentCommunicationPoint {t} does not match the FMU's time {now} (difference {:e} s)",
                t - now
            ));
        }
        let t_end = t + h;
        if let Some(stop) = self.stop_time {
            if t_end > stop + TIME_MATCH_TOLERANCE * stop.abs().max(1.0) {
                return Err(format!("fmi2DoStep: step to {t_end} s passes the stopTime {stop} s set in fmi2SetupExperiment"));
            }
        }
        self.inputs_pending = true;
        self.apply_inputs();
        self.observation = None;
        let sim = self.sim.as_mut().expect("checked above");
        let result = sim.advance_to(t_end);
        let reached = sim.time();
        self.last_successful_time = reached;
        match result {
            Ok(()) => Ok(fmi2OK),
            Err(e) => {
                // The integrator stopped at its last accepted step, a valid state.
                self.state = State::StepFailed;
                self.log(fmi2Discard, &format!("fmi2DoStep from {t} s to {t_end} s: {e}; the state is kept at t = {reached} s"));
                Ok(fmi2Discard)
            }
        }
    }

    // --- variables -----------------------------------------------------------------

    fn lookup(&self, var_type: VarType, vr: fmi2ValueReference, function: &str) -> Result<&'static Variable, String> {
        find(var_type, vr).ok_or_else(|| format!("{function}: unknown value reference {vr} for type {var_type:?}"))
    }

    fn observation(&mut self) -> Result<Observation, String> {
        if let Some(o) = self.observation {
            return Ok(o);
        }
        if self.state == State::InitializationMode {
            self.ensure_simulation()?;
        }
        self.apply_inputs();
        let sim = self.sim.as_ref().ok_or("outputs are available only after initialisation")?;
        let o = sim.observe();
        self.observation = Some(o);
        Ok(o)
    }

    fn modal_frequencies(&mut self) -> [f64; 6] {
        if let Some(f) = self.modal_cache {
            return f;
        }
        let f = crate::linear::modes(&self.params).elastic_frequencies_hz();
        self.modal_cache = Some(f);
        f
    }

    pub fn get_real(&mut self, vrs: &[fmi2ValueReference], values: &mut [f64]) -> CallResult {
        for (vr, out) in vrs.iter().zip(values.iter_mut()) {
            let v = self.lookup(VarType::Real, *vr, "fmi2GetReal")?;
            *out = match v.access {
                Access::Time => self.sim.as_ref().map_or(self.start_time, |s| s.time()),
                Access::Input { slot, .. } => self.inputs[slot as usize],
                Access::RealParam { get, .. } => get(&self.params),
                Access::RealCalculated(f) => {
                    if v.name.starts_with("modal.f") {
                        let i = (v.vr - 310) as usize;
                        self.modal_frequencies()[i]
                    } else {
                        f(&self.params)
                    }
                }
                Access::RealOutput(f) => {
                    let o = self.observation()?;
                    f(&o, &self.params)
                }
                _ => unreachable!("a Real lookup returns Real variables"),
            };
        }
        Ok(fmi2OK)
    }

    pub fn get_integer(&mut self, vrs: &[fmi2ValueReference], values: &mut [i32]) -> CallResult {
        for (vr, out) in vrs.iter().zip(values.iter_mut()) {
            let v = self.lookup(VarType::Integer, *vr, "fmi2GetInteger")?;
            *out = match v.access {
                Access::IntParam { get, .. } => get(&self.params),
                Access::IntOutput(f) => f(&self.observation()?),
                _ => unreachable!("an Integer lookup returns Integer variables"),
            };
        }
        Ok(fmi2OK)
    }

    pub fn get_boolean(&mut self, vrs: &[fmi2ValueReference], values: &mut [i32]) -> CallResult {
        for (vr, out) in vrs.iter().zip(values.iter_mut()) {
            let v = self.lookup(VarType::Boolean, *vr, "fmi2GetBoolean")?;
            let b = match v.access {
                Access::BoolParam { get, .. } => get(&self.params),
                Access::BoolOutput(f) => f(&self.observation()?),
                _ => unreachable!("a Boolean lookup returns Boolean variables"),
            };
            *out = if b { fmi2True } else { fmi2False };
        }
        Ok(fmi2OK)
    }

    /// May this variable be set now? (FMI 2.0 §3.2.3 for Co-Simulation.)
    fn check_settable(&self, v: &Variable, function: &str) -> Result<(), String> {
        match (v.causality, self.state) {
            (Causality::Input, _) => Ok(()),
            (Causality::Parameter, State::Instantiated | State::InitializationMode) => Ok(()),
            (Causality::Parameter, _) if v.variability == Variability::Tunable => Ok(()),
            (Causality::Parameter, _) => Err(format!(
                "{function}: {} is a fixed parameter; it can be set only before fmi2ExitInitializationMode",
                v.name
            )),
            _ => Err(format!("{function}: {} is {:?} and cannot be set", v.name, v.causality)),
        }
    }

    fn check_range(v: &Variable, x: f64, function: &str) -> Result<(), String> {
        if !x.is_finite() {
            return Err(format!("{function}: {} = {x} rejected: not a finite number", v.name));
        }
        if v.min.is_some_and(|m| x < m) || v.max.is_some_and(|m| x > m) {
            return Err(format!(
                "{function}: {} = {x} rejected: allowed range {} {}",
                v.name,
                v.range_text(),
                v.unit
            ));
        }
        Ok(())
    }

    /// All values are checked before any is taken, so a rejected call changes nothing.
    pub fn set_real(&mut self, vrs: &[fmi2ValueReference], values: &[f64]) -> CallResult {
        for (vr, x) in vrs.iter().zip(values) {
            let v = self.lookup(VarType::Real, *vr, "fmi2SetReal")?;
            self.check_settable(v, "fmi2SetReal")?;
            Self::check_range(v, *x, "fmi2SetReal")?;
        }
        let mut candidate = None::<Params>;
        let (mut inputs, mut rates, mut inputs_set) = (self.inputs, self.input_rates, false);
        for (vr, x) in vrs.iter().zip(values) {
            match self.lookup(VarType::Real, *vr, "fmi2SetReal")?.access {
                Access::RealParam { set, .. } => set(candidate.get_or_insert_with(|| self.params.clone()), *x),
                Access::Input { slot, .. } => {
                    inputs[slot as usize] = *x;
                    // A new value restarts the input's interpolation from it.
                    rates[slot as usize] = 0.0;
                    inputs_set = true;
                }
                _ => {}
            }
        }
        if let Some(p) = candidate {
            validate_parameters(&p)?;
            self.take_parameters(p);
        }
        if inputs_set {
            self.inputs = inputs;
            self.input_rates = rates;
            self.refresh_inputs();
        }
        Ok(fmi2OK)
    }

    pub fn set_integer(&mut self, vrs: &[fmi2ValueReference], values: &[i32]) -> CallResult {
        let mut p = self.params.clone();
        for (vr, x) in vrs.iter().zip(values) {
            let v = self.lookup(VarType::Integer, *vr, "fmi2SetInteger")?;
            self.check_settable(v, "fmi2SetInteger")?;
            let Access::IntParam { set, .. } = v.access else { unreachable!("only parameters are settable") };
            if !set(&mut p, *x) {
                return Err(format!("fmi2SetInteger: {} = {x} rejected: allowed values {}", v.name, v.range_text()));
            }
        }
        validate_parameters(&p)?;
        self.take_parameters(p);
        Ok(fmi2OK)
    }

    pub fn set_boolean(&mut self, vrs: &[fmi2ValueReference], values: &[i32]) -> CallResult {
        let mut p = self.params.clone();
        for (vr, x) in vrs.iter().zip(values) {
            let v = self.lookup(VarType::Boolean, *vr, "fmi2SetBoolean")?;
            self.check_settable(v, "fmi2SetBoolean")?;
            let Access::BoolParam { set, .. } = v.access else { unreachable!("only parameters are settable") };
            set(&mut p, *x != fmi2False);
        }
        self.take_parameters(p);
        Ok(fmi2OK)
    }

    fn take_parameters(&mut self, p: Params) {
        if p == self.params {
            return;
        }
        self.params = p;
        self.modal_cache = None;
        self.observation = None;
        match self.state {
            // Before the run starts the model is rebuilt from scratch.
            State::Instantiated | State::InitializationMode => self.sim = None,
            // A tunable parameter changed mid-run: new laws, same state.
            _ => {
                if let Some(sim) = self.sim.as_mut() {
                    sim.retune(&self.params);
                }
            }
        }
    }

    pub fn set_input_derivatives(&mut self, vrs: &[fmi2ValueReference], orders: &[i32], values: &[f64]) -> CallResult {
        let mut new_rates = self.input_rates;
        for ((vr, order), x) in vrs.iter().zip(orders).zip(values) {
            let v = self.lookup(VarType::Real, *vr, "fmi2SetRealInputDerivatives")?;
            let Access::Input { slot, .. } = v.access else {
                return Err(format!("fmi2SetRealInputDerivatives: {} is not an input", v.name));
            };
            if *order != 1 {
                return Err(format!(
                    "fmi2SetRealInputDerivatives: order {order} for {} not supported (inputs are interpolated linearly: order 1 only)",
                    v.name
                ));
            }
            if !x.is_finite() {
                return Err(format!("fmi2SetRealInputDerivatives: derivative of {} = {x} is not finite", v.name));
            }
            new_rates[slot as usize] = *x;
        }
        self.input_rates = new_rates;
        self.refresh_inputs();
        Ok(fmi2OK)
    }

    /// Inputs changed between steps. They reach a running simulation at the next
    /// output read or step (`apply_inputs`), so a SetReal + SetRealInputDerivatives
    /// pair costs the integrator one restart, not two.
    fn refresh_inputs(&mut self) {
        self.observation = None;
        if matches!(self.state, State::Instantiated | State::InitializationMode) {
            self.sim = None;
            return;
        }
        self.inputs_pending = true;
    }

    fn apply_inputs(&mut self) {
        if !self.inputs_pending {
            return;
        }
        self.inputs_pending = false;
        if let Some(t) = self.sim.as_ref().map(|s| s.time()) {
            let inputs = self.model_inputs(t);
            self.sim.as_mut().expect("checked above").set_inputs(inputs);
        }
    }
}

fn input_starts() -> [f64; 2] {
    let mut inputs = [0.0; 2];
    for v in super::variables::VARIABLES {
        if let Access::Input { slot, start } = v.access {
            inputs[slot as usize] = start;
        }
    }
    inputs
}

/// Every parameter in its declared range, and the set consistent as a whole.
pub fn validate_parameters(p: &Params) -> Result<(), String> {
    for v in super::variables::VARIABLES {
        if let Access::RealParam { get, .. } = v.access {
            Instance::check_range(v, get(p), "parameter check")?;
        }
    }
    if p.clutch_phi12 >= 0.0 || p.clutch_phi11 <= 0.0 {
        return Err("parameter check: clutch.phi12 < 0 < clutch.phi11 is required".into());
    }
    Ok(())
}
