//! The declared ranges are what the model accepts: the particle budget
//! (estimated before anything is allocated), the inflow limits of the safe
//! API (`Simulation::set_inflow`, shared by the C API and the FMU), and the
//! FMU model's declared min/max (from the default scene) and its run-time
//! checks against the scene in use. Everything coarse (H/Δx = 10).

use std::time::{Duration, Instant};
use weirsph::scene::{InflowLimits, DEFAULT_MAX_PARTICLES, MIN_H_OVER_DX};
use weirsph::{Error, Scene, Simulation};

fn weir(n: f64) -> Scene {
    let mut s = Scene::builtin("weir").unwrap();
    s.set_h_over_dx(n).unwrap();
    s
}

fn limits() -> InflowLimits {
    Scene::builtin("weir").unwrap().inflow_limits().unwrap()
}

fn input_error(r: weirsph::Result<()>) -> String {
    match r {
        Err(Error::Input(m)) => m,
        other => panic!("expected an input error, got {other:?}"),
    }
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

// --------------------------------------------------------------- inflow limits

#[test]
fn the_default_scenes_inflow_limits() {
    let l = limits();
    assert_eq!(l.depth_min, 0.3); // the weir crest
    assert!((l.depth_max - 0.765).abs() < 1e-12); // 0.9 m top less 15 % of 0.9 m
    assert!((l.speed_max - 0.1 * 10.0 * (2.0 * 9.81 * 0.52f64).sqrt()).abs() < 1e-12);
    // The head law (12) at the reservoir level 0.765 m over a 0.3 m weir.
    let q = weirsph::scene::rehbock_discharge(9.81, 0.3, 0.465);
    assert!(
        (l.q_max - q).abs() < 1e-12 && (l.q_max - 0.681).abs() < 1e-3,
        "{}",
        l.q_max
    );
    assert!(l.q_max < l.speed_max * l.depth_max);
}

#[test]
fn set_inflow_takes_values_just_inside_and_refuses_just_outside_with_the_reason() {
    let l = limits();
    let mut sim = Simulation::new(weir(10.0)).unwrap();
    // Inside: the deepest inflow with the largest discharge; no discharge.
    sim.set_inflow(l.q_max, l.depth_max).unwrap();
    sim.set_inflow(0.0, l.depth_max).unwrap();
    sim.set_inflow(0.203, 0.52).unwrap();
    let before = sim.save_state();
    let cases: &[(f64, f64, &[&str])] = &[
        (f64::NAN, 0.52, &["finite", "q"]),
        (f64::INFINITY, 0.52, &["finite"]),
        (-1e-9, 0.52, &["≥ 0"]),
        (0.203, f64::NAN, &["finite", "h_in"]),
        (0.203, f64::NEG_INFINITY, &["finite"]),
        (0.203, 0.0, &["> 0"]),
        (0.203, 5e-324, &["below the weir crest"]),
        (
            0.203,
            l.depth_max + 1e-6,
            &["above 0.765", "domain top", "headroom"],
        ),
        (0.203, l.depth_min - 1e-6, &["below the weir crest", "0.3"]),
        (
            l.q_max + 1e-6,
            l.depth_max,
            &["above 0.681", "discharge law (12)"],
        ),
        (10.0, 0.52, &["q = 10", "above 0.681"]),
        // Dependent: the reservoir (12) holds for q is above the inflow.
        (
            l.q_max,
            0.52,
            &["spill back", "discharge law (12)", "at least 0.76"],
        ),
    ];
    for &(q, h, words) in cases {
        let m = input_error(sim.set_inflow(q, h));
        for w in words {
            assert!(m.contains(w), "q = {q}, h_in = {h}: `{m}` lacks `{w}`");
        }
    }
    assert_eq!(sim.save_state(), before, "refused requests change nothing");
    sim.advance_to(0.01).unwrap();
}

#[test]
fn the_inflow_may_lie_at_most_one_spacing_under_the_reservoir() {
    let mut sim = Simulation::new(weir(10.0)).unwrap();
    let dx = sim.dx();
    // q = 0.2 holds the reservoir at 0.518 m by (12): the inflow's top row
    // (round(h_in/Δx) rows) may lie Δx below it, not more.
    sim.set_inflow(0.2, 0.52 - dx).unwrap();
    let m = input_error(sim.set_inflow(0.2, 0.52 - 2.0 * dx));
    assert!(m.contains("spill back over the inflow"), "{m}");
    // At rest at 0.52 m, the reservoir floods a crest-deep inflow even with
    // no discharge (it would drain only over seconds): refused now ...
    let m = input_error(sim.set_inflow(0.0, 0.3));
    assert!(m.contains("the water at the inflow now"), "{m}");
    // ... and accepted once the water stands at the crest.
    let mut low = Scene::builtin("weir").unwrap();
    low.set_h_over_dx(10.0).unwrap();
    low.fluid[0].z[1] = 0.3;
    low.inflow.as_mut().unwrap().depth = 0.3;
    low.weir.as_mut().unwrap().start = "still".into();
    let mut sim = Simulation::new(low).unwrap();
    sim.set_inflow(0.0, 0.3).unwrap();
    sim.advance_to(0.01).unwrap();
}

#[test]
fn the_inflow_speed_stays_below_a_tenth_of_c0() {
    // c0 = 6 m/s: speeds up to 0.6 m/s; the domain and (12) allow more.
    let mut s = weir(10.0);
    s.physics.c0 = Some(6.0);
    let l = s.inflow_limits().unwrap();
    assert!((l.q_max - 0.6 * 0.765).abs() < 1e-12, "{}", l.q_max);
    let mut sim = Simulation::new(s).unwrap();
    // 13 rows of Δx = 0.052 m for h_in = 0.7 m: 0.676 m.
    sim.set_inflow(0.40, 0.7).unwrap();
    let m = input_error(sim.set_inflow(0.41, 0.7));
    assert!(m.contains("c0/10 = 0.6") && m.contains("13 rows"), "{m}");
    let m = input_error(sim.set_inflow(0.46, 0.765));
    assert!(m.contains("faster than c0/10"), "{m}");
}

#[test]
fn scenes_without_inflow_refuse_and_check_finiteness_first() {
    let mut sim = Simulation::new(Scene::builtin("tank").unwrap()).unwrap();
    assert!(input_error(sim.set_inflow(0.2, 0.5)).contains("no inflow boundary"));
    assert!(input_error(sim.set_inflow(f64::NAN, 0.5)).contains("finite"));
}
