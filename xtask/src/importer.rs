//! A general FMI 2.0 Co-Simulation importer: unpacks an .fmu, reads its model
//! description (every variable with its type, causality and start value, and
//! the direct dependencies of the outputs), loads the binary with `dlopen` and
//! calls it through the C ABI, exactly as a master would. Used by the main
//! job, the benchmarks, the report and the co-simulation master.

use std::collections::HashMap;
use std::ffi::{CStr, CString, c_char, c_void};
use std::path::{Path, PathBuf};

use driveline_clunk::fmu::types::*;
use libloading::Library;

/// The most inputs whose derivatives one `set_input_rates` call sets.
pub const MAX_RATE_INPUTS: usize = 16;

type InstantiateFn = unsafe extern "C" fn(
    fmi2String,
    fmi2Type,
    fmi2String,
    fmi2String,
    *const fmi2CallbackFunctions,
    fmi2Boolean,
    fmi2Boolean,
) -> fmi2Component;
type ComponentFn = unsafe extern "C" fn(fmi2Component) -> fmi2Status;
type FreeFn = unsafe extern "C" fn(fmi2Component);
type SetupFn =
    unsafe extern "C" fn(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real) -> fmi2Status;
type GetRealFn = unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Real) -> fmi2Status;
type SetRealFn = unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Real) -> fmi2Status;
type GetIntegerFn =
    unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Integer) -> fmi2Status;
type SetIntegerFn =
    unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Integer) -> fmi2Status;
type InputDerivativesFn = unsafe extern "C" fn(
    fmi2Component,
    *const fmi2ValueReference,
    usize,
    *const fmi2Integer,
    *const fmi2Real,
) -> fmi2Status;
type DoStepFn = unsafe extern "C" fn(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean) -> fmi2Status;
type StateOutFn = unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status;
type StateInFn = unsafe extern "C" fn(fmi2Component, fmi2FMUstate) -> fmi2Status;

/// The text of a logger message whose format string takes no arguments: the
/// project's FMUs pass their text as the format with every `%` doubled.
pub fn message_text(format: &str) -> String {
    format.replace("%%", "%")
}

/// Non-variadic stand-in for the variadic FMI logger. The FMUs pass no
/// arguments after the format, and on x86-64 / AArch64 Linux a variadic call
/// passes the fixed arguments in the same registers a plain call does.
unsafe extern "C" fn print_log(
    _env: fmi2ComponentEnvironment,
    instance: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    message: fmi2String,
) {
    let s = |p: *const c_char| {
        if p.is_null() { String::new() } else { unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned() }
    };
    eprintln!("[{}] {} status {status}: {}", s(instance), s(category), message_text(&s(message)));
}

/// The type of a scalar variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
    String,
    Enumeration,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
    Independent,
}

impl Causality {
    fn parse(s: &str) -> Option<Causality> {
        Some(match s {
            "parameter" => Causality::Parameter,
            "calculatedParameter" => Causality::CalculatedParameter,
            "input" => Causality::Input,
            "output" => Causality::Output,
            "local" => Causality::Local,
            "independent" => Causality::Independent,
            _ => return None,
        })
    }
}

/// A value of one of the types a master exchanges.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
}

impl Value {
    /// As a number (Booleans as 0 or 1), for tables and CSV.
    pub fn as_f64(self) -> f64 {
        match self {
            Value::Real(v) => v,
            Value::Integer(v) => f64::from(v),
            Value::Boolean(b) => f64::from(u8::from(b)),
        }
    }
}

/// A scalar variable of the model description.
#[derive(Clone, Debug)]
pub struct Variable {
    pub name: String,
    pub vr: u32,
    pub var_type: VarType,
    pub causality: Causality,
    /// `fixed`, `tunable`, `discrete`, `continuous` or `constant`.
    pub variability: String,
    /// The declared start value, as written.
    pub start: Option<String>,
    pub unit: Option<String>,
    /// For outputs, the inputs they depend on directly (ModelStructure);
    /// `None` when the description does not say, which means all of them.
    pub input_dependencies: Option<Vec<String>>,
}

impl Variable {
    /// A value of this variable's type parsed from text (an SSV value, a
    /// command-line setting).
    pub fn parse_value(&self, text: &str) -> Result<Value, String> {
        let bad = |e: String| format!("{}: `{text}` is not a valid {:?} value ({e})", self.name, self.var_type);
        match self.var_type {
            VarType::Real => {
                text.trim().parse().map(Value::Real).map_err(|e: std::num::ParseFloatError| bad(e.to_string()))
            }
            VarType::Integer | VarType::Enumeration => {
                text.trim().parse().map(Value::Integer).map_err(|e: std::num::ParseIntError| bad(e.to_string()))
            }
            VarType::Boolean => match text.trim() {
                "true" | "1" => Ok(Value::Boolean(true)),
                "false" | "0" => Ok(Value::Boolean(false)),
                _ => Err(bad("expected true, false, 1 or 0".into())),
            },
            VarType::String => Err(format!("{}: String variables are not supported by this importer", self.name)),
        }
    }
}

/// What a master needs of `modelDescription.xml`.
#[derive(Clone, Debug)]
pub struct ModelDescription {
    pub guid: String,
    pub model_identifier: String,
    /// In the order of ModelVariables.
    pub variables: Vec<Variable>,
}

impl ModelDescription {
    pub fn parse(xml: &str) -> Result<ModelDescription, String> {
        let doc = roxmltree::Document::parse(xml).map_err(|e| format!("modelDescription.xml: {e}"))?;
        let root = doc.root_element();
        let guid = root.attribute("guid").ok_or("modelDescription.xml has no guid")?.to_string();
        let model_identifier = root
            .children()
            .find(|n| n.has_tag_name("CoSimulation"))
            .and_then(|n| n.attribute("modelIdentifier"))
            .ok_or("modelDescription.xml has no CoSimulation modelIdentifier")?
            .to_string();
        let mut variables = Vec::new();
        for sv in root.descendants().filter(|n| n.has_tag_name("ScalarVariable")) {
            let name = sv.attribute("name").ok_or("a ScalarVariable has no name")?.to_string();
            let vr = sv
                .attribute("valueReference")
                .and_then(|v| v.parse().ok())
                .ok_or(format!("{name}: no valueReference"))?;
            let causality = match sv.attribute("causality") {
                None => Causality::Local,
                Some(c) => Causality::parse(c).ok_or(format!("{name}: unknown causality {c}"))?,
            };
            let typed = sv.children().find(|n| n.is_element()).ok_or(format!("{name}: no type element"))?;
            let var_type = match typed.tag_name().name() {
                "Real" => VarType::Real,
                "Integer" => VarType::Integer,
                "Boolean" => VarType::Boolean,
                "String" => VarType::String,
                "Enumeration" => VarType::Enumeration,
                other => return Err(format!("{name}: unknown type {other}")),
            };
            variables.push(Variable {
                name,
                vr,
                var_type,
                causality,
                variability: sv.attribute("variability").unwrap_or("continuous").to_string(),
                start: typed.attribute("start").map(str::to_string),
                unit: typed.attribute("unit").map(str::to_string),
                input_dependencies: None,
            });
        }
        let outputs = root
            .children()
            .find(|n| n.has_tag_name("ModelStructure"))
            .and_then(|ms| ms.children().find(|n| n.has_tag_name("Outputs")));
        let inputs: Vec<usize> = (0..variables.len()).filter(|&i| variables[i].causality == Causality::Input).collect();
        for unknown in outputs.iter().flat_map(|o| o.children().filter(|n| n.has_tag_name("Unknown"))) {
            let index: usize = unknown
                .attribute("index")
                .and_then(|i| i.parse().ok())
                .ok_or("ModelStructure: an Unknown without index")?;
            let i = index
                .checked_sub(1)
                .filter(|&i| i < variables.len())
                .ok_or(format!("ModelStructure: index {index} out of range"))?;
            let Some(deps) = unknown.attribute("dependencies") else { continue };
            let mut direct = Vec::new();
            for d in deps.split_whitespace() {
                let j: usize = d.parse().map_err(|_| format!("ModelStructure: dependency `{d}` is not an index"))?;
                if inputs.contains(&(j.wrapping_sub(1))) {
                    direct.push(variables[j - 1].name.clone());
                }
            }
            variables[i].input_dependencies = Some(direct);
        }
        Ok(ModelDescription { guid, model_identifier, variables })
    }
}

pub struct Fmu {
    /// The loaded binary; none for the driveline linked into this process.
    _lib: Option<Library>,
    _dir: PathBuf,
    pub guid: String,
    pub model_identifier: String,
    /// Every variable by name.
    pub variables: HashMap<String, Variable>,
    pub binary_size: u64,
    instantiate: InstantiateFn,
    free: FreeFn,
    setup: SetupFn,
    enter_init: ComponentFn,
    exit_init: ComponentFn,
    terminate: ComponentFn,
    get_real: GetRealFn,
    set_real: SetRealFn,
    get_integer: GetIntegerFn,
    set_integer: SetIntegerFn,
    get_boolean: GetIntegerFn,
    set_boolean: SetIntegerFn,
    set_input_derivatives: InputDerivativesFn,
    do_step: DoStepFn,
    get_state: StateOutFn,
    set_state: StateInFn,
    free_state: StateOutFn,
}

pub struct Instance<'a> {
    fmu: &'a Fmu,
    c: fmi2Component,
    _name: CString,
    _callbacks: Box<fmi2CallbackFunctions>,
}

fn check(status: fmi2Status, what: &str) -> Result<(), String> {
    if status == fmi2OK { Ok(()) } else { Err(format!("{what} returned status {status}")) }
}

impl Fmu {
    /// Unpacks `fmu` into `dir` (emptied first) and loads it.
    pub fn load(fmu: &Path, dir: &Path) -> Result<Fmu, String> {
        let _ = std::fs::remove_dir_all(dir);
        let file = std::fs::File::open(fmu).map_err(|e| format!("opening {}: {e}", fmu.display()))?;
        let mut archive = zip::ZipArchive::new(file).map_err(|e| format!("reading {}: {e}", fmu.display()))?;
        archive.extract(dir).map_err(|e| format!("unpacking {}: {e}", fmu.display()))?;
        let xml =
            std::fs::read_to_string(dir.join("modelDescription.xml")).map_err(|e| format!("{}: {e}", fmu.display()))?;
        let md = ModelDescription::parse(&xml).map_err(|e| format!("{}: {e}", fmu.display()))?;
        let so = dir.join("binaries/linux64").join(format!("{}.so", md.model_identifier));
        let binary_size = std::fs::metadata(&so).map_err(|e| format!("{}: {e}", so.display()))?.len();
        // SAFETY: loading the FMU's binary runs no initialisers of concern (a Rust cdylib).
        let lib = unsafe { Library::new(&so) }.map_err(|e| format!("loading {}: {e}", so.display()))?;
        macro_rules! sym {
            ($name:literal, $t:ty) => {
                // SAFETY: FMI 2.0 fixes the symbol's C signature.
                *unsafe { lib.get::<$t>($name) }
                    .map_err(|e| format!("symbol {}: {e}", String::from_utf8_lossy($name)))?
            };
        }
        Ok(Fmu {
            guid: md.guid,
            model_identifier: md.model_identifier,
            variables: md.variables.into_iter().map(|v| (v.name.clone(), v)).collect(),
            binary_size,
            instantiate: sym!(b"fmi2Instantiate", InstantiateFn),
            free: sym!(b"fmi2FreeInstance", FreeFn),
            setup: sym!(b"fmi2SetupExperiment", SetupFn),
            enter_init: sym!(b"fmi2EnterInitializationMode", ComponentFn),
            exit_init: sym!(b"fmi2ExitInitializationMode", ComponentFn),
            terminate: sym!(b"fmi2Terminate", ComponentFn),
            get_real: sym!(b"fmi2GetReal", GetRealFn),
            set_real: sym!(b"fmi2SetReal", SetRealFn),
            get_integer: sym!(b"fmi2GetInteger", GetIntegerFn),
            set_integer: sym!(b"fmi2SetInteger", SetIntegerFn),
            get_boolean: sym!(b"fmi2GetBoolean", GetIntegerFn),
            set_boolean: sym!(b"fmi2SetBoolean", SetIntegerFn),
            set_input_derivatives: sym!(b"fmi2SetRealInputDerivatives", InputDerivativesFn),
            do_step: sym!(b"fmi2DoStep", DoStepFn),
            get_state: sym!(b"fmi2GetFMUstate", StateOutFn),
            set_state: sym!(b"fmi2SetFMUstate", StateInFn),
            free_state: sym!(b"fmi2FreeFMUstate", StateOutFn),
            _lib: Some(lib),
            _dir: dir.to_path_buf(),
        })
    }

    /// DrivelineClunk built into this process, through the same exported
    /// functions the packaged binary has: for measurements a loaded library
    /// hides from the process (the heap allocations a call makes).
    pub fn driveline_in_process() -> Result<Fmu, String> {
        use driveline_clunk::fmu::exports as e;
        let md = ModelDescription::parse(&driveline_clunk::fmu::model_description_xml())?;
        Ok(Fmu {
            guid: md.guid,
            model_identifier: md.model_identifier,
            variables: md.variables.into_iter().map(|v| (v.name.clone(), v)).collect(),
            binary_size: 0,
            instantiate: e::fmi2Instantiate,
            free: e::fmi2FreeInstance,
            setup: e::fmi2SetupExperiment,
            enter_init: e::fmi2EnterInitializationMode,
            exit_init: e::fmi2ExitInitializationMode,
            terminate: e::fmi2Terminate,
            get_real: e::fmi2GetReal,
            set_real: e::fmi2SetReal,
            get_integer: e::fmi2GetInteger,
            set_integer: e::fmi2SetInteger,
            get_boolean: e::fmi2GetBoolean,
            set_boolean: e::fmi2SetBoolean,
            set_input_derivatives: e::fmi2SetRealInputDerivatives,
            do_step: e::fmi2DoStep,
            get_state: e::fmi2GetFMUstate,
            set_state: e::fmi2SetFMUstate,
            free_state: e::fmi2FreeFMUstate,
            _lib: None,
            _dir: PathBuf::new(),
        })
    }

    pub fn variable(&self, name: &str) -> Result<&Variable, String> {
        self.variables.get(name).ok_or_else(|| format!("{} has no variable {name}", self.model_identifier))
    }

    pub fn vr(&self, name: &str) -> Result<u32, String> {
        self.variable(name).map(|v| v.vr)
    }

    pub fn instantiate(&self, name: &str, logging: bool) -> Result<Instance<'_>, String> {
        let c_name = CString::new(name).map_err(|e| e.to_string())?;
        let guid = CString::new(self.guid.clone()).map_err(|e| e.to_string())?;
        // SAFETY: see `print_log`; the pointer types differ only in the variadic tail.
        type VariadicLogger =
            unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
        let logger: fmi2CallbackLogger =
            Some(unsafe { std::mem::transmute::<*const c_void, VariadicLogger>(print_log as *const c_void) });
        let callbacks = Box::new(fmi2CallbackFunctions {
            logger,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        });
        let c = unsafe {
            (self.instantiate)(
                c_name.as_ptr(),
                fmi2CoSimulation,
                guid.as_ptr(),
                c"".as_ptr(),
                &*callbacks,
                fmi2False,
                i32::from(logging),
            )
        };
        if c.is_null() {
            return Err(format!("fmi2Instantiate of {} returned NULL", self.model_identifier));
        }
        Ok(Instance { fmu: self, c, _name: c_name, _callbacks: callbacks })
    }
}

impl Instance<'_> {
    pub fn fmu(&self) -> &Fmu {
        self.fmu
    }
    pub fn setup(&mut self, start: f64, stop: Option<f64>) -> Result<(), String> {
        check(
            unsafe { (self.fmu.setup)(self.c, fmi2False, 0.0, start, i32::from(stop.is_some()), stop.unwrap_or(0.0)) },
            "fmi2SetupExperiment",
        )
    }
    pub fn enter_initialization(&mut self) -> Result<(), String> {
        check(unsafe { (self.fmu.enter_init)(self.c) }, "fmi2EnterInitializationMode")
    }
    pub fn exit_initialization(&mut self) -> Result<(), String> {
        check(unsafe { (self.fmu.exit_init)(self.c) }, "fmi2ExitInitializationMode")
    }
    pub fn terminate(&mut self) -> Result<(), String> {
        check(unsafe { (self.fmu.terminate)(self.c) }, "fmi2Terminate")
    }
    pub fn get_reals(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), String> {
        assert_eq!(vrs.len(), out.len());
        check(unsafe { (self.fmu.get_real)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) }, "fmi2GetReal")
    }
    pub fn set_reals(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), String> {
        assert_eq!(vrs.len(), values.len());
        check(unsafe { (self.fmu.set_real)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }, "fmi2SetReal")
    }
    pub fn get_integers(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<(), String> {
        assert_eq!(vrs.len(), out.len());
        check(unsafe { (self.fmu.get_integer)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) }, "fmi2GetInteger")
    }
    pub fn set_integers(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), String> {
        assert_eq!(vrs.len(), values.len());
        check(unsafe { (self.fmu.set_integer)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }, "fmi2SetInteger")
    }
    pub fn get_booleans(&mut self, vrs: &[u32], out: &mut [bool]) -> Result<(), String> {
        assert_eq!(vrs.len(), out.len());
        let mut raw = vec![fmi2False; vrs.len()];
        check(unsafe { (self.fmu.get_boolean)(self.c, vrs.as_ptr(), vrs.len(), raw.as_mut_ptr()) }, "fmi2GetBoolean")?;
        for (o, r) in out.iter_mut().zip(raw) {
            *o = r != fmi2False;
        }
        Ok(())
    }
    pub fn set_booleans(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), String> {
        assert_eq!(vrs.len(), values.len());
        let raw: Vec<fmi2Boolean> = values.iter().map(|&b| if b { fmi2True } else { fmi2False }).collect();
        check(unsafe { (self.fmu.set_boolean)(self.c, vrs.as_ptr(), vrs.len(), raw.as_ptr()) }, "fmi2SetBoolean")
    }
    /// The value of one variable, through the getter of its type.
    pub fn get(&mut self, v: &Variable) -> Result<Value, String> {
        let what = |e: String| format!("{} {}: {e}", self.fmu.model_identifier, v.name);
        match v.var_type {
            VarType::Real => {
                let mut x = [0.0];
                self.get_reals(&[v.vr], &mut x).map_err(what)?;
                Ok(Value::Real(x[0]))
            }
            VarType::Integer | VarType::Enumeration => {
                let mut x = [0];
                self.get_integers(&[v.vr], &mut x).map_err(what)?;
                Ok(Value::Integer(x[0]))
            }
            VarType::Boolean => {
                let mut x = [false];
                self.get_booleans(&[v.vr], &mut x).map_err(what)?;
                Ok(Value::Boolean(x[0]))
            }
            VarType::String => Err(what("String variables are not supported".into())),
        }
    }
    /// Sets one variable; the value's type must be the variable's.
    pub fn set(&mut self, v: &Variable, value: Value) -> Result<(), String> {
        let what = |e: String| format!("{} {}: {e}", self.fmu.model_identifier, v.name);
        match (v.var_type, value) {
            (VarType::Real, Value::Real(x)) => self.set_reals(&[v.vr], &[x]).map_err(what),
            (VarType::Integer | VarType::Enumeration, Value::Integer(x)) => {
                self.set_integers(&[v.vr], &[x]).map_err(what)
            }
            (VarType::Boolean, Value::Boolean(x)) => self.set_booleans(&[v.vr], &[x]).map_err(what),
            (t, value) => Err(what(format!("a {t:?} variable cannot take {value:?}"))),
        }
    }
    /// First-order input derivatives (the FMU ramps the input inside the step).
    /// First derivatives of Real inputs; at most [`MAX_RATE_INPUTS`] at once
    /// (no allocation: masters call this every communication step).
    pub fn set_input_rates(&mut self, vrs: &[u32], rates: &[f64]) -> Result<(), String> {
        if vrs.len() > MAX_RATE_INPUTS || rates.len() != vrs.len() {
            return Err(format!(
                "fmi2SetRealInputDerivatives: {} rates for {} inputs (at most {MAX_RATE_INPUTS})",
                rates.len(),
                vrs.len()
            ));
        }
        let orders = [1; MAX_RATE_INPUTS];
        check(
            unsafe {
                (self.fmu.set_input_derivatives)(self.c, vrs.as_ptr(), vrs.len(), orders.as_ptr(), rates.as_ptr())
            },
            "fmi2SetRealInputDerivatives",
        )
    }
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), String> {
        check(unsafe { (self.fmu.do_step)(self.c, t, h, fmi2True) }, "fmi2DoStep")
    }
    /// Saves the FMU state into `state` (a new one if null, else in place).
    pub fn get_state(&mut self, state: &mut fmi2FMUstate) -> Result<(), String> {
        check(unsafe { (self.fmu.get_state)(self.c, state) }, "fmi2GetFMUstate")
    }
    pub fn set_state(&mut self, state: fmi2FMUstate) -> Result<(), String> {
        check(unsafe { (self.fmu.set_state)(self.c, state) }, "fmi2SetFMUstate")
    }
    pub fn free_state(&mut self, state: &mut fmi2FMUstate) -> Result<(), String> {
        check(unsafe { (self.fmu.free_state)(self.c, state) }, "fmi2FreeFMUstate")
    }
}

impl Drop for Instance<'_> {
    fn drop(&mut self) {
        unsafe { (self.fmu.free)(self.c) };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn logger_text_undoubles_percent_signs() {
        assert_eq!(message_text("clamped at 100%% of the range"), "clamped at 100% of the range");
        assert_eq!(message_text("%%%%s"), "%%s");
        assert_eq!(message_text("no percent"), "no percent");
    }

    const DESCRIPTION: &str = r#"<?xml version="1.0"?>
<fmiModelDescription fmiVersion="2.0" modelName="M" guid="{g}">
  <CoSimulation modelIdentifier="M"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="1" causality="input"><Real start="2.5" unit="N.m"/></ScalarVariable>
    <ScalarVariable name="v" valueReference="2" causality="input"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="3" causality="output"><Real/></ScalarVariable>
    <ScalarVariable name="z" valueReference="4" causality="output"><Integer/></ScalarVariable>
    <ScalarVariable name="w" valueReference="5" causality="output"><Boolean/></ScalarVariable>
    <ScalarVariable name="k" valueReference="6" causality="parameter" variability="fixed"><Integer start="3"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="3" dependencies="2"/>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5"/>
    </Outputs>
  </ModelStructure>
</fmiModelDescription>"#;

    #[test]
    fn model_description_gives_types_causalities_and_direct_dependencies() {
        let md = ModelDescription::parse(DESCRIPTION).unwrap();
        assert_eq!(md.model_identifier, "M");
        let by_name: HashMap<_, _> = md.variables.iter().map(|v| (v.name.as_str(), v)).collect();
        assert_eq!(by_name["u"].var_type, VarType::Real);
        assert_eq!(by_name["u"].start.as_deref(), Some("2.5"));
        assert_eq!(by_name["u"].unit.as_deref(), Some("N.m"));
        assert_eq!(by_name["z"].var_type, VarType::Integer);
        assert_eq!(by_name["w"].var_type, VarType::Boolean);
        assert_eq!(by_name["k"].causality, Causality::Parameter);
        assert_eq!(by_name["k"].variability, "fixed");
        // y depends on v only; z on no input; w unstated (all inputs, by the standard).
        assert_eq!(by_name["y"].input_dependencies, Some(vec!["v".to_string()]));
        assert_eq!(by_name["z"].input_dependencies, Some(vec![]));
        assert_eq!(by_name["w"].input_dependencies, None);
    }

    #[test]
    fn values_parse_by_the_variables_type() {
        let md = ModelDescription::parse(DESCRIPTION).unwrap();
        let by_name: HashMap<_, _> = md.variables.iter().map(|v| (v.name.as_str(), v)).collect();
        assert_eq!(by_name["u"].parse_value("1e-3"), Ok(Value::Real(1e-3)));
        assert_eq!(by_name["k"].parse_value("2"), Ok(Value::Integer(2)));
        assert_eq!(by_name["w"].parse_value("true"), Ok(Value::Boolean(true)));
        assert!(by_name["k"].parse_value("2.5").is_err());
        assert!(by_name["w"].parse_value("yes").is_err());
    }
}
