//! `modelDescription.xml` and `documentation/index.html`, generated from a
//! model's description and variable table.

use std::fmt::Write;

use crate::logging::CATEGORIES;
use crate::model::Model;
use crate::variables::{Causality, Dependencies, VarType, Variability, Variable};

/// A unit: name, base-unit exponents (with factor/offset), and display units
/// (name, factor, offset).
type Unit = (&'static str, &'static str, &'static [(&'static str, f64, f64)]);

/// Units a model may use. Only the units a model's variables use are declared
/// in its model description.
const UNITS: &[Unit] = &[
    ("1", "", &[]),
    ("s", r#"s="1""#, &[("ms", 1000.0, 0.0)]),
    ("rad", r#"rad="1""#, &[("deg", 57.29577951308232, 0.0)]),
    ("deg", r#"rad="1" factor="0.017453292519943295""#, &[]),
    ("rad/s", r#"rad="1" s="-1""#, &[("rpm", 9.549296585513721, 0.0)]),
    ("rpm", r#"rad="1" s="-1" factor="0.10471975511965977""#, &[]),
    ("rad/s2", r#"rad="1" s="-2""#, &[]),
    ("Hz", r#"s="-1""#, &[]),
    ("m", r#"m="1""#, &[("mm", 1000.0, 0.0)]),
    ("m2", r#"m="2""#, &[]),
    ("m/s", r#"m="1" s="-1""#, &[("km/h", 3.6, 0.0)]),
    ("m/s2", r#"m="1" s="-2""#, &[]),
    ("kg", r#"kg="1""#, &[]),
    ("kg/m3", r#"kg="1" m="-3""#, &[]),
    ("kg.m2", r#"kg="1" m="2""#, &[]),
    ("N", r#"kg="1" m="1" s="-2""#, &[]),
    ("N/s", r#"kg="1" m="1" s="-3""#, &[]),
    ("N.m", r#"kg="1" m="2" s="-2""#, &[]),
    ("N.m/s", r#"kg="1" m="2" s="-3""#, &[]),
    ("N.m.s/rad", r#"kg="1" m="2" s="-1" rad="-1""#, &[]),
    ("N/m", r#"kg="1" s="-2""#, &[]),
    ("N.m/rad", r#"kg="1" m="2" s="-2" rad="-1""#, &[]),
    ("K", r#"K="1""#, &[("degC", 1.0, -273.15)]),
    ("1/K", r#"K="-1""#, &[]),
];

pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

pub fn causality_name(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::CalculatedParameter => "calculatedParameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
        Causality::Independent => "independent",
    }
}

pub fn variability_name(v: Variability) -> &'static str {
    match v {
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Discrete => "discrete",
        Variability::Continuous => "continuous",
    }
}

/// FMI `initial` attribute, where the spec lets it be stated.
pub fn initial<M: Model>(v: &Variable<M>) -> Option<&'static str> {
    match v.causality {
        Causality::Parameter => Some("exact"),
        Causality::CalculatedParameter | Causality::Output | Causality::Local => Some("calculated"),
        Causality::Input | Causality::Independent => None,
    }
}

/// The unit of every Real variable must be declared; a missing one is a defect
/// of the model's table.
fn used_units<M: Model>() -> Vec<&'static Unit> {
    let vars = M::variables().variables;
    for v in vars {
        if v.var_type() == VarType::Real {
            assert!(
                UNITS.iter().any(|u| u.0 == v.unit),
                "{}: unit \"{}\" is not among the layer's units",
                v.name,
                v.unit
            );
        }
    }
    UNITS.iter().filter(|u| vars.iter().any(|v| v.var_type() == VarType::Real && v.unit == u.0)).collect()
}

/// `dependencies="…"` for an unknown, as 1-based indices of the knowns named.
fn dependencies_attribute<M: Model>(v: &Variable<M>, dependencies: Dependencies) -> String {
    let table = M::variables();
    let Some(names) = dependencies.names(table) else { return String::new() };
    let mut indices: Vec<usize> = names
        .iter()
        .map(|n| table.index_of(n).unwrap_or_else(|| panic!("{}: unknown dependency {n}", v.name)))
        .collect();
    indices.sort_unstable();
    indices.dedup();
    let list: Vec<String> = indices.iter().map(|i| i.to_string()).collect();
    format!(r#" dependencies="{}""#, list.join(" "))
}

/// The continuous states' nominal values, as `fmi2GetNominalsOfContinuousStates`
/// gives them for the default parameters (the model's own function, so the
/// XML and the binary cannot disagree).
pub fn state_nominals<M: Model>() -> Vec<(&'static str, f64)> {
    let Some(me) = M::description().model_exchange else { return Vec::new() };
    let mut x = vec![0.0; me.states.len()];
    M::nominals(&M::Params::default(), &mut x);
    for (name, n) in me.states.iter().zip(&x) {
        assert!(n.is_finite() && *n > 0.0, "{name}: nominal {n} is not a positive number");
    }
    me.states.iter().copied().zip(x).collect()
}

/// The `UnitDefinitions` element (the same in FMI 2.0 and 3.0): the units the
/// model's Real variables use, indented for the model description.
pub fn unit_definitions<M: Model>() -> String {
    let mut x = String::new();
    let _ = writeln!(x, "  <UnitDefinitions>");
    for (name, base, displays) in used_units::<M>() {
        if base.is_empty() && displays.is_empty() {
            let _ = writeln!(x, r#"    <Unit name="{}"/>"#, escape(name));
            continue;
        }
        let _ = writeln!(x, r#"    <Unit name="{}">"#, escape(name));
        if !base.is_empty() {
            let _ = writeln!(x, "      <BaseUnit {base}/>");
        }
        for (display, factor, offset) in *displays {
            if *offset == 0.0 {
                let _ = writeln!(x, r#"      <DisplayUnit name="{}" factor="{factor:?}"/>"#, escape(display));
            } else {
                let _ = writeln!(
                    x,
                    r#"      <DisplayUnit name="{}" factor="{factor:?}" offset="{offset:?}"/>"#,
                    escape(display)
                );
            }
        }
        let _ = writeln!(x, "    </Unit>");
    }
    let _ = writeln!(x, "  </UnitDefinitions>");
    x
}

pub fn xml<M: Model>() -> String {
    let d = M::description();
    let table = M::variables();
    let id = d.model_identifier;
    let version = d.version;
    let event_indicators = d.model_exchange.map_or(0, |me| me.event_indicators);
    let mut x = String::new();
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{id}" guid="{}" description="{}" author="clunk-fmu developers" version="{version}" license="MIT OR Apache-2.0" generationTool="clunk-fmu {version}" variableNamingConvention="structured" numberOfEventIndicators="{event_indicators}">"#,
        d.guid,
        escape(d.summary)
    );
    if d.model_exchange.is_some() {
        let _ = writeln!(
            x,
            r#"  <ModelExchange modelIdentifier="{id}" needsExecutionTool="false" completedIntegratorStepNotNeeded="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>"#
        );
    }
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{id}" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="{}" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>"#,
        d.can_interpolate_inputs
    );
    x.push_str(&unit_definitions::<M>());
    let _ = writeln!(x, "  <LogCategories>");
    for c in CATEGORIES {
        let _ = writeln!(x, r#"    <Category name="{}" description="{}"/>"#, c.name(), escape(c.description()));
    }
    let _ = writeln!(x, "  </LogCategories>");
    let e = d.default_experiment;
    let tolerance = e.tolerance.map_or(String::new(), |t| format!(r#" tolerance="{t:?}""#));
    let _ = writeln!(
        x,
        r#"  <DefaultExperiment startTime="{:?}" stopTime="{:?}"{tolerance} stepSize="{:?}"/>"#,
        e.start_time, e.stop_time, e.step_size
    );
    let nominals = state_nominals::<M>();
    let _ = writeln!(x, "  <ModelVariables>");
    for (i, v) in table.variables.iter().enumerate() {
        let _ = writeln!(x, "    <!-- {} -->", i + 1);
        let mut attrs = format!(
            r#"name="{}" valueReference="{}" causality="{}" variability="{}""#,
            escape(v.name),
            v.vr,
            causality_name(v.causality),
            variability_name(v.variability)
        );
        if let Some(init) = initial(v) {
            let _ = write!(attrs, r#" initial="{init}""#);
        }
        let _ = write!(attrs, r#" description="{}""#, escape(v.description));
        let _ = writeln!(x, "    <ScalarVariable {attrs}>");
        let mut t = String::new();
        let tag = match v.var_type() {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
        };
        if v.var_type() == VarType::Real && !v.unit.is_empty() {
            let _ = write!(t, r#" unit="{}""#, escape(v.unit));
        }
        if let Some(state) = v.derivative_of {
            let _ = write!(t, r#" derivative="{}""#, table.index_of(state).expect("checked by the table"));
        }
        let fmt_bound =
            |b: f64| if v.var_type() == VarType::Integer { format!("{}", b as i64) } else { format!("{b:?}") };
        if let Some(m) = v.min {
            let _ = write!(t, r#" min="{}""#, fmt_bound(m));
        }
        if let Some(m) = v.max {
            let _ = write!(t, r#" max="{}""#, fmt_bound(m));
        }
        if let Some((_, n)) = nominals.iter().find(|(name, _)| *name == v.name) {
            let _ = write!(t, r#" nominal="{n:?}""#);
        }
        if let Some(s) = v.start() {
            let _ = write!(t, r#" start="{s}""#);
        }
        let _ = writeln!(x, "      <{tag}{t}/>");
        let _ = writeln!(x, "    </ScalarVariable>");
    }
    let _ = writeln!(x, "  </ModelVariables>");
    let _ = writeln!(x, "  <ModelStructure>");
    let _ = writeln!(x, "    <Outputs>");
    for (i, v) in table.variables.iter().enumerate() {
        if v.causality == Causality::Output {
            assert!(
                !matches!(v.dependencies, Dependencies::OnParametersAnd(_)),
                "{}: parameters are no knowns here",
                v.name
            );
            let _ = writeln!(x, r#"      <Unknown index="{}"{}/>"#, i + 1, dependencies_attribute(v, v.dependencies));
        }
    }
    let _ = writeln!(x, "    </Outputs>");
    if let Some(me) = d.model_exchange {
        let _ = writeln!(x, "    <Derivatives>");
        for name in me.derivatives {
            let v = table.by_name(name).unwrap_or_else(|| panic!("derivative {name} is not a variable"));
            let index = table.index_of(name).expect("found above");
            let _ = writeln!(x, r#"      <Unknown index="{index}"{}/>"#, dependencies_attribute(v, v.dependencies));
        }
        let _ = writeln!(x, "    </Derivatives>");
    }
    let _ = writeln!(x, "    <InitialUnknowns>");
    for (i, v) in table.variables.iter().enumerate() {
        let derivative = d.model_exchange.is_some() && v.derivative_of.is_some();
        if matches!(v.causality, Causality::Output | Causality::CalculatedParameter) || derivative {
            if let Some(names) = v.initial_dependencies.names(table) {
                for n in names {
                    let known =
                        table.by_name(n).unwrap_or_else(|| panic!("{}: unknown initial dependency {n}", v.name));
                    assert!(
                        matches!(known.causality, Causality::Input | Causality::Parameter | Causality::Independent),
                        "{}: {n} is not a known of initialisation",
                        v.name
                    );
                }
            }
            let deps = dependencies_attribute(v, v.initial_dependencies);
            let _ = writeln!(x, r#"      <Unknown index="{}"{deps}/>"#, i + 1);
        }
    }
    let _ = writeln!(x, "    </InitialUnknowns>");
    let _ = writeln!(x, "  </ModelStructure>");
    let _ = writeln!(x, "</fmiModelDescription>");
    x
}

/// `documentation/index.html`: what the model is and every variable.
pub fn documentation_html<M: Model>() -> String {
    let d = M::description();
    let id = d.model_identifier;
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{id}</title>
<style>body{{font-family:sans-serif;max-width:80em;margin:auto}}table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:2px 6px;font-size:90%}}</style>
</head><body>
<h1>{id} {}</h1>
{}
<h2>Variables</h2>
<table><tr><th>name</th><th>vr</th><th>type</th><th>causality</th><th>variability</th><th>unit</th><th>start</th><th>min</th><th>max</th><th>description</th></tr>"#,
        d.version, d.documentation
    );
    for v in M::variables().variables {
        let opt = |o: Option<f64>| o.map_or(String::new(), |x| format!("{x}"));
        let _ = writeln!(
            s,
            "<tr><td><code>{}</code></td><td>{}</td><td>{:?}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            escape(v.name),
            v.vr,
            v.var_type(),
            causality_name(v.causality),
            variability_name(v.variability),
            escape(v.unit),
            v.start().unwrap_or_default(),
            opt(v.min),
            opt(v.max),
            escape(v.description)
        );
    }
    let _ = writeln!(s, "</table></body></html>");
    s
}
