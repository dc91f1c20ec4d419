//! The model's whole state as plain numbers, for FMU-state serialisation.
//!
//! Layout ([`STATE_LAYOUT_VERSION`] 1), every value an `f64` (integers and
//! flags exactly):
//!
//! | index | value |
//! |---|---|
//! | 0 | layout version |
//! | 1 | model time [s] |
//! | 2 | start time (instant of task 0) [s] |
//! | 3 | index of the next task |
//! | 4, 5, 6 | held inputs: demand [N·m], engine speed, wheel speed [rad/s] |
//! | 7, 8 | shaper: shaped torque [N·m], post-band time left [s] |
//! | 9, 10 | high-pass: last speed difference, its filtered value [rad/s] |
//! | 11, 12, 13, 14 | last task: correction, request [N·m], clamped (0/1), delay [s] |
//! | 15, 16, 17 | build-up segment: start [s], torque at start, target [N·m] |
//! | 18 | release time of the latest request put in the delay line [s] |
//! | 19 | number `n` of requests on their way |
//! | 20 + 3i, +1, +2 | request `i`: task index, release time [s], torque [N·m] |
//!
//! Parameters are not part of it: a state is restored under the parameters
//! given, whose fixed ones must be those it was taken with (the caller keeps
//! them with the state). The checks reject what these parameters make
//! impossible: a time off the task schedule, requests that no task of it can
//! have made or that could overflow the delay line. Values are copied bit for
//! bit, so a restored model continues exactly as the original would.

use crate::ecu::{EngineEcu, Inputs, Settings, TaskResult};
use crate::model::build_up::TorqueBuildUp;
use crate::model::damping::SpeedDifferenceFilter;
use crate::model::delay::{DelayLine, Pending};
use crate::model::shaping::LashZoneShaper;
use crate::model::task::TaskClock;
use crate::params::Params;

pub const STATE_LAYOUT_VERSION: f64 = 1.0;
const HEADER: usize = 20;
const PER_REQUEST: usize = 3;
/// Integers above this are not exact in an `f64`.
const MAX_EXACT_INTEGER: f64 = 9_007_199_254_740_992.0;

impl EngineEcu {
    /// The whole state (see the layout above); its length is
    /// `20 + 3 × requests on their way`.
    pub fn state_values(&self) -> Vec<f64> {
        let t = &self.last_task;
        let mut v = vec![
            STATE_LAYOUT_VERSION,
            self.time,
            self.clock.start,
            self.clock.next as f64,
            self.inputs.torque_demand,
            self.inputs.engine_speed,
            self.inputs.wheel_speed,
            self.shaper.value,
            self.shaper.post_band_left,
            self.filter.last_input,
            self.filter.output,
            t.correction,
            t.request,
            f64::from(u8::from(t.clamped)),
            t.delay,
            self.build_up.segment_start,
            self.build_up.start_torque,
            self.build_up.target,
            self.delay_line.last_release(),
            self.delay_line.len() as f64,
        ];
        debug_assert_eq!(v.len(), HEADER);
        for p in self.delay_line.iter() {
            v.extend([p.task as f64, p.release, p.torque]);
        }
        v
    }

    /// A model from parameters and a state written by [`EngineEcu::state_values`],
    /// checked for consistency with the parameters and with itself.
    pub fn from_state_values(params: &Params, values: &[f64]) -> Result<EngineEcu, String> {
        let settings = Settings::new(params)?;
        if values.len() < HEADER {
            return Err(format!("state of {} values: at least {HEADER} expected", values.len()));
        }
        if values[0] != STATE_LAYOUT_VERSION {
            return Err(format!("state layout version {}: {STATE_LAYOUT_VERSION} expected", values[0]));
        }
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(format!("state value {i} is {}: must be finite", values[i]));
        }
        let n = count(values[19], "number of requests")?;
        if values.len() != HEADER + PER_REQUEST * n {
            return Err(format!(
                "state of {} values: {} expected for {n} requests on their way",
                values.len(),
                HEADER + PER_REQUEST * n
            ));
        }
        let time = values[1];
        let clock =
            TaskClock { start: values[2], period: settings.period, next: count(values[3], "next task")? as u64 };
        if time < clock.start || !clock.is_consistent_with(time) {
            return Err(format!(
                "state at t = {time} s does not fit its task schedule (start {} s, next task {}, period {} s)",
                clock.start, clock.next, clock.period
            ));
        }
        let inputs = Inputs { torque_demand: values[4], engine_speed: values[5], wheel_speed: values[6] };
        let shaper = LashZoneShaper { value: values[7], post_band_left: values[8] };
        if shaper.post_band_left < 0.0 {
            return Err(format!("post-band time left {} s: must not be negative", shaper.post_band_left));
        }
        let filter = SpeedDifferenceFilter { last_input: values[9], output: values[10] };
        let clamped = match values[13] {
            0.0 => false,
            1.0 => true,
            v => return Err(format!("clamped flag {v}: 0 or 1 expected")),
        };
        let last_task = TaskResult { correction: values[11], request: values[12], clamped, delay: values[14] };
        let build_up = TorqueBuildUp { segment_start: values[15], start_torque: values[16], target: values[17] };
        if build_up.segment_start > time {
            return Err(format!(
                "build-up segment starting at {} s, after the model time {time} s",
                build_up.segment_start
            ));
        }
        let last_release = values[18];
        let pending = requests(&values[HEADER..], &clock, time, settings.delay.max_delay())?;
        if pending.last().is_some_and(|p| p.release != last_release) {
            return Err(format!("latest release {last_release} s differs from the last request's"));
        }
        if pending.first().is_some_and(|p| p.release < build_up.segment_start) {
            return Err("a request on its way is released before the current build-up segment".into());
        }
        let delay_line = DelayLine::from_parts(settings.line_capacity, &pending, last_release)?;
        Ok(EngineEcu {
            params: params.clone(),
            settings,
            time,
            clock,
            inputs,
            shaper,
            filter,
            last_task,
            delay_line,
            build_up,
        })
    }
}

/// A non-negative integer stored as an `f64`.
fn count(v: f64, what: &str) -> Result<usize, String> {
    if v < 0.0 || v.fract() != 0.0 || v > MAX_EXACT_INTEGER {
        return Err(format!("{what} {v}: a non-negative integer expected"));
    }
    Ok(v as usize)
}

/// The requests on their way, checked to be what tasks of this schedule can
/// have made: one per task, in task order, released in order after `time`,
/// each within the longest delay after its task instant. Then no later task
/// can overflow the delay line.
fn requests(values: &[f64], clock: &TaskClock, time: f64, max_delay: f64) -> Result<Vec<Pending>, String> {
    let mut pending: Vec<Pending> = Vec::with_capacity(values.len() / PER_REQUEST);
    for (i, v) in values.chunks_exact(PER_REQUEST).enumerate() {
        let task = count(v[0], "task index")? as u64;
        let p = Pending { task, release: v[1], torque: v[2] };
        let instant = clock.instant(task);
        let in_order = pending.last().is_none_or(|q| q.task < p.task && q.release <= p.release);
        if task >= clock.next
            || !in_order
            || p.release <= time
            || p.release < instant
            || p.release > instant + max_delay
        {
            return Err(format!(
                "request {i} (task {task}, released at {} s) cannot be on its way at t = {time} s",
                p.release
            ));
        }
        pending.push(p);
    }
    Ok(pending)
}
