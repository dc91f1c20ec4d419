//! The project's archives (`.fmu`, `.ssp`) as zip files: every entry deflated,
//! dated at the zip epoch and readable by all, so the same contents always give
//! the same bytes.

use std::io::Write;
use std::path::Path;

use zip::write::SimpleFileOptions;

/// Writes `entries` (name in the archive, contents), in their order, to `out`.
pub fn write(out: &Path, entries: &[(String, Vec<u8>)]) -> Result<(), String> {
    let file = std::fs::File::create(out).map_err(|e| format!("creating {}: {e}", out.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let opts = SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::default())
        .unix_permissions(0o644);
    for (name, bytes) in entries {
        zip.start_file(name.as_str(), opts).map_err(|e| format!("zip {name}: {e}"))?;
        zip.write_all(bytes).map_err(|e| format!("zip {name}: {e}"))?;
    }
    zip.finish().map_err(|e| format!("finishing {}: {e}", out.display()))?;
    Ok(())
}
