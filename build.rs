//! Derives the FMU's GUID from the sources that define its interface (the
//! variable table and the parameters), so the GUID changes exactly when a
//! model description written by an older build would no longer fit.

use std::fs;

fn fnv1a(seed: u64, bytes: &[u8]) -> u64 {
    let mut h = seed;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn main() {
    let sources = ["modelDescription/variables.rs", "src/model/params.rs"];
    let mut text = Vec::new();
    for s in sources {
        println!("cargo:rerun-if-changed={s}");
        text.extend(fs::read(s).unwrap_or_else(|e| panic!("reading {s}: {e}")));
    }
    text.extend(std::env::var("CARGO_PKG_VERSION").unwrap_or_default().bytes());
    let a = fnv1a(0xcbf2_9ce4_8422_2325, &text);
    let b = fnv1a(0x8422_2325_cbf2_9ce4, &text);
    let guid = format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        a >> 32,
        (a >> 16) & 0xffff,
        a & 0xffff,
        b >> 48,
        b & 0xffff_ffff_ffff
    );
    println!("cargo:rustc-env=DRIVELINE_CLUNK_GUID={guid}");
}
