//! FMI 2.0 conformance of the shell through its exported functions, one
//! test per defect of issue #13 (D1, D2, D5, D6, D8); the state table call
//! by call and the freeing of FMU states (D7) are unit tests in
//! `src/ffi/fmi2/tests.rs`, where the log is readable.

use std::ffi::CString;
use std::ptr::{null, null_mut};
use weirsph::ffi::fmi2::state::*;
use weirsph::ffi::fmi2::types::fmi2Status::{fmi2Error, fmi2OK};
use weirsph::ffi::fmi2::types::*;
use weirsph::ffi::fmi2::*;
use weirsph::ffi::model_description::guid;
use weirsph::ffi::variables::by_name;

fn vr(name: &str) -> fmi2ValueReference {
    by_name(name).unwrap().vr
}

fn instantiate() -> fmi2Component {
    let name = CString::new("conformance").unwrap();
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
            0,
        )
    };
    assert!(!c.is_null());
    c
}

fn set_string(c: fmi2Component, name: &str, value: &str) -> fmi2Status {
    let v = CString::new(value).unwrap();
    // SAFETY: one value reference, one NUL-terminated string.
    unsafe { fmi2SetString(c, &vr(name), 1, &v.as_ptr()) }
}

fn set_real(c: fmi2Component, name: &str, value: f64) -> fmi2Status {
    // SAFETY: one value reference, one value.
    unsafe { fmi2SetReal(c, &vr(name), 1, &value) }
}

fn get_real(c: fmi2Component, name: &str) -> (fmi2Status, f64) {
    let mut v = f64::NAN;
    // SAFETY: one value reference, one value.
    let s = unsafe { fmi2GetReal(c, &vr(name), 1, &mut v) };
    (s, v)
}

fn outputs(c: fmi2Component) -> Vec<f64> {
    ["weir_head", "upstream_level", "fluid_volume", "p_probe_1"]
        .iter()
        .map(|n| {
            let (s, v) = get_real(c, n);
            assert_eq!(s, fmi2OK, "{n}");
            v
        })
        .collect()
}

/// fmi2OK for fmi2Warning (the tank has no inflow: "inputs ignored").
fn initialized(s: fmi2Status) -> fmi2Status {
    if s == fmi2Status::fmi2Warning {
        fmi2OK
    } else {
        s
    }
}

/// SetupExperiment, the scene, Enter/ExitInitializationMode.
fn initialize(c: fmi2Component, scene: &str, stop: Option<f64>) -> fmi2Status {
    // SAFETY: `c` is a live instance.
    unsafe {
        let (defined, t) = (stop.is_some() as fmi2Boolean, stop.unwrap_or(0.0));
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, defined, t), fmi2OK);
        assert_eq!(set_string(c, "scene", scene), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        initialized(fmi2ExitInitializationMode(c))
    }
}

fn do_step(c: fmi2Component, t: f64, h: f64) -> fmi2Status {
    // SAFETY: `c` is a live instance.
    unsafe { fmi2DoStep(c, t, h, 0) }
}

fn time(c: fmi2Component) -> f64 {
    let mut t = f64::NAN;
    // SAFETY: `c` is a live instance; `t` is writable.
    assert_eq!(
        unsafe { fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &mut t) },
        fmi2OK
    );
    t
}

fn get_state(c: fmi2Component) -> fmi2FMUstate {
    let mut s: fmi2FMUstate = null_mut();
    // SAFETY: `c` is a live instance; `s` is writable.
    assert_eq!(unsafe { fmi2GetFMUstate(c, &mut s) }, fmi2OK);
    s
}

fn serialize(c: fmi2Component, s: fmi2FMUstate) -> Vec<fmi2Byte> {
    let mut n = 0usize;
    // SAFETY: `s` is a state of `c`; the buffer has `n` bytes.
    unsafe {
        assert_eq!(fmi2SerializedFMUstateSize(c, s, &mut n), fmi2OK);
        let mut buf = vec![0 as fmi2Byte; n];
        assert_eq!(fmi2SerializeFMUstate(c, s, buf.as_mut_ptr(), n), fmi2OK);
        buf
    }
}

fn deserialize(c: fmi2Component, bytes: &[fmi2Byte]) -> (fmi2Status, fmi2FMUstate) {
    let mut s: fmi2FMUstate = null_mut();
    // SAFETY: `bytes` is readable; `s` is writable.
    let status = unsafe { fmi2DeSerializeFMUstate(c, bytes.as_ptr(), bytes.len(), &mut s) };
    (status, s)
}

fn free(c: fmi2Component) {
    // SAFETY: `c` is a live instance, not used again.
    unsafe { fmi2FreeInstance(c) }
}

/// D1: a failed fmi2ExitInitializationMode leaves the instance in
/// Initialization Mode: fmi2DoStep and fmi2Terminate are refused (there is
/// no simulation behind them); corrected, it initializes and steps.
#[test]
fn d1_a_failed_initialization_neither_steps_nor_terminates() {
    let c = instantiate();
    assert_eq!(initialize(c, "no-such-scene", None), fmi2Error);
    assert_eq!(do_step(c, 0.0, 0.01), fmi2Error);
    // SAFETY: `c` is a live instance.
    assert_eq!(unsafe { fmi2Terminate(c) }, fmi2Error);
    assert_eq!(set_string(c, "scene", "tank"), fmi2OK);
    // SAFETY: `c` is a live instance.
    assert_eq!(
        initialized(unsafe { fmi2ExitInitializationMode(c) }),
        fmi2OK
    );
    assert_eq!(do_step(c, 0.0, 0.01), fmi2OK);
    // SAFETY: `c` is a live instance.
    assert_eq!(unsafe { fmi2Terminate(c) }, fmi2OK);
    assert_eq!(do_step(c, 0.01, 0.01), fmi2Error);
    free(c);
}

/// D2: a step past a defined stopTime is fmi2Error (and changes nothing).
#[test]
fn d2_stop_time_is_enforced() {
    let c = instantiate();
    assert_eq!(initialize(c, "tank", Some(0.05)), fmi2OK);
    assert_eq!(do_step(c, 0.0, 0.04), fmi2OK);
    assert_eq!(do_step(c, 0.04, 0.04), fmi2Error);
    assert_eq!(time(c), 0.04);
    assert_eq!(do_step(c, 0.04, 0.01), fmi2OK);
    assert_eq!(do_step(c, 0.05, 1e-3), fmi2Error);
    free(c);
    let c = instantiate();
    assert_eq!(initialize(c, "tank", None), fmi2OK);
    assert_eq!(do_step(c, 0.0, 0.06), fmi2OK, "no stop time: no limit");
    free(c);
}

const BLOW_UP_SCENE: &str = r#"name = "blowup"
[resolution]
reference_depth = 0.5
h_over_dx = 10.0
[time]
t_end = 1.0
[domain]
x = [-0.1, 1.1]
z = [-0.1, 0.8]
[[fluid]]
x = [0.0, 1.0]
z = [0.0, 0.5]
velocity = [40.0, 0.0]
[[wall]]
x = [-1.0, 2.0]
z = [-1.0, 0.0]
[[wall]]
x = [-1.0, 0.0]
z = [-1.0, 0.75]
[[wall]]
x = [1.0, 2.0]
z = [-1.0, 0.75]
"#;

/// D5: after a solver failure (error phase) fmi2GetFMUstate is allowed,
/// as are the getters; fmi2DoStep is not; a state saved before restores.
#[test]
fn d5_get_fmu_state_in_the_error_phase() {
    let c = instantiate();
    assert_eq!(initialize(c, BLOW_UP_SCENE, None), fmi2OK);
    let good = get_state(c);
    let before = get_real(c, "fluid_volume");
    assert_eq!(do_step(c, 0.0, 0.5), fmi2Error);
    let failed = get_state(c);
    assert!(!failed.is_null());
    assert_eq!(get_real(c, "fluid_volume"), before);
    assert_eq!(do_step(c, 0.0, 0.5), fmi2Error);
    // SAFETY: `good` is a state of `c`.
    assert_eq!(unsafe { fmi2SetFMUstate(c, good) }, fmi2OK);
    assert_eq!(do_step(c, 0.0, 1e-5), fmi2OK);
    // The state taken in the error phase, if it restores, restores the
    // error phase.
    // SAFETY: `failed` is a state of `c`.
    if unsafe { fmi2SetFMUstate(c, failed) } == fmi2OK {
        assert_eq!(do_step(c, 1e-5, 1e-5), fmi2Error);
    }
    free(c);
}

/// D6: fmi2SetFMUstate restores the phase the state was taken in: a state
/// saved in Step Mode, deserialized into a fresh instance right after
/// fmi2Instantiate (fmusim's `--initial-fmu-state-file`), reads its
/// outputs and continues bit-exactly.
#[test]
fn d6_a_state_restores_step_mode_into_a_fresh_instance() {
    let a = instantiate();
    assert_eq!(initialize(a, "tank", None), fmi2OK);
    assert_eq!(do_step(a, 0.0, 0.02), fmi2OK);
    let s = get_state(a);
    let bytes = serialize(a, s);
    let saved = outputs(a);
    let b = instantiate();
    assert_eq!(get_real(b, "weir_head").0, fmi2Error, "not in Instantiated");
    let (status, sb) = deserialize(b, &bytes);
    assert_eq!(status, fmi2OK);
    // SAFETY: `sb` is a state of `b`.
    assert_eq!(unsafe { fmi2SetFMUstate(b, sb) }, fmi2OK);
    assert_eq!(outputs(b), saved);
    assert_eq!(time(b), 0.02);
    assert_eq!(do_step(a, 0.02, 0.02), fmi2OK);
    assert_eq!(do_step(b, 0.02, 0.02), fmi2OK);
    let (oa, ob) = (outputs(a), outputs(b));
    assert_eq!(
        oa.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
        ob.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
    );
    // SAFETY: `b` is a live instance in Step Mode.
    assert_eq!(unsafe { fmi2Terminate(b) }, fmi2OK);
    free(a);
    free(b);
}

/// D8: fmi2DeSerializeFMUstate refuses a state with one flipped byte and a
/// truncated one.
#[test]
fn d8_corrupted_and_truncated_states_are_refused() {
    let c = instantiate();
    assert_eq!(initialize(c, "tank", None), fmi2OK);
    let s = get_state(c);
    let bytes = serialize(c, s);
    let n = bytes.len();
    assert!(deserialize(c, &bytes).0 == fmi2OK);
    for i in [0, 9, 13, 20, 30, n / 2, n - 9, n - 1] {
        let mut bad = bytes.clone();
        bad[i] ^= 1;
        let (status, st) = deserialize(c, &bad);
        assert_eq!(status, fmi2Error, "byte {i} of {n} flipped");
        assert!(st.is_null());
    }
    for len in [0, 8, 31, n / 2, n - 8, n - 1] {
        assert_eq!(
            deserialize(c, &bytes[..len]).0,
            fmi2Error,
            "{len} of {n} bytes"
        );
    }
    let mut padded = bytes.clone();
    padded.push(0);
    assert_eq!(deserialize(c, &padded).0, fmi2Error);
    assert_eq!(STATE_FORMAT_VERSION, 1);
    free(c);
}

/// A refused input changes nothing and keeps Step Mode.
#[test]
fn a_refused_input_changes_nothing() {
    let c = instantiate();
    assert_eq!(initialize(c, "tank", None), fmi2OK);
    let q = get_real(c, "q_in").1;
    assert_eq!(set_real(c, "q_in", f64::NAN), fmi2Error);
    assert_eq!(get_real(c, "q_in"), (fmi2OK, q));
    assert_eq!(do_step(c, 0.0, 0.01), fmi2OK);
    free(c);
}
