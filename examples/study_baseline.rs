//! The Rust library's own rate for the case a design study runs by default:
//! the input file's piecewise-linear torque (value and slope set at each 1 ms
//! communication point, as the study's runner does through the FMU),
//! `clunk.windowStart` at the event start, 0.6 s simulated, default
//! parameters. A fresh `Simulation` per case, as an FMU reset gives one.
//!
//! `cargo run --release --example study_baseline -- INPUT.csv CASES` prints
//! one JSON line: the median and each case's wall time, and Q1–Q3 of the last
//! case (to check it runs what the study runs).

use std::time::Instant;

use driveline_clunk::model::driveline::Inputs;
use driveline_clunk::model::params::Params;
use driveline_clunk::scenarios::engine_inputs;
use driveline_clunk::simulation::Simulation;

const STEP: f64 = 1e-3;
const STOP: f64 = 0.6;
const WINDOW_START: f64 = 0.1;

/// Rows (time, engine torque) of an FMI cross-check input file.
fn read_input(path: &str) -> Result<Vec<(f64, f64)>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("reading {path}: {e}"))?;
    text.lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let f: Vec<f64> = l
                .split(',')
                .map(|x| x.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .map_err(|e| format!("{path}: {l}: {e}"))?;
            Ok((f[0], f[1]))
        })
        .collect()
}

/// Value at `t` and the slope of the segment starting at or before `t` (the
/// later row at a repeated time), as the study's scenario module forms them.
fn sample(rows: &[(f64, f64)], t: f64) -> (f64, f64) {
    let slack = 1e-9 * STEP;
    let i = rows.iter().rposition(|&(ti, _)| ti <= t + slack).unwrap_or(0);
    let j = rows.iter().rposition(|&(ti, _)| ti <= t).unwrap_or(0);
    let value = match rows.get(j + 1) {
        Some(&(t1, v1)) => {
            let (t0, v0) = rows[j];
            v0 + (v1 - v0) * (t - t0) / (t1 - t0)
        }
        None => rows[j].1,
    };
    let rate = match rows.get(i + 1) {
        Some(&(t1, v1)) if t1 > rows[i].0 => (v1 - rows[i].1) / (t1 - rows[i].0),
        _ => 0.0,
    };
    (value, rate)
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [input, cases] = args.as_slice() else {
        return Err("usage: study_baseline INPUT.csv CASES".into());
    };
    let cases: usize = cases.parse().map_err(|e| format!("CASES: {e}"))?;
    let rows = read_input(input)?;
    let steps = (STOP / STEP).round() as usize;
    let schedule: Vec<(f64, f64, f64)> = (0..steps)
        .map(|k| {
            let t = k as f64 * STEP;
            let (u, du) = sample(&rows, t);
            (t, u, du)
        })
        .collect();
    let params = Params { clunk_window_start: WINDOW_START, ..Params::default() };
    let mut times = Vec::with_capacity(cases);
    let mut q = [0.0; 3];
    for _ in 0..cases {
        let start = Instant::now();
        let mut sim = Simulation::new(&params, 0.0, Inputs::constant(schedule[0].1, 0.0));
        for &(t, u, du) in &schedule {
            let now = sim.time();
            sim.set_inputs(engine_inputs(now, (u, du)));
            sim.advance_to(t + STEP).map_err(|e| format!("library: {e}"))?;
        }
        let o = sim.observe();
        q = [o.metrics.q1(), o.metrics.q2(), o.metrics.q3()];
        times.push(start.elapsed().as_secs_f64());
    }
    let mut sorted = times.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    let list: Vec<String> = times.iter().map(|t| format!("{t:e}")).collect();
    println!(
        "{{\"cases\": {cases}, \"median_s\": {median:e}, \"q\": [{}, {}, {}], \"times_s\": [{}]}}",
        q[0],
        q[1],
        q[2],
        list.join(", ")
    );
    Ok(())
}
