//! `cargo xtask bench realtime [--reps N]`: the real-time mode
//! (`solver.fixedStep`) as a hardware-in-the-loop master meets it. A 60 s
//! drive cycle of repeated clunks (each second a shape-B tip-in at 0.1 s and
//! tip-out at 0.6 s) at 1 ms communication steps through the packaged FMU's C
//! ABI, every `fmi2DoStep` timed by the thread's CPU clock (the machine's
//! preemptions do not count), in the real-time mode and adaptively, the runs
//! alternating; the heap allocations after initialisation, counted in the
//! same run through the FMU's functions linked into this process; and the
//! paper's six events' Q1–Q3 in the real-time mode against the adaptive run.

use std::hint::black_box;

use cpu_time::ThreadTime;
use driveline_clunk::model::params::REAL_TIME_STEP;
use driveline_clunk::scenarios::{Event, Shape, TorqueEvent, drive_cycle_torque};

use super::allocations_on_this_thread;
use super::machine::{load_average, machine};
use crate::fmu::{build, project_root};
use crate::importer::Fmu;
use crate::scenario::{AFTER_EVENT, LEAD_TIME, Setting, initialised, set_engine_torque};

const CYCLE_TIME: f64 = 60.0;
const DT: f64 = 1e-3;

/// The settings of a run: the real-time mode at `fixed_step`, or adaptive.
fn settings(fixed_step: Option<f64>) -> Vec<Setting<'static>> {
    fixed_step.map(|h| Setting::Real("solver.fixedStep", h)).into_iter().collect()
}

/// The cycle's first event: it sets the torque the FMU initialises at.
fn cycle_start() -> TorqueEvent {
    TorqueEvent::new(Event::TipIn, Shape::Ramp, 0.1)
}

/// `reps` rounds of `steps` samples of the fixed work, round after round.
fn fixed_work_times_rounds(median: f64, steps: usize, reps: usize) -> Vec<f64> {
    (0..reps).flat_map(|_| fixed_work_times(median, steps)).collect()
}

/// One run of the cycle: each `fmi2DoStep`'s thread CPU time [s] and
/// right-hand sides, and the heap allocations after initialisation.
struct Cycle {
    times: Vec<f64>,
    rhs: Vec<f64>,
    allocations: u64,
}

/// The cycle through `fmu`. With `count`, only the allocations its steps
/// make: no clock and no reads between the steps.
fn cycle(fmu: &Fmu, fixed_step: Option<f64>, count: bool) -> Result<Cycle, String> {
    let mut inst = initialised(fmu, &cycle_start(), CYCLE_TIME, &settings(fixed_step))?;
    let (torque_vr, rhs_vr) = (fmu.vr("engineTorque")?, fmu.vr("solver.rhsEvaluations")?);
    let steps = (CYCLE_TIME / DT).round() as usize;
    let capacity = if count { 0 } else { steps };
    let mut run = Cycle { times: Vec::with_capacity(capacity), rhs: Vec::with_capacity(capacity), allocations: 0 };
    let mut rhs_before = [0];
    inst.get_integers(&[rhs_vr], &mut rhs_before)?;
    let before = allocations_on_this_thread();
    for k in 0..steps {
        let t = k as f64 * DT;
        set_engine_torque(&mut inst, torque_vr, drive_cycle_torque(t))?;
        if count {
            inst.do_step(t, DT)?;
        } else {
            let clock = ThreadTime::now();
            inst.do_step(t, DT)?;
            run.times.push(clock.elapsed().as_secs_f64());
            let mut rhs = [0];
            inst.get_integers(&[rhs_vr], &mut rhs)?;
            run.rhs.push(f64::from(rhs[0] - rhs_before[0]));
            rhs_before = rhs;
        }
    }
    run.allocations = allocations_on_this_thread() - before;
    inst.terminate()?;
    Ok(run)
}

/// The machine's own spread: the same fixed work, about `median` long [s],
/// timed as often and by the same clock as the cycle's steps.
fn fixed_work_times(median: f64, samples: usize) -> Vec<f64> {
    let work = |n: u64| {
        let mut x = 1u64;
        for i in 0..n {
            x = black_box(x.wrapping_mul(6364136223846793005).wrapping_add(i));
        }
        x
    };
    let clock = ThreadTime::now();
    black_box(work(1_000_000));
    let per_iteration = clock.elapsed().as_secs_f64() / 1e6;
    let n = (median / per_iteration).round().max(1.0) as u64;
    (0..samples)
        .map(|_| {
            let clock = ThreadTime::now();
            black_box(work(n));
            clock.elapsed().as_secs_f64()
        })
        .collect()
}

/// Median, 99.9th percentile and maximum of per-step values (times [s], counts).
struct Spread {
    median: f64,
    p999: f64,
    max: f64,
}

fn spread(values: &[f64]) -> Spread {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let at = |q: f64| sorted[((sorted.len() - 1) as f64 * q).round() as usize];
    Spread { median: at(0.5), p999: at(0.999), max: at(1.0) }
}

/// Q1–Q3 of `event` through `fmu`, the clunk window from the event on.
fn clunk(fmu: &Fmu, event: &TorqueEvent, fixed_step: Option<f64>) -> Result<[f64; 3], String> {
    let mut s = settings(fixed_step);
    s.push(Setting::Real("clunk.windowStart", event.start));
    let stop = LEAD_TIME + AFTER_EVENT;
    let mut inst = initialised(fmu, event, stop, &s)?;
    let torque_vr = fmu.vr("engineTorque")?;
    for k in 0..(stop / DT).round() as usize {
        let t = k as f64 * DT;
        set_engine_torque(&mut inst, torque_vr, event.torque(t))?;
        inst.do_step(t, DT)?;
    }
    let mut q = [0.0; 3];
    inst.get_reals(&[fmu.vr("clunk.Q1")?, fmu.vr("clunk.Q2")?, fmu.vr("clunk.Q3")?], &mut q)?;
    inst.terminate()?;
    Ok(q)
}

/// The thread CPU clock's own cost per reading pair [µs], a floor under every time.
fn clock_cost() -> f64 {
    let mut pairs: Vec<f64> = (0..10_000).map(|_| ThreadTime::now().elapsed().as_secs_f64() * 1e6).collect();
    pairs.sort_by(f64::total_cmp);
    pairs[pairs.len() / 2]
}

pub fn bench(args: &[String]) -> Result<(), String> {
    let reps = match args {
        [] => 3,
        [flag, n] if flag == "--reps" => {
            n.parse().ok().filter(|&n: &usize| n > 0).ok_or("--reps needs a positive integer")?
        }
        _ => return Err("usage: cargo xtask bench realtime [--reps N]".into()),
    };
    let path = build()?;
    let fmu = Fmu::load(&path, &project_root().join("target/bench/unpacked-realtime"))?;
    let m = machine();
    println!("machine: {}, {} logical CPUs, load average {}", m.cpu, m.logical_cpus, load_average());
    println!(
        "60 s drive cycle (tip-in B at 0.1 s, tip-out B at 0.6 s of every second), 1 ms steps, {reps} alternating runs each; \
         fmi2DoStep by the thread's CPU clock (its own cost {:.2} us a reading, included):",
        clock_cost()
    );
    let modes =
        [("real time, solver.fixedStep = 1/32 ms", Some(REAL_TIME_STEP)), ("adaptive RK4(3), the default", None)];
    let (mut times, mut rhs): ([Vec<f64>; 2], [Vec<f64>; 2]) = Default::default();
    for rep in 0..reps {
        let order = if rep % 2 == 0 { [0, 1] } else { [1, 0] };
        for i in order {
            eprintln!("bench realtime: run {} of {reps}, {}", rep + 1, modes[i].0);
            let run = cycle(&fmu, modes[i].1, false)?;
            times[i].extend(run.times);
            rhs[i].extend(run.rhs);
        }
    }
    let in_process = Fmu::driveline_in_process()?;
    println!(
        "| mode | median [us] | p99.9 [us] | max [us] | max / median | max / 1 ms step | right-hand sides a step: median, max | allocations after initialisation |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|");
    // Times in seconds, printed in microseconds.
    let row = |label: &str, s: &Spread, work: String, allocations: String| {
        println!(
            "| {label} | {:.2} | {:.2} | {:.2} | {:.1} | {:.1} % | {work} | {allocations} |",
            s.median * 1e6,
            s.p999 * 1e6,
            s.max * 1e6,
            s.max / s.median,
            s.max / DT * 100.0
        );
    };
    for (i, (label, fixed_step)) in modes.iter().enumerate() {
        let allocated = cycle(&in_process, *fixed_step, true)?.allocations;
        let work = spread(&rhs[i]);
        row(label, &spread(&times[i]), format!("{:.0}, {:.0}", work.median, work.max), allocated.to_string());
    }
    let median = spread(&times[0]).median;
    let fixed_work = fixed_work_times(median, times[0].len());
    row("the same fixed work every time (the machine's own spread)", &spread(&fixed_work), "-".into(), "-".into());
    // Every run of the cycle does the same work step by step (the FMU is
    // deterministic); the machine's interruptions rarely hit one step in
    // every run, so each step's least time over the runs is its own cost.
    if reps > 1 {
        let steps = (CYCLE_TIME / DT).round() as usize;
        let least = |all: &[f64]| -> Vec<f64> {
            (0..steps).map(|k| all.iter().skip(k).step_by(steps).copied().fold(f64::INFINITY, f64::min)).collect()
        };
        for (i, (label, _)) in modes.iter().enumerate() {
            row(
                &format!("{label}, each step's least of {reps} runs"),
                &spread(&least(&times[i])),
                "".into(),
                "".into(),
            );
        }
        row(
            &format!("the fixed work, each sample's least of {reps}"),
            &spread(&least(&fixed_work_times_rounds(median, steps, reps))),
            "".into(),
            "".into(),
        );
    }
    println!("\nClunk of the paper's six events, real time against adaptive:");
    println!("| event | Q1 [rpm] | Q2 [rad/s2] | Q3 [N.m] | largest difference |");
    println!("|---|---:|---:|---:|---:|");
    for event in [Event::TipIn, Event::TipOut] {
        for shape in [Shape::Step, Shape::Ramp, Shape::Exponential] {
            let ev = TorqueEvent::new(event, shape, LEAD_TIME);
            let (fixed, adaptive) = (clunk(&fmu, &ev, Some(REAL_TIME_STEP))?, clunk(&fmu, &ev, None)?);
            let worst = fixed.iter().zip(&adaptive).map(|(a, b)| (a / b - 1.0).abs()).fold(0.0, f64::max);
            println!(
                "| {} | {:.3} / {:.3} | {:.0} / {:.0} | {:.2} / {:.2} | {:.2} % |",
                ev.name(),
                fixed[0],
                adaptive[0],
                fixed[1],
                adaptive[1],
                fixed[2],
                adaptive[2],
                100.0 * worst
            );
        }
    }
    Ok(())
}
