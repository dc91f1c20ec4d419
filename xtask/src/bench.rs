//! `cargo xtask bench [--reps N]`: speed and accuracy of the packaged FMU run
//! through its C ABI on the paper's tip-in and tip-out (torque shape B), with
//! the costs that explain it (right-hand side, DoStep overhead) and three
//! baselines: fixed-step RK4 at equal accuracy, the smoothed contact model, and
//! the Dormand–Prince 5(4) method at the same tolerance. The reference
//! solution is DOPRI5 at a tolerance of 1e-10.
//! Prints a table and writes `target/bench/bench.json`.
//!
//! Timed runs read no outputs; accuracy comes from separate, identical runs
//! that read `torque.finalDrive` and `speed.differential` after every step
//! (the FMU is deterministic, so the trajectories are the same). Times are wall
//! clock with the thread's CPU time beside them, since the machine may be
//! shared; measurements that are compared are taken next to each other.

use std::fmt::Write as _;
use std::hint::black_box;
use std::time::Instant;

use driveline_clunk::model::driveline::{N_STATES, SPEED};
use driveline_clunk::model::params::Method;
use driveline_clunk::model::{ContactModel, Driveline, Inputs, Modes, Params};
use driveline_clunk::scenarios::{Event, Shape, TorqueEvent};
use driveline_clunk::simulation::{Plant, Simulation};
use driveline_clunk::solver::rk4::Rk4;
use driveline_clunk::solver::{HybridSystem, Integrator, MAX_EVENTS, SolverError, Stats};

use crate::fmu::{build, project_root};
use crate::importer::{Fmu, Instance};
use driveline_clunk::fmu::types::fmi2FMUstate;
use crate::scenario::{AFTER_EVENT, LEAD_TIME};

const DT: f64 = 1e-3;
const SIM_TIME: f64 = LEAD_TIME + AFTER_EVENT;
/// Window after the event start over which speed differences are compared [s].
const SPEED_WINDOW: f64 = 0.050;
const REFERENCE_TOLERANCE: f64 = 1e-10;
/// RK4 steps per communication step tried when matching the adaptive accuracy.
const RK4_SUBSTEPS: [u32; 10] = [10, 20, 50, 100, 200, 500, 1000, 2000, 5000, 10000];
/// Time allowed for the repetitions of the chosen RK4 run [s] (at least 3 are made).
const RK4_BUDGET: f64 = 4.0;
/// Calls per timed tight loop (a few ms, like one run).
const LOOP_CALLS: usize = 100_000;

fn steps() -> usize {
    (SIM_TIME / DT).round() as usize
}

// --- clocks and statistics --------------------------------------------------------

#[repr(C)]
struct Timespec {
    tv_sec: i64,
    tv_nsec: i64,
}

unsafe extern "C" {
    fn clock_gettime(clock: i32, tp: *mut Timespec) -> i32;
}

/// CPU time of the calling thread [s]: unlike wall time, it excludes the time
/// the thread waits for a CPU on a busy machine.
fn thread_cpu() -> f64 {
    const CLOCK_THREAD_CPUTIME_ID: i32 = 3;
    let mut ts = Timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: libc's clock_gettime with a valid out pointer (64-bit Linux layout).
    let rc = unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    if rc == 0 { ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9 } else { f64::NAN }
}

/// Wall and thread CPU time from its start [s].
struct Clock {
    wall: Instant,
    cpu: f64,
}

impl Clock {
    fn start() -> Clock {
        Clock { wall: Instant::now(), cpu: thread_cpu() }
    }
    fn read(&self) -> Times {
        Times { wall: self.wall.elapsed().as_secs_f64(), cpu: thread_cpu() - self.cpu }
    }
}

#[derive(Clone, Copy, Debug, Default)]
struct Times {
    wall: f64,
    cpu: f64,
}

/// Aggregate (steal, total) jiffies of all CPUs: steal is time the hypervisor
/// gave this VM's CPUs to others, which even thread CPU time includes.
fn cpu_jiffies() -> Option<(u64, u64)> {
    let stat = std::fs::read_to_string("/proc/stat").ok()?;
    let v: Vec<u64> = stat.lines().next()?.split_whitespace().skip(1).filter_map(|x| x.parse().ok()).collect();
    Some((*v.get(7)?, v.iter().take(8).sum()))
}

fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg").map_or_else(|_| "unknown".into(), |s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
}

#[derive(Clone, Copy, Debug)]
struct Summary {
    median: f64,
    min: f64,
    max: f64,
}

fn summary(mut xs: Vec<f64>) -> Summary {
    xs.sort_by(f64::total_cmp);
    let n = xs.len();
    let median = if n % 2 == 1 { xs[n / 2] } else { 0.5 * (xs[n / 2 - 1] + xs[n / 2]) };
    Summary { median, min: xs[0], max: xs[n - 1] }
}

// --- machine ----------------------------------------------------------------------

struct Machine {
    cpu: String,
    logical_cpus: usize,
    cores_per_package: Option<usize>,
    available_parallelism: usize,
}

fn machine() -> Machine {
    let info = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let field = |key: &str| {
        info.lines().find_map(|l| {
            let (k, v) = l.split_once(':')?;
            (k.trim() == key).then(|| v.trim().to_string())
        })
    };
    Machine {
        cpu: field("model name").unwrap_or_else(|| "unknown".into()),
        logical_cpus: info.lines().filter(|l| l.split(':').next().is_some_and(|k| k.trim() == "processor")).count(),
        cores_per_package: field("cpu cores").and_then(|v| v.parse().ok()),
        available_parallelism: std::thread::available_parallelism().map_or(0, |n| n.get()),
    }
}

// --- outputs compared for accuracy ------------------------------------------------

/// `torque.finalDrive` and `speed.differential` at every communication point.
#[derive(Clone, Default)]
struct Trace {
    t: Vec<f64>,
    torque: Vec<f64>,
    speed: Vec<f64>,
}

impl Trace {
    fn push(&mut self, t: f64, torque: f64, speed: f64) {
        self.t.push(t);
        self.torque.push(torque);
        self.speed.push(speed);
    }

    /// Extreme final-drive torque after the event start, in the direction of
    /// the torque change (maximum on tip-in, minimum on tip-out).
    fn peak(&self, ev: &TorqueEvent) -> f64 {
        let after = self.t.iter().zip(&self.torque).filter(|(t, _)| **t >= LEAD_TIME - 1e-12).map(|(_, v)| *v);
        match ev.event {
            Event::TipIn => after.fold(f64::MIN, f64::max),
            Event::TipOut => after.fold(f64::MAX, f64::min),
        }
    }

    fn accuracy(&self, reference: &Trace, ev: &TorqueEvent) -> Accuracy {
        let (peak, peak_ref) = (self.peak(ev), reference.peak(ev));
        let mut speed_diff = 0.0f64;
        for k in 0..self.t.len().min(reference.t.len()) {
            let t = self.t[k];
            if (LEAD_TIME - 1e-12..=LEAD_TIME + SPEED_WINDOW + 1e-12).contains(&t) {
                speed_diff = speed_diff.max((self.speed[k] - reference.speed[k]).abs());
            }
        }
        Accuracy { peak, peak_rel_error: (peak - peak_ref).abs() / peak_ref.abs(), speed_max_diff: speed_diff }
    }
}

#[derive(Clone, Copy, Debug)]
struct Accuracy {
    peak: f64,
    peak_rel_error: f64,
    speed_max_diff: f64,
}

// --- through the C ABI -----------------------------------------------------------

#[derive(Clone, Copy, Debug)]
struct AbiConfig {
    contact: ContactModel,
    tolerance: Option<f64>,
    /// `solver.method`, when not the default.
    method: Option<Method>,
}

const EXACT: AbiConfig = AbiConfig { contact: ContactModel::Exact, tolerance: None, method: None };
const SMOOTHED: AbiConfig = AbiConfig { contact: ContactModel::Smoothed, tolerance: None, method: None };
const DOPRI5: AbiConfig = AbiConfig { method: Some(Method::Dopri5), ..EXACT };

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct Counts {
    steps: i64,
    rhs: i64,
    events: i64,
}

impl From<Stats> for Counts {
    fn from(s: Stats) -> Self {
        Counts { steps: s.accepted_steps as i64, rhs: s.rhs_evaluations as i64, events: s.events as i64 }
    }
}

struct AbiRun {
    times: Times,
    counts: Counts,
    trace: Trace,
}

fn initialised<'a>(fmu: &'a Fmu, ev: &TorqueEvent, cfg: AbiConfig) -> Result<Instance<'a>, String> {
    let mut inst = fmu.instantiate("bench", false)?;
    inst.setup(0.0, Some(SIM_TIME))?;
    inst.set_integers(&[fmu.vr("contact.model")?], &[cfg.contact as i32])?;
    if let Some(tol) = cfg.tolerance {
        inst.set_reals(&[fmu.vr("solver.tolerance")?], &[tol])?;
    }
    if let Some(method) = cfg.method {
        inst.set_integers(&[fmu.vr("solver.method")?], &[method as i32])?;
    }
    inst.enter_initialization()?;
    inst.set_reals(&[fmu.vr("engineTorque")?], &[ev.torque(0.0).0])?;
    inst.exit_initialization()?;
    Ok(inst)
}

fn counts_of(fmu: &Fmu, inst: &mut Instance) -> Result<Counts, String> {
    let vrs = [fmu.vr("solver.steps")?, fmu.vr("solver.rhsEvaluations")?, fmu.vr("solver.events")?];
    let mut c = [0; 3];
    inst.get_integers(&vrs, &mut c)?;
    Ok(Counts { steps: c[0].into(), rhs: c[1].into(), events: c[2].into() })
}

/// Drives `engineTorque` (value and rate) step by step as a master does. With
/// `record` it also reads the compared outputs after each step: those runs are
/// for accuracy only.
fn abi_run(fmu: &Fmu, ev: &TorqueEvent, cfg: AbiConfig, record: bool) -> Result<AbiRun, String> {
    let mut inst = initialised(fmu, ev, cfg)?;
    let torque_vr = [fmu.vr("engineTorque")?];
    let out_vrs = [fmu.vr("torque.finalDrive")?, fmu.vr("speed.differential")?];
    let mut trace = Trace::default();
    let mut out = [0.0; 2];
    let clock = Clock::start();
    for k in 0..steps() {
        let t = k as f64 * DT;
        let (torque, rate) = ev.torque(t);
        inst.set_reals(&torque_vr, &[torque])?;
        inst.set_input_rates(&torque_vr, &[rate])?;
        inst.do_step(t, DT)?;
        if record {
            inst.get_reals(&out_vrs, &mut out)?;
            trace.push(t + DT, out[0], out[1]);
        }
    }
    let times = clock.read();
    let counts = counts_of(fmu, &mut inst)?;
    inst.terminate()?;
    Ok(AbiRun { times, counts, trace })
}

/// Wall time [s] of every communication step: the FMU's input setters, its
/// fmi2DoStep, and the library doing the same step in the same loop.
#[derive(Clone, Default)]
struct Paired {
    setters: Vec<f64>,
    do_step: Vec<f64>,
    library: Vec<f64>,
    same_work: bool,
}

/// The FMU and `Simulation::advance_to` stepped alternately on one grid, so both
/// see the same machine conditions; which goes first alternates too.
fn paired_run(fmu: &Fmu, ev: &TorqueEvent) -> Result<Paired, String> {
    let mut inst = initialised(fmu, ev, EXACT)?;
    let torque_vr = [fmu.vr("engineTorque")?];
    let mut sim = Simulation::new(&params(ContactModel::Exact), 0.0, initial_inputs(ev));
    let mut p = Paired::default();
    for k in 0..steps() {
        let t = k as f64 * DT;
        let (torque, rate) = ev.torque(t);
        let mut fmu_step = || -> Result<(f64, f64), String> {
            let a = Instant::now();
            inst.set_reals(&torque_vr, &[torque])?;
            inst.set_input_rates(&torque_vr, &[rate])?;
            let b = Instant::now();
            inst.do_step(t, DT)?;
            Ok(((b - a).as_secs_f64(), b.elapsed().as_secs_f64()))
        };
        let mut library_step = || -> Result<f64, String> {
            let a = Instant::now();
            let now = sim.time();
            sim.set_inputs(step_inputs(ev, t, now));
            sim.advance_to(t + DT).map_err(|e| format!("library: {e}"))?;
            Ok(a.elapsed().as_secs_f64())
        };
        let ((setters, do_step), lib) = if k % 2 == 0 {
            let f = fmu_step()?;
            (f, library_step()?)
        } else {
            let l = library_step()?;
            (fmu_step()?, l)
        };
        p.setters.push(setters);
        p.do_step.push(do_step);
        p.library.push(lib);
    }
    p.same_work = counts_of(fmu, &mut inst)? == Counts::from(sim.stats());
    inst.terminate()?;
    Ok(p)
}

/// Six undamped oscillators up to the driveline's stiffest frequency and a drift:
/// the integrator's own cost on 13 states with a right-hand side of a few
/// nanoseconds, and 13 switching functions that are evaluated but never fire.
struct TrivialPlant;

const TRIVIAL_OMEGA: f64 = 30_000.0;

impl HybridSystem<N_STATES> for TrivialPlant {
    #[inline(never)]
    fn rhs(&self, _t: f64, y: &[f64; N_STATES], dy: &mut [f64; N_STATES]) {
        for i in 0..6 {
            let w = TRIVIAL_OMEGA * (0.5 + 0.1 * i as f64);
            dy[i] = y[6 + i];
            dy[6 + i] = -w * w * y[i];
        }
        dy[12] = 1.0;
    }
    fn event_count(&self) -> usize {
        Driveline::EVENT_COUNT
    }
    fn events(&self, _t: f64, y: &[f64; N_STATES], g: &mut [f64; MAX_EVENTS]) {
        for (j, v) in g.iter_mut().take(Driveline::EVENT_COUNT).enumerate() {
            *v = 10.0 + y[j % 12];
        }
    }
    #[inline(never)]
    fn rhs_and_events(&self, t: f64, y: &[f64; N_STATES], dy: &mut [f64; N_STATES], g: &mut [f64; MAX_EVENTS]) {
        self.rhs(t, y, dy);
        self.events(t, y, g);
    }
    fn expected_signs(&self, _t: f64, _y: &[f64; N_STATES], s: &mut [f64; MAX_EVENTS]) {
        s.fill(1.0);
    }
    fn error_scale(&self, _i: usize) -> f64 {
        1e-3
    }
    fn relative_weight(&self, i: usize) -> f64 {
        if i < SPEED { 1.0 } else { 0.0 }
    }
}

/// The integrator alone: time per step of `TrivialPlant` over the benchmark's
/// grid at its stability limit, and its right-hand side as a dependent chain
/// [s]; medians of `reps`.
struct IntegratorAlone {
    per_step: f64,
    rhs: f64,
    rhs_per_step: f64,
}

fn integrator_alone(reps: usize) -> Result<IntegratorAlone, String> {
    let Params { solver_method: method, tolerance, .. } = Params::default();
    let mut y0 = [0.0; N_STATES];
    y0[..6].fill(1e-4);
    let (mut per_step, mut rhs) = (vec![], vec![]);
    let mut rhs_per_step = 0.0;
    for _ in 0..reps {
        let mut solver = Integrator::new(method, 0.0, y0, tolerance);
        // As the model's step limit: 97 % of the stability limit of the fastest oscillator.
        solver.h_max = 0.97 * method.stability_radius(0.0) / TRIVIAL_OMEGA;
        let mut plant = TrivialPlant;
        let clock = Clock::start();
        for k in 1..=steps() {
            solver.advance(&mut plant, k as f64 * DT).map_err(|e| format!("integrator alone: {e}"))?;
        }
        let wall = clock.read().wall;
        let s = solver.stats;
        let trials = (s.accepted_steps + s.rejected_steps) as f64;
        per_step.push(wall / trials);
        rhs_per_step = s.rhs_evaluations as f64 / trials;

        let (mut y, mut dy) = (y0, [0.0; N_STATES]);
        let zero = black_box(0.0);
        let n = 200_000;
        let clock = Clock::start();
        for _ in 0..n {
            TrivialPlant.rhs(0.0, &y, &mut dy);
            for i in 0..N_STATES {
                y[i] += zero * dy[i];
            }
        }
        rhs.push(clock.read().wall / n as f64);
    }
    Ok(IntegratorAlone { per_step: summary(per_step).median, rhs: summary(rhs).median, rhs_per_step })
}

/// A master that retries every communication step: saves the FMU state,
/// steps, restores the state and steps again. The times of the state calls
/// [s], of the whole run, and whether it ended with the plain run's counts.
struct Rollback {
    get_state: Vec<f64>,
    set_state: Vec<f64>,
    wall: f64,
    counts: Counts,
}

fn rollback_run(fmu: &Fmu, ev: &TorqueEvent) -> Result<Rollback, String> {
    let mut inst = initialised(fmu, ev, EXACT)?;
    let torque_vr = [fmu.vr("engineTorque")?];
    let mut state: fmi2FMUstate = std::ptr::null_mut();
    let (mut get_state, mut set_state) = (vec![], vec![]);
    let clock = Clock::start();
    let mut retried_steps = || -> Result<(), String> {
        for k in 0..steps() {
            let t = k as f64 * DT;
            let (torque, rate) = ev.torque(t);
            let set_inputs = |inst: &mut Instance| -> Result<(), String> {
                inst.set_reals(&torque_vr, &[torque])?;
                inst.set_input_rates(&torque_vr, &[rate])
            };
            set_inputs(&mut inst)?;
            let a = Instant::now();
            inst.get_state(&mut state)?;
            get_state.push(a.elapsed().as_secs_f64());
            inst.do_step(t, DT)?;
            let a = Instant::now();
            inst.set_state(state)?;
            set_state.push(a.elapsed().as_secs_f64());
            set_inputs(&mut inst)?;
            inst.do_step(t, DT)?;
        }
        Ok(())
    };
    let result = retried_steps();
    let wall = clock.read().wall;
    // Freed on failure too: the state outlives nothing but this run.
    if !state.is_null() {
        inst.free_state(&mut state)?;
    }
    result?;
    let counts = counts_of(fmu, &mut inst)?;
    inst.terminate()?;
    Ok(Rollback { get_state, set_state, wall, counts })
}

/// Sum over the communication steps of each step's median over the runs [s]:
/// a step that lost the CPU in one run does not count.
fn step_median_sum(runs: &[Paired], f: impl Fn(&Paired, usize) -> f64) -> f64 {
    (0..steps()).map(|k| summary(runs.iter().map(|r| f(r, k)).collect()).median).sum()
}

// --- the library in process --------------------------------------------------------

fn params(contact: ContactModel) -> Params {
    Params { contact_model: contact, ..Params::default() }
}

fn initial_inputs(ev: &TorqueEvent) -> Inputs {
    Inputs::constant(ev.torque(0.0).0, 0.0)
}

/// Inputs as the FMU forms them for a step from its current time `now`.
fn step_inputs(ev: &TorqueEvent, t: f64, now: f64) -> Inputs {
    let (torque, rate) = ev.torque(t);
    Inputs { engine_torque: torque, engine_torque_rate: rate, road_drag: 0.0, road_drag_rate: 0.0, reference_time: now }
}

/// `Simulation::advance_to` over the same communication grid and inputs as the
/// ABI runs: the integration a DoStep wraps, without the FMI layer.
fn library_run(p: &Params, ev: &TorqueEvent) -> Result<(Times, Stats), String> {
    timed_library_run(p, ev, |sim, t_end| sim.advance_to(t_end))
}

/// A library run of `ev` over the communication grid, each step integrated by
/// `advance`; its time and statistics.
fn timed_library_run(
    p: &Params,
    ev: &TorqueEvent,
    mut advance: impl FnMut(&mut Simulation, f64) -> Result<(), SolverError>,
) -> Result<(Times, Stats), String> {
    let mut sim = Simulation::new(p, 0.0, initial_inputs(ev));
    let clock = Clock::start();
    for k in 0..steps() {
        let t = k as f64 * DT;
        let now = sim.time();
        sim.set_inputs(step_inputs(ev, t, now));
        advance(&mut sim, t + DT).map_err(|e| format!("library: {e}"))?;
    }
    Ok((clock.read(), sim.stats()))
}

#[derive(Clone)]
struct Sample {
    t: f64,
    y: [f64; N_STATES],
    modes: Modes,
    inputs: Inputs,
}

/// The `HybridSystem` methods a wrapper of the plant passes through unchanged.
macro_rules! forward_to_plant {
    () => {
        fn event_count(&self) -> usize {
            self.plant.event_count()
        }
        fn events(&self, t: f64, y: &[f64; N_STATES], g: &mut [f64; MAX_EVENTS]) {
            self.plant.events(t, y, g);
        }
        fn expected_signs(&self, t: f64, y: &[f64; N_STATES], s: &mut [f64; MAX_EVENTS]) {
            self.plant.expected_signs(t, y, s);
        }
        fn on_event(&mut self, t: f64, y: &[f64; N_STATES], index: usize) {
            self.plant.on_event(t, y, index);
        }
        fn error_scale(&self, i: usize) -> f64 {
            self.plant.error_scale(i)
        }
        fn relative_weight(&self, i: usize) -> f64 {
            self.plant.relative_weight(i)
        }
    };
}

/// The plant as the integrator sees it, keeping every accepted state.
struct Recorder<'a> {
    plant: &'a mut Plant,
    samples: &'a mut Vec<Sample>,
}

impl HybridSystem<N_STATES> for Recorder<'_> {
    forward_to_plant!();
    fn rhs(&self, t: f64, y: &[f64; N_STATES], dy: &mut [f64; N_STATES]) {
        self.plant.rhs(t, y, dy);
    }
    fn on_step(&mut self, t: f64, y: &[f64; N_STATES]) {
        self.plant.on_step(t, y);
        self.samples.push(Sample { t, y: *y, modes: self.plant.modes, inputs: self.plant.inputs });
    }
}

/// The plant with each right-hand side evaluated twice in a row, the second
/// time from a state that depends on the first result (times a zero the
/// compiler cannot see), so the two cannot overlap and the trajectory is the
/// plain run's. What such a run takes beyond the plain one is what its
/// right-hand sides cost where the integrator evaluates them, with its caches
/// and branch history, and not in a loop of their own. The extra evaluation is
/// a call of its own: inlined like the stages' own, it would double the step
/// loop's code and time the instruction cache rather than the model.
struct DoubledRhs<'a> {
    plant: &'a mut Plant,
    zero: f64,
}

impl DoubledRhs<'_> {
    fn first(&self, t: f64, y: &[f64; N_STATES], dy: &mut [f64; N_STATES]) -> [f64; N_STATES] {
        plant_rhs_call(self.plant, t, y, dy);
        std::array::from_fn(|i| y[i] + self.zero * dy[i])
    }
}

#[inline(never)]
fn plant_rhs_call(plant: &Plant, t: f64, y: &[f64; N_STATES], dy: &mut [f64; N_STATES]) {
    plant.rhs(t, y, dy);
}

impl HybridSystem<N_STATES> for DoubledRhs<'_> {
    fn rhs(&self, t: f64, y: &[f64; N_STATES], dy: &mut [f64; N_STATES]) {
        let again = self.first(t, y, dy);
        self.plant.rhs(t, &again, dy);
    }
    fn rhs_and_events(&self, t: f64, y: &[f64; N_STATES], dy: &mut [f64; N_STATES], g: &mut [f64; MAX_EVENTS]) {
        let again = self.first(t, y, dy);
        self.plant.rhs_and_events(t, &again, dy, g);
    }
    forward_to_plant!();
    fn on_step_with_derivative(&mut self, t: f64, y: &[f64; N_STATES], dy: &[f64; N_STATES]) {
        self.plant.on_step_with_derivative(t, y, dy);
    }
}

/// A library run like `library_run` with every right-hand side doubled. The
/// solver counts each pair as one evaluation: the statistics are the plain run's.
fn doubled_rhs_run(p: &Params, ev: &TorqueEvent) -> Result<(Times, Stats), String> {
    let zero = black_box(0.0);
    timed_library_run(p, ev, |sim, t_end| sim.solver.advance(&mut DoubledRhs { plant: &mut sim.plant, zero }, t_end))
}

/// Every accepted state (with its modes and inputs) of a library run of `ev`.
fn recorded_states(p: &Params, ev: &TorqueEvent) -> Result<States, String> {
    let mut sim = Simulation::new(p, 0.0, initial_inputs(ev));
    let mut samples = Vec::new();
    for k in 0..steps() {
        let t = k as f64 * DT;
        let now = sim.time();
        sim.set_inputs(step_inputs(ev, t, now));
        let mut rec = Recorder { plant: &mut sim.plant, samples: &mut samples };
        sim.solver.advance(&mut rec, t + DT).map_err(|e| format!("library: {e}"))?;
    }
    Ok(States { driveline: sim.plant.driveline, samples })
}

/// Cost of one call [ns], wall and thread CPU time.
#[derive(Clone, Copy)]
struct Cost {
    wall: Summary,
    cpu: Summary,
}

fn cost(xs: &[Times]) -> Cost {
    Cost { wall: summary(xs.iter().map(|t| t.wall).collect()), cpu: summary(xs.iter().map(|t| t.cpu).collect()) }
}

/// Nanoseconds per call of `f` in a tight loop over the samples.
fn per_call(samples: &[Sample], mut f: impl FnMut(&Sample)) -> Times {
    let passes = LOOP_CALLS.div_ceil(samples.len());
    let calls = (passes * samples.len()) as f64;
    let clock = Clock::start();
    for _ in 0..passes {
        for s in samples {
            f(black_box(s));
        }
    }
    let t = clock.read();
    Times { wall: t.wall * 1e9 / calls, cpu: t.cpu * 1e9 / calls }
}

/// `Driveline::derivatives` as a call of its own. The library inlines the
/// right-hand side into the integrator's stages; timed inlined into a loop of
/// its own, the compiler would hoist the model's parameters out of the loop
/// and time less than one evaluation's work.
#[inline(never)]
fn derivatives_call(d: &Driveline, s: &Sample, y: &[f64; N_STATES], dy: &mut [f64; N_STATES]) {
    d.derivatives(s.t, y, &s.modes, &s.inputs, dy);
}

/// A model with the accepted states of one of its runs.
struct States {
    driveline: Driveline,
    samples: Vec<Sample>,
}

impl States {
    fn rhs_cost(&self) -> Times {
        let mut dy = [0.0; N_STATES];
        per_call(&self.samples, |s| {
            derivatives_call(&self.driveline, s, &s.y, &mut dy);
            black_box(&mut dy);
        })
    }

    /// As `rhs_cost`, with each call's state depending on the previous call's
    /// derivative (times a zero the compiler cannot see), as every stage's does
    /// in the integrator: the calls cannot overlap in the processor, so this is
    /// the latency a run pays per call rather than the throughput of
    /// independent calls. It includes one multiply-add per state component.
    fn rhs_chained_cost(&self) -> Times {
        let mut dy = [0.0; N_STATES];
        let zero = black_box(0.0);
        per_call(&self.samples, |s| {
            let y: [f64; N_STATES] = std::array::from_fn(|i| s.y[i] + zero * dy[i]);
            derivatives_call(&self.driveline, s, &y, &mut dy);
        })
    }

    fn switching_cost(&self) -> Times {
        let mut g = [0.0; MAX_EVENTS];
        per_call(&self.samples, |s| {
            self.driveline.switching(s.t, &s.y, &s.modes, &s.inputs, &mut g);
            black_box(&mut g);
        })
    }
}

struct Rk4Run {
    times: Times,
    counts: Counts,
    unsettled: u64,
    trace: Trace,
}

/// Fixed-step RK4 on the exact model, `substeps` equal steps per communication
/// step; modes follow the state at step ends through the model's switching
/// logic. The exact model rather than the smoothed one, so the accuracy is
/// measured against the same reference as the adaptive run's.
fn rk4_run(ev: &TorqueEvent, substeps: u32, record: bool) -> Result<Rk4Run, String> {
    let p = params(ContactModel::Exact);
    let sim = Simulation::new(&p, 0.0, initial_inputs(ev));
    let mut plant = sim.plant;
    let mut rk = Rk4::new(0.0, sim.solver.y, DT / f64::from(substeps));
    let mut trace = Trace::default();
    let clock = Clock::start();
    for k in 0..steps() {
        let t = k as f64 * DT;
        // As `Simulation::set_inputs`: new inputs, then friction re-checked.
        plant.inputs = step_inputs(ev, t, rk.t);
        plant.driveline.resolve_friction(rk.t, &rk.y, &mut plant.modes, &plant.inputs);
        rk.advance(&mut plant, t + DT).map_err(|e| format!("RK4 with {substeps} steps per ms: {e}"))?;
        if record {
            let loads = plant.driveline.evaluate(rk.t, &rk.y, &plant.modes, &plant.inputs);
            trace.push(rk.t, loads.element[4] * p.final_drive_radius_wheel, rk.y[SPEED + 5]);
        }
    }
    Ok(Rk4Run { times: clock.read(), counts: rk.stats.into(), unsettled: rk.unsettled, trace })
}

// --- the whole benchmark ----------------------------------------------------------

struct Rk4Probe {
    substeps: u32,
    result: Result<(Accuracy, Counts, u64, f64), String>,
}

struct Rk4Timed {
    substeps: u32,
    reps: usize,
    wall: Summary,
    cpu: Summary,
    counts: Counts,
    unsettled: u64,
}

struct ScenarioResult {
    name: String,
    wall: Summary,
    cpu: Summary,
    counts: Counts,
    accuracy: Accuracy,
    reference_peak: f64,
    reference_wall: f64,
    reference_counts: Counts,
    /// Per repetition, each timed next to the runs: ns per call.
    rhs_exact: Vec<Times>,
    rhs_smoothed: Vec<Times>,
    /// Per repetition: right-hand sides × their cost / run time.
    share_wall: Summary,
    /// Right-hand side timed as a dependent chain, and the run's share in it.
    rhs_chained: Vec<Times>,
    chained_share_wall: Summary,
    /// An extra, out-of-line right-hand side timed in the run (doubled-evaluation
    /// run minus plain), and its share. The stages' own are inlined, and a call
    /// costs the step loop more, so this overstates what they cost.
    in_situ_rhs: Summary,
    in_situ_share: Summary,
    share_cpu: Summary,
    smoothed_share_cpu: Summary,
    /// From the paired runs, per communication step [s] (sums of step medians).
    setters: f64,
    do_step: f64,
    paired_library: f64,
    paired_fmu: f64,
    /// (FMU run − library run) / calls, CPU times of adjacent runs [s].
    overhead_cpu: Summary,
    same_work: bool,
    /// Per call [s], and the retrying run's wall time.
    get_state: Summary,
    set_state: Summary,
    rollback_wall: Summary,
    rollback_same_counts: bool,
    library_wall: Summary,
    library_cpu: Summary,
    library_stats: Stats,
    dopri5_wall: Summary,
    dopri5_cpu: Summary,
    dopri5_counts: Counts,
    dopri5_accuracy: Accuracy,
    smoothed_wall: Summary,
    smoothed_cpu: Summary,
    smoothed_counts: Counts,
    smoothed_accuracy: Accuracy,
    smoothed_reference_counts: Counts,
    smoothed_vs_own_reference: Accuracy,
    rk4_search: Vec<Rk4Probe>,
    rk4: Option<Rk4Timed>,
}

fn bench_scenario(fmu: &Fmu, ev: &TorqueEvent, reps: usize, exact: &States, smoothed: &States) -> Result<ScenarioResult, String> {
    let p_exact = params(ContactModel::Exact);
    // The 5th-order method for the reference: fewer steps at 1e-10, and a
    // different method from the default one it judges.
    let tight = |cfg: AbiConfig| AbiConfig { tolerance: Some(REFERENCE_TOLERANCE), method: Some(Method::Dopri5), ..cfg };

    // Accuracy runs, which also warm up.
    let clock = Clock::start();
    let reference = abi_run(fmu, ev, tight(EXACT), true)?;
    let reference_wall = clock.read().wall;
    let recorded = abi_run(fmu, ev, EXACT, true)?;
    let accuracy = recorded.trace.accuracy(&reference.trace, ev);
    let smoothed_recorded = abi_run(fmu, ev, SMOOTHED, true)?;
    let smoothed_accuracy = smoothed_recorded.trace.accuracy(&reference.trace, ev);
    // The smoothed model's own tight solution separates its integration error
    // from its model error.
    let smoothed_reference = abi_run(fmu, ev, tight(SMOOTHED), true)?;
    let smoothed_vs_own_reference = smoothed_recorded.trace.accuracy(&smoothed_reference.trace, ev);
    let dopri5_recorded = abi_run(fmu, ev, DOPRI5, true)?;
    let dopri5_accuracy = dopri5_recorded.trace.accuracy(&reference.trace, ev);
    library_run(&p_exact, ev)?;
    paired_run(fmu, ev)?;

    // Interleaved repetitions, so slow drifts of the machine hit all alike.
    let (mut wall, mut cpu, mut lib_wall, mut lib_cpu, mut sm_wall, mut sm_cpu) = (vec![], vec![], vec![], vec![], vec![], vec![]);
    let (mut paired, mut overhead_cpu) = (vec![], vec![]);
    let (mut get_state, mut set_state, mut rollback_wall, mut rollback_same_counts) = (vec![], vec![], vec![], true);
    let (mut dp_wall, mut dp_cpu) = (vec![], vec![]);
    let (mut rhs_chained, mut chained_share_wall) = (vec![], vec![]);
    let (mut in_situ_rhs, mut in_situ_share) = (vec![], vec![]);
    let (mut rhs_exact, mut rhs_smoothed, mut share_wall, mut share_cpu, mut smoothed_share_cpu) = (vec![], vec![], vec![], vec![], vec![]);
    let mut same_work = true;
    let mut library_stats = Stats::default();
    let n = steps() as f64;
    for _ in 0..reps {
        let r = abi_run(fmu, ev, EXACT, false)?;
        if r.counts != recorded.counts {
            return Err(format!("{}: timed and recorded runs differ ({:?} vs {:?})", ev.name(), r.counts, recorded.counts));
        }
        wall.push(r.times.wall);
        cpu.push(r.times.cpu);
        let c = exact.rhs_cost();
        share_wall.push(r.counts.rhs as f64 * c.wall * 1e-9 / r.times.wall);
        share_cpu.push(r.counts.rhs as f64 * c.cpu * 1e-9 / r.times.cpu);
        rhs_exact.push(c);
        let c = exact.rhs_chained_cost();
        chained_share_wall.push(r.counts.rhs as f64 * c.wall * 1e-9 / r.times.wall);
        rhs_chained.push(c);
        let (t, s) = library_run(&p_exact, ev)?;
        lib_wall.push(t.wall);
        lib_cpu.push(t.cpu);
        library_stats = s;
        let (d, ds) = doubled_rhs_run(&p_exact, ev)?;
        if ds != s {
            return Err(format!("{}: the doubled-right-hand-side run took other steps ({ds:?} vs {s:?})", ev.name()));
        }
        in_situ_rhs.push((d.wall - t.wall) / s.rhs_evaluations as f64 * 1e9);
        in_situ_share.push((d.wall - t.wall) / t.wall);
        let b = rollback_run(fmu, ev)?;
        get_state.extend(b.get_state);
        set_state.extend(b.set_state);
        rollback_wall.push(b.wall);
        rollback_same_counts &= b.counts == recorded.counts;
        let p = paired_run(fmu, ev)?;
        overhead_cpu.push((r.times.cpu - t.cpu) / n);
        same_work &= p.same_work;
        paired.push(p);
        let s = abi_run(fmu, ev, SMOOTHED, false)?;
        sm_wall.push(s.times.wall);
        sm_cpu.push(s.times.cpu);
        let c = smoothed.rhs_cost();
        smoothed_share_cpu.push(s.counts.rhs as f64 * c.cpu * 1e-9 / s.times.cpu);
        rhs_smoothed.push(c);
        let d = abi_run(fmu, ev, DOPRI5, false)?;
        dp_wall.push(d.times.wall);
        dp_cpu.push(d.times.cpu);
    }

    // RK4: every step size of the list, then the largest from which on every
    // finer one gets the peak torque as accurate as the adaptive run does.
    let rk4_search: Vec<Rk4Probe> = RK4_SUBSTEPS
        .iter()
        .map(|&substeps| Rk4Probe {
            substeps,
            result: rk4_run(ev, substeps, true).map(|r| (r.trace.accuracy(&reference.trace, ev), r.counts, r.unsettled, r.times.wall)),
        })
        .collect();
    let good = |p: &Rk4Probe| p.result.as_ref().is_ok_and(|(a, ..)| a.peak_rel_error <= accuracy.peak_rel_error);
    let choice = (0..rk4_search.len()).find(|&i| rk4_search[i..].iter().all(good)).map(|i| rk4_search[i].substeps);
    let rk4 = match choice {
        Some(substeps) => {
            // Fewer repetitions for a slow RK4, to keep the whole bench near a minute.
            let single = rk4_search.iter().find(|p| p.substeps == substeps).and_then(|p| p.result.as_ref().ok()).map_or(0.0, |r| r.3);
            let rk4_reps = reps.min(((RK4_BUDGET / single).ceil() as usize).max(3));
            let (mut w, mut c) = (vec![], vec![]);
            let mut last = None;
            for _ in 0..rk4_reps {
                let r = rk4_run(ev, substeps, false)?;
                w.push(r.times.wall);
                c.push(r.times.cpu);
                last = Some(r);
            }
            let last = last.expect("at least one repetition");
            Some(Rk4Timed { substeps, reps: rk4_reps, wall: summary(w), cpu: summary(c), counts: last.counts, unsettled: last.unsettled })
        }
        None => None,
    };

    Ok(ScenarioResult {
        name: ev.name(),
        wall: summary(wall),
        cpu: summary(cpu),
        counts: recorded.counts,
        accuracy,
        reference_peak: reference.trace.peak(ev),
        reference_wall,
        reference_counts: reference.counts,
        rhs_exact,
        rhs_smoothed,
        share_wall: summary(share_wall),
        rhs_chained,
        chained_share_wall: summary(chained_share_wall),
        in_situ_rhs: summary(in_situ_rhs),
        in_situ_share: summary(in_situ_share),
        share_cpu: summary(share_cpu),
        smoothed_share_cpu: summary(smoothed_share_cpu),
        setters: step_median_sum(&paired, |p, k| p.setters[k]) / n,
        do_step: step_median_sum(&paired, |p, k| p.do_step[k]) / n,
        paired_library: step_median_sum(&paired, |p, k| p.library[k]) / n,
        paired_fmu: step_median_sum(&paired, |p, k| p.setters[k] + p.do_step[k]) / n,
        overhead_cpu: summary(overhead_cpu),
        same_work,
        get_state: summary(get_state),
        set_state: summary(set_state),
        rollback_wall: summary(rollback_wall),
        rollback_same_counts,
        library_wall: summary(lib_wall),
        library_cpu: summary(lib_cpu),
        library_stats,
        smoothed_wall: summary(sm_wall),
        smoothed_cpu: summary(sm_cpu),
        smoothed_counts: smoothed_recorded.counts,
        smoothed_accuracy,
        smoothed_reference_counts: smoothed_reference.counts,
        smoothed_vs_own_reference,
        dopri5_wall: summary(dp_wall),
        dopri5_cpu: summary(dp_cpu),
        dopri5_counts: dopri5_recorded.counts,
        dopri5_accuracy,
        rk4_search,
        rk4,
    })
}

struct Bench {
    machine: Machine,
    load_before: String,
    load_after: String,
    /// Share of CPU time stolen by the hypervisor while measuring.
    steal: Option<f64>,
    binary_size: u64,
    reps: usize,
    rhs_exact: Cost,
    rhs_smoothed: Cost,
    switching: Cost,
    n_states: usize,
    timer_ns: f64,
    alone: IntegratorAlone,
    measuring: f64,
    build_and_load: f64,
    scenarios: Vec<ScenarioResult>,
}

pub fn run(args: &[String]) -> Result<(), String> {
    let mut reps = 7usize;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--reps" => {
                reps = it.next().and_then(|v| v.parse().ok()).filter(|&n| n > 0).ok_or("--reps needs a positive integer")?;
            }
            s => return Err(format!("unknown argument {s}; usage: cargo xtask bench [--reps N]")),
        }
    }
    let start = Instant::now();
    let path = build()?;
    let out_dir = project_root().join("target/bench");
    let fmu = Fmu::load(&path, &out_dir.join("unpacked"))?;
    let build_and_load = start.elapsed().as_secs_f64();
    let load_before = load_average();
    let jiffies_before = cpu_jiffies();
    let measure = Instant::now();

    let events = [TorqueEvent::new(Event::TipIn, Shape::Ramp, LEAD_TIME), TorqueEvent::new(Event::TipOut, Shape::Ramp, LEAD_TIME)];

    // Right-hand sides are timed on the states the integrator really visits.
    let exact_states = recorded_states(&params(ContactModel::Exact), &events[0])?;
    let smoothed_states = recorded_states(&params(ContactModel::Smoothed), &events[0])?;
    exact_states.rhs_cost();
    smoothed_states.rhs_cost();
    let switching = cost(&(0..reps).map(|_| exact_states.switching_cost()).collect::<Vec<_>>());
    let timer_ns = {
        let t = Instant::now();
        for _ in 0..100_000 {
            black_box(Instant::now());
        }
        t.elapsed().as_secs_f64() * 1e9 / 100_000.0
    };

    let alone = integrator_alone(reps)?;
    let mut scenarios = Vec::new();
    for ev in &events {
        scenarios.push(bench_scenario(&fmu, ev, reps, &exact_states, &smoothed_states)?);
    }
    let all = |f: fn(&ScenarioResult) -> &Vec<Times>| cost(&scenarios.iter().flat_map(|r| f(r).iter().copied()).collect::<Vec<_>>());
    let rhs_exact = all(|r| &r.rhs_exact);
    let rhs_smoothed = all(|r| &r.rhs_smoothed);
    let b = Bench {
        machine: machine(),
        load_before,
        load_after: load_average(),
        steal: match (jiffies_before, cpu_jiffies()) {
            (Some((s0, t0)), Some((s1, t1))) if t1 > t0 => Some((s1 - s0) as f64 / (t1 - t0) as f64),
            _ => None,
        },
        binary_size: fmu.binary_size,
        reps,
        rhs_exact,
        rhs_smoothed,
        switching,
        n_states: exact_states.samples.len(),
        timer_ns,
        alone,
        measuring: measure.elapsed().as_secs_f64(),
        build_and_load,
        scenarios,
    };
    print!("{}", report(&b));
    std::fs::create_dir_all(&out_dir).map_err(|e| e.to_string())?;
    let json_path = out_dir.join("bench.json");
    std::fs::write(&json_path, json_report(&b)).map_err(|e| format!("writing {}: {e}", json_path.display()))?;
    println!("wrote {}", json_path.display());
    Ok(())
}

// --- human-readable report ----------------------------------------------------------

struct Table {
    text: String,
}

impl Table {
    fn header(&mut self, title: &str, rs: &[ScenarioResult]) {
        let _ = write!(self.text, "\n{title:<58}");
        for r in rs {
            let _ = write!(self.text, "{:>17}", r.name);
        }
        self.text.push('\n');
    }
    fn row(&mut self, label: &str, unit: &str, cells: impl IntoIterator<Item = String>) {
        let _ = write!(self.text, "  {label:<46}{unit:>10}");
        for c in cells {
            let _ = write!(self.text, "{c:>17}");
        }
        self.text.push('\n');
    }
}

/// A number in about four significant digits.
fn g(x: f64) -> String {
    if !x.is_finite() {
        "-".into()
    } else if x == 0.0 {
        "0".into()
    } else if x.abs() >= 1e5 || x.abs() < 1e-2 {
        format!("{x:.2e}")
    } else if x.abs() >= 100.0 {
        format!("{x:.1}")
    } else if x.abs() >= 10.0 {
        format!("{x:.2}")
    } else {
        format!("{x:.3}")
    }
}

/// Half the min–max range relative to the median.
fn spread(s: &Summary) -> f64 {
    0.5 * (s.max - s.min) / s.median
}

fn report(b: &Bench) -> String {
    let rs = &b.scenarios;
    let n = steps() as f64;
    let m = &b.machine;
    let mut t = Table { text: String::new() };
    let _ = writeln!(t.text, "DrivelineClunk benchmark");
    let _ = writeln!(
        t.text,
        "machine: {}, {} logical CPUs{}, {} available to this process; load average {} before, {} after; CPU steal while measuring {}",
        m.cpu,
        m.logical_cpus,
        m.cores_per_package.map_or(String::new(), |c| format!(" ({c} cores per package)")),
        m.available_parallelism,
        b.load_before,
        b.load_after,
        b.steal.map_or("unknown".into(), |x| format!("{:.1}%", 100.0 * x))
    );
    let _ = writeln!(t.text, "FMU: target/fmu/DrivelineClunk.fmu, binary {} bytes, driven through its C ABI (dlopen)", b.binary_size);
    let _ = writeln!(
        t.text,
        "runs: torque shape B from t = {LEAD_TIME} s, {SIM_TIME} s simulated, {} communication steps of {} ms, engineTorque by fmi2SetReal + fmi2SetRealInputDerivatives",
        steps(),
        DT * 1e3
    );
    let _ = writeln!(t.text, "times: medians of {} repetitions; wall clock unless marked CPU (thread CPU time, which excludes waiting for a CPU)", b.reps);

    t.header("exact contact model, default method RK4(3) and tolerance", rs);
    t.row("wall time per run (setters + DoStep loop)", "ms", rs.iter().map(|r| g(r.wall.median * 1e3)));
    t.row("  half min-max range / median", "%", rs.iter().map(|r| g(100.0 * spread(&r.wall))));
    t.row("CPU time per run", "ms", rs.iter().map(|r| g(r.cpu.median * 1e3)));
    t.row("wall time per simulated second", "ms/s", rs.iter().map(|r| g(r.wall.median / SIM_TIME * 1e3)));
    t.row("real-time factor (wall / simulated)", "", rs.iter().map(|r| g(r.wall.median / SIM_TIME)));
    t.row("  i.e. faster than real time by", "x", rs.iter().map(|r| g(SIM_TIME / r.wall.median)));
    t.row("time per communication step (setters + DoStep)", "us", rs.iter().map(|r| g(r.wall.median / n * 1e6)));
    t.row("time per fmi2DoStep call (clocked alone)", "us", rs.iter().map(|r| g(r.do_step * 1e6)));
    t.row("time per SetReal + SetRealInputDerivatives", "us", rs.iter().map(|r| g(r.setters * 1e6)));
    t.row("internal steps (solver.steps: accepted)", "", rs.iter().map(|r| r.counts.steps.to_string()));
    t.row("  rejected steps (same run in the library)", "", rs.iter().map(|r| r.library_stats.rejected_steps.to_string()));
    t.row("right-hand sides (solver.rhsEvaluations)", "", rs.iter().map(|r| r.counts.rhs.to_string()));
    t.row("located events (solver.events)", "", rs.iter().map(|r| r.counts.events.to_string()));
    t.row("cost of one right-hand side (wall / CPU)", "ns", rs.iter().map(|r| {
        let c = cost(&r.rhs_exact);
        format!("{} / {}", g(c.wall.median), g(c.cpu.median))
    }));
    t.row("share of run time in right-hand sides, wall", "%", rs.iter().map(|r| g(100.0 * r.share_wall.median)));
    t.row("  same from CPU times", "%", rs.iter().map(|r| g(100.0 * r.share_cpu.median)));
    t.row("  run time / time in right-hand sides", "x", rs.iter().map(|r| g(1.0 / r.share_wall.median)));
    t.row("cost of one right-hand side, dependent calls", "ns", rs.iter().map(|r| g(cost(&r.rhs_chained).wall.median)));
    t.row("  share of run time, right-hand sides so timed", "%", rs.iter().map(|r| g(100.0 * r.chained_share_wall.median)));
    t.row("  run time / time in right-hand sides so timed", "x", rs.iter().map(|r| g(1.0 / r.chained_share_wall.median)));
    t.row("cost of an extra right-hand side call in the run", "ns", rs.iter().map(|r| g(r.in_situ_rhs.median)));
    t.row("  from: library run evaluating each twice, minus", "", rs.iter().map(|_| String::new()));
    t.row("  the plain run (the extra call out of line)", "", rs.iter().map(|_| String::new()));
    t.row("  share of the library run", "%", rs.iter().map(|r| g(100.0 * r.in_situ_share.median)));
    t.row("  run time / time in right-hand sides so timed", "x", rs.iter().map(|r| g(1.0 / r.in_situ_share.median)));
    t.row("peak torque.finalDrive (max tip-in, min tip-out)", "N.m", rs.iter().map(|r| format!("{:.3}", r.accuracy.peak)));
    t.row("  reference: DOPRI5, tolerance 1e-10", "N.m", rs.iter().map(|r| format!("{:.3}", r.reference_peak)));
    t.row("  relative error", "", rs.iter().map(|r| g(r.accuracy.peak_rel_error)));
    t.row("max |speed.differential - ref.| in 50 ms after", "rad/s", rs.iter().map(|r| g(r.accuracy.speed_max_diff)));
    t.row("reference run: wall time, outputs read", "ms", rs.iter().map(|r| g(r.reference_wall * 1e3)));
    t.row("reference run: steps / right-hand sides", "", rs.iter().map(|r| format!("{} / {}", r.reference_counts.steps, r.reference_counts.rhs)));

    t.header("DoStep overhead beyond the integration", rs);
    t.row("library set_inputs + advance_to per step", "us", rs.iter().map(|r| g(r.paired_library * 1e6)));
    t.row("FMU setters + fmi2DoStep per step", "us", rs.iter().map(|r| g(r.paired_fmu * 1e6)));
    t.row("overhead per call, wall (paired steps)", "us", rs.iter().map(|r| g((r.paired_fmu - r.paired_library) * 1e6)));
    t.row("  share of the FMU step", "%", rs.iter().map(|r| g(100.0 * (r.paired_fmu - r.paired_library) / r.paired_fmu)));
    t.row("overhead per call, CPU (whole runs)", "us", rs.iter().map(|r| g(r.overhead_cpu.median * 1e6)));
    t.row("  library did the same steps, rhs and events", "", rs.iter().map(|r| r.same_work.to_string()));
    t.row("library run alone: wall / CPU", "ms", rs.iter().map(|r| format!("{} / {}", g(r.library_wall.median * 1e3), g(r.library_cpu.median * 1e3))));

    t.header("FMU states: a master retrying every step (get, step, set, step)", rs);
    t.row("fmi2GetFMUstate (into the same state), median", "us", rs.iter().map(|r| g(r.get_state.median * 1e6)));
    t.row("fmi2SetFMUstate, median", "us", rs.iter().map(|r| g(r.set_state.median * 1e6)));
    t.row("retrying run / plain run, wall", "x", rs.iter().map(|r| g(r.rollback_wall.median / r.wall.median)));
    t.row("  ends with the plain run's steps and events", "", rs.iter().map(|r| r.rollback_same_counts.to_string()));

    t.header("baseline (a): fixed-step RK4 on the exact model", rs);
    t.row("step size reaching the adaptive peak error", "us", rs.iter().map(|r| r.rk4.as_ref().map_or("not reached".into(), |k| g(DT / f64::from(k.substeps) * 1e6))));
    t.row("wall time per run (library)", "ms", rs.iter().map(|r| r.rk4.as_ref().map_or("-".into(), |k| g(k.wall.median * 1e3))));
    t.row("  repetitions", "", rs.iter().map(|r| r.rk4.as_ref().map_or("-".into(), |k| k.reps.to_string())));
    t.row("right-hand sides", "", rs.iter().map(|r| r.rk4.as_ref().map_or("-".into(), |k| k.counts.rhs.to_string())));
    t.row("RK4 / adaptive, wall, both library", "x", rs.iter().map(|r| r.rk4.as_ref().map_or("-".into(), |k| g(k.wall.median / r.library_wall.median))));
    t.row("RK4 / adaptive, CPU, both library", "x", rs.iter().map(|r| r.rk4.as_ref().map_or("-".into(), |k| g(k.cpu.median / r.library_cpu.median))));
    t.row("RK4 (library) / adaptive through the ABI, wall", "x", rs.iter().map(|r| r.rk4.as_ref().map_or("-".into(), |k| g(k.wall.median / r.wall.median))));
    t.row("RK4 / adaptive right-hand sides", "x", rs.iter().map(|r| r.rk4.as_ref().map_or("-".into(), |k| g(k.counts.rhs as f64 / r.counts.rhs as f64))));

    t.header("baseline (b): smoothed contact model via the ABI", rs);
    t.row("wall time per run", "ms", rs.iter().map(|r| g(r.smoothed_wall.median * 1e3)));
    t.row("smoothed / exact, wall", "x", rs.iter().map(|r| g(r.smoothed_wall.median / r.wall.median)));
    t.row("smoothed / exact, CPU", "x", rs.iter().map(|r| g(r.smoothed_cpu.median / r.cpu.median)));
    t.row("internal steps / right-hand sides", "", rs.iter().map(|r| format!("{} / {}", r.smoothed_counts.steps, r.smoothed_counts.rhs)));
    t.row("cost of one right-hand side (wall / CPU)", "ns", rs.iter().map(|r| {
        let c = cost(&r.rhs_smoothed);
        format!("{} / {}", g(c.wall.median), g(c.cpu.median))
    }));
    t.row("share of run time in right-hand sides, CPU", "%", rs.iter().map(|r| g(100.0 * r.smoothed_share_cpu.median)));
    t.row("peak torque.finalDrive", "N.m", rs.iter().map(|r| format!("{:.3}", r.smoothed_accuracy.peak)));
    t.row("  relative error vs the exact reference", "", rs.iter().map(|r| g(r.smoothed_accuracy.peak_rel_error)));
    t.row("max |speed.differential - exact ref.|, 50 ms", "rad/s", rs.iter().map(|r| g(r.smoothed_accuracy.speed_max_diff)));
    t.row("  peak error vs smoothed at 1e-10", "", rs.iter().map(|r| g(r.smoothed_vs_own_reference.peak_rel_error)));
    t.row("  speed diff vs smoothed at 1e-10", "rad/s", rs.iter().map(|r| g(r.smoothed_vs_own_reference.speed_max_diff)));
    t.row("  smoothed at 1e-10: steps / right-hand sides", "", rs.iter().map(|r| format!("{} / {}", r.smoothed_reference_counts.steps, r.smoothed_reference_counts.rhs)));

    t.header("baseline (c): Dormand-Prince 5(4) (solver.method = 1), default tolerance, via the ABI", rs);
    t.row("wall time per run", "ms", rs.iter().map(|r| g(r.dopri5_wall.median * 1e3)));
    t.row("DOPRI5 / RK4(3), wall", "x", rs.iter().map(|r| g(r.dopri5_wall.median / r.wall.median)));
    t.row("DOPRI5 / RK4(3), CPU", "x", rs.iter().map(|r| g(r.dopri5_cpu.median / r.cpu.median)));
    t.row("internal steps / right-hand sides", "", rs.iter().map(|r| format!("{} / {}", r.dopri5_counts.steps, r.dopri5_counts.rhs)));
    t.row("peak torque.finalDrive, relative error", "", rs.iter().map(|r| g(r.dopri5_accuracy.peak_rel_error)));
    t.row("max |speed.differential - ref.|, 50 ms", "rad/s", rs.iter().map(|r| g(r.dopri5_accuracy.speed_max_diff)));

    let _ = writeln!(
        t.text,
        "\nRK4: the exact model with its modes updated at step ends by the model's own switching logic (no event location), so it is first order at each switching point; the step chosen is the largest from which on every finer one meets the adaptive run's peak error. unsettled = step ends where a switching function was still on the wrong side right after firing (residual slip at a stick/slip switch), left to the next step."
    );
    for r in rs {
        let _ = writeln!(t.text, "\nRK4 step-size search, {} (adaptive peak error {})", r.name, g(r.accuracy.peak_rel_error));
        let _ = writeln!(t.text, "  {:>10}{:>14}{:>22}{:>12}{:>12}{:>12}", "h [us]", "peak error", "speed diff [rad/s]", "rhs", "unsettled", "wall [ms]");
        for p in &r.rk4_search {
            let h = g(DT / f64::from(p.substeps) * 1e6);
            match &p.result {
                Ok((a, c, unsettled, wall)) => {
                    let _ = writeln!(t.text, "  {h:>10}{:>14}{:>22}{:>12}{:>12}{:>12}", g(a.peak_rel_error), g(a.speed_max_diff), c.rhs, unsettled, g(wall * 1e3));
                }
                Err(e) => {
                    let _ = writeln!(t.text, "  {h:>10}  fails: {e}");
                }
            }
        }
    }

    let _ = writeln!(
        t.text,
        "\ntight loops over the {} accepted states of a tip-in run, timed next to every run: Driveline::derivatives exact {} ns (±{:.0}%), smoothed {} ns (±{:.0}%); exact switching functions {} ns; Instant::now {:.0} ns",
        b.n_states,
        g(b.rhs_exact.wall.median),
        100.0 * spread(&b.rhs_exact.wall),
        g(b.rhs_smoothed.wall.median),
        100.0 * spread(&b.rhs_smoothed.wall),
        g(b.switching.wall.median),
        b.timer_ns
    );
    let a = &b.alone;
    let own = a.per_step - a.rhs_per_step * a.rhs;
    let _ = writeln!(
        t.text,
        "integrator alone (default method, 13 states, a right-hand side of {} ns and 13 switching functions that never fire, the same grid): {} ns per step, of which the loop's own work {} ns; with the tip-in's right-hand sides per step at their dependent-call cost that alone makes the run {} x its right-hand-side time",
        g(a.rhs * 1e9),
        g(a.per_step * 1e9),
        g(own * 1e9),
        b.scenarios.first().map_or("-".into(), |r| {
            let per_step = r.counts.rhs as f64 / (r.counts.steps + r.library_stats.rejected_steps as i64) as f64;
            g(1.0 + own / (per_step * cost(&r.rhs_chained).wall.median * 1e-9))
        })
    );
    let _ = writeln!(t.text, "measuring took {:.1} s (build and unpack before it {:.1} s)", b.measuring, b.build_and_load);
    if !consistent(b) {
        let _ = writeln!(
            t.text,
            "WARNING: the FMU binary and the library linked into xtask took different steps: they were built from different sources; the library-based rows (overhead, RK4 ratios) do not compare like with like, rerun"
        );
    }
    t.text
}

/// The FMU and the in-process library did identical work (built from the same sources).
fn consistent(b: &Bench) -> bool {
    b.scenarios.iter().all(|r| r.same_work)
}

// --- JSON -------------------------------------------------------------------------

enum J {
    Num(f64),
    Int(i64),
    Str(String),
    Bool(bool),
    Null,
    Arr(Vec<J>),
    Obj(Vec<(&'static str, J)>),
}

impl J {
    fn write(&self, out: &mut String, indent: usize) {
        let pad = |n: usize| "  ".repeat(n);
        match self {
            J::Num(x) if x.is_finite() => {
                let _ = write!(out, "{x:?}");
            }
            J::Num(_) | J::Null => out.push_str("null"),
            J::Int(i) => {
                let _ = write!(out, "{i}");
            }
            J::Bool(b) => {
                let _ = write!(out, "{b}");
            }
            J::Str(s) => {
                out.push('"');
                for c in s.chars() {
                    match c {
                        '"' => out.push_str("\\\""),
                        '\\' => out.push_str("\\\\"),
                        c if (c as u32) < 0x20 => {
                            let _ = write!(out, "\\u{:04x}", c as u32);
                        }
                        c => out.push(c),
                    }
                }
                out.push('"');
            }
            J::Arr(items) => {
                out.push('[');
                for (i, v) in items.iter().enumerate() {
                    out.push_str(if i == 0 { "\n" } else { ",\n" });
                    out.push_str(&pad(indent + 1));
                    v.write(out, indent + 1);
                }
                if !items.is_empty() {
                    out.push('\n');
                    out.push_str(&pad(indent));
                }
                out.push(']');
            }
            J::Obj(fields) => {
                out.push('{');
                for (i, (k, v)) in fields.iter().enumerate() {
                    out.push_str(if i == 0 { "\n" } else { ",\n" });
                    let _ = write!(out, "{}\"{k}\": ", pad(indent + 1));
                    v.write(out, indent + 1);
                }
                if !fields.is_empty() {
                    out.push('\n');
                    out.push_str(&pad(indent));
                }
                out.push('}');
            }
        }
    }
}

fn js(s: &Summary, scale: f64) -> J {
    J::Obj(vec![("median", J::Num(s.median * scale)), ("min", J::Num(s.min * scale)), ("max", J::Num(s.max * scale))])
}

fn jc(c: &Counts) -> J {
    J::Obj(vec![("steps", J::Int(c.steps)), ("rhs_evaluations", J::Int(c.rhs)), ("events", J::Int(c.events))])
}

fn ja(a: &Accuracy) -> J {
    J::Obj(vec![
        ("peak_final_drive_torque_nm", J::Num(a.peak)),
        ("peak_relative_error", J::Num(a.peak_rel_error)),
        ("speed_differential_max_diff_rad_s", J::Num(a.speed_max_diff)),
    ])
}

fn jcost(c: &Cost) -> J {
    J::Obj(vec![("wall_ns", js(&c.wall, 1.0)), ("cpu_ns", js(&c.cpu, 1.0))])
}

fn json_scenario(r: &ScenarioResult) -> J {
    let n = steps() as f64;
    let search = r
        .rk4_search
        .iter()
        .map(|p| {
            let mut f = vec![("step_us", J::Num(DT / f64::from(p.substeps) * 1e6)), ("steps_per_communication_step", J::Int(p.substeps.into()))];
            match &p.result {
                Ok((a, c, unsettled, wall)) => {
                    f.push(("accuracy", ja(a)));
                    f.push(("counts", jc(c)));
                    f.push(("unsettled_step_ends", J::Int(*unsettled as i64)));
                    f.push(("wall_ms_single_run", J::Num(wall * 1e3)));
                }
                Err(e) => f.push(("error", J::Str(e.clone()))),
            }
            J::Obj(f)
        })
        .collect();
    let rk4 = match &r.rk4 {
        Some(k) => J::Obj(vec![
            ("step_us", J::Num(DT / f64::from(k.substeps) * 1e6)),
            ("repetitions", J::Int(k.reps as i64)),
            ("wall_ms_per_run", js(&k.wall, 1e3)),
            ("cpu_ms_per_run", js(&k.cpu, 1e3)),
            ("counts", jc(&k.counts)),
            ("unsettled_step_ends", J::Int(k.unsettled as i64)),
            ("wall_ratio_vs_adaptive_library", J::Num(k.wall.median / r.library_wall.median)),
            ("cpu_ratio_vs_adaptive_library", J::Num(k.cpu.median / r.library_cpu.median)),
            ("wall_ratio_vs_adaptive_abi", J::Num(k.wall.median / r.wall.median)),
            ("rhs_ratio", J::Num(k.counts.rhs as f64 / r.counts.rhs as f64)),
        ]),
        None => J::Null,
    };
    J::Obj(vec![
        ("name", J::Str(r.name.clone())),
        (
            "exact_abi",
            J::Obj(vec![
                ("wall_ms_per_run", js(&r.wall, 1e3)),
                ("cpu_ms_per_run", js(&r.cpu, 1e3)),
                ("wall_ms_per_simulated_s", J::Num(r.wall.median / SIM_TIME * 1e3)),
                ("real_time_factor", J::Num(r.wall.median / SIM_TIME)),
                ("us_per_communication_step", J::Num(r.wall.median / n * 1e6)),
                ("us_per_do_step_call", J::Num(r.do_step * 1e6)),
                ("us_per_input_setters", J::Num(r.setters * 1e6)),
                ("counts", jc(&r.counts)),
                ("rejected_steps", J::Int(r.library_stats.rejected_steps as i64)),
                ("rhs_cost", jcost(&cost(&r.rhs_exact))),
                ("rhs_share_wall", js(&r.share_wall, 1.0)),
                ("rhs_cost_dependent_calls", jcost(&cost(&r.rhs_chained))),
                ("rhs_share_wall_dependent_calls", js(&r.chained_share_wall, 1.0)),
                ("rhs_cost_in_run_ns", js(&r.in_situ_rhs, 1.0)),
                ("rhs_share_in_run", js(&r.in_situ_share, 1.0)),
                ("rhs_share_cpu", js(&r.share_cpu, 1.0)),
                ("accuracy", ja(&r.accuracy)),
            ]),
        ),
        (
            "reference",
            J::Obj(vec![
                ("tolerance", J::Num(REFERENCE_TOLERANCE)),
                ("peak_final_drive_torque_nm", J::Num(r.reference_peak)),
                ("counts", jc(&r.reference_counts)),
                ("wall_ms_with_output_reads", J::Num(r.reference_wall * 1e3)),
            ]),
        ),
        (
            "do_step_overhead",
            J::Obj(vec![
                ("method", J::Str("FMU and library stepped alternately in one loop; per step the median over repetitions, summed".into())),
                ("library_us_per_step", J::Num(r.paired_library * 1e6)),
                ("fmu_us_per_step", J::Num(r.paired_fmu * 1e6)),
                ("overhead_us_per_call", J::Num((r.paired_fmu - r.paired_library) * 1e6)),
                ("overhead_share", J::Num((r.paired_fmu - r.paired_library) / r.paired_fmu)),
                ("overhead_us_per_call_cpu_whole_runs", js(&r.overhead_cpu, 1e6)),
                ("library_same_work", J::Bool(r.same_work)),
                ("library_alone_wall_ms", js(&r.library_wall, 1e3)),
                ("library_alone_cpu_ms", js(&r.library_cpu, 1e3)),
            ]),
        ),
        (
            "fmu_states",
            J::Obj(vec![
                ("method", J::Str("each communication step: fmi2GetFMUstate, fmi2DoStep, fmi2SetFMUstate, fmi2DoStep again".into())),
                ("get_state_us", js(&r.get_state, 1e6)),
                ("set_state_us", js(&r.set_state, 1e6)),
                ("retrying_run_wall_ms", js(&r.rollback_wall, 1e3)),
                ("retrying_over_plain_wall", J::Num(r.rollback_wall.median / r.wall.median)),
                ("same_counts_as_plain_run", J::Bool(r.rollback_same_counts)),
            ]),
        ),
        (
            "rk4_baseline",
            J::Obj(vec![
                ("model", J::Str("exact contact model; modes updated at step ends by the model's switching logic, no event location".into())),
                ("search", J::Arr(search)),
                ("chosen", rk4),
            ]),
        ),
        (
            "dopri5_abi",
            J::Obj(vec![
                ("wall_ms_per_run", js(&r.dopri5_wall, 1e3)),
                ("cpu_ms_per_run", js(&r.dopri5_cpu, 1e3)),
                ("wall_ratio_vs_default", J::Num(r.dopri5_wall.median / r.wall.median)),
                ("cpu_ratio_vs_default", J::Num(r.dopri5_cpu.median / r.cpu.median)),
                ("counts", jc(&r.dopri5_counts)),
                ("accuracy_vs_reference", ja(&r.dopri5_accuracy)),
            ]),
        ),
        (
            "smoothed_abi",
            J::Obj(vec![
                ("wall_ms_per_run", js(&r.smoothed_wall, 1e3)),
                ("cpu_ms_per_run", js(&r.smoothed_cpu, 1e3)),
                ("wall_ratio_vs_exact", J::Num(r.smoothed_wall.median / r.wall.median)),
                ("cpu_ratio_vs_exact", J::Num(r.smoothed_cpu.median / r.cpu.median)),
                ("counts", jc(&r.smoothed_counts)),
                ("rhs_cost", jcost(&cost(&r.rhs_smoothed))),
                ("rhs_share_cpu", js(&r.smoothed_share_cpu, 1.0)),
                ("accuracy_vs_exact_reference", ja(&r.smoothed_accuracy)),
                ("accuracy_vs_smoothed_reference", ja(&r.smoothed_vs_own_reference)),
                ("smoothed_reference_counts", jc(&r.smoothed_reference_counts)),
            ]),
        ),
    ])
}

fn json_report(b: &Bench) -> String {
    let m = &b.machine;
    let doc = J::Obj(vec![
        (
            "machine",
            J::Obj(vec![
                ("cpu", J::Str(m.cpu.clone())),
                ("logical_cpus", J::Int(m.logical_cpus as i64)),
                ("cores_per_package", m.cores_per_package.map_or(J::Null, |c| J::Int(c as i64))),
                ("available_parallelism", J::Int(m.available_parallelism as i64)),
                ("load_average_before", J::Str(b.load_before.clone())),
                ("load_average_after", J::Str(b.load_after.clone())),
                ("cpu_steal_share", b.steal.map_or(J::Null, J::Num)),
            ]),
        ),
        (
            "setup",
            J::Obj(vec![
                ("fmu_binary_bytes", J::Int(b.binary_size as i64)),
                ("torque_shape", J::Str("B".into())),
                ("event_time_s", J::Num(LEAD_TIME)),
                ("simulated_s", J::Num(SIM_TIME)),
                ("communication_step_s", J::Num(DT)),
                ("communication_steps", J::Int(steps() as i64)),
                ("repetitions", J::Int(b.reps as i64)),
                ("speed_window_s", J::Num(SPEED_WINDOW)),
                ("reference_tolerance", J::Num(REFERENCE_TOLERANCE)),
                ("measuring_s", J::Num(b.measuring)),
                ("fmu_and_library_consistent", J::Bool(consistent(b))),
            ]),
        ),
        (
            "library_loops",
            J::Obj(vec![
                ("states", J::Int(b.n_states as i64)),
                ("rhs_exact", jcost(&b.rhs_exact)),
                ("rhs_smoothed", jcost(&b.rhs_smoothed)),
                ("switching_functions_exact", jcost(&b.switching)),
                ("instant_now_ns", J::Num(b.timer_ns)),
            ]),
        ),
        (
            "integrator_alone",
            J::Obj(vec![
                ("system", J::Str("13 states: six undamped oscillators and a drift; 13 switching functions that never fire".into())),
                ("ns_per_step", J::Num(b.alone.per_step * 1e9)),
                ("rhs_ns_dependent_calls", J::Num(b.alone.rhs * 1e9)),
                ("rhs_per_step", J::Num(b.alone.rhs_per_step)),
                ("own_work_ns_per_step", J::Num((b.alone.per_step - b.alone.rhs_per_step * b.alone.rhs) * 1e9)),
            ]),
        ),
        ("scenarios", J::Arr(b.scenarios.iter().map(json_scenario).collect())),
    ]);
    let mut s = String::new();
    doc.write(&mut s, 0);
    s.push('\n');
    s
}
