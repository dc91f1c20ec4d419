//! The exported FMI 2.0 functions and the hand-written C types match the
//! bindings that `fmi-sys` generates with bindgen from the standard's own
//! headers (fmi2TypesPlatform.h, fmi2FunctionTypes.h, fmi2Functions.h).
//!
//! Most of the proof is done by the compiler: each `const` below only
//! type-checks if the exported function has exactly the C signature of the
//! standard's `fmi2...TYPE` typedef. The runtime tests check the values of the
//! enumerations, the struct layouts, and that the built shared library exports
//! every one of the 44 symbols.

#![allow(non_snake_case)]

#[path = "common/fmi2_functions.rs"]
mod fmi2_functions;

use driveline_clunk::fmu::exports as fmu;
use driveline_clunk::fmu::types as ours;
use fmi_sys::fmi2 as std_fmi2;

// --- the 44 functions, against the standard's function typedefs ----------------------

// Common functions
const _: std_fmi2::fmi2GetTypesPlatformTYPE = Some(fmu::fmi2GetTypesPlatform);
const _: std_fmi2::fmi2GetVersionTYPE = Some(fmu::fmi2GetVersion);
const _: std_fmi2::fmi2SetDebugLoggingTYPE = Some(fmu::fmi2SetDebugLogging);
const _: std_fmi2::fmi2InstantiateTYPE = Some(instantiate_with_standard_callbacks);
const _: std_fmi2::fmi2FreeInstanceTYPE = Some(fmu::fmi2FreeInstance);
const _: std_fmi2::fmi2SetupExperimentTYPE = Some(fmu::fmi2SetupExperiment);
const _: std_fmi2::fmi2EnterInitializationModeTYPE = Some(fmu::fmi2EnterInitializationMode);
const _: std_fmi2::fmi2ExitInitializationModeTYPE = Some(fmu::fmi2ExitInitializationMode);
const _: std_fmi2::fmi2TerminateTYPE = Some(fmu::fmi2Terminate);
const _: std_fmi2::fmi2ResetTYPE = Some(fmu::fmi2Reset);
const _: std_fmi2::fmi2GetRealTYPE = Some(fmu::fmi2GetReal);
const _: std_fmi2::fmi2GetIntegerTYPE = Some(fmu::fmi2GetInteger);
const _: std_fmi2::fmi2GetBooleanTYPE = Some(fmu::fmi2GetBoolean);
const _: std_fmi2::fmi2GetStringTYPE = Some(fmu::fmi2GetString);
const _: std_fmi2::fmi2SetRealTYPE = Some(fmu::fmi2SetReal);
const _: std_fmi2::fmi2SetIntegerTYPE = Some(fmu::fmi2SetInteger);
const _: std_fmi2::fmi2SetBooleanTYPE = Some(fmu::fmi2SetBoolean);
const _: std_fmi2::fmi2SetStringTYPE = Some(fmu::fmi2SetString);
const _: std_fmi2::fmi2GetFMUstateTYPE = Some(fmu::fmi2GetFMUstate);
const _: std_fmi2::fmi2SetFMUstateTYPE = Some(fmu::fmi2SetFMUstate);
const _: std_fmi2::fmi2FreeFMUstateTYPE = Some(fmu::fmi2FreeFMUstate);
const _: std_fmi2::fmi2SerializedFMUstateSizeTYPE = Some(fmu::fmi2SerializedFMUstateSize);
const _: std_fmi2::fmi2SerializeFMUstateTYPE = Some(fmu::fmi2SerializeFMUstate);
const _: std_fmi2::fmi2DeSerializeFMUstateTYPE = Some(fmu::fmi2DeSerializeFMUstate);
const _: std_fmi2::fmi2GetDirectionalDerivativeTYPE = Some(fmu::fmi2GetDirectionalDerivative);

// Model Exchange functions
const _: std_fmi2::fmi2EnterEventModeTYPE = Some(fmu::fmi2EnterEventMode);
const _: std_fmi2::fmi2NewDiscreteStatesTYPE = Some(new_discrete_states_with_standard_event_info);
const _: std_fmi2::fmi2EnterContinuousTimeModeTYPE = Some(fmu::fmi2EnterContinuousTimeMode);
const _: std_fmi2::fmi2CompletedIntegratorStepTYPE = Some(fmu::fmi2CompletedIntegratorStep);
const _: std_fmi2::fmi2SetTimeTYPE = Some(fmu::fmi2SetTime);
const _: std_fmi2::fmi2SetContinuousStatesTYPE = Some(fmu::fmi2SetContinuousStates);
const _: std_fmi2::fmi2GetDerivativesTYPE = Some(fmu::fmi2GetDerivatives);
const _: std_fmi2::fmi2GetEventIndicatorsTYPE = Some(fmu::fmi2GetEventIndicators);
const _: std_fmi2::fmi2GetContinuousStatesTYPE = Some(fmu::fmi2GetContinuousStates);
const _: std_fmi2::fmi2GetNominalsOfContinuousStatesTYPE = Some(fmu::fmi2GetNominalsOfContinuousStates);

// Co-Simulation functions
const _: std_fmi2::fmi2SetRealInputDerivativesTYPE = Some(fmu::fmi2SetRealInputDerivatives);
const _: std_fmi2::fmi2GetRealOutputDerivativesTYPE = Some(fmu::fmi2GetRealOutputDerivatives);
const _: std_fmi2::fmi2DoStepTYPE = Some(fmu::fmi2DoStep);
const _: std_fmi2::fmi2CancelStepTYPE = Some(fmu::fmi2CancelStep);
const _: std_fmi2::fmi2GetStatusTYPE = Some(fmu::fmi2GetStatus);
const _: std_fmi2::fmi2GetRealStatusTYPE = Some(fmu::fmi2GetRealStatus);
const _: std_fmi2::fmi2GetIntegerStatusTYPE = Some(fmu::fmi2GetIntegerStatus);
const _: std_fmi2::fmi2GetBooleanStatusTYPE = Some(fmu::fmi2GetBooleanStatus);
const _: std_fmi2::fmi2GetStringStatusTYPE = Some(fmu::fmi2GetStringStatus);

// Two functions take a struct by pointer, and our struct is a distinct Rust
// type from bindgen's. Each gets an adapter whose signature is checked against
// the typedef above; inside it, the exported function is bound to a pointer
// type spelled out with the standard's scalar types, which only compiles if the
// signatures agree exactly apart from the struct. The struct layouts are
// checked in the tests below.

unsafe extern "C" fn instantiate_with_standard_callbacks(
    instanceName: std_fmi2::fmi2String,
    fmuType: std_fmi2::fmi2Type,
    fmuGUID: std_fmi2::fmi2String,
    fmuResourceLocation: std_fmi2::fmi2String,
    functions: *const std_fmi2::fmi2CallbackFunctions,
    visible: std_fmi2::fmi2Boolean,
    loggingOn: std_fmi2::fmi2Boolean,
) -> std_fmi2::fmi2Component {
    let exported: unsafe extern "C" fn(
        std_fmi2::fmi2String,
        std_fmi2::fmi2Type,
        std_fmi2::fmi2String,
        std_fmi2::fmi2String,
        *const ours::fmi2CallbackFunctions,
        std_fmi2::fmi2Boolean,
        std_fmi2::fmi2Boolean,
    ) -> std_fmi2::fmi2Component = fmu::fmi2Instantiate;
    // SAFETY: same arguments; the two callback structs have one layout.
    unsafe { exported(instanceName, fmuType, fmuGUID, fmuResourceLocation, functions.cast(), visible, loggingOn) }
}

unsafe extern "C" fn new_discrete_states_with_standard_event_info(
    c: std_fmi2::fmi2Component,
    fmi2eventInfo: *mut std_fmi2::fmi2EventInfo,
) -> std_fmi2::fmi2Status {
    let exported: unsafe extern "C" fn(std_fmi2::fmi2Component, *mut ours::fmi2EventInfo) -> std_fmi2::fmi2Status =
        fmu::fmi2NewDiscreteStates;
    // SAFETY: same arguments; the two event-info structs have one layout.
    unsafe { exported(c, fmi2eventInfo.cast()) }
}

// --- the scalar types: identity functions compile only for identical types ------------

const _: fn(ours::fmi2Component) -> std_fmi2::fmi2Component = |x| x;
const _: fn(ours::fmi2ComponentEnvironment) -> std_fmi2::fmi2ComponentEnvironment = |x| x;
const _: fn(ours::fmi2FMUstate) -> std_fmi2::fmi2FMUstate = |x| x;
const _: fn(ours::fmi2ValueReference) -> std_fmi2::fmi2ValueReference = |x| x;
const _: fn(ours::fmi2Real) -> std_fmi2::fmi2Real = |x| x;
const _: fn(ours::fmi2Integer) -> std_fmi2::fmi2Integer = |x| x;
const _: fn(ours::fmi2Boolean) -> std_fmi2::fmi2Boolean = |x| x;
const _: fn(ours::fmi2Char) -> std_fmi2::fmi2Char = |x| x;
const _: fn(ours::fmi2String) -> std_fmi2::fmi2String = |x| x;
const _: fn(ours::fmi2Byte) -> std_fmi2::fmi2Byte = |x| x;
const _: fn(ours::fmi2Status) -> std_fmi2::fmi2Status = |x| x;
const _: fn(ours::fmi2Type) -> std_fmi2::fmi2Type = |x| x;
const _: fn(ours::fmi2StatusKind) -> std_fmi2::fmi2StatusKind = |x| x;
const _: fn(ours::fmi2CallbackLogger) -> std_fmi2::fmi2CallbackLogger = |x| x;
const _: fn(ours::fmi2CallbackAllocateMemory) -> std_fmi2::fmi2CallbackAllocateMemory = |x| x;
const _: fn(ours::fmi2CallbackFreeMemory) -> std_fmi2::fmi2CallbackFreeMemory = |x| x;
const _: fn(ours::fmi2StepFinished) -> std_fmi2::fmi2StepFinished = |x| x;

/// Field by field, so every field's type must be identical too.
fn callbacks_from_ours(c: ours::fmi2CallbackFunctions) -> std_fmi2::fmi2CallbackFunctions {
    let ours::fmi2CallbackFunctions { logger, allocateMemory, freeMemory, stepFinished, componentEnvironment } = c;
    std_fmi2::fmi2CallbackFunctions { logger, allocateMemory, freeMemory, stepFinished, componentEnvironment }
}

fn event_info_from_ours(e: ours::fmi2EventInfo) -> std_fmi2::fmi2EventInfo {
    let ours::fmi2EventInfo {
        newDiscreteStatesNeeded,
        terminateSimulation,
        nominalsOfContinuousStatesChanged,
        valuesOfContinuousStatesChanged,
        nextEventTimeDefined,
        nextEventTime,
    } = e;
    std_fmi2::fmi2EventInfo {
        newDiscreteStatesNeeded,
        terminateSimulation,
        nominalsOfContinuousStatesChanged,
        valuesOfContinuousStatesChanged,
        nextEventTimeDefined,
        nextEventTime,
    }
}

#[test]
fn status_values_match_the_standard() {
    assert_eq!(ours::fmi2OK, std_fmi2::fmi2Status_fmi2OK);
    assert_eq!(ours::fmi2Warning, std_fmi2::fmi2Status_fmi2Warning);
    assert_eq!(ours::fmi2Discard, std_fmi2::fmi2Status_fmi2Discard);
    assert_eq!(ours::fmi2Error, std_fmi2::fmi2Status_fmi2Error);
    assert_eq!(ours::fmi2Fatal, std_fmi2::fmi2Status_fmi2Fatal);
    assert_eq!(ours::fmi2Pending, std_fmi2::fmi2Status_fmi2Pending);
}

#[test]
fn type_and_status_kind_values_match_the_standard() {
    assert_eq!(ours::fmi2ModelExchange, std_fmi2::fmi2Type_fmi2ModelExchange);
    assert_eq!(ours::fmi2CoSimulation, std_fmi2::fmi2Type_fmi2CoSimulation);
    assert_eq!(ours::fmi2DoStepStatus, std_fmi2::fmi2StatusKind_fmi2DoStepStatus);
    assert_eq!(ours::fmi2PendingStatus, std_fmi2::fmi2StatusKind_fmi2PendingStatus);
    assert_eq!(ours::fmi2LastSuccessfulTime, std_fmi2::fmi2StatusKind_fmi2LastSuccessfulTime);
    assert_eq!(ours::fmi2Terminated, std_fmi2::fmi2StatusKind_fmi2Terminated);
}

#[test]
fn boolean_values_match_the_standard() {
    // The header's #define gives bindgen an unsigned literal; the values are what matter.
    assert_eq!(ours::fmi2True as u32, std_fmi2::fmi2True);
    assert_eq!(ours::fmi2False as u32, std_fmi2::fmi2False);
}

#[test]
fn platform_and_version_strings_match_the_standard() {
    let platform = unsafe { std::ffi::CStr::from_ptr(fmu::fmi2GetTypesPlatform()) };
    let version = unsafe { std::ffi::CStr::from_ptr(fmu::fmi2GetVersion()) };
    assert_eq!(platform.to_bytes_with_nul(), std_fmi2::fmi2TypesPlatform);
    assert_eq!(version.to_bytes_with_nul(), std_fmi2::fmi2Version);
}

#[test]
fn instantiate_accepts_the_standard_callback_struct() {
    let functions = std_fmi2::fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    let guid = std::ffi::CString::new(driveline_clunk::fmu::GUID).expect("GUID has no NUL");
    let c = unsafe {
        instantiate_with_standard_callbacks(
            c"signatures".as_ptr(),
            std_fmi2::fmi2Type_fmi2CoSimulation,
            guid.as_ptr(),
            c"".as_ptr(),
            &functions,
            0,
            0,
        )
    };
    assert!(!c.is_null());
    let mut event_info = std_fmi2::fmi2EventInfo::default();
    // Co-Simulation only: the Model Exchange function answers with an error.
    assert_eq!(
        unsafe { new_discrete_states_with_standard_event_info(c, &mut event_info) },
        std_fmi2::fmi2Status_fmi2Error
    );
    unsafe { fmu::fmi2FreeInstance(c) };
}

/// Our struct and the standard's have the same size, alignment and field offsets.
macro_rules! assert_same_layout {
    ($ours:ty, $std:ty; $($field:ident),+ $(,)?) => {{
        use std::mem::{align_of, offset_of, size_of};
        assert_eq!(size_of::<$ours>(), size_of::<$std>(), "size of {}", stringify!($std));
        assert_eq!(align_of::<$ours>(), align_of::<$std>(), "alignment of {}", stringify!($std));
        $(assert_eq!(offset_of!($ours, $field), offset_of!($std, $field), "offset of {}", stringify!($field));)+
    }};
}

#[test]
fn callback_struct_has_the_standard_layout() {
    type Ours = ours::fmi2CallbackFunctions;
    type Std = std_fmi2::fmi2CallbackFunctions;
    assert_same_layout!(Ours, Std; logger, allocateMemory, freeMemory, stepFinished, componentEnvironment);

    let converted = callbacks_from_ours(Ours {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    });
    assert!(converted.logger.is_none() && converted.componentEnvironment.is_null());
}

#[test]
fn event_info_struct_has_the_standard_layout() {
    type Ours = ours::fmi2EventInfo;
    type Std = std_fmi2::fmi2EventInfo;
    assert_same_layout!(Ours, Std;
        newDiscreteStatesNeeded,
        terminateSimulation,
        nominalsOfContinuousStatesChanged,
        valuesOfContinuousStatesChanged,
        nextEventTimeDefined,
        nextEventTime,
    );

    let converted = event_info_from_ours(Ours {
        newDiscreteStatesNeeded: 1,
        terminateSimulation: 0,
        nominalsOfContinuousStatesChanged: 0,
        valuesOfContinuousStatesChanged: 0,
        nextEventTimeDefined: 1,
        nextEventTime: 2.5,
    });
    assert_eq!((converted.newDiscreteStatesNeeded, converted.nextEventTime), (1, 2.5));
}

/// The cdylib cargo built next to this test's own executable (same profile).
fn built_shared_library() -> std::path::PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    let deps = exe.parent().expect("the executable lives in target/<profile>/deps");
    let name = format!("{}driveline_clunk{}", std::env::consts::DLL_PREFIX, std::env::consts::DLL_SUFFIX);
    [deps.join(&name), deps.parent().expect("target/<profile>").join(&name)]
        .into_iter()
        .find(|p| p.exists())
        .unwrap_or_else(|| panic!("{name} not found beside {}", exe.display()))
}

#[test]
fn the_shared_library_exports_all_44_functions() {
    let path = built_shared_library();
    // SAFETY: the library is this crate's own cdylib; loading it runs no initialisers of concern.
    let binding =
        unsafe { std_fmi2::Fmi2Binding::new(&path) }.unwrap_or_else(|e| panic!("loading {}: {e}", path.display()));
    let resolved: [(&str, bool); 44] = [
        ("fmi2GetTypesPlatform", binding.fmi2GetTypesPlatform.is_ok()),
        ("fmi2GetVersion", binding.fmi2GetVersion.is_ok()),
        ("fmi2SetDebugLogging", binding.fmi2SetDebugLogging.is_ok()),
        ("fmi2Instantiate", binding.fmi2Instantiate.is_ok()),
        ("fmi2FreeInstance", binding.fmi2FreeInstance.is_ok()),
        ("fmi2SetupExperiment", binding.fmi2SetupExperiment.is_ok()),
        ("fmi2EnterInitializationMode", binding.fmi2EnterInitializationMode.is_ok()),
        ("fmi2ExitInitializationMode", binding.fmi2ExitInitializationMode.is_ok()),
        ("fmi2Terminate", binding.fmi2Terminate.is_ok()),
        ("fmi2Reset", binding.fmi2Reset.is_ok()),
        ("fmi2GetReal", binding.fmi2GetReal.is_ok()),
        ("fmi2GetInteger", binding.fmi2GetInteger.is_ok()),
        ("fmi2GetBoolean", binding.fmi2GetBoolean.is_ok()),
        ("fmi2GetString", binding.fmi2GetString.is_ok()),
        ("fmi2SetReal", binding.fmi2SetReal.is_ok()),
        ("fmi2SetInteger", binding.fmi2SetInteger.is_ok()),
        ("fmi2SetBoolean", binding.fmi2SetBoolean.is_ok()),
        ("fmi2SetString", binding.fmi2SetString.is_ok()),
        ("fmi2GetFMUstate", binding.fmi2GetFMUstate.is_ok()),
        ("fmi2SetFMUstate", binding.fmi2SetFMUstate.is_ok()),
        ("fmi2FreeFMUstate", binding.fmi2FreeFMUstate.is_ok()),
        ("fmi2SerializedFMUstateSize", binding.fmi2SerializedFMUstateSize.is_ok()),
        ("fmi2SerializeFMUstate", binding.fmi2SerializeFMUstate.is_ok()),
        ("fmi2DeSerializeFMUstate", binding.fmi2DeSerializeFMUstate.is_ok()),
        ("fmi2GetDirectionalDerivative", binding.fmi2GetDirectionalDerivative.is_ok()),
        ("fmi2EnterEventMode", binding.fmi2EnterEventMode.is_ok()),
        ("fmi2NewDiscreteStates", binding.fmi2NewDiscreteStates.is_ok()),
        ("fmi2EnterContinuousTimeMode", binding.fmi2EnterContinuousTimeMode.is_ok()),
        ("fmi2CompletedIntegratorStep", binding.fmi2CompletedIntegratorStep.is_ok()),
        ("fmi2SetTime", binding.fmi2SetTime.is_ok()),
        ("fmi2SetContinuousStates", binding.fmi2SetContinuousStates.is_ok()),
        ("fmi2GetDerivatives", binding.fmi2GetDerivatives.is_ok()),
        ("fmi2GetEventIndicators", binding.fmi2GetEventIndicators.is_ok()),
        ("fmi2GetContinuousStates", binding.fmi2GetContinuousStates.is_ok()),
        ("fmi2GetNominalsOfContinuousStates", binding.fmi2GetNominalsOfContinuousStates.is_ok()),
        ("fmi2SetRealInputDerivatives", binding.fmi2SetRealInputDerivatives.is_ok()),
        ("fmi2GetRealOutputDerivatives", binding.fmi2GetRealOutputDerivatives.is_ok()),
        ("fmi2DoStep", binding.fmi2DoStep.is_ok()),
        ("fmi2CancelStep", binding.fmi2CancelStep.is_ok()),
        ("fmi2GetStatus", binding.fmi2GetStatus.is_ok()),
        ("fmi2GetRealStatus", binding.fmi2GetRealStatus.is_ok()),
        ("fmi2GetIntegerStatus", binding.fmi2GetIntegerStatus.is_ok()),
        ("fmi2GetBooleanStatus", binding.fmi2GetBooleanStatus.is_ok()),
        ("fmi2GetStringStatus", binding.fmi2GetStringStatus.is_ok()),
    ];
    let names: Vec<&str> = resolved.iter().map(|(n, _)| *n).collect();
    assert_eq!(names, fmi2_functions::NAMES, "the checked list is the standard's list");
    let missing: Vec<&str> = resolved.iter().filter(|(_, ok)| !ok).map(|(n, _)| *n).collect();
    assert!(missing.is_empty(), "{} does not export {missing:?}", path.display());
}

#[test]
fn the_shared_library_reports_the_standard_platform_and_version() {
    let path = built_shared_library();
    // SAFETY: as above.
    let binding = unsafe { std_fmi2::Fmi2Binding::new(&path) }.expect("loading the shared library");
    let platform = unsafe { std::ffi::CStr::from_ptr(binding.fmi2GetTypesPlatform()) };
    let version = unsafe { std::ffi::CStr::from_ptr(binding.fmi2GetVersion()) };
    assert_eq!(platform.to_bytes_with_nul(), std_fmi2::fmi2TypesPlatform);
    assert_eq!(version.to_bytes_with_nul(), std_fmi2::fmi2Version);
}
