//! The shell tested through its `extern "C"` functions, with the reasons
//! read from the log ([`LOGGED`]) and the live FMU states counted
//! ([`LIVE_STATES`]): the state table call by call, FMU states freed with
//! the instance, sealed states.
#![allow(clippy::undocumented_unsafe_blocks)]

use super::instance::*;
use super::state::*;
use super::types::*;
use super::*;
use crate::ffi::variables::by_name;
use std::ptr::{null, null_mut};

fn instantiate(name: &str) -> fmi2Component {
    let name = CString::new(name).unwrap();
    let guid = CString::new(guid().unwrap()).unwrap();
    // SAFETY: NUL-terminated strings; NULL callbacks and resources are allowed.
    let c = unsafe {
        fmi2Instantiate(
            name.as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            null(),
            null(),
            0,
            1,
        )
    };
    assert!(!c.is_null());
    c
}

/// The instance behind `c` (for the test to set its phase).
fn inst<'a>(c: fmi2Component) -> &'a mut Instance {
    // SAFETY: `c` is a live instance of this test, used by this thread only.
    unsafe { &mut *c.cast::<Instance>() }
}

fn logged() -> usize {
    LOGGED.with(|l| l.borrow().len())
}

fn logged_since(n: usize) -> Vec<String> {
    LOGGED.with(|l| l.borrow()[n..].iter().map(|(_, m)| m.clone()).collect())
}

fn live_states() -> isize {
    LIVE_STATES.with(|n| n.get())
}

/// Instantiated → Step Mode with scene `tank`.
fn initialized(name: &str) -> fmi2Component {
    let c = instantiate(name);
    let scene = CString::new("tank").unwrap();
    let vr = by_name("scene").unwrap().vr;
    unsafe {
        assert_eq!(
            fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0),
            fmi2Status::fmi2OK
        );
        assert_eq!(
            fmi2SetString(c, &vr, 1, &scene.as_ptr()),
            fmi2Status::fmi2OK
        );
        assert_eq!(fmi2EnterInitializationMode(c), fmi2Status::fmi2OK);
        // fmi2Warning: the tank has no inflow, the inputs are ignored.
        assert_eq!(fmi2ExitInitializationMode(c), fmi2Status::fmi2Warning);
    }
    assert_eq!(inst(c).phase, Phase::StepComplete);
    c
}

/// Calls `call` on `c` with harmless arguments (empty arrays, the state
/// `st` and its serialized bytes `ser`).
fn invoke(call: Call, c: fmi2Component, st: fmi2FMUstate, ser: &[fmi2Byte]) -> fmi2Status {
    use fmi2Status::fmi2OK;
    let vr: [fmi2ValueReference; 0] = [];
    let mut real = 0.0;
    let mut int = 0;
    let mut string: fmi2String = null();
    let mut size = 0usize;
    let mut buf = vec![0 as fmi2Byte; ser.len()];
    // SAFETY: `c` is live; every pointer is valid for its (zero) count.
    unsafe {
        match call {
            Call::SetDebugLogging => fmi2SetDebugLogging(c, 1, 0, null()),
            Call::FreeInstance => {
                fmi2FreeInstance(c);
                fmi2OK
            }
            Call::SetupExperiment => fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0),
            Call::EnterInitializationMode => fmi2EnterInitializationMode(c),
            Call::ExitInitializationMode => fmi2ExitInitializationMode(c),
            Call::Terminate => fmi2Terminate(c),
            Call::Reset => fmi2Reset(c),
            Call::GetReal => fmi2GetReal(c, vr.as_ptr(), 0, &mut real),
            Call::GetInteger => fmi2GetInteger(c, vr.as_ptr(), 0, &mut int),
            Call::GetBoolean => fmi2GetBoolean(c, vr.as_ptr(), 0, &mut int),
            Call::GetString => fmi2GetString(c, vr.as_ptr(), 0, &mut string),
            Call::SetReal => fmi2SetReal(c, vr.as_ptr(), 0, &real),
            Call::SetInteger => fmi2SetInteger(c, vr.as_ptr(), 0, &int),
            Call::SetBoolean => fmi2SetBoolean(c, vr.as_ptr(), 0, &int),
            Call::SetString => fmi2SetString(c, vr.as_ptr(), 0, &string),
            Call::GetFMUstate => {
                let mut s: fmi2FMUstate = null_mut();
                fmi2GetFMUstate(c, &mut s)
            }
            Call::SetFMUstate => fmi2SetFMUstate(c, st),
            Call::FreeFMUstate => {
                let mut s: fmi2FMUstate = null_mut();
                fmi2FreeFMUstate(c, &mut s)
            }
            Call::SerializedFMUstateSize => fmi2SerializedFMUstateSize(c, st, &mut size),
            Call::SerializeFMUstate => fmi2SerializeFMUstate(c, st, buf.as_mut_ptr(), buf.len()),
            Call::DeSerializeFMUstate => {
                let mut s: fmi2FMUstate = null_mut();
                fmi2DeSerializeFMUstate(c, ser.as_ptr(), ser.len(), &mut s)
            }
            Call::GetDirectionalDerivative => {
                fmi2GetDirectionalDerivative(c, null(), 0, null(), 0, null(), null_mut())
            }
            Call::SetRealInputDerivatives => {
                fmi2SetRealInputDerivatives(c, null(), 0, null(), null())
            }
            Call::GetRealOutputDerivatives => {
                fmi2GetRealOutputDerivatives(c, null(), 0, null(), null_mut())
            }
            Call::DoStep => fmi2DoStep(c, inst(c).model.time(), 1e-3, 0),
            Call::CancelStep => fmi2CancelStep(c),
            Call::GetStatus => fmi2GetStatus(c, fmi2DoStepStatus, &mut int),
            Call::GetRealStatus => fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &mut real),
            Call::GetIntegerStatus => fmi2GetIntegerStatus(c, fmi2DoStepStatus, &mut int),
            Call::GetBooleanStatus => fmi2GetBooleanStatus(c, fmi2Terminated, &mut int),
            Call::GetStringStatus => fmi2GetStringStatus(c, fmi2DoStepStatus, &mut string),
        }
    }
}

#[test]
fn the_table_is_the_standards() {
    use Call::*;
    use Phase::*;
    let names: std::collections::HashSet<String> = Call::ALL.iter().map(|c| c.name()).collect();
    assert_eq!(names.len(), Call::ALL.len());
    // Spot checks against FMI 2.0 section 4.2.4 (Co-Simulation).
    for p in Phase::ALL {
        for call in [
            FreeInstance,
            Reset,
            SetDebugLogging,
            GetFMUstate,
            SetFMUstate,
        ] {
            assert!(call.allows(p), "{call:?} in {p:?}");
        }
        assert!(!CancelStep.allows(p));
        assert_eq!(DoStep.allows(p), p == StepComplete);
        assert_eq!(Terminate.allows(p), matches!(p, StepComplete | StepFailed));
        assert_eq!(GetReal.allows(p), p != Instantiated);
        assert_eq!(
            SetReal.allows(p),
            matches!(p, Instantiated | Initialization | StepComplete)
        );
        assert_eq!(Phase::from_u8(p as u8), Some(p));
    }
    assert_eq!(Phase::from_u8(6), None);
}

#[test]
fn every_function_in_every_phase_follows_the_state_table() {
    let c = initialized("table");
    let mut st: fmi2FMUstate = null_mut();
    unsafe {
        assert_eq!(fmi2GetFMUstate(c, &mut st), fmi2Status::fmi2OK);
    }
    let mut ser = vec![0 as fmi2Byte; inst(c).states[0].bytes.len()];
    unsafe {
        let s = fmi2SerializeFMUstate(c, st, ser.as_mut_ptr(), ser.len());
        assert_eq!(s, fmi2Status::fmi2OK);
    }
    let mut checked = 0;
    for &call in Call::ALL {
        for phase in Phase::ALL {
            let own = matches!(call, Call::FreeInstance | Call::Reset);
            let target = if own { initialized("throwaway") } else { c };
            inst(target).phase = phase;
            let n = logged();
            let status = invoke(call, target, st, &ser);
            let msgs = logged_since(n);
            let refusal = format!("{} is not allowed in phase {phase:?}", call.name());
            if call.allows(phase) {
                assert!(
                    !msgs.iter().any(|m| m.contains("is not allowed in phase")),
                    "{call:?} in {phase:?} is allowed by the table: {msgs:?}"
                );
            } else {
                assert_eq!(status, fmi2Status::fmi2Error, "{call:?} in {phase:?}");
                assert!(
                    msgs.iter().any(|m| m.contains(&refusal)),
                    "{call:?} in {phase:?}: {msgs:?}"
                );
            }
            if own && call != Call::FreeInstance {
                unsafe { fmi2FreeInstance(target) };
            }
            checked += 1;
        }
    }
    assert_eq!(checked, 31 * 6);
    unsafe { fmi2FreeInstance(c) };
}

#[test]
fn free_instance_frees_the_states_it_handed_out() {
    let base = live_states();
    let c = initialized("states");
    let (mut a, mut b, mut d): (fmi2FMUstate, fmi2FMUstate, fmi2FMUstate) =
        (null_mut(), null_mut(), null_mut());
    let mut size = 0usize;
    unsafe {
        assert_eq!(fmi2GetFMUstate(c, &mut a), fmi2Status::fmi2OK);
        assert_eq!(fmi2GetFMUstate(c, &mut b), fmi2Status::fmi2OK);
        let again = a;
        assert_eq!(fmi2GetFMUstate(c, &mut a), fmi2Status::fmi2OK);
        assert_eq!(a, again, "a given state is overwritten, not replaced");
        assert_eq!(
            fmi2SerializedFMUstateSize(c, a, &mut size),
            fmi2Status::fmi2OK
        );
        let mut ser = vec![0 as fmi2Byte; size];
        assert_eq!(
            fmi2SerializeFMUstate(c, a, ser.as_mut_ptr(), size),
            fmi2Status::fmi2OK
        );
        assert_eq!(
            fmi2DeSerializeFMUstate(c, ser.as_ptr(), size, &mut d),
            fmi2Status::fmi2OK
        );
    }
    assert_eq!(live_states() - base, 3);
    unsafe {
        assert_eq!(fmi2FreeFMUstate(c, &mut b), fmi2Status::fmi2OK);
    }
    assert!(b.is_null());
    assert_eq!(live_states() - base, 2);
    // Another instance neither frees nor uses this instance's states.
    let other = instantiate("other");
    let n = logged();
    unsafe {
        assert_eq!(fmi2FreeFMUstate(other, &mut a), fmi2Status::fmi2Error);
        assert_eq!(fmi2SetFMUstate(other, d), fmi2Status::fmi2Error);
        fmi2FreeInstance(other);
    }
    assert!(logged_since(n)
        .iter()
        .any(|m| m.contains("not an FMU state of this instance")));
    assert!(!a.is_null());
    assert_eq!(live_states() - base, 2);
    // Two states still alive: fmi2FreeInstance frees them.
    unsafe { fmi2FreeInstance(c) };
    assert_eq!(live_states(), base);
}

#[test]
fn sealed_states_refuse_any_flipped_byte_and_any_truncation() {
    let payload: Vec<u8> = (0..40u8).collect();
    let sealed = seal(Phase::Terminated, &payload);
    assert_eq!(unseal(&sealed), Ok((Phase::Terminated, &payload[..])));
    for i in 0..sealed.len() {
        let mut bad = sealed.clone();
        bad[i] ^= 0x10;
        assert!(unseal(&bad).is_err(), "byte {i} flipped");
        assert!(unseal(&sealed[..i]).is_err(), "truncated to {i} bytes");
    }
    let mut padded = sealed.clone();
    padded.push(0);
    assert!(unseal(&padded).is_err());
    let mut v2 = sealed.clone();
    v2[8] = 2;
    assert!(unseal(&v2).unwrap_err().contains("version 2"));
    assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
    assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
}
