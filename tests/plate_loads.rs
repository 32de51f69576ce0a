//! Plate loads against hydrostatics: still water of depth H = 0.3 m against
//! a weir plate 0.4 m high (no inflow), at a coarse resolution H/Δx = 15
//! (Δx = 0.02 m), run to t = 1.5 s (about 9 t*, some 25 acoustic
//! crossings of the 1 m reservoir at c0 = 10 sqrt(g H): the start-up
//! pressure waves have decayed).
//!
//! Exact per unit width: F = ρ g H²/2, M = ρ g H³/6 about the plate's foot.
//!
//! Measured 2026-12-17 (release, 2 loaded cores, 6 s): F +0.87 %,
//! M +0.98 %.
//!
//! Tolerance 2 %: what remains at this resolution is the SPH pressure field
//! itself, not the sampling (the corrected interpolation reproduces a
//! linear field exactly, see `src/simulation/plate.rs`, so the one-sided
//! supports at the bed and under the surface add no bias). The free
//! surface is resolved to about Δx/2 (the water level is the top particle
//! plus Δx/2; the top particles' own pressure is ρ g Δx/2 only on
//! average): a level off by δ moves F by 2δ/H and M by 3δ/H, i.e. by
//! 1 % and 1.5 % for δ = Δx/10 at H/Δx = 15. The weakly-compressible EOS
//! adds ≤ 0.3 % (|Δρ/ρ0| ≤ g H/c0² = 1 %). 2 % is the brief's bound and
//! holds these with margin at the measured +0.9 / +1.0 %; a wrong lever
//! arm (e.g. about the crest) or a force off by a factor (e.g. ρ g H²)
//! fails it.

use std::time::Instant;
use weirsph::{Scene, Simulation};

const H: f64 = 0.3;

fn scene() -> Scene {
    let toml = format!(
        r#"
name = "plate-still"
description = "Still water against a weir plate"
[resolution]
reference_depth = {H}
h_over_dx = 15.0
[physics]
g = 9.81
rho0 = 1000.0
[scheme]
hydrostatic_correction = true
[time]
t_end = 1.5
output_interval = 0.1
[domain]
x = [-0.1, 1.3]
z = [-0.1, 0.6]
[[fluid]]
x = [0.0, 1.0]
z = [0.0, {H}]
[[wall]]
x = [-1.0, 2.0]
z = [-1.0, 0.0]
[[wall]]
x = [-1.0, 0.0]
z = [-1.0, 0.55]
[[wall]]
x = [1.0, 1.12]
z = [-1.0, 0.4]
anchor = [1.0, 0.4]
bevel = true
[weir]
crest_x = 1.0
height = 0.4
design_head = 0.1
start = "still"
"#
    );
    Scene::from_toml_str(&toml).unwrap()
}

#[test]
fn still_water_loads_the_plate_hydrostatically() {
    let t0 = Instant::now();
    let mut sim = Simulation::new(scene()).unwrap();
    let (rho, g) = (1000.0, 9.81);
    let f_exact = rho * g * H * H / 2.0;
    let m_exact = rho * g * H.powi(3) / 6.0;
    sim.advance_to(1.5).unwrap();
    let l = sim.plate_loads(16);
    let ef = (l.force - f_exact) / f_exact;
    let em = (l.moment - m_exact) / m_exact;
    eprintln!(
        "H/dx = 15, t = 1.5 s: F = {:.3} N/m (exact {f_exact:.3}, {:+.3} %), \
         M = {:.4} N·m/m (exact {m_exact:.4}, {:+.3} %), run {:.1} s",
        l.force,
        ef * 100.0,
        l.moment,
        em * 100.0,
        t0.elapsed().as_secs_f64()
    );
    assert!(ef.abs() < 0.02, "force error {ef}");
    assert!(em.abs() < 0.02, "moment error {em}");
    // The face pressure: 16 midpoints from the bed to the crest, falling
    // with height, hydrostatic within 2 % of ρ g H where wet, 0 above.
    assert_eq!(l.p_face.len(), 16);
    assert!(l.p_face.windows(2).all(|p| p[1] <= p[0]), "{:?}", l.p_face);
    for (z, p) in l.z_face.iter().zip(&l.p_face) {
        let exact = (rho * g * (H - z)).max(0.0);
        assert!(
            (p - exact).abs() < 0.02 * rho * g * H + 1e-9,
            "p({z}) = {p}, hydrostatic {exact}"
        );
        if *z > H + 0.02 {
            assert_eq!(*p, 0.0, "dry face at z = {z}");
        }
    }
    // The force is the integral of the face pressure (midpoint rule over
    // 16 points: within the rule's error at the kink at the surface).
    let dz = 0.4 / 16.0;
    let f16: f64 = l.p_face.iter().sum::<f64>() * dz;
    assert!(
        (f16 - l.force).abs() < 0.02 * f_exact,
        "{f16} vs {}",
        l.force
    );
    // The surface stations see the still level H (within Δx/2).
    let xs = sim.surface_stations(8);
    assert_eq!(xs.len(), 8);
    assert!(xs.windows(2).all(|x| x[1] > x[0]));
    for z in sim.surface_levels(&xs) {
        assert!((z - H).abs() <= 0.011, "level {z}");
    }
}

#[test]
fn a_scene_without_a_weir_has_no_plate_loads() {
    let mut s = Scene::builtin("tank").unwrap();
    s.set_h_over_dx(10.0).unwrap();
    let sim = Simulation::new(s).unwrap();
    let l = sim.plate_loads(4);
    assert_eq!((l.force, l.moment), (0.0, 0.0));
    assert_eq!(l.p_face, vec![0.0; 4]);
    let xs = sim.surface_stations(3);
    for (x, e) in xs.iter().zip([-0.1, 0.5, 1.1]) {
        assert!((x - e).abs() < 1e-12, "{xs:?}");
    }
}
