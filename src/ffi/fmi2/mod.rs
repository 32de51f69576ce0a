//! The 34 FMI 2.0 functions (Co-Simulation plus the common ones) with
//! their standard unprefixed names, exported from the cdylib.
//!
//! A thin shell: each function checks its pointers, catches panics and
//! calls the instance (state machine, logging) and the
//! [`crate::ffi::model::Model`]. This file has the
//! life cycle, get/set and fmi2DoStep; [`crate::ffi::fmi2::state`] has the FMU
//! state functions, the status queries and the functions not supported
//! for this Co-Simulation FMU (they return `fmi2Error` and log why).
//!
//! # Safety
//! Every function follows the FMI 2.0 calling convention: `c` is NULL or
//! a component returned by `fmi2Instantiate` and not yet freed; array
//! arguments point to at least the given number of elements (they may be
//! NULL when the count is 0); strings are NUL-terminated UTF-8; an
//! instance is used from one thread at a time. NULL components and
//! arrays are detected and rejected.
//!
//! # Phases
//! Which function may be called in which phase is one table,
//! `instance::Call::allowed` (the standard's section 4.2.4); a call
//! outside it returns fmi2Error with the reason logged and changes
//! nothing. A call that fails returns fmi2Error and then either
//! * changes nothing and keeps the phase, when it was *refused*: a bad
//!   argument, a value, parameter or scene the model does not accept
//!   (also at fmi2ExitInitializationMode, which then stays in
//!   Initialization Mode), a step that does not start at the FMU's time
//!   or ends past `stopTime`. The importer may correct it and call again
//!   (an importer that treats every fmi2Error as final is unaffected); or
//! * moves the instance to the error phase, when the simulation cannot go
//!   on (a solver failure, a non-finite output, a panic). There only the
//!   getters (last good values), the FMU-state functions, fmi2SetDebugLogging,
//!   fmi2Reset and fmi2FreeInstance are allowed.
//!
//! An FMU state records the phase it was taken in; fmi2SetFMUstate
//! restores it, as the Reference FMUs do (so a state taken in Step Mode,
//! restored into a fresh instance right after fmi2Instantiate — fmusim's
//! `--initial-fmu-state-file` — is in Step Mode: its outputs can be read
//! and fmi2DoStep continues). States are owned by the instance that made
//! them: fmi2FreeInstance frees those still alive. Serialized states carry
//! a format version and a checksum; fmi2DeSerializeFMUstate refuses
//! corrupted or truncated bytes.
#![allow(non_snake_case, clippy::missing_safety_doc)]

pub(crate) mod instance;
pub mod state;
pub mod types;

use crate::ffi::model::Model;
use crate::ffi::model_description::guid;
use crate::ffi::variables::Value;
use crate::ffi::{c_str, c_string, enable_categories, guard};
use instance::*;
use std::ffi::{c_char, c_int, CString};
use std::ptr;
use types::*;

/// `&[T]` from a C array; `None` if NULL with `n > 0`.
///
/// # Safety
/// `p` is NULL or valid for reads of `n` elements for `'a`.
pub(super) unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    match (n, p.is_null()) {
        (0, _) => Some(&[]),
        (_, true) => None,
        // SAFETY: non-NULL and `n` elements long per the calling convention.
        _ => Some(unsafe { std::slice::from_raw_parts(p, n) }),
    }
}

/// `&mut [T]` from a C array; `None` if NULL with `n > 0`.
///
/// # Safety
/// `p` is NULL or valid for writes of `n` elements for `'a`, not aliased.
pub(super) unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    match (n, p.is_null()) {
        (0, _) => Some(&mut []),
        (_, true) => None,
        // SAFETY: non-NULL and `n` elements long per the calling convention.
        _ => Some(unsafe { std::slice::from_raw_parts_mut(p, n) }),
    }
}

/// Checks in the state table that `call` is allowed in the instance's
/// phase and runs `f` on the instance behind `c`, catching panics (a panic
/// puts the instance in the error phase). fmi2Error for NULL or a
/// component that is not a live instance.
///
/// # Safety
/// `c` is NULL or a component from fmi2Instantiate, not yet freed and
/// not in use by another thread.
pub(super) unsafe fn with_instance(
    c: fmi2Component,
    call: Call,
    f: impl FnOnce(&mut Instance) -> fmi2Status,
) -> fmi2Status {
    let p = c.cast::<Instance>();
    // SAFETY: `c` is NULL or a live instance per the calling convention;
    // the magic tag catches some stale or foreign pointers.
    if p.is_null() || unsafe { (*p).magic } != INSTANCE_MAGIC {
        return fmi2Status::fmi2Error;
    }
    guard(
        || {
            // SAFETY: as above; the instance is used from one thread at a
            // time, and this is the only reference to it.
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

/// Returns `"default"`.
#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    guard(|| c"default".as_ptr(), |_| c"default".as_ptr())
}

/// Returns `"2.0"`.
#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    guard(|| c"2.0".as_ptr(), |_| c"2.0".as_ptr())
}

/// Enables or disables log categories (all of them if `nCategories` is 0).
/// Errors are always logged.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    nCategories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    let f = |inst: &mut Instance| {
        // SAFETY: `nCategories` strings per the calling convention.
        let Some(cats) = (unsafe { slice(categories, nCategories) }) else {
            return inst.error("fmi2SetDebugLogging: categories is NULL");
        };
        // SAFETY: each category is NULL or NUL-terminated (calling convention).
        match unsafe { enable_categories(&mut inst.log.enabled, loggingOn != 0, cats) } {
            Ok(()) => fmi2Status::fmi2OK,
            Err(m) => inst.error(&format!("fmi2SetDebugLogging: {m}")),
        }
    };
    // SAFETY: `c` is NULL or a live instance (calling convention).
    unsafe { with_instance(c, Call::SetDebugLogging, f) }
}

/// # Safety
/// The string arguments are NULL or NUL-terminated and alive for the call.
unsafe fn instantiate(
    log: &mut Log,
    instanceName: fmi2String,
    fmuType: c_int,
    fmuGUID: fmi2String,
    fmuResourceLocation: fmi2String,
) -> Result<Box<Instance>, String> {
    // SAFETY: per this function's contract.
    let name = unsafe { c_str(instanceName, "instanceName") }?;
    log.name = c_string(name);
    if fmuType != fmi2CoSimulation {
        return Err(format!(
            "fmuType {fmuType} is not supported: this FMU is Co-Simulation only"
        ));
    }
    let expected = guid().map_err(|e| e.to_string())?;
    // SAFETY: per this function's contract.
    let given = unsafe { c_str(fmuGUID, "fmuGUID") }?;
    if given != expected {
        return Err(format!(
            "GUID {given} does not match this FMU's {expected} (stale modelDescription.xml?)"
        ));
    }
    let resources = if fmuResourceLocation.is_null() {
        None
    } else {
        // SAFETY: per this function's contract.
        let uri = unsafe { c_str(fmuResourceLocation, "fmuResourceLocation") }?;
        match resource_path(uri) {
            Ok(p) => Some(p),
            Err(m) => {
                log.send(
                    fmi2Status::fmi2Warning,
                    CAT_WARNING,
                    &format!("{m}; using the built-in default scene"),
                );
                None
            }
        }
    };
    let model = Model::new(resources.clone()).map_err(|e| e.to_string())?;
    crate::ffi::pin_library();
    Ok(Box::new(Instance {
        magic: INSTANCE_MAGIC,
        log: log.clone(),
        phase: Phase::Instantiated,
        model,
        resources,
        guid: expected,
        strings: Vec::new(),
        stop_time: None,
        states: Vec::new(),
    }))
}

/// Creates an instance; NULL on failure (with the reason logged). Checks
/// `fmuType` (Co-Simulation) and the GUID; `functions` and its logger may
/// be NULL; `fmuResourceLocation` may be NULL (built-in default scene).
#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instanceName: fmi2String,
    fmuType: c_int,
    fmuGUID: fmi2String,
    fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component {
    // SAFETY: `functions` is NULL or points to the importer's callbacks.
    let callbacks = (!functions.is_null()).then(|| unsafe { *functions });
    let mut log = Log {
        callbacks,
        name: CString::from(c"weirsph"),
        enabled: [true, true, loggingOn != 0],
    };
    let fallback = log.clone();
    guard(
        || {
            // SAFETY: the strings are NULL or NUL-terminated (calling convention).
            let made = unsafe {
                instantiate(
                    &mut log,
                    instanceName,
                    fmuType,
                    fmuGUID,
                    fmuResourceLocation,
                )
            };
            match made {
                Ok(inst) => {
                    inst.info("instantiated");
                    Box::into_raw(inst).cast()
                }
                Err(m) => {
                    log.send(
                        fmi2Status::fmi2Error,
                        CAT_ERROR,
                        &format!("fmi2Instantiate: {m}"),
                    );
                    ptr::null_mut()
                }
            }
        },
        |m| {
            fallback.send(fmi2Status::fmi2Error, CAT_ERROR, &m);
            ptr::null_mut()
        },
    )
}

/// Frees an instance and the FMU states it handed out that are still
/// alive (NULL is ignored).
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    let p = c.cast::<Instance>();
    // SAFETY: NULL or a live instance, not used again by the importer.
    if p.is_null() || unsafe { (*p).magic } != INSTANCE_MAGIC {
        return;
    }
    guard(
        || {
            // SAFETY: `p` came from `Box::into_raw` in fmi2Instantiate and
            // is freed once: the importer does not use it again, and the
            // cleared magic refuses a second free of the same memory while
            // it is not reused.
            let mut inst = unsafe { Box::from_raw(p) };
            debug_assert!(Call::FreeInstance.allows(inst.phase));
            inst.magic = 0;
            drop(inst);
        },
        |_| (),
    )
}

/// Sets the start time and the stop time (if defined, fmi2DoStep refuses
/// to step past it; the tolerance is unused).
#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    _toleranceDefined: fmi2Boolean,
    _tolerance: fmi2Real,
    startTime: fmi2Real,
    stopTimeDefined: fmi2Boolean,
    stopTime: fmi2Real,
) -> fmi2Status {
    let f = |inst: &mut Instance| {
        if stopTimeDefined != 0 && (stopTime.is_nan() || stopTime < startTime) {
            return inst.error(&format!(
                "fmi2SetupExperiment: stop time {stopTime} is before start time {startTime}"
            ));
        }
        let r = inst.model.setup(startTime);
        if r.is_ok() {
            inst.stop_time = (stopTimeDefined != 0).then_some(stopTime);
        }
        inst.finish("fmi2SetupExperiment", r)
    };
    // SAFETY: `c` is NULL or a live instance (calling convention).
    unsafe { with_instance(c, Call::SetupExperiment, f) }
}

/// Enters Initialization Mode.
#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    let f = |inst: &mut Instance| {
        inst.phase = Phase::Initialization;
        fmi2Status::fmi2OK
    };
    // SAFETY: `c` is NULL or a live instance (calling convention).
    unsafe { with_instance(c, Call::EnterInitializationMode, f) }
}

/// Builds the simulation from the parameters, applies the inputs,
/// computes the outputs and enters Step Mode. Values the scene in use does
/// not accept (its particle budget for `h_over_dx`, its inflow limits for
/// `q_in` and `h_in` together, an unknown scene) are refused with
/// fmi2Error and the reason logged; the instance then stays in
/// Initialization Mode, so that the importer can correct them and call
/// again (fmi2DoStep and fmi2Terminate are not allowed there).
#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    let f = |inst: &mut Instance| {
        let r = inst.model.initialize();
        let ok = r.is_ok();
        let s = inst.finish("fmi2ExitInitializationMode", r);
        if ok && inst.phase == Phase::Initialization {
            inst.phase = Phase::StepComplete;
            if let Some(sim) = inst.model.simulation() {
                let msg = format!(
                    "initialized: scene `{}`, dx = {} m, {} threads, SIMD path {}",
                    sim.scene().name,
                    sim.dx(),
                    sim.threads(),
                    crate::sph::operators::simd_path()
                );
                inst.info(&msg);
            }
        }
        s
    };
    // SAFETY: `c` is NULL or a live instance (calling convention).
    unsafe { with_instance(c, Call::ExitInitializationMode, f) }
}

/// Ends the simulation (values stay readable). Refused (fmi2Error) with
/// no simulation behind it.
#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    let f = |inst: &mut Instance| {
        if !inst.model.is_built() {
            return inst.error("fmi2Terminate: there is no simulation to terminate");
        }
        inst.phase = Phase::Terminated;
        fmi2Status::fmi2OK
    };
    // SAFETY: `c` is NULL or a live instance (calling convention).
    unsafe { with_instance(c, Call::Terminate, f) }
}

/// Back to the state after fmi2Instantiate (all values at their start
/// values, no stop time). FMU states stay valid.
#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    let f = |inst: &mut Instance| match Model::new(inst.resources.clone()) {
        Ok(m) => {
            inst.model = m;
            inst.stop_time = None;
            inst.phase = Phase::Instantiated;
            fmi2Status::fmi2OK
        }
        Err(e) => {
            inst.phase = Phase::Error;
            inst.error(&format!("fmi2Reset: {e}"))
        }
    };
    // SAFETY: `c` is NULL or a live instance (calling convention).
    unsafe { with_instance(c, Call::Reset, f) }
}

macro_rules! getter {
    ($(#[$doc:meta])* $fname:ident, $call:ident, $t:ty, $ty:literal, $conv:expr) => {
        $(#[$doc])*
        #[no_mangle]
        pub unsafe extern "C" fn $fname(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *mut $t,
        ) -> fmi2Status {
            let f = |inst: &mut Instance| {
                // SAFETY: `nvr` elements each (calling convention); `vr`
                // and `value` are distinct arrays.
                let (vrs, out) = unsafe { (slice(vr, nvr), slice_mut(value, nvr)) };
                let (Some(vrs), Some(out)) = (vrs, out) else {
                    return inst.error(concat!(stringify!($fname), ": NULL array"));
                };
                inst.get(stringify!($fname), $ty, vrs, out, $conv)
            };
            // SAFETY: `c` is NULL or a live instance (calling convention).
            unsafe { with_instance(c, Call::$call, f) }
        }
    };
}

getter!(
    /// Reads Real variables (outputs are never NaN).
    fmi2GetReal, GetReal, fmi2Real, "Real", |v| match v { Value::Real(x) => *x, _ => 0.0 });
getter!(
    /// Reads Integer variables.
    fmi2GetInteger, GetInteger, fmi2Integer, "Integer", |v| match v { Value::Integer(x) => *x, _ => 0 });
getter!(
    /// Reads Boolean variables.
    fmi2GetBoolean, GetBoolean, fmi2Boolean, "Boolean", |v| match v { Value::Boolean(b) => *b as fmi2Boolean, _ => 0 });

/// Reads String variables; the strings stay valid until the next call on this instance.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    let f = |inst: &mut Instance| {
        // SAFETY: `nvr` elements each (calling convention); distinct arrays.
        let (vrs, out) = unsafe { (slice(vr, nvr), slice_mut(value, nvr)) };
        let (Some(vrs), Some(out)) = (vrs, out) else {
            return inst.error("fmi2GetString: NULL array");
        };
        let mut texts = vec![String::new(); vrs.len()];
        let s = inst.get("fmi2GetString", "String", vrs, &mut texts, |v| match v {
            Value::String(s) => s.clone(),
            _ => String::new(),
        });
        inst.strings = texts.iter().map(|t| c_string(t)).collect();
        for (o, cs) in out.iter_mut().zip(&inst.strings) {
            *o = cs.as_ptr();
        }
        s
    };
    // SAFETY: `c` is NULL or a live instance (calling convention).
    unsafe { with_instance(c, Call::GetString, f) }
}

macro_rules! setter {
    ($(#[$doc:meta])* $fname:ident, $call:ident, $t:ty, $ty:literal, $conv:expr) => {
        $(#[$doc])*
        #[no_mangle]
        pub unsafe extern "C" fn $fname(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *const $t,
        ) -> fmi2Status {
            let f = |inst: &mut Instance| {
                // SAFETY: `nvr` elements each (calling convention).
                let (vrs, vals) = unsafe { (slice(vr, nvr), slice(value, nvr)) };
                let (Some(vrs), Some(vals)) = (vrs, vals) else {
                    return inst.error(concat!(stringify!($fname), ": NULL array"));
                };
                inst.set(stringify!($fname), $ty, vrs, vals.iter().map($conv))
            };
            // SAFETY: `c` is NULL or a live instance (calling convention).
            unsafe { with_instance(c, Call::$call, f) }
        }
    };
}

setter!(
    /// Sets Real parameters and inputs; NaN and out-of-range values are
    /// rejected with fmi2Error (nothing changes).
    fmi2SetReal, SetReal, fmi2Real, "Real", |x: &f64| Ok(Value::Real(*x)));
setter!(
    /// Sets Integer parameters.
    fmi2SetInteger, SetInteger, fmi2Integer, "Integer", |x: &c_int| Ok(Value::Integer(*x)));
setter!(
    /// Sets Boolean parameters.
    fmi2SetBoolean, SetBoolean, fmi2Boolean, "Boolean", |x: &c_int| Ok(Value::Boolean(*x != 0)));
setter!(
    /// Sets String parameters.
    fmi2SetString, SetString, fmi2String, "String",
    // SAFETY: each string is NULL or NUL-terminated and alive for the call.
    |s: &fmi2String| unsafe { c_str(*s, "value") }.map(|s| Value::String(s.to_string())));

/// Advances from `currentCommunicationPoint` (must equal the FMU's time)
/// by `communicationStepSize` (> 0, variable; the step must not end past
/// a defined `stopTime`). A refused call (bad step, rejected input, past
/// the stop time) returns fmi2Error and changes nothing; a solver failure
/// returns fmi2Error and moves to the error phase.
#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: fmi2Component,
    currentCommunicationPoint: fmi2Real,
    communicationStepSize: fmi2Real,
    _noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
) -> fmi2Status {
    let f = |inst: &mut Instance| {
        let end = currentCommunicationPoint + communicationStepSize;
        if let Some(stop) = inst.stop_time {
            // Tolerant of rounding in the importer's sum of steps (fmpy
            // takes a point within 1e-9 relative of stopTime as stopTime).
            if end > stop + 1e-6 * stop.abs().max(1.0) {
                return inst.error(&format!(
                    "fmi2DoStep: the step from {currentCommunicationPoint} by \
                     {communicationStepSize} ends at {end}, past the stop time {stop} \
                     of fmi2SetupExperiment"
                ));
            }
        }
        let r = inst
            .model
            .do_step(currentCommunicationPoint, communicationStepSize);
        inst.finish("fmi2DoStep", r)
    };
    // SAFETY: `c` is NULL or a live instance (calling convention).
    unsafe { with_instance(c, Call::DoStep, f) }
}

#[cfg(test)]
mod tests;
