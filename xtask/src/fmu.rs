//! `cargo xtask fmu`: release build, then `target/fmu/DrivelineClunk.fmu`.
//!
//! The archive is reproducible: fixed entry order, fixed timestamps
//! (1980-01-01, the zip epoch) and fixed permissions.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use driveline_clunk::fmu::{self, MODEL_IDENTIFIER};
use zip::write::SimpleFileOptions;

pub fn project_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("xtask lives in the project").to_path_buf()
}

pub fn fmu_path() -> PathBuf {
    project_root().join("target/fmu").join(format!("{MODEL_IDENTIFIER}.fmu"))
}

pub fn run(_args: &[String]) -> Result<(), String> {
    let path = build()?;
    println!("wrote {}", path.display());
    Ok(())
}

/// Builds the shared library in release and packages it; returns the .fmu path.
pub fn build() -> Result<PathBuf, String> {
    let root = project_root();
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let status = Command::new(cargo)
        .current_dir(&root)
        .args(["build", "--release", "--lib", "--package", "clunk-fmu"])
        .status()
        .map_err(|e| format!("running cargo build: {e}"))?;
    if !status.success() {
        return Err("cargo build --release of the FMU library failed".into());
    }
    let so = root.join("target/release/libdriveline_clunk.so");
    let binary = std::fs::read(&so).map_err(|e| format!("reading {}: {e}", so.display()))?;
    let out = fmu_path();
    std::fs::create_dir_all(out.parent().expect("has a parent")).map_err(|e| e.to_string())?;
    let file = std::fs::File::create(&out).map_err(|e| format!("creating {}: {e}", out.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let opts = SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::default())
        .unix_permissions(0o644);
    let entries: [(String, Vec<u8>); 3] = [
        ("modelDescription.xml".into(), fmu::model_description_xml().into_bytes()),
        (format!("binaries/linux64/{MODEL_IDENTIFIER}.so"), binary),
        ("documentation/index.html".into(), fmu::documentation_html().into_bytes()),
    ];
    for (name, bytes) in entries {
        zip.start_file(name.as_str(), opts).map_err(|e| format!("zip {name}: {e}"))?;
        zip.write_all(&bytes).map_err(|e| format!("zip {name}: {e}"))?;
    }
    zip.finish().map_err(|e| format!("finishing {}: {e}", out.display()))?;
    Ok(out)
}
