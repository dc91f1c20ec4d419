//! A model's GUID, derived in its build script from the sources that define
//! its interface (the variable table, the parameters, the FMU-state layout),
//! so the GUID changes exactly when a model description written by an older
//! build would no longer fit.

fn fnv1a(seed: u64, bytes: &[u8]) -> u64 {
    let mut h = seed;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The GUID of these bytes, in the registry format `{8-4-4-4-12}`.
pub fn guid_of(bytes: &[u8]) -> String {
    let a = fnv1a(0xcbf2_9ce4_8422_2325, bytes);
    let b = fnv1a(0x8422_2325_cbf2_9ce4, bytes);
    format!("{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}", a >> 32, (a >> 16) & 0xffff, a & 0xffff, b >> 48, b & 0xffff_ffff_ffff)
}

/// For a build script: hashes `sources` (paths relative to the crate) and the
/// crate version, sets the environment variable `variable` for the crate's
/// compilation to the GUID, and reruns when a source changes.
pub fn emit_from_sources(sources: &[&str], variable: &str) {
    let mut text = Vec::new();
    for s in sources {
        println!("cargo:rerun-if-changed={s}");
        text.extend(std::fs::read(s).unwrap_or_else(|e| panic!("reading {s}: {e}")));
    }
    text.extend(std::env::var("CARGO_PKG_VERSION").unwrap_or_default().bytes());
    println!("cargo:rustc-env={variable}={}", guid_of(&text));
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_guid_has_the_registry_format_and_follows_its_bytes() {
        let g = super::guid_of(b"model");
        let groups: Vec<usize> = g.trim_matches(['{', '}']).split('-').map(str::len).collect();
        assert_eq!(groups, [8, 4, 4, 4, 12], "{g}");
        assert_ne!(g, super::guid_of(b"model "));
    }
}
