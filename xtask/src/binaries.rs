//! Builds a package's shared library for each requested target, stripped, and
//! returns it with its place in the FMU. Shipped Linux binaries are linked by
//! zig (cargo-zigbuild) against glibc 2.17; the Windows one by MinGW-w64 with
//! a standard library built from Debian's sources (see `toolchain`), unless
//! the rustup toolchain has that target's standard library. A build for this
//! machine alone (the main job, benchmarks) takes what is installed.

use std::io::{BufRead, BufReader, IsTerminal};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use crate::glibc;
use crate::platform::{self, GLIBC_FLOOR, Os, Target};
use crate::toolchain::{self, WindowsToolchain, ZigToolchain};

/// One shared library and its path inside the FMU.
pub struct Binary {
    pub fmu_path: String,
    /// Its path inside the FMU's FMI 3.0 edition.
    pub fmi3_path: String,
    pub bytes: Vec<u8>,
}

/// Which binaries an archive gets.
#[derive(Clone, Copy, Debug)]
pub enum Platforms<'a> {
    /// Those an FMU ships ([`platform::SHIPPED`]), each portable or an error.
    Shipped,
    /// The named targets, each portable or an error.
    Named(&'a [String]),
    /// This machine's, linked by zig if it is installed, else by the system
    /// linker: for runs here, never for an archive that is handed on.
    HostOnly,
}

/// How one target is built.
enum Route<'a> {
    Zig(&'a ZigToolchain),
    /// Debian's cargo, std built from source, MinGW-w64 linking.
    BuildStd(&'a WindowsToolchain),
    /// rustup's cargo and the toolchain's own linker.
    Cargo,
}

/// The library `lib_name` of `package`, built in release for `platforms`,
/// named after `model_identifier`.
pub fn build(
    root: &Path,
    package: &str,
    lib_name: &str,
    model_identifier: &str,
    platforms: Platforms,
) -> Result<Vec<Binary>, String> {
    let host = host_triple()?;
    let shipped: Vec<String> = platform::SHIPPED.iter().map(|t| t.to_string()).collect();
    let (triples, portable) = match platforms {
        Platforms::Shipped => (shipped.as_slice(), true),
        Platforms::Named(triples) => (triples, true),
        Platforms::HostOnly => (&[][..], false),
    };
    let targets = platform::resolve_targets(triples, &host)?;
    let zig = toolchain::find(root);
    let windows = toolchain::find_windows();
    let mut routes = Vec::new();
    let mut missing_std = Vec::new();
    for target in &targets {
        let has_std = std_installed(target.triple);
        let route = match (&zig, &windows) {
            (Ok(zig), _) if target.zig_can_link() && has_std => Route::Zig(zig),
            (_, Ok(windows)) if !has_std && target.triple == platform::WINDOWS_BUILD_STD_TRIPLE => {
                Route::BuildStd(windows)
            }
            (_, Err(why)) if !has_std && target.triple == platform::WINDOWS_BUILD_STD_TRIPLE => {
                return Err(format!(
                    "cannot build binaries/{}/: {why}, so no FMU was written.\n{}",
                    target.folder,
                    toolchain::windows_install_hint()
                ));
            }
            (Err(why), _) if portable && target.os == Os::Linux => {
                return Err(format!(
                    "cannot build binaries/{}/ for glibc {}.{}: {why}, so no FMU was written.\n{}",
                    target.folder,
                    GLIBC_FLOOR.0,
                    GLIBC_FLOOR.1,
                    toolchain::install_hint()
                ));
            }
            _ if !has_std => {
                missing_std.push(*target);
                continue;
            }
            _ => Route::Cargo,
        };
        routes.push((*target, route));
    }
    if !missing_std.is_empty() {
        return Err(platform::missing_std_message(&missing_std, &host, zig.is_ok()));
    }
    let mut binaries = Vec::new();
    let mut notes = Vec::new();
    for (target, route) in routes {
        let file = build_one(root, package, lib_name, &target, &route, &host)?;
        let bytes = std::fs::read(&file).map_err(|e| format!("reading {}: {e}", file.display()))?;
        let fmu_path = target.fmu_library_path(model_identifier);
        notes.push(describe(&target, &fmu_path, &bytes, &route)?);
        binaries.push(Binary { fmi3_path: target.fmi3_library_path(model_identifier), fmu_path, bytes });
    }
    for note in notes {
        println!("{note}");
    }
    Ok(binaries)
}

fn build_one(
    root: &Path,
    package: &str,
    lib_name: &str,
    target: &Target,
    route: &Route,
    host: &str,
) -> Result<PathBuf, String> {
    let mut out_dir = target_dir(root);
    let mut link_args: Vec<&str> = Vec::new();
    let mut command = match route {
        Route::Zig(toolchain) => {
            let mut c = Command::new(&toolchain.cargo_zigbuild);
            c.arg("rustc").envs(toolchain.env.iter().map(|(k, v)| (k, v)));
            c.args(["--target", &target.zigbuild_target()]);
            c
        }
        Route::BuildStd(toolchain) => {
            out_dir = root.join(toolchain::WINDOWS_TARGET_DIR);
            let mut c = Command::new(&toolchain.cargo);
            c.arg("rustc").envs(toolchain.env.iter().map(|(k, v)| (k, v))).env("CARGO_TARGET_DIR", &out_dir);
            c.args(["--target", target.triple, "-Zbuild-std=std,panic_unwind"]);
            // GNU ld stamps a PE file with the link time; the archive must not change with it.
            link_args.extend(["-C", "link-arg=-Wl,--no-insert-timestamp"]);
            c
        }
        Route::Cargo => {
            let mut c = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
            c.args(["rustc", "--target", target.triple]);
            c
        }
    };
    let zig = matches!(route, Route::Zig(_));
    if std::io::stderr().is_terminal() {
        command.args(["--color", "always"]);
    }
    // `--crate-type cdylib` and `strip` apply to this crate's library alone:
    // its dependencies build as for any other use of the target.
    command.current_dir(root).args([
        "--release",
        "--lib",
        "--package",
        package,
        "--crate-type",
        "cdylib",
        "--",
        "-C",
        "strip=symbols",
    ]);
    command.args(&link_args);
    let stderr = run_echoing_stderr(&mut command)?;
    if let Some(stderr) = stderr {
        return Err(if platform::reports_missing_std(&stderr) {
            platform::missing_std_message(&[*target], host, zig)
        } else if let Route::BuildStd(_) = route {
            format!(
                "the build of {package} for {} with Debian's rustc failed; {}",
                target.triple,
                toolchain::windows_install_hint()
            )
        } else if let Some(hint) = target.linker_hint(host, zig) {
            format!("the build of {package} for {} failed; a build on this machine needs {hint}", target.triple)
        } else {
            format!("the build of {package} for {} failed", target.triple)
        });
    }
    Ok(out_dir.join(target.triple).join("release").join(target.cargo_library_file(lib_name)))
}

/// Runs the command with its stderr shown as it comes; returns that stderr if
/// the command failed.
fn run_echoing_stderr(command: &mut Command) -> Result<Option<String>, String> {
    let mut child = command.stderr(Stdio::piped()).spawn().map_err(|e| format!("running {command:?}: {e}"))?;
    let mut captured = String::new();
    if let Some(stderr) = child.stderr.take() {
        for line in BufReader::new(stderr).lines() {
            let line = line.map_err(|e| format!("reading the build's output: {e}"))?;
            eprintln!("{line}");
            captured.push_str(&line);
            captured.push('\n');
        }
    }
    let status = child.wait().map_err(|e| format!("waiting for {command:?}: {e}"))?;
    Ok(if status.success() { None } else { Some(captured) })
}

/// What was built and how; fails if a zig-linked Linux binary needs a glibc
/// above the floor.
fn describe(target: &Target, fmu_path: &str, bytes: &[u8], route: &Route) -> Result<String, String> {
    let linked_by = match route {
        Route::Zig(toolchain) => format!("linked by {}", toolchain.description),
        Route::BuildStd(toolchain) => format!("built by {}", toolchain.description),
        Route::Cargo => "linked by the toolchain's linker".to_string(),
    };
    let mut note = format!("{fmu_path}: {} ({} kB, stripped), {linked_by}", target.triple, bytes.len() / 1000);
    if target.os != Os::Linux {
        return Ok(note);
    }
    let needed = glibc::required_versions(bytes).map_err(|e| format!("{fmu_path}: {e}"))?;
    let highest = needed.last().map(|v| glibc::format_version(v)).unwrap_or_else(|| "none".into());
    let floor = vec![GLIBC_FLOOR.0, GLIBC_FLOOR.1];
    let portable = needed.last().is_none_or(|v| *v <= floor);
    let floor = glibc::format_version(&floor);
    note.push_str(&format!("; highest glibc symbol version GLIBC_{highest}"));
    match (route, portable) {
        (_, true) => note.push_str(&format!(" (loads with glibc {floor} or newer)")),
        (Route::Zig(_), false) => {
            return Err(format!("{note}: above glibc {floor}, which zig was told to link against"));
        }
        (_, false) => note.push_str(&format!(" (for this machine: it needs glibc {highest} or newer)")),
    }
    Ok(note)
}

fn target_dir(root: &Path) -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from).unwrap_or_else(|| root.join("target"))
}

fn rustc() -> Command {
    Command::new(std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into()))
}

fn host_triple() -> Result<String, String> {
    let output = rustc().arg("-vV").output().map_err(|e| format!("running rustc -vV: {e}"))?;
    String::from_utf8_lossy(&output.stdout)
        .lines()
        .find_map(|l| l.strip_prefix("host: ").map(str::to_string))
        .ok_or_else(|| "rustc -vV did not name the host".into())
}

/// Whether the toolchain has the target's standard library (what `rustup
/// target add` installs).
fn std_installed(triple: &str) -> bool {
    let Ok(output) = rustc().args(["--print", "target-libdir", "--target", triple]).output() else {
        return false;
    };
    let dir = PathBuf::from(String::from_utf8_lossy(&output.stdout).trim());
    std::fs::read_dir(dir)
        .map(|entries| entries.flatten().any(|e| e.file_name().to_string_lossy().starts_with("libstd-")))
        .unwrap_or(false)
}
