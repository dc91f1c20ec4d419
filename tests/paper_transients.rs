//! The "paper transients" parameter set (parameterSet = 1): the committed
//! `.ssv` file is the set, the fit file searched the documented ranges, the
//! FMU's selector behaves as documented through the C ABI, and the set meets
//! what it was fitted for on the library simulation (the paper's Tables 3, 4).

#![allow(non_snake_case)]

mod common;

use std::path::Path;

use common::Fmu;
use driveline_clunk::fmu::parameter_values::ssv;
use driveline_clunk::fmu::types::*;
use driveline_clunk::metrics::ImpactNature;
use driveline_clunk::model::parameter_sets::{FITTED, paper_transients};
use driveline_clunk::model::{ParameterSet, Params};
use driveline_clunk::scenarios::{Event, Shape, TorqueEvent};

fn repository_file(path: &str) -> String {
    let full = Path::new(env!("CARGO_MANIFEST_DIR")).join(path);
    std::fs::read_to_string(&full).unwrap_or_else(|e| panic!("reading {}: {e}", full.display()))
}

#[test]
fn the_committed_ssv_file_is_the_set() {
    assert!(
        repository_file("docs/paper/paper_transients.ssv") == ssv(ParameterSet::PaperTransients),
        "docs/paper/paper_transients.ssv is stale: run `cargo xtask ssv`"
    );
}

#[test]
fn the_fit_file_searches_the_documented_ranges() {
    // Lines `"name" = { range = [low, high] }` of the fit file's [parameters].
    let text = repository_file("docs/paper/fit/paper_transients.toml");
    let section = text.split("\n[parameters]\n").nth(1).expect("a [parameters] table");
    let section = section.split("\n[").next().expect("its lines");
    let ranges: Vec<(String, f64, f64)> = section
        .lines()
        .filter(|l| l.starts_with('"'))
        .map(|l| {
            let name = l[1..].split('"').next().expect("a quoted name").to_string();
            let inside = l.split('[').nth(1).and_then(|r| r.split(']').next()).expect("a range");
            let bounds: Vec<f64> = inside.split(',').map(|x| x.trim().parse().expect("a number")).collect();
            (name, bounds[0], bounds[1])
        })
        .collect();
    let documented: Vec<(String, f64, f64)> = FITTED.iter().map(|f| (f.name.to_string(), f.low, f.high)).collect();
    assert_eq!(ranges, documented);
}

// --- the selector through the C ABI ---------------------------------------------------

/// In initialisation mode, where parameters can be both set and read.
fn initialising() -> Fmu {
    let fmu = Fmu::new("paper-set");
    fmu.enter_initialization();
    fmu
}

#[test]
fn the_selector_writes_its_set_and_later_values_override_it() {
    let fmu = initialising();
    let (set, default) = (paper_transients(), Params::default());
    assert_eq!(fmu.get_integer("parameterSet"), 0);
    assert_eq!(fmu.get_real("finalDrive.backlash"), default.final_drive_backlash);
    assert_eq!(fmu.set_integer("parameterSet", 1), fmi2OK);
    assert_eq!(fmu.get_integer("parameterSet"), 1);
    assert_eq!(fmu.get_real("finalDrive.backlash"), set.final_drive_backlash);
    assert_eq!(fmu.get_real("damping.contactRatio"), set.contact_damping_ratio);
    // Not a fitted value: untouched.
    assert_eq!(fmu.get_real("clutch.phi11"), default.clutch_phi11);
    assert_eq!(fmu.set_real("clutch.k11", 5.0), fmi2OK);
    assert_eq!(fmu.get_real("clutch.k11"), 5.0);
    // Out of its declared range: refused, nothing changes.
    assert_eq!(fmu.set_integer("parameterSet", 2), fmi2Error);
    assert_eq!((fmu.get_integer("parameterSet"), fmu.get_real("clutch.k11")), (1, 5.0));

    // A state saved now and restored into an instance with the defaults brings
    // back the set and the override made after it.
    let bytes = fmu.serialized();
    let other = initialising();
    other.restore(&bytes);
    assert_eq!((other.get_integer("parameterSet"), other.get_real("clutch.k11")), (1, 5.0));
    assert_eq!(other.get_real("finalDrive.stiffness"), set.final_drive_stiffness);

    // Selecting the defaults again restores every fitted value.
    assert_eq!(fmu.set_integer("parameterSet", 0), fmi2OK);
    assert_eq!(
        (fmu.get_real("clutch.k11"), fmu.get_real("finalDrive.backlash")),
        (default.clutch_k11, default.final_drive_backlash)
    );
}

// --- what the set was fitted for -----------------------------------------------------

/// Paper Tables 3 and 4: Q1 [rpm], Q2 [rad/s²], Q3 [N·m], Q4 for tip-in and
/// tip-out with torque shapes A, B, C.
const PAPER: [(Event, Shape, [f64; 3], ImpactNature); 6] = [
    (Event::TipIn, Shape::Step, [65.0, 9750.0, 194.0], ImpactNature::DoubleMany),
    (Event::TipIn, Shape::Ramp, [60.0, 9100.0, 176.0], ImpactNature::DoubleMany),
    (Event::TipIn, Shape::Exponential, [48.0, 7240.0, 122.0], ImpactNature::SingleOnce),
    (Event::TipOut, Shape::Step, [58.0, 8800.0, 166.0], ImpactNature::DoubleMany),
    (Event::TipOut, Shape::Ramp, [47.0, 6920.0, 136.0], ImpactNature::DoubleMany),
    (Event::TipOut, Shape::Exponential, [33.0, 4600.0, 91.0], ImpactNature::None),
];

#[test]
fn the_set_gives_the_paper_s_clunk_magnitudes() {
    // The set's acceptance criteria: Q1-Q3 within ±25 % of the paper for at
    // least 15 of the 18 values, Q4 as in the paper for at least 5 of 6 events.
    // 1 ms communication steps as in the fit (10 µs moves Q1-Q3 by < 1 %).
    let start = 0.1;
    let p = Params { clunk_window_start: start, ..paper_transients() };
    let (mut within, mut q4_as_paper) = (0, 0);
    let mut seen = Vec::new();
    for (event, shape, paper, q4) in PAPER {
        let ev = TorqueEvent::new(event, shape, start);
        let mut sim = ev.simulation(&p);
        let dt: f64 = 1e-3;
        ev.drive(&mut sim, dt, (0.6 / dt).round() as usize, |_| {}).expect("integration succeeds");
        let m = sim.observe().metrics;
        let ratios = [m.q1() / paper[0], m.q2() / paper[1], m.q3() / paper[2]];
        within += ratios.iter().filter(|r| (**r - 1.0).abs() <= 0.25).count();
        q4_as_paper += usize::from(m.q4() == q4);
        seen.push((event, shape, ratios, m.q4().label()));
    }
    assert!(within >= 15 && q4_as_paper >= 5, "{within}/18 within ±25 %, Q4 {q4_as_paper}/6: {seen:?}");
}
