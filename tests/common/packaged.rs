//! The packaged FMUs that the importer tests read, `target/fmu/<model>.fmu` as
//! `cargo xtask fmu` writes them. Std only, so that both the root tests and the
//! fmi-probe crate include it (`#[path]`) without linking the FMUs' libraries.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::SystemTime;

/// What `cargo xtask fmu` builds the archives from, relative to the project root.
const SOURCES: &[&str] =
    &["Cargo.toml", "Cargo.lock", "build.rs", "src", "modelDescription", "fmi2", "engine_ecu", "xtask"];

/// The latest modification time of `path` or of any file under it (build
/// output and hidden directories left out); `None` if there is none.
fn newest(path: &Path) -> Option<SystemTime> {
    let meta = std::fs::metadata(path).ok()?;
    if !meta.is_dir() {
        return meta.modified().ok();
    }
    std::fs::read_dir(path)
        .ok()?
        .flatten()
        .filter(|entry| {
            let name = entry.file_name();
            let name = name.to_string_lossy();
            !name.starts_with('.') && name != "target" && name != "__pycache__"
        })
        .filter_map(|entry| newest(&entry.path()))
        .max()
}

/// The archives of `models` (model identifiers) built from the current
/// sources. `cargo xtask fmu` runs only when an archive is missing or older
/// than a file it is built from: after the build stage the tests read the
/// archives it wrote, and after an edit never a stale one. (Running it anyway
/// is not free: it builds the driveline library without the tests' features,
/// which the next test build then rebuilds.)
pub fn fmus(root: &Path, models: &[&str]) -> Vec<PathBuf> {
    let paths: Vec<PathBuf> = models.iter().map(|id| root.join("target/fmu").join(format!("{id}.fmu"))).collect();
    let sources = SOURCES.iter().filter_map(|s| newest(&root.join(s))).max();
    let up_to_date = paths.iter().all(|path| {
        let packaged = std::fs::metadata(path).and_then(|m| m.modified()).ok();
        matches!((packaged, sources), (Some(packaged), Some(sources)) if packaged > sources)
    });
    if !up_to_date {
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let status =
            Command::new(cargo).current_dir(root).args(["xtask", "fmu"]).status().expect("running `cargo xtask fmu`");
        assert!(status.success(), "`cargo xtask fmu` failed with {status}");
    }
    for path in &paths {
        assert!(path.is_file(), "`cargo xtask fmu` did not write {}", path.display());
    }
    paths
}
