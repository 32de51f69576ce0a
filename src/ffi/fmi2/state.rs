//! FMI 2.0 FMU-state functions (get/set/free, serialize/deserialize), the
//! status queries, and the functions this Co-Simulation FMU does not
//! support (they return `fmi2Error` and log why). See [`crate::ffi::fmi2`] for
//! the calling convention (same safety contract).
#![allow(non_snake_case, clippy::missing_safety_doc)]

use super::instance::*;
use super::types::*;
use super::{slice, with_instance};
use crate::ffi::model::Model;
use std::ffi::c_int;
use std::ptr;

/// Tags the bytes of a sealed FMI 2.0 FMU state ([`seal`]).
const SEAL_MAGIC: &[u8; 8] = b"WSPHFMI2";
pub use crate::ffi::seal::{fnv1a64, STATE_FORMAT_VERSION};

/// The bytes of an FMU state (what fmi2SerializeFMUstate writes): the
/// phase the state was taken in and the model's state bytes
/// ([`Model::save`]), sealed by [`crate::ffi::seal::seal`] with `WSPHFMI2`.
pub(crate) fn seal(phase: Phase, model: &[u8]) -> Vec<u8> {
    crate::ffi::seal::seal(SEAL_MAGIC, phase as u8, model)
}

/// The phase and the model's state bytes of [`seal`]ed bytes; an error
/// for anything else (another format or version, truncated, padded,
/// corrupted).
pub(crate) fn unseal(bytes: &[u8]) -> Result<(Phase, &[u8]), String> {
    let (phase, body) = crate::ffi::seal::unseal(SEAL_MAGIC, "FMI 2.0", bytes)?;
    let phase = Phase::from_u8(phase).ok_or("bad phase in the FMU state")?;
    Ok((phase, body))
}

/// Not supported (fmi2DoStep is synchronous): fmi2Error, and not allowed
/// in any phase of this FMU (only while a step is in progress).
#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    let f = |inst: &mut Instance| {
        inst.error("fmi2CancelStep: not supported (fmi2DoStep is synchronous, canRunAsynchronuously=false)")
    };
    // SAFETY: `c` is NULL or a live instance (calling convention).
    unsafe { with_instance(c, Call::CancelStep, f) }
}

/// Copies the complete state (simulation, inputs, parameters, time,
/// phase) into `*FMUstate` (a new state if `*FMUstate` is NULL, else the
/// given state of this instance is overwritten). Allowed in every phase,
/// the error phase included.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    let f = |inst: &mut Instance| {
        if FMUstate.is_null() {
            return inst.error("fmi2GetFMUstate: FMUstate is NULL");
        }
        // SAFETY: non-NULL, and readable and writable per the calling convention.
        let given = unsafe { *FMUstate };
        let bytes = seal(inst.phase, &inst.model.save(&inst.guid));
        if given.is_null() {
            let handle = inst.track(FmuState::new(bytes));
            // SAFETY: as above.
            unsafe { *FMUstate = handle };
            return fmi2Status::fmi2OK;
        }
        match inst.state_index(given) {
            Some(i) => {
                inst.states[i].bytes = bytes;
                fmi2Status::fmi2OK
            }
            None => {
                inst.error("fmi2GetFMUstate: *FMUstate is not NULL nor a state of this instance")
            }
        }
    };
    // SAFETY: `c` is NULL or a live instance (calling convention).
    unsafe { with_instance(c, Call::GetFMUstate, f) }
}

/// Restores a state of this instance (from fmi2GetFMUstate or
/// fmi2DeSerializeFMUstate), its phase included: a state taken in Step
/// Mode puts the instance in Step Mode, also right after fmi2Instantiate
/// or after an error. On error nothing changes.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status {
    let f = |inst: &mut Instance| {
        let Some(i) = inst.state_index(FMUstate) else {
            return inst.error("fmi2SetFMUstate: not an FMU state of this instance");
        };
        let bytes = std::mem::take(&mut inst.states[i].bytes);
        let r = match unseal(&bytes) {
            Ok((phase, model)) => inst
                .model
                .restore(model, &inst.guid)
                .map(|()| phase)
                .map_err(|e| e.to_string()),
            Err(m) => Err(m),
        };
        inst.states[i].bytes = bytes;
        match r {
            Ok(phase) => {
                inst.phase = phase;
                inst.info(&format!(
                    "FMU state restored at t = {} (phase {phase:?})",
                    inst.model.time()
                ));
                fmi2Status::fmi2OK
            }
            Err(m) => inst.error(&format!("fmi2SetFMUstate: {m}")),
        }
    };
    // SAFETY: `c` is NULL or a live instance (calling convention).
    unsafe { with_instance(c, Call::SetFMUstate, f) }
}

/// Frees a state of this instance and sets `*FMUstate` to NULL (NULL is
/// ignored).
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    let f = |inst: &mut Instance| {
        if FMUstate.is_null() {
            return fmi2Status::fmi2OK;
        }
        // SAFETY: non-NULL, and readable and writable per the calling convention.
        let given = unsafe { *FMUstate };
        if given.is_null() {
            return fmi2Status::fmi2OK;
        }
        let Some(i) = inst.state_index(given) else {
            return inst.error("fmi2FreeFMUstate: not an FMU state of this instance");
        };
        drop(inst.states.swap_remove(i));
        // SAFETY: as above.
        unsafe { *FMUstate = ptr::null_mut() };
        fmi2Status::fmi2OK
    };
    // SAFETY: `c` is NULL or a live instance (calling convention).
    unsafe { with_instance(c, Call::FreeFMUstate, f) }
}

/// Size in bytes of the serialized state.
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    let f = |inst: &mut Instance| match (inst.state_index(FMUstate), size.is_null()) {
        (Some(i), false) => {
            // SAFETY: non-NULL and writable per the calling convention.
            unsafe { *size = inst.states[i].bytes.len() };
            fmi2Status::fmi2OK
        }
        _ => inst.error("fmi2SerializedFMUstateSize: not a state of this instance, or NULL size"),
    };
    // SAFETY: `c` is NULL or a live instance (calling convention).
    unsafe { with_instance(c, Call::SerializedFMUstateSize, f) }
}

/// Writes the state into `serializedState[size]` (restorable in another
/// process; format version and checksum included).
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    serializedState: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    let f = |inst: &mut Instance| {
        let Some(i) = inst.state_index(FMUstate) else {
            return inst.error("fmi2SerializeFMUstate: not an FMU state of this instance");
        };
        let bytes = &inst.states[i].bytes;
        if serializedState.is_null() || size < bytes.len() {
            return inst.error(&format!(
                "fmi2SerializeFMUstate: buffer of {size} bytes, {} needed",
                bytes.len()
            ));
        }
        // SAFETY: `serializedState` is non-NULL with `size` ≥ bytes.len()
        // writable bytes (calling convention); it is the importer's
        // buffer, so it does not overlap the state's own bytes.
        unsafe {
            ptr::copy_nonoverlapping(bytes.as_ptr(), serializedState.cast::<u8>(), bytes.len())
        };
        fmi2Status::fmi2OK
    };
    // SAFETY: `c` is NULL or a live instance (calling convention).
    unsafe { with_instance(c, Call::SerializeFMUstate, f) }
}

/// Makes a new state of this instance from bytes written by
/// fmi2SerializeFMUstate; refuses (fmi2Error) bytes of another format
/// version, another FMU, truncated or corrupted ones (checksum).
#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    serializedState: *const fmi2Byte,
    size: usize,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    let f = |inst: &mut Instance| {
        // SAFETY: `size` readable bytes per the calling convention.
        let Some(bytes) = (unsafe { slice(serializedState.cast::<u8>(), size) }) else {
            return inst.error("fmi2DeSerializeFMUstate: serializedState is NULL");
        };
        if FMUstate.is_null() {
            return inst.error("fmi2DeSerializeFMUstate: FMUstate is NULL");
        }
        let checked = unseal(bytes).and_then(|(_, model)| {
            Model::check_state(model, &inst.guid).map_err(|e| e.to_string())
        });
        if let Err(e) = checked {
            return inst.error(&format!("fmi2DeSerializeFMUstate: {e}"));
        }
        let handle = inst.track(FmuState::new(bytes.to_vec()));
        // SAFETY: non-NULL and writable per the calling convention.
        unsafe { *FMUstate = handle };
        fmi2Status::fmi2OK
    };
    // SAFETY: `c` is NULL or a live instance (calling convention).
    unsafe { with_instance(c, Call::DeSerializeFMUstate, f) }
}

/// Not supported (providesDirectionalDerivative=false): fmi2Error.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: fmi2Component,
    _vUnknown_ref: *const fmi2ValueReference,
    _nUnknown: usize,
    _vKnown_ref: *const fmi2ValueReference,
    _nKnown: usize,
    _dvKnown: *const fmi2Real,
    _dvUnknown: *mut fmi2Real,
) -> fmi2Status {
    let f = |inst: &mut Instance| {
        inst.error(
            "fmi2GetDirectionalDerivative: not supported (providesDirectionalDerivative=false)",
        )
    };
    // SAFETY: `c` is NULL or a live instance (calling convention).
    unsafe { with_instance(c, Call::GetDirectionalDerivative, f) }
}

/// Not supported (canInterpolateInputs=false): fmi2Error.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *const fmi2Real,
) -> fmi2Status {
    let f = |inst: &mut Instance| {
        inst.error("fmi2SetRealInputDerivatives: not supported (canInterpolateInputs=false)")
    };
    // SAFETY: `c` is NULL or a live instance (calling convention).
    unsafe { with_instance(c, Call::SetRealInputDerivatives, f) }
}

/// Not supported (maxOutputDerivativeOrder=0): fmi2Error.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    let f = |inst: &mut Instance| {
        inst.error("fmi2GetRealOutputDerivatives: not supported (maxOutputDerivativeOrder=0)")
    };
    // SAFETY: `c` is NULL or a live instance (calling convention).
    unsafe { with_instance(c, Call::GetRealOutputDerivatives, f) }
}

fn no_status(inst: &Instance, func: &str, kind: c_int) -> fmi2Status {
    inst.log.send(
        fmi2Status::fmi2Discard,
        CAT_WARNING,
        &format!("{func}: status kind {kind} is not available (fmi2DoStep is synchronous)"),
    );
    fmi2Status::fmi2Discard
}

/// Not available (fmi2DoStep never returns fmi2Pending): fmi2Discard.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(
    c: fmi2Component,
    s: c_int,
    _value: *mut c_int,
) -> fmi2Status {
    let f = |inst: &mut Instance| no_status(inst, "fmi2GetStatus", s);
    // SAFETY: `c` is NULL or a live instance (calling convention).
    unsafe { with_instance(c, Call::GetStatus, f) }
}

/// `fmi2LastSuccessfulTime`: the FMU's time; other kinds: fmi2Discard.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: fmi2Component,
    s: c_int,
    value: *mut fmi2Real,
) -> fmi2Status {
    let f = |inst: &mut Instance| {
        if s != fmi2LastSuccessfulTime {
            return no_status(inst, "fmi2GetRealStatus", s);
        }
        if value.is_null() {
            return inst.error("fmi2GetRealStatus: value is NULL");
        }
        // SAFETY: non-NULL and writable per the calling convention.
        unsafe { *value = inst.model.time() };
        fmi2Status::fmi2OK
    };
    // SAFETY: `c` is NULL or a live instance (calling convention).
    unsafe { with_instance(c, Call::GetRealStatus, f) }
}

/// No Integer status kinds exist: fmi2Discard.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: fmi2Component,
    s: c_int,
    _value: *mut fmi2Integer,
) -> fmi2Status {
    let f = |inst: &mut Instance| no_status(inst, "fmi2GetIntegerStatus", s);
    // SAFETY: `c` is NULL or a live instance (calling convention).
    unsafe { with_instance(c, Call::GetIntegerStatus, f) }
}

/// `fmi2Terminated`: false (the FMU never asks to stop); other kinds: fmi2Discard.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: fmi2Component,
    s: c_int,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    let f = |inst: &mut Instance| {
        if s != fmi2Terminated {
            return no_status(inst, "fmi2GetBooleanStatus", s);
        }
        if value.is_null() {
            return inst.error("fmi2GetBooleanStatus: value is NULL");
        }
        // SAFETY: non-NULL and writable per the calling convention.
        unsafe { *value = fmi2False };
        fmi2Status::fmi2OK
    };
    // SAFETY: `c` is NULL or a live instance (calling convention).
    unsafe { with_instance(c, Call::GetBooleanStatus, f) }
}

/// Not available (fmi2DoStep never returns fmi2Pending): fmi2Discard.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: fmi2Component,
    s: c_int,
    _value: *mut fmi2String,
) -> fmi2Status {
    let f = |inst: &mut Instance| no_status(inst, "fmi2GetStringStatus", s);
    // SAFETY: `c` is NULL or a live instance (calling convention).
    unsafe { with_instance(c, Call::GetStringStatus, f) }
}
