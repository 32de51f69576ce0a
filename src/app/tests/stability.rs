//! Runs pushed past the method's limits stop with the solver's own error
//! (time and cause), never a panic or NaN outputs.

use weirsph::{Error, Instability, Scene, Simulation};

fn tank(n: f64) -> Scene {
    let mut s = Scene::builtin("tank").unwrap();
    s.set_h_over_dx(n).unwrap();
    s
}

fn assert_stops(mut s: Scene, t_end: f64, class: FailureClass) {
    s.set_t_end(t_end).unwrap();
    let mut sim = Simulation::new(s).unwrap();
    match sim.advance_to(t_end) {
        Err(Error::Unstable { t, cause }) => {
            assert!(t > 0.0 && t < t_end, "t = {t}");
            assert_eq!(FailureClass::of(&cause), class, "cause: {cause}");
        }
        other => panic!("expected the solver to stop, got {other:?}"),
    }
    let o = sim.outputs();
    let d = sim.diagnostics();
    for v in [
        o.weir_head,
        o.weir_discharge,
        o.upstream_level,
        o.outflow_discharge,
        d.e_pot,
        d.e_kin,
        d.max_speed,
        d.max_density_variation,
    ]
    .into_iter()
    .chain(o.probes.iter().copied())
    {
        assert!(
            v.is_finite(),
            "non-finite output after the stop: {o:?} {d:?}"
        );
    }
}

#[test]
fn cfl_beyond_the_rk4_limit_stops_with_a_density_error() {
    // Measured: the tank at H/Δx = 10 stops within 0.1 s for CFL ≥ 1.5.
    let mut s = tank(10.0);
    s.scheme.cfl = 3.0;
    assert_stops(s, 1.0, FailureClass::DensityBound);
}

#[test]
fn too_small_a_sound_speed_is_rejected_up_front() {
    // c0 = 3 m/s, far below the 10× max-speed rule: the still column is
    // already compressed beyond the bound (ρ0 g H / B ≈ 3.8).
    let mut s = tank(10.0);
    s.physics.c0 = Some(3.0);
    match Simulation::new(s) {
        Err(Error::Scene { field, reason }) => {
            assert_eq!(field, "physics.c0");
            assert!(reason.contains("too small"), "{reason}");
        }
        other => panic!("expected a scene error, got {:?}", other.err()),
    }
}

#[test]
fn a_well_posed_run_does_not_trip_the_detector() {
    let mut s = tank(10.0);
    s.set_t_end(1.0).unwrap();
    let mut sim = Simulation::new(s).unwrap();
    sim.advance_to(1.0).unwrap();
    assert!(sim.diagnostics().max_density_variation < 0.01);
}

use crate::studies::stability::classify::{FailureClass, Inaccuracy};
use crate::studies::stability::runs::{run_one, simulate};
use crate::studies::stability::{
    self, classify, Baseline, Case, Factor, Metrics, Outcome, Tolerances, Variant,
};

fn coarse(h_over_dx: f64, t_end: f64) -> Baseline {
    Baseline {
        h_over_dx,
        t_end,
        sample_interval: 0.05,
        window: 0.0,
    }
}

fn tol() -> Tolerances {
    Tolerances::from_tank_baseline(1e-3)
}

#[test]
fn a_run_past_the_limit_is_classified_as_the_solvers_failure_with_finite_metrics() {
    let v = Variant {
        case: Case::Tank,
        factor: Factor::Cfl,
        value: 3.0,
    };
    let r = run_one(&v, &coarse(10.0, 1.0), &tol(), 1);
    assert_eq!(
        r.outcome,
        Outcome::Failed(FailureClass::DensityBound),
        "{r:?}"
    );
    let t = r.stop_t.expect("a stop time");
    assert!(t > 0.0 && t < 0.1, "stopped at {t}");
    let cause = r.cause.as_deref().unwrap_or("");
    assert!(
        cause.contains("density deviation") && cause.contains("exceeds the bound"),
        "{cause}"
    );
    assert!(r.steps > 0 && r.steps < 50, "{} steps", r.steps);
    assert!(r.metrics.e_pot_drift.is_finite() && r.metrics.max_density_variation.is_finite());
    assert!(r.metrics.max_density_variation < 1.0, "{:?}", r.metrics);
}

#[test]
fn without_density_diffusion_the_tank_is_noisier() {
    // Measured (tank, H/Δx = 10, 1.5 s, second-half mean of the RMS
    // deviation of p(ρ) from ρ0 g (H − z), in ρ0 g H): 0.0054 with the
    // diffusion, 0.0083 without.
    let noise = |on: f64| {
        let v = Variant {
            case: Case::Tank,
            factor: Factor::DensityDiffusion,
            value: on,
        };
        let b = coarse(10.0, 1.5);
        let s = stability::scene_for(&v, &b).unwrap();
        let tr = simulate(Case::Tank, s, &b, 1).unwrap();
        assert!(tr.stop.is_none() && tr.non_finite.is_none(), "{tr:?}");
        tr.metrics.pressure_noise
    };
    let (with, without) = (noise(1.0), noise(0.0));
    assert!(with > 0.0 && with < 0.007, "with diffusion: {with}");
    assert!(
        without > 1.3 * with,
        "without {without} against with {with}"
    );
}

#[test]
fn the_stop_cause_maps_to_its_class() {
    let at = [0.1, 0.2];
    let cases = [
        (
            Instability::DensityBound {
                deviation: 0.25,
                bound: 0.1,
                at,
            },
            FailureClass::DensityBound,
            "density deviation 25.0 % at (0.1000, 0.2000) exceeds the bound 10.0 %",
        ),
        (
            Instability::WallPenetration { at },
            FailureClass::WallPenetration,
            "a fluid particle penetrated a wall at (0.1000, 0.2000)",
        ),
        (
            Instability::LeftDomain { at },
            FailureClass::LeftDomain,
            "a fluid particle left the domain at (0.1000, 0.2000)",
        ),
        (
            Instability::NonFiniteState { particle: Some(17) },
            FailureClass::NonFinite,
            "non-finite state of particle 17",
        ),
        (
            Instability::NonFiniteState { particle: None },
            FailureClass::NonFinite,
            "non-finite outflow particle",
        ),
        (
            Instability::TimeStep { dt: f64::NAN },
            FailureClass::NonFinite,
            "time step is NaN",
        ),
        (
            Instability::Clustered {
                at,
                max_neighbours: 96,
            },
            FailureClass::Clustered,
            "particles clustered at (0.1000, 0.2000): more than 96 neighbours",
        ),
    ];
    for (cause, class, text) in &cases {
        assert_eq!(FailureClass::of(cause), *class, "{cause}");
        assert_eq!(cause.to_string(), *text);
    }
    let m = Metrics::default();
    let t = tol();
    let stop = Error::Unstable {
        t: 0.5,
        cause: cases[1].0.clone(),
    };
    assert_eq!(
        classify(Case::Weir, Some(&stop), &m, &t),
        Outcome::Failed(FailureClass::WallPenetration)
    );
    assert_eq!(
        classify(
            Case::Tank,
            Some(&Error::Scene {
                field: "physics.c0".into(),
                reason: "too small".into()
            }),
            &m,
            &t
        ),
        Outcome::Rejected
    );
    assert!(matches!(
        classify(Case::Tank, Some(&Error::Io("x".into())), &m, &t),
        Outcome::Bug(_)
    ));
}

#[test]
fn stable_runs_are_classified_by_their_metrics() {
    let t = Tolerances::from_tank_baseline(-7e-4); // tank drift tolerance 1.4e-3
    let tank = |drift: f64, dens: f64, init: f64| Metrics {
        e_pot_drift: drift,
        max_density_variation: dens,
        initial_density_variation: init,
        ..Metrics::default()
    };
    let c = |m: Metrics| classify(Case::Tank, None, &m, &t);
    assert_eq!(c(tank(-7e-4, 0.005, 0.005)), Outcome::Accurate);
    assert_eq!(
        c(tank(0.03, 0.005, 0.005)),
        Outcome::Inaccurate(Inaccuracy::Swelling)
    );
    assert_eq!(
        c(tank(-0.01, 0.005, 0.005)),
        Outcome::Inaccurate(Inaccuracy::Sinking)
    );
    assert_eq!(
        c(tank(-7e-4, 0.02, 0.005)),
        Outcome::Inaccurate(Inaccuracy::PressureNoise)
    );
    assert_eq!(
        c(tank(-0.01, 0.05, 0.019)),
        Outcome::Inaccurate(Inaccuracy::Compressible)
    );
    // A metric that is NaN never counts as accurate.
    assert_eq!(
        c(tank(f64::NAN, 0.005, 0.005)),
        Outcome::Inaccurate(Inaccuracy::Sinking)
    );
    let weir = |cd: f64, level: f64| Metrics {
        cd_error: cd,
        level_error: level,
        max_density_variation: 0.036,
        initial_density_variation: 0.005,
        ..Metrics::default()
    };
    let w = |m: Metrics| classify(Case::Weir, None, &m, &t);
    assert_eq!(w(weir(-0.012, 0.003)), Outcome::Accurate);
    assert_eq!(
        w(weir(-0.11, 0.019)),
        Outcome::Inaccurate(Inaccuracy::Discharge)
    );
    assert_eq!(w(weir(0.01, -0.03)), Outcome::Inaccurate(Inaccuracy::Level));
}

#[test]
fn a_sound_speed_below_the_still_columns_compression_is_rejected_up_front() {
    let v = Variant {
        case: Case::Weir,
        factor: Factor::C0Factor,
        value: 0.8,
    };
    let r = run_one(&v, &stability::baseline(Case::Weir, true), &tol(), 1);
    assert_eq!(r.outcome, Outcome::Rejected);
    assert_eq!(r.steps, 0);
    assert!(
        (r.c0 - 0.8 * (2.0f64 * 9.81 * 0.52).sqrt()).abs() < 1e-9,
        "c0 = {}",
        r.c0
    );
    assert!(
        r.cause.as_deref().unwrap_or("").contains("physics.c0"),
        "{:?}",
        r.cause
    );
}

#[test]
fn the_matrix_varies_one_factor_at_a_time_over_at_least_20_runs() {
    let m = stability::matrix();
    assert!(m.len() >= 20, "{} runs", m.len());
    for case in [Case::Tank, Case::Weir] {
        assert_eq!(
            m.iter()
                .filter(|v| v.case == case && v.factor == Factor::Baseline)
                .count(),
            1
        );
        let cfl: Vec<f64> = m
            .iter()
            .filter(|v| v.case == case && v.factor == Factor::Cfl)
            .map(|v| v.value)
            .collect();
        assert!(cfl.contains(&0.25) && cfl.contains(&3.0), "{cfl:?}");
    }
    let b = stability::baseline(Case::Tank, false);
    let s = stability::scene_for(&m[0], &b).unwrap();
    assert_eq!(
        (
            s.scheme.cfl,
            s.physics.c0_factor,
            s.scheme.hydrostatic_correction
        ),
        (0.8, 10.0, true)
    );
    assert_eq!(s.h_over_dx(), Some(15.0));
}
