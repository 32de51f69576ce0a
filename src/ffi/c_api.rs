//! The native C API (`weirsph_*`). The header `include/weirsph.h` is
//! generated from this file by cbindgen (config `cbindgen.toml`);
//! regenerate it with `WEIRSPH_BLESS=1 cargo test --test header`.
//!
//! A [`WeirsphSim`] handle owns one simulation. Handles are independent
//! (no global state): any number may run in parallel, each used from one
//! thread at a time. Every function returns a [`WeirsphStatus`]; the
//! message of the last failed call on a handle is [`weirsph_last_error`],
//! and creation errors are written to a caller buffer.
#![allow(clippy::missing_safety_doc)]

use super::{c_str, c_string, guard, write_c_buf};
use crate::error::Error;
use crate::scene::Scene;
use crate::simulation::{Outputs, Simulation};
use crate::sph::particles::Kind;
use std::ffi::{c_char, c_int, CString};
use std::ptr;

/// Status of a `weirsph_*` call.
#[repr(C)]
#[allow(non_camel_case_types)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WeirsphStatus {
    /// Success.
    WEIRSPH_OK = 0,
    /// An argument was NULL, out of range or not valid UTF-8; nothing changed.
    WEIRSPH_INVALID_ARGUMENT = 1,
    /// The solver stopped (non-finite state, density bound, particle out of
    /// the domain or through a wall). The handle refuses to advance until a
    /// state is restored.
    WEIRSPH_UNSTABLE = 2,
    /// The scene (name, file or TOML text) is invalid, or its resolution
    /// is over its particle budget (`scheme.max_particles`).
    WEIRSPH_SCENE_ERROR = 3,
    /// A saved state could not be restored.
    WEIRSPH_STATE_ERROR = 4,
    /// A file could not be read.
    WEIRSPH_IO_ERROR = 5,
    /// The caller's buffer is too small; the required size was reported.
    WEIRSPH_BUFFER_TOO_SMALL = 6,
    /// Internal error (a Rust panic was caught); the handle should be freed.
    WEIRSPH_PANIC = 7,
    /// Any other error.
    WEIRSPH_ERROR = 8,
}

use WeirsphStatus::*;

/// The outputs of a simulation at its current time.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WeirsphOutputs {
    /// Simulated time (s).
    pub t: f64,
    /// Weir head: level at the head gauge minus the weir height (m); 0 without a weir.
    pub weir_head: f64,
    /// Discharge over the weir crest per unit width (m²/s).
    pub weir_discharge: f64,
    /// Water level at the head gauge (m).
    pub upstream_level: f64,
    /// Discharge through the outflow boundary per unit width (m²/s).
    pub outflow_discharge: f64,
    /// Number of fluid particles.
    pub fluid_particles: u64,
    /// Number of pressure probes of the scene.
    pub probe_count: u64,
}

/// Opaque handle of one simulation.
pub struct WeirsphSim {
    sim: Simulation,
    /// Why the simulation stopped, if it did.
    failed: Option<String>,
    last_error: CString,
    outputs: Option<Outputs>,
}

type Failure = (WeirsphStatus, String);

fn status_of(e: &Error) -> WeirsphStatus {
    match e {
        Error::Input(_) => WEIRSPH_INVALID_ARGUMENT,
        Error::Unstable { .. } => WEIRSPH_UNSTABLE,
        Error::Scene { .. } => WEIRSPH_SCENE_ERROR,
        Error::State(_) => WEIRSPH_STATE_ERROR,
        Error::Io(_) => WEIRSPH_IO_ERROR,
    }
}

fn fail(e: Error) -> Failure {
    (status_of(&e), e.to_string())
}

/// A failure to load or build a scene: an unknown scene name (which
/// [`Scene::load`] reports as an input error) is a scene error, as the
/// header documents; an unreadable file stays an I/O error.
fn scene_fail(e: Error) -> Failure {
    match e {
        Error::Input(m) => (WEIRSPH_SCENE_ERROR, m),
        e => fail(e),
    }
}

fn invalid(m: impl Into<String>) -> Failure {
    (WEIRSPH_INVALID_ARGUMENT, m.into())
}

impl WeirsphSim {
    fn new(sim: Simulation) -> Box<WeirsphSim> {
        Box::new(WeirsphSim {
            sim,
            failed: None,
            last_error: CString::default(),
            outputs: None,
        })
    }

    fn usable(&self) -> Result<(), Failure> {
        match &self.failed {
            Some(m) => Err((
                WEIRSPH_UNSTABLE,
                format!(
                    "the simulation stopped earlier ({m}); restore a state or create a new one"
                ),
            )),
            None => Ok(()),
        }
    }

    fn outputs(&mut self) -> Result<&Outputs, Failure> {
        self.usable()?;
        if self.outputs.is_none() {
            self.outputs = Some(self.sim.outputs());
        }
        Ok(self.outputs.as_ref().expect("just computed"))
    }
}

/// Runs `f` on the handle, catching panics and recording the error message.
///
/// # Safety
/// `sim` is NULL or a live handle, not in use by another thread.
unsafe fn with_sim(
    sim: *mut WeirsphSim,
    f: impl FnOnce(&mut WeirsphSim) -> Result<(), Failure>,
) -> WeirsphStatus {
    if sim.is_null() {
        return WEIRSPH_INVALID_ARGUMENT;
    }
    let r = guard(
        // SAFETY: a live handle, used from one thread at a time (API contract).
        || f(unsafe { &mut *sim }),
        |m| Err((WEIRSPH_PANIC, m)),
    );
    match r {
        Ok(()) => WEIRSPH_OK,
        Err((status, msg)) => {
            // SAFETY: as above; the closure's borrow has ended.
            unsafe { (*sim).last_error = c_string(&msg) };
            status
        }
    }
}

/// Writes `v` through an out pointer.
///
/// # Safety
/// `out` is NULL or valid for a write of a `T`.
unsafe fn put<T>(out: *mut T, v: T) -> Result<(), Failure> {
    if out.is_null() {
        return Err(invalid("output pointer is NULL"));
    }
    // SAFETY: non-NULL and writable per the API contract.
    unsafe { out.write(v) };
    Ok(())
}

/// Common tail of the constructors.
///
/// # Safety
/// `out` is NULL or writable; `err` is NULL or valid for `err_len` bytes.
unsafe fn create_with(
    out: *mut *mut WeirsphSim,
    err: *mut c_char,
    err_len: usize,
    make: impl FnOnce() -> Result<Simulation, Failure>,
) -> WeirsphStatus {
    let r = guard(
        || {
            if out.is_null() {
                return Err(invalid("`out` is NULL"));
            }
            make()
        },
        |m| Err((WEIRSPH_PANIC, m)),
    );
    match r {
        Ok(sim) => {
            // SAFETY: `out` checked non-NULL above, writable per the contract.
            unsafe { *out = Box::into_raw(WeirsphSim::new(sim)) };
            // SAFETY: `err` is NULL or `err_len` bytes long (API contract).
            unsafe { write_c_buf(err, err_len, "") };
            WEIRSPH_OK
        }
        Err((status, msg)) => {
            if !out.is_null() {
                // SAFETY: non-NULL, writable per the API contract.
                unsafe { *out = ptr::null_mut() };
            }
            // SAFETY: `err` is NULL or `err_len` bytes long (API contract).
            unsafe { write_c_buf(err, err_len, &msg) };
            status
        }
    }
}

fn build(mut scene: Scene, h_over_dx: f64) -> Result<Simulation, Failure> {
    if h_over_dx.is_nan() || h_over_dx < 0.0 {
        return Err(invalid(format!(
            "h_over_dx must be 0 (scene's own) or ≥ 2, got {h_over_dx}"
        )));
    }
    if h_over_dx > 0.0 {
        scene.set_h_over_dx(h_over_dx).map_err(fail)?;
    }
    Simulation::new(scene).map_err(fail)
}

/// Version of the library, e.g. `"0.1.0"` (static string).
#[no_mangle]
pub extern "C" fn weirsph_version() -> *const c_char {
    let v = || concat!(env!("CARGO_PKG_VERSION"), "\0").as_ptr().cast();
    guard(v, |_| c"".as_ptr())
}

/// Name of a status code, e.g. `"WEIRSPH_UNSTABLE"` (static string;
/// `"WEIRSPH_UNKNOWN"` for values outside the enum).
#[no_mangle]
pub extern "C" fn weirsph_status_name(status: c_int) -> *const c_char {
    let name = || match status {
        0 => c"WEIRSPH_OK",
        1 => c"WEIRSPH_INVALID_ARGUMENT",
        2 => c"WEIRSPH_UNSTABLE",
        3 => c"WEIRSPH_SCENE_ERROR",
        4 => c"WEIRSPH_STATE_ERROR",
        5 => c"WEIRSPH_IO_ERROR",
        6 => c"WEIRSPH_BUFFER_TOO_SMALL",
        7 => c"WEIRSPH_PANIC",
        8 => c"WEIRSPH_ERROR",
        _ => c"WEIRSPH_UNKNOWN",
    };
    guard(|| name().as_ptr(), |_| c"WEIRSPH_UNKNOWN".as_ptr())
}

/// Creates a simulation of a scene given by built-in name (e.g. `"tank"`)
/// or TOML file path. `h_over_dx` > 0 sets the resolution H/Δx (≥ 2;
/// 10 is coarse and fast), 0 keeps the scene's. A resolution whose
/// estimated particle count exceeds the scene's `scheme.max_particles`
/// (default 200 000, about 0.7 kB each; H/Δx ≤ 275 for `"weir"`) returns
/// `WEIRSPH_SCENE_ERROR` with the estimate and the finest H/Δx within the
/// budget, before anything is allocated. An unknown scene name or an
/// invalid scene file also returns `WEIRSPH_SCENE_ERROR`; a file that
/// cannot be read `WEIRSPH_IO_ERROR`. On success `*out` is the
/// new handle (free it with [`weirsph_free`]); on failure `*out` is NULL
/// and, if `err` is not NULL, the reason is written to `err[err_len]`
/// (NUL-terminated, truncated) — thread-safe, no global error state.
#[no_mangle]
pub unsafe extern "C" fn weirsph_create(
    scene: *const c_char,
    h_over_dx: f64,
    out: *mut *mut WeirsphSim,
    err: *mut c_char,
    err_len: usize,
) -> WeirsphStatus {
    let make = || {
        // SAFETY: `scene` is NULL or NUL-terminated (API contract).
        let name = unsafe { c_str(scene, "scene") }.map_err(invalid)?;
        build(Scene::load(name).map_err(scene_fail)?, h_over_dx)
    };
    // SAFETY: `out` and `err` as documented (API contract).
    unsafe { create_with(out, err, err_len, make) }
}

/// Like [`weirsph_create`], with the scene given as TOML text.
#[no_mangle]
pub unsafe extern "C" fn weirsph_create_from_toml(
    toml: *const c_char,
    h_over_dx: f64,
    out: *mut *mut WeirsphSim,
    err: *mut c_char,
    err_len: usize,
) -> WeirsphStatus {
    let make = || {
        // SAFETY: `toml` is NULL or NUL-terminated (API contract).
        let text = unsafe { c_str(toml, "toml") }.map_err(invalid)?;
        build(Scene::from_toml_str(text).map_err(scene_fail)?, h_over_dx)
    };
    // SAFETY: `out` and `err` as documented (API contract).
    unsafe { create_with(out, err, err_len, make) }
}

/// Creates a simulation from `len` bytes written by [`weirsph_save_state`]
/// (possibly in another process); errors as for [`weirsph_create`].
#[no_mangle]
pub unsafe extern "C" fn weirsph_create_from_state(
    state: *const u8,
    len: usize,
    out: *mut *mut WeirsphSim,
    err: *mut c_char,
    err_len: usize,
) -> WeirsphStatus {
    let make = || {
        if state.is_null() {
            return Err(invalid("state is NULL"));
        }
        // SAFETY: non-NULL with `len` readable bytes per the API contract.
        let bytes = unsafe { std::slice::from_raw_parts(state, len) };
        Simulation::from_state(bytes).map_err(fail)
    };
    // SAFETY: `out` and `err` as documented (API contract).
    unsafe { create_with(out, err, err_len, make) }
}

/// Frees a handle (NULL is ignored). The handle must not be used afterwards.
#[no_mangle]
pub unsafe extern "C" fn weirsph_free(sim: *mut WeirsphSim) {
    if sim.is_null() {
        return;
    }
    // SAFETY: a handle from a `weirsph_create*` function, freed once.
    guard(|| drop(unsafe { Box::from_raw(sim) }), |_| ());
}

/// Message of the last failed call on this handle (`""` if none). The
/// pointer stays valid until the next call on the handle. For a NULL
/// handle, a static message.
#[no_mangle]
pub unsafe extern "C" fn weirsph_last_error(sim: *const WeirsphSim) -> *const c_char {
    if sim.is_null() {
        return c"NULL handle".as_ptr();
    }
    // SAFETY: a live handle per the API contract.
    guard(|| unsafe { (*sim).last_error.as_ptr() }, |_| c"".as_ptr())
}

/// Sets the number of worker threads (1..1024). Results do not depend on it.
#[no_mangle]
pub unsafe extern "C" fn weirsph_set_threads(sim: *mut WeirsphSim, threads: u32) -> WeirsphStatus {
    let f = |h: &mut WeirsphSim| h.sim.set_threads(threads as usize).map_err(fail);
    // SAFETY: `sim` is NULL or a live handle (API contract).
    unsafe { with_sim(sim, f) }
}

/// Sets the inflow discharge `q` (m²/s per unit width, ≥ 0) and depth
/// `h_in` (m, > 0) from now on. Returns `WEIRSPH_INVALID_ARGUMENT`
/// (nothing changes; [`weirsph_last_error`] names the value, the bound and
/// why) for a scene without inflow boundary, a NaN or infinite value, and
/// what the scene does not accept: `h_in` below the weir crest or above
/// the domain top less 15 % headroom (for `"weir"`: 0.3..0.765 m); `q`
/// above the discharge whose head by the weir law (12) keeps the
/// reservoir that low (0.68 m²/s for `"weir"`); an inflow speed
/// `q / h_in` above c0/10; and `h_in` more than one particle spacing
/// below the reservoir level (12) gives for `q` (the reservoir would
/// spill back over the inflow).
#[no_mangle]
pub unsafe extern "C" fn weirsph_set_inflow(
    sim: *mut WeirsphSim,
    q: f64,
    h_in: f64,
) -> WeirsphStatus {
    let f = |h: &mut WeirsphSim| {
        h.usable()?;
        h.sim.set_inflow(q, h_in).map_err(fail)?;
        h.outputs = None;
        Ok(())
    };
    // SAFETY: `sim` is NULL or a live handle (API contract).
    unsafe { with_sim(sim, f) }
}

/// Advances the simulation to time `t` (s, ≥ the current time). On
/// `WEIRSPH_UNSTABLE` the simulation has stopped: restore a state
/// ([`weirsph_restore_state`]) or create a new one.
#[no_mangle]
pub unsafe extern "C" fn weirsph_advance_to(sim: *mut WeirsphSim, t: f64) -> WeirsphStatus {
    let f = |h: &mut WeirsphSim| {
        h.usable()?;
        h.outputs = None;
        match h.sim.advance_to(t) {
            Ok(()) => Ok(()),
            Err(e @ Error::Unstable { .. }) => {
                h.failed = Some(e.to_string());
                Err(fail(e))
            }
            Err(e) => Err(fail(e)),
        }
    };
    // SAFETY: `sim` is NULL or a live handle (API contract).
    unsafe { with_sim(sim, f) }
}

/// Current simulated time (s).
#[no_mangle]
pub unsafe extern "C" fn weirsph_time(sim: *mut WeirsphSim, out: *mut f64) -> WeirsphStatus {
    // SAFETY: `out` is NULL or writable (API contract).
    let f = |h: &mut WeirsphSim| unsafe { put(out, h.sim.time()) };
    // SAFETY: `sim` is NULL or a live handle (API contract).
    unsafe { with_sim(sim, f) }
}

/// Particle spacing Δx (m).
#[no_mangle]
pub unsafe extern "C" fn weirsph_dx(sim: *mut WeirsphSim, out: *mut f64) -> WeirsphStatus {
    // SAFETY: `out` is NULL or writable (API contract).
    let f = |h: &mut WeirsphSim| unsafe { put(out, h.sim.dx()) };
    // SAFETY: `sim` is NULL or a live handle (API contract).
    unsafe { with_sim(sim, f) }
}

/// All scalar outputs at the current time.
#[no_mangle]
pub unsafe extern "C" fn weirsph_outputs(
    sim: *mut WeirsphSim,
    out: *mut WeirsphOutputs,
) -> WeirsphStatus {
    let f = |h: &mut WeirsphSim| {
        let o = h.outputs()?;
        let v = WeirsphOutputs {
            t: o.t,
            weir_head: o.weir_head,
            weir_discharge: o.weir_discharge,
            upstream_level: o.upstream_level,
            outflow_discharge: o.outflow_discharge,
            fluid_particles: o.fluid_particles as u64,
            probe_count: o.probes.len() as u64,
        };
        // SAFETY: `out` is NULL or writable (API contract).
        unsafe { put(out, v) }
    };
    // SAFETY: `sim` is NULL or a live handle (API contract).
    unsafe { with_sim(sim, f) }
}

macro_rules! scalar_getter {
    ($(#[$doc:meta])* $name:ident, $field:ident) => {
        $(#[$doc])*
        #[no_mangle]
        pub unsafe extern "C" fn $name(sim: *mut WeirsphSim, out: *mut f64) -> WeirsphStatus {
            let f = |h: &mut WeirsphSim| {
                let v = h.outputs()?.$field;
                // SAFETY: `out` is NULL or writable (API contract).
                unsafe { put(out, v) }
            };
            // SAFETY: `sim` is NULL or a live handle (API contract).
            unsafe { with_sim(sim, f) }
        }
    };
}

scalar_getter!(
    /// Weir head (m): level at the head gauge minus the weir height; 0 without a weir.
    weirsph_weir_head, weir_head);
scalar_getter!(
    /// Discharge over the weir crest per unit width (m²/s).
    weirsph_weir_discharge, weir_discharge);
scalar_getter!(
    /// Water level at the head gauge (m).
    weirsph_upstream_level, upstream_level);
scalar_getter!(
    /// Discharge through the outflow boundary per unit width (m²/s).
    weirsph_outflow_discharge, outflow_discharge);

/// Number of fluid particles.
#[no_mangle]
pub unsafe extern "C" fn weirsph_fluid_particles(
    sim: *mut WeirsphSim,
    out: *mut u64,
) -> WeirsphStatus {
    let f = |h: &mut WeirsphSim| {
        let n = h.outputs()?.fluid_particles as u64;
        // SAFETY: `out` is NULL or writable (API contract).
        unsafe { put(out, n) }
    };
    // SAFETY: `sim` is NULL or a live handle (API contract).
    unsafe { with_sim(sim, f) }
}

/// Number of pressure probes of the scene.
#[no_mangle]
pub unsafe extern "C" fn weirsph_probe_count(
    sim: *mut WeirsphSim,
    out: *mut usize,
) -> WeirsphStatus {
    // SAFETY: `out` is NULL or writable (API contract).
    let f = |h: &mut WeirsphSim| unsafe { put(out, h.sim.scene().probe.len()) };
    // SAFETY: `sim` is NULL or a live handle (API contract).
    unsafe { with_sim(sim, f) }
}

/// Pressure (Pa) at probe `index` (0-based, < [`weirsph_probe_count`]);
/// 0 where no fluid is near the probe.
#[no_mangle]
pub unsafe extern "C" fn weirsph_probe_pressure(
    sim: *mut WeirsphSim,
    index: usize,
    out: *mut f64,
) -> WeirsphStatus {
    let f = |h: &mut WeirsphSim| {
        let probes = &h.outputs()?.probes;
        let n = probes.len();
        let v = *probes.get(index).ok_or_else(|| {
            invalid(format!(
                "probe index {index} out of range (the scene has {n})"
            ))
        })?;
        // SAFETY: `out` is NULL or writable (API contract).
        unsafe { put(out, v) }
    };
    // SAFETY: `sim` is NULL or a live handle (API contract).
    unsafe { with_sim(sim, f) }
}

/// Size in bytes of the state [`weirsph_save_state`] would write now.
#[no_mangle]
pub unsafe extern "C" fn weirsph_state_size(
    sim: *mut WeirsphSim,
    out: *mut usize,
) -> WeirsphStatus {
    // SAFETY: `out` is NULL or writable (API contract).
    let f = |h: &mut WeirsphSim| unsafe { put(out, h.sim.save_state().len()) };
    // SAFETY: `sim` is NULL or a live handle (API contract).
    unsafe { with_sim(sim, f) }
}

/// Saves the complete state into `buf[len]`; `*written` (if not NULL) is
/// set to the state size. With `buf` NULL or `len` too small nothing is
/// written and `WEIRSPH_BUFFER_TOO_SMALL` is returned (query the size
/// with `buf` = NULL). Restoring continues bit-exactly.
#[no_mangle]
pub unsafe extern "C" fn weirsph_save_state(
    sim: *mut WeirsphSim,
    buf: *mut u8,
    len: usize,
    written: *mut usize,
) -> WeirsphStatus {
    let f = |h: &mut WeirsphSim| {
        h.usable()?;
        let bytes = h.sim.save_state();
        if !written.is_null() {
            // SAFETY: non-NULL and writable (API contract).
            unsafe { *written = bytes.len() };
        }
        if buf.is_null() || len < bytes.len() {
            return Err((
                WEIRSPH_BUFFER_TOO_SMALL,
                format!("state needs {} bytes, buffer has {len}", bytes.len()),
            ));
        }
        // SAFETY: `buf` has `len` ≥ bytes.len() writable bytes (API
        // contract), the caller's buffer, not overlapping the fresh `bytes`.
        unsafe { ptr::copy_nonoverlapping(bytes.as_ptr(), buf, bytes.len()) };
        Ok(())
    };
    // SAFETY: `sim` is NULL or a live handle (API contract).
    unsafe { with_sim(sim, f) }
}

/// Restores `len` bytes from [`weirsph_save_state`] of the same scene
/// (also after `WEIRSPH_UNSTABLE`). On error nothing changes.
#[no_mangle]
pub unsafe extern "C" fn weirsph_restore_state(
    sim: *mut WeirsphSim,
    buf: *const u8,
    len: usize,
) -> WeirsphStatus {
    let f = |h: &mut WeirsphSim| {
        if buf.is_null() {
            return Err(invalid("state buffer is NULL"));
        }
        // SAFETY: non-NULL with `len` readable bytes per the API contract.
        let bytes = unsafe { std::slice::from_raw_parts(buf, len) };
        h.sim.restore_state(bytes).map_err(fail)?;
        h.failed = None;
        h.outputs = None;
        Ok(())
    };
    // SAFETY: `sim` is NULL or a live handle (API contract).
    unsafe { with_sim(sim, f) }
}

/// Volumes per unit width (m²) of a simulation at its current time.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WeirsphVolumes {
    /// Stored fluid volume: the fluid particles' cell volumes m/ρ0 summed (m²).
    pub fluid: f64,
    /// Volume that has entered the fluid from the inflow buffer since t = 0 (m²).
    pub inflow: f64,
    /// Volume that has entered the outflow buffer since t = 0 (m²).
    pub outflow: f64,
    /// Volume that has crossed the weir crest since t = 0 (m²); 0 without a weir.
    pub weir: f64,
}

/// Stored fluid volume and cumulative boundary volumes at the current time.
#[no_mangle]
pub unsafe extern "C" fn weirsph_volumes(
    sim: *mut WeirsphSim,
    out: *mut WeirsphVolumes,
) -> WeirsphStatus {
    let f = |h: &mut WeirsphSim| {
        h.usable()?;
        let (inflow, outflow, lines) = h.sim.cumulative_volumes();
        let weir = h
            .sim
            .line_names()
            .iter()
            .position(|n| n == "weir")
            .and_then(|i| lines.get(i).copied())
            .unwrap_or(0.0);
        let v = WeirsphVolumes {
            fluid: h.sim.fluid_volume(),
            inflow,
            outflow,
            weir,
        };
        // SAFETY: `out` is NULL or writable (API contract).
        unsafe { put(out, v) }
    };
    // SAFETY: `sim` is NULL or a live handle (API contract).
    unsafe { with_sim(sim, f) }
}

/// Number of fluid particles, the length of the arrays [`weirsph_particles`]
/// writes (equal to [`weirsph_fluid_particles`]).
#[no_mangle]
pub unsafe extern "C" fn weirsph_particle_count(
    sim: *mut WeirsphSim,
    out: *mut usize,
) -> WeirsphStatus {
    let f = |h: &mut WeirsphSim| {
        h.usable()?;
        let n = h.sim.particles().count(Kind::Fluid);
        // SAFETY: `out` is NULL or writable (API contract).
        unsafe { put(out, n) }
    };
    // SAFETY: `sim` is NULL or a live handle (API contract).
    unsafe { with_sim(sim, f) }
}

/// Copies the fluid particles (not the wall particles, nor the inflow and
/// outflow buffers) into caller arrays of `capacity` elements each:
/// position `x`, `z` (m), velocity `u`, `w` (m/s) and pressure `p` (Pa, by
/// the equation of state from the current density). The order is by the
/// particles' creation id, ascending (the same particle keeps its place
/// relative to the others while it stays fluid). Any of the five pointers
/// may be NULL to skip that field. `*written` (if not NULL) is set to the
/// particle count; with `capacity` below it nothing is written and
/// `WEIRSPH_BUFFER_TOO_SMALL` is returned. Does not change the simulation's
/// results (the next steps are bit-identical with or without this call).
#[no_mangle]
pub unsafe extern "C" fn weirsph_particles(
    sim: *mut WeirsphSim,
    x: *mut f64,
    z: *mut f64,
    u: *mut f64,
    w: *mut f64,
    p: *mut f64,
    capacity: usize,
    written: *mut usize,
) -> WeirsphStatus {
    let f = |h: &mut WeirsphSim| {
        h.usable()?;
        let n = h.sim.particles().count(Kind::Fluid);
        if !written.is_null() {
            // SAFETY: non-NULL and writable (API contract).
            unsafe { *written = n };
        }
        if capacity < n {
            return Err((
                WEIRSPH_BUFFER_TOO_SMALL,
                format!("{n} fluid particles, arrays have {capacity} elements"),
            ));
        }
        // The outputs of this time come from the state as stepped (cached
        // before the particles may be re-sorted below).
        h.outputs()?;
        // The pressures of the current state (not of the last Runge–Kutta
        // stage), as the VTK snapshots get them.
        if let Err(e) = h.sim.evaluate_fields() {
            if matches!(e, Error::Unstable { .. }) {
                h.failed = Some(e.to_string());
            }
            return Err(fail(e));
        }
        let ps = h.sim.particles();
        let pres = h.sim.pressures();
        let mut idx: Vec<usize> = (0..ps.len())
            .filter(|&i| ps.kind[i] == Kind::Fluid)
            .collect();
        idx.sort_unstable_by_key(|&i| ps.id[i]);
        for (dst, src) in [
            (x, &ps.x[..]),
            (z, &ps.z),
            (u, &ps.u),
            (w, &ps.w),
            (p, pres),
        ] {
            if dst.is_null() {
                continue;
            }
            for (k, &i) in idx.iter().enumerate() {
                // SAFETY: `dst` has `capacity` ≥ n > k writable elements
                // (API contract).
                unsafe { dst.add(k).write(src[i]) };
            }
        }
        Ok(())
    };
    // SAFETY: `sim` is NULL or a live handle (API contract).
    unsafe { with_sim(sim, f) }
}
