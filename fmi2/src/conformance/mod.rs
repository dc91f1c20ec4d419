//! What every FMU of this layer is checked for, by each model's own tests
//! through its exported C functions (feature `conformance`): a recording
//! logger, a heap counter, the FMI function table, and random call sequences
//! against the standard's state machines.

pub mod recorder;
pub mod sequences;

use crate::types::*;

/// The FMI 2.0 functions a conformance check calls, as an importer holds them.
#[derive(Clone, Copy)]
pub struct Api {
    pub instantiate: unsafe extern "C" fn(
        fmi2String,
        fmi2Type,
        fmi2String,
        fmi2String,
        *const fmi2CallbackFunctions,
        fmi2Boolean,
        fmi2Boolean,
    ) -> fmi2Component,
    pub free_instance: unsafe extern "C" fn(fmi2Component),
    pub setup_experiment:
        unsafe extern "C" fn(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real) -> fmi2Status,
    pub enter_initialization_mode: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    pub exit_initialization_mode: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    pub terminate: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    pub reset: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    pub get_real: unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Real) -> fmi2Status,
    pub set_real: unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Real) -> fmi2Status,
    pub get_fmu_state: unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status,
    pub set_fmu_state: unsafe extern "C" fn(fmi2Component, fmi2FMUstate) -> fmi2Status,
    pub free_fmu_state: unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status,
    pub serialized_fmu_state_size: unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut usize) -> fmi2Status,
    pub serialize_fmu_state: unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut fmi2Byte, usize) -> fmi2Status,
    pub deserialize_fmu_state:
        unsafe extern "C" fn(fmi2Component, *const fmi2Byte, usize, *mut fmi2FMUstate) -> fmi2Status,
    pub do_step: unsafe extern "C" fn(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean) -> fmi2Status,
    pub enter_event_mode: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    pub new_discrete_states: unsafe extern "C" fn(fmi2Component, *mut fmi2EventInfo) -> fmi2Status,
    pub enter_continuous_time_mode: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    pub completed_integrator_step:
        unsafe extern "C" fn(fmi2Component, fmi2Boolean, *mut fmi2Boolean, *mut fmi2Boolean) -> fmi2Status,
    pub set_time: unsafe extern "C" fn(fmi2Component, fmi2Real) -> fmi2Status,
    pub set_continuous_states: unsafe extern "C" fn(fmi2Component, *const fmi2Real, usize) -> fmi2Status,
    pub get_continuous_states: unsafe extern "C" fn(fmi2Component, *mut fmi2Real, usize) -> fmi2Status,
    pub get_derivatives: unsafe extern "C" fn(fmi2Component, *mut fmi2Real, usize) -> fmi2Status,
    pub get_event_indicators: unsafe extern "C" fn(fmi2Component, *mut fmi2Real, usize) -> fmi2Status,
    pub get_nominals_of_continuous_states: unsafe extern "C" fn(fmi2Component, *mut fmi2Real, usize) -> fmi2Status,
}

/// The [`Api`] of a model's exports module (the one `export_fmi2!` filled).
#[macro_export]
macro_rules! conformance_api {
    ($exports:path) => {{
        use $exports as e;
        $crate::conformance::Api {
            instantiate: e::fmi2Instantiate,
            free_instance: e::fmi2FreeInstance,
            setup_experiment: e::fmi2SetupExperiment,
            enter_initialization_mode: e::fmi2EnterInitializationMode,
            exit_initialization_mode: e::fmi2ExitInitializationMode,
            terminate: e::fmi2Terminate,
            reset: e::fmi2Reset,
            get_real: e::fmi2GetReal,
            set_real: e::fmi2SetReal,
            get_fmu_state: e::fmi2GetFMUstate,
            set_fmu_state: e::fmi2SetFMUstate,
            free_fmu_state: e::fmi2FreeFMUstate,
            serialized_fmu_state_size: e::fmi2SerializedFMUstateSize,
            serialize_fmu_state: e::fmi2SerializeFMUstate,
            deserialize_fmu_state: e::fmi2DeSerializeFMUstate,
            do_step: e::fmi2DoStep,
            enter_event_mode: e::fmi2EnterEventMode,
            new_discrete_states: e::fmi2NewDiscreteStates,
            enter_continuous_time_mode: e::fmi2EnterContinuousTimeMode,
            completed_integrator_step: e::fmi2CompletedIntegratorStep,
            set_time: e::fmi2SetTime,
            set_continuous_states: e::fmi2SetContinuousStates,
            get_continuous_states: e::fmi2GetContinuousStates,
            get_derivatives: e::fmi2GetDerivatives,
            get_event_indicators: e::fmi2GetEventIndicators,
            get_nominals_of_continuous_states: e::fmi2GetNominalsOfContinuousStates,
        }
    }};
}
