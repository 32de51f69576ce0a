//! The FMI 3.0 shell tested through its `extern "C"` functions, with the
//! reasons read from the log ([`LOGGED`]): the state table call by call
//! against the standard, the arrays and their structural parameters,
//! serialized states (a corrupted and a truncated one refused), stopTime.
#![allow(clippy::undocumented_unsafe_blocks)]

use super::instance::*;
use super::state::*;
use super::types::*;
use super::unsupported::*;
use super::values::*;
use super::*;
use crate::ffi::variables::by_name;
use std::ffi::CString;
use std::ptr::{null, null_mut};

fn vr(name: &str) -> u32 {
    by_name(name)
        .map(|v| v.vr)
        .or_else(|| {
            crate::ffi::arrays::ARRAYS
                .iter()
                .find(|a| a.name == name)
                .map(|a| a.vr)
        })
        .unwrap()
}

fn instantiate(name: &str) -> fmi3Instance {
    let name = CString::new(name).unwrap();
    let token = CString::new(instantiation_token().unwrap()).unwrap();
    let c = unsafe {
        fmi3InstantiateCoSimulation(
            name.as_ptr(),
            token.as_ptr(),
            null(),
            0,
            1,
            0,
            0,
            null(),
            0,
            null_mut(),
            None,
            None,
        )
    };
    assert!(!c.is_null());
    c
}

fn inst<'a>(c: fmi3Instance) -> &'a mut Instance {
    // SAFETY: `c` is a live instance of this test, used by this thread only.
    unsafe { &mut *c.cast::<Instance>() }
}

fn logged() -> usize {
    LOGGED.with(|l| l.borrow().len())
}

fn logged_since(n: usize) -> Vec<String> {
    LOGGED.with(|l| l.borrow()[n..].iter().map(|(_, m)| m.clone()).collect())
}

fn set_scene(c: fmi3Instance, scene: &str) {
    let s = CString::new(scene).unwrap();
    let r = vr("scene");
    assert_eq!(
        unsafe { fmi3SetString(c, &r, 1, &s.as_ptr(), 1) },
        fmi3Status::fmi3OK
    );
}

/// Instantiated → Step Mode with `scene`, stop time `stop` if given.
fn initialized(name: &str, scene: &str, stop: Option<f64>) -> fmi3Instance {
    let c = instantiate(name);
    set_scene(c, scene);
    unsafe {
        let s =
            fmi3EnterInitializationMode(c, 0, 0.0, 0.0, stop.is_some() as u8, stop.unwrap_or(0.0));
        assert_eq!(s, fmi3Status::fmi3OK);
        assert_ne!(fmi3ExitInitializationMode(c), fmi3Status::fmi3Error);
    }
    assert_eq!(inst(c).phase, Phase::Step);
    c
}

/// fmi3DoStep from `t` by `h`: the status, lastSuccessfulTime, and
/// whether any of the three flags was set.
fn step(c: fmi3Instance, t: f64, h: f64) -> (fmi3Status, f64, bool) {
    let (mut e, mut s, mut r, mut last) = (1u8, 1u8, 1u8, -1.0);
    let st = unsafe { fmi3DoStep(c, t, h, 0, &mut e, &mut s, &mut r, &mut last) };
    (st, last, e | s | r != 0)
}

/// Calls `call` on `c` with harmless arguments (empty arrays, the state
/// `st` and its serialized bytes `ser`).
fn invoke(call: Call, c: fmi3Instance, st: fmi3FMUState, ser: &[u8]) -> fmi3Status {
    use fmi3Status::fmi3OK;
    let v: [u32; 0] = [];
    let (vp, n) = (v.as_ptr(), 0usize);
    let mut f = 0.0f64;
    let mut f32v = 0.0f32;
    let mut i = 0i32;
    let mut u = 0u64;
    let mut b = 0u8;
    let mut sz = 0usize;
    let mut s: fmi3String = null();
    let mut bin: fmi3Binary = null();
    let mut buf = vec![0u8; ser.len()];
    let mut handle: fmi3FMUState = null_mut();
    unsafe {
        match call {
            Call::SetDebugLogging => fmi3SetDebugLogging(c, 1, 0, null()),
            Call::FreeInstance => {
                fmi3FreeInstance(c);
                fmi3OK
            }
            Call::EnterInitializationMode => fmi3EnterInitializationMode(c, 0, 0.0, 0.0, 0, 0.0),
            Call::ExitInitializationMode => fmi3ExitInitializationMode(c),
            Call::EnterEventMode => fmi3EnterEventMode(c),
            Call::Terminate => fmi3Terminate(c),
            Call::Reset => fmi3Reset(c),
            Call::GetFloat32 => fmi3GetFloat32(c, vp, n, &mut f32v, 0),
            Call::GetFloat64 => fmi3GetFloat64(c, vp, n, &mut f, 0),
            Call::GetInt8 => fmi3GetInt8(c, vp, n, null_mut(), 0),
            Call::GetUInt8 => fmi3GetUInt8(c, vp, n, null_mut(), 0),
            Call::GetInt16 => fmi3GetInt16(c, vp, n, null_mut(), 0),
            Call::GetUInt16 => fmi3GetUInt16(c, vp, n, null_mut(), 0),
            Call::GetInt32 => fmi3GetInt32(c, vp, n, &mut i, 0),
            Call::GetUInt32 => fmi3GetUInt32(c, vp, n, null_mut(), 0),
            Call::GetInt64 => fmi3GetInt64(c, vp, n, null_mut(), 0),
            Call::GetUInt64 => fmi3GetUInt64(c, vp, n, &mut u, 0),
            Call::GetBoolean => fmi3GetBoolean(c, vp, n, &mut b, 0),
            Call::GetString => fmi3GetString(c, vp, n, &mut s, 0),
            Call::GetBinary => fmi3GetBinary(c, vp, n, &mut sz, &mut bin, 0),
            Call::GetClock => fmi3GetClock(c, vp, n, &mut b),
            Call::SetFloat32 => fmi3SetFloat32(c, vp, n, &f32v, 0),
            Call::SetFloat64 => fmi3SetFloat64(c, vp, n, &f, 0),
            Call::SetInt8 => fmi3SetInt8(c, vp, n, null(), 0),
            Call::SetUInt8 => fmi3SetUInt8(c, vp, n, null(), 0),
            Call::SetInt16 => fmi3SetInt16(c, vp, n, null(), 0),
            Call::SetUInt16 => fmi3SetUInt16(c, vp, n, null(), 0),
            Call::SetInt32 => fmi3SetInt32(c, vp, n, &i, 0),
            Call::SetUInt32 => fmi3SetUInt32(c, vp, n, null(), 0),
            Call::SetInt64 => fmi3SetInt64(c, vp, n, null(), 0),
            Call::SetUInt64 => fmi3SetUInt64(c, vp, n, &u, 0),
            Call::SetBoolean => fmi3SetBoolean(c, vp, n, &b, 0),
            Call::SetString => fmi3SetString(c, vp, n, &s, 0),
            Call::SetBinary => fmi3SetBinary(c, vp, n, &sz, &bin, 0),
            Call::SetClock => fmi3SetClock(c, vp, n, &b),
            Call::GetNumberOfVariableDependencies => {
                fmi3GetNumberOfVariableDependencies(c, 100, &mut sz)
            }
            Call::GetVariableDependencies => fmi3GetVariableDependencies(
                c,
                100,
                null_mut(),
                null_mut(),
                null_mut(),
                null_mut(),
                0,
            ),
            Call::GetFMUState => fmi3GetFMUState(c, &mut handle),
            Call::SetFMUState => fmi3SetFMUState(c, st),
            Call::FreeFMUState => fmi3FreeFMUState(c, &mut handle),
            Call::SerializedFMUStateSize => fmi3SerializedFMUStateSize(c, st, &mut sz),
            Call::SerializeFMUState => fmi3SerializeFMUState(c, st, buf.as_mut_ptr(), buf.len()),
            Call::DeserializeFMUState => {
                fmi3DeserializeFMUState(c, ser.as_ptr(), ser.len(), &mut handle)
            }
            Call::GetDirectionalDerivative => {
                fmi3GetDirectionalDerivative(c, vp, 0, vp, 0, null(), 0, null_mut(), 0)
            }
            Call::GetAdjointDerivative => {
                fmi3GetAdjointDerivative(c, vp, 0, vp, 0, null(), 0, null_mut(), 0)
            }
            Call::EnterConfigurationMode => fmi3EnterConfigurationMode(c),
            Call::ExitConfigurationMode => fmi3ExitConfigurationMode(c),
            Call::GetIntervalDecimal => fmi3GetIntervalDecimal(c, vp, n, &mut f, null_mut()),
            Call::GetIntervalFraction => {
                fmi3GetIntervalFraction(c, vp, n, &mut u, null_mut(), null_mut())
            }
            Call::GetShiftDecimal => fmi3GetShiftDecimal(c, vp, n, &mut f),
            Call::GetShiftFraction => fmi3GetShiftFraction(c, vp, n, &mut u, null_mut()),
            Call::SetIntervalDecimal => fmi3SetIntervalDecimal(c, vp, n, &f),
            Call::SetIntervalFraction => fmi3SetIntervalFraction(c, vp, n, &u, &u),
            Call::SetShiftDecimal => fmi3SetShiftDecimal(c, vp, n, &f),
            Call::SetShiftFraction => fmi3SetShiftFraction(c, vp, n, &u, &u),
            Call::EvaluateDiscreteStates => fmi3EvaluateDiscreteStates(c),
            Call::UpdateDiscreteStates => {
                let p = null_mut();
                fmi3UpdateDiscreteStates(c, &mut b, p, p, p, p, &mut f)
            }
            Call::EnterStepMode => fmi3EnterStepMode(c),
            Call::GetOutputDerivatives => fmi3GetOutputDerivatives(c, vp, 0, null(), &mut f, 0),
            Call::DoStep => {
                let t = inst(c).model.time();
                step(c, t, 1e-3).0
            }
            Call::EnterContinuousTimeMode => fmi3EnterContinuousTimeMode(c),
            Call::CompletedIntegratorStep => fmi3CompletedIntegratorStep(c, 0, &mut b, null_mut()),
            Call::SetTime => fmi3SetTime(c, 0.0),
            Call::SetContinuousStates => fmi3SetContinuousStates(c, null(), 0),
            Call::GetContinuousStateDerivatives => {
                fmi3GetContinuousStateDerivatives(c, null_mut(), 0)
            }
            Call::GetEventIndicators => fmi3GetEventIndicators(c, null_mut(), 0),
            Call::GetContinuousStates => fmi3GetContinuousStates(c, null_mut(), 0),
            Call::GetNominalsOfContinuousStates => {
                fmi3GetNominalsOfContinuousStates(c, null_mut(), 0)
            }
            Call::GetNumberOfEventIndicators => fmi3GetNumberOfEventIndicators(c, &mut sz),
            Call::GetNumberOfContinuousStates => fmi3GetNumberOfContinuousStates(c, &mut sz),
            Call::ActivateModelPartition => fmi3ActivateModelPartition(c, 0, 0.0),
        }
    }
}

#[test]
fn the_table_is_the_standards() {
    use Call::*;
    use Phase::*;
    let names: std::collections::HashSet<String> = Call::ALL.iter().map(|c| c.name()).collect();
    assert_eq!(names.len(), Call::ALL.len());
    // Spot checks against the FMI 3.0 Co-Simulation state machine.
    for p in Phase::ALL {
        for call in [
            FreeInstance,
            Reset,
            SetDebugLogging,
            FreeFMUState,
            SerializeFMUState,
        ] {
            assert!(call.allows(p), "{call:?} in {p:?}");
        }
        // Without Event Mode: never (eventModeUsed=false).
        for call in [EnterEventMode, EnterStepMode, UpdateDiscreteStates, SetTime] {
            assert!(!call.allows(p), "{call:?} in {p:?}");
        }
        assert_eq!(DoStep.allows(p), p == Step);
        assert_eq!(Terminate.allows(p), p == Step);
        assert_eq!(EnterInitializationMode.allows(p), p == Instantiated);
        assert_eq!(EnterConfigurationMode.allows(p), p == Instantiated);
        assert_eq!(ExitConfigurationMode.allows(p), p == Configuration);
        assert_eq!(ExitInitializationMode.allows(p), p == Initialization);
        // Getters: not before Configuration/Initialization Mode (FMI 3.0).
        assert_eq!(GetFloat64.allows(p), p != Instantiated);
        assert_eq!(
            SetFloat64.allows(p),
            matches!(p, Instantiated | Configuration | Initialization | Step)
        );
        // FMU states: not in Configuration Mode.
        assert_eq!(GetFMUState.allows(p), p != Configuration);
        assert_eq!(Phase::from_u8(p as u8), Some(p));
    }
    assert_eq!(Phase::from_u8(6), None);
}

#[test]
fn every_function_in_every_phase_follows_the_state_table() {
    let c = initialized("table", "tank", None);
    let mut st: fmi3FMUState = null_mut();
    assert_eq!(unsafe { fmi3GetFMUState(c, &mut st) }, fmi3Status::fmi3OK);
    let ser = inst(c).states[0].bytes.clone();
    let mut checked = 0;
    for &call in Call::ALL {
        for phase in Phase::ALL {
            let own = matches!(call, Call::FreeInstance | Call::Reset);
            let target = if own {
                initialized("throwaway", "tank", None)
            } else {
                c
            };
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
                assert_eq!(status, fmi3Status::fmi3Error, "{call:?} in {phase:?}");
                assert!(
                    msgs.iter().any(|m| m.contains(&refusal)),
                    "{call:?} in {phase:?}: {msgs:?}"
                );
            }
            if own && call != Call::FreeInstance {
                unsafe { fmi3FreeInstance(target) };
            }
            checked += 1;
        }
    }
    assert_eq!(checked, Call::ALL.len() * 6);
    assert_eq!(Call::ALL.len(), 71);
    unsafe { fmi3FreeInstance(c) };
}

#[test]
fn arrays_follow_their_structural_parameters_and_states_round_trip() {
    let c = instantiate("arrays");
    set_scene(c, "weir");
    let (nf, ns) = (vr("n_face"), vr("n_surface"));
    unsafe {
        // Configuration Mode: only structural parameters.
        assert_eq!(fmi3EnterConfigurationMode(c), fmi3Status::fmi3OK);
        assert_eq!(
            fmi3SetUInt64(c, [nf, ns].as_ptr(), 2, [5u64, 3].as_ptr(), 2),
            fmi3Status::fmi3OK
        );
        let q = vr("q_in");
        assert_eq!(fmi3SetFloat64(c, &q, 1, &0.1, 1), fmi3Status::fmi3Error);
        assert_eq!(
            fmi3SetUInt64(c, &nf, 1, &0, 1),
            fmi3Status::fmi3Error,
            "n_face >= 1"
        );
        assert_eq!(fmi3ExitConfigurationMode(c), fmi3Status::fmi3OK);
        assert_eq!(
            fmi3EnterInitializationMode(c, 0, 0.0, 0.0, 1, 0.05),
            fmi3Status::fmi3OK
        );
        assert_eq!(
            fmi3SetUInt64(c, &nf, 1, &7, 1),
            fmi3Status::fmi3Error,
            "fixed after init"
        );
        assert_ne!(fmi3ExitInitializationMode(c), fmi3Status::fmi3Error);
        assert_eq!(step(c, 0.0, 0.02), (fmi3Status::fmi3OK, 0.02, false));
        // p_face (5), surface_z (3), plate_force, plate_moment, time: 11 values.
        let vrs = [
            vr("p_face"),
            vr("surface_z"),
            vr("plate_force"),
            vr("plate_moment"),
            999,
        ];
        let mut out = [0.0f64; 11];
        assert_eq!(
            fmi3GetFloat64(c, vrs.as_ptr(), 5, out.as_mut_ptr(), 11),
            fmi3Status::fmi3OK
        );
        assert_eq!(
            fmi3GetFloat64(c, vrs.as_ptr(), 5, out.as_mut_ptr(), 10),
            fmi3Status::fmi3Error
        );
        let p = &out[..5];
        assert!(p.iter().all(|x| x.is_finite() && *x >= 0.0), "{p:?}");
        assert!(
            p[0] > p[4] && p[0] > 1000.0,
            "pressure falls with height: {p:?}"
        );
        let (force, moment) = (out[8], out[9]);
        assert!(
            force > 0.0 && moment > 0.0 && moment < force * 0.3,
            "{force} {moment}"
        );
        assert_eq!(out[10], 0.02);
        for z in &out[5..8] {
            assert!((0.3..0.9).contains(z), "surface {z}");
        }
        // Serialize, step, deserialize and continue: bit-identical.
        let mut st: fmi3FMUState = null_mut();
        assert_eq!(fmi3GetFMUState(c, &mut st), fmi3Status::fmi3OK);
        let mut size = 0;
        assert_eq!(
            fmi3SerializedFMUStateSize(c, st, &mut size),
            fmi3Status::fmi3OK
        );
        let mut ser = vec![0u8; size];
        assert_eq!(
            fmi3SerializeFMUState(c, st, ser.as_mut_ptr(), size),
            fmi3Status::fmi3OK
        );
        assert_eq!(step(c, 0.02, 0.02).0, fmi3Status::fmi3OK);
        let mut a = [0.0f64; 11];
        fmi3GetFloat64(c, vrs.as_ptr(), 5, a.as_mut_ptr(), 11);
        // Past the stop time 0.05: refused, nothing changes.
        assert_eq!(step(c, 0.04, 0.02), (fmi3Status::fmi3Error, 0.04, false));
        let mut d: fmi3FMUState = null_mut();
        assert_eq!(
            fmi3DeserializeFMUState(c, ser.as_ptr(), size, &mut d),
            fmi3Status::fmi3OK
        );
        assert_eq!(fmi3SetFMUState(c, d), fmi3Status::fmi3OK);
        let mut back = [0.0f64; 11];
        fmi3GetFloat64(c, vrs.as_ptr(), 5, back.as_mut_ptr(), 11);
        assert_eq!(back, out, "restored outputs and arrays");
        assert_eq!(step(c, 0.02, 0.02).0, fmi3Status::fmi3OK);
        let mut again = [0.0f64; 11];
        fmi3GetFloat64(c, vrs.as_ptr(), 5, again.as_mut_ptr(), 11);
        assert_eq!(again, a, "continues bit-identically");
        // A corrupted and a truncated state are refused.
        let n = logged();
        let mut bad = ser.clone();
        bad[size / 2] ^= 0x01;
        let mut e: fmi3FMUState = null_mut();
        assert_eq!(
            fmi3DeserializeFMUState(c, bad.as_ptr(), size, &mut e),
            fmi3Status::fmi3Error
        );
        assert_eq!(
            fmi3DeserializeFMUState(c, ser.as_ptr(), size - 9, &mut e),
            fmi3Status::fmi3Error
        );
        assert!(e.is_null());
        let msgs = logged_since(n);
        assert!(msgs[0].contains("checksum"), "{msgs:?}");
        assert!(msgs[1].contains("truncated"), "{msgs:?}");
        // An FMI 2.0 state is not an FMI 3.0 one.
        let fmi2 =
            crate::ffi::fmi2::state::seal(crate::ffi::fmi2::instance::Phase::Terminated, &[]);
        assert_eq!(
            unseal(&fmi2),
            Err("not a weirsph FMI 3.0 FMU state".to_string())
        );
        fmi3FreeInstance(c);
    }
}

#[test]
fn instantiation_checks_the_token_and_refuses_event_mode() {
    let name = CString::new("x").unwrap();
    let good = CString::new(instantiation_token().unwrap()).unwrap();
    let bad = CString::new(crate::ffi::model_description::guid().unwrap()).unwrap();
    let n = logged();
    let make = |token: &CString, event: u8| unsafe {
        fmi3InstantiateCoSimulation(
            name.as_ptr(),
            token.as_ptr(),
            null(),
            0,
            0,
            event,
            0,
            null(),
            0,
            null_mut(),
            None,
            None,
        )
    };
    assert!(make(&bad, 0).is_null());
    assert!(make(&good, 1).is_null());
    let msgs = logged_since(n);
    assert!(msgs[0].contains("does not match"), "{msgs:?}");
    assert!(msgs[1].contains("hasEventMode=false"), "{msgs:?}");
    let c = make(&good, 0);
    assert!(!c.is_null());
    // Int32 getter on a Float64 reference: a type error.
    let q = vr("q_in");
    unsafe {
        assert_eq!(
            fmi3EnterInitializationMode(c, 0, 0.0, 0.0, 0, 0.0),
            fmi3Status::fmi3OK
        );
        let mut i = 0;
        assert_eq!(fmi3GetInt32(c, &q, 1, &mut i, 1), fmi3Status::fmi3Error);
        fmi3FreeInstance(c);
    }
    assert_eq!(
        unsafe { std::ffi::CStr::from_ptr(fmi3GetVersion()) },
        c"3.0"
    );
}
