//! The declared ranges are what the model accepts: the particle budget
//! (estimated before anything is allocated), the inflow limits of the safe
//! API (`Simulation::set_inflow`, shared by the C API and the FMU), and the
//! FMU model's declared min/max (from the default scene) and its run-time
//! checks against the scene in use. Everything coarse (H/Δx = 10).

use std::time::{Duration, Instant};
use weirsph::ffi::model::Model;
use weirsph::ffi::model_description::model_description_xml;
use weirsph::ffi::variables::{Value, VARIABLES};
use weirsph::ffi::{default_scene, default_scene_name};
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
    // With no discharge the reservoir (12) holds stands at the crest: a
    // crest-deep inflow is accepted (from a reservoir at rest there).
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

// ---------------------------------------------------------------- the FMU model

fn idx(name: &str) -> usize {
    VARIABLES.iter().position(|v| v.name == name).unwrap()
}

fn declared(name: &str) -> (f64, f64) {
    let (lo, hi) = VARIABLES[idx(name)].range(&default_scene().unwrap());
    (lo.unwrap(), hi.unwrap())
}

fn model() -> Model {
    let mut m = Model::new(None).unwrap();
    m.set(idx("h_over_dx"), Value::Real(10.0), false).unwrap();
    m.setup(0.0).unwrap();
    m
}

#[test]
fn the_declared_ranges_come_from_the_default_scene() {
    assert_eq!(default_scene_name(), "weir");
    assert_eq!(declared("q_in"), (0.0, 0.68));
    assert_eq!(declared("h_in"), (0.3, 0.765));
    assert_eq!(declared("h_over_dx"), (MIN_H_OVER_DX, 275.0));
    let xml = model_description_xml().unwrap();
    for (name, lo, hi) in [
        ("q_in", "0.0", "0.68"),
        ("h_in", "0.3", "0.765"),
        ("h_over_dx", "2.0", "275.0"),
    ] {
        let at = xml.find(&format!("name=\"{name}\"")).unwrap();
        let var = &xml[at..at + xml[at..].find("</ScalarVariable>").unwrap()];
        assert!(var.contains(&format!("min=\"{lo}\"")), "{var}");
        assert!(var.contains(&format!("max=\"{hi}\"")), "{var}");
        assert!(var.contains("default scene"), "{var}");
        assert!(var.contains("fmi2ExitInitializationMode"), "{var}");
    }
    // Every declared bound passes the default scene's own run-time checks.
    let s = default_scene().unwrap();
    let ((q0, q1), (h0, h1)) = (declared("q_in"), declared("h_in"));
    for (q, h) in [(q0, h1), (q1, h1), (q0, h0)] {
        s.check_inflow(q, h, 0.052).unwrap();
    }
}

#[test]
fn set_refuses_values_outside_the_declared_range_with_name_value_and_range() {
    for name in ["q_in", "h_in", "h_over_dx"] {
        let (lo, hi) = declared(name);
        let mut m = model();
        for x in [lo, hi, lo + 1e-6, hi - 1e-6] {
            m.set(idx(name), Value::Real(x), false)
                .unwrap_or_else(|e| panic!("{name} = {x}: {e}"));
        }
        for x in [lo - 1e-6, hi + 1e-6] {
            let e = m.set(idx(name), Value::Real(x), false).unwrap_err();
            let msg = e.to_string();
            assert!(matches!(e, Error::Input(_)), "{msg}");
            for part in [format!("`{name}`"), format!("{x}"), format!("[{lo}, {hi}]")] {
                assert!(msg.contains(&part), "{msg} lacks {part}");
            }
        }
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let msg = m
                .set(idx(name), Value::Real(x), false)
                .unwrap_err()
                .to_string();
            assert!(msg.contains("finite") && msg.contains(name), "{msg}");
        }
        // The inputs are checked the same way between steps.
        if name != "h_over_dx" {
            let mut m = model();
            m.initialize().unwrap();
            assert!(m.set(idx(name), Value::Real(hi + 1e-6), true).is_err());
            m.set(idx(name), Value::Real(hi - 1e-6), true).unwrap();
        }
    }
    // 0 no longer means "the scene's own": it is outside [2, 275].
    let msg = model()
        .set(idx("h_over_dx"), Value::Real(0.0), false)
        .unwrap_err();
    assert!(msg.to_string().contains("[2, 275]"), "{msg}");
}

#[test]
fn values_that_depend_on_each_other_are_refused_at_initialization() {
    let (_, q_max) = declared("q_in");
    let (_, h_max) = declared("h_in");
    // q_in at its maximum with the default h_in: the reservoir (12) holds
    // for it stands far above the inflow.
    let mut m = model();
    m.set(idx("q_in"), Value::Real(q_max), false).unwrap();
    let msg = m.initialize().unwrap_err().to_string();
    assert!(
        msg.contains("spill back") && msg.contains("raise h_in"),
        "{msg}"
    );
    // Corrected, the same model initializes and steps.
    m.set(idx("h_in"), Value::Real(h_max), false).unwrap();
    m.initialize().unwrap();
    m.do_step(0.0, 0.01).unwrap();
    // A step with inputs the scene refuses changes nothing.
    m.set(idx("h_in"), Value::Real(0.52), true).unwrap();
    let t = m.time();
    assert!(m
        .do_step(t, 0.01)
        .unwrap_err()
        .to_string()
        .contains("spill back"));
    assert_eq!(m.time(), t);
    m.set(idx("q_in"), Value::Real(0.203), true).unwrap();
    m.do_step(t, 0.01).unwrap();
}

#[test]
fn another_scenes_particle_budget_is_checked_at_initialization() {
    // Within the declared maximum (the default scene's 275), beyond the
    // budget of the larger paper domain (finest 252): refused, quickly.
    let mut m = model();
    m.set(idx("scene"), Value::String("weir-paper".into()), false)
        .unwrap();
    m.set(idx("h_over_dx"), Value::Real(260.0), false).unwrap();
    let t = Instant::now();
    match m.initialize() {
        Err(Error::Scene { field, reason }) => {
            assert_eq!(field, "resolution.h_over_dx");
            assert!(
                reason.contains("max_particles") && reason.contains("H/Δx = 252"),
                "{reason}"
            );
        }
        other => panic!("{other:?}"),
    }
    assert!(t.elapsed() < Duration::from_millis(500));
    m.set(idx("h_over_dx"), Value::Real(10.0), false).unwrap();
    m.initialize().unwrap();
    m.do_step(0.0, 0.01).unwrap();
}

#[test]
fn an_inflow_whose_head_spans_too_few_spacings_is_warned_once() {
    // At H/Δx 10 (Δx = 0.052 m) the default q (h = 0.22 m, 4.2 spacings)
    // is under-resolved; at 40 (Δx = 0.013 m, 17 spacings) it is not.
    let low = |m: &mut Model| {
        m.take_warnings()
            .iter()
            .filter(|w| w.contains("under-resolved"))
            .count()
    };
    let mut m = model();
    m.initialize().unwrap();
    assert_eq!(low(&mut m), 1);
    // Still under-resolved at the next inflow: not warned again; dry (q = 0)
    // is no head to resolve; back to a low head, warned again.
    m.set(idx("q_in"), Value::Real(0.19), true).unwrap();
    m.do_step(0.0, 0.01).unwrap();
    assert_eq!(low(&mut m), 0);
    m.set(idx("q_in"), Value::Real(0.0), true).unwrap();
    m.do_step(0.01, 0.01).unwrap();
    assert_eq!(low(&mut m), 0);
    m.set(idx("q_in"), Value::Real(0.19), true).unwrap();
    m.do_step(0.02, 0.01).unwrap();
    assert_eq!(low(&mut m), 1);
    let mut m = Model::new(None).unwrap();
    m.set(idx("h_over_dx"), Value::Real(40.0), false).unwrap();
    m.setup(0.0).unwrap();
    m.initialize().unwrap();
    assert_eq!(low(&mut m), 0);
}
