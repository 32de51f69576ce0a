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

/// Tags the bytes of a sealed FMU state ([`seal`]).
const SEAL_MAGIC: &[u8; 8] = b"WSPHFMI2";
/// Format version of sealed FMU states; bump it when the layout of the
/// seal or of [`Model::save`] changes.
pub const STATE_FORMAT_VERSION: u32 = 1;
/// magic, version, phase, payload length.
const SEAL_HEAD: usize = 8 + 4 + 4 + 8;
/// The checksum after the payload.
const SEAL_TAIL: usize = 8;

/// FNV-1a 64 of `bytes` (the checksum of a sealed state).
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The bytes of an FMU state (what fmi2SerializeFMUstate writes):
/// `WSPHFMI2`, the format version (u32 LE), the phase the state was taken
/// in (u32 LE), the length (u64 LE) of the model's state bytes
/// ([`Model::save`]), those bytes, and the FNV-1a 64 (u64 LE) of
/// everything before it.
pub(crate) fn seal(phase: Phase, model: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(SEAL_HEAD + model.len() + SEAL_TAIL);
    out.extend_from_slice(SEAL_MAGIC);
    out.extend_from_slice(&STATE_FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&u32::from(phase as u8).to_le_bytes());
    out.extend_from_slice(&(model.len() as u64).to_le_bytes());
    out.extend_from_slice(model);
    let sum = fnv1a64(&out);
    out.extend_from_slice(&sum.to_le_bytes());
    out
}

/// The phase and the model's state bytes of [`seal`]ed bytes; an error
/// for anything else (another format or version, truncated, padded,
/// corrupted).
pub(crate) fn unseal(bytes: &[u8]) -> Result<(Phase, &[u8]), String> {
    let n = bytes.len();
    if n < SEAL_HEAD + SEAL_TAIL {
        return Err(format!("truncated FMU state ({n} bytes)"));
    }
    if &bytes[..8] != SEAL_MAGIC {
        return Err("not a weirsph FMI 2.0 FMU state".into());
    }
    let u32_at = |i: usize| u32::from_le_bytes(bytes[i..i + 4].try_into().expect("4 bytes"));
    let version = u32_at(8);
    if version != STATE_FORMAT_VERSION {
        return Err(format!(
            "FMU state format version {version}; this FMU reads version {STATE_FORMAT_VERSION}"
        ));
    }
    let len = u64::from_le_bytes(bytes[16..24].try_into().expect("8 bytes"));
    let expected = usize::try_from(len)
        .ok()
        .and_then(|l| l.checked_add(SEAL_HEAD + SEAL_TAIL));
    if expected != Some(n) {
        return Err(format!(
            "FMU state of {n} bytes, its header says {} (truncated or padded)",
            len.saturating_add((SEAL_HEAD + SEAL_TAIL) as u64)
        ));
    }
    let (body, tail) = bytes.split_at(n - SEAL_TAIL);
    let sum = u64::from_le_bytes(tail.try_into().expect("8 bytes"));
    if fnv1a64(body) != sum {
        return Err("FMU state checksum mismatch (corrupted bytes)".into());
    }
    let phase = u8::try_from(u32_at(12))
        .ok()
        .and_then(Phase::from_u8)
        .ok_or("bad phase in the FMU state")?;
    Ok((phase, &body[SEAL_HEAD..]))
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
