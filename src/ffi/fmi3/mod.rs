//! The FMI 3.0 Co-Simulation entry points (`fmi3*`), exported from the same
//! cdylib as the FMI 2.0 ones ([`crate::ffi::fmi2`]), around the same
//! FMI-agnostic [`Model`] and the same sealed FMU-state bytes.
//!
//! This file has the life cycle and fmi3DoStep; [`values`] the
//! Float64/Int32/UInt64/Boolean/String getters and setters; [`state`] the
//! FMU-state functions; [`unsupported`] the functions for what this FMU has none of
//! (other value types, clocks, events, dependencies, derivatives), which
//! return fmi3Error and log why.
//!
//! # Safety
//! Every function follows the FMI 3.0 calling convention: `instance` is
//! NULL or returned by fmi3InstantiateCoSimulation and not yet freed;
//! arrays point to at least the given number of elements (they may be NULL
//! when the count is 0); strings are NUL-terminated UTF-8; an instance is
//! used from one thread at a time. NULL instances and arrays are rejected.
//!
//! # Phases
//! One table, `instance::Call::allowed`; a call outside it returns
//! fmi3Error with the reason logged and changes nothing. As in the FMI 2.0
//! shell, a *refused* call (bad argument or value, a step that does not
//! start at the FMU's time or ends past `stopTime`) changes nothing; a
//! failure the simulation cannot go on from (solver failure, non-finite
//! output, panic) moves the instance to the error phase, where the getters,
//! the FMU-state functions, fmi3SetDebugLogging, fmi3Reset and
//! fmi3FreeInstance remain.
//!
//! # Arrays
//! `p_face`, `z_face` (length `n_face`), `surface_z`, `surface_x`
//! (length `n_surface`) are Float64 arrays: fmi3GetFloat64 flattens the
//! requested variables in order, and `nValues` must be their total length.
//! The structural parameters `n_face`, `n_surface` (UInt64) are set in
//! Instantiated or Configuration Mode.
#![allow(non_snake_case, clippy::missing_safety_doc)]

pub(crate) mod instance;
pub mod model_description;
pub mod state;
pub mod types;
pub mod unsupported;
pub mod values;

use crate::ffi::fmi2::slice;
use crate::ffi::model::Model;
use crate::ffi::{c_str, enable_categories, guard};
use instance::*;
use model_description::instantiation_token;
use std::path::PathBuf;
use std::ptr;
use types::*;

/// Checks in the state table that `call` is allowed now and runs `f` on
/// the instance behind `c`, catching panics (a panic puts the instance in
/// the error phase). fmi3Error for NULL or a pointer that is not a live
/// instance.
///
/// # Safety
/// `c` is NULL or an instance from fmi3InstantiateCoSimulation, not yet
/// freed and not in use by another thread.
pub(super) unsafe fn with_instance(
    c: fmi3Instance,
    call: Call,
    f: impl FnOnce(&mut Instance) -> fmi3Status,
) -> fmi3Status {
    let p = c.cast::<Instance>();
    // SAFETY: `c` is NULL or a live instance per the calling convention;
    // the magic tag catches some stale or foreign pointers.
    if p.is_null() || unsafe { (*p).magic } != INSTANCE_MAGIC {
        return fmi3Status::fmi3Error;
    }
    guard(
        || {
            // SAFETY: as above; used from one thread at a time, and this is
            // the only reference to it.
            let inst = unsafe { &mut *p };
            match inst.require(call) {
                Ok(()) => f(inst),
                Err(s) => s,
            }
        },
        |msg| {
            // SAFETY: as above; the borrow inside the closure ended with the unwind.
            let inst = unsafe { &mut *p };
            inst.phase = Phase::Error;
            inst.error(&msg)
        },
    )
}

/// Returns `"3.0"`.
#[no_mangle]
pub extern "C" fn fmi3GetVersion() -> *const std::ffi::c_char {
    guard(|| c"3.0".as_ptr(), |_| c"3.0".as_ptr())
}

/// Enables or disables log categories (all of them if `nCategories` is 0).
/// Errors are always logged.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    instance: fmi3Instance,
    loggingOn: fmi3Boolean,
    nCategories: usize,
    categories: *const fmi3String,
) -> fmi3Status {
    let on = loggingOn != 0;
    let f = |inst: &mut Instance| {
        // SAFETY: `nCategories` strings per the calling convention.
        let Some(cats) = (unsafe { slice(categories, nCategories) }) else {
            return inst.error("fmi3SetDebugLogging: categories is NULL");
        };
        // SAFETY: each category is NULL or NUL-terminated (calling convention).
        match unsafe { enable_categories(&mut inst.log.enabled, on, cats) } {
            Ok(()) => fmi3Status::fmi3OK,
            Err(m) => inst.error(&format!("fmi3SetDebugLogging: {m}")),
        }
    };
    // SAFETY: `instance` is NULL or live (calling convention).
    unsafe { with_instance(instance, Call::SetDebugLogging, f) }
}

/// The arguments of fmi3InstantiateCoSimulation that are checked.
struct Request {
    name: fmi3String,
    token: fmi3String,
    resources: fmi3String,
    event_mode_used: bool,
    n_intermediate: usize,
}

/// # Safety
/// The strings are NULL or NUL-terminated and alive for the call.
unsafe fn instantiate(log: &Log, r: &Request) -> Result<Box<Instance>, String> {
    // SAFETY: per this function's contract.
    unsafe { c_str(r.name, "instanceName") }?;
    let expected = instantiation_token().map_err(|e| e.to_string())?;
    // SAFETY: per this function's contract.
    let given = unsafe { c_str(r.token, "instantiationToken") }?;
    if given != expected {
        return Err(format!(
            "instantiationToken {given} does not match this FMU's {expected} \
             (stale modelDescription.xml?)"
        ));
    }
    if r.event_mode_used {
        return Err(
            "eventModeUsed = true, but this FMU has no Event Mode (hasEventMode=false)".into(),
        );
    }
    if r.n_intermediate > 0 {
        return Err(
            "requiredIntermediateVariables given, but providesIntermediateUpdate=false".into(),
        );
    }
    let resources = if r.resources.is_null() {
        None
    } else {
        // SAFETY: per this function's contract.
        let p = unsafe { c_str(r.resources, "resourcePath") }?;
        Some(PathBuf::from(p)).filter(|p| p.is_dir())
    };
    let model = Model::new(resources.clone()).map_err(|e| e.to_string())?;
    crate::ffi::pin_library();
    Ok(Box::new(Instance {
        magic: INSTANCE_MAGIC,
        log: log.clone(),
        phase: Phase::Instantiated,
        model,
        resources,
        token: expected,
        strings: Vec::new(),
        stop_time: None,
        states: Vec::new(),
    }))
}

/// Creates a Co-Simulation instance; NULL on failure (with the reason
/// logged). Checks the instantiation token, refuses `eventModeUsed` and
/// required intermediate variables; `resourcePath` may be NULL (built-in
/// default scene); `logMessage` may be NULL.
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    instanceName: fmi3String,
    instantiationToken: fmi3String,
    resourcePath: fmi3String,
    _visible: fmi3Boolean,
    loggingOn: fmi3Boolean,
    eventModeUsed: fmi3Boolean,
    _earlyReturnAllowed: fmi3Boolean,
    _requiredIntermediateVariables: *const fmi3ValueReference,
    nRequiredIntermediateVariables: usize,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
    _intermediateUpdate: fmi3IntermediateUpdateCallback,
) -> fmi3Instance {
    let log = Log {
        callback: logMessage,
        env: instanceEnvironment,
        enabled: [true, true, loggingOn != 0],
    };
    let req = Request {
        name: instanceName,
        token: instantiationToken,
        resources: resourcePath,
        event_mode_used: eventModeUsed != 0,
        n_intermediate: nRequiredIntermediateVariables,
    };
    guard(
        || {
            // SAFETY: the strings are NULL or NUL-terminated (calling convention).
            match unsafe { instantiate(&log, &req) } {
                Ok(inst) => {
                    inst.info("instantiated (FMI 3.0 Co-Simulation)");
                    Box::into_raw(inst).cast()
                }
                Err(m) => {
                    let msg = format!("fmi3InstantiateCoSimulation: {m}");
                    log.send(fmi3Status::fmi3Error, CAT_ERROR, &msg);
                    ptr::null_mut()
                }
            }
        },
        |m| {
            log.send(fmi3Status::fmi3Error, CAT_ERROR, &m);
            ptr::null_mut()
        },
    )
}

/// Frees an instance and the FMU states it handed out that are still
/// alive (NULL is ignored).
#[no_mangle]
pub unsafe extern "C" fn fmi3FreeInstance(instance: fmi3Instance) {
    let p = instance.cast::<Instance>();
    // SAFETY: NULL or a live instance, not used again by the importer.
    if p.is_null() || unsafe { (*p).magic } != INSTANCE_MAGIC {
        return;
    }
    guard(
        || {
            // SAFETY: `p` came from `Box::into_raw` in
            // fmi3InstantiateCoSimulation and is freed once (the cleared
            // magic refuses a second free while the memory is not reused).
            let mut inst = unsafe { Box::from_raw(p) };
            debug_assert!(Call::FreeInstance.allows(inst.phase));
            inst.magic = 0;
            drop(inst);
        },
        |_| (),
    )
}

/// Sets the start time and the stop time (if defined, fmi3DoStep refuses
/// to step past it) and enters Initialization Mode.
#[no_mangle]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    instance: fmi3Instance,
    _toleranceDefined: fmi3Boolean,
    _tolerance: fmi3Float64,
    startTime: fmi3Float64,
    stopTimeDefined: fmi3Boolean,
    stopTime: fmi3Float64,
) -> fmi3Status {
    let f = |inst: &mut Instance| {
        let stop = (stopTimeDefined != 0).then_some(stopTime);
        if stop.is_some_and(|s| s.is_nan() || s < startTime) {
            return inst.error(&format!(
                "fmi3EnterInitializationMode: stop time {stopTime} is before start time {startTime}"
            ));
        }
        let r = inst.model.setup(startTime);
        if r.is_ok() {
            inst.stop_time = stop;
            inst.phase = Phase::Initialization;
        }
        inst.finish("fmi3EnterInitializationMode", r)
    };
    // SAFETY: `instance` is NULL or live (calling convention).
    unsafe { with_instance(instance, Call::EnterInitializationMode, f) }
}

/// Builds the simulation, applies the inputs, computes the outputs and
/// enters Step Mode (eventModeUsed is false). Values the scene does not
/// accept are refused (fmi3Error); the instance then stays in
/// Initialization Mode so that the importer can correct them.
#[no_mangle]
pub unsafe extern "C" fn fmi3ExitInitializationMode(instance: fmi3Instance) -> fmi3Status {
    let f = |inst: &mut Instance| {
        let r = inst.model.initialize();
        let ok = r.is_ok();
        let s = inst.finish("fmi3ExitInitializationMode", r);
        if ok && inst.phase == Phase::Initialization {
            inst.phase = Phase::Step;
        }
        s
    };
    // SAFETY: `instance` is NULL or live (calling convention).
    unsafe { with_instance(instance, Call::ExitInitializationMode, f) }
}

/// Enters Configuration Mode (from Instantiated): only the structural
/// parameters may be read and set there.
#[no_mangle]
pub unsafe extern "C" fn fmi3EnterConfigurationMode(instance: fmi3Instance) -> fmi3Status {
    let f = |inst: &mut Instance| {
        inst.phase = Phase::Configuration;
        fmi3Status::fmi3OK
    };
    // SAFETY: `instance` is NULL or live (calling convention).
    unsafe { with_instance(instance, Call::EnterConfigurationMode, f) }
}

/// Back to Instantiated from Configuration Mode.
#[no_mangle]
pub unsafe extern "C" fn fmi3ExitConfigurationMode(instance: fmi3Instance) -> fmi3Status {
    let f = |inst: &mut Instance| {
        inst.phase = Phase::Instantiated;
        fmi3Status::fmi3OK
    };
    // SAFETY: `instance` is NULL or live (calling convention).
    unsafe { with_instance(instance, Call::ExitConfigurationMode, f) }
}

/// Not allowed in any state of this FMU (hasEventMode=false, so
/// eventModeUsed is false): fmi3Error.
#[no_mangle]
pub unsafe extern "C" fn fmi3EnterEventMode(instance: fmi3Instance) -> fmi3Status {
    // The state table refuses it in every phase.
    // SAFETY: `instance` is NULL or live (calling convention).
    unsafe { with_instance(instance, Call::EnterEventMode, |_| fmi3Status::fmi3Error) }
}

/// Not allowed in any state of this FMU (only from Event Mode): fmi3Error.
#[no_mangle]
pub unsafe extern "C" fn fmi3EnterStepMode(instance: fmi3Instance) -> fmi3Status {
    // The state table refuses it in every phase.
    // SAFETY: `instance` is NULL or live (calling convention).
    unsafe { with_instance(instance, Call::EnterStepMode, |_| fmi3Status::fmi3Error) }
}

/// Ends the simulation (values stay readable).
#[no_mangle]
pub unsafe extern "C" fn fmi3Terminate(instance: fmi3Instance) -> fmi3Status {
    let f = |inst: &mut Instance| {
        inst.phase = Phase::Terminated;
        fmi3Status::fmi3OK
    };
    // SAFETY: `instance` is NULL or live (calling convention).
    unsafe { with_instance(instance, Call::Terminate, f) }
}

/// Back to the state after instantiation (all values at their start
/// values, no stop time). FMU states stay valid.
#[no_mangle]
pub unsafe extern "C" fn fmi3Reset(instance: fmi3Instance) -> fmi3Status {
    let f = |inst: &mut Instance| match Model::new(inst.resources.clone()) {
        Ok(m) => {
            inst.model = m;
            inst.stop_time = None;
            inst.phase = Phase::Instantiated;
            fmi3Status::fmi3OK
        }
        Err(e) => {
            inst.phase = Phase::Error;
            inst.error(&format!("fmi3Reset: {e}"))
        }
    };
    // SAFETY: `instance` is NULL or live (calling convention).
    unsafe { with_instance(instance, Call::Reset, f) }
}

/// Writes `v` to `p` unless `p` is NULL.
///
/// # Safety
/// `p` is NULL or valid for a write of `T`.
unsafe fn put<T>(p: *mut T, v: T) {
    if !p.is_null() {
        // SAFETY: non-NULL and writable per the contract.
        unsafe { p.write(v) };
    }
}

/// Advances from `currentCommunicationPoint` (must equal the FMU's time)
/// by `communicationStepSize` (> 0; not past a defined stop time). Never
/// returns early, never needs event handling, never asks to terminate;
/// `lastSuccessfulTime` is the FMU's time after the call. A refused call
/// changes nothing; a solver failure moves to the error phase.
#[no_mangle]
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
    let f = |inst: &mut Instance| {
        let (t, h) = (currentCommunicationPoint, communicationStepSize);
        let end = t + h;
        let past = inst
            .stop_time
            .filter(|stop| end > stop + 1e-6 * stop.abs().max(1.0));
        let s = match past {
            Some(stop) => inst.error(&format!(
                "fmi3DoStep: the step from {t} by {h} ends at {end}, past the stop time \
                 {stop} of fmi3EnterInitializationMode"
            )),
            None => {
                let r = inst.model.do_step(t, h);
                inst.finish("fmi3DoStep", r)
            }
        };
        // SAFETY: each out-argument is NULL or writable (calling convention).
        unsafe { put(eventHandlingNeeded, fmi3False) };
        // SAFETY: as above.
        unsafe { put(terminateSimulation, fmi3False) };
        // SAFETY: as above.
        unsafe { put(earlyReturn, fmi3False) };
        // SAFETY: as above.
        unsafe { put(lastSuccessfulTime, inst.model.time()) };
        s
    };
    // SAFETY: `instance` is NULL or live (calling convention).
    unsafe { with_instance(instance, Call::DoStep, f) }
}

#[cfg(test)]
mod tests;
