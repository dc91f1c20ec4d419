//! The exported FMI 3.0 functions match the bindings that `fmi-sys` generates
//! with bindgen from the standard's own headers (fmi3PlatformTypes.h,
//! fmi3FunctionTypes.h, fmi3Functions.h): each `const` below type-checks only
//! if the exported function has exactly the C signature of the standard's
//! `fmi3...TYPE` typedef, and the test checks the status codes.

#![allow(non_snake_case)]

use clunk_fmi3::types as ours;
use driveline_clunk::fmu::exports_fmi3 as fmu;
use fmi_sys::fmi3 as std_fmi3;

// The 75 functions of fmi3Functions.h, against the standard's function typedefs.
const _: std_fmi3::fmi3ActivateModelPartitionTYPE = Some(fmu::fmi3ActivateModelPartition);
const _: std_fmi3::fmi3CompletedIntegratorStepTYPE = Some(fmu::fmi3CompletedIntegratorStep);
const _: std_fmi3::fmi3DeserializeFMUStateTYPE = Some(fmu::fmi3DeserializeFMUState);
const _: std_fmi3::fmi3DoStepTYPE = Some(fmu::fmi3DoStep);
const _: std_fmi3::fmi3EnterConfigurationModeTYPE = Some(fmu::fmi3EnterConfigurationMode);
const _: std_fmi3::fmi3EnterContinuousTimeModeTYPE = Some(fmu::fmi3EnterContinuousTimeMode);
const _: std_fmi3::fmi3EnterEventModeTYPE = Some(fmu::fmi3EnterEventMode);
const _: std_fmi3::fmi3EnterInitializationModeTYPE = Some(fmu::fmi3EnterInitializationMode);
const _: std_fmi3::fmi3EnterStepModeTYPE = Some(fmu::fmi3EnterStepMode);
const _: std_fmi3::fmi3EvaluateDiscreteStatesTYPE = Some(fmu::fmi3EvaluateDiscreteStates);
const _: std_fmi3::fmi3ExitConfigurationModeTYPE = Some(fmu::fmi3ExitConfigurationMode);
const _: std_fmi3::fmi3ExitInitializationModeTYPE = Some(fmu::fmi3ExitInitializationMode);
const _: std_fmi3::fmi3FreeFMUStateTYPE = Some(fmu::fmi3FreeFMUState);
const _: std_fmi3::fmi3FreeInstanceTYPE = Some(fmu::fmi3FreeInstance);
const _: std_fmi3::fmi3GetAdjointDerivativeTYPE = Some(fmu::fmi3GetAdjointDerivative);
const _: std_fmi3::fmi3GetBinaryTYPE = Some(fmu::fmi3GetBinary);
const _: std_fmi3::fmi3GetBooleanTYPE = Some(fmu::fmi3GetBoolean);
const _: std_fmi3::fmi3GetClockTYPE = Some(fmu::fmi3GetClock);
const _: std_fmi3::fmi3GetContinuousStateDerivativesTYPE = Some(fmu::fmi3GetContinuousStateDerivatives);
const _: std_fmi3::fmi3GetContinuousStatesTYPE = Some(fmu::fmi3GetContinuousStates);
const _: std_fmi3::fmi3GetDirectionalDerivativeTYPE = Some(fmu::fmi3GetDirectionalDerivative);
const _: std_fmi3::fmi3GetEventIndicatorsTYPE = Some(fmu::fmi3GetEventIndicators);
const _: std_fmi3::fmi3GetFMUStateTYPE = Some(fmu::fmi3GetFMUState);
const _: std_fmi3::fmi3GetFloat32TYPE = Some(fmu::fmi3GetFloat32);
const _: std_fmi3::fmi3GetFloat64TYPE = Some(fmu::fmi3GetFloat64);
const _: std_fmi3::fmi3GetInt16TYPE = Some(fmu::fmi3GetInt16);
const _: std_fmi3::fmi3GetInt32TYPE = Some(fmu::fmi3GetInt32);
const _: std_fmi3::fmi3GetInt64TYPE = Some(fmu::fmi3GetInt64);
const _: std_fmi3::fmi3GetInt8TYPE = Some(fmu::fmi3GetInt8);
const _: std_fmi3::fmi3GetIntervalDecimalTYPE = Some(fmu::fmi3GetIntervalDecimal);
const _: std_fmi3::fmi3GetIntervalFractionTYPE = Some(fmu::fmi3GetIntervalFraction);
const _: std_fmi3::fmi3GetNominalsOfContinuousStatesTYPE = Some(fmu::fmi3GetNominalsOfContinuousStates);
const _: std_fmi3::fmi3GetNumberOfContinuousStatesTYPE = Some(fmu::fmi3GetNumberOfContinuousStates);
const _: std_fmi3::fmi3GetNumberOfEventIndicatorsTYPE = Some(fmu::fmi3GetNumberOfEventIndicators);
const _: std_fmi3::fmi3GetNumberOfVariableDependenciesTYPE = Some(fmu::fmi3GetNumberOfVariableDependencies);
const _: std_fmi3::fmi3GetOutputDerivativesTYPE = Some(fmu::fmi3GetOutputDerivatives);
const _: std_fmi3::fmi3GetShiftDecimalTYPE = Some(fmu::fmi3GetShiftDecimal);
const _: std_fmi3::fmi3GetShiftFractionTYPE = Some(fmu::fmi3GetShiftFraction);
const _: std_fmi3::fmi3GetStringTYPE = Some(fmu::fmi3GetString);
const _: std_fmi3::fmi3GetUInt16TYPE = Some(fmu::fmi3GetUInt16);
const _: std_fmi3::fmi3GetUInt32TYPE = Some(fmu::fmi3GetUInt32);
const _: std_fmi3::fmi3GetUInt64TYPE = Some(fmu::fmi3GetUInt64);
const _: std_fmi3::fmi3GetUInt8TYPE = Some(fmu::fmi3GetUInt8);
const _: std_fmi3::fmi3GetVariableDependenciesTYPE = Some(fmu::fmi3GetVariableDependencies);
const _: std_fmi3::fmi3GetVersionTYPE = Some(fmu::fmi3GetVersion);
const _: std_fmi3::fmi3InstantiateCoSimulationTYPE = Some(fmu::fmi3InstantiateCoSimulation);
const _: std_fmi3::fmi3InstantiateModelExchangeTYPE = Some(fmu::fmi3InstantiateModelExchange);
const _: std_fmi3::fmi3InstantiateScheduledExecutionTYPE = Some(fmu::fmi3InstantiateScheduledExecution);
const _: std_fmi3::fmi3ResetTYPE = Some(fmu::fmi3Reset);
const _: std_fmi3::fmi3SerializeFMUStateTYPE = Some(fmu::fmi3SerializeFMUState);
const _: std_fmi3::fmi3SerializedFMUStateSizeTYPE = Some(fmu::fmi3SerializedFMUStateSize);
const _: std_fmi3::fmi3SetBinaryTYPE = Some(fmu::fmi3SetBinary);
const _: std_fmi3::fmi3SetBooleanTYPE = Some(fmu::fmi3SetBoolean);
const _: std_fmi3::fmi3SetClockTYPE = Some(fmu::fmi3SetClock);
const _: std_fmi3::fmi3SetContinuousStatesTYPE = Some(fmu::fmi3SetContinuousStates);
const _: std_fmi3::fmi3SetDebugLoggingTYPE = Some(fmu::fmi3SetDebugLogging);
const _: std_fmi3::fmi3SetFMUStateTYPE = Some(fmu::fmi3SetFMUState);
const _: std_fmi3::fmi3SetFloat32TYPE = Some(fmu::fmi3SetFloat32);
const _: std_fmi3::fmi3SetFloat64TYPE = Some(fmu::fmi3SetFloat64);
const _: std_fmi3::fmi3SetInt16TYPE = Some(fmu::fmi3SetInt16);
const _: std_fmi3::fmi3SetInt32TYPE = Some(fmu::fmi3SetInt32);
const _: std_fmi3::fmi3SetInt64TYPE = Some(fmu::fmi3SetInt64);
const _: std_fmi3::fmi3SetInt8TYPE = Some(fmu::fmi3SetInt8);
const _: std_fmi3::fmi3SetIntervalDecimalTYPE = Some(fmu::fmi3SetIntervalDecimal);
const _: std_fmi3::fmi3SetIntervalFractionTYPE = Some(fmu::fmi3SetIntervalFraction);
const _: std_fmi3::fmi3SetShiftDecimalTYPE = Some(fmu::fmi3SetShiftDecimal);
const _: std_fmi3::fmi3SetShiftFractionTYPE = Some(fmu::fmi3SetShiftFraction);
const _: std_fmi3::fmi3SetStringTYPE = Some(fmu::fmi3SetString);
const _: std_fmi3::fmi3SetTimeTYPE = Some(fmu::fmi3SetTime);
const _: std_fmi3::fmi3SetUInt16TYPE = Some(fmu::fmi3SetUInt16);
const _: std_fmi3::fmi3SetUInt32TYPE = Some(fmu::fmi3SetUInt32);
const _: std_fmi3::fmi3SetUInt64TYPE = Some(fmu::fmi3SetUInt64);
const _: std_fmi3::fmi3SetUInt8TYPE = Some(fmu::fmi3SetUInt8);
const _: std_fmi3::fmi3TerminateTYPE = Some(fmu::fmi3Terminate);
const _: std_fmi3::fmi3UpdateDiscreteStatesTYPE = Some(fmu::fmi3UpdateDiscreteStates);

#[test]
fn the_status_codes_are_the_standard_s() {
    assert_eq!(ours::fmi3OK, std_fmi3::fmi3Status_fmi3OK);
    assert_eq!(ours::fmi3Warning, std_fmi3::fmi3Status_fmi3Warning);
    assert_eq!(ours::fmi3Discard, std_fmi3::fmi3Status_fmi3Discard);
    assert_eq!(ours::fmi3Error, std_fmi3::fmi3Status_fmi3Error);
    assert_eq!(ours::fmi3Fatal, std_fmi3::fmi3Status_fmi3Fatal);
}
