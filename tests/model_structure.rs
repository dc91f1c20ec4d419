//! The model structure's dependencies, derived from the code: perturb each
//! input (and, under Model Exchange, each continuous state) and see which
//! outputs and derivatives move. Whatever moves must be declared; a declared
//! input dependency must move somewhere, so a Gauss–Seidel master sees no
//! algebraic loop that is not there. At initialisation, the same for the
//! knowns there: the inputs, the parameters and the start time.

mod common;

use std::collections::{BTreeMap, BTreeSet};

use driveline_clunk::fmu::exports::*;
use driveline_clunk::fmu::types::*;
use driveline_clunk::fmu::variables::{Access, Causality, DERIVATIVES, Dependencies, STATES, V, VARIABLES, VarType};
use driveline_clunk::model::params::REAL_TIME_STEP;

const INPUTS: [&str; 2] = ["engineTorque", "roadDragTorque"];

fn var(name: &str) -> &'static V {
    VARIABLES.iter().find(|v| v.name == name).unwrap_or_else(|| panic!("{name}"))
}

fn declared(name: &str) -> BTreeSet<&'static str> {
    match var(name).dependencies {
        deps @ (Dependencies::On(_) | Dependencies::OnStatesAnd(_)) => {
            deps.names(&driveline_clunk::fmu::variables::TABLE).expect("stated").into_iter().collect()
        }
        Dependencies::Unstated | Dependencies::OnParametersAnd(_) => panic!("{name} states no dependencies"),
    }
}

/// Every output and derivative, with its value.
fn unknowns(c: fmi2Component) -> BTreeMap<&'static str, f64> {
    let mut values = BTreeMap::new();
    for v in VARIABLES.iter().filter(|v| v.causality == Causality::Output || v.derivative_of.is_some()) {
        let x = unsafe {
            match v.var_type() {
                VarType::Real => {
                    let mut x = 0.0;
                    assert_eq!(fmi2GetReal(c, &v.vr, 1, &mut x), fmi2OK, "{}", v.name);
                    x
                }
                VarType::Integer | VarType::Boolean => {
                    let mut n = 0;
                    let get = if v.var_type() == VarType::Integer { fmi2GetInteger } else { fmi2GetBoolean };
                    assert_eq!(get(c, &v.vr, 1, &mut n), fmi2OK, "{}", v.name);
                    f64::from(n)
                }
            }
        };
        values.insert(v.name, x);
    }
    values
}

fn changed(before: &BTreeMap<&'static str, f64>, after: &BTreeMap<&'static str, f64>) -> Vec<&'static str> {
    before.iter().filter(|(name, x)| after[*name].to_bits() != x.to_bits()).map(|(name, _)| *name).collect()
}

/// The harness's instance, set up and initialised at t = 0.
struct Fmu(common::Fmu);

impl std::ops::Deref for Fmu {
    type Target = common::Fmu;
    fn deref(&self) -> &common::Fmu {
        &self.0
    }
}

impl Fmu {
    fn new(fmu_type: fmi2Type) -> Fmu {
        let fmu = common::Fmu::instantiate("structure", fmu_type, false);
        fmu.initialise();
        Fmu(fmu)
    }

    fn set(&self, name: &str, x: f64) {
        assert_eq!(unsafe { fmi2SetReal(self.c, &var(name).vr, 1, &x) }, fmi2OK, "{name}");
    }
}

/// Records which unknowns `perturb` moves, as dependencies on `known`.
fn observe(
    found: &mut BTreeMap<&'static str, BTreeSet<&'static str>>,
    c: fmi2Component,
    known: &'static str,
    perturb: impl FnOnce(),
) {
    observe_by(found, c, known, perturb, |before, after| before.to_bits() != after.to_bits());
}

/// As `observe`, for a Model Exchange state: the host's states are relative
/// coordinates, from which the body speeds are walked back along the chain,
/// so a state moves every speed-derived unknown by roundings of the speeds
/// (an ulp of 300 rad/s is 6e-14, on rates that are near 0 at the rigid start).
/// A change counts from 1e-9 of the value plus 1e-12 (in rad/s, m/s or their
/// rates); a dependency moves it by 1e-4 or more at these perturbations.
fn observe_beyond_rounding(
    found: &mut BTreeMap<&'static str, BTreeSet<&'static str>>,
    c: fmi2Component,
    known: &'static str,
    perturb: impl FnOnce(),
) {
    observe_by(found, c, known, perturb, |before, after| {
        (after - before).abs() > 1e-9 * before.abs().max(after.abs()) + 1e-12
    });
}

fn observe_by(
    found: &mut BTreeMap<&'static str, BTreeSet<&'static str>>,
    c: fmi2Component,
    known: &'static str,
    perturb: impl FnOnce(),
    moved: impl Fn(f64, f64) -> bool,
) {
    let before = unknowns(c);
    perturb();
    let after = unknowns(c);
    for (name, x) in &before {
        if moved(*x, after[name]) {
            found.entry(name).or_default().insert(known);
        }
    }
}

fn check(found: &BTreeMap<&'static str, BTreeSet<&'static str>>, knowns: &[&str]) {
    for (unknown, on) in found {
        let stated = declared(unknown);
        for k in on {
            assert!(stated.contains(k), "{unknown} moves with {k} but does not declare it");
        }
    }
    // A declared input dependency shows in the code at one of the points tried.
    for v in VARIABLES.iter().filter(|v| v.causality == Causality::Output || v.derivative_of.is_some()) {
        for input in declared(v.name).iter().filter(|k| INPUTS.contains(k) && knowns.contains(k)) {
            assert!(
                found.get(v.name).is_some_and(|s| s.contains(input)),
                "{} declares {input} but never moves with it",
                v.name
            );
        }
    }
}

#[test]
fn co_simulation_outputs_declare_exactly_their_direct_inputs() {
    let mut found = BTreeMap::new();
    // At rest with the clutch friction sticking, and in the middle of a tip-in.
    for steps in [0, 130] {
        let fmu = Fmu::new(fmi2CoSimulation);
        for k in 0..steps {
            fmu.set("engineTorque", if k < 100 { -20.0 } else { 80.0 });
            assert_eq!(unsafe { fmi2DoStep(fmu.c, k as f64 * 1e-3, 1e-3, fmi2True) }, fmi2OK);
        }
        for (input, delta) in [("engineTorque", 30.0), ("roadDragTorque", 50.0)] {
            let mut x = 0.0;
            unsafe { fmi2GetReal(fmu.c, &var(input).vr, 1, &mut x) };
            observe(&mut found, fmu.c, input, || fmu.set(input, x + delta));
        }
    }
    check(&found, &INPUTS);
    // What the engine controller reads back closes no algebraic loop.
    for output in ["speed.engine", "speed.wheels"] {
        assert!(declared(output).iter().all(|k| !INPUTS.contains(k)), "{output}");
        assert!(!found.contains_key(output), "{output} moved with an input");
    }
}

#[test]
fn model_exchange_derivatives_and_outputs_declare_the_states_and_inputs_they_move_with() {
    let fmu = Fmu::new(fmi2ModelExchange);
    let mut info = fmi2EventInfo {
        newDiscreteStatesNeeded: 0,
        terminateSimulation: 0,
        nominalsOfContinuousStatesChanged: 0,
        valuesOfContinuousStatesChanged: 0,
        nextEventTimeDefined: 0,
        nextEventTime: 0.0,
    };
    let n = STATES.len();
    let (mut x0, mut nominal) = (vec![0.0; n], vec![0.0; n]);
    unsafe {
        assert_eq!(fmi2NewDiscreteStates(fmu.c, &mut info), fmi2OK);
        assert_eq!(fmi2EnterContinuousTimeMode(fmu.c), fmi2OK);
        assert_eq!(fmi2GetContinuousStates(fmu.c, x0.as_mut_ptr(), n), fmi2OK);
        assert_eq!(fmi2GetNominalsOfContinuousStates(fmu.c, nominal.as_mut_ptr(), n), fmi2OK);
    }
    let mut found = BTreeMap::new();
    for (j, state) in STATES.iter().enumerate() {
        let mut x = x0.clone();
        // A hundredth of the state's nominal size: inside every contact's
        // elastic range, so each law is seen in the mode it is in.
        x[j] += 1e-2 * nominal[j];
        observe_beyond_rounding(&mut found, fmu.c, state, || {
            assert_eq!(unsafe { fmi2SetContinuousStates(fmu.c, x.as_ptr(), n) }, fmi2OK)
        });
        assert_eq!(unsafe { fmi2SetContinuousStates(fmu.c, x0.as_ptr(), n) }, fmi2OK);
    }
    for (input, delta) in [("engineTorque", 30.0), ("roadDragTorque", 50.0)] {
        observe(&mut found, fmu.c, input, || fmu.set(input, delta));
    }
    let knowns: Vec<&str> = STATES.iter().chain(&INPUTS).copied().collect();
    check(&found, &knowns);
    // Each deflection's derivative is its rate, a state of its own.
    for der in &DERIVATIVES[..6] {
        assert_eq!(found[der], BTreeSet::from([*der]), "{der}");
    }
}

/// The initial unknowns: outputs, calculated parameters and the derivatives.
fn initial_unknowns() -> impl Iterator<Item = &'static V> {
    VARIABLES.iter().filter(|v| {
        matches!(v.causality, Causality::Output | Causality::CalculatedParameter) || v.derivative_of.is_some()
    })
}

/// A known of initialisation set to a value (the start time, an input or a parameter).
#[derive(Clone, Copy)]
enum Known {
    StartTime(f64),
    Real(&'static V, f64),
    Integer(&'static V, i32),
    Boolean(&'static V, bool),
}

/// Every initial unknown's value in initialisation mode, the knowns set
/// before; `None` if the FMU refuses one.
fn initial_values(knowns: &[Known]) -> Option<BTreeMap<&'static str, f64>> {
    let fmu = common::Fmu::instantiate("initial", fmi2ModelExchange, false);
    let c = fmu.c;
    let mut start = 0.0;
    let mut accepted = true;
    for k in knowns {
        let status = unsafe {
            match *k {
                Known::StartTime(t) => {
                    start = t;
                    fmi2OK
                }
                Known::Real(v, x) => fmi2SetReal(c, &v.vr, 1, &x),
                Known::Integer(v, x) => fmi2SetInteger(c, &v.vr, 1, &x),
                Known::Boolean(v, x) => fmi2SetBoolean(c, &v.vr, 1, &fmi2Boolean::from(x)),
            }
        };
        accepted &= status == fmi2OK;
    }
    accepted &= unsafe { fmi2SetupExperiment(c, fmi2False, 0.0, start, fmi2False, 0.0) } == fmi2OK;
    accepted &= unsafe { fmi2EnterInitializationMode(c) } == fmi2OK;
    accepted.then(|| initial_unknowns().map(|v| (v.name, read(c, v))).collect())
}

fn read(c: fmi2Component, v: &V) -> f64 {
    unsafe {
        match v.var_type() {
            VarType::Real => {
                let mut x = 0.0;
                assert_eq!(fmi2GetReal(c, &v.vr, 1, &mut x), fmi2OK, "{}", v.name);
                x
            }
            VarType::Integer | VarType::Boolean => {
                let mut n = 0;
                let get = if v.var_type() == VarType::Integer { fmi2GetInteger } else { fmi2GetBoolean };
                assert_eq!(get(c, &v.vr, 1, &mut n), fmi2OK, "{}", v.name);
                f64::from(n)
            }
        }
    }
}

/// Each known moved away from its default: a parameter by 1 % (or into its
/// range), an integer or Boolean to another allowed value; each input enough
/// to turn the start from the coast to the drive flank: the engine torque by
/// 100 N·m, the road drag by 5000 N·m (decelerating the whole driveline, it
/// loads the engine side of each element towards its drive flank).
fn perturbations() -> Vec<(&'static str, Known)> {
    let defaults = driveline_clunk::model::Params::default();
    let mut out = vec![("time", Known::StartTime(0.25))];
    for v in VARIABLES.iter() {
        let known = match v.access {
            Access::Input { start, .. } => {
                Known::Real(v, start + if v.name == "roadDragTorque" { 5000.0 } else { 100.0 })
            }
            // A fixed step must also be inside its method's stability limit,
            // which no range can state: the documented one.
            Access::RealParam { .. } if v.name == "solver.fixedStep" => Known::Real(v, REAL_TIME_STEP),
            Access::RealParam { get, .. } => {
                let x = get(&defaults);
                let up = if x == 0.0 { 1e-3 } else { x * 1.01 };
                let down = if x == 0.0 { -1e-3 } else { x * 0.99 };
                let inside = |y: f64| v.min.is_none_or(|m| y >= m) && v.max.is_none_or(|m| y <= m);
                Known::Real(v, if inside(up) { up } else { down })
            }
            Access::IntParam { get, .. } => {
                let x = get(&defaults);
                Known::Integer(v, if v.max.is_some_and(|m| f64::from(x + 1) > m) { x - 1 } else { x + 1 })
            }
            Access::BoolParam { get, .. } => Known::Boolean(v, !get(&defaults)),
            _ => continue,
        };
        out.push((v.name, known));
    }
    out
}

#[test]
fn initial_unknowns_declare_every_known_they_move_with() {
    let torque = VARIABLES.iter().find(|v| v.name == "engineTorque").unwrap();
    let mut found: BTreeMap<&'static str, BTreeSet<&'static str>> = BTreeMap::new();
    // From the coast flank (the start value, -20 N·m) and from the drive flank.
    for base in [vec![], vec![Known::Real(torque, 80.0)]] {
        let before = initial_values(&base).expect("the defaults are accepted");
        for (name, known) in perturbations() {
            let mut knowns = base.clone();
            knowns.push(known);
            let after = initial_values(&knowns).unwrap_or_else(|| panic!("{name}: a value in range was refused"));
            for name_of_unknown in changed(&before, &after) {
                found.entry(name_of_unknown).or_default().insert(name);
            }
        }
    }
    let table = &*driveline_clunk::fmu::variables::TABLE;
    for v in initial_unknowns() {
        let declared: BTreeSet<&str> = v
            .initial_dependencies
            .names(table)
            .unwrap_or_else(|| panic!("{}: no initial dependencies stated", v.name))
            .into_iter()
            .collect();
        let moved = found.get(v.name).cloned().unwrap_or_default();
        let undeclared: Vec<_> = moved.difference(&declared).collect();
        assert!(undeclared.is_empty(), "{} moves at initialisation with {undeclared:?}, undeclared", v.name);
        // The inputs, what an importer's initialisation loop is made of, exactly;
        // but the start moves the bodies rigidly, so the rates of the deflection
        // rates are zero there up to roundings, which an input moves or not by luck.
        if v.name.ends_with(",2)") {
            continue;
        }
        for input in INPUTS.iter().filter(|i| declared.contains(*i)) {
            assert!(moved.contains(input), "{} declares {input} but does not move with it", v.name);
        }
    }
    // Nothing depends on the start time, and the accumulated metrics on nothing.
    assert!(found.values().all(|s| !s.contains("time")));
    assert!(!found.contains_key("clunk.Q3") && !found.contains_key("clunk.impacts"));
}
