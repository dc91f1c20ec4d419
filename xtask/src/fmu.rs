//! `cargo xtask fmu [--target TRIPLE...]`: release build, then `target/fmu/DrivelineClunk.fmu`
//! with one binary per target (see `platform` for the folders).
//!
//! The archive is reproducible: fixed entry order, fixed timestamps
//! (1980-01-01, the zip epoch) and fixed permissions.

use std::io::Write;
use std::path::{Path, PathBuf};

use driveline_clunk::fmu::{self, MODEL_IDENTIFIER};
use zip::write::SimpleFileOptions;

use crate::{binaries, platform};

/// The icon importers show for the FMU (rendered from `modelDescription/model.svg`).
const MODEL_ICON: &[u8] = include_bytes!("../../modelDescription/model.png");

pub fn project_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("xtask lives in the project").to_path_buf()
}

pub fn fmu_path() -> PathBuf {
    project_root().join("target/fmu").join(format!("{MODEL_IDENTIFIER}.fmu"))
}

pub fn run(args: &[String]) -> Result<(), String> {
    let path = build_for(&platform::parse_target_args(args)?)?;
    println!("wrote {}", path.display());
    Ok(())
}

/// Builds the shared library in release for this machine and packages it; returns the .fmu path.
pub fn build() -> Result<PathBuf, String> {
    build_for(&[])
}

/// Builds the shared library for each target triple (this machine's when none) into one .fmu.
pub fn build_for(targets: &[String]) -> Result<PathBuf, String> {
    let root = project_root();
    let binaries = binaries::build(&root, "clunk-fmu", "driveline_clunk", MODEL_IDENTIFIER, targets)?;
    let out = fmu_path();
    std::fs::create_dir_all(out.parent().expect("has a parent")).map_err(|e| e.to_string())?;
    let file = std::fs::File::create(&out).map_err(|e| format!("creating {}: {e}", out.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let opts = SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::default())
        .unix_permissions(0o644);
    let mut entries: Vec<(String, Vec<u8>)> = vec![
        ("modelDescription.xml".into(), fmu::model_description_xml().into_bytes()),
        ("model.png".into(), MODEL_ICON.to_vec()),
    ];
    entries.extend(binaries.into_iter().map(|b| (b.fmu_path, b.bytes)));
    entries.push(("documentation/index.html".into(), fmu::documentation_html().into_bytes()));
    for (name, bytes) in entries {
        zip.start_file(name.as_str(), opts).map_err(|e| format!("zip {name}: {e}"))?;
        zip.write_all(&bytes).map_err(|e| format!("zip {name}: {e}"))?;
    }
    zip.finish().map_err(|e| format!("finishing {}: {e}", out.display()))?;
    Ok(out)
}
