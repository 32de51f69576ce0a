//! FMI 3.0 FMU-state functions: get/set/free, serialize/deserialize. The
//! bytes are the model's ([`Model::save`]) with the phase, sealed by
//! `crate::ffi::seal` (tag `WSPHFMI3`, format version, checksum), as the
//! FMI 2.0 shell does; corrupted, truncated or foreign bytes are refused
//! at fmi3DeserializeFMUState. Same safety contract as [`crate::ffi::fmi3`].
#![allow(non_snake_case, clippy::missing_safety_doc)]

use super::instance::*;
use super::types::*;
use super::with_instance;
use crate::ffi::fmi2::instance::FmuState;
use crate::ffi::fmi2::slice;
use crate::ffi::model::Model;
use std::ptr;

/// Tags the bytes of a sealed FMI 3.0 FMU state.
const SEAL_MAGIC: &[u8; 8] = b"WSPHFMI3";

/// The sealed bytes of the phase and the model's state bytes.
pub(crate) fn seal(phase: Phase, model: &[u8]) -> Vec<u8> {
    crate::ffi::seal::seal(SEAL_MAGIC, phase as u8, model)
}

/// The phase and the model's state bytes of [`seal`]ed bytes.
pub(crate) fn unseal(bytes: &[u8]) -> Result<(Phase, &[u8]), String> {
    let (phase, body) = crate::ffi::seal::unseal(SEAL_MAGIC, "FMI 3.0", bytes)?;
    let phase = Phase::from_u8(phase).ok_or("bad phase in the FMU state")?;
    Ok((phase, body))
}

/// Copies the complete state (simulation, values, time, phase) into
/// `*FMUState` (a new state if NULL, else that state of this instance is
/// overwritten).
#[no_mangle]
pub unsafe extern "C" fn fmi3GetFMUState(
    instance: fmi3Instance,
    FMUState: *mut fmi3FMUState,
) -> fmi3Status {
    let f = |inst: &mut Instance| {
        if FMUState.is_null() {
            return inst.error("fmi3GetFMUState: FMUState is NULL");
        }
        // SAFETY: non-NULL, readable and writable per the calling convention.
        let given = unsafe { *FMUState };
        let bytes = seal(inst.phase, &inst.model.save(&inst.token));
        if given.is_null() {
            let handle = inst.track(FmuState::new(bytes));
            // SAFETY: as above.
            unsafe { *FMUState = handle };
            return fmi3Status::fmi3OK;
        }
        match inst.state_index(given) {
            Some(i) => {
                inst.states[i].bytes = bytes;
                fmi3Status::fmi3OK
            }
            None => {
                inst.error("fmi3GetFMUState: *FMUState is not NULL nor a state of this instance")
            }
        }
    };
    // SAFETY: `instance` is NULL or live (calling convention).
    unsafe { with_instance(instance, Call::GetFMUState, f) }
}

/// Restores a state of this instance, its phase included. On error
/// nothing changes.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetFMUState(
    instance: fmi3Instance,
    FMUState: fmi3FMUState,
) -> fmi3Status {
    let f = |inst: &mut Instance| {
        let Some(i) = inst.state_index(FMUState) else {
            return inst.error("fmi3SetFMUState: not an FMU state of this instance");
        };
        let bytes = std::mem::take(&mut inst.states[i].bytes);
        let r = unseal(&bytes).and_then(|(phase, model)| {
            inst.model
                .restore(model, &inst.token)
                .map(|()| phase)
                .map_err(|e| e.to_string())
        });
        inst.states[i].bytes = bytes;
        match r {
            Ok(phase) => {
                inst.phase = phase;
                inst.info(&format!("FMU state restored at t = {}", inst.model.time()));
                fmi3Status::fmi3OK
            }
            Err(m) => inst.error(&format!("fmi3SetFMUState: {m}")),
        }
    };
    // SAFETY: `instance` is NULL or live (calling convention).
    unsafe { with_instance(instance, Call::SetFMUState, f) }
}

/// Frees a state of this instance and sets `*FMUState` to NULL (NULL is ignored).
#[no_mangle]
pub unsafe extern "C" fn fmi3FreeFMUState(
    instance: fmi3Instance,
    FMUState: *mut fmi3FMUState,
) -> fmi3Status {
    let f = |inst: &mut Instance| {
        if FMUState.is_null() {
            return fmi3Status::fmi3OK;
        }
        // SAFETY: non-NULL, readable and writable per the calling convention.
        let given = unsafe { *FMUState };
        if given.is_null() {
            return fmi3Status::fmi3OK;
        }
        let Some(i) = inst.state_index(given) else {
            return inst.error("fmi3FreeFMUState: not an FMU state of this instance");
        };
        drop(inst.states.swap_remove(i));
        // SAFETY: as above.
        unsafe { *FMUState = ptr::null_mut() };
        fmi3Status::fmi3OK
    };
    // SAFETY: `instance` is NULL or live (calling convention).
    unsafe { with_instance(instance, Call::FreeFMUState, f) }
}

/// Size in bytes of the serialized state.
#[no_mangle]
pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
    instance: fmi3Instance,
    FMUState: fmi3FMUState,
    size: *mut usize,
) -> fmi3Status {
    let f = |inst: &mut Instance| match (inst.state_index(FMUState), size.is_null()) {
        (Some(i), false) => {
            // SAFETY: non-NULL and writable per the calling convention.
            unsafe { *size = inst.states[i].bytes.len() };
            fmi3Status::fmi3OK
        }
        _ => inst.error("fmi3SerializedFMUStateSize: not a state of this instance, or NULL size"),
    };
    // SAFETY: `instance` is NULL or live (calling convention).
    unsafe { with_instance(instance, Call::SerializedFMUStateSize, f) }
}

/// Writes the state into `serializedState[size]`.
#[no_mangle]
pub unsafe extern "C" fn fmi3SerializeFMUState(
    instance: fmi3Instance,
    FMUState: fmi3FMUState,
    serializedState: *mut fmi3Byte,
    size: usize,
) -> fmi3Status {
    let f = |inst: &mut Instance| {
        let Some(i) = inst.state_index(FMUState) else {
            return inst.error("fmi3SerializeFMUState: not an FMU state of this instance");
        };
        let bytes = &inst.states[i].bytes;
        if serializedState.is_null() || size < bytes.len() {
            return inst.error(&format!(
                "fmi3SerializeFMUState: buffer of {size} bytes, {} needed",
                bytes.len()
            ));
        }
        // SAFETY: non-NULL with `size` ≥ bytes.len() writable bytes (calling
        // convention); the importer's buffer does not overlap the state's.
        unsafe { ptr::copy_nonoverlapping(bytes.as_ptr(), serializedState, bytes.len()) };
        fmi3Status::fmi3OK
    };
    // SAFETY: `instance` is NULL or live (calling convention).
    unsafe { with_instance(instance, Call::SerializeFMUState, f) }
}

/// Makes a new state of this instance from bytes of fmi3SerializeFMUState;
/// refuses (fmi3Error) bytes of another format version, another FMU or
/// interface, truncated or corrupted ones (checksum).
#[no_mangle]
pub unsafe extern "C" fn fmi3DeserializeFMUState(
    instance: fmi3Instance,
    serializedState: *const fmi3Byte,
    size: usize,
    FMUState: *mut fmi3FMUState,
) -> fmi3Status {
    let f = |inst: &mut Instance| {
        // SAFETY: `size` readable bytes per the calling convention.
        let Some(bytes) = (unsafe { slice(serializedState, size) }) else {
            return inst.error("fmi3DeserializeFMUState: serializedState is NULL");
        };
        if FMUState.is_null() {
            return inst.error("fmi3DeserializeFMUState: FMUState is NULL");
        }
        let checked = unseal(bytes).and_then(|(_, model)| {
            Model::check_state(model, &inst.token).map_err(|e| e.to_string())
        });
        if let Err(e) = checked {
            return inst.error(&format!("fmi3DeserializeFMUState: {e}"));
        }
        let handle = inst.track(FmuState::new(bytes.to_vec()));
        // SAFETY: non-NULL and writable per the calling convention.
        unsafe { *FMUState = handle };
        fmi3Status::fmi3OK
    };
    // SAFETY: `instance` is NULL or live (calling convention).
    unsafe { with_instance(instance, Call::DeserializeFMUState, f) }
}
