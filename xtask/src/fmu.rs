//! `cargo xtask fmu [--target TRIPLE...]`: release builds, then
//! `target/fmu/DrivelineClunk.fmu` and `target/fmu/EngineEcu.fmu`, each with
//! one binary per target (see `platform` for the folders): by default the
//! shipped ones, linux64 and win64. The main job and the benchmarks package
//! this machine's binary alone, into `target/fmu/host/`.
//!
//! Each FMU's model description and documentation page come from its own
//! crate (its `<lib>_files` binary target, which builds none of the crate's
//! dev-dependencies), so this task links no model's exports.
//! The archives are reproducible: fixed entry order, fixed timestamps
//! (1980-01-01, the zip epoch) and fixed permissions.
//!
//! Both FMUs also have an FMI 3.0 edition, `target/fmu/fmi3/DrivelineClunk.fmu`
//! and `target/fmu/fmi3/EngineEcu.fmu`: the same binaries (each library
//! exports the `fmi2*` and the `fmi3*` functions), in the FMI 3.0 platform
//! folders, with its 3.0 model description and the icon in `terminalsAndIcons/`.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::binaries::{self, Platforms};
use crate::{platform, toolchain};

/// An FMU this project builds: its crate, and the names it goes by.
pub struct FmuCrate {
    pub package: &'static str,
    /// The crate's library name (the built file is named after it).
    pub lib_name: &'static str,
    pub model_identifier: &'static str,
    /// The crate's folder, relative to the project root.
    pub dir: &'static str,
}

pub const DRIVELINE: FmuCrate =
    FmuCrate { package: "driveline-clunk", lib_name: "driveline_clunk", model_identifier: "DrivelineClunk", dir: "." };
pub const ENGINE_ECU: FmuCrate =
    FmuCrate { package: "engine-ecu", lib_name: "engine_ecu", model_identifier: "EngineEcu", dir: "engine_ecu" };
pub const ALL: [&FmuCrate; 2] = [&DRIVELINE, &ENGINE_ECU];
/// The FMUs with an FMI 3.0 edition: their `<lib>_files` also write
/// `fmi3/modelDescription.xml`.
pub const FMI3_EDITIONS: [&FmuCrate; 2] = [&DRIVELINE, &ENGINE_ECU];

pub fn project_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("xtask lives in the project").to_path_buf()
}

impl FmuCrate {
    /// Where the archive goes: `target/fmu/`, or `target/fmu/host/` when it
    /// holds this machine's binary alone.
    pub fn fmu_path(&self, platforms: Platforms) -> PathBuf {
        let dir = match platforms {
            Platforms::HostOnly => "target/fmu/host",
            Platforms::Shipped | Platforms::Named(_) => "target/fmu",
        };
        project_root().join(dir).join(format!("{}.fmu", self.model_identifier))
    }

    /// Where the FMI 3.0 edition goes: `fmi3/` beside the FMI 2.0 archive.
    pub fn fmi3_path(&self, platforms: Platforms) -> PathBuf {
        let two = self.fmu_path(platforms);
        two.parent().expect("has a parent").join("fmi3").join(two.file_name().expect("has a name"))
    }

    fn has_fmi3_edition(&self) -> bool {
        FMI3_EDITIONS.iter().any(|f| f.package == self.package)
    }
}

pub fn run(args: &[String]) -> Result<(), String> {
    let targets = platform::parse_target_args(args)?;
    let platforms = if targets.is_empty() { Platforms::Shipped } else { Platforms::Named(&targets) };
    if targets.is_empty() {
        ensure_toolchains()?;
    }
    for fmu in ALL {
        for path in package(fmu, platforms)? {
            println!("wrote {}", path.display());
        }
    }
    Ok(())
}

/// Builds DrivelineClunk for this machine and packages it into
/// `target/fmu/host/`; returns the .fmu path.
pub fn build() -> Result<PathBuf, String> {
    Ok(package(&DRIVELINE, Platforms::HostOnly)?.remove(0))
}

/// Installs the shipped binaries' tool chains (`cargo xtask toolchain`) when
/// one is missing: the Debian packages need root, else that step fails with
/// the command to run.
fn ensure_toolchains() -> Result<(), String> {
    let root = project_root();
    if toolchain::find(&root).is_ok() && toolchain::find_windows().is_ok() {
        return Ok(());
    }
    println!("a tool chain of the shipped binaries is missing: installing it (cargo xtask toolchain)");
    toolchain::install(&root)
}

/// Builds both FMUs for the shipped platforms; returns their paths (DrivelineClunk, EngineEcu).
pub fn build_all() -> Result<(PathBuf, PathBuf), String> {
    ensure_toolchains()?;
    Ok((package(&DRIVELINE, Platforms::Shipped)?.remove(0), package(&ENGINE_ECU, Platforms::Shipped)?.remove(0)))
}

/// The model descriptions (FMI 2.0, and 3.0 for an FMU with that edition)
/// and the documentation page, written by the crate itself.
struct GeneratedFiles {
    model_description: Vec<u8>,
    model_description_fmi3: Option<Vec<u8>>,
    documentation: Vec<u8>,
}

fn generated_files(fmu: &FmuCrate) -> Result<GeneratedFiles, String> {
    let root = project_root();
    let dir = root.join("target/fmu/generated").join(fmu.model_identifier);
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let writer = format!("{}_files", fmu.lib_name);
    let status = Command::new(cargo)
        .current_dir(&root)
        // In release, as this task itself is built: the dependencies are built once.
        .args(["run", "--release", "--quiet", "--package", fmu.package, "--bin", &writer, "--"])
        .arg(&dir)
        .status()
        .map_err(|e| format!("running {writer} of {}: {e}", fmu.package))?;
    if !status.success() {
        return Err(format!("{writer} of {} failed", fmu.package));
    }
    let read = |name: &str| {
        std::fs::read(dir.join(name)).map_err(|e| format!("reading {name} of {}: {e}", fmu.model_identifier))
    };
    Ok(GeneratedFiles {
        model_description: read("modelDescription.xml")?,
        model_description_fmi3: if fmu.has_fmi3_edition() { Some(read("fmi3/modelDescription.xml")?) } else { None },
        documentation: read("documentation/index.html")?,
    })
}

/// Builds the shared library for each platform into one .fmu, and into its
/// FMI 3.0 edition if it has one; returns the paths written, FMI 2.0 first.
fn package(fmu: &FmuCrate, platforms: Platforms) -> Result<Vec<PathBuf>, String> {
    let root = project_root();
    let binaries = binaries::build(&root, fmu.package, fmu.lib_name, fmu.model_identifier, platforms)?;
    let files = generated_files(fmu)?;
    // The icon importers show, rendered from the crate's modelDescription/model.svg.
    let icon = std::fs::read(root.join(fmu.dir).join("modelDescription/model.png")).ok();
    let mut entries: Vec<(String, Vec<u8>)> = vec![("modelDescription.xml".into(), files.model_description)];
    entries.extend(icon.clone().map(|png| ("model.png".to_string(), png)));
    entries.extend(binaries.iter().map(|b| (b.fmu_path.clone(), b.bytes.clone())));
    entries.push(("documentation/index.html".into(), files.documentation.clone()));
    let mut written = vec![write_archive(&fmu.fmu_path(platforms), entries)?];
    if let Some(model_description) = files.model_description_fmi3 {
        let mut entries: Vec<(String, Vec<u8>)> = vec![("modelDescription.xml".into(), model_description)];
        // FMI 3.0 keeps the icon in terminalsAndIcons/ (section 2.5.1).
        entries.extend(icon.map(|png| ("terminalsAndIcons/icon.png".to_string(), png)));
        entries.extend(binaries.into_iter().map(|b| (b.fmi3_path, b.bytes)));
        entries.push(("documentation/index.html".into(), files.documentation));
        written.push(write_archive(&fmu.fmi3_path(platforms), entries)?);
    }
    Ok(written)
}

/// Writes the entries, in order, into a reproducible archive at `out`.
fn write_archive(out: &Path, entries: Vec<(String, Vec<u8>)>) -> Result<PathBuf, String> {
    std::fs::create_dir_all(out.parent().expect("has a parent")).map_err(|e| e.to_string())?;
    crate::archive::write(out, &entries)?;
    Ok(out.to_path_buf())
}
