//! The win64 binaries of both FMUs under wine, read by the `fmi` crate built for
//! `x86_64-pc-windows-gnu` and run through cargo's target runner, against the
//! linux64 binaries read by the same code here, in this process. Every run
//! compares the two platforms' values at each communication point.
//!
//! Needs what `cargo xtask toolchain` installs (Debian's rustc-web with the
//! standard library's sources, MinGW-w64, wine64). The Windows probe is built
//! once, into `target/win64`, beside the FMUs' own Windows builds.

#[path = "../../common/packaged.rs"]
mod packaged;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use fmi_probe::{Input, Record, SAVE_TIME};

const WINDOWS_TARGET: &str = "x86_64-pc-windows-gnu";
/// Debian's cargo and rustc from rustc-web: their standard library's sources
/// build std for Windows (`-Zbuild-std`), which rustup's offline toolchain cannot.
const DEBIAN_CARGO: &str = "/usr/bin/cargo";
const DEBIAN_RUSTC: &str = "/usr/bin/rustc";
const MINGW_GCC: &str = "x86_64-w64-mingw32-gcc";
/// Debian's wine64 package puts the loader here (the `wine` wrapper is another package).
const WINE64: &str = "/usr/lib/wine/wine64";
/// The same compiler and the same source on two platforms: the platforms' libm
/// (glibc against the MinGW runtime) may differ by an ulp in exp, atan or tanh,
/// and the differences grow through an impact by no more than a few decades.
const RELATIVE_TOLERANCE: f64 = 1e-9;

fn project_root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

fn windows_target_dir() -> PathBuf {
    project_root().join("target/win64")
}

/// Both FMUs, both platforms, packaged from the current sources, once per test run.
fn packaged() -> &'static (PathBuf, PathBuf) {
    static FMUS: OnceLock<(PathBuf, PathBuf)> = OnceLock::new();
    FMUS.get_or_init(|| {
        let [driveline, ecu]: [PathBuf; 2] =
            packaged::fmus(project_root(), &["DrivelineClunk", "EngineEcu"]).try_into().expect("two archives");
        (driveline, ecu)
    })
}

/// The scenario file of a paper event.
fn scenario(name: &str) -> PathBuf {
    project_root().join("docs/paper/scenarios").join(format!("{name}_in.csv"))
}

/// The path as the Windows program sees it: wine maps the Unix root to drive Z:.
fn windows_path(path: &Path) -> String {
    let absolute = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
    format!("Z:{}", absolute.display()).replace('/', "\\")
}

/// cargo for the Windows probe: Debian's, building std from source, linking with
/// MinGW, running the program under wine64 in the project's own wine prefix.
fn windows_cargo(subcommand: &str) -> Command {
    let target_dir = windows_target_dir();
    let mut command = Command::new(DEBIAN_CARGO);
    command
        .current_dir(project_root())
        .env("RUSTC", DEBIAN_RUSTC)
        .env("RUSTC_BOOTSTRAP", "1")
        .env("CARGO_TARGET_DIR", &target_dir)
        .env("CARGO_TARGET_X86_64_PC_WINDOWS_GNU_LINKER", MINGW_GCC)
        .env("CARGO_TARGET_X86_64_PC_WINDOWS_GNU_RUNNER", WINE64)
        .env("BINDGEN_EXTRA_CLANG_ARGS_x86_64_pc_windows_gnu", mingw_intrinsics())
        .env("WINEPREFIX", target_dir.join("wine"))
        .env("WINEDEBUG", "-all")
        .args([subcommand, "--release", "--quiet", "--package", "fmi-probe", "--bin", "fmi-probe"])
        .args(["--target", WINDOWS_TARGET, "-Zbuild-std=std,panic_unwind"]);
    command
}

/// fmi-sys's bindgen parses the FMI headers for Windows against MinGW's C
/// headers, which include the compiler's intrinsic headers (mm_malloc.h): the
/// Debian libclang has none of its own where it looks, so it gets MinGW gcc's.
fn mingw_intrinsics() -> String {
    let output = Command::new(MINGW_GCC).arg("-print-file-name=include").output().expect("running MinGW-w64's gcc");
    format!("-isystem {}", String::from_utf8_lossy(&output.stdout).trim())
}

/// Builds the Windows probe once, and the stand-in bcryptprimitives.dll beside it.
fn windows_probe_built() {
    static BUILT: OnceLock<()> = OnceLock::new();
    BUILT.get_or_init(|| {
        for program in [DEBIAN_CARGO, DEBIAN_RUSTC, WINE64] {
            assert!(Path::new(program).is_file(), "{program} is missing: `cargo xtask toolchain` installs it");
        }
        let status = windows_cargo("build").status().expect("running Debian's cargo");
        assert!(status.success(), "the Windows build of fmi-probe failed with {status}");
        let exe_dir = windows_target_dir().join(WINDOWS_TARGET).join("release");
        let source = Path::new(env!("CARGO_MANIFEST_DIR")).join("wine/bcryptprimitives.c");
        let status = Command::new(MINGW_GCC)
            .args(["-shared", "-O2", "-s", "-o"])
            .arg(exe_dir.join("bcryptprimitives.dll"))
            .arg(&source)
            .arg("-ladvapi32")
            .status()
            .expect("running MinGW-w64's gcc (`cargo xtask toolchain` installs it)");
        assert!(status.success(), "building the bcryptprimitives stand-in failed with {status}");
    });
}

/// One probe run on Windows (under wine), parsed.
fn on_windows(args: &[String]) -> Record {
    windows_probe_built();
    let output = windows_cargo("run").arg("--").args(args).output().expect("running the Windows probe");
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "fmi-probe {args:?} under wine failed ({}):\n{}",
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
    Record::from_text(&stdout).expect("the probe's output parses")
}

fn arg(path: &Path) -> String {
    windows_path(path)
}

/// Each series of `linux` has its twin in `windows`, equal at every point within
/// [`RELATIVE_TOLERANCE`] of the larger magnitude. Near a zero crossing the
/// relative error of a torque is meaningless, so the scale there is the
/// series' peak magnitude times the tolerance. Returns the largest relative
/// difference seen.
fn assert_same(linux: &Record, windows: &Record, what: &str) -> f64 {
    assert!(!linux.series.is_empty(), "{what}: nothing was read");
    let mut worst: f64 = 0.0;
    for (name, a) in &linux.series {
        let b = windows.get(name).unwrap_or_else(|| panic!("{what}: the Windows run has no {name}"));
        assert_eq!(a.len(), b.len(), "{what}: {name} has {} points on Linux, {} on Windows", a.len(), b.len());
        let peak = a.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        for (k, (x, y)) in a.iter().zip(b).enumerate() {
            assert!(x.is_finite() && y.is_finite(), "{what}: {name}[{k}] is {x} on Linux, {y} on Windows");
            let scale = x.abs().max(y.abs()).max(peak * RELATIVE_TOLERANCE).max(f64::MIN_POSITIVE);
            let relative = (x - y).abs() / scale;
            assert!(
                relative <= RELATIVE_TOLERANCE,
                "{what}: {name}[{k}] is {x:e} on Linux, {y:e} on Windows (relative {relative:.1e})"
            );
            worst = worst.max(relative);
        }
    }
    eprintln!("{what}: {} series agree, largest relative difference {worst:.1e}", linux.series.len());
    worst
}

fn series<'a>(record: &'a Record, name: &str) -> &'a [f64] {
    record.get(name).unwrap_or_else(|| panic!("no series {name}"))
}

#[test]
fn both_archives_carry_the_linux64_and_win64_binaries() {
    let (driveline, ecu) = packaged();
    for (fmu, id) in [(driveline, "DrivelineClunk"), (ecu, "EngineEcu")] {
        let file = std::fs::File::open(fmu).unwrap_or_else(|e| panic!("{}: {e}", fmu.display()));
        let archive = zip::ZipArchive::new(file).unwrap_or_else(|e| panic!("{}: {e}", fmu.display()));
        let names: Vec<&str> = archive.file_names().collect();
        for binary in [format!("binaries/linux64/{id}.so"), format!("binaries/win64/{id}.dll")] {
            assert!(names.contains(&binary.as_str()), "{}: no {binary} in {names:?}", fmu.display());
        }
    }
}

#[test]
fn tip_in_and_tip_out_b_agree_across_platforms_for_both_fmus() {
    let (driveline, ecu) = packaged();
    for event in ["tipin_B", "tipout_B"] {
        let input_file = scenario(event);
        let input = Input::read(&input_file).expect("the scenario file");

        let linux = fmi_probe::driveline_run(driveline, &input).expect("the linux64 driveline run");
        let windows = on_windows(&["driveline".into(), arg(driveline), arg(&input_file)]);
        assert_eq!(series(&linux, "time").len(), fmi_probe::STEP_COUNT);
        // The event really happened: the final drive's torque changed sign.
        let torque = series(&linux, "torque.finalDrive");
        assert!(torque.first().unwrap().signum() != torque.last().unwrap().signum(), "{event}: {torque:?}");
        assert_same(&linux, &windows, &format!("DrivelineClunk {event}"));

        let linux = fmi_probe::engine_ecu_run(ecu, &input).expect("the linux64 ECU run");
        let windows = on_windows(&["engine-ecu".into(), arg(ecu), arg(&input_file)]);
        let delivered = series(&linux, "engineTorque");
        let target = input.at(0.6);
        // The ECU delivers the demand after its build-up: within 1 % of the step.
        assert!((delivered.last().unwrap() - target).abs() < 1.0, "{event}: ECU torque {delivered:?}");
        assert_same(&linux, &windows, &format!("EngineEcu {event}"));
    }
}

#[test]
fn the_closed_loop_gives_the_same_clunk_metrics_on_both_platforms() {
    let (driveline, ecu) = packaged();
    for event in ["tipin_B", "tipout_B"] {
        let input_file = scenario(event);
        let input = Input::read(&input_file).expect("the scenario file");
        let linux = fmi_probe::closed_loop_run(driveline, ecu, &input).expect("the linux64 closed loop");
        let windows = on_windows(&["closed-loop".into(), arg(driveline), arg(ecu), arg(&input_file)]);
        assert_same(&linux, &windows, &format!("closed loop {event}"));
        let q = |record: &Record, name: &str| *series(record, &format!("driveline.clunk.{name}")).last().unwrap();
        for name in ["Q1", "Q2", "Q3"] {
            eprintln!(
                "closed loop {event}: {name} {:.9e} (linux64), {:.9e} (win64)",
                q(&linux, name),
                q(&windows, name)
            );
        }
        assert!(q(&linux, "Q3").abs() > 0.0, "{event}: the loop's event gives a final-drive impact");
    }
}

#[test]
fn bad_calls_are_refused_alike_and_leave_the_instance_as_it_was() {
    let (driveline, _) = packaged();
    let linux = fmi_probe::misuse(driveline).expect("the linux64 misuse probe");
    let windows = on_windows(&["misuse".into(), arg(driveline)]);
    assert_eq!(linux, windows, "the same answers on both platforms, bit for bit");
    const ERROR: f64 = 3.0;
    for (name, values) in &linux.series {
        if name.starts_with("status.") {
            assert_eq!(values, &[ERROR], "{name}");
        }
    }
    assert_eq!(series(&linux, "engineTorque.afterSetNaN"), [50.0], "NaN is refused, the last good input kept");
    assert_eq!(series(&linux, "speed.engine.afterMisuse"), series(&linux, "speed.engine.fresh"));
}

#[test]
fn fmu_states_restore_and_cross_the_platforms_serialised() {
    let (driveline, _) = packaged();
    let input_file = scenario("tipin_B");
    let input = Input::read(&input_file).expect("the scenario file");
    let scratch = project_root().join("target/win64/states");
    std::fs::create_dir_all(&scratch).expect("a scratch folder");
    let linux_state = scratch.join("linux64.bin");
    let windows_state = scratch.join("win64.bin");

    let (linux, bytes) = fmi_probe::save_state(driveline, &input, SAVE_TIME).expect("the linux64 save");
    std::fs::write(&linux_state, &bytes).expect("writing the state");
    let windows = on_windows(&["save-state".into(), arg(driveline), arg(&input_file), arg(&windows_state)]);
    for record in [&linux, &windows] {
        for (name, values) in &record.series {
            if let Some(base) = name.strip_prefix("continued.") {
                assert_eq!(Some(values.as_slice()), record.get(&format!("restored.{base}")), "restored {base}");
            }
        }
    }
    assert_same(&linux, &windows, "save and restore");
    assert_eq!(
        std::fs::read(&windows_state).expect("the Windows state"),
        bytes,
        "the serialised state has the same bytes on both platforms"
    );

    // Serialised on Linux, deserialised on Windows and continued; and back.
    let on_windows_from_linux = on_windows(&["resume".into(), arg(driveline), arg(&input_file), arg(&linux_state)]);
    let on_linux_from_windows =
        fmi_probe::resume(driveline, &input, SAVE_TIME, &std::fs::read(&windows_state).unwrap())
            .expect("resuming the Windows state on Linux");
    for resumed in [&on_windows_from_linux, &on_linux_from_windows] {
        let renamed = Record {
            series: resumed.series.iter().map(|(n, v)| (n.replacen("resumed.", "continued.", 1), v.clone())).collect(),
        };
        let continued =
            Record { series: linux.series.iter().filter(|(n, _)| n.starts_with("continued.")).cloned().collect() };
        assert_same(&continued, &renamed, "a state resumed on the other platform");
    }
}
