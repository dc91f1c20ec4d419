//! Runs a paper scenario (docs/model.md §10) through the FMI ABI of a packaged FMU.

use std::fmt::Write as _;
use std::time::{Duration, Instant};

use driveline_clunk::scenarios::{COAST_TORQUE, DRIVE_TORQUE, Event, SHAPE_TIME, Shape, TorqueEvent};

use crate::importer::{Fmu, Instance};

/// Time before the torque event, so the quasi-static start is visible [s].
pub const LEAD_TIME: f64 = 0.1;
/// Simulated time after the event start [s].
pub const AFTER_EVENT: f64 = 0.5;

pub const RECORDED: &[&str] = &[
    "torque.engine",
    "speed.engine",
    "speed.inputShaft",
    "speed.outputShaftA",
    "speed.differential",
    "speed.wheels",
    "speedReferred.differential",
    "torque.clutch",
    "torque.finalDrive",
    "torque.driveShaft",
    "accel.differential",
    "drag.engineReferred",
    "torque.roadLoad",
    "clutch.deflection",
    "lash.inputSpline.displacement",
    "lash.gear3.displacement",
    "lash.finalDrive.displacement",
    "lash.driveShaft.displacement",
    "displacement.inputShaftToDifferential",
    "clunk.Q1",
    "clunk.Q2",
    "clunk.Q3",
];
pub const RECORDED_INT: &[&str] = &[
    "lash.inputSpline.contact",
    "lash.gear3.contact",
    "lash.finalDrive.contact",
    "lash.driveShaft.contact",
    "lash.inputSpline.impacts",
    "lash.gear3.impacts",
    "lash.finalDrive.impacts",
    "lash.driveShaft.impacts",
    "solver.steps",
    "solver.rhsEvaluations",
    "solver.events",
    "clunk.Q4",
    "clunk.impacts",
];

pub struct Trace {
    pub time: Vec<f64>,
    pub real: Vec<Vec<f64>>,
    pub int: Vec<Vec<i32>>,
    /// Wall time spent inside fmi2DoStep and the input setters.
    pub stepping: Duration,
}

impl Trace {
    pub fn real(&self, name: &str) -> &[f64] {
        let i = RECORDED.iter().position(|n| *n == name).expect("recorded variable");
        &self.real[i]
    }
    pub fn int(&self, name: &str) -> &[i32] {
        let i = RECORDED_INT.iter().position(|n| *n == name).expect("recorded variable");
        &self.int[i]
    }
    pub fn last_int(&self, name: &str) -> i32 {
        *self.int(name).last().unwrap_or(&0)
    }
    pub fn last_real(&self, name: &str) -> f64 {
        *self.real(name).last().unwrap_or(&f64::NAN)
    }

    pub fn csv(&self) -> String {
        let mut s = String::from("time");
        for n in RECORDED.iter().chain(RECORDED_INT) {
            s.push(',');
            s.push_str(n);
        }
        s.push('\n');
        for k in 0..self.time.len() {
            let _ = write!(s, "{:?}", self.time[k]);
            for col in &self.real {
                let _ = write!(s, ",{:?}", col[k]);
            }
            for col in &self.int {
                let _ = write!(s, ",{}", col[k]);
            }
            s.push('\n');
        }
        s
    }
}

/// A parameter set by name before initialisation.
#[derive(Clone, Copy, Debug)]
pub enum Setting<'a> {
    Real(&'a str, f64),
    Integer(&'a str, i32),
}

/// An instance of `fmu` set up as a master sets one up for `event`: the
/// experiment from 0 to `stop`, the `settings`, and the event's initial
/// engine torque during initialisation.
pub fn initialised<'f>(
    fmu: &'f Fmu,
    event: &TorqueEvent,
    stop: f64,
    settings: &[Setting],
) -> Result<Instance<'f>, String> {
    let mut inst = fmu.instantiate(&event.name(), false)?;
    inst.setup(0.0, Some(stop))?;
    for setting in settings {
        match *setting {
            Setting::Real(name, v) => inst.set_reals(&[fmu.vr(name)?], &[v])?,
            Setting::Integer(name, v) => inst.set_integers(&[fmu.vr(name)?], &[v])?,
        }
    }
    inst.enter_initialization()?;
    inst.set_reals(&[fmu.vr("engineTorque")?], &[event.torque(0.0).0])?;
    inst.exit_initialization()?;
    Ok(inst)
}

/// Sets `engineTorque` (value reference `torque_vr`) and its rate for the next
/// communication step, `(torque, rate)` as `TorqueEvent::torque` gives them at
/// the step's start: the FMU ramps the torque inside the step.
pub fn set_engine_torque(inst: &mut Instance, torque_vr: u32, (torque, rate): (f64, f64)) -> Result<(), String> {
    inst.set_reals(&[torque_vr], &[torque])?;
    inst.set_input_rates(&[torque_vr], &[rate])
}

/// Simulates `event` (starting at `LEAD_TIME`) with communication step `dt`;
/// parameters are set by name before initialisation, the Integers first (the
/// `parameterSet` selector writes Real parameters, which `reals` then override).
pub fn run(
    fmu: &Fmu,
    event: &TorqueEvent,
    dt: f64,
    reals: &[(&str, f64)],
    ints: &[(&str, i32)],
) -> Result<Trace, String> {
    let stop = LEAD_TIME + AFTER_EVENT;
    // Integers first: the `parameterSet` selector writes Real parameters, which `reals` then override.
    let mut settings: Vec<Setting> = ints.iter().map(|&(name, v)| Setting::Integer(name, v)).collect();
    settings.push(Setting::Real("clunk.windowStart", event.start));
    settings.extend(reals.iter().map(|&(name, v)| Setting::Real(name, v)));
    let mut inst = initialised(fmu, event, stop, &settings)?;
    let torque_vr = fmu.vr("engineTorque")?;

    let real_vrs: Vec<u32> = RECORDED.iter().map(|n| fmu.vr(n)).collect::<Result<_, _>>()?;
    let int_vrs: Vec<u32> = RECORDED_INT.iter().map(|n| fmu.vr(n)).collect::<Result<_, _>>()?;
    let steps = (stop / dt).round() as usize;
    let mut trace = Trace {
        time: Vec::with_capacity(steps + 1),
        real: vec![Vec::with_capacity(steps + 1); RECORDED.len()],
        int: vec![Vec::with_capacity(steps + 1); RECORDED_INT.len()],
        stepping: Duration::ZERO,
    };
    let mut reals_now = vec![0.0; real_vrs.len()];
    let mut ints_now = vec![0; int_vrs.len()];
    let mut record = |inst: &mut Instance, t: f64, trace: &mut Trace| -> Result<(), String> {
        inst.get_reals(&real_vrs, &mut reals_now)?;
        inst.get_integers(&int_vrs, &mut ints_now)?;
        trace.time.push(t);
        for (col, v) in trace.real.iter_mut().zip(&reals_now) {
            col.push(*v);
        }
        for (col, v) in trace.int.iter_mut().zip(&ints_now) {
            col.push(*v);
        }
        Ok(())
    };
    record(&mut inst, 0.0, &mut trace)?;
    for k in 0..steps {
        let t = k as f64 * dt;
        let torque = event.torque(t);
        let start = Instant::now();
        set_engine_torque(&mut inst, torque_vr, torque)?;
        inst.do_step(t, dt)?;
        trace.stepping += start.elapsed();
        record(&mut inst, t + dt, &mut trace)?;
    }
    inst.terminate()?;
    Ok(trace)
}

/// Where the paper's torque events live as FMI cross-check input files.
pub const INPUT_FILES_DIR: &str = "docs/paper/scenarios";
/// Sampling of the exponential shape in the input files [s]: interpolated
/// linearly, it is within 5e-3 N·m of the exponential.
pub const INPUT_FILE_SAMPLE: f64 = 1e-3;

/// The table of the paper's events the Python tests and studies read (they run
/// in their own processes, without the library): the torques and the shapes'
/// time of `driveline_clunk::scenarios`, when the events start and end, their names.
fn events_json() -> String {
    let names: Vec<String> = [Event::TipIn, Event::TipOut]
        .into_iter()
        .flat_map(|e| [Shape::Step, Shape::Ramp, Shape::Exponential].map(|s| TorqueEvent::new(e, s, LEAD_TIME).name()))
        .collect();
    let table = serde_json::json!({
        "coast_torque": COAST_TORQUE,
        "drive_torque": DRIVE_TORQUE,
        "shape_time": SHAPE_TIME,
        "start": LEAD_TIME,
        "stop": LEAD_TIME + AFTER_EVENT,
        "events": names,
    });
    serde_json::to_string_pretty(&table).expect("a JSON value always serialises") + "\n"
}

/// The six events of the paper (tip-in, tip-out; shapes A, B, C) as
/// `<name>_in.csv`, covering `LEAD_TIME + AFTER_EVENT`, and their table
/// `events.json`.
pub fn input_files() -> Vec<(String, String)> {
    let mut files = vec![("events.json".to_string(), events_json())];
    for event in [Event::TipIn, Event::TipOut] {
        for shape in [Shape::Step, Shape::Ramp, Shape::Exponential] {
            let ev = TorqueEvent::new(event, shape, LEAD_TIME);
            files.push((format!("{}_in.csv", ev.name()), ev.input_csv(LEAD_TIME + AFTER_EVENT, INPUT_FILE_SAMPLE)));
        }
    }
    files
}

/// `cargo xtask scenarios`: writes the input files into `docs/paper/scenarios/`.
pub fn write_input_files(args: &[String]) -> Result<(), String> {
    if let Some(a) = args.first() {
        return Err(format!("`scenarios` takes no arguments, got `{a}`"));
    }
    let dir = crate::fmu::project_root().join(INPUT_FILES_DIR);
    std::fs::create_dir_all(&dir).map_err(|e| format!("creating {}: {e}", dir.display()))?;
    for (name, csv) in input_files() {
        let path = dir.join(name);
        std::fs::write(&path, csv).map_err(|e| format!("writing {}: {e}", path.display()))?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn committed_input_files_are_the_generated_ones() {
        let dir = crate::fmu::project_root().join(INPUT_FILES_DIR);
        for (name, csv) in input_files() {
            let on_disk = std::fs::read_to_string(dir.join(&name)).unwrap_or_default();
            assert!(on_disk == csv, "{INPUT_FILES_DIR}/{name} is stale or missing: run `cargo xtask scenarios`");
        }
    }
}
