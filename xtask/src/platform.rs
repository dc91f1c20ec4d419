//! Where an FMU's shared library goes for each Rust target, and what a build for
//! a target needs. Pure layout logic, for any package and library name.
//!
//! FMI 2.0 names six binary folders: win32, win64, linux32, linux64, darwin32,
//! darwin64. 64-bit ARM Linux has none; it goes to `aarch64-linux`, the FMI 3.0
//! platform tuple, because `linux64` already holds the x86-64 binary and one
//! folder cannot hold two architectures. Both macOS architectures map to
//! darwin64, the only macOS folder FMI 2.0 has and the one importers on Apple
//! silicon read, so only one of them can go into an FMU.

use std::collections::BTreeMap;

/// The binaries an FMU ships, what `cargo xtask fmu` builds when no target is
/// named: x86-64 Linux (glibc 2.17 on) and 64-bit Windows (10 on, the floor of
/// Rust's standard library for the target).
pub const SHIPPED: [&str; 2] = ["x86_64-unknown-linux-gnu", "x86_64-pc-windows-gnu"];
/// The target whose standard library a Linux machine builds from Debian's
/// sources when rustup has none (see `toolchain`).
pub const WINDOWS_BUILD_STD_TRIPLE: &str = "x86_64-pc-windows-gnu";

/// The oldest glibc the Linux binaries support: manylinux2014 (RHEL 7, Ubuntu 14.04, Debian 8).
pub const GLIBC_FLOOR: (u32, u32) = (2, 17);

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Os {
    Linux,
    Windows,
    Darwin,
}

/// How a build on another machine gets a linker for the target.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CrossLinker {
    /// zig links it (through cargo-zigbuild), or a GCC cross compiler from
    /// the named Debian package.
    ZigOrGcc { debian_package: &'static str, program: &'static str },
    /// Only the platform's own tools link it.
    OnlyOn(&'static str),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Target {
    pub triple: &'static str,
    /// The folder under `binaries/` in the FMU.
    pub folder: &'static str,
    pub os: Os,
    pub cross_linker: CrossLinker,
}

const fn zig_or_gcc(debian_package: &'static str, program: &'static str) -> CrossLinker {
    CrossLinker::ZigOrGcc { debian_package, program }
}

const MACOS_LINKER: CrossLinker = CrossLinker::OnlyOn("macOS, with the Xcode command line tools");
const MSVC_LINKER: CrossLinker = CrossLinker::OnlyOn("Windows, with the Visual Studio C++ build tools");

pub const TARGETS: &[Target] = &[
    Target {
        triple: "x86_64-unknown-linux-gnu",
        folder: "linux64",
        os: Os::Linux,
        cross_linker: zig_or_gcc("gcc-x86-64-linux-gnu", "x86_64-linux-gnu-gcc"),
    },
    Target {
        triple: "i686-unknown-linux-gnu",
        folder: "linux32",
        os: Os::Linux,
        cross_linker: zig_or_gcc("gcc-i686-linux-gnu", "i686-linux-gnu-gcc"),
    },
    Target {
        triple: "aarch64-unknown-linux-gnu",
        folder: "aarch64-linux",
        os: Os::Linux,
        cross_linker: zig_or_gcc("gcc-aarch64-linux-gnu", "aarch64-linux-gnu-gcc"),
    },
    Target {
        triple: "x86_64-pc-windows-gnu",
        folder: "win64",
        os: Os::Windows,
        cross_linker: zig_or_gcc("gcc-mingw-w64-x86-64", "x86_64-w64-mingw32-gcc"),
    },
    Target {
        triple: "i686-pc-windows-gnu",
        folder: "win32",
        os: Os::Windows,
        cross_linker: zig_or_gcc("gcc-mingw-w64-i686", "i686-w64-mingw32-gcc"),
    },
    Target { triple: "x86_64-pc-windows-msvc", folder: "win64", os: Os::Windows, cross_linker: MSVC_LINKER },
    Target { triple: "i686-pc-windows-msvc", folder: "win32", os: Os::Windows, cross_linker: MSVC_LINKER },
    Target { triple: "x86_64-apple-darwin", folder: "darwin64", os: Os::Darwin, cross_linker: MACOS_LINKER },
    Target { triple: "aarch64-apple-darwin", folder: "darwin64", os: Os::Darwin, cross_linker: MACOS_LINKER },
];

impl Target {
    pub fn from_triple(triple: &str) -> Result<Target, String> {
        TARGETS.iter().find(|t| t.triple == triple).copied().ok_or_else(|| {
            let known: Vec<String> =
                TARGETS.iter().map(|t| format!("  {:<27} binaries/{}", t.triple, t.folder)).collect();
            format!(
                "no FMI binary folder is defined for target `{triple}`; the targets an FMU can hold:\n{}",
                known.join("\n")
            )
        })
    }

    /// The file name cargo gives the shared library of `lib_name` (`[lib] name`).
    pub fn cargo_library_file(&self, lib_name: &str) -> String {
        match self.os {
            Os::Linux => format!("lib{lib_name}.so"),
            Os::Windows => format!("{lib_name}.dll"),
            Os::Darwin => format!("lib{lib_name}.dylib"),
        }
    }

    /// The path of the shared library inside the FMU: the model identifier plus
    /// the platform's extension, no `lib` prefix (FMI 2.0, section 2.3).
    pub fn fmu_library_path(&self, model_identifier: &str) -> String {
        let extension = match self.os {
            Os::Linux => "so",
            Os::Windows => "dll",
            Os::Darwin => "dylib",
        };
        format!("binaries/{}/{model_identifier}.{extension}", self.folder)
    }

    /// The path of the shared library inside an FMI 3.0 FMU: the platform tuple
    /// `<arch>-<os>` of FMI 3.0 (section 2.5.1.1) names the folder.
    pub fn fmi3_library_path(&self, model_identifier: &str) -> String {
        let arch = match self.triple.split('-').next().unwrap_or_default() {
            "i686" => "x86",
            other => other,
        };
        let (os, extension) = match self.os {
            Os::Linux => ("linux", "so"),
            Os::Windows => ("windows", "dll"),
            Os::Darwin => ("darwin", "dylib"),
        };
        format!("binaries/{arch}-{os}/{model_identifier}.{extension}")
    }

    /// The `--target` that cargo-zigbuild gets: Linux targets carry the glibc floor.
    pub fn zigbuild_target(&self) -> String {
        match self.os {
            Os::Linux => format!("{}.{}.{}", self.triple, GLIBC_FLOOR.0, GLIBC_FLOOR.1),
            _ => self.triple.to_string(),
        }
    }

    pub fn zig_can_link(&self) -> bool {
        matches!(self.cross_linker, CrossLinker::ZigOrGcc { .. })
    }

    /// What a build of this target on `host` needs besides its standard library;
    /// `zig_ready` when cargo-zigbuild and zig are installed.
    pub fn linker_hint(&self, host: &str, zig_ready: bool) -> Option<String> {
        if self.triple == host {
            return None;
        }
        Some(match self.cross_linker {
            CrossLinker::ZigOrGcc { .. } if zig_ready => {
                format!("a linker for {}: zig is installed here and links it", self.triple)
            }
            CrossLinker::ZigOrGcc { debian_package, program } => {
                let variable = format!("CARGO_TARGET_{}_LINKER", self.triple.to_uppercase().replace('-', "_"));
                format!(
                    "a linker for {}: zig through cargo-zigbuild (`cargo xtask toolchain` installs both), \
                     or a GCC cross compiler (Debian: `apt-get install {debian_package}`, then `export {variable}={program}`)",
                    self.triple
                )
            }
            CrossLinker::OnlyOn(place) => format!("a linker for {}: build it on {place}", self.triple),
        })
    }
}

/// The targets named by `--target` options: `--target A B`, `--target A,B` and
/// repeated `--target` all add up, in order, without duplicates.
pub fn parse_target_args(args: &[String]) -> Result<Vec<String>, String> {
    let mut triples: Vec<String> = Vec::new();
    let mut after_target = false;
    for arg in args {
        if arg == "--target" {
            after_target = true;
            continue;
        }
        let value = match arg.strip_prefix("--target=") {
            Some(v) => v,
            None if after_target && !arg.starts_with('-') => arg.as_str(),
            None => return Err(format!("unknown argument `{arg}`; usage: cargo xtask fmu [--target TRIPLE...]")),
        };
        for triple in value.split(',').map(str::trim).filter(|t| !t.is_empty()) {
            if !triples.iter().any(|t| t == triple) {
                triples.push(triple.to_string());
            }
        }
    }
    if after_target && triples.is_empty() {
        return Err("`--target` needs at least one target triple, e.g. --target x86_64-unknown-linux-gnu".into());
    }
    Ok(triples)
}

/// The targets for the given triples (the host's alone when none is given),
/// rejecting unknown triples and two targets that share one binary folder.
pub fn resolve_targets(triples: &[String], host: &str) -> Result<Vec<Target>, String> {
    let wanted: Vec<&str> = if triples.is_empty() { vec![host] } else { triples.iter().map(String::as_str).collect() };
    let mut by_folder: BTreeMap<&str, Target> = BTreeMap::new();
    let mut targets = Vec::new();
    for triple in wanted {
        let target = Target::from_triple(triple)?;
        if let Some(other) = by_folder.insert(target.folder, target) {
            return Err(format!(
                "{} and {} both go to binaries/{}/, which holds one binary: give only one of them",
                other.triple, target.triple, target.folder
            ));
        }
        targets.push(target);
    }
    Ok(targets)
}

/// The message for targets whose Rust standard library is not installed.
pub fn missing_std_message(missing: &[Target], host: &str, zig_ready: bool) -> String {
    let triples: Vec<&str> = missing.iter().map(|t| t.triple).collect();
    let mut message = format!(
        "cannot build for {}: the Rust standard library for {} is not installed, so no FMU was written.\n\
         Add it with:\n    rustup target add {}",
        triples.join(", "),
        if missing.len() == 1 { "this target" } else { "these targets" },
        triples.join(" "),
    );
    let hints: Vec<String> = missing.iter().filter_map(|t| t.linker_hint(host, zig_ready)).collect();
    if !hints.is_empty() {
        message.push_str("\nA build on this machine also needs ");
        message.push_str(&hints.join(";\nand "));
        message.push('.');
    }
    message
}

/// Whether a build's error output says the target's standard library is missing.
pub fn reports_missing_std(stderr: &str) -> bool {
    stderr.contains("can't find crate for `std`") || stderr.contains("can't find crate for `core`")
}

#[cfg(test)]
mod tests {
    use super::*;

    const HOST: &str = "x86_64-unknown-linux-gnu";

    fn args(list: &[&str]) -> Vec<String> {
        list.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn each_target_has_its_folder_and_library_names() {
        // (triple, cargo's file for lib `driveline_clunk`, the path in the FMU)
        let expected = [
            ("x86_64-unknown-linux-gnu", "libdriveline_clunk.so", "binaries/linux64/DrivelineClunk.so"),
            ("i686-unknown-linux-gnu", "libdriveline_clunk.so", "binaries/linux32/DrivelineClunk.so"),
            ("aarch64-unknown-linux-gnu", "libdriveline_clunk.so", "binaries/aarch64-linux/DrivelineClunk.so"),
            ("x86_64-pc-windows-gnu", "driveline_clunk.dll", "binaries/win64/DrivelineClunk.dll"),
            ("x86_64-pc-windows-msvc", "driveline_clunk.dll", "binaries/win64/DrivelineClunk.dll"),
            ("i686-pc-windows-msvc", "driveline_clunk.dll", "binaries/win32/DrivelineClunk.dll"),
            ("x86_64-apple-darwin", "libdriveline_clunk.dylib", "binaries/darwin64/DrivelineClunk.dylib"),
            ("aarch64-apple-darwin", "libdriveline_clunk.dylib", "binaries/darwin64/DrivelineClunk.dylib"),
        ];
        for (triple, cargo_file, fmu_path) in expected {
            let target = Target::from_triple(triple).unwrap();
            assert_eq!(target.cargo_library_file("driveline_clunk"), cargo_file, "{triple}");
            assert_eq!(target.fmu_library_path("DrivelineClunk"), fmu_path, "{triple}");
        }
        let ecu = Target::from_triple("x86_64-pc-windows-gnu").unwrap();
        assert_eq!(ecu.cargo_library_file("engine_ecu"), "engine_ecu.dll");
        assert_eq!(ecu.fmi3_library_path("EngineEcu"), "binaries/x86_64-windows/EngineEcu.dll");
        assert_eq!(ecu.fmu_library_path("EngineEcu"), "binaries/win64/EngineEcu.dll");
    }

    #[test]
    fn each_target_has_its_fmi3_platform_tuple() {
        let expected = [
            ("x86_64-unknown-linux-gnu", "binaries/x86_64-linux/DrivelineClunk.so"),
            ("i686-unknown-linux-gnu", "binaries/x86-linux/DrivelineClunk.so"),
            ("aarch64-unknown-linux-gnu", "binaries/aarch64-linux/DrivelineClunk.so"),
            ("x86_64-pc-windows-gnu", "binaries/x86_64-windows/DrivelineClunk.dll"),
            ("i686-pc-windows-msvc", "binaries/x86-windows/DrivelineClunk.dll"),
            ("x86_64-apple-darwin", "binaries/x86_64-darwin/DrivelineClunk.dylib"),
            ("aarch64-apple-darwin", "binaries/aarch64-darwin/DrivelineClunk.dylib"),
        ];
        for (triple, fmu_path) in expected {
            assert_eq!(Target::from_triple(triple).unwrap().fmi3_library_path("DrivelineClunk"), fmu_path, "{triple}");
        }
    }

    #[test]
    fn the_shipped_binaries_are_linux64_and_win64() {
        let shipped: Vec<String> = SHIPPED.iter().map(|t| t.to_string()).collect();
        let targets = resolve_targets(&shipped, HOST).unwrap();
        assert_eq!(targets.iter().map(|t| t.folder).collect::<Vec<_>>(), ["linux64", "win64"]);
        assert!(targets.iter().any(|t| t.triple == WINDOWS_BUILD_STD_TRIPLE));
    }

    #[test]
    fn every_triple_is_listed_once() {
        for (i, a) in TARGETS.iter().enumerate() {
            assert!(TARGETS[i + 1..].iter().all(|b| b.triple != a.triple), "{} twice", a.triple);
        }
    }

    #[test]
    fn linux_targets_are_built_for_the_glibc_floor() {
        assert_eq!(Target::from_triple(HOST).unwrap().zigbuild_target(), "x86_64-unknown-linux-gnu.2.17");
        assert_eq!(
            Target::from_triple("aarch64-unknown-linux-gnu").unwrap().zigbuild_target(),
            "aarch64-unknown-linux-gnu.2.17"
        );
        assert_eq!(Target::from_triple("x86_64-pc-windows-gnu").unwrap().zigbuild_target(), "x86_64-pc-windows-gnu");
        assert!(!Target::from_triple("x86_64-apple-darwin").unwrap().zig_can_link());
    }

    #[test]
    fn unknown_triples_are_refused_with_the_known_ones_listed() {
        for triple in ["x86_64-unknown-linux-musl", "riscv64gc-unknown-linux-gnu", "linux64", ""] {
            let error = Target::from_triple(triple).unwrap_err();
            assert!(error.contains(&format!("`{triple}`")), "{error}");
            assert!(error.contains("x86_64-pc-windows-gnu") && error.contains("binaries/aarch64-linux"), "{error}");
        }
    }

    #[test]
    fn the_host_is_the_default_and_folders_cannot_be_shared() {
        let host_only = resolve_targets(&[], HOST).unwrap();
        assert_eq!(host_only.iter().map(|t| t.folder).collect::<Vec<_>>(), ["linux64"]);

        let three = resolve_targets(&args(&["x86_64-pc-windows-gnu", HOST, "aarch64-apple-darwin"]), HOST).unwrap();
        assert_eq!(three.iter().map(|t| t.folder).collect::<Vec<_>>(), ["win64", "linux64", "darwin64"]);

        let error = resolve_targets(&args(&["x86_64-apple-darwin", "aarch64-apple-darwin"]), HOST).unwrap_err();
        assert!(error.contains("binaries/darwin64/") && error.contains("x86_64-apple-darwin"), "{error}");
        let error = resolve_targets(&args(&["x86_64-pc-windows-gnu", "x86_64-pc-windows-msvc"]), HOST).unwrap_err();
        assert!(error.contains("binaries/win64/"), "{error}");
        assert!(
            resolve_targets(&args(&[HOST, "sparc-sun-solaris"]), HOST).unwrap_err().contains("`sparc-sun-solaris`")
        );
    }

    #[test]
    fn target_options_add_up() {
        assert_eq!(parse_target_args(&[]).unwrap(), Vec::<String>::new());
        assert_eq!(
            parse_target_args(&args(&["--target", "a", "b", "--target=c,a", "--target", "d"])).unwrap(),
            args(&["a", "b", "c", "d"])
        );
        assert!(parse_target_args(&args(&["--target"])).unwrap_err().contains("at least one"));
        assert!(parse_target_args(&args(&["x86_64-unknown-linux-gnu"])).unwrap_err().contains("unknown argument"));
        assert!(parse_target_args(&args(&["--target", "a", "--release"])).unwrap_err().contains("`--release`"));
    }

    #[test]
    fn a_missing_standard_library_says_how_to_add_it_and_which_linker_is_needed() {
        let windows = Target::from_triple("x86_64-pc-windows-gnu").unwrap();
        let message = missing_std_message(&[windows], HOST, false);
        assert!(message.contains("rustup target add x86_64-pc-windows-gnu"), "{message}");
        assert!(message.contains("no FMU was written"), "{message}");
        assert!(message.contains("cargo xtask toolchain"), "{message}");
        assert!(message.contains("apt-get install gcc-mingw-w64-x86-64"), "{message}");
        assert!(message.contains("CARGO_TARGET_X86_64_PC_WINDOWS_GNU_LINKER=x86_64-w64-mingw32-gcc"), "{message}");
        let message = missing_std_message(&[windows], HOST, true);
        assert!(message.contains("zig is installed here and links it") && !message.contains("apt-get"), "{message}");

        let mac = Target::from_triple("aarch64-apple-darwin").unwrap();
        let arm = Target::from_triple("aarch64-unknown-linux-gnu").unwrap();
        let message = missing_std_message(&[mac, arm], HOST, false);
        assert!(message.contains("rustup target add aarch64-apple-darwin aarch64-unknown-linux-gnu"), "{message}");
        assert!(message.contains("build it on macOS"), "{message}");
        assert!(message.contains("gcc-aarch64-linux-gnu"), "{message}");

        // On its own machine a target needs no cross linker.
        let native = Target::from_triple(HOST).unwrap();
        let message = missing_std_message(&[native], HOST, false);
        assert!(
            message.contains("rustup target add x86_64-unknown-linux-gnu") && !message.contains("linker"),
            "{message}"
        );
    }

    #[test]
    fn a_build_that_lacks_std_is_recognised() {
        assert!(reports_missing_std(
            "error[E0463]: can't find crate for `std`\n  = note: the `x86_64-pc-windows-gnu` target may not be installed"
        ));
        assert!(!reports_missing_std("error: linking with `cc` failed: exit status: 1"));
    }
}
