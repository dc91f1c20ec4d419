//! `modelDescription.xml` for FMI 3.0, from the same description and variable
//! table as the FMI 2.0 one. What FMI 3.0 adds is derived here: variables
//! typed by element (`Float64`, `Int32`, `Boolean`), dependencies and
//! derivatives by value reference, and the event indicators as variables
//! (FMI 3.0 declares them in the model structure, by value reference).

use std::fmt::Write;
use std::ops::Range;

use clunk_fmi2::logging::CATEGORIES;
use clunk_fmi2::model::Model;
use clunk_fmi2::model_description::{
    causality_name, escape, initial, state_nominals, unit_definitions, variability_name,
};
use clunk_fmi2::variables::{Causality, Dependencies, VarType, Variable};

/// The value references of the event indicators: right after the table's
/// highest, one per indicator (none for a Co-Simulation-only model).
pub fn event_indicator_vrs<M: Model>() -> Range<u32> {
    let count = M::description().model_exchange.map_or(0, |me| me.event_indicators) as u32;
    let first = M::variables().variables.iter().map(|v| v.vr).max().map_or(0, |vr| vr + 1);
    first..first + count
}

/// The name of event indicator `k` (0-based), as the model description has it.
pub fn event_indicator_name(k: usize) -> String {
    format!("eventIndicator{}", k + 1)
}

/// `dependencies="…"` as value references of the knowns named (FMI 3.0 has
/// no indices); no attribute when not stated.
fn dependencies_attribute<M: Model>(v: &Variable<M>, dependencies: Dependencies) -> String {
    let table = M::variables();
    let Some(names) = dependencies.names(table) else { return String::new() };
    let mut vrs: Vec<u32> = names
        .iter()
        .map(|n| table.by_name(n).unwrap_or_else(|| panic!("{}: unknown dependency {n}", v.name)).vr)
        .collect();
    vrs.sort_unstable();
    vrs.dedup();
    let list: Vec<String> = vrs.iter().map(|vr| vr.to_string()).collect();
    format!(r#" dependencies="{}""#, list.join(" "))
}

fn is_state<M: Model>(v: &Variable<M>) -> bool {
    M::description().model_exchange.is_some_and(|me| me.states.contains(&v.name))
}

pub fn xml<M: Model>() -> String {
    let d = M::description();
    let table = M::variables();
    let id = d.model_identifier;
    let version = d.version;
    let mut x = String::new();
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="3.0" modelName="{id}" instantiationToken="{}" description="{}" author="clunk-fmu developers" version="{version}" license="MIT OR Apache-2.0" generationTool="clunk-fmu {version}" variableNamingConvention="structured">"#,
        d.guid,
        escape(d.summary)
    );
    if d.model_exchange.is_some() {
        let _ = writeln!(
            x,
            r#"  <ModelExchange modelIdentifier="{id}" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" providesPerElementDependencies="false" needsCompletedIntegratorStep="true" providesEvaluateDiscreteStates="false"/>"#
        );
    }
    // A clock's ticks are handled in event mode; a step that would pass one
    // returns early at it.
    let clocked = M::clock().is_some();
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{id}" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" providesPerElementDependencies="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="{clocked}" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="{clocked}" providesEvaluateDiscreteStates="false"/>"#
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
    for v in table.variables {
        let tag = match v.var_type() {
            VarType::Real => "Float64",
            VarType::Integer => "Int32",
            VarType::Boolean => "Boolean",
        };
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
        if v.var_type() == VarType::Real && !v.unit.is_empty() {
            let _ = write!(attrs, r#" unit="{}""#, escape(v.unit));
        }
        let fmt_bound =
            |b: f64| if v.var_type() == VarType::Integer { format!("{}", b as i64) } else { format!("{b:?}") };
        if let Some(m) = v.min {
            let _ = write!(attrs, r#" min="{}""#, fmt_bound(m));
        }
        if let Some(m) = v.max {
            let _ = write!(attrs, r#" max="{}""#, fmt_bound(m));
        }
        if let Some((_, n)) = nominals.iter().find(|(name, _)| *name == v.name) {
            let _ = write!(attrs, r#" nominal="{n:?}""#);
        }
        if let Some(s) = v.start() {
            let _ = write!(attrs, r#" start="{s}""#);
        }
        if let Some(state) = v.derivative_of {
            let state = table.by_name(state).expect("checked by the table");
            let _ = write!(attrs, r#" derivative="{}""#, state.vr);
        }
        if let Some(clock) = M::clock().filter(|k| k.clocked.contains(&v.name)) {
            assert!(
                v.variability == clunk_fmi2::variables::Variability::Discrete,
                "{}: a clocked variable is discrete",
                v.name
            );
            let _ = write!(attrs, r#" clocks="{}""#, clock.vr);
        }
        let _ = writeln!(x, "    <{tag} {attrs}/>");
    }
    if let Some(k) = M::clock() {
        for name in k.clocked {
            assert!(table.by_name(name).is_some(), "clocked variable {name} is not in the table");
        }
        assert!(table.variables.iter().all(|v| v.vr != k.vr), "{}: its value reference is a variable's", k.name);
        let _ = writeln!(
            x,
            r#"    <Clock name="{}" valueReference="{}" causality="input" variability="discrete" description="{}" intervalVariability="fixed" intervalDecimal="{:?}" shiftDecimal="0.0"/>"#,
            escape(k.name),
            k.vr,
            escape(k.description),
            k.default_interval
        );
    }
    for (k, vr) in event_indicator_vrs::<M>().enumerate() {
        let _ = writeln!(
            x,
            r#"    <Float64 name="{}" valueReference="{vr}" causality="local" variability="continuous" initial="calculated" description="Event indicator {} of Model Exchange (fmi3GetEventIndicators)"/>"#,
            event_indicator_name(k),
            k + 1
        );
    }
    let _ = writeln!(x, "  </ModelVariables>");
    let _ = writeln!(x, "  <ModelStructure>");
    for v in table.variables.iter().filter(|v| v.causality == Causality::Output) {
        assert!(
            !matches!(v.dependencies, Dependencies::OnParametersAnd(_)),
            "{}: parameters are no knowns here",
            v.name
        );
        let _ = writeln!(x, r#"    <Output valueReference="{}"{}/>"#, v.vr, dependencies_attribute(v, v.dependencies));
    }
    if let Some(me) = d.model_exchange {
        for name in me.derivatives {
            let v = table.by_name(name).unwrap_or_else(|| panic!("derivative {name} is not a variable"));
            let _ = writeln!(
                x,
                r#"    <ContinuousStateDerivative valueReference="{}"{}/>"#,
                v.vr,
                dependencies_attribute(v, v.dependencies)
            );
        }
    }
    for v in table.variables {
        let derivative = d.model_exchange.is_some() && v.derivative_of.is_some();
        // A clocked variable is computed at its clock's ticks: no initial unknown.
        let clocked = M::clock().is_some_and(|k| k.clocked.contains(&v.name));
        let unknown = (!clocked && matches!(v.causality, Causality::Output | Causality::CalculatedParameter))
            || derivative
            || (is_state(v) && initial(v) == Some("calculated"));
        if !unknown {
            continue;
        }
        if let Some(names) = v.initial_dependencies.names(table) {
            for n in names {
                let known = table.by_name(n).unwrap_or_else(|| panic!("{}: unknown initial dependency {n}", v.name));
                assert!(
                    matches!(known.causality, Causality::Input | Causality::Parameter | Causality::Independent),
                    "{}: {n} is not a known of initialisation",
                    v.name
                );
            }
        }
        let deps = dependencies_attribute(v, v.initial_dependencies);
        let _ = writeln!(x, r#"    <InitialUnknown valueReference="{}"{deps}/>"#, v.vr);
    }
    for vr in event_indicator_vrs::<M>() {
        let _ = writeln!(x, r#"    <EventIndicator valueReference="{vr}"/>"#);
    }
    let _ = writeln!(x, "  </ModelStructure>");
    let _ = writeln!(x, "</fmiModelDescription>");
    x
}
