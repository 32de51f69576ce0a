//! The FMI 3.0 functions for what this Co-Simulation FMU has none of:
//! value types other than Float64, Int32, UInt64, Boolean and String
//! (`nValueReferences` = 0 is fine, any reference is unknown), clocks,
//! events, dependency information, partial and output derivatives, and
//! the Model Exchange and Scheduled Execution functions. Each returns
//! fmi3Error (NULL for the instantiation) and logs why. Same safety
//! contract as [`crate::ffi::fmi3`].
#![allow(non_snake_case, clippy::missing_safety_doc)]

use super::instance::*;
use super::types::*;
use super::with_instance;
use crate::ffi::guard;
use std::ptr;

/// A getter or setter of a type the model has no variables of.
macro_rules! no_type {
    ($fname:ident, $call:ident, $ty:literal, ($($arg:ident : $t:ty),*)) => {
        #[doc = concat!("No ", $ty, " variables: fmi3OK for no value references, else fmi3Error.")]
        #[no_mangle]
        pub unsafe extern "C" fn $fname(
            instance: fmi3Instance,
            _valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            $($arg: $t),*
        ) -> fmi3Status {
            $(let _ = $arg;)*
            let f = |inst: &mut Instance| {
                if nValueReferences == 0 {
                    return fmi3Status::fmi3OK;
                }
                inst.error(concat!(
                    stringify!($fname), ": this FMU has no ", $ty,
                    " variables (unknown value references)"
                ))
            };
            // SAFETY: `instance` is NULL or live (calling convention).
            unsafe { with_instance(instance, Call::$call, f) }
        }
    };
}

no_type!(fmi3GetFloat32, GetFloat32, "Float32", (values: *mut fmi3Float32, nValues: usize));
no_type!(fmi3GetInt8, GetInt8, "Int8", (values: *mut i8, nValues: usize));
no_type!(fmi3GetUInt8, GetUInt8, "UInt8", (values: *mut u8, nValues: usize));
no_type!(fmi3GetInt16, GetInt16, "Int16", (values: *mut i16, nValues: usize));
no_type!(fmi3GetUInt16, GetUInt16, "UInt16", (values: *mut u16, nValues: usize));
no_type!(fmi3GetUInt32, GetUInt32, "UInt32", (values: *mut u32, nValues: usize));
no_type!(fmi3GetInt64, GetInt64, "Int64", (values: *mut i64, nValues: usize));
no_type!(fmi3GetBinary, GetBinary, "Binary",
    (valueSizes: *mut usize, values: *mut fmi3Binary, nValues: usize));
no_type!(fmi3GetClock, GetClock, "Clock", (values: *mut fmi3Clock));
no_type!(fmi3SetFloat32, SetFloat32, "Float32", (values: *const fmi3Float32, nValues: usize));
no_type!(fmi3SetInt8, SetInt8, "Int8", (values: *const i8, nValues: usize));
no_type!(fmi3SetUInt8, SetUInt8, "UInt8", (values: *const u8, nValues: usize));
no_type!(fmi3SetInt16, SetInt16, "Int16", (values: *const i16, nValues: usize));
no_type!(fmi3SetUInt16, SetUInt16, "UInt16", (values: *const u16, nValues: usize));
no_type!(fmi3SetUInt32, SetUInt32, "UInt32", (values: *const u32, nValues: usize));
no_type!(fmi3SetInt64, SetInt64, "Int64", (values: *const i64, nValues: usize));
no_type!(fmi3SetBinary, SetBinary, "Binary",
    (valueSizes: *const usize, values: *const fmi3Binary, nValues: usize));
no_type!(fmi3SetClock, SetClock, "Clock", (values: *const fmi3Clock));

/// A function this FMU does not support.
macro_rules! unsupported {
    ($fname:ident, $call:ident, $why:literal, ($($arg:ident : $t:ty),*)) => {
        #[doc = concat!("Not supported (", $why, "): fmi3Error.")]
        #[no_mangle]
        pub unsafe extern "C" fn $fname(instance: fmi3Instance, $($arg: $t),*) -> fmi3Status {
            $(let _ = $arg;)*
            let f = |inst: &mut Instance| {
                inst.error(concat!(stringify!($fname), ": not supported (", $why, ")"))
            };
            // SAFETY: `instance` is NULL or live (calling convention).
            unsafe { with_instance(instance, Call::$call, f) }
        }
    };
}

unsupported!(fmi3GetNumberOfVariableDependencies, GetNumberOfVariableDependencies,
    "no dependency information", (valueReference: fmi3ValueReference, nDependencies: *mut usize));
unsupported!(fmi3GetVariableDependencies, GetVariableDependencies, "no dependency information",
    (dependent: fmi3ValueReference, elementIndicesOfDependent: *mut usize,
     independents: *mut fmi3ValueReference, elementIndicesOfIndependents: *mut usize,
     dependencyKinds: *mut fmi3DependencyKind, nDependencies: usize));
unsupported!(fmi3GetDirectionalDerivative, GetDirectionalDerivative,
    "providesDirectionalDerivatives=false",
    (unknowns: *const fmi3ValueReference, nUnknowns: usize, knowns: *const fmi3ValueReference,
     nKnowns: usize, seed: *const fmi3Float64, nSeed: usize, sensitivity: *mut fmi3Float64,
     nSensitivity: usize));
unsupported!(fmi3GetAdjointDerivative, GetAdjointDerivative, "providesAdjointDerivatives=false",
    (unknowns: *const fmi3ValueReference, nUnknowns: usize, knowns: *const fmi3ValueReference,
     nKnowns: usize, seed: *const fmi3Float64, nSeed: usize, sensitivity: *mut fmi3Float64,
     nSensitivity: usize));
unsupported!(fmi3GetOutputDerivatives, GetOutputDerivatives, "maxOutputDerivativeOrder=0",
    (valueReferences: *const fmi3ValueReference, nValueReferences: usize,
     orders: *const fmi3Int32, values: *mut fmi3Float64, nValues: usize));
unsupported!(fmi3GetIntervalDecimal, GetIntervalDecimal, "no clocks",
    (valueReferences: *const fmi3ValueReference, nValueReferences: usize,
     intervals: *mut fmi3Float64, qualifiers: *mut fmi3IntervalQualifier));
unsupported!(fmi3GetIntervalFraction, GetIntervalFraction, "no clocks",
    (valueReferences: *const fmi3ValueReference, nValueReferences: usize,
     counters: *mut fmi3UInt64, resolutions: *mut fmi3UInt64,
     qualifiers: *mut fmi3IntervalQualifier));
unsupported!(fmi3GetShiftDecimal, GetShiftDecimal, "no clocks",
    (valueReferences: *const fmi3ValueReference, nValueReferences: usize,
     shifts: *mut fmi3Float64));
unsupported!(fmi3GetShiftFraction, GetShiftFraction, "no clocks",
    (valueReferences: *const fmi3ValueReference, nValueReferences: usize,
     counters: *mut fmi3UInt64, resolutions: *mut fmi3UInt64));
unsupported!(fmi3SetIntervalDecimal, SetIntervalDecimal, "no clocks",
    (valueReferences: *const fmi3ValueReference, nValueReferences: usize,
     intervals: *const fmi3Float64));
unsupported!(fmi3SetIntervalFraction, SetIntervalFraction, "no clocks",
    (valueReferences: *const fmi3ValueReference, nValueReferences: usize,
     counters: *const fmi3UInt64, resolutions: *const fmi3UInt64));
unsupported!(fmi3SetShiftDecimal, SetShiftDecimal, "no clocks",
    (valueReferences: *const fmi3ValueReference, nValueReferences: usize,
     shifts: *const fmi3Float64));
unsupported!(fmi3SetShiftFraction, SetShiftFraction, "no clocks",
    (valueReferences: *const fmi3ValueReference, nValueReferences: usize,
     counters: *const fmi3UInt64, resolutions: *const fmi3UInt64));
unsupported!(
    fmi3EvaluateDiscreteStates,
    EvaluateDiscreteStates,
    "hasEventMode=false",
    ()
);
unsupported!(fmi3UpdateDiscreteStates, UpdateDiscreteStates, "hasEventMode=false",
    (discreteStatesNeedUpdate: *mut fmi3Boolean, terminateSimulation: *mut fmi3Boolean,
     nominalsOfContinuousStatesChanged: *mut fmi3Boolean,
     valuesOfContinuousStatesChanged: *mut fmi3Boolean, nextEventTimeDefined: *mut fmi3Boolean,
     nextEventTime: *mut fmi3Float64));

// Model Exchange and Scheduled Execution functions: exported (importers
// such as fmpy load every function of the standard), never allowed for a
// Co-Simulation instance.
unsupported!(
    fmi3EnterContinuousTimeMode,
    EnterContinuousTimeMode,
    "Model Exchange",
    ()
);
unsupported!(fmi3CompletedIntegratorStep, CompletedIntegratorStep, "Model Exchange",
    (noSetFMUStatePriorToCurrentPoint: fmi3Boolean, enterEventMode: *mut fmi3Boolean,
     terminateSimulation: *mut fmi3Boolean));
unsupported!(fmi3SetTime, SetTime, "Model Exchange", (time: fmi3Float64));
unsupported!(fmi3SetContinuousStates, SetContinuousStates, "Model Exchange",
    (continuousStates: *const fmi3Float64, nContinuousStates: usize));
unsupported!(fmi3GetContinuousStateDerivatives, GetContinuousStateDerivatives, "Model Exchange",
    (derivatives: *mut fmi3Float64, nContinuousStates: usize));
unsupported!(fmi3GetEventIndicators, GetEventIndicators, "Model Exchange",
    (eventIndicators: *mut fmi3Float64, nEventIndicators: usize));
unsupported!(fmi3GetContinuousStates, GetContinuousStates, "Model Exchange",
    (continuousStates: *mut fmi3Float64, nContinuousStates: usize));
unsupported!(fmi3GetNominalsOfContinuousStates, GetNominalsOfContinuousStates, "Model Exchange",
    (nominals: *mut fmi3Float64, nContinuousStates: usize));
unsupported!(fmi3GetNumberOfEventIndicators, GetNumberOfEventIndicators, "Model Exchange",
    (nEventIndicators: *mut usize));
unsupported!(fmi3GetNumberOfContinuousStates, GetNumberOfContinuousStates, "Model Exchange",
    (nContinuousStates: *mut usize));
unsupported!(fmi3ActivateModelPartition, ActivateModelPartition, "Scheduled Execution",
    (clockReference: fmi3ValueReference, activationTime: fmi3Float64));

/// Logs `msg` as an error to `logMessage` (if any) and returns NULL.
fn refuse(
    env: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
    msg: &str,
) -> fmi3Instance {
    let log = Log {
        callback: logMessage,
        env,
        enabled: [true; 3],
    };
    guard(|| log.send(fmi3Status::fmi3Error, CAT_ERROR, msg), |_| ());
    ptr::null_mut()
}

/// Not supported (a Co-Simulation FMU only): NULL, with the reason logged.
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    _instanceName: fmi3String,
    _instantiationToken: fmi3String,
    _resourcePath: fmi3String,
    _visible: fmi3Boolean,
    _loggingOn: fmi3Boolean,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
) -> fmi3Instance {
    refuse(
        instanceEnvironment,
        logMessage,
        "fmi3InstantiateModelExchange: not supported (a Co-Simulation FMU only)",
    )
}

/// Not supported (a Co-Simulation FMU only): NULL, with the reason logged.
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    _instanceName: fmi3String,
    _instantiationToken: fmi3String,
    _resourcePath: fmi3String,
    _visible: fmi3Boolean,
    _loggingOn: fmi3Boolean,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
    _clockUpdate: fmi3ClockUpdateCallback,
    _lockPreemption: fmi3LockPreemptionCallback,
    _unlockPreemption: fmi3UnlockPreemptionCallback,
) -> fmi3Instance {
    refuse(
        instanceEnvironment,
        logMessage,
        "fmi3InstantiateScheduledExecution: not supported (a Co-Simulation FMU only)",
    )
}
