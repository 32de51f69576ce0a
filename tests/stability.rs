//! Runs pushed past the method's limits stop with the solver's own error
//! (time and cause), never a panic or NaN outputs.

use weirsph::{Error, Scene, Simulation};

fn tank(n: f64) -> Scene {
    let mut s = Scene::builtin("tank").unwrap();
    s.set_h_over_dx(n).unwrap();
    s
}

fn assert_stops(mut s: Scene, t_end: f64, cause_part: &str) {
    s.set_t_end(t_end).unwrap();
    let mut sim = Simulation::new(s).unwrap();
    match sim.advance_to(t_end) {
        Err(Error::Unstable { t, cause }) => {
            assert!(t > 0.0 && t < t_end, "t = {t}");
            assert!(cause.contains(cause_part), "cause: {cause}");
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
    assert_stops(s, 1.0, "density deviation");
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
