//! The declared ranges are what the model accepts: the particle budget
//! (estimated before anything is allocated), the inflow limits of the safe
//! API (`Simulation::set_inflow`, shared by the C API and the FMU), and the
//! FMU model's declared min/max (from the default scene) and its run-time
//! checks against the scene in use. Everything coarse (H/Δx = 10).

use std::time::{Duration, Instant};
use weirsph::scene::{DEFAULT_MAX_PARTICLES, MIN_H_OVER_DX};
use weirsph::{Error, Scene, Simulation};

fn weir(n: f64) -> Scene {
    let mut s = Scene::builtin("weir").unwrap();
    s.set_h_over_dx(n).unwrap();
    s
}

fn scene_error(r: weirsph::Result<Simulation>) -> (String, String) {
    match r {
        Err(Error::Scene { field, reason }) => (field, reason),
        Err(e) => panic!("expected a scene error, got {e}"),
        Ok(_) => panic!("expected a scene error, got a simulation"),
    }
}

// ------------------------------------------------------------ particle budget

#[test]
fn the_particle_budget_is_an_error_returned_before_any_allocation() {
    for n in [2000.0, 1999.0, 1e6, 1e300] {
        let t = Instant::now();
        let (field, reason) = scene_error(Simulation::new(weir(n)));
        assert!(
            t.elapsed() < Duration::from_millis(500),
            "{:?}",
            t.elapsed()
        );
        assert_eq!(field, "resolution.h_over_dx", "{reason}");
        assert!(reason.contains("max_particles = 200000"), "{reason}");
        assert!(reason.contains("H/Δx = 275"), "{reason}");
        assert!(reason.contains("particles"), "{reason}");
    }
    // The estimate in the message: 2.5 n² fluid particles at n = 2000.
    let (_, reason) = scene_error(Simulation::new(weir(2000.0)));
    assert!(
        reason.starts_with("H/Δx = 2000 would make about "),
        "{reason}"
    );
    let n: f64 = reason["H/Δx = 2000 would make about ".len()..]
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((n / 1.0e7 - 1.0).abs() < 0.02, "{n}");
    // Δx given directly: the error is on `resolution.dx`.
    let mut s = Scene::builtin("weir").unwrap();
    s.resolution.dx = Some(1e-5);
    let (field, reason) = scene_error(Simulation::new(s));
    assert_eq!(field, "resolution.dx", "{reason}");
}

#[test]
fn the_budget_is_the_scenes_estimate_just_inside_builds_just_outside_does_not() {
    let s = Scene::builtin("weir").unwrap();
    assert_eq!(s.scheme.max_particles, DEFAULT_MAX_PARTICLES);
    // The default budget: H/Δx 275 is the finest for `weir` (not built here: 195 k particles).
    assert_eq!(s.finest_h_over_dx().map(f64::floor), Some(275.0));
    assert!(weir(275.0).check_particle_budget().is_ok());
    assert!(weir(276.0).check_particle_budget().is_err());
    // A small budget, so that both sides are cheap to build: the estimate
    // is an upper bound of what is built.
    let mut small = weir(20.0);
    let est = small.estimated_particles();
    small.scheme.max_particles = est.ceil() as usize;
    let sim = Simulation::new(small.clone()).unwrap();
    assert!((sim.particles().len() as f64) <= est);
    assert!(
        sim.particles().len() as f64 > 0.7 * est,
        "{est} vs {}",
        sim.particles().len()
    );
    small.scheme.max_particles = est.ceil() as usize - 1;
    let (field, reason) = scene_error(Simulation::new(small));
    assert_eq!(field, "resolution.h_over_dx", "{reason}");
    // The knob in TOML, documented default, validated.
    let text = Scene::builtin("weir").unwrap().to_toml_string();
    assert!(text.contains("max_particles = 200000"), "{text}");
    let zero = text.replace("max_particles = 200000", "max_particles = 0");
    match Scene::from_toml_str(&zero) {
        Err(Error::Scene { field, .. }) => assert_eq!(field, "scheme.max_particles"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn the_coarsest_resolution_is_what_the_scene_accepts() {
    let mut s = Scene::builtin("weir").unwrap();
    assert!(s.set_h_over_dx(MIN_H_OVER_DX).is_ok());
    let mut sim = Simulation::new(s.clone()).unwrap();
    sim.advance_to(0.01).unwrap();
    match s.set_h_over_dx(1.999) {
        Err(Error::Scene { field, reason }) => {
            assert_eq!(field, "resolution.h_over_dx");
            assert!(reason.contains("≥ 2"), "{reason}");
        }
        other => panic!("{other:?}"),
    }
}
