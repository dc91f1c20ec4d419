//! The FMI 3.0 layer of the project's FMUs, over the FMI 2.0 layer's model
//! trait, variable table, instance, FMU states and logging: a model written
//! for `clunk_fmi2` is served as FMI 3.0 Co-Simulation and Model Exchange
//! with no code of its own.
//!
//! [`export_fmi3!`] exports the FMI 3.0 functions for a model. Their names
//! (`fmi3*`) are distinct from FMI 2.0's, so one shared library can export
//! both sets and serve both editions of an FMU.

pub mod abi;
pub mod model_description;
pub mod types;

/// A getter and a setter of a type the model has no variable of.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_no_variables {
    ($model:ty, $get:ident, $set:ident, $t:ty, $name:literal) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $get(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            _values: *mut $t,
            _nValues: usize,
        ) -> fmi3Status {
            unsafe {
                $crate::abi::no_variables_of_type::<$model>(
                    instance,
                    stringify!($get),
                    $name,
                    valueReferences,
                    nValueReferences,
                    $crate::abi::allowed::GET,
                )
            }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $set(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            _values: *const $t,
            _nValues: usize,
        ) -> fmi3Status {
            unsafe {
                $crate::abi::no_variables_of_type::<$model>(
                    instance,
                    stringify!($set),
                    $name,
                    valueReferences,
                    nValueReferences,
                    $crate::abi::allowed::SET_FLOAT,
                )
            }
        }
    };
}

/// A function the model description declares not provided, with its C arguments.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_not_supported {
    ($model:ty, $name:ident ( $($arg:ident : $t:ty),* ), $why:literal) => {
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(instance: fmi3Instance, $($arg: $t),*) -> fmi3Status {
            $(let _ = $arg;)*
            unsafe { $crate::abi::not_supported::<$model>(instance, stringify!($name), $why) }
        }
    };
}

/// Exports the FMI 3.0 functions under their standard names for model `$model`.
/// Invoke it once, in the crate that builds the model's shared library.
#[macro_export]
macro_rules! export_fmi3 {
    ($model:ty) => {
        use $crate::types::*;

        #[unsafe(no_mangle)]
        pub extern "C" fn fmi3GetVersion() -> *const fmi3Char {
            $crate::abi::get_version()
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetDebugLogging(
            instance: fmi3Instance,
            loggingOn: fmi3Boolean,
            nCategories: usize,
            categories: *const fmi3String,
        ) -> fmi3Status {
            unsafe { $crate::abi::set_debug_logging::<$model>(instance, loggingOn, nCategories, categories) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3InstantiateModelExchange(
            instanceName: fmi3String,
            instantiationToken: fmi3String,
            _resourcePath: fmi3String,
            _visible: fmi3Boolean,
            loggingOn: fmi3Boolean,
            instanceEnvironment: fmi3InstanceEnvironment,
            logMessage: fmi3LogMessageCallback,
        ) -> fmi3Instance {
            unsafe {
                $crate::abi::instantiate::<$model>(
                    ::clunk_fmi2::instance::Interface::ModelExchange,
                    "fmi3InstantiateModelExchange",
                    instanceName,
                    instantiationToken,
                    loggingOn,
                    instanceEnvironment,
                    logMessage,
                    None,
                    (false, false),
                )
            }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
            instanceName: fmi3String,
            instantiationToken: fmi3String,
            _resourcePath: fmi3String,
            _visible: fmi3Boolean,
            loggingOn: fmi3Boolean,
            eventModeUsed: fmi3Boolean,
            earlyReturnAllowed: fmi3Boolean,
            _requiredIntermediateVariables: *const fmi3ValueReference,
            _nRequiredIntermediateVariables: usize,
            instanceEnvironment: fmi3InstanceEnvironment,
            logMessage: fmi3LogMessageCallback,
            _intermediateUpdate: fmi3IntermediateUpdateCallback,
        ) -> fmi3Instance {
            // Event mode exists for a model with a clock only (hasEventMode).
            unsafe {
                $crate::abi::instantiate::<$model>(
                    ::clunk_fmi2::instance::Interface::CoSimulation,
                    "fmi3InstantiateCoSimulation",
                    instanceName,
                    instantiationToken,
                    loggingOn,
                    instanceEnvironment,
                    logMessage,
                    None,
                    (eventModeUsed, earlyReturnAllowed),
                )
            }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
            instanceName: fmi3String,
            instantiationToken: fmi3String,
            _resourcePath: fmi3String,
            _visible: fmi3Boolean,
            loggingOn: fmi3Boolean,
            instanceEnvironment: fmi3InstanceEnvironment,
            logMessage: fmi3LogMessageCallback,
            _clockUpdate: fmi3ClockUpdateCallback,
            _lockPreemption: fmi3LockPreemptionCallback,
            _unlockPreemption: fmi3UnlockPreemptionCallback,
        ) -> fmi3Instance {
            unsafe {
                $crate::abi::instantiate::<$model>(
                    ::clunk_fmi2::instance::Interface::CoSimulation,
                    "fmi3InstantiateScheduledExecution",
                    instanceName,
                    instantiationToken,
                    loggingOn,
                    instanceEnvironment,
                    logMessage,
                    Some("Scheduled Execution is not provided".to_string()),
                    (false, false),
                )
            }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3FreeInstance(instance: fmi3Instance) {
            unsafe { $crate::abi::free_instance::<$model>(instance) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3EnterInitializationMode(
            instance: fmi3Instance,
            toleranceDefined: fmi3Boolean,
            tolerance: fmi3Float64,
            startTime: fmi3Float64,
            stopTimeDefined: fmi3Boolean,
            stopTime: fmi3Float64,
        ) -> fmi3Status {
            unsafe {
                $crate::abi::enter_initialization_mode::<$model>(
                    instance,
                    toleranceDefined,
                    tolerance,
                    startTime,
                    stopTimeDefined,
                    stopTime,
                )
            }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3ExitInitializationMode(instance: fmi3Instance) -> fmi3Status {
            unsafe { $crate::abi::exit_initialization_mode::<$model>(instance) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3EnterEventMode(instance: fmi3Instance) -> fmi3Status {
            unsafe { $crate::abi::enter_event_mode::<$model>(instance) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3Terminate(instance: fmi3Instance) -> fmi3Status {
            unsafe { $crate::abi::terminate::<$model>(instance) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3Reset(instance: fmi3Instance) -> fmi3Status {
            unsafe { $crate::abi::reset::<$model>(instance) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetFloat64(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            values: *mut fmi3Float64,
            nValues: usize,
        ) -> fmi3Status {
            unsafe { $crate::abi::get_float64::<$model>(instance, valueReferences, nValueReferences, values, nValues) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetInt32(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            values: *mut fmi3Int32,
            nValues: usize,
        ) -> fmi3Status {
            unsafe { $crate::abi::get_int32::<$model>(instance, valueReferences, nValueReferences, values, nValues) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetBoolean(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            values: *mut fmi3Boolean,
            nValues: usize,
        ) -> fmi3Status {
            unsafe { $crate::abi::get_boolean::<$model>(instance, valueReferences, nValueReferences, values, nValues) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetFloat64(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            values: *const fmi3Float64,
            nValues: usize,
        ) -> fmi3Status {
            unsafe { $crate::abi::set_float64::<$model>(instance, valueReferences, nValueReferences, values, nValues) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetInt32(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            values: *const fmi3Int32,
            nValues: usize,
        ) -> fmi3Status {
            unsafe { $crate::abi::set_int32::<$model>(instance, valueReferences, nValueReferences, values, nValues) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetBoolean(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            values: *const fmi3Boolean,
            nValues: usize,
        ) -> fmi3Status {
            unsafe { $crate::abi::set_boolean::<$model>(instance, valueReferences, nValueReferences, values, nValues) }
        }
        $crate::__fmi3_no_variables!($model, fmi3GetFloat32, fmi3SetFloat32, fmi3Float32, "Float32");
        $crate::__fmi3_no_variables!($model, fmi3GetInt8, fmi3SetInt8, fmi3Int8, "Int8");
        $crate::__fmi3_no_variables!($model, fmi3GetUInt8, fmi3SetUInt8, fmi3UInt8, "UInt8");
        $crate::__fmi3_no_variables!($model, fmi3GetInt16, fmi3SetInt16, fmi3Int16, "Int16");
        $crate::__fmi3_no_variables!($model, fmi3GetUInt16, fmi3SetUInt16, fmi3UInt16, "UInt16");
        $crate::__fmi3_no_variables!($model, fmi3GetUInt32, fmi3SetUInt32, fmi3UInt32, "UInt32");
        $crate::__fmi3_no_variables!($model, fmi3GetInt64, fmi3SetInt64, fmi3Int64, "Int64");
        $crate::__fmi3_no_variables!($model, fmi3GetUInt64, fmi3SetUInt64, fmi3UInt64, "UInt64");
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetString(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            _values: *mut fmi3String,
            _nValues: usize,
        ) -> fmi3Status {
            unsafe {
                $crate::abi::no_variables_of_type::<$model>(
                    instance,
                    "fmi3GetString",
                    "String",
                    valueReferences,
                    nValueReferences,
                    $crate::abi::allowed::GET,
                )
            }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetString(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            _values: *const fmi3String,
            _nValues: usize,
        ) -> fmi3Status {
            unsafe {
                $crate::abi::no_variables_of_type::<$model>(
                    instance,
                    "fmi3SetString",
                    "String",
                    valueReferences,
                    nValueReferences,
                    $crate::abi::allowed::SET_FLOAT,
                )
            }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetBinary(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            _valueSizes: *mut usize,
            _values: *mut fmi3Binary,
            _nValues: usize,
        ) -> fmi3Status {
            unsafe {
                $crate::abi::no_variables_of_type::<$model>(
                    instance,
                    "fmi3GetBinary",
                    "Binary",
                    valueReferences,
                    nValueReferences,
                    $crate::abi::allowed::GET,
                )
            }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetBinary(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            _valueSizes: *const usize,
            _values: *const fmi3Binary,
            _nValues: usize,
        ) -> fmi3Status {
            unsafe {
                $crate::abi::no_variables_of_type::<$model>(
                    instance,
                    "fmi3SetBinary",
                    "Binary",
                    valueReferences,
                    nValueReferences,
                    $crate::abi::allowed::SET_FLOAT,
                )
            }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetClock(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            values: *mut fmi3Clock,
        ) -> fmi3Status {
            unsafe { $crate::abi::get_clock::<$model>(instance, valueReferences, nValueReferences, values) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetClock(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            values: *const fmi3Clock,
        ) -> fmi3Status {
            unsafe { $crate::abi::set_clock::<$model>(instance, valueReferences, nValueReferences, values) }
        }
        $crate::__fmi3_not_supported!(
            $model,
            fmi3GetNumberOfVariableDependencies(valueReference: fmi3ValueReference, nDependencies: *mut usize),
            "providesPerElementDependencies is false: the model structure states the dependencies"
        );
        $crate::__fmi3_not_supported!(
            $model,
            fmi3GetVariableDependencies(
                dependent: fmi3ValueReference,
                elementIndicesOfDependent: *mut usize,
                independents: *mut fmi3ValueReference,
                elementIndicesOfIndependents: *mut usize,
                dependencyKinds: *mut fmi3DependencyKind,
                nDependencies: usize
            ),
            "providesPerElementDependencies is false: the model structure states the dependencies"
        );
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetFMUState(instance: fmi3Instance, FMUState: *mut fmi3FMUState) -> fmi3Status {
            unsafe { $crate::abi::get_fmu_state::<$model>(instance, FMUState) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetFMUState(instance: fmi3Instance, FMUState: fmi3FMUState) -> fmi3Status {
            unsafe { $crate::abi::set_fmu_state::<$model>(instance, FMUState) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3FreeFMUState(instance: fmi3Instance, FMUState: *mut fmi3FMUState) -> fmi3Status {
            unsafe { $crate::abi::free_fmu_state::<$model>(instance, FMUState) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
            instance: fmi3Instance,
            FMUState: fmi3FMUState,
            size: *mut usize,
        ) -> fmi3Status {
            unsafe { $crate::abi::serialized_fmu_state_size::<$model>(instance, FMUState, size) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SerializeFMUState(
            instance: fmi3Instance,
            FMUState: fmi3FMUState,
            serializedState: *mut fmi3Byte,
            size: usize,
        ) -> fmi3Status {
            unsafe { $crate::abi::serialize_fmu_state::<$model>(instance, FMUState, serializedState, size) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3DeserializeFMUState(
            instance: fmi3Instance,
            serializedState: *const fmi3Byte,
            size: usize,
            FMUState: *mut fmi3FMUState,
        ) -> fmi3Status {
            unsafe { $crate::abi::deserialize_fmu_state::<$model>(instance, serializedState, size, FMUState) }
        }
        $crate::__fmi3_not_supported!(
            $model,
            fmi3GetDirectionalDerivative(
                unknowns: *const fmi3ValueReference,
                nUnknowns: usize,
                knowns: *const fmi3ValueReference,
                nKnowns: usize,
                seed: *const fmi3Float64,
                nSeed: usize,
                sensitivity: *mut fmi3Float64,
                nSensitivity: usize
            ),
            "providesDirectionalDerivatives is false"
        );
        $crate::__fmi3_not_supported!(
            $model,
            fmi3GetAdjointDerivative(
                unknowns: *const fmi3ValueReference,
                nUnknowns: usize,
                knowns: *const fmi3ValueReference,
                nKnowns: usize,
                seed: *const fmi3Float64,
                nSeed: usize,
                sensitivity: *mut fmi3Float64,
                nSensitivity: usize
            ),
            "providesAdjointDerivatives is false"
        );
        $crate::__fmi3_not_supported!($model, fmi3EnterConfigurationMode(), "the FMU has no structural parameters");
        $crate::__fmi3_not_supported!($model, fmi3ExitConfigurationMode(), "the FMU has no structural parameters");
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetIntervalDecimal(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            intervals: *mut fmi3Float64,
            qualifiers: *mut fmi3IntervalQualifier,
        ) -> fmi3Status {
            unsafe {
                $crate::abi::get_interval_decimal::<$model>(
                    instance,
                    valueReferences,
                    nValueReferences,
                    intervals,
                    qualifiers,
                )
            }
        }
        $crate::__fmi3_not_supported!(
            $model,
            fmi3GetIntervalFraction(
                valueReferences: *const fmi3ValueReference,
                nValueReferences: usize,
                counters: *mut fmi3UInt64,
                resolutions: *mut fmi3UInt64,
                qualifiers: *mut fmi3IntervalQualifier
            ),
            "a clock's interval and shift are given as decimals only, and fixed by the parameters"
        );
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetShiftDecimal(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            shifts: *mut fmi3Float64,
        ) -> fmi3Status {
            unsafe { $crate::abi::get_shift_decimal::<$model>(instance, valueReferences, nValueReferences, shifts) }
        }
        $crate::__fmi3_not_supported!(
            $model,
            fmi3GetShiftFraction(
                valueReferences: *const fmi3ValueReference,
                nValueReferences: usize,
                counters: *mut fmi3UInt64,
                resolutions: *mut fmi3UInt64
            ),
            "a clock's interval and shift are given as decimals only, and fixed by the parameters"
        );
        $crate::__fmi3_not_supported!(
            $model,
            fmi3SetIntervalDecimal(
                valueReferences: *const fmi3ValueReference,
                nValueReferences: usize,
                intervals: *const fmi3Float64
            ),
            "a clock's interval and shift are given as decimals only, and fixed by the parameters"
        );
        $crate::__fmi3_not_supported!(
            $model,
            fmi3SetIntervalFraction(
                valueReferences: *const fmi3ValueReference,
                nValueReferences: usize,
                counters: *const fmi3UInt64,
                resolutions: *const fmi3UInt64
            ),
            "a clock's interval and shift are given as decimals only, and fixed by the parameters"
        );
        $crate::__fmi3_not_supported!(
            $model,
            fmi3SetShiftDecimal(
                valueReferences: *const fmi3ValueReference,
                nValueReferences: usize,
                shifts: *const fmi3Float64
            ),
            "a clock's interval and shift are given as decimals only, and fixed by the parameters"
        );
        $crate::__fmi3_not_supported!(
            $model,
            fmi3SetShiftFraction(
                valueReferences: *const fmi3ValueReference,
                nValueReferences: usize,
                counters: *const fmi3UInt64,
                resolutions: *const fmi3UInt64
            ),
            "a clock's interval and shift are given as decimals only, and fixed by the parameters"
        );
        $crate::__fmi3_not_supported!($model, fmi3EvaluateDiscreteStates(), "providesEvaluateDiscreteStates is false");
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
            instance: fmi3Instance,
            discreteStatesNeedUpdate: *mut fmi3Boolean,
            terminateSimulation: *mut fmi3Boolean,
            nominalsOfContinuousStatesChanged: *mut fmi3Boolean,
            valuesOfContinuousStatesChanged: *mut fmi3Boolean,
            nextEventTimeDefined: *mut fmi3Boolean,
            nextEventTime: *mut fmi3Float64,
        ) -> fmi3Status {
            unsafe {
                $crate::abi::update_discrete_states::<$model>(
                    instance,
                    discreteStatesNeedUpdate,
                    terminateSimulation,
                    nominalsOfContinuousStatesChanged,
                    valuesOfContinuousStatesChanged,
                    nextEventTimeDefined,
                    nextEventTime,
                )
            }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(instance: fmi3Instance) -> fmi3Status {
            unsafe { $crate::abi::enter_continuous_time_mode::<$model>(instance) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3CompletedIntegratorStep(
            instance: fmi3Instance,
            _noSetFMUStatePriorToCurrentPoint: fmi3Boolean,
            enterEventMode: *mut fmi3Boolean,
            terminateSimulation: *mut fmi3Boolean,
        ) -> fmi3Status {
            unsafe { $crate::abi::completed_integrator_step::<$model>(instance, enterEventMode, terminateSimulation) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetTime(instance: fmi3Instance, time: fmi3Float64) -> fmi3Status {
            unsafe { $crate::abi::set_time::<$model>(instance, time) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3SetContinuousStates(
            instance: fmi3Instance,
            continuousStates: *const fmi3Float64,
            nContinuousStates: usize,
        ) -> fmi3Status {
            unsafe { $crate::abi::set_continuous_states::<$model>(instance, continuousStates, nContinuousStates) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(
            instance: fmi3Instance,
            derivatives: *mut fmi3Float64,
            nContinuousStates: usize,
        ) -> fmi3Status {
            unsafe { $crate::abi::get_derivatives::<$model>(instance, derivatives, nContinuousStates) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetEventIndicators(
            instance: fmi3Instance,
            eventIndicators: *mut fmi3Float64,
            nEventIndicators: usize,
        ) -> fmi3Status {
            unsafe { $crate::abi::get_event_indicators::<$model>(instance, eventIndicators, nEventIndicators) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetContinuousStates(
            instance: fmi3Instance,
            continuousStates: *mut fmi3Float64,
            nContinuousStates: usize,
        ) -> fmi3Status {
            unsafe { $crate::abi::get_continuous_states::<$model>(instance, continuousStates, nContinuousStates) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(
            instance: fmi3Instance,
            nominals: *mut fmi3Float64,
            nContinuousStates: usize,
        ) -> fmi3Status {
            unsafe { $crate::abi::get_nominals_of_continuous_states::<$model>(instance, nominals, nContinuousStates) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(
            instance: fmi3Instance,
            nEventIndicators: *mut usize,
        ) -> fmi3Status {
            unsafe { $crate::abi::get_number_of_event_indicators::<$model>(instance, nEventIndicators) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(
            instance: fmi3Instance,
            nContinuousStates: *mut usize,
        ) -> fmi3Status {
            unsafe { $crate::abi::get_number_of_continuous_states::<$model>(instance, nContinuousStates) }
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3EnterStepMode(instance: fmi3Instance) -> fmi3Status {
            unsafe { $crate::abi::enter_step_mode::<$model>(instance) }
        }
        $crate::__fmi3_not_supported!(
            $model,
            fmi3GetOutputDerivatives(
                valueReferences: *const fmi3ValueReference,
                nValueReferences: usize,
                orders: *const fmi3Int32,
                values: *mut fmi3Float64,
                nValues: usize
            ),
            "maxOutputDerivativeOrder is 0"
        );
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3DoStep(
            instance: fmi3Instance,
            currentCommunicationPoint: fmi3Float64,
            communicationStepSize: fmi3Float64,
            _noSetFMUStatePriorToCurrentPoint: fmi3Boolean,
            eventHandlingNeeded: *mut fmi3Boolean,
            terminateSimulation: *mut fmi3Boolean,
            earlyReturn: *mut fmi3Boolean,
            lastSuccessfulTime: *mut fmi3Float64,
        ) -> fmi3Status {
            unsafe {
                $crate::abi::do_step::<$model>(
                    instance,
                    currentCommunicationPoint,
                    communicationStepSize,
                    eventHandlingNeeded,
                    terminateSimulation,
                    earlyReturn,
                    lastSuccessfulTime,
                )
            }
        }
        $crate::__fmi3_not_supported!(
            $model,
            fmi3ActivateModelPartition(clockReference: fmi3ValueReference, activationTime: fmi3Float64),
            "Scheduled Execution is not provided"
        );
    };
}
