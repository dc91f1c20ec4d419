//! The parts of SSP 1.0 this project writes and reads: a system structure
//! description (`.ssd`: one system of FMU components, their connectors,
//! connections, parameter bindings, a default experiment) and parameter
//! sets (`.ssv`).
//!
//! Connections without `startElement` or `endElement` start or end at a
//! connector of the system itself, as the standard has it. Parameter bindings
//! name their `.ssv` by a `source` relative to the SSD, or carry the set inline.

use std::fmt::Write as _;

use crate::importer::{Value, VarType};

pub const NS_SSD: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
pub const NS_SSC: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
pub const NS_SSV: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";
/// The Open Simulation Platform's annotations, which libcosim reads.
pub const NS_OSP: &str = "http://opensimulationplatform.com/SSP/OSPAnnotations";
/// OpenModelica's annotations: OMSimulator imports a system only with its
/// simulation information (a system without one is of no type it knows).
pub const NS_OMS: &str = "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd";

#[derive(Clone, Debug, PartialEq)]
pub struct Connector {
    pub name: String,
    /// `input`, `output`, `parameter`, `calculatedParameter`, ...
    pub kind: String,
    pub var_type: VarType,
    pub unit: Option<String>,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Binding {
    /// A `.ssv` file, relative to the SSD.
    Source(String),
    Inline(ParameterSet),
}

#[derive(Clone, Debug, PartialEq)]
pub struct Component {
    pub name: String,
    /// The FMU, relative to the SSD (`resources/X.fmu` inside an SSP).
    pub source: String,
    pub connectors: Vec<Connector>,
    pub bindings: Vec<Binding>,
}

/// One end of a connection: an element's connector, or the system's own
/// when `element` is `None`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct End {
    pub element: Option<String>,
    pub connector: String,
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Connection {
    pub start: End,
    pub end: End,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DefaultExperiment {
    pub start_time: f64,
    pub stop_time: f64,
    /// The communication step, as the OSP annotation libcosim reads.
    pub base_step: Option<f64>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Ssd {
    pub name: String,
    pub description: String,
    pub generation_tool: String,
    pub system_connectors: Vec<Connector>,
    pub components: Vec<Component>,
    pub connections: Vec<Connection>,
    pub default_experiment: Option<DefaultExperiment>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Parameter {
    pub name: String,
    pub value: Value,
    pub unit: Option<String>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct ParameterSet {
    pub name: String,
    pub description: String,
    pub parameters: Vec<Parameter>,
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

fn type_tag(t: VarType) -> &'static str {
    match t {
        VarType::Real => "Real",
        VarType::Integer => "Integer",
        VarType::Boolean => "Boolean",
        VarType::String => "String",
        VarType::Enumeration => "Enumeration",
    }
}

fn write_connectors(s: &mut String, indent: &str, connectors: &[Connector]) {
    if connectors.is_empty() {
        return;
    }
    let _ = writeln!(s, "{indent}<ssd:Connectors>");
    for c in connectors {
        let unit = c.unit.as_ref().map(|u| format!(" unit=\"{}\"", escape(u))).unwrap_or_default();
        let _ = writeln!(
            s,
            "{indent}  <ssd:Connector name=\"{}\" kind=\"{}\"><ssc:{}{unit}/></ssd:Connector>",
            escape(&c.name),
            escape(&c.kind),
            type_tag(c.var_type)
        );
    }
    let _ = writeln!(s, "{indent}</ssd:Connectors>");
}

fn end_attributes(prefix: &str, end: &End) -> String {
    let element = end.element.as_ref().map(|e| format!(" {prefix}Element=\"{}\"", escape(e))).unwrap_or_default();
    format!("{element} {prefix}Connector=\"{}\"", escape(&end.connector))
}

fn value_xml(v: Value, unit: &Option<String>) -> String {
    let unit = unit.as_ref().map(|u| format!(" unit=\"{}\"", escape(u))).unwrap_or_default();
    match v {
        Value::Real(x) => format!("<ssv:Real value=\"{x:?}\"{unit}/>"),
        Value::Integer(x) => format!("<ssv:Integer value=\"{x}\"/>"),
        Value::Boolean(x) => format!("<ssv:Boolean value=\"{x}\"/>"),
    }
}

impl ParameterSet {
    /// The set as the body of a `.ssv` file or of inline `ParameterValues`.
    fn write(&self, s: &mut String, indent: &str, namespaces: bool) {
        let ns = if namespaces { format!(" xmlns:ssv=\"{NS_SSV}\" xmlns:ssc=\"{NS_SSC}\"") } else { String::new() };
        let _ = writeln!(s, "{indent}<ssv:ParameterSet{ns} version=\"1.0\" name=\"{}\">", escape(&self.name));
        if !self.description.is_empty() {
            let _ = writeln!(s, "{indent}  <!-- {} -->", self.description.replace("--", "-"));
        }
        let _ = writeln!(s, "{indent}  <ssv:Parameters>");
        for p in &self.parameters {
            let _ = writeln!(
                s,
                "{indent}    <ssv:Parameter name=\"{}\">{}</ssv:Parameter>",
                escape(&p.name),
                value_xml(p.value, &p.unit)
            );
        }
        let _ = writeln!(s, "{indent}  </ssv:Parameters>");
        let _ = writeln!(s, "{indent}</ssv:ParameterSet>");
    }

    pub fn to_ssv(&self) -> String {
        let mut s = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
        self.write(&mut s, "", true);
        s
    }

    pub fn parse_ssv(xml: &str) -> Result<ParameterSet, String> {
        let doc = roxmltree::Document::parse(xml).map_err(|e| format!("parameter set: {e}"))?;
        let root = doc.root_element();
        if !(root.has_tag_name((NS_SSV, "ParameterSet"))) {
            return Err(format!(
                "parameter set: the root element is {:?}, not ssv:ParameterSet",
                root.tag_name().name()
            ));
        }
        parse_parameter_set(root)
    }
}

fn parse_parameter_set(node: roxmltree::Node) -> Result<ParameterSet, String> {
    let name = node.attribute("name").unwrap_or_default().to_string();
    let mut parameters = Vec::new();
    let list = node.children().find(|n| n.has_tag_name((NS_SSV, "Parameters")));
    for p in list.iter().flat_map(|l| l.children().filter(|n| n.has_tag_name((NS_SSV, "Parameter")))) {
        let pname = p.attribute("name").ok_or(format!("parameter set {name}: a Parameter without name"))?.to_string();
        let typed = p.children().find(|n| n.is_element()).ok_or(format!("parameter {pname}: no value"))?;
        let text = typed.attribute("value").ok_or(format!("parameter {pname}: no value attribute"))?;
        let bad = |e: String| format!("parameter {pname}: value `{text}`: {e}");
        let value = match typed.tag_name().name() {
            "Real" => Value::Real(text.parse().map_err(|e: std::num::ParseFloatError| bad(e.to_string()))?),
            "Integer" => Value::Integer(text.parse().map_err(|e: std::num::ParseIntError| bad(e.to_string()))?),
            "Boolean" => Value::Boolean(match text {
                "true" | "1" => true,
                "false" | "0" => false,
                _ => return Err(bad("not a Boolean".into())),
            }),
            other => return Err(format!("parameter {pname}: {other} values are not supported")),
        };
        parameters.push(Parameter { name: pname, value, unit: typed.attribute("unit").map(str::to_string) });
    }
    Ok(ParameterSet { name, description: String::new(), parameters })
}

/// The first child element `ssd:<name>` of `n`.
fn child<'a, 'i>(n: roxmltree::Node<'a, 'i>, name: &str) -> Option<roxmltree::Node<'a, 'i>> {
    n.children().find(|c| c.has_tag_name((NS_SSD, name)))
}

impl Ssd {
    pub fn to_xml(&self) -> String {
        let mut s = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
        let _ = writeln!(
            s,
            "<ssd:SystemStructureDescription xmlns:ssd=\"{NS_SSD}\" xmlns:ssc=\"{NS_SSC}\" xmlns:ssv=\"{NS_SSV}\" xmlns:osp=\"{NS_OSP}\" xmlns:oms=\"{NS_OMS}\"\n    \
             version=\"1.0\" name=\"{}\" generationTool=\"{}\">",
            escape(&self.name),
            escape(&self.generation_tool)
        );
        let _ =
            writeln!(s, "  <ssd:System name=\"{}\" description=\"{}\">", escape(&self.name), escape(&self.description));
        write_connectors(&mut s, "    ", &self.system_connectors);
        let _ = writeln!(s, "    <ssd:Elements>");
        for c in &self.components {
            let _ = writeln!(
                s,
                "      <ssd:Component name=\"{}\" type=\"application/x-fmu-sharedlibrary\" source=\"{}\">",
                escape(&c.name),
                escape(&c.source)
            );
            write_connectors(&mut s, "        ", &c.connectors);
            if !c.bindings.is_empty() {
                let _ = writeln!(s, "        <ssd:ParameterBindings>");
                for b in &c.bindings {
                    match b {
                        Binding::Source(src) => {
                            let _ = writeln!(s, "          <ssd:ParameterBinding source=\"{}\"/>", escape(src));
                        }
                        Binding::Inline(set) => {
                            let _ = writeln!(s, "          <ssd:ParameterBinding>\n            <ssd:ParameterValues>");
                            set.write(&mut s, "              ", false);
                            let _ =
                                writeln!(s, "            </ssd:ParameterValues>\n          </ssd:ParameterBinding>");
                        }
                    }
                }
                let _ = writeln!(s, "        </ssd:ParameterBindings>");
            }
            let _ = writeln!(s, "      </ssd:Component>");
        }
        let _ = writeln!(s, "    </ssd:Elements>");
        if !self.connections.is_empty() {
            let _ = writeln!(s, "    <ssd:Connections>");
            for c in &self.connections {
                let _ = writeln!(
                    s,
                    "      <ssd:Connection{}{}/>",
                    end_attributes("start", &c.start),
                    end_attributes("end", &c.end)
                );
            }
            let _ = writeln!(s, "    </ssd:Connections>");
        }
        if let Some(h) = self.default_experiment.as_ref().and_then(|ex| ex.base_step) {
            // A co-simulation of the components at the base step, as OMSimulator
            // names it; OMSimulator passes the tolerance to every fmi2SetupExperiment
            // as defined, so it is the driveline's own default, which changes nothing.
            let tolerance = driveline_clunk::model::params::DEFAULT_TOLERANCE;
            let _ = writeln!(
                s,
                "    <ssd:Annotations>\n      <ssc:Annotation type=\"org.openmodelica\">\n        <oms:Annotations>\n          \
                 <oms:SimulationInformation>\n            <oms:FixedStepMaster description=\"oms-ma\" stepSize=\"{h:?}\" \
                 absoluteTolerance=\"{tolerance:?}\" relativeTolerance=\"{tolerance:?}\"/>\n          \
                 </oms:SimulationInformation>\n        </oms:Annotations>\n      </ssc:Annotation>\n    </ssd:Annotations>"
            );
        }
        let _ = writeln!(s, "  </ssd:System>");
        if let Some(ex) = &self.default_experiment {
            let _ =
                write!(s, "  <ssd:DefaultExperiment startTime=\"{:?}\" stopTime=\"{:?}\"", ex.start_time, ex.stop_time);
            match ex.base_step {
                Some(h) => {
                    let _ = writeln!(
                        s,
                        ">\n    <ssd:Annotations>\n      <ssc:Annotation type=\"com.opensimulationplatform\">\n        \
                         <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize=\"{h:?}\"/></osp:Algorithm>\n      \
                         </ssc:Annotation>\n    </ssd:Annotations>\n  </ssd:DefaultExperiment>"
                    );
                }
                None => {
                    let _ = writeln!(s, "/>");
                }
            }
        }
        let _ = writeln!(s, "</ssd:SystemStructureDescription>");
        s
    }

    pub fn parse(xml: &str) -> Result<Ssd, String> {
        let doc = roxmltree::Document::parse(xml).map_err(|e| format!("SSD: {e}"))?;
        let root = doc.root_element();
        if !root.has_tag_name((NS_SSD, "SystemStructureDescription")) {
            return Err("SSD: the root element is not ssd:SystemStructureDescription".into());
        }
        let version = root.attribute("version").unwrap_or_default();
        if version != "1.0" {
            return Err(format!("SSD: version `{version}`; this reader knows SSP 1.0"));
        }
        let system = child(root, "System").ok_or("SSD: no ssd:System")?;
        let connectors = |n: roxmltree::Node| -> Result<Vec<Connector>, String> {
            let mut out = Vec::new();
            for c in child(n, "Connectors")
                .iter()
                .flat_map(|cs| cs.children().filter(|c| c.has_tag_name((NS_SSD, "Connector"))))
            {
                let name = c.attribute("name").ok_or("SSD: a Connector without name")?.to_string();
                let typed = c.children().find(|t| t.is_element() && t.tag_name().namespace() == Some(NS_SSC));
                let var_type = match typed.map(|t| t.tag_name().name()) {
                    Some("Real") | None => VarType::Real,
                    Some("Integer") => VarType::Integer,
                    Some("Boolean") => VarType::Boolean,
                    Some("String") => VarType::String,
                    Some("Enumeration") => VarType::Enumeration,
                    Some(other) => return Err(format!("connector {name}: unknown type {other}")),
                };
                out.push(Connector {
                    kind: c.attribute("kind").unwrap_or("inout").to_string(),
                    unit: typed.and_then(|t| t.attribute("unit")).map(str::to_string),
                    name,
                    var_type,
                });
            }
            Ok(out)
        };
        let mut components = Vec::new();
        for e in child(system, "Elements").iter().flat_map(|es| es.children().filter(|n| n.is_element())) {
            if !e.has_tag_name((NS_SSD, "Component")) {
                return Err(format!("SSD: element <{}> is not supported (components only)", e.tag_name().name()));
            }
            let name = e.attribute("name").ok_or("SSD: a Component without name")?.to_string();
            let source = e.attribute("source").ok_or(format!("component {name}: no source"))?.to_string();
            let mut bindings = Vec::new();
            for b in child(e, "ParameterBindings")
                .iter()
                .flat_map(|bs| bs.children().filter(|n| n.has_tag_name((NS_SSD, "ParameterBinding"))))
            {
                if let Some(src) = b.attribute("source") {
                    bindings.push(Binding::Source(src.to_string()));
                } else if let Some(set) = child(b, "ParameterValues")
                    .and_then(|v| v.children().find(|n| n.has_tag_name((NS_SSV, "ParameterSet"))))
                {
                    bindings.push(Binding::Inline(parse_parameter_set(set)?));
                }
            }
            components.push(Component { connectors: connectors(e)?, name, source, bindings });
        }
        let mut connections = Vec::new();
        for c in child(system, "Connections")
            .iter()
            .flat_map(|cs| cs.children().filter(|n| n.has_tag_name((NS_SSD, "Connection"))))
        {
            let end = |prefix: &str| -> Result<End, String> {
                Ok(End {
                    element: c.attribute(format!("{prefix}Element").as_str()).map(str::to_string),
                    connector: c
                        .attribute(format!("{prefix}Connector").as_str())
                        .ok_or(format!("a Connection without {prefix}Connector"))?
                        .to_string(),
                })
            };
            connections.push(Connection { start: end("start")?, end: end("end")? });
        }
        let default_experiment = match child(root, "DefaultExperiment") {
            None => None,
            Some(ex) => {
                let time = |name: &str, default: f64| -> Result<f64, String> {
                    ex.attribute(name).map_or(Ok(default), |v| {
                        v.parse().map_err(|_| format!("DefaultExperiment {name} `{v}` is not a number"))
                    })
                };
                let base_step = ex
                    .descendants()
                    .find(|n| n.has_tag_name((NS_OSP, "FixedStepAlgorithm")))
                    .and_then(|n| n.attribute("baseStepSize"))
                    .map(|v| v.parse().map_err(|_| format!("baseStepSize `{v}` is not a number")))
                    .transpose()?;
                Some(DefaultExperiment {
                    start_time: time("startTime", 0.0)?,
                    stop_time: time("stopTime", f64::NAN)?,
                    base_step,
                })
            }
        };
        Ok(Ssd {
            name: root.attribute("name").unwrap_or_default().to_string(),
            description: system.attribute("description").unwrap_or_default().to_string(),
            generation_tool: root.attribute("generationTool").unwrap_or_default().to_string(),
            system_connectors: connectors(system)?,
            components,
            connections,
            default_experiment,
        })
    }

    #[cfg(test)]
    pub fn component(&self, name: &str) -> Option<&Component> {
        self.components.iter().find(|c| c.name == name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn real(name: &str, kind: &str) -> Connector {
        Connector { name: name.into(), kind: kind.into(), var_type: VarType::Real, unit: Some("N.m".into()) }
    }

    fn example() -> Ssd {
        let set = ParameterSet {
            name: "fast".into(),
            description: String::new(),
            parameters: vec![
                Parameter { name: "k".into(), value: Value::Integer(2), unit: None },
                Parameter { name: "g".into(), value: Value::Real(1.5e-3), unit: Some("s".into()) },
                Parameter { name: "on".into(), value: Value::Boolean(true), unit: None },
            ],
        };
        Ssd {
            name: "S & T".into(),
            description: "a <test> system".into(),
            generation_tool: "tool".into(),
            system_connectors: vec![real("u", "input")],
            components: vec![
                Component {
                    name: "a".into(),
                    source: "resources/A.fmu".into(),
                    connectors: vec![real("x", "input"), real("y", "output")],
                    bindings: vec![Binding::Source("resources/a.ssv".into()), Binding::Inline(set)],
                },
                Component {
                    name: "b".into(),
                    source: "resources/B.fmu".into(),
                    connectors: vec![real("x", "input"), real("y", "output")],
                    bindings: vec![],
                },
            ],
            connections: vec![
                Connection {
                    start: End { element: None, connector: "u".into() },
                    end: End { element: Some("a".into()), connector: "x".into() },
                },
                Connection {
                    start: End { element: Some("a".into()), connector: "y".into() },
                    end: End { element: Some("b".into()), connector: "x".into() },
                },
            ],
            default_experiment: Some(DefaultExperiment { start_time: 0.0, stop_time: 0.6, base_step: Some(1e-3) }),
        }
    }

    #[test]
    fn an_ssd_reads_back_as_written() {
        let ssd = example();
        let xml = ssd.to_xml();
        assert!(xml.contains("version=\"1.0\""));
        // The system input's connection has no startElement.
        assert!(xml.contains("<ssd:Connection startConnector=\"u\" endElement=\"a\" endConnector=\"x\"/>"), "{xml}");
        assert_eq!(Ssd::parse(&xml).unwrap(), ssd);
    }

    #[test]
    fn a_parameter_set_reads_back_as_written() {
        let Binding::Inline(set) = &example().components[0].bindings[1] else { unreachable!() };
        assert_eq!(&ParameterSet::parse_ssv(&set.to_ssv()).unwrap(), set);
    }

    #[test]
    fn other_versions_and_elements_are_refused() {
        let xml = example().to_xml();
        assert!(Ssd::parse(&xml.replace("version=\"1.0\" name", "version=\"2.0\" name")).is_err());
        let nested = xml
            .replace("<ssd:Component name=\"b\"", "<ssd:System name=\"b\"")
            .replace("</ssd:Component>\n    </ssd:Elements>", "</ssd:System>\n    </ssd:Elements>");
        let err = Ssd::parse(&nested).unwrap_err();
        assert!(err.contains("not supported"), "{err}");
    }
}
