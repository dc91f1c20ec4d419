//! `modelDescription.xml`, generated from the variable table.

use std::fmt::Write;

use super::instance::LOG_CATEGORIES;
use super::variables::{Causality, VARIABLES, VarType, Variability, Variable};

pub const MODEL_IDENTIFIER: &str = "DrivelineClunk";
/// Changes whenever the variable table or the parameters change (see build.rs).
pub const GUID: &str = env!("DRIVELINE_CLUNK_GUID");

/// (name, base-unit exponents and factor/offset, display units (name, factor, offset)).
const UNITS: &[(&str, &str, &[(&str, f64, f64)])] = &[
    ("1", "", &[]),
    ("s", r#"s="1""#, &[("ms", 1000.0, 0.0)]),
    ("rad", r#"rad="1""#, &[("deg", 57.29577951308232, 0.0)]),
    ("rad/s", r#"rad="1" s="-1""#, &[("rpm", 9.549296585513721, 0.0)]),
    ("rpm", r#"rad="1" s="-1" factor="0.10471975511965977""#, &[]),
    ("rad/s2", r#"rad="1" s="-2""#, &[]),
    ("Hz", r#"s="-1""#, &[]),
    ("m", r#"m="1""#, &[("mm", 1000.0, 0.0)]),
    ("m2", r#"m="2""#, &[]),
    ("m/s", r#"m="1" s="-1""#, &[("km/h", 3.6, 0.0)]),
    ("kg", r#"kg="1""#, &[]),
    ("kg/m3", r#"kg="1" m="-3""#, &[]),
    ("kg.m2", r#"kg="1" m="2""#, &[]),
    ("N", r#"kg="1" m="1" s="-2""#, &[]),
    ("N.m", r#"kg="1" m="2" s="-2""#, &[]),
    ("N/m", r#"kg="1" s="-2""#, &[]),
    ("N.m/rad", r#"kg="1" m="2" s="-2" rad="-1""#, &[]),
    ("K", r#"K="1""#, &[("degC", 1.0, -273.15)]),
    ("1/K", r#"K="-1""#, &[]),
];

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

fn causality(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::CalculatedParameter => "calculatedParameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Independent => "independent",
    }
}

fn variability(v: Variability) -> &'static str {
    match v {
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Discrete => "discrete",
        Variability::Continuous => "continuous",
    }
}

/// FMI `initial` attribute, where the spec lets it be stated.
fn initial(v: &Variable) -> Option<&'static str> {
    match v.causality {
        Causality::Parameter => Some("exact"),
        Causality::CalculatedParameter | Causality::Output => Some("calculated"),
        Causality::Input | Causality::Independent => None,
    }
}

/// Variables in model-description order (1-based index = position + 1).
pub fn ordered() -> Vec<&'static Variable> {
    VARIABLES.iter().collect()
}

pub fn xml() -> String {
    let mut x = String::new();
    let version = env!("CARGO_PKG_VERSION");
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{MODEL_IDENTIFIER}" guid="{GUID}" description="Non-linear 7-DOF torsional driveline of a front-wheel-drive car in 3rd gear for clunk (tip-in / tip-out) transients: two-stage clutch damper with hysteresis, hub-spline, gear and drive-shaft lashes, transaxle drag and road load" author="clunk-fmu developers" version="{version}" license="MIT OR Apache-2.0" generationTool="clunk-fmu {version}" variableNamingConvention="structured" numberOfEventIndicators="0">"#
    );
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{MODEL_IDENTIFIER}" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="true" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>"#
    );
    let _ = writeln!(x, "  <UnitDefinitions>");
    for (name, base, displays) in UNITS {
        if base.is_empty() && displays.is_empty() {
            let _ = writeln!(x, r#"    <Unit name="{}"/>"#, escape(name));
            continue;
        }
        let _ = writeln!(x, r#"    <Unit name="{}">"#, escape(name));
        if !base.is_empty() {
            let _ = writeln!(x, "      <BaseUnit {base}/>");
        }
        for (d, factor, offset) in *displays {
            if *offset == 0.0 {
                let _ = writeln!(x, r#"      <DisplayUnit name="{}" factor="{factor:?}"/>"#, escape(d));
            } else {
                let _ = writeln!(x, r#"      <DisplayUnit name="{}" factor="{factor:?}" offset="{offset:?}"/>"#, escape(d));
            }
        }
        let _ = writeln!(x, "    </Unit>");
    }
    let _ = writeln!(x, "  </UnitDefinitions>");
    let _ = writeln!(x, "  <LogCategories>");
    for (name, desc) in LOG_CATEGORIES {
        let _ = writeln!(x, r#"    <Category name="{name}" description="{}"/>"#, escape(desc));
    }
    let _ = writeln!(x, "  </LogCategories>");
    let _ = writeln!(x, r#"  <DefaultExperiment startTime="0.0" stopTime="0.6" stepSize="0.001"/>"#);
    let _ = writeln!(x, "  <ModelVariables>");
    let vars = ordered();
    for (i, v) in vars.iter().enumerate() {
        let _ = writeln!(x, "    <!-- {} -->", i + 1);
        let mut attrs = format!(
            r#"name="{}" valueReference="{}" causality="{}" variability="{}""#,
            escape(v.name),
            v.vr,
            causality(v.causality),
            variability(v.variability)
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
        let fmt_bound = |b: f64| if v.var_type() == VarType::Integer { format!("{}", b as i64) } else { format!("{b:?}") };
        if let Some(m) = v.min {
            let _ = write!(t, r#" min="{}""#, fmt_bound(m));
        }
        if let Some(m) = v.max {
            let _ = write!(t, r#" max="{}""#, fmt_bound(m));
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
    for (i, v) in vars.iter().enumerate() {
        if v.causality == Causality::Output {
            let _ = writeln!(x, r#"      <Unknown index="{}"/>"#, i + 1);
        }
    }
    let _ = writeln!(x, "    </Outputs>");
    let _ = writeln!(x, "    <InitialUnknowns>");
    for (i, v) in vars.iter().enumerate() {
        if matches!(v.causality, Causality::Output | Causality::CalculatedParameter) {
            let _ = writeln!(x, r#"      <Unknown index="{}"/>"#, i + 1);
        }
    }
    let _ = writeln!(x, "    </InitialUnknowns>");
    let _ = writeln!(x, "  </ModelStructure>");
    let _ = writeln!(x, "</fmiModelDescription>");
    x
}

/// `documentation/index.html`: what the model is and every variable.
pub fn documentation_html() -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{MODEL_IDENTIFIER}</title>
<style>body{{font-family:sans-serif;max-width:80em;margin:auto}}table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:2px 6px;font-size:90%}}</style>
</head><body>
<h1>{MODEL_IDENTIFIER} {version}</h1>
<p>Non-linear 7-DOF torsional model of a front-wheel-drive driveline in 3rd gear for clunk
(tip-in / tip-out impact transients): engine + flywheel, clutch hub, input shaft, output shaft (two parts),
differential, wheels + vehicle; an asymmetric two-stage clutch damper with hysteresis, the input hub-spline
and drive-shaft spline lashes, the 3rd-gear and final-drive backlashes, transaxle drag and road load;
5 % modal damping. Co-Simulation with an internal adaptive integrator (RK4(3) by default, Dormand&ndash;Prince 5(4)
with <code>solver.method</code> = 1) that locates every contact and stage switch. Inputs may be ramped inside a step with <code>fmi2SetRealInputDerivatives</code> (order 1).</p>
<p>Angles are in rad, lashes are <em>half</em> the total free play (contact when |d| &gt; b). Integer contact
outputs: -1 coast flank, 0 free, +1 drive flank.</p>
<h2>Variables</h2>
<table><tr><th>name</th><th>vr</th><th>type</th><th>causality</th><th>variability</th><th>unit</th><th>start</th><th>min</th><th>max</th><th>description</th></tr>"#,
        version = env!("CARGO_PKG_VERSION")
    );
    for v in VARIABLES {
        let opt = |o: Option<f64>| o.map_or(String::new(), |x| format!("{x}"));
        let _ = writeln!(
            s,
            "<tr><td><code>{}</code></td><td>{}</td><td>{:?}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            escape(v.name),
            v.vr,
            v.var_type(),
            causality(v.causality),
            variability(v.variability),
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
