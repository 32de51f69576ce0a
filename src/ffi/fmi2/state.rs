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

/// The FMU state behind `s`, if it is one of ours.
unsafe fn state_ref<'a>(s: fmi2FMUstate) -> Option<&'a mut FmuState> {
    let p = s.cast::<FmuState>();
    // SAFETY: `s` is NULL or a state returned by this FMU per the convention.
    (!p.is_null() && unsafe { (*p).magic } == FMU_STATE_MAGIC).then(|| unsafe { &mut *p })
}

/// Not supported (fmi2DoStep is synchronous): fmi2Error.
#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    unsafe {
        with_instance(c, |inst| {
            inst.error("fmi2CancelStep: not supported (fmi2DoStep is synchronous, canRunAsynchronuously=false)")
        })
    }
}

/// Copies the complete state (simulation, inputs, parameters, time) into
/// `*FMUstate` (a new state if `*FMUstate` is NULL, else reused).
#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe {
        with_instance(c, |inst| {
            if FMUstate.is_null() {
                return inst.error("fmi2GetFMUstate: FMUstate is NULL");
            }
            if inst.phase == Phase::Error {
                return inst.error("fmi2GetFMUstate: the instance is in the error phase");
            }
            let bytes = inst.model.save(&inst.guid);
            match state_ref(*FMUstate) {
                Some(s) => s.bytes = bytes,
                None => {
                    *FMUstate = Box::into_raw(Box::new(FmuState {
                        magic: FMU_STATE_MAGIC,
                        bytes,
                    }))
                    .cast()
                }
            }
            fmi2Status::fmi2OK
        })
    }
}

/// Restores a state from fmi2GetFMUstate / fmi2DeSerializeFMUstate (also
/// after an error, which returns the instance to Step Mode).
#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status {
    unsafe {
        with_instance(c, |inst| {
            let Some(s) = state_ref(FMUstate) else {
                return inst.error("fmi2SetFMUstate: not an FMU state of this FMU");
            };
            match inst.model.restore(&s.bytes, &inst.guid) {
                Ok(()) => {
                    if matches!(inst.phase, Phase::Error | Phase::Terminated) {
                        inst.phase = if inst.model.is_built() {
                            Phase::StepComplete
                        } else {
                            Phase::Instantiated
                        };
                    }
                    inst.info(&format!("FMU state restored at t = {}", inst.model.time()));
                    fmi2Status::fmi2OK
                }
                Err(e) => inst.error(&format!("fmi2SetFMUstate: {e}")),
            }
        })
    }
}

/// Frees a state and sets `*FMUstate` to NULL (NULL is ignored).
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe {
        with_instance(c, |inst| {
            if FMUstate.is_null() || (*FMUstate).is_null() {
                return fmi2Status::fmi2OK;
            }
            let Some(s) = state_ref(*FMUstate) else {
                return inst.error("fmi2FreeFMUstate: not an FMU state of this FMU");
            };
            s.magic = 0;
            drop(Box::from_raw(s as *mut FmuState));
            *FMUstate = ptr::null_mut();
            fmi2Status::fmi2OK
        })
    }
}

/// Size in bytes of the serialized state.
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    unsafe {
        with_instance(c, |inst| match (state_ref(FMUstate), size.is_null()) {
            (Some(s), false) => {
                *size = s.bytes.len();
                fmi2Status::fmi2OK
            }
            _ => inst.error("fmi2SerializedFMUstateSize: bad state or NULL size"),
        })
    }
}

/// Writes the state into `serializedState[size]` (restorable in another process).
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    serializedState: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    unsafe {
        with_instance(c, |inst| {
            let Some(s) = state_ref(FMUstate) else {
                return inst.error("fmi2SerializeFMUstate: not an FMU state of this FMU");
            };
            if serializedState.is_null() || size < s.bytes.len() {
                return inst.error(&format!(
                    "fmi2SerializeFMUstate: buffer of {size} bytes, {} needed",
                    s.bytes.len()
                ));
            }
            ptr::copy_nonoverlapping(
                s.bytes.as_ptr(),
                serializedState.cast::<u8>(),
                s.bytes.len(),
            );
            fmi2Status::fmi2OK
        })
    }
}

/// Makes a new state from bytes written by fmi2SerializeFMUstate.
#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    serializedState: *const fmi2Byte,
    size: usize,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe {
        with_instance(c, |inst| {
            let Some(bytes) = slice(serializedState.cast::<u8>(), size) else {
                return inst.error("fmi2DeSerializeFMUstate: serializedState is NULL");
            };
            if FMUstate.is_null() {
                return inst.error("fmi2DeSerializeFMUstate: FMUstate is NULL");
            }
            if let Err(e) = Model::check_state(bytes, &inst.guid) {
                return inst.error(&format!("fmi2DeSerializeFMUstate: {e}"));
            }
            let state = FmuState {
                magic: FMU_STATE_MAGIC,
                bytes: bytes.to_vec(),
            };
            *FMUstate = Box::into_raw(Box::new(state)).cast();
            fmi2Status::fmi2OK
        })
    }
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
    unsafe {
        with_instance(c, |inst| {
            inst.error(
                "fmi2GetDirectionalDerivative: not supported (providesDirectionalDerivative=false)",
            )
        })
    }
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
    unsafe {
        with_instance(c, |inst| {
            inst.error("fmi2SetRealInputDerivatives: not supported (canInterpolateInputs=false)")
        })
    }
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
    unsafe {
        with_instance(c, |inst| {
            inst.error("fmi2GetRealOutputDerivatives: not supported (maxOutputDerivativeOrder=0)")
        })
    }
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
    unsafe { with_instance(c, |inst| no_status(inst, "fmi2GetStatus", s)) }
}

/// `fmi2LastSuccessfulTime`: the FMU's time; other kinds: fmi2Discard.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: fmi2Component,
    s: c_int,
    value: *mut fmi2Real,
) -> fmi2Status {
    unsafe {
        with_instance(c, |inst| {
            if s != fmi2LastSuccessfulTime {
                return no_status(inst, "fmi2GetRealStatus", s);
            }
            if value.is_null() {
                return inst.error("fmi2GetRealStatus: value is NULL");
            }
            *value = inst.model.time();
            fmi2Status::fmi2OK
        })
    }
}

/// No Integer status kinds exist: fmi2Discard.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: fmi2Component,
    s: c_int,
    _value: *mut fmi2Integer,
) -> fmi2Status {
    unsafe { with_instance(c, |inst| no_status(inst, "fmi2GetIntegerStatus", s)) }
}

/// `fmi2Terminated`: false (the FMU never asks to stop); other kinds: fmi2Discard.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: fmi2Component,
    s: c_int,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    unsafe {
        with_instance(c, |inst| {
            if s != fmi2Terminated {
                return no_status(inst, "fmi2GetBooleanStatus", s);
            }
            if value.is_null() {
                return inst.error("fmi2GetBooleanStatus: value is NULL");
            }
            *value = fmi2False;
            fmi2Status::fmi2OK
        })
    }
}

/// Not available (fmi2DoStep never returns fmi2Pending): fmi2Discard.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: fmi2Component,
    s: c_int,
    _value: *mut fmi2String,
) -> fmi2Status {
    unsafe { with_instance(c, |inst| no_status(inst, "fmi2GetStringStatus", s)) }
}
