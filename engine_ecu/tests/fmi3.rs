//! EngineEcu's FMI 3.0 edition through its C ABI: its model description is
//! the variable table's, it is Co-Simulation only, and a tip-in run through
//! the `fmi3*` functions gives the outputs of the same run through the
//! `fmi2*` ones, bit for bit.

use std::ffi::{CString, c_void};
use std::ptr::{null, null_mut};

use clunk_fmi2::model_description::{causality_name, variability_name};
use clunk_fmi3::types::*;
use engine_ecu::fmu::exports::*;
use engine_ecu::fmu::exports_fmi3::*;
use engine_ecu::fmu::types::*;
use engine_ecu::fmu::variables::{Causality, VARIABLES, VarType};
use engine_ecu::fmu::{GUID, MODEL_IDENTIFIER, model_description_fmi3_xml};

const STEP: f64 = 1e-3;
const STOP: f64 = 0.6;

fn vr(name: &str) -> u32 {
    VARIABLES.iter().find(|v| v.name == name).unwrap_or_else(|| panic!("{name}")).vr
}

fn element_name(var_type: VarType) -> &'static str {
    match var_type {
        VarType::Real => "Float64",
        VarType::Integer => "Int32",
        VarType::Boolean => "Boolean",
    }
}

#[test]
fn the_fmi3_model_description_is_the_variable_table() {
    let xml = model_description_fmi3_xml();
    let doc = roxmltree::Document::parse(&xml).expect("well-formed XML");
    let root = doc.root_element();
    assert_eq!(root.attribute("fmiVersion"), Some("3.0"));
    assert_eq!(root.attribute("instantiationToken"), Some(GUID));
    let cs = root.children().find(|n| n.has_tag_name("CoSimulation")).expect("Co-Simulation");
    assert_eq!(cs.attribute("modelIdentifier"), Some(MODEL_IDENTIFIER));
    assert!(root.children().all(|n| !n.has_tag_name("ModelExchange")), "Co-Simulation only");
    let variables = root.children().find(|n| n.has_tag_name("ModelVariables")).expect("ModelVariables");
    let declared: Vec<_> = variables.children().filter(|n| n.is_element()).collect();
    assert_eq!(declared.len(), VARIABLES.len(), "no event indicators: Co-Simulation only");
    for (node, v) in declared.iter().zip(VARIABLES) {
        assert_eq!(node.tag_name().name(), element_name(v.var_type()), "{}", v.name);
        assert_eq!(node.attribute("name"), Some(v.name));
        assert_eq!(node.attribute("valueReference").and_then(|r| r.parse().ok()), Some(v.vr), "{}", v.name);
        assert_eq!(node.attribute("causality"), Some(causality_name(v.causality)), "{}", v.name);
        assert_eq!(node.attribute("variability"), Some(variability_name(v.variability)), "{}", v.name);
        assert_eq!(node.attribute("start").map(str::to_string), v.start(), "{}", v.name);
        let unit = (v.var_type() == VarType::Real && !v.unit.is_empty()).then_some(v.unit);
        assert_eq!(node.attribute("unit"), unit, "{}", v.name);
        let bound = |b: Option<f64>| {
            b.map(|x| if v.var_type() == VarType::Integer { format!("{}", x as i64) } else { format!("{x:?}") })
        };
        assert_eq!(node.attribute("min").map(str::to_string), bound(v.min), "{}", v.name);
        assert_eq!(node.attribute("max").map(str::to_string), bound(v.max), "{}", v.name);
    }
    let structure = root.children().find(|n| n.has_tag_name("ModelStructure")).expect("ModelStructure");
    let outputs: Vec<_> = structure.children().filter(|n| n.has_tag_name("Output")).collect();
    let table_outputs: Vec<u32> = VARIABLES.iter().filter(|v| v.causality == Causality::Output).map(|v| v.vr).collect();
    assert_eq!(
        outputs.iter().map(|n| n.attribute("valueReference").unwrap().parse::<u32>().unwrap()).collect::<Vec<_>>(),
        table_outputs
    );
    // No output depends directly on an input: a master may run the ECU first.
    assert!(outputs.iter().all(|n| n.attribute("dependencies") == Some("")));
}

/// The driver's tip-in A (−20 → 80 N·m at 0.1 s) and driveline speeds with a
/// 12 Hz surge on the engine, so that damping has something to act on.
fn inputs(t: f64) -> [f64; 3] {
    let w = 2500.0 * engine_ecu::params::RPM;
    let surge = if t >= 0.1 { 8.0 * (2.0 * std::f64::consts::PI * 12.0 * (t - 0.1)).sin() } else { 0.0 };
    [if t >= 0.1 { 80.0 } else { -20.0 }, w + surge, w / 5.2]
}

const INPUTS: [&str; 3] = ["driver.torqueDemand", "speed.engine", "speed.wheels"];

/// Every output at every communication point, as bits.
#[derive(Debug, PartialEq)]
struct Record {
    reals: Vec<u64>,
    ints: Vec<i32>,
    bools: Vec<bool>,
}

fn outputs_of(var_type: VarType) -> Vec<u32> {
    VARIABLES.iter().filter(|v| v.causality == Causality::Output && v.var_type() == var_type).map(|v| v.vr).collect()
}

fn run_fmi2(mode: i32) -> Record {
    let guid = CString::new(GUID).unwrap();
    let functions = fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: null_mut(),
    };
    let (reals, ints, bools) = (outputs_of(VarType::Real), outputs_of(VarType::Integer), outputs_of(VarType::Boolean));
    let inputs_vr: Vec<u32> = INPUTS.iter().map(|n| vr(n)).collect();
    let mut record = Record { reals: vec![], ints: vec![], bools: vec![] };
    unsafe {
        let c = fmi2Instantiate(c"ecu".as_ptr(), fmi2CoSimulation, guid.as_ptr(), c"".as_ptr(), &functions, 0, 0);
        assert!(!c.is_null());
        assert_eq!(fmi2SetInteger(c, &vr("antiJerk.mode"), 1, &mode), fmi2OK);
        assert_eq!(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
        let steps = (STOP / STEP).round() as usize;
        for k in 0..steps {
            let t = k as f64 * STEP;
            assert_eq!(fmi2SetReal(c, inputs_vr.as_ptr(), 3, inputs(t).as_ptr()), fmi2OK);
            assert_eq!(fmi2DoStep(c, t, STEP, fmi2True), fmi2OK);
            let mut x = vec![0.0; reals.len()];
            let mut n = vec![0; ints.len()];
            let mut b = vec![0; bools.len()];
            assert_eq!(fmi2GetReal(c, reals.as_ptr(), reals.len(), x.as_mut_ptr()), fmi2OK);
            assert_eq!(fmi2GetInteger(c, ints.as_ptr(), ints.len(), n.as_mut_ptr()), fmi2OK);
            assert_eq!(fmi2GetBoolean(c, bools.as_ptr(), bools.len(), b.as_mut_ptr()), fmi2OK);
            record.reals.extend(x.iter().map(|v| v.to_bits()));
            record.ints.extend(n);
            record.bools.extend(b.iter().map(|&v| v != fmi2False));
        }
        fmi2FreeInstance(c);
    }
    record
}

fn instantiate_fmi3(event_mode: bool) -> fmi3Instance {
    let token = CString::new(GUID).unwrap();
    unsafe {
        fmi3InstantiateCoSimulation(
            c"ecu".as_ptr(),
            token.as_ptr(),
            null(),
            false,
            false,
            event_mode,
            false,
            null(),
            0,
            null_mut::<c_void>(),
            None,
            None,
        )
    }
}

fn run_fmi3(mode: i32) -> Record {
    let (reals, ints, bools) = (outputs_of(VarType::Real), outputs_of(VarType::Integer), outputs_of(VarType::Boolean));
    let inputs_vr: Vec<u32> = INPUTS.iter().map(|n| vr(n)).collect();
    let mut record = Record { reals: vec![], ints: vec![], bools: vec![] };
    unsafe {
        let c = instantiate_fmi3(false);
        assert!(!c.is_null());
        assert_eq!(fmi3SetInt32(c, &vr("antiJerk.mode"), 1, &mode, 1), fmi3OK);
        assert_eq!(fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0), fmi3OK);
        assert_eq!(fmi3ExitInitializationMode(c), fmi3OK);
        let steps = (STOP / STEP).round() as usize;
        for k in 0..steps {
            let t = k as f64 * STEP;
            assert_eq!(fmi3SetFloat64(c, inputs_vr.as_ptr(), 3, inputs(t).as_ptr(), 3), fmi3OK);
            let (mut event, mut terminate, mut early, mut last) = (true, true, true, 0.0);
            let status = fmi3DoStep(c, t, STEP, false, &mut event, &mut terminate, &mut early, &mut last);
            assert_eq!(status, fmi3OK);
            assert!(!event && !terminate && !early, "no event mode, no early return");
            assert_eq!(last, t + STEP);
            let mut x = vec![0.0; reals.len()];
            let mut n = vec![0; ints.len()];
            let mut b = vec![false; bools.len()];
            assert_eq!(fmi3GetFloat64(c, reals.as_ptr(), reals.len(), x.as_mut_ptr(), x.len()), fmi3OK);
            assert_eq!(fmi3GetInt32(c, ints.as_ptr(), ints.len(), n.as_mut_ptr(), n.len()), fmi3OK);
            assert_eq!(fmi3GetBoolean(c, bools.as_ptr(), bools.len(), b.as_mut_ptr(), b.len()), fmi3OK);
            record.reals.extend(x.iter().map(|v| v.to_bits()));
            record.ints.extend(n);
            record.bools.extend(b);
        }
        fmi3FreeInstance(c);
    }
    record
}

#[test]
fn a_tip_in_through_fmi3_equals_the_fmi2_run_bit_for_bit() {
    // One model behind both C layers, driven by the same calls: any
    // difference at all, rounding included, would be a defect of a layer.
    for mode in 0..=3 {
        let (two, three) = (run_fmi2(mode), run_fmi3(mode));
        assert!(two.reals.len() > 1000);
        assert_eq!(two, three, "antiJerk.mode = {mode}");
    }
}

#[test]
fn model_exchange_is_refused() {
    let token = CString::new(GUID).unwrap();
    let c = unsafe {
        fmi3InstantiateModelExchange(c"ecu".as_ptr(), token.as_ptr(), null(), false, false, null_mut(), None)
    };
    assert!(c.is_null(), "EngineEcu is Co-Simulation only");
}
