//! The packaged linux64 binary loads on old Linux and exports the FMI functions
//! alone. Reads `target/fmu/DrivelineClunk.fmu` as `cargo xtask fmu` left it
//! (tests/run-all.sh builds it first) and inspects the binary with binutils,
//! independently of the ELF reader `cargo xtask fmu` reports the same with.

#[path = "common/fmi2_functions.rs"]
mod fmi2_functions;
#[path = "common/fmi3_functions.rs"]
mod fmi3_functions;

use std::collections::BTreeSet;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::Command;

const FMU: &str = "target/fmu/DrivelineClunk.fmu";
const BINARY: &str = "binaries/linux64/DrivelineClunk.so";
/// manylinux2014: RHEL 7, Ubuntu 14.04, Debian 8 and everything newer.
const GLIBC_FLOOR: [u32; 2] = [2, 17];

/// The packaged binary, unpacked to a file of its own for the tools; None
/// (and a note) when no FMU has been built.
struct Unpacked(PathBuf);

impl Unpacked {
    fn from_fmu(test: &str) -> Option<Unpacked> {
        let fmu = Path::new(env!("CARGO_MANIFEST_DIR")).join(FMU);
        if !fmu.is_file() {
            eprintln!("SKIPPED {test}: {} is not built; run `cargo xtask fmu` first", fmu.display());
            return None;
        }
        let archive = std::fs::File::open(&fmu).unwrap_or_else(|e| panic!("{}: {e}", fmu.display()));
        let mut archive = zip::ZipArchive::new(archive).unwrap_or_else(|e| panic!("{}: {e}", fmu.display()));
        let mut entry = archive.by_name(BINARY).unwrap_or_else(|e| panic!("{} has no {BINARY}: {e}", fmu.display()));
        let mut bytes = Vec::new();
        entry.read_to_end(&mut bytes).expect("unpacking the binary");
        let path = std::env::temp_dir().join(format!("clunk-fmu-{}-{test}.so", std::process::id()));
        std::fs::write(&path, bytes).expect("writing the unpacked binary");
        Some(Unpacked(path))
    }

    /// A binutils tool's stdout for this file.
    fn tool(&self, program: &str, args: &[&str]) -> String {
        let output = Command::new(program)
            .args(args)
            .arg(&self.0)
            .output()
            .unwrap_or_else(|e| panic!("running {program} (Debian package binutils): {e}"));
        assert!(output.status.success(), "{program} {args:?}: {}", String::from_utf8_lossy(&output.stderr));
        String::from_utf8(output.stdout).expect("tool output is text")
    }
}

impl Drop for Unpacked {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// `GLIBC_2.2.5` as [2, 2, 5].
fn glibc_version(token: &str) -> Option<Vec<u32>> {
    token.strip_prefix("GLIBC_")?.split('.').map(|n| n.parse().ok()).collect()
}

#[test]
fn no_symbol_needs_a_glibc_newer_than_2_17() {
    let Some(binary) = Unpacked::from_fmu("glibc") else { return };
    // `objdump -T` names each dynamic symbol's version, e.g. `(GLIBC_2.14) memcpy`.
    let mut needed: Vec<(Vec<u32>, String)> = Vec::new();
    for line in binary.tool("objdump", &["-T"]).lines() {
        let tokens: Vec<&str> = line.split_whitespace().collect();
        for (i, token) in tokens.iter().enumerate() {
            if let Some(version) = glibc_version(token.trim_matches(|c| c == '(' || c == ')')) {
                needed.push((version, format!("{} {}", token, tokens.get(i + 1).unwrap_or(&""))));
            }
        }
    }
    // A binary linked to glibc names at least its base version: an empty list
    // means the output was not understood, not that nothing is needed.
    assert!(needed.len() >= 3, "no GLIBC_ versions read from objdump -T");
    let too_new: Vec<&String> =
        needed.iter().filter(|(v, _)| v.as_slice() > GLIBC_FLOOR.as_slice()).map(|(_, s)| s).collect();
    assert!(
        too_new.is_empty(),
        "{BINARY} needs a glibc newer than {}.{}: {too_new:?}\n\
         (was it built without the portable tool chain? `cargo xtask toolchain`, then `cargo xtask fmu`)",
        GLIBC_FLOOR[0],
        GLIBC_FLOOR[1]
    );
}

#[test]
fn the_fmi_functions_are_the_only_exports() {
    let Some(binary) = Unpacked::from_fmu("exports") else { return };
    // Lines like `0000000000055450 T fmi2CancelStep`.
    let exported: BTreeSet<String> = binary
        .tool("nm", &["-D", "--defined-only"])
        .lines()
        .filter_map(|l| l.split_whitespace().last().map(str::to_string))
        .collect();
    // The FMI 3.0 edition is the same binary: both standards' functions, nothing else.
    let standard: BTreeSet<String> =
        fmi2_functions::NAMES.iter().chain(fmi3_functions::NAMES.iter()).map(|s| s.to_string()).collect();
    let extra: Vec<&String> = exported.difference(&standard).collect();
    let missing: Vec<&String> = standard.difference(&exported).collect();
    assert!(extra.is_empty(), "exported besides the FMI 2.0 and 3.0 functions: {extra:?}");
    assert!(missing.is_empty(), "FMI functions not exported: {missing:?}");
}

#[test]
fn the_binary_is_stripped() {
    let Some(binary) = Unpacked::from_fmu("stripped") else { return };
    // Section headers, one per line: `  [ 2] .dynsym   DYNSYM   00000000000002d0 ...`.
    let sections: Vec<String> = binary
        .tool("readelf", &["-S", "-W"])
        .lines()
        .filter_map(|l| l.split_once(']').and_then(|(_, rest)| rest.split_whitespace().next()).map(str::to_string))
        .collect();
    assert!(sections.iter().any(|s| s == ".dynsym"), "no section table read: {sections:?}");
    let kept: Vec<&String> = sections.iter().filter(|s| *s == ".symtab" || s.starts_with(".debug")).collect();
    assert!(kept.is_empty(), "{BINARY} keeps {kept:?}");
}
