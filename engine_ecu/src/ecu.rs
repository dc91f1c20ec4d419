//! The running engine and control unit: the elements of [`crate::model`]
//! composed into the torque path, stepped by a caller on its own time grid.

use crate::model::build_up::TorqueBuildUp;
use crate::model::damping::{DampingSettings, SpeedDifferenceFilter};
use crate::model::delay::{CombustionDelay, DelayLine};
use crate::model::limits::TorqueLimits;
use crate::model::shaping::{LashZoneShaper, ShapingSettings};
use crate::model::task::TaskClock;
use crate::params::{self, AntiJerkMode, DelayMode, Params};

/// What the driver and the driveline give the ECU.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inputs {
    /// `driver.torqueDemand`: the mean torque the pedal asks for [N·m].
    pub torque_demand: f64,
    /// `speed.engine`: crankshaft speed [rad/s].
    pub engine_speed: f64,
    /// `speed.wheels`: wheel speed (ABS sensor) [rad/s].
    pub wheel_speed: f64,
}

impl Inputs {
    pub fn validate(&self) -> Result<(), String> {
        let values = [
            ("driver.torqueDemand", self.torque_demand),
            ("speed.engine", self.engine_speed),
            ("speed.wheels", self.wheel_speed),
        ];
        for (name, v) in values {
            if !v.is_finite() {
                return Err(format!("{name} = {v}: must be a finite number"));
            }
        }
        Ok(())
    }
}

/// What the engine and the ECU give back.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outputs {
    /// `engineTorque`: mean torque delivered to the flywheel [N·m].
    pub engine_torque: f64,
    /// `ecu.torqueRequest`: the request after the anti-jerk functions and the
    /// limits, before the combustion delay, held since the last task [N·m].
    pub torque_request: f64,
    /// `antiJerk.deltaTorque`: the damping loop's correction at the last task
    /// (zero when damping is off) [N·m].
    pub delta_torque: f64,
    /// `ecu.requestClamped`: at the last task, the demand or the request lay
    /// outside the engine's torque range and was limited.
    pub request_clamped: bool,
    /// `engine.combustionDelay`: the delay of the latest request, from its
    /// task instant to its release (including a hold-back behind an earlier
    /// request) [s].
    pub combustion_delay: f64,
}

/// The parameters in the form the elements use.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Settings {
    pub period: f64,
    pub delay: CombustionDelay,
    pub build_up_time_constant: f64,
    pub limits: TorqueLimits,
    pub mode: AntiJerkMode,
    pub shaping: ShapingSettings,
    pub damping: DampingSettings,
    pub high_pass_pole: Option<f64>,
    pub line_capacity: usize,
}

impl Settings {
    pub fn new(p: &Params) -> Result<Settings, String> {
        params::validate(p)?;
        let delay = CombustionDelay {
            mode: DelayMode::from_i32(p.delay_mode).ok_or("engine.delayMode: unknown")?,
            angle: p.delay_angle.to_radians(),
            fixed: p.delay_fixed,
            min_speed: p.delay_min_speed,
        };
        let damping = DampingSettings {
            gain: p.damping_gain,
            limit: p.damping_limit,
            gear_ratio: p.gear_ratio,
            high_pass_frequency: p.high_pass_frequency,
        };
        Ok(Settings {
            period: p.ecu_period,
            line_capacity: delay.line_capacity(p.ecu_period)?,
            delay,
            build_up_time_constant: p.build_up_time_constant,
            limits: TorqueLimits { min: p.torque_min, max: p.torque_max },
            mode: AntiJerkMode::from_i32(p.anti_jerk_mode).ok_or("antiJerk.mode: unknown")?,
            shaping: ShapingSettings {
                offset: p.band_offset,
                half_width: p.band_half_width,
                rate_fast: p.rate_fast,
                rate_band: p.rate_band,
                rate_post_band: p.rate_post_band,
                post_band_duration: p.post_band_duration,
            },
            high_pass_pole: damping.high_pass_pole(p.ecu_period),
            damping,
        })
    }
}

/// What the last task produced.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct TaskResult {
    pub correction: f64,
    pub request: f64,
    pub clamped: bool,
    pub delay: f64,
}

/// The engine with its control unit.
///
/// Time: the ECU task runs at `t0 + k ecu.period`; [`EngineEcu::advance_to`]
/// runs every task instant in `(t, t_end]` with the inputs held since `t`
/// (see [`crate::model::task`] for the convention at the step end). The
/// engine torque between task instants is exact (see
/// [`crate::model::build_up`]), so outputs at a given time do not depend on
/// the caller's steps.
#[derive(Clone, Debug, PartialEq)]
pub struct EngineEcu {
    pub(crate) params: Params,
    pub(crate) settings: Settings,
    pub(crate) time: f64,
    pub(crate) clock: TaskClock,
    pub(crate) inputs: Inputs,
    pub(crate) shaper: LashZoneShaper,
    pub(crate) filter: SpeedDifferenceFilter,
    pub(crate) last_task: TaskResult,
    pub(crate) delay_line: DelayLine,
    pub(crate) build_up: TorqueBuildUp,
}

impl EngineEcu {
    /// The model at `t0` in steady state for `inputs`: task 0 has run at `t0`,
    /// the engine has delivered its request for longer than the delay (the
    /// delay line is full of it) and the build-up has settled, so constant
    /// inputs give constant outputs.
    pub fn new(params: &Params, t0: f64, inputs: &Inputs) -> Result<EngineEcu, String> {
        let settings = Settings::new(params)?;
        if !t0.is_finite() {
            return Err(format!("start time {t0}: must be a finite number"));
        }
        inputs.validate()?;
        let s = &settings;
        let (demand, demand_clamped) = s.limits.clamp(inputs.torque_demand);
        let difference = s.damping.speed_difference(inputs.engine_speed, inputs.wheel_speed);
        let filter = SpeedDifferenceFilter::settled(difference, s.high_pass_pole);
        let correction = if s.mode.damping() { s.damping.correction(filter.output) } else { 0.0 };
        let (request, request_clamped) = s.limits.clamp(demand + correction);
        let delay = s.delay.delay(inputs.engine_speed);
        let mut delay_line = DelayLine::new(s.line_capacity, t0);
        delay_line.push(0, t0, delay, request)?;
        let mut ecu = EngineEcu {
            params: params.clone(),
            time: t0,
            clock: TaskClock::new(t0, s.period),
            inputs: *inputs,
            shaper: LashZoneShaper::settled(demand),
            filter,
            last_task: TaskResult { correction, request, clamped: demand_clamped || request_clamped, delay },
            delay_line,
            build_up: TorqueBuildUp::settled(t0, request),
            settings,
        };
        ecu.release_until(t0);
        Ok(ecu)
    }

    /// Inputs from now on; invalid ones are rejected and change nothing.
    pub fn set_inputs(&mut self, inputs: &Inputs) -> Result<(), String> {
        inputs.validate()?;
        self.inputs = *inputs;
        Ok(())
    }

    /// Advances to `t_end`, running the task instants on the way. An end
    /// before the model's time, or not finite, is rejected and changes nothing.
    /// The delay line cannot overflow for a model built by [`EngineEcu::new`]
    /// or restored from checked state values (its capacity covers the longest
    /// delay); should it, the error says so, and what came before the task
    /// that did not fit stays done.
    pub fn advance_to(&mut self, t_end: f64) -> Result<(), String> {
        self.advance(t_end, true)
    }

    /// Advances to `t_end` as [`EngineEcu::advance_to`] does, but leaves a
    /// task instant reached at `t_end` to [`EngineEcu::run_due_task`]: a
    /// caller sets the inputs of that instant first (an FMI 3.0 clock tick).
    /// Refuses an end past the next task instant, which would skip it.
    pub fn advance_to_task(&mut self, t_end: f64) -> Result<(), String> {
        if t_end.is_finite() && self.clock.is_due(t_end) && !self.clock.is_at(t_end) {
            return Err(format!(
                "advance to t = {t_end} s: passes the task instant {} s, which must be reached and run first",
                self.clock.next_instant()
            ));
        }
        self.advance(t_end, false)
    }

    /// Whether a task instant has been reached and not yet run (after
    /// [`EngineEcu::advance_to_task`] to it).
    pub fn task_due(&self) -> bool {
        self.clock.is_due(self.time)
    }

    /// Whether the next task instant is `t`, to the task's time tolerance.
    pub fn task_at(&self, t: f64) -> bool {
        self.clock.is_at(t)
    }

    /// Instant of the next task to run [s].
    pub fn next_task_instant(&self) -> f64 {
        self.clock.next_instant()
    }

    /// Runs the task reached at the model's time with the inputs as they are
    /// now; an error if none is due, and nothing changes.
    pub fn run_due_task(&mut self) -> Result<(), String> {
        if !self.task_due() {
            return Err(format!(
                "no task is due at t = {} s: the next runs at {} s",
                self.time,
                self.clock.next_instant()
            ));
        }
        self.run_task(self.clock.next_instant())?;
        self.release_until(self.time);
        Ok(())
    }

    /// Advances to `t_end`, running a task reached at `t_end` only if
    /// `run_last_task`.
    fn advance(&mut self, t_end: f64, run_last_task: bool) -> Result<(), String> {
        if !t_end.is_finite() {
            return Err(format!("advance to t = {t_end}: must be a finite time"));
        }
        if t_end < self.time {
            return Err(format!("advance to t = {t_end} s: before the model time {} s", self.time));
        }
        loop {
            let task_time = self.clock.next_instant();
            // Without `run_last_task` no task is due before `t_end` (checked by the caller).
            let task_due = run_last_task && self.clock.is_due(t_end);
            match self.delay_line.front() {
                Some(p) if p.release <= t_end && (!task_due || p.release <= task_time) => self.release_next(),
                _ if task_due => self.run_task(task_time)?,
                _ => break,
            }
        }
        self.time = t_end;
        Ok(())
    }

    pub fn outputs(&self) -> Outputs {
        let s = &self.settings;
        let torque = self.build_up.torque_at(self.time, s.build_up_time_constant);
        Outputs {
            // The lag keeps a request within the limits inside them; this
            // clamp only guards against rounding at a limit.
            engine_torque: s.limits.clamp(torque).0,
            torque_request: self.last_task.request,
            delta_torque: self.last_task.correction,
            request_clamped: self.last_task.clamped,
            combustion_delay: self.last_task.delay,
        }
    }

    /// New values of the tunable parameters, from the next task instant on.
    /// Invalid values or a changed fixed parameter are rejected and change
    /// nothing.
    pub fn retune(&mut self, params: &Params) -> Result<(), String> {
        if let Some(name) = params::changed_fixed_parameter(&self.params, params) {
            return Err(format!("{name} is fixed once the model has started; it cannot be retuned"));
        }
        self.settings = Settings::new(params)?;
        self.params = params.clone();
        Ok(())
    }

    pub fn time(&self) -> f64 {
        self.time
    }

    pub fn params(&self) -> &Params {
        &self.params
    }

    pub fn inputs(&self) -> &Inputs {
        &self.inputs
    }

    /// Task instants run so far, the one at the start time included.
    pub fn tasks_run(&self) -> u64 {
        self.clock.next
    }

    /// Instant of task `k` [s].
    pub fn task_instant(&self, k: u64) -> f64 {
        self.clock.instant(k)
    }

    /// One ECU task at its instant `t_k`: the torque path from the held
    /// inputs to a request on its way to the crankshaft.
    fn run_task(&mut self, t_k: f64) -> Result<(), String> {
        let s = &self.settings;
        let (demand, demand_clamped) = s.limits.clamp(self.inputs.torque_demand);
        let mut shaper = self.shaper;
        if s.mode.shaping() {
            shaper.advance(demand, s.period, &s.shaping);
        } else {
            shaper.bypass(demand);
        }
        let mut filter = self.filter;
        filter.update(s.damping.speed_difference(self.inputs.engine_speed, self.inputs.wheel_speed), s.high_pass_pole);
        let correction = if s.mode.damping() { s.damping.correction(filter.output) } else { 0.0 };
        let (request, request_clamped) = s.limits.clamp(shaper.value + correction);
        let delay = s.delay.delay(self.inputs.engine_speed);
        // The only fallible step goes first: on an error nothing has changed.
        let release = self.delay_line.push(self.clock.next, t_k, delay, request)?;
        self.shaper = shaper;
        self.filter = filter;
        self.last_task = TaskResult {
            correction,
            request,
            clamped: demand_clamped || request_clamped,
            delay: if release == t_k + delay { delay } else { release - t_k },
        };
        self.clock.tick();
        Ok(())
    }

    /// The next request reaches the crankshaft: the build-up starts towards it.
    fn release_next(&mut self) {
        if let Some(p) = self.delay_line.pop() {
            self.build_up.retarget(p.release, p.torque, self.settings.build_up_time_constant);
        }
    }

    fn release_until(&mut self, t: f64) {
        while self.delay_line.front().is_some_and(|p| p.release <= t) {
            self.release_next();
        }
    }
}
