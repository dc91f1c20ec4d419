//! `cargo xtask bench [--reps N] [--no-fmpy]`: speed and accuracy of the
//! packaged FMU run through its C ABI on the paper's tip-in and tip-out
//! (torque shape B), with the costs that explain it (right-hand side, DoStep
//! overhead, FMU states) and baselines: fixed-step RK4 at equal accuracy, the
//! smoothed contact model, the Dormand–Prince 5(4) method at the same
//! tolerance, and the FMU as Model Exchange under fmpy's CVode. The reference
//! solution is DOPRI5 at a tolerance of 1e-10.
//! Prints a table and writes `target/bench/bench.json`.
//! `cargo xtask bench grade`: the cost of a tunable parameter set every step.
//! `cargo xtask bench realtime`: the real-time mode's cost per step and accuracy.
//!
//! Timed runs read no outputs; accuracy comes from separate, identical runs
//! that read `torque.finalDrive` and `speed.differential` after every step
//! (the FMU is deterministic, so the trajectories are the same). Times are wall
//! clock with the thread's CPU time beside them, since the machine may be
//! shared; measurements that are compared are taken next to each other.
//!
//! - `abi`, `library`: the runs through the C ABI and in process
//! - `measure`: everything measured for one torque event
//! - `rk4`, `integrator_alone`, `fmpy`: the baselines and the integrator's own cost
//! - `accuracy`, `clock`, `stats`, `machine`: what the measurements are made of
//! - `text`, `json`: the two reports

mod abi;
mod accuracy;
mod clock;
mod fmpy;
mod grade;
mod integrator_alone;
mod json;
mod library;
mod machine;
mod measure;
mod realtime;
mod rk4;
mod stats;
mod text;

// The process's allocator counts each thread's allocations, so a run through the
// FMU's functions linked into it can show that its steps allocate nothing.
clunk_fmi2::counting_allocator!();

use std::hint::black_box;
use std::time::Instant;

use driveline_clunk::model::ContactModel;
use driveline_clunk::scenarios::{Event, Shape, TorqueEvent};

use crate::fmu::{build, project_root};
use crate::importer::Fmu;
use crate::scenario::{AFTER_EVENT, LEAD_TIME};
use clock::Times;
use fmpy::FmpyOutcome;
use integrator_alone::{IntegratorAlone, integrator_alone};
use library::{params, recorded_states};
use machine::{Machine, StealMeter, load_average, machine};
use measure::{ScenarioResult, measure_event};
use stats::{Cost, cost};

/// Communication step of the benchmark's runs [s].
const DT: f64 = 1e-3;
const SIM_TIME: f64 = LEAD_TIME + AFTER_EVENT;
/// Window after the event start over which speed differences are compared [s].
const SPEED_WINDOW: f64 = 0.050;
const REFERENCE_TOLERANCE: f64 = 1e-10;

fn steps() -> usize {
    (SIM_TIME / DT).round() as usize
}

/// Everything one benchmark run measured.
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
    fmpy: FmpyOutcome,
}

impl Bench {
    /// The FMU and the in-process library did identical work (built from the same sources).
    fn consistent(&self) -> bool {
        self.scenarios.iter().all(|r| r.same_work)
    }
}

struct Options {
    reps: usize,
    fmpy: bool,
}

fn options(args: &[String]) -> Result<Options, String> {
    let mut o = Options { reps: 7, fmpy: true };
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--reps" => {
                o.reps = it
                    .next()
                    .and_then(|v| v.parse().ok())
                    .filter(|&n| n > 0)
                    .ok_or("--reps needs a positive integer")?;
            }
            "--no-fmpy" => o.fmpy = false,
            s => return Err(format!("unknown argument {s}; usage: cargo xtask bench [--reps N] [--no-fmpy]")),
        }
    }
    Ok(o)
}

/// Wall time of one `Instant::now` [ns].
fn timer_cost() -> f64 {
    let t = Instant::now();
    for _ in 0..100_000 {
        black_box(Instant::now());
    }
    t.elapsed().as_secs_f64() * 1e9 / 100_000.0
}

pub fn run(args: &[String]) -> Result<(), String> {
    if args.first().is_some_and(|a| a == "grade") {
        return grade::bench(&args[1..]);
    }
    if args.first().is_some_and(|a| a == "realtime") {
        return realtime::bench(&args[1..]);
    }
    let Options { reps, fmpy } = options(args)?;
    let start = Instant::now();
    let path = build()?;
    let root = project_root();
    let out_dir = root.join("target/bench");
    let fmu = Fmu::load(&path, &out_dir.join("unpacked"))?;
    let build_and_load = start.elapsed().as_secs_f64();
    let load_before = load_average();
    let steal = StealMeter::start();
    let measure = Instant::now();

    let events = [
        TorqueEvent::new(Event::TipIn, Shape::Ramp, LEAD_TIME),
        TorqueEvent::new(Event::TipOut, Shape::Ramp, LEAD_TIME),
    ];

    // Right-hand sides are timed on the states the integrator really visits.
    let exact_states = recorded_states(&params(ContactModel::Exact), &events[0])?;
    let smoothed_states = recorded_states(&params(ContactModel::Smoothed), &events[0])?;
    exact_states.rhs_cost();
    smoothed_states.rhs_cost();
    let switching = cost(&(0..reps).map(|_| exact_states.switching_cost()).collect::<Vec<_>>());
    let timer_ns = timer_cost();

    let alone = integrator_alone(reps)?;
    let mut scenarios = Vec::new();
    for ev in &events {
        eprintln!("bench: {} ...", ev.name());
        scenarios.push(measure_event(&fmu, ev, reps, &exact_states, &smoothed_states)?);
    }
    let fmpy =
        if fmpy { fmpy::compare(&root, &path, &fmu, &events, reps) } else { FmpyOutcome::Skipped("--no-fmpy".into()) };
    let all = |f: fn(&ScenarioResult) -> &Vec<Times>| {
        cost(&scenarios.iter().flat_map(|r| f(r).iter().copied()).collect::<Vec<_>>())
    };
    let b = Bench {
        machine: machine(),
        load_before,
        load_after: load_average(),
        steal: steal.share(),
        binary_size: fmu.binary_size,
        reps,
        rhs_exact: all(|r| &r.rhs_exact),
        rhs_smoothed: all(|r| &r.rhs_smoothed),
        switching,
        n_states: exact_states.len(),
        timer_ns,
        alone,
        measuring: measure.elapsed().as_secs_f64(),
        build_and_load,
        scenarios,
        fmpy,
    };
    print!("{}", text::report(&b));
    std::fs::create_dir_all(&out_dir).map_err(|e| e.to_string())?;
    let json_path = out_dir.join("bench.json");
    std::fs::write(&json_path, json::json_report(&b)).map_err(|e| format!("writing {}: {e}", json_path.display()))?;
    println!("wrote {}", json_path.display());
    match b.fmpy {
        FmpyOutcome::Failed(why) => Err(format!("the Model Exchange comparison failed: {why}")),
        _ => Ok(()),
    }
}
