//! The C API exercised through its Rust `extern "C"` functions: create,
//! advance, read, state round trip, error paths, two threads.

use std::ffi::{c_char, CStr, CString};
use std::ptr;
use weirsph::ffi::c_api::*;
use WeirsphStatus::*;

const H_OVER_DX: f64 = 10.0;

fn create(scene: &str) -> *mut WeirsphSim {
    let name = CString::new(scene).unwrap();
    let mut sim = ptr::null_mut();
    let mut err = [0 as c_char; 256];
    let s = unsafe {
        weirsph_create(
            name.as_ptr(),
            H_OVER_DX,
            &mut sim,
            err.as_mut_ptr(),
            err.len(),
        )
    };
    let msg = unsafe { CStr::from_ptr(err.as_ptr()) }.to_string_lossy();
    assert_eq!(s, WEIRSPH_OK, "{msg}");
    assert!(msg.is_empty());
    assert!(!sim.is_null());
    sim
}

fn last_error(sim: *mut WeirsphSim) -> String {
    unsafe { CStr::from_ptr(weirsph_last_error(sim)) }
        .to_string_lossy()
        .into_owned()
}

fn outputs(sim: *mut WeirsphSim) -> (WeirsphOutputs, Vec<f64>) {
    let mut o = WeirsphOutputs::default();
    assert_eq!(unsafe { weirsph_outputs(sim, &mut o) }, WEIRSPH_OK);
    let mut n = 0usize;
    assert_eq!(unsafe { weirsph_probe_count(sim, &mut n) }, WEIRSPH_OK);
    assert_eq!(n as u64, o.probe_count);
    let probes = (0..n)
        .map(|i| {
            let mut p = f64::NAN;
            assert_eq!(
                unsafe { weirsph_probe_pressure(sim, i, &mut p) },
                WEIRSPH_OK
            );
            p
        })
        .collect();
    (o, probes)
}

fn save(sim: *mut WeirsphSim) -> Vec<u8> {
    let mut size = 0usize;
    assert_eq!(unsafe { weirsph_state_size(sim, &mut size) }, WEIRSPH_OK);
    let mut needed = 0usize;
    let s = unsafe { weirsph_save_state(sim, ptr::null_mut(), 0, &mut needed) };
    assert_eq!(s, WEIRSPH_BUFFER_TOO_SMALL);
    assert_eq!(needed, size);
    let mut buf = vec![0u8; size];
    let mut written = 0usize;
    let s = unsafe { weirsph_save_state(sim, buf.as_mut_ptr(), buf.len(), &mut written) };
    assert_eq!(s, WEIRSPH_OK);
    assert_eq!(written, size);
    buf
}

#[test]
fn create_advance_and_read_outputs() {
    let sim = create("tank");
    assert_eq!(unsafe { weirsph_set_threads(sim, 1) }, WEIRSPH_OK);
    assert_eq!(unsafe { weirsph_advance_to(sim, 0.05) }, WEIRSPH_OK);
    let mut t = 0.0;
    assert_eq!(unsafe { weirsph_time(sim, &mut t) }, WEIRSPH_OK);
    assert_eq!(t, 0.05);
    let mut dx = 0.0;
    assert_eq!(unsafe { weirsph_dx(sim, &mut dx) }, WEIRSPH_OK);
    assert!((dx - 0.05).abs() < 1e-12, "{dx}");
    let (o, probes) = outputs(sim);
    assert_eq!(o.t, 0.05);
    assert_eq!(o.fluid_particles, 200);
    assert_eq!(probes.len(), 1);
    // Bed-centre probe of the 0.5 m tank: roughly ρ g (H - z).
    assert!(probes[0] > 3000.0 && probes[0] < 6000.0, "{}", probes[0]);
    let mut head = f64::NAN;
    assert_eq!(unsafe { weirsph_weir_head(sim, &mut head) }, WEIRSPH_OK);
    assert_eq!(head, o.weir_head);
    let mut n = 0u64;
    assert_eq!(unsafe { weirsph_fluid_particles(sim, &mut n) }, WEIRSPH_OK);
    assert_eq!(n, 200);
    for f in [
        weirsph_weir_discharge,
        weirsph_upstream_level,
        weirsph_outflow_discharge,
    ] {
        let mut v = f64::NAN;
        assert_eq!(unsafe { f(sim, &mut v) }, WEIRSPH_OK);
        assert!(v.is_finite());
    }
    let v = unsafe { CStr::from_ptr(weirsph_version()) }
        .to_str()
        .unwrap();
    assert_eq!(v, env!("CARGO_PKG_VERSION"));
    unsafe { weirsph_free(sim) };
}

#[test]
fn state_round_trip_continues_bit_exactly() {
    let a = create("tank");
    assert_eq!(unsafe { weirsph_advance_to(a, 0.02) }, WEIRSPH_OK);
    let bytes = save(a);
    let mut b = ptr::null_mut();
    let s = unsafe {
        weirsph_create_from_state(bytes.as_ptr(), bytes.len(), &mut b, ptr::null_mut(), 0)
    };
    assert_eq!(s, WEIRSPH_OK);
    assert_eq!(unsafe { weirsph_advance_to(a, 0.04) }, WEIRSPH_OK);
    assert_eq!(unsafe { weirsph_advance_to(b, 0.04) }, WEIRSPH_OK);
    let end = save(a);
    assert_eq!(end, save(b));
    assert_eq!(outputs(a), outputs(b));
    // Roll `a` back and redo the second half.
    assert_eq!(
        unsafe { weirsph_restore_state(a, bytes.as_ptr(), bytes.len()) },
        WEIRSPH_OK
    );
    let mut t = 0.0;
    unsafe { weirsph_time(a, &mut t) };
    assert_eq!(t, 0.02);
    assert_eq!(unsafe { weirsph_advance_to(a, 0.04) }, WEIRSPH_OK);
    assert_eq!(save(a), end);
    unsafe {
        weirsph_free(a);
        weirsph_free(b);
    }
}

#[test]
fn errors_are_reported_and_change_nothing() {
    let mut sim = ptr::null_mut();
    let mut err = [0 as c_char; 512];
    let nope = CString::new("no-such-scene").unwrap();
    let s = unsafe { weirsph_create(nope.as_ptr(), 10.0, &mut sim, err.as_mut_ptr(), err.len()) };
    // As the header documents: an unknown scene is a scene error.
    assert_eq!(s, WEIRSPH_SCENE_ERROR);
    assert!(sim.is_null());
    let msg = unsafe { CStr::from_ptr(err.as_ptr()) }
        .to_string_lossy()
        .into_owned();
    assert!(msg.contains("no-such-scene"), "{msg}");
    // Truncated into a tiny buffer, still NUL-terminated.
    let mut small = [1 as c_char; 8];
    unsafe {
        weirsph_create(
            nope.as_ptr(),
            10.0,
            &mut sim,
            small.as_mut_ptr(),
            small.len(),
        )
    };
    assert_eq!(
        unsafe { CStr::from_ptr(small.as_ptr()) }.to_bytes().len(),
        7
    );
    let bad = CString::new("name = \"x\"\n[resolution]\nreference_depth = -1\n").unwrap();
    let s = unsafe {
        weirsph_create_from_toml(bad.as_ptr(), 0.0, &mut sim, err.as_mut_ptr(), err.len())
    };
    assert_eq!(s, WEIRSPH_SCENE_ERROR);
    let tank = CString::new("tank").unwrap();
    let s = unsafe {
        weirsph_create(
            tank.as_ptr(),
            f64::NAN,
            &mut sim,
            err.as_mut_ptr(),
            err.len(),
        )
    };
    assert_eq!(s, WEIRSPH_INVALID_ARGUMENT);
    let s = unsafe { weirsph_create(ptr::null(), 10.0, &mut sim, err.as_mut_ptr(), err.len()) };
    assert_eq!(s, WEIRSPH_INVALID_ARGUMENT);
    let s = unsafe {
        weirsph_create(
            tank.as_ptr(),
            10.0,
            ptr::null_mut(),
            err.as_mut_ptr(),
            err.len(),
        )
    };
    assert_eq!(s, WEIRSPH_INVALID_ARGUMENT);
    let s = unsafe { weirsph_create_from_state(b"junk".as_ptr(), 4, &mut sim, ptr::null_mut(), 0) };
    assert_eq!(s, WEIRSPH_STATE_ERROR);

    let sim = create("tank");
    assert_eq!(last_error(sim), "");
    assert_eq!(unsafe { weirsph_advance_to(sim, 0.01) }, WEIRSPH_OK);
    // The tank has no inflow; NaN is rejected anyway.
    assert_eq!(
        unsafe { weirsph_set_inflow(sim, 0.2, 0.5) },
        WEIRSPH_INVALID_ARGUMENT
    );
    assert!(last_error(sim).contains("inflow"), "{}", last_error(sim));
    assert_eq!(
        unsafe { weirsph_set_inflow(sim, f64::NAN, 0.5) },
        WEIRSPH_INVALID_ARGUMENT
    );
    assert_eq!(
        unsafe { weirsph_set_inflow(sim, 0.2, -1.0) },
        WEIRSPH_INVALID_ARGUMENT
    );
    assert_eq!(
        unsafe { weirsph_advance_to(sim, 0.005) },
        WEIRSPH_INVALID_ARGUMENT
    );
    assert_eq!(
        unsafe { weirsph_advance_to(sim, f64::NAN) },
        WEIRSPH_INVALID_ARGUMENT
    );
    assert_eq!(
        unsafe { weirsph_set_threads(sim, 0) },
        WEIRSPH_INVALID_ARGUMENT
    );
    let mut p = 0.0;
    assert_eq!(
        unsafe { weirsph_probe_pressure(sim, 7, &mut p) },
        WEIRSPH_INVALID_ARGUMENT
    );
    assert!(last_error(sim).contains("out of range"));
    assert_eq!(
        unsafe { weirsph_time(sim, ptr::null_mut()) },
        WEIRSPH_INVALID_ARGUMENT
    );
    let mut small = [0u8; 16];
    let s = unsafe { weirsph_save_state(sim, small.as_mut_ptr(), small.len(), ptr::null_mut()) };
    assert_eq!(s, WEIRSPH_BUFFER_TOO_SMALL);
    assert_eq!(
        unsafe { weirsph_restore_state(sim, b"junk".as_ptr(), 4) },
        WEIRSPH_STATE_ERROR
    );
    let mut t = 0.0;
    unsafe { weirsph_time(sim, &mut t) };
    assert_eq!(t, 0.01, "failed calls change nothing");
    assert_eq!(unsafe { weirsph_advance_to(sim, 0.02) }, WEIRSPH_OK);
    // NULL handles.
    assert_eq!(
        unsafe { weirsph_advance_to(ptr::null_mut(), 1.0) },
        WEIRSPH_INVALID_ARGUMENT
    );
    assert!(!unsafe { CStr::from_ptr(weirsph_last_error(ptr::null())) }
        .to_bytes()
        .is_empty());
    unsafe { weirsph_free(ptr::null_mut()) };
    let name = unsafe { CStr::from_ptr(weirsph_status_name(WEIRSPH_UNSTABLE as i32)) };
    assert_eq!(name.to_str().unwrap(), "WEIRSPH_UNSTABLE");
    unsafe { weirsph_free(sim) };
}

#[test]
fn a_blow_up_stops_the_handle_until_a_state_is_restored() {
    // Water thrown sideways out of a small domain: the solver must stop.
    let mut scene = weirsph::Scene::builtin("tank").unwrap();
    scene.fluid[0].velocity = [40.0, 0.0];
    let toml = CString::new(scene.to_toml_string()).unwrap();
    let mut sim = ptr::null_mut();
    let s = unsafe { weirsph_create_from_toml(toml.as_ptr(), 10.0, &mut sim, ptr::null_mut(), 0) };
    assert_eq!(s, WEIRSPH_OK);
    let start = save(sim);
    assert_eq!(unsafe { weirsph_advance_to(sim, 1.0) }, WEIRSPH_UNSTABLE);
    assert!(last_error(sim).contains("stopped"), "{}", last_error(sim));
    assert_eq!(unsafe { weirsph_advance_to(sim, 2.0) }, WEIRSPH_UNSTABLE);
    let mut o = WeirsphOutputs::default();
    assert_eq!(unsafe { weirsph_outputs(sim, &mut o) }, WEIRSPH_UNSTABLE);
    assert_eq!(
        unsafe { weirsph_restore_state(sim, start.as_ptr(), start.len()) },
        WEIRSPH_OK
    );
    assert_eq!(unsafe { weirsph_outputs(sim, &mut o) }, WEIRSPH_OK);
    assert_eq!(o.t, 0.0);
    assert_eq!(unsafe { weirsph_advance_to(sim, 1e-5) }, WEIRSPH_OK);
    unsafe { weirsph_free(sim) };
}

#[test]
fn two_handles_in_two_threads_do_not_interfere() {
    let run = |threads: u32| {
        let sim = create("tank");
        assert_eq!(unsafe { weirsph_set_threads(sim, threads) }, WEIRSPH_OK);
        for k in 1..=4 {
            assert_eq!(
                unsafe { weirsph_advance_to(sim, 0.01 * k as f64) },
                WEIRSPH_OK
            );
        }
        let r = (save(sim), outputs(sim));
        unsafe { weirsph_free(sim) };
        r
    };
    let a = std::thread::spawn(move || run(1));
    let b = std::thread::spawn(move || run(2));
    let (a, b) = (a.join().unwrap(), b.join().unwrap());
    assert_eq!(a, b);
    assert_eq!(a, run(1));
}

#[test]
fn set_inflow_refuses_what_the_scene_does_not_accept_and_the_budget_is_an_error() {
    let sim = create("weir");
    // Just inside: the default scene's bounds (h_in 0.3..0.765 m, q up to
    // 0.68 m²/s with the reservoir that (12) gives for it below h_in + Δx).
    assert_eq!(unsafe { weirsph_set_inflow(sim, 0.68, 0.765) }, WEIRSPH_OK);
    assert_eq!(unsafe { weirsph_set_inflow(sim, 0.0, 0.765) }, WEIRSPH_OK);
    assert_eq!(unsafe { weirsph_set_inflow(sim, 0.203, 0.52) }, WEIRSPH_OK);
    for (q, h, text) in [
        (0.203, 0.766, "above 0.7650"),
        (0.203, 0.299, "below the weir crest"),
        (0.682, 0.765, "above 0.6810"),
        (10.0, 0.52, "q = 10"),
        (0.203, 5e-324, "below the weir crest"),
        (0.68, 0.52, "spill back"),
        (f64::NAN, 0.52, "finite"),
        (0.203, f64::INFINITY, "finite"),
    ] {
        assert_eq!(
            unsafe { weirsph_set_inflow(sim, q, h) },
            WEIRSPH_INVALID_ARGUMENT,
            "q = {q}, h_in = {h}"
        );
        assert!(last_error(sim).contains(text), "{}", last_error(sim));
    }
    assert_eq!(unsafe { weirsph_advance_to(sim, 0.01) }, WEIRSPH_OK);
    unsafe { weirsph_free(sim) };

    // Over the particle budget: an error status, at once, nothing allocated.
    let name = CString::new("weir").unwrap();
    let mut out = ptr::null_mut();
    let mut err = [0 as c_char; 512];
    let t = std::time::Instant::now();
    let s = unsafe { weirsph_create(name.as_ptr(), 2000.0, &mut out, err.as_mut_ptr(), err.len()) };
    assert!(t.elapsed() < std::time::Duration::from_millis(500));
    assert_eq!(s, WEIRSPH_SCENE_ERROR);
    assert!(out.is_null());
    let msg = unsafe { CStr::from_ptr(err.as_ptr()) }.to_string_lossy();
    assert!(
        msg.contains("resolution.h_over_dx") && msg.contains("max_particles = 200000"),
        "{msg}"
    );
}

/// The fluid particles through `weirsph_particles`: (x, z, u, w, p).
fn particles(sim: *mut WeirsphSim) -> [Vec<f64>; 5] {
    let mut n = 0usize;
    assert_eq!(unsafe { weirsph_particle_count(sim, &mut n) }, WEIRSPH_OK);
    let mut a: [Vec<f64>; 5] = std::array::from_fn(|_| vec![f64::NAN; n]);
    let [x, z, u, w, p] = &mut a;
    let mut written = 0usize;
    let s = unsafe {
        weirsph_particles(
            sim,
            x.as_mut_ptr(),
            z.as_mut_ptr(),
            u.as_mut_ptr(),
            w.as_mut_ptr(),
            p.as_mut_ptr(),
            n,
            &mut written,
        )
    };
    assert_eq!(s, WEIRSPH_OK, "{}", last_error(sim));
    assert_eq!(written, n);
    a
}

#[test]
fn particle_arrays_are_the_fluid_of_the_rust_api_and_change_nothing() {
    let sim = create("weir");
    assert_eq!(unsafe { weirsph_advance_to(sim, 0.02) }, WEIRSPH_OK);
    let (o, _) = outputs(sim);
    let [x, z, u, w, p] = particles(sim);
    assert_eq!(x.len() as u64, o.fluid_particles);
    assert!(x.len() > 200, "{}", x.len());
    // The same particles, by id, as the Rust API's.
    let mut rs = weirsph::Simulation::new({
        let mut s = weirsph::Scene::builtin("weir").unwrap();
        s.set_h_over_dx(H_OVER_DX).unwrap();
        s
    })
    .unwrap();
    rs.advance_to(0.02).unwrap();
    rs.evaluate_fields().unwrap();
    let ps = rs.particles();
    let mut idx: Vec<usize> = (0..ps.len())
        .filter(|&i| ps.kind[i] == weirsph::sph::particles::Kind::Fluid)
        .collect();
    idx.sort_by_key(|&i| ps.id[i]);
    let col = |v: &[f64]| idx.iter().map(|&i| v[i]).collect::<Vec<f64>>();
    assert_eq!(x, col(&ps.x));
    assert_eq!(z, col(&ps.z));
    assert_eq!(u, col(&ps.u));
    assert_eq!(w, col(&ps.w));
    assert_eq!(p, col(rs.pressures()));
    // Physical bounds: inside the domain, finite, hydrostatic-like pressure
    // (no point below −ρ0 g Δx·10 or above ρ0 g · 2 m).
    let [[x0, x1], [z0, z1]] = rs.domain();
    let dx = rs.dx();
    for i in 0..x.len() {
        assert!(x[i] >= x0 && x[i] <= x1 && z[i] >= z0 && z[i] <= z1);
        assert!(u[i].is_finite() && w[i].is_finite());
        assert!(
            p[i] > -1000.0 * 9.81 * 10.0 * dx && p[i] < 1000.0 * 9.81 * 2.0,
            "{}",
            p[i]
        );
    }
    // Deepest particles carry about ρ g (level − z) of the reservoir.
    let p_max = p.iter().cloned().fold(f64::MIN, f64::max);
    assert!(p_max > 0.5 * 1000.0 * 9.81 * 0.5, "{p_max}");

    // Reading the particles changes nothing: a second handle that never
    // reads them, through the same stops, ends with the same outputs and
    // particles (reading them at every stop, when the inflow has just
    // added or removed particles, re-sorts them).
    let other = create("weir");
    assert_eq!(unsafe { weirsph_advance_to(other, 0.02) }, WEIRSPH_OK);
    for k in 1..=8 {
        let t = 0.02 + 0.005 * k as f64;
        assert_eq!(unsafe { weirsph_advance_to(sim, t) }, WEIRSPH_OK);
        assert_eq!(unsafe { weirsph_advance_to(other, t) }, WEIRSPH_OK);
        let [x, ..] = particles(sim);
        assert!(x.iter().all(|v| v.is_finite()));
    }
    assert_eq!(outputs(sim), outputs(other));
    assert_eq!(particles(sim), particles(other));
    let mut va = WeirsphVolumes::default();
    let mut vb = WeirsphVolumes::default();
    assert_eq!(unsafe { weirsph_volumes(sim, &mut va) }, WEIRSPH_OK);
    assert_eq!(unsafe { weirsph_volumes(other, &mut vb) }, WEIRSPH_OK);
    assert_eq!(va, vb);

    // Too small arrays, NULL fields, NULL handle.
    let n = x.len();
    let mut written = 0usize;
    let mut small = vec![0.0; 3];
    let s = unsafe {
        weirsph_particles(
            sim,
            small.as_mut_ptr(),
            ptr::null_mut(),
            ptr::null_mut(),
            ptr::null_mut(),
            ptr::null_mut(),
            small.len(),
            &mut written,
        )
    };
    assert_eq!(s, WEIRSPH_BUFFER_TOO_SMALL);
    assert!(written >= n / 2, "{written}");
    assert_eq!(small, vec![0.0; 3], "nothing written");
    assert!(
        last_error(sim).contains("fluid particles"),
        "{}",
        last_error(sim)
    );
    let mut only_z = vec![f64::NAN; written];
    let s = unsafe {
        weirsph_particles(
            sim,
            ptr::null_mut(),
            only_z.as_mut_ptr(),
            ptr::null_mut(),
            ptr::null_mut(),
            ptr::null_mut(),
            only_z.len(),
            ptr::null_mut(),
        )
    };
    assert_eq!(s, WEIRSPH_OK);
    assert_eq!(only_z, particles(sim)[1]);
    assert_eq!(
        unsafe { weirsph_particle_count(ptr::null_mut(), &mut written) },
        WEIRSPH_INVALID_ARGUMENT
    );
    assert_eq!(
        unsafe { weirsph_particle_count(sim, ptr::null_mut()) },
        WEIRSPH_INVALID_ARGUMENT
    );
    unsafe {
        weirsph_free(sim);
        weirsph_free(other);
    }
}

#[test]
fn volumes_balance_the_inflow_and_outflow() {
    let sim = create("weir");
    let mut v0 = WeirsphVolumes::default();
    assert_eq!(unsafe { weirsph_volumes(sim, &mut v0) }, WEIRSPH_OK);
    assert_eq!((v0.inflow, v0.outflow, v0.weir), (0.0, 0.0, 0.0));
    let mut dx = 0.0;
    unsafe { weirsph_dx(sim, &mut dx) };
    let (o, _) = outputs(sim);
    // Each fluid particle stands for about dx² of water.
    let per = v0.fluid / (o.fluid_particles as f64 * dx * dx);
    assert!((per - 1.0).abs() < 0.05, "{per}");
    assert_eq!(unsafe { weirsph_advance_to(sim, 0.3) }, WEIRSPH_OK);
    let mut v = WeirsphVolumes::default();
    assert_eq!(unsafe { weirsph_volumes(sim, &mut v) }, WEIRSPH_OK);
    // The paper's inflow q = 0.203 m²/s for 0.3 s: about 0.06 m² in.
    assert!(
        v.inflow > 0.3 * 0.203 * 0.5 && v.inflow < 0.3 * 0.203 * 1.5,
        "{v:?}"
    );
    assert!(v.weir > 0.0 && v.outflow >= 0.0, "{v:?}");
    // The stored volume changes by what entered less what left, up to the
    // particles still in transit counted by neither (a few rows).
    let balance = v.fluid - (v0.fluid + v.inflow - v.outflow);
    assert!(
        balance.abs() < 0.1 * v.inflow + 20.0 * dx * dx,
        "{balance} {v:?}"
    );
    assert_eq!(
        unsafe { weirsph_volumes(sim, ptr::null_mut()) },
        WEIRSPH_INVALID_ARGUMENT
    );
    assert_eq!(
        unsafe { weirsph_volumes(ptr::null_mut(), &mut v) },
        WEIRSPH_INVALID_ARGUMENT
    );
    unsafe { weirsph_free(sim) };
}
