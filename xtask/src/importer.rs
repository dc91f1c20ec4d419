//! A small FMI 2.0 Co-Simulation importer: unpacks an .fmu, reads its model
//! description, loads the binary with `dlopen` and calls it through the C ABI,
//! exactly as a master would. Used by the main job and the benchmarks.

use std::collections::HashMap;
use std::ffi::{CStr, CString, c_char, c_void};
use std::path::{Path, PathBuf};

use driveline_clunk::fmu::types::*;
use libloading::Library;

type InstantiateFn = unsafe extern "C" fn(fmi2String, fmi2Type, fmi2String, fmi2String, *const fmi2CallbackFunctions, fmi2Boolean, fmi2Boolean) -> fmi2Component;
type ComponentFn = unsafe extern "C" fn(fmi2Component) -> fmi2Status;
type FreeFn = unsafe extern "C" fn(fmi2Component);
type SetupFn = unsafe extern "C" fn(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real) -> fmi2Status;
type GetRealFn = unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Real) -> fmi2Status;
type SetRealFn = unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Real) -> fmi2Status;
type GetIntegerFn = unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Integer) -> fmi2Status;
type SetIntegerFn = unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Integer) -> fmi2Status;
type InputDerivativesFn =
    unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Integer, *const fmi2Real) -> fmi2Status;
type DoStepFn = unsafe extern "C" fn(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean) -> fmi2Status;
type StateOutFn = unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status;
type StateInFn = unsafe extern "C" fn(fmi2Component, fmi2FMUstate) -> fmi2Status;

/// Non-variadic stand-in for the variadic FMI logger. The FMU always passes its
/// text as `"%s", text`, and on x86-64 / AArch64 Linux a variadic call passes
/// these arguments in the same registers a plain call does.
unsafe extern "C" fn print_log(
    _env: fmi2ComponentEnvironment,
    instance: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    message: fmi2String,
    arg: *const c_char,
) {
    let s = |p: *const c_char| if p.is_null() { String::new() } else { unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned() };
    let text = if s(message) == "%s" { s(arg) } else { s(message) };
    eprintln!("[{}] {} status {status}: {text}", s(instance), s(category));
}

pub struct Variable {
    pub vr: u32,
}

pub struct Fmu {
    _lib: Library,
    _dir: PathBuf,
    pub guid: String,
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
    /// Unpacks `fmu` into `dir` and loads it.
    pub fn load(fmu: &Path, dir: &Path) -> Result<Fmu, String> {
        let _ = std::fs::remove_dir_all(dir);
        let file = std::fs::File::open(fmu).map_err(|e| format!("opening {}: {e}", fmu.display()))?;
        let mut archive = zip::ZipArchive::new(file).map_err(|e| format!("reading {}: {e}", fmu.display()))?;
        archive.extract(dir).map_err(|e| format!("unpacking {}: {e}", fmu.display()))?;
        let xml = std::fs::read_to_string(dir.join("modelDescription.xml")).map_err(|e| e.to_string())?;
        let doc = roxmltree::Document::parse(&xml).map_err(|e| format!("modelDescription.xml: {e}"))?;
        let root = doc.root_element();
        let guid = root.attribute("guid").ok_or("modelDescription.xml has no guid")?.to_string();
        let id = root
            .children()
            .find(|n| n.has_tag_name("CoSimulation"))
            .and_then(|n| n.attribute("modelIdentifier"))
            .ok_or("modelDescription.xml has no CoSimulation modelIdentifier")?
            .to_string();
        let mut variables = HashMap::new();
        for sv in root.descendants().filter(|n| n.has_tag_name("ScalarVariable")) {
            let name = sv.attribute("name").unwrap_or_default().to_string();
            let vr = sv.attribute("valueReference").and_then(|v| v.parse().ok()).ok_or(format!("{name}: no valueReference"))?;
            variables.insert(name, Variable { vr });
        }
        let so = dir.join("binaries/linux64").join(format!("{id}.so"));
        let binary_size = std::fs::metadata(&so).map_err(|e| e.to_string())?.len();
        // SAFETY: loading the FMU's binary runs no initialisers of concern (a Rust cdylib).
        let lib = unsafe { Library::new(&so) }.map_err(|e| format!("loading {}: {e}", so.display()))?;
        macro_rules! sym {
            ($name:literal, $t:ty) => {
                // SAFETY: FMI 2.0 fixes the symbol's C signature.
                *unsafe { lib.get::<$t>($name) }.map_err(|e| format!("symbol {}: {e}", String::from_utf8_lossy($name)))?
            };
        }
        Ok(Fmu {
            guid,
            variables,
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
            set_input_derivatives: sym!(b"fmi2SetRealInputDerivatives", InputDerivativesFn),
            do_step: sym!(b"fmi2DoStep", DoStepFn),
            get_state: sym!(b"fmi2GetFMUstate", StateOutFn),
            set_state: sym!(b"fmi2SetFMUstate", StateInFn),
            free_state: sym!(b"fmi2FreeFMUstate", StateOutFn),
            _lib: lib,
            _dir: dir.to_path_buf(),
        })
    }

    pub fn vr(&self, name: &str) -> Result<u32, String> {
        self.variables.get(name).map(|v| v.vr).ok_or_else(|| format!("the FMU has no variable {name}"))
    }

    pub fn instantiate(&self, name: &str, logging: bool) -> Result<Instance<'_>, String> {
        let c_name = CString::new(name).map_err(|e| e.to_string())?;
        let guid = CString::new(self.guid.clone()).map_err(|e| e.to_string())?;
        // SAFETY: see `print_log`; the pointer types differ only in the variadic tail.
        let logger: fmi2CallbackLogger = Some(unsafe { std::mem::transmute::<*const c_void, _>(print_log as *const c_void) });
        let callbacks = Box::new(fmi2CallbackFunctions {
            logger,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        });
        let c = unsafe {
            (self.instantiate)(c_name.as_ptr(), fmi2CoSimulation, guid.as_ptr(), c"".as_ptr(), &*callbacks, fmi2False, i32::from(logging))
        };
        if c.is_null() {
            return Err("fmi2Instantiate returned NULL".into());
        }
        Ok(Instance { fmu: self, c, _name: c_name, _callbacks: callbacks })
    }
}

impl Instance<'_> {
    pub fn setup(&mut self, start: f64, stop: Option<f64>) -> Result<(), String> {
        check(unsafe { (self.fmu.setup)(self.c, fmi2False, 0.0, start, i32::from(stop.is_some()), stop.unwrap_or(0.0)) }, "fmi2SetupExperiment")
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
    /// First-order input derivatives (the FMU ramps the input inside the step).
    pub fn set_input_rates(&mut self, vrs: &[u32], rates: &[f64]) -> Result<(), String> {
        let orders = vec![1; vrs.len()];
        check(
            unsafe { (self.fmu.set_input_derivatives)(self.c, vrs.as_ptr(), vrs.len(), orders.as_ptr(), rates.as_ptr()) },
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
