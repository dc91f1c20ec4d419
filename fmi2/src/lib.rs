//! The FMI 2.0 layer every FMU of this project is built on: the C types, the
//! instance state machines of Co-Simulation and Model Exchange, logging by
//! category, value-reference dispatch over a model's variable table, FMU
//! states and their serialisation, and the generated model description and
//! documentation page.
//!
//! A model implements [`model::Model`] and declares its variables once in a
//! [`variables::VariableTable`]; [`export_fmi2!`] then exports the 44 FMI 2.0
//! functions for it from the model's shared library.

#![allow(non_upper_case_globals)]

pub mod abi;
#[cfg(feature = "conformance")]
pub mod conformance;
pub mod counting_allocator;
pub mod ffi;
pub mod fnv;
pub mod guid;
pub mod instance;
pub mod logging;
pub mod model;
pub mod model_description;
pub mod snapshot;
pub mod types;
pub mod variables;

pub use model::{Clock, DefaultExperiment, Description, EventUpdate, InputValues, Model, ModelExchangeInfo};

/// Exports the FMI 2.0 functions under their standard names for model `$model`.
/// Invoke it once, in the crate that builds the model's shared library; each
/// function forwards to its generic implementation in [`abi`].
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty) => {
        use $crate::types::*;

        #[unsafe(no_mangle)]
        pub extern "C" fn fmi2GetTypesPlatform() -> *const fmi2Char {
            $crate::abi::get_types_platform()
        }
        #[unsafe(no_mangle)]
        pub extern "C" fn fmi2GetVersion() -> *const fmi2Char {
            $crate::abi::get_version()
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetDebugLogging(
            c: fmi2Component,
            loggingOn: fmi2Boolean,
            nCategories: usize,
            categories: *const fmi2String,
        ) -> fmi2Status {
            unsafe { $crate::abi::set_debug_logging::<$model>(c, loggingOn, nCategories, categories) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2Instantiate(
            instanceName: fmi2String,
            fmuType: fmi2Type,
            fmuGUID: fmi2String,
            _fmuResourceLocation: fmi2String,
            functions: *const fmi2CallbackFunctions,
            _visible: fmi2Boolean,
            loggingOn: fmi2Boolean,
        ) -> fmi2Component {
            unsafe { $crate::abi::instantiate::<$model>(instanceName, fmuType, fmuGUID, functions, loggingOn) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
            unsafe { $crate::abi::free_instance::<$model>(c) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetupExperiment(
            c: fmi2Component,
            toleranceDefined: fmi2Boolean,
            tolerance: fmi2Real,
            startTime: fmi2Real,
            stopTimeDefined: fmi2Boolean,
            stopTime: fmi2Real,
        ) -> fmi2Status {
            unsafe {
                $crate::abi::setup_experiment::<$model>(
                    c,
                    toleranceDefined,
                    tolerance,
                    startTime,
                    stopTimeDefined,
                    stopTime,
                )
            }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
            unsafe { $crate::abi::enter_initialization_mode::<$model>(c) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
            unsafe { $crate::abi::exit_initialization_mode::<$model>(c) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
            unsafe { $crate::abi::terminate::<$model>(c) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
            unsafe { $crate::abi::reset::<$model>(c) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetReal(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *mut fmi2Real,
        ) -> fmi2Status {
            unsafe { $crate::abi::get_real::<$model>(c, vr, nvr, value) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetInteger(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *mut fmi2Integer,
        ) -> fmi2Status {
            unsafe { $crate::abi::get_integer::<$model>(c, vr, nvr, value) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetBoolean(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *mut fmi2Boolean,
        ) -> fmi2Status {
            unsafe { $crate::abi::get_boolean::<$model>(c, vr, nvr, value) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetString(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *mut fmi2String,
        ) -> fmi2Status {
            unsafe { $crate::abi::get_string::<$model>(c, vr, nvr, value) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetReal(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *const fmi2Real,
        ) -> fmi2Status {
            unsafe { $crate::abi::set_real::<$model>(c, vr, nvr, value) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetInteger(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *const fmi2Integer,
        ) -> fmi2Status {
            unsafe { $crate::abi::set_integer::<$model>(c, vr, nvr, value) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetBoolean(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *const fmi2Boolean,
        ) -> fmi2Status {
            unsafe { $crate::abi::set_boolean::<$model>(c, vr, nvr, value) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetString(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *const fmi2String,
        ) -> fmi2Status {
            unsafe { $crate::abi::set_string::<$model>(c, vr, nvr, value) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status {
            unsafe { $crate::abi::get_fmu_state::<$model>(c, FMUstate) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status {
            unsafe { $crate::abi::set_fmu_state::<$model>(c, FMUstate) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2FreeFMUstate(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status {
            unsafe { $crate::abi::free_fmu_state::<$model>(c, FMUstate) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
            c: fmi2Component,
            FMUstate: fmi2FMUstate,
            size: *mut usize,
        ) -> fmi2Status {
            unsafe { $crate::abi::serialized_fmu_state_size::<$model>(c, FMUstate, size) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SerializeFMUstate(
            c: fmi2Component,
            FMUstate: fmi2FMUstate,
            serializedState: *mut fmi2Byte,
            size: usize,
        ) -> fmi2Status {
            unsafe { $crate::abi::serialize_fmu_state::<$model>(c, FMUstate, serializedState, size) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
            c: fmi2Component,
            serializedState: *const fmi2Byte,
            size: usize,
            FMUstate: *mut fmi2FMUstate,
        ) -> fmi2Status {
            unsafe { $crate::abi::deserialize_fmu_state::<$model>(c, serializedState, size, FMUstate) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
            c: fmi2Component,
            _vUnknown_ref: *const fmi2ValueReference,
            _nUnknown: usize,
            _vKnown_ref: *const fmi2ValueReference,
            _nKnown: usize,
            _dvKnown: *const fmi2Real,
            _dvUnknown: *mut fmi2Real,
        ) -> fmi2Status {
            unsafe { $crate::abi::get_directional_derivative::<$model>(c) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2EnterEventMode(c: fmi2Component) -> fmi2Status {
            unsafe { $crate::abi::enter_event_mode::<$model>(c) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2NewDiscreteStates(c: fmi2Component, eventInfo: *mut fmi2EventInfo) -> fmi2Status {
            unsafe { $crate::abi::new_discrete_states::<$model>(c, eventInfo) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(c: fmi2Component) -> fmi2Status {
            unsafe { $crate::abi::enter_continuous_time_mode::<$model>(c) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
            c: fmi2Component,
            noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
            enterEventMode: *mut fmi2Boolean,
            terminateSimulation: *mut fmi2Boolean,
        ) -> fmi2Status {
            unsafe {
                $crate::abi::completed_integrator_step::<$model>(
                    c,
                    noSetFMUStatePriorToCurrentPoint,
                    enterEventMode,
                    terminateSimulation,
                )
            }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetTime(c: fmi2Component, time: fmi2Real) -> fmi2Status {
            unsafe { $crate::abi::set_time::<$model>(c, time) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetContinuousStates(
            c: fmi2Component,
            x: *const fmi2Real,
            nx: usize,
        ) -> fmi2Status {
            unsafe { $crate::abi::set_continuous_states::<$model>(c, x, nx) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetDerivatives(
            c: fmi2Component,
            derivatives: *mut fmi2Real,
            nx: usize,
        ) -> fmi2Status {
            unsafe { $crate::abi::get_derivatives::<$model>(c, derivatives, nx) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetEventIndicators(
            c: fmi2Component,
            eventIndicators: *mut fmi2Real,
            ni: usize,
        ) -> fmi2Status {
            unsafe { $crate::abi::get_event_indicators::<$model>(c, eventIndicators, ni) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetContinuousStates(c: fmi2Component, x: *mut fmi2Real, nx: usize) -> fmi2Status {
            unsafe { $crate::abi::get_continuous_states::<$model>(c, x, nx) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(
            c: fmi2Component,
            x_nominal: *mut fmi2Real,
            nx: usize,
        ) -> fmi2Status {
            unsafe { $crate::abi::get_nominals_of_continuous_states::<$model>(c, x_nominal, nx) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            order: *const fmi2Integer,
            value: *const fmi2Real,
        ) -> fmi2Status {
            unsafe { $crate::abi::set_real_input_derivatives::<$model>(c, vr, nvr, order, value) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
            c: fmi2Component,
            _vr: *const fmi2ValueReference,
            _nvr: usize,
            _order: *const fmi2Integer,
            _value: *mut fmi2Real,
        ) -> fmi2Status {
            unsafe { $crate::abi::get_real_output_derivatives::<$model>(c) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2DoStep(
            c: fmi2Component,
            currentCommunicationPoint: fmi2Real,
            communicationStepSize: fmi2Real,
            _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
        ) -> fmi2Status {
            unsafe { $crate::abi::do_step::<$model>(c, currentCommunicationPoint, communicationStepSize) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
            unsafe { $crate::abi::cancel_step::<$model>(c) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetStatus(
            c: fmi2Component,
            s: fmi2StatusKind,
            value: *mut fmi2Status,
        ) -> fmi2Status {
            unsafe { $crate::abi::get_status::<$model>(c, s, value) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetRealStatus(
            c: fmi2Component,
            s: fmi2StatusKind,
            value: *mut fmi2Real,
        ) -> fmi2Status {
            unsafe { $crate::abi::get_real_status::<$model>(c, s, value) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetIntegerStatus(
            c: fmi2Component,
            s: fmi2StatusKind,
            _value: *mut fmi2Integer,
        ) -> fmi2Status {
            unsafe { $crate::abi::get_integer_status::<$model>(c, s) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetBooleanStatus(
            c: fmi2Component,
            s: fmi2StatusKind,
            value: *mut fmi2Boolean,
        ) -> fmi2Status {
            unsafe { $crate::abi::get_boolean_status::<$model>(c, s, value) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2GetStringStatus(
            c: fmi2Component,
            s: fmi2StatusKind,
            _value: *mut fmi2String,
        ) -> fmi2Status {
            unsafe { $crate::abi::get_string_status::<$model>(c, s) }
        }
    };
}
