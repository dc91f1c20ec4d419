//! The FMI 3.0 model description against the variable table and the
//! exported functions: every variable is the table's (or an event indicator),
//! the model structure names the table's outputs and derivatives, and every
//! variable it declares reads through the getter of its type, in both
//! interfaces, as an importer that records all variables reads them.

use std::ffi::c_void;
use std::ptr::null;

use clunk_fmi2::Model;
use clunk_fmi2::model_description::{causality_name, variability_name};
use clunk_fmi3::model_description::event_indicator_vrs;
use clunk_fmi3::types::*;
use driveline_clunk::fmu::exports_fmi3::*;
use driveline_clunk::fmu::variables::{DERIVATIVES, VARIABLES, VarType};
use driveline_clunk::fmu::{DrivelineFmu, GUID, model_description_fmi3_xml};

fn element_name(var_type: VarType) -> &'static str {
    match var_type {
        VarType::Real => "Float64",
        VarType::Integer => "Int32",
        VarType::Boolean => "Boolean",
    }
}

fn vr_of(node: roxmltree::Node) -> u32 {
    node.attribute("valueReference").expect("valueReference").parse().expect("a number")
}

#[test]
fn the_variables_are_the_table_s_and_the_event_indicators() {
    let xml = model_description_fmi3_xml();
    let doc = roxmltree::Document::parse(&xml).expect("well-formed XML");
    let root = doc.root_element();
    assert_eq!(root.attribute("fmiVersion"), Some("3.0"));
    assert_eq!(root.attribute("instantiationToken"), Some(GUID));
    let variables = root.children().find(|n| n.has_tag_name("ModelVariables")).expect("ModelVariables");
    let declared: Vec<_> = variables.children().filter(|n| n.is_element()).collect();
    let indicators: Vec<u32> = event_indicator_vrs::<DrivelineFmu>().collect();
    assert_eq!(declared.len(), VARIABLES.len() + indicators.len());
    for (node, v) in declared.iter().zip(VARIABLES.iter()) {
        assert_eq!(node.tag_name().name(), element_name(v.var_type()), "{}", v.name);
        assert_eq!(node.attribute("name"), Some(v.name));
        assert_eq!(vr_of(*node), v.vr, "{}", v.name);
        assert_eq!(node.attribute("causality"), Some(causality_name(v.causality)), "{}", v.name);
        assert_eq!(node.attribute("variability"), Some(variability_name(v.variability)), "{}", v.name);
        if v.var_type() == VarType::Real && !v.unit.is_empty() {
            assert_eq!(node.attribute("unit"), Some(v.unit), "{}", v.name);
        }
        assert_eq!(node.attribute("start").map(str::to_string), v.start(), "{}", v.name);
        let state = v.derivative_of.map(|s| VARIABLES.iter().find(|w| w.name == s).expect("a state").vr);
        assert_eq!(node.attribute("derivative").map(|d| d.parse::<u32>().unwrap()), state, "{}", v.name);
    }
    let indicator_nodes = &declared[VARIABLES.len()..];
    assert_eq!(indicator_nodes.iter().map(|n| vr_of(*n)).collect::<Vec<_>>(), indicators);
    assert!(
        indicators.iter().all(|vr| VARIABLES.iter().all(|v| v.vr != *vr)),
        "no indicator takes a table's reference"
    );

    let structure = root.children().find(|n| n.has_tag_name("ModelStructure")).expect("ModelStructure");
    let listed = |tag: &str| -> Vec<u32> { structure.children().filter(|n| n.has_tag_name(tag)).map(vr_of).collect() };
    let outputs: Vec<u32> =
        VARIABLES.iter().filter(|v| v.causality == clunk_fmi2::variables::Causality::Output).map(|v| v.vr).collect();
    assert_eq!(listed("Output"), outputs);
    let derivatives: Vec<u32> =
        DERIVATIVES.iter().map(|d| VARIABLES.iter().find(|v| v.name == *d).expect("a derivative").vr).collect();
    assert_eq!(listed("ContinuousStateDerivative"), derivatives);
    assert_eq!(listed("EventIndicator"), indicators);
    assert_eq!(indicators.len(), DrivelineFmu::description().model_exchange.unwrap().event_indicators);
    // Every dependency names a declared variable.
    for node in structure.children().filter(|n| n.is_element()) {
        for dep in node.attribute("dependencies").unwrap_or_default().split_whitespace() {
            let dep: u32 = dep.parse().unwrap();
            assert!(VARIABLES.iter().any(|v| v.vr == dep), "dependency {dep} of {}", vr_of(node));
        }
    }
}

/// Reads every declared variable through the getter of its element type.
fn read_every_declared_variable(c: fmi3Instance) {
    let xml = model_description_fmi3_xml();
    let doc = roxmltree::Document::parse(&xml).unwrap();
    let variables = doc.root_element().children().find(|n| n.has_tag_name("ModelVariables")).unwrap();
    let of = |tag: &str| -> Vec<u32> { variables.children().filter(|n| n.has_tag_name(tag)).map(vr_of).collect() };
    let (reals, ints, bools) = (of("Float64"), of("Int32"), of("Boolean"));
    let mut x = vec![0.0; reals.len()];
    let mut n = vec![0; ints.len()];
    let mut b = vec![false; bools.len()];
    unsafe {
        assert_eq!(fmi3GetFloat64(c, reals.as_ptr(), reals.len(), x.as_mut_ptr(), x.len()), fmi3OK);
        assert_eq!(fmi3GetInt32(c, ints.as_ptr(), ints.len(), n.as_mut_ptr(), n.len()), fmi3OK);
        assert_eq!(fmi3GetBoolean(c, bools.as_ptr(), bools.len(), b.as_mut_ptr(), b.len()), fmi3OK);
    }
    assert!(x.iter().all(|v| v.is_finite()));
}

#[test]
fn every_declared_variable_reads_in_both_interfaces() {
    let token = std::ffi::CString::new(GUID).unwrap();
    unsafe {
        let cs = fmi3InstantiateCoSimulation(
            c"cs".as_ptr(),
            token.as_ptr(),
            null(),
            false,
            false,
            false,
            false,
            null(),
            0,
            std::ptr::null_mut::<c_void>(),
            None,
            None,
        );
        let me = fmi3InstantiateModelExchange(
            c"me".as_ptr(),
            token.as_ptr(),
            null(),
            false,
            false,
            std::ptr::null_mut(),
            None,
        );
        for c in [cs, me] {
            assert!(!c.is_null());
            assert_eq!(fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0), fmi3OK);
            read_every_declared_variable(c);
            assert_eq!(fmi3ExitInitializationMode(c), fmi3OK);
            read_every_declared_variable(c);
        }
        let mut flags = [false; 3];
        let mut last = 0.0;
        let [a, b, d] = &mut flags;
        assert_eq!(fmi3DoStep(cs, 0.0, 1e-3, false, a, b, d, &mut last), fmi3OK);
        read_every_declared_variable(cs);
        fmi3FreeInstance(cs);
        fmi3FreeInstance(me);
    }
}
