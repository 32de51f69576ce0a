//! Coarse still-tank runs (case A) with bounds justified from the full runs.
//!
//! H/Δx = 16 to t* = 20 (about 8 s on 2 cores). Measured on 2026-12-14:
//! with Π, drift −6.4e-4 and final max speed 7e-4 m/s; without Π, drift
//! +2.0e-2 and max speed 0.037 m/s. Bounds: with Π the drift must stay
//! within the paper's coarsest value (|−0.001258|, Table 1 at H/Δx = 20),
//! speeds below 1 % of sqrt(g H) and density within 1 % (METHOD.md); without
//! Π the tank must swell: drift positive and at least ten times larger.

use weirsph::{Scene, Simulation};

fn run(correction: bool) -> (f64, f64, f64) {
    let mut s = Scene::builtin("tank").unwrap();
    s.set_h_over_dx(16.0).unwrap();
    let t_end = 20.0 * s.t_scale();
    s.scheme.hydrostatic_correction = correction;
    let mut sim = Simulation::new(s).unwrap();
    let d0 = sim.diagnostics();
    let mut max_dev: f64 = d0.max_density_variation;
    for k in 1..=10 {
        sim.advance_to(t_end * k as f64 / 10.0).unwrap();
        max_dev = max_dev.max(sim.diagnostics().max_density_variation);
    }
    let d = sim.diagnostics();
    ((d.e_pot - d0.e_pot) / d0.e_pot, d.max_speed, max_dev)
}

#[test]
fn still_tank_keeps_its_energy_with_the_correction_and_swells_without() {
    let g_h: f64 = 9.81 * 0.5;
    let (drift, speed, dev) = run(true);
    assert!(drift.abs() <= 0.001258, "drift with correction {drift}");
    assert!(speed < 0.01 * g_h.sqrt(), "max speed {speed}");
    assert!(dev < 0.01, "density variation {dev}");
    let (drift_no, speed_no, _) = run(false);
    assert!(
        drift_no > 0.0 && drift_no > 10.0 * drift.abs(),
        "without correction {drift_no} vs {drift}"
    );
    assert!(speed_no > speed, "{speed_no} vs {speed}");
}
