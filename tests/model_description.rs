//! The generated modelDescription.xml, read back as an importer reads it, agrees
//! with the variable table and with what the binary answers.

mod common;

use std::collections::{HashMap, HashSet};

use driveline_clunk::fmu::variables::{Access, Causality, DERIVATIVES, STATES, VARIABLES, VarType};
use driveline_clunk::fmu::{GUID, MODEL_IDENTIFIER, model_description_xml as xml};
use driveline_clunk::model::Params;

#[test]
fn every_scalar_variable_matches_the_table() {
    let text = xml();
    let doc = roxmltree::Document::parse(&text).expect("well-formed XML");
    let root = doc.root_element();
    assert_eq!(root.attribute("fmiVersion"), Some("2.0"));
    assert_eq!(root.attribute("guid"), Some(GUID));
    assert_eq!(root.attribute("variableNamingConvention"), Some("structured"));
    let cs = root.children().find(|n| n.has_tag_name("CoSimulation")).expect("CoSimulation element");
    assert_eq!(cs.attribute("modelIdentifier"), Some(MODEL_IDENTIFIER));

    let units: HashSet<&str> =
        root.descendants().filter(|n| n.has_tag_name("Unit")).filter_map(|n| n.attribute("name")).collect();
    let declared: Vec<_> = root.descendants().filter(|n| n.has_tag_name("ScalarVariable")).collect();
    assert_eq!(declared.len(), VARIABLES.len());
    let defaults = Params::default();
    for (sv, v) in declared.iter().zip(VARIABLES.iter()) {
        assert_eq!(sv.attribute("name"), Some(v.name));
        assert_eq!(sv.attribute("valueReference").and_then(|r| r.parse::<u32>().ok()), Some(v.vr), "{}", v.name);
        let typed = sv.children().find(|n| n.is_element()).expect("a type element");
        let tag = match v.var_type() {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
        };
        assert_eq!(typed.tag_name().name(), tag, "{}", v.name);
        if v.var_type() == VarType::Real {
            let unit = typed.attribute("unit").unwrap_or_else(|| panic!("{} has no unit", v.name));
            assert!(units.contains(unit), "{}: unit {unit} is not defined", v.name);
        }
        // The start value written is what the model starts from.
        let start = typed.attribute("start");
        match v.access {
            Access::RealParam { get, .. } => {
                assert_eq!(start.and_then(|s| s.parse::<f64>().ok()), Some(get(&defaults)), "{}", v.name)
            }
            Access::IntParam { get, .. } => {
                assert_eq!(start.and_then(|s| s.parse::<i32>().ok()), Some(get(&defaults)), "{}", v.name)
            }
            Access::BoolParam { get, .. } => {
                assert_eq!(start, Some(if get(&defaults) { "true" } else { "false" }), "{}", v.name)
            }
            Access::Input { start: s, .. } => {
                assert_eq!(start.and_then(|x| x.parse::<f64>().ok()), Some(s), "{}", v.name)
            }
            _ => assert_eq!(start, None, "{}: calculated values carry no start", v.name),
        }
        for (bound, value) in [("min", v.min), ("max", v.max)] {
            assert_eq!(typed.attribute(bound).map(|b| b.parse::<f64>().unwrap()), value, "{} {bound}", v.name);
        }
    }

    // ModelStructure lists exactly the outputs, and the outputs and calculated
    // parameters as initial unknowns, by 1-based index.
    let index_of: HashMap<usize, &driveline_clunk::fmu::variables::V> =
        VARIABLES.iter().enumerate().map(|(i, v)| (i + 1, v)).collect();
    let unknowns = |section: &str| -> Vec<usize> {
        let s = root.descendants().find(|n| n.has_tag_name(section)).expect(section);
        s.children()
            .filter(|n| n.has_tag_name("Unknown"))
            .map(|n| n.attribute("index").unwrap().parse().unwrap())
            .collect()
    };
    let outputs = unknowns("Outputs");
    assert_eq!(outputs.len(), VARIABLES.iter().filter(|v| v.causality == Causality::Output).count());
    assert!(outputs.iter().all(|i| index_of[i].causality == Causality::Output));
    let initial = unknowns("InitialUnknowns");
    assert!(initial.windows(2).all(|w| w[0] < w[1]), "initial unknowns in ascending order");
    assert!(initial.iter().all(|i| {
        let v = index_of[i];
        matches!(v.causality, Causality::Output | Causality::CalculatedParameter) || v.derivative_of.is_some()
    }));

    // Model Exchange: each derivative names its state, in the order of the state vector.
    let derivatives = unknowns("Derivatives");
    assert_eq!(derivatives.len(), STATES.len());
    for ((index, state), der) in derivatives.iter().zip(STATES.iter()).zip(DERIVATIVES.iter()) {
        let v = index_of[index];
        assert_eq!((v.name, v.derivative_of), (*der, Some(*state)));
        let sv = declared[index - 1];
        let real = sv.children().find(|n| n.has_tag_name("Real")).expect("a Real");
        let state_index: usize = real.attribute("derivative").expect("derivative attribute").parse().unwrap();
        assert_eq!(index_of[&state_index].name, *state);
    }
    // Every stated dependency is an input or a continuous state.
    for section in ["Outputs", "Derivatives"] {
        let s = root.descendants().find(|n| n.has_tag_name(section)).expect(section);
        for u in s.children().filter(|n| n.has_tag_name("Unknown")) {
            for d in u.attribute("dependencies").unwrap_or("").split_whitespace() {
                let known = index_of[&d.parse::<usize>().unwrap()];
                assert!(
                    known.causality == Causality::Input || STATES.contains(&known.name),
                    "{section}: depends on {}",
                    known.name
                );
            }
        }
    }
}

/// The `nominal` of each continuous state in the XML is what the binary's
/// `fmi2GetNominalsOfContinuousStates` returns for the default parameters.
#[test]
fn state_nominals_match_the_binary() {
    use common::Fmu;
    use driveline_clunk::fmu::exports::*;
    use driveline_clunk::fmu::types::*;

    let text = xml();
    let doc = roxmltree::Document::parse(&text).expect("well-formed XML");
    let nominal_of = |name: &str| -> Option<f64> {
        let sv = doc.descendants().find(|n| n.has_tag_name("ScalarVariable") && n.attribute("name") == Some(name))?;
        let real = sv.children().find(|n| n.has_tag_name("Real"))?;
        real.attribute("nominal").map(|x| x.parse().expect("a number"))
    };

    let n = STATES.len();
    let mut binary = vec![0.0; n];
    let fmu = Fmu::instantiate("nominals", fmi2ModelExchange, false);
    fmu.ok(
        unsafe { fmi2GetNominalsOfContinuousStates(fmu.c, binary.as_mut_ptr(), n) },
        "fmi2GetNominalsOfContinuousStates",
    );
    for (state, expected) in STATES.iter().zip(&binary) {
        // Written with `{:?}`, the shortest text that reads back to the same f64.
        assert_eq!(nominal_of(state), Some(*expected), "{state}");
    }
    // Nothing else carries a nominal.
    let with_nominal = doc.descendants().filter(|n| n.has_tag_name("Real") && n.attribute("nominal").is_some()).count();
    assert_eq!(with_nominal, n);
}
