//! Project tasks: `cargo xtask <task>`.
//!
//! - `fmu`        build in release and package both FMUs in `target/fmu/` (linux64 and win64)
//! - `toolchain`  install the shipped binaries' tool chains (cargo-zigbuild, zig; Debian's rustc-web, MinGW-w64, wine64)
//! - `tipin`      the main job: build the FMU, simulate the paper's tip-in B through the FMI ABI
//! - `calibrate`  fit the default inertias and stiffnesses to the paper's Table 1
//! - `bench`      time the FMU through its C ABI against baselines, and Model Exchange under fmpy
//! - `report`     recompute the paper's tables and figures with the FMU
//! - `scenarios`  write the paper's torque events as FMI cross-check input files
//! - `ssv`        write the named parameter sets as SSP parameter-value files
//! - `ssp`        the closed loop DrivelineClunk + EngineEcu as SSP 1.0 archives, one per anti-jerk mode
//! - `cosim`      the co-simulation master: the closed loop through the FMI ABI, per anti-jerk mode

mod archive;
mod bench;
mod binaries;
mod calibrate;
mod cosim;
mod fmu;
mod glibc;
mod importer;
mod platform;
mod report;
mod scenario;
mod ssp;
mod ssv;
mod tipin;
mod toolchain;

use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (task, rest) = match args.split_first() {
        Some((t, r)) => (t.as_str(), r),
        None => ("help", &[][..]),
    };
    let result = match task {
        "fmu" => fmu::run(rest),
        "toolchain" => toolchain::install(&fmu::project_root()),
        "tipin" => tipin::run(rest),
        "calibrate" => calibrate::run(rest),
        "bench" => bench::run(rest),
        "report" => report::run(rest),
        "scenarios" => scenario::write_input_files(rest),
        "ssv" => ssv::run(rest),
        "ssp" => ssp::run(rest),
        "cosim" => cosim::run(rest),
        "help" | "-h" | "--help" => {
            println!("{}", HELP);
            Ok(())
        }
        other => Err(format!("unknown task `{other}`\n\n{HELP}")),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

const HELP: &str = "usage: cargo xtask <task>

tasks:
  fmu         build in release and package target/fmu/DrivelineClunk.fmu and EngineEcu.fmu, each with
              binaries/linux64 (glibc 2.17 and newer) and binaries/win64 (Windows 10 and newer)
              [--target TRIPLE...]: those targets' binaries instead, e.g. aarch64-unknown-linux-gnu
  toolchain   install what the shipped binaries need: cargo-zigbuild and zig (Linux, glibc 2.17), and as
              root with apt-get rustc-web, cargo-web, rust-web-src, MinGW-w64 (Windows) and wine64 (its tests)
  tipin       build this machine's binary alone (target/fmu/host/) and simulate the paper's tip-in
              (torque B) through the FMI ABI
  calibrate   fit the default inertias and stiffnesses to the paper's Table 1
  bench       time the FMU through its C ABI (tip-in/tip-out B) against baselines, and as Model Exchange
              under fmpy (with .venv) against Co-Simulation; writes target/bench/bench.json
              [--reps N] repetitions (default 7), [--no-fmpy] without the fmpy runs
              `bench grade`: road.grade set every step against not set
              `bench realtime`: the real-time mode over a 60 s drive cycle (per-step thread CPU times,
              allocations after initialisation, the six events' Q1-Q3 against adaptive)
  report      recompute the paper's Tables 1, 3-5 and Figures 7, 8, 10 with the FMU into docs/paper/README.md
  scenarios   write the paper's six torque events as FMI cross-check input files docs/paper/scenarios/*_in.csv
  ssp         build both FMUs and write the closed loop as SSP 1.0 archives, one per anti-jerk mode
              (target/fmu/DrivelineWithEcu_<mode>.ssp) and the default DrivelineWithEcu.ssp (mode off)
  cosim       run the closed loop through the FMI ABI (Jacobi or Gauss-Seidel) per anti-jerk mode, event and
              shape; prints Q1-Q4, impacts, rise time, overshoot and settling (cargo xtask cosim --help)
  ssv         write the paper-transients parameter set (parameterSet = 1) as docs/paper/paper_transients.ssv";
