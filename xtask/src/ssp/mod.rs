//! `cargo xtask ssp`: the closed loop of DrivelineClunk and EngineEcu as
//! SSP 1.0 archives in `target/fmu/`, one per anti-jerk mode,
//! `DrivelineWithEcu_<mode>.ssp` (off, shaping, damping, both), and the
//! default `DrivelineWithEcu.ssp`, which runs `off` (the reference, and the
//! ECU's own start value). Each holds:
//!
//! - `SystemStructure.ssd`: components `ecu` (EngineEcu) and `driveline`
//!   (DrivelineClunk), each with a connector for every input and output of its
//!   FMU, the three connections of the loop, exactly one parameter binding (the
//!   archive's mode, on `ecu`), a default experiment (with the fixed-step
//!   annotation libcosim reads). It declares the driver demand as the system's
//!   input connector `driverTorqueDemand` (connector names are identifiers to
//!   OMSimulator, which refuses a dot), standing for `ecu.driver.torqueDemand`;
//! - `WithDriverInput.ssd`, the same system with that system connector wired
//!   to `ecu.driver.torqueDemand` by a connection without `startElement`, as
//!   SSP 1.0 writes a system input. libcosim 0.11 and Ecos 0.7 refuse such a
//!   connection (both require `startElement` to name a component), so it is
//!   kept out of the SSD they load;
//! - `resources/DrivelineClunk.fmu`, `resources/EngineEcu.fmu` and the mode's
//!   parameter set `resources/antiJerk_<mode>.ssv`.
//!
//! One archive per mode, not one SSD per mode in one archive: Ecos reads only
//! an archive's `SystemStructure.ssd`, and libcosim's archive loader too (it
//! takes another SSD only as a file of an unpacked archive). One binding per
//! system, so that no reading depends on the order of bindings (SSP 1.0 gives
//! a later binding priority; libcosim applies only the first; Ecos applies a
//! set only when it is named). Every system has its own name (OMSimulator keys
//! the systems it loads by name).
//!
//! The archives are reproducible (fixed entry order, timestamps, permissions).

pub mod ssd;

use std::io::Read;
use std::path::{Path, PathBuf};

use crate::fmu::{self, project_root};
use crate::importer::{Causality, ModelDescription, Value};
use ssd::{Binding, Component, Connection, Connector, DefaultExperiment, End, Parameter, ParameterSet, Ssd};

pub const SYSTEM_NAME: &str = "DrivelineWithEcu";
pub const DEFAULT_SSD: &str = "SystemStructure.ssd";
pub const WITH_DRIVER_INPUT_SSD: &str = "WithDriverInput.ssd";
pub const ECU: &str = "ecu";
pub const DRIVELINE: &str = "driveline";
/// The ECU input the driver demand drives.
pub const DRIVER_DEMAND_INPUT: &str = "driver.torqueDemand";
/// The system's input connector for it: [`connector_name`] of the input.
pub const DRIVER_DEMAND: &str = "driverTorqueDemand";
/// The ECU parameter each archive binds.
pub const MODE_PARAMETER: &str = "antiJerk.mode";
/// The mode of the default archive.
pub const DEFAULT_MODE: &str = "off";
/// docs/control.md §4: (start element, connector, end element, connector).
pub const CONNECTIONS: [(&str, &str, &str, &str); 3] = [
    (ECU, "engineTorque", DRIVELINE, "engineTorque"),
    (DRIVELINE, "speed.engine", ECU, "speed.engine"),
    (DRIVELINE, "speed.wheels", ECU, "speed.wheels"),
];
/// Run of the default experiment: the event at 0.1 s and 0.5 s after it.
pub const DEFAULT_STOP_TIME: f64 = 0.6;
pub const DEFAULT_STEP: f64 = 1e-3;

/// The anti-jerk parameter sets: `antiJerk.mode` value and set name.
pub const MODE_SETS: [(i32, &str, &str); 4] = [
    (0, "off", "anti-jerk functions off (the reference)"),
    (1, "shaping", "lash-zone torque shaping (feed-forward rate limiter)"),
    (2, "damping", "active surge damping (closed loop on engine minus referred wheel speed)"),
    (3, "both", "shaping and damping"),
];

/// The set name of an `antiJerk.mode` value.
pub fn mode_name(mode: i32) -> Option<&'static str> {
    MODE_SETS.iter().find(|m| m.0 == mode).map(|m| m.1)
}

pub fn mode_set_file(name: &str) -> String {
    format!("resources/antiJerk_{name}.ssv")
}

/// A system connector's name for a component variable: its dot-separated
/// parts joined in camel case (`driver.torqueDemand` -> `driverTorqueDemand`).
pub fn connector_name(variable: &str) -> String {
    let mut out = String::new();
    for (i, part) in variable.split('.').enumerate() {
        let mut chars = part.chars();
        match chars.next() {
            Some(c) if i > 0 => {
                out.extend(c.to_uppercase());
                out.push_str(chars.as_str());
            }
            _ => out.push_str(part),
        }
    }
    out
}

/// One archive: the mode it binds, and whether it is the default archive.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Variant {
    pub mode: &'static str,
    pub default: bool,
}

impl Variant {
    pub const DEFAULT: Variant = Variant { mode: DEFAULT_MODE, default: true };

    pub fn of_mode(mode: &'static str) -> Variant {
        Variant { mode, default: false }
    }

    /// The default archive, then one per mode.
    pub fn all() -> Vec<Variant> {
        std::iter::once(Variant::DEFAULT).chain(MODE_SETS.iter().map(|m| Variant::of_mode(m.1))).collect()
    }

    /// The archive's file name.
    pub fn file_name(self) -> String {
        format!("{}.ssp", self.system_name(false))
    }

    /// The name of its system (and of its SSD), unique over every SSD written.
    pub fn system_name(self, driver_connection: bool) -> String {
        let base = if self.default { SYSTEM_NAME.to_string() } else { format!("{SYSTEM_NAME}_{}", self.mode) };
        if driver_connection { format!("{base}_driverInput") } else { base }
    }
}

/// The archive of one mode.
pub fn mode_ssp_path(mode: &'static str) -> PathBuf {
    fmu_dir().join(Variant::of_mode(mode).file_name())
}

fn fmu_dir() -> PathBuf {
    project_root().join("target/fmu")
}

/// `cargo xtask ssp`: builds both FMUs and writes the archives.
pub fn run(args: &[String]) -> Result<(), String> {
    if let Some(a) = args.first() {
        return Err(format!("`ssp` takes no arguments, got `{a}`"));
    }
    for path in build()? {
        println!("wrote {}", path.display());
    }
    Ok(())
}

/// Builds both FMUs and packages every archive; returns their paths, the
/// default first.
pub fn build() -> Result<Vec<PathBuf>, String> {
    let (driveline, ecu) = fmu::build_all()?;
    let mut paths = Vec::new();
    for variant in Variant::all() {
        let out = fmu_dir().join(variant.file_name());
        write(&driveline, &ecu, variant, &out)?;
        paths.push(out);
    }
    Ok(paths)
}

fn read_entry(archive: &Path, name: &str) -> Result<Vec<u8>, String> {
    let file = std::fs::File::open(archive).map_err(|e| format!("opening {}: {e}", archive.display()))?;
    let mut zip = zip::ZipArchive::new(file).map_err(|e| format!("reading {}: {e}", archive.display()))?;
    let mut entry = zip.by_name(name).map_err(|e| format!("{} in {}: {e}", name, archive.display()))?;
    let mut bytes = Vec::new();
    entry.read_to_end(&mut bytes).map_err(|e| format!("{} in {}: {e}", name, archive.display()))?;
    Ok(bytes)
}

fn model_description(fmu: &Path) -> Result<ModelDescription, String> {
    let xml =
        String::from_utf8(read_entry(fmu, "modelDescription.xml")?).map_err(|e| format!("{}: {e}", fmu.display()))?;
    ModelDescription::parse(&xml).map_err(|e| format!("{}: {e}", fmu.display()))
}

/// A connector for every input and output of the FMU.
fn connectors(md: &ModelDescription) -> Vec<Connector> {
    md.variables
        .iter()
        .filter_map(|v| {
            let kind = match v.causality {
                Causality::Input => "input",
                Causality::Output => "output",
                _ => return None,
            };
            Some(Connector { name: v.name.clone(), kind: kind.into(), var_type: v.var_type, unit: v.unit.clone() })
        })
        .collect()
}

/// The parameter set of a mode, by its name.
pub fn mode_set(name: &str) -> Result<ParameterSet, String> {
    let &(mode, name, description) =
        MODE_SETS.iter().find(|m| m.1 == name).ok_or(format!("no anti-jerk mode `{name}`"))?;
    Ok(ParameterSet {
        name: name.into(),
        description: format!("EngineEcu: {description}"),
        parameters: vec![Parameter { name: MODE_PARAMETER.into(), value: Value::Integer(mode), unit: None }],
    })
}

/// The system of `variant`; with `driver_connection`, the system input wired to the ECU.
pub fn system(
    driveline: &ModelDescription,
    ecu: &ModelDescription,
    variant: Variant,
    driver_connection: bool,
) -> Result<Ssd, String> {
    let set = mode_set(variant.mode)?;
    let components = vec![
        Component {
            name: ECU.into(),
            source: format!("resources/{}.fmu", ecu.model_identifier),
            connectors: connectors(ecu),
            bindings: vec![Binding::Source(mode_set_file(&set.name))],
        },
        Component {
            name: DRIVELINE.into(),
            source: format!("resources/{}.fmu", driveline.model_identifier),
            connectors: connectors(driveline),
            bindings: vec![],
        },
    ];
    let demand = components[0]
        .connectors
        .iter()
        .find(|c| c.name == DRIVER_DEMAND_INPUT && c.kind == "input")
        .ok_or(format!("{} has no input {DRIVER_DEMAND_INPUT}", ecu.model_identifier))?
        .clone();
    let mut connections = Vec::new();
    if driver_connection {
        connections.push(Connection {
            start: End { element: None, connector: DRIVER_DEMAND.into() },
            end: End { element: Some(ECU.into()), connector: DRIVER_DEMAND_INPUT.into() },
        });
    }
    for (from, out, to, input) in CONNECTIONS {
        for (element, connector) in [(from, out), (to, input)] {
            let c = components.iter().find(|c| c.name == element).expect("a component of the system");
            if !c.connectors.iter().any(|k| k.name == connector) {
                return Err(format!("{element} ({}) has no connector {connector}", c.source));
            }
        }
        connections.push(Connection {
            start: End { element: Some(from.into()), connector: out.into() },
            end: End { element: Some(to.into()), connector: input.into() },
        });
    }
    let wiring = if driver_connection {
        format!("the system input {DRIVER_DEMAND} drives ecu.{DRIVER_DEMAND_INPUT}")
    } else {
        format!(
            "the system input {DRIVER_DEMAND} stands for ecu.{DRIVER_DEMAND_INPUT}, set there by the master \
             (this SSD leaves out the system-to-component connection, which libcosim and Ecos do not read; \
             {WITH_DRIVER_INPUT_SSD} has it)"
        )
    };
    Ok(Ssd {
        name: variant.system_name(driver_connection),
        description: format!(
            "Clunk driveline (3rd gear) closed with the engine and its control unit: ecu.engineTorque -> \
             driveline.engineTorque, driveline.speed.engine and driveline.speed.wheels -> ecu; {wiring}. \
             No output of either FMU depends directly on an input, so Jacobi or Gauss-Seidel (ecu first) \
             coupling has no algebraic loop. Anti-jerk mode: {} ({MODE_PARAMETER} = {}), the one parameter \
             binding; the other modes are the archives DrivelineWithEcu_<mode>.ssp.",
            set.name,
            set.parameters[0].value.as_f64()
        ),
        generation_tool: format!("clunk-fmu xtask {}", env!("CARGO_PKG_VERSION")),
        system_connectors: vec![Connector { name: DRIVER_DEMAND.into(), kind: "input".into(), ..demand }],
        components,
        connections,
        default_experiment: Some(DefaultExperiment {
            start_time: 0.0,
            stop_time: DEFAULT_STOP_TIME,
            base_step: Some(DEFAULT_STEP),
        }),
    })
}

/// Writes the archive of `variant` to `out` from the two packaged FMUs.
pub fn write(driveline_fmu: &Path, ecu_fmu: &Path, variant: Variant, out: &Path) -> Result<(), String> {
    let (driveline, ecu) = (model_description(driveline_fmu)?, model_description(ecu_fmu)?);
    let mut entries: Vec<(String, Vec<u8>)> = vec![
        (DEFAULT_SSD.into(), system(&driveline, &ecu, variant, false)?.to_xml().into_bytes()),
        (WITH_DRIVER_INPUT_SSD.into(), system(&driveline, &ecu, variant, true)?.to_xml().into_bytes()),
    ];
    for (md, path) in [(&ecu, ecu_fmu), (&driveline, driveline_fmu)] {
        let bytes = std::fs::read(path).map_err(|e| format!("reading {}: {e}", path.display()))?;
        entries.push((format!("resources/{}.fmu", md.model_identifier), bytes));
    }
    let set = mode_set(variant.mode)?;
    entries.push((mode_set_file(&set.name), set.to_ssv().into_bytes()));
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir).map_err(|e| format!("creating {}: {e}", dir.display()))?;
    }
    crate::archive::write(out, &entries)
}

#[cfg(test)]
mod tests {
    use super::*;

    const ECU_MD: &str = r#"<fmiModelDescription fmiVersion="2.0" modelName="EngineEcu" guid="{e}">
      <CoSimulation modelIdentifier="EngineEcu"/>
      <ModelVariables>
        <ScalarVariable name="driver.torqueDemand" valueReference="1" causality="input"><Real unit="N.m" start="-20"/></ScalarVariable>
        <ScalarVariable name="speed.engine" valueReference="2" causality="input"><Real unit="rad/s"/></ScalarVariable>
        <ScalarVariable name="speed.wheels" valueReference="3" causality="input"><Real unit="rad/s"/></ScalarVariable>
        <ScalarVariable name="engineTorque" valueReference="10" causality="output"><Real unit="N.m"/></ScalarVariable>
        <ScalarVariable name="ecu.tasks" valueReference="100" causality="output"><Integer/></ScalarVariable>
        <ScalarVariable name="antiJerk.mode" valueReference="1008" causality="parameter"><Integer start="0"/></ScalarVariable>
      </ModelVariables></fmiModelDescription>"#;
    const DRIVELINE_MD: &str = r#"<fmiModelDescription fmiVersion="2.0" modelName="DrivelineClunk" guid="{d}">
      <CoSimulation modelIdentifier="DrivelineClunk"/>
      <ModelVariables>
        <ScalarVariable name="engineTorque" valueReference="1" causality="input"><Real unit="N.m"/></ScalarVariable>
        <ScalarVariable name="speed.engine" valueReference="10" causality="output"><Real unit="rad/s"/></ScalarVariable>
        <ScalarVariable name="speed.wheels" valueReference="16" causality="output"><Real unit="rad/s"/></ScalarVariable>
      </ModelVariables></fmiModelDescription>"#;

    fn mds() -> (ModelDescription, ModelDescription) {
        (ModelDescription::parse(DRIVELINE_MD).unwrap(), ModelDescription::parse(ECU_MD).unwrap())
    }

    fn pairs(ssd: &Ssd) -> Vec<String> {
        ssd.connections
            .iter()
            .map(|c| {
                format!(
                    "{}.{} -> {}.{}",
                    c.start.element.as_deref().unwrap_or(""),
                    c.start.connector,
                    c.end.element.as_deref().unwrap_or(""),
                    c.end.connector
                )
            })
            .collect()
    }

    #[test]
    fn the_system_has_the_three_connections_and_the_driver_input() {
        let (d, e) = mds();
        let ssd = system(&d, &e, Variant::DEFAULT, false).unwrap();
        assert_eq!(
            pairs(&ssd),
            [
                "ecu.engineTorque -> driveline.engineTorque",
                "driveline.speed.engine -> ecu.speed.engine",
                "driveline.speed.wheels -> ecu.speed.wheels"
            ]
        );
        assert_eq!(ssd.system_connectors.len(), 1);
        assert_eq!(
            (ssd.system_connectors[0].name.as_str(), ssd.system_connectors[0].kind.as_str()),
            ("driverTorqueDemand", "input")
        );
        assert_eq!(ssd.system_connectors[0].unit.as_deref(), Some("N.m"));
        // Every input and output of an FMU is a connector, parameters are not.
        let ecu = ssd.component(ECU).unwrap();
        assert_eq!(ecu.connectors.len(), 5);
        assert_eq!(ecu.bindings, [Binding::Source("resources/antiJerk_off.ssv".into())]);

        let wired = system(&d, &e, Variant::DEFAULT, true).unwrap();
        assert_eq!(pairs(&wired)[0], ".driverTorqueDemand -> ecu.driver.torqueDemand");
        assert_eq!(pairs(&wired)[1..], pairs(&ssd)[..]);
    }

    #[test]
    fn each_system_binds_one_mode_under_its_own_name() {
        let (d, e) = mds();
        let mut names = Vec::new();
        for variant in Variant::all() {
            for wired in [false, true] {
                let ssd = system(&d, &e, variant, wired).unwrap();
                let ecu = ssd.component(ECU).unwrap();
                assert_eq!(ecu.bindings, [Binding::Source(mode_set_file(variant.mode))], "{}", ssd.name);
                assert!(ssd.component(DRIVELINE).unwrap().bindings.is_empty());
                names.push(ssd.name);
            }
        }
        assert_eq!(
            names[..4],
            [
                "DrivelineWithEcu",
                "DrivelineWithEcu_driverInput",
                "DrivelineWithEcu_off",
                "DrivelineWithEcu_off_driverInput"
            ]
        );
        let distinct: std::collections::BTreeSet<&String> = names.iter().collect();
        assert_eq!(distinct.len(), names.len(), "{names:?}");
        assert_eq!(Variant::DEFAULT.file_name(), "DrivelineWithEcu.ssp");
        assert_eq!(Variant::of_mode("damping").file_name(), "DrivelineWithEcu_damping.ssp");
    }

    #[test]
    fn system_connector_names_are_identifiers() {
        assert_eq!(connector_name(DRIVER_DEMAND_INPUT), DRIVER_DEMAND);
        assert_eq!(connector_name("engineTorque"), "engineTorque");
        assert_eq!(connector_name("lash.finalDrive.contact"), "lashFinalDriveContact");
        assert!(DRIVER_DEMAND.chars().all(|c| c.is_ascii_alphanumeric()));
    }

    #[test]
    fn a_missing_connector_stops_the_archive() {
        let (_, e) = mds();
        let d = ModelDescription::parse(&DRIVELINE_MD.replace("speed.wheels", "speed.road")).unwrap();
        let err = system(&d, &e, Variant::DEFAULT, false).unwrap_err();
        assert!(err.contains("speed.wheels"), "{err}");
    }

    #[test]
    fn one_parameter_set_per_mode() {
        let modes: Vec<(String, Value)> = MODE_SETS
            .iter()
            .map(|m| {
                let s = mode_set(m.1).unwrap();
                assert_eq!(s.parameters.len(), 1);
                (s.name.clone(), s.parameters[0].value)
            })
            .collect();
        assert_eq!(
            modes,
            [("off", 0), ("shaping", 1), ("damping", 2), ("both", 3)].map(|(n, m)| (n.to_string(), Value::Integer(m)))
        );
        assert_eq!(MODE_SETS.map(|m| mode_name(m.0)), MODE_SETS.map(|m| Some(m.1)));
        assert!(mode_set("fast").is_err());
    }
}
