//! Coarse weir cases (D and B) with bounds justified from the full runs.
//!
//! Case D at H/Δx = 20 (validate weir, paper domain, CFL 1.2, 2026-12-15,
//! mixed-precision pair loop): level +0.47 %, Cd from the computed head
//! −3.6 % against (12), upper nappe 0.054 h0; the trimmed default domain is
//! within 0.15 % of it in head and 0.02 % in discharge (sweep domain). The
//! CI version runs the default scene at H/Δx = 20 to 2.5 s (means over
//! 2.0–2.5 s: head +1.7 %, Cd −4.4 %, upper nappe 0.030 h0, the flow still
//! settling; with the double-precision loop +1.4 %, −4.1 %, 0.046 h0); the
//! bounds are about twice the full run's errors.

use crate::studies::reference::{WEIR_H0, WEIR_W};
use weirsph::{scene::rehbock_head, Scene, Simulation};

fn weir(n: f64) -> Simulation {
    let mut s = Scene::builtin("weir").unwrap();
    s.set_h_over_dx(n).unwrap();
    Simulation::new(s).unwrap()
}

fn mean_head(sim: &mut Simulation, t0: f64, t1: f64) -> (f64, f64) {
    let (mut h, mut q, mut k) = (0.0, 0.0, 0);
    let mut t = t0;
    while t < t1 - 1e-9 {
        t += 0.05;
        sim.advance_to(t).unwrap();
        let o = sim.outputs();
        h += o.weir_head;
        q += o.weir_discharge;
        k += 1;
    }
    (h / k as f64, q / k as f64)
}

#[test]
fn coarse_weir_head_discharge_and_ledger() {
    let mut sim = weir(20.0);
    sim.advance_to(2.0).unwrap();
    let (head, q) = mean_head(&mut sim, 2.0, 2.5);
    let o = sim.outputs();
    let l = sim.ledger();
    assert_eq!(l.created - l.removed, l.stored, "{l:?}");
    assert!(
        (o.inflow_discharge - 0.203).abs() < 0.01 * 0.203,
        "inflow {}",
        o.inflow_discharge
    );
    assert!((head - WEIR_H0).abs() < 0.06 * WEIR_H0, "head {head}");
    let cd = q / (2.0 / 3.0 * (2.0f64 * 9.81).sqrt() * head.powf(1.5));
    let cd_law = 0.611 + 0.075 * head / 0.3;
    assert!((cd - cd_law).abs() < 0.08 * cd_law, "Cd {cd} vs {cd_law}");
    let ((upper, nu), _, _) =
        crate::studies::validate::weir::nappe_errors(&mut sim, 1.5, WEIR_W, WEIR_H0);
    assert!(
        nu > 5 && upper < 0.08,
        "upper nappe error {upper} over {nu} columns"
    );
}

#[test]
fn inflow_step_raises_the_head_towards_the_discharge_law() {
    let mut sim = weir(14.0);
    sim.advance_to(1.5).unwrap();
    let (h_before, _) = mean_head(&mut sim, 1.5, 2.0);
    let q_new = 0.3;
    sim.set_inflow(q_new, 0.6).unwrap();
    let target = rehbock_head(9.81, 0.3, q_new);
    sim.advance_to(4.0).unwrap();
    let (h_after, _) = mean_head(&mut sim, 4.0, 4.5);
    assert!(target > h_before + 0.03);
    assert!(
        h_after > h_before + 0.5 * (target - h_before),
        "head {h_before} -> {h_after}, target {target}"
    );
    assert!(h_after < target * 1.1, "overshoot {h_after} vs {target}");
    assert!(sim.set_inflow(f64::NAN, 0.5).is_err() && sim.set_inflow(0.2, -1.0).is_err());
    let l = sim.ledger();
    assert_eq!(l.created - l.removed, l.stored);
}

#[test]
fn coarse_drain_follows_the_analytic_head_and_stalls_without_correction() {
    let run = |corr: bool| {
        let mut s = Scene::builtin("drain").unwrap();
        s.set_h_over_dx(16.0).unwrap();
        s.scheme.hydrostatic_correction = corr;
        let mut sim = Simulation::new(s).unwrap();
        let mut worst: f64 = 0.0;
        for k in 1..=30 {
            let t = 0.1 * k as f64;
            sim.advance_to(t).unwrap();
            let h = sim.outputs().weir_head.max(0.0);
            let ha = crate::studies::reference::drain_head(t, 1.0, 0.4, 0.1, 9.81);
            worst = worst.max((h - ha).abs() / 0.1);
        }
        (worst, sim.outputs().weir_head / 0.1)
    };
    // Centre-line reading from the discharge-law start: the sweep over
    // 7.5 s gives 0.16 δ at H/Δx = 15 and 0.18 at 20 (0.067 at 40, 0.055 at
    // 80; the double-precision loop gave 0.19 and 0.14 at 15 and 20: the
    // maximum falls in the start's sloshing, whose phase a coarse run
    // carries); this run (H/Δx = 16, to 3 s) gives 0.128.
    let (err, end) = run(true);
    assert!(err < 0.2, "max |h - h_an| / delta = {err}");
    let (_, end_no) = run(false);
    assert!(
        end_no > end + 0.1,
        "without Pi h/delta = {end_no}, with {end}"
    );
}

/// With κ = 3 and the lattice offset ½ the fourth dummy layer lies 3.5 Δx
/// inside the face, beyond the support of every fluid particle (at least
/// 0.5 Δx outside): dropping it must change no bit of the fluid's state
/// (the trimmed default scene relies on this).
#[test]
fn a_fourth_wall_layer_changes_nothing() {
    let run = |layers: usize| {
        let mut s = Scene::builtin("weir-paper").unwrap();
        s.set_h_over_dx(10.0).unwrap();
        s.scheme.wall_layers = layers;
        let mut sim = Simulation::new(s).unwrap();
        sim.advance_to(0.3).unwrap();
        let p = sim.particles();
        let mut fluid: Vec<(u64, u64, u64)> = (0..p.len())
            .filter(|&i| p.kind[i] == weirsph::sph::particles::Kind::Fluid)
            .map(|i| (p.id[i], p.x[i].to_bits(), p.z[i].to_bits()))
            .collect();
        // Ids count the wall particles first, so compare in id order.
        fluid.sort();
        let state: Vec<(u64, u64)> = fluid.into_iter().map(|(_, x, z)| (x, z)).collect();
        (state, p.len())
    };
    let (f3, n3) = run(3);
    let (f4, n4) = run(4);
    assert!(n4 > n3, "four layers have more particles: {n4} vs {n3}");
    assert!(f3.len() > 100);
    assert_eq!(f3.len(), f4.len());
    let first_diff = f3.iter().zip(&f4).position(|(a, b)| a != b);
    assert_eq!(first_diff, None, "fluid states differ");
}
