//! The weir across its operating envelope, coarse versions of
//! `weirsph sweep heads` and `sweep envelope` (docs/VALIDATION.md,
//! "Operating envelope").

use crate::studies::envelope::{self, Drive};
use crate::studies::rating_curve::{self, W};
use weirsph::scene::{rehbock_head, DischargeLine};
use weirsph::sph::particles::Kind;
use weirsph::{Scene, Simulation};

/// Volume per unit width stored between the inflow threshold and the weir
/// line, each particle's cell counted by the fraction of it between them,
/// as the gauges count crossings (`gauges::crossings`).
fn stored_upstream(sim: &Simulation, x_in: f64, crest: f64) -> f64 {
    let p = sim.particles();
    let dx = sim.dx();
    let past = |x: f64, line: f64| ((x - line) / dx + 0.5).clamp(0.0, 1.0);
    (0..p.len())
        .filter(|&i| matches!(p.kind[i], Kind::Fluid | Kind::Inflow))
        .map(|i| p.mass[i] / 1000.0 * (past(p.x[i], x_in) - past(p.x[i], crest)))
        .sum()
}

/// The weir gauge over the last 2 s of a 6 s run of the default scene.
///
/// 1. Volume balance, exact: what entered minus what the gauge counted
///    over the plate equals the change of the water stored between them,
///    to 1e-6 of the volume passed. A gauge that misses part of the flux
///    fails it: the line from the crest (the gauge before), counted in the
///    same run, is off by more than 0.8 % of the volume passed.
/// 2. Steady state: the gauge's mean discharge is the inflow's within
///    0.3 % once the storage change is taken out (that is 1. again, as a
///    rate), and within 1 % raw. The raw 2 s mean carries the
///    reservoir's sloshing (period about 1 s; 1 s means scatter by ±0.7 %),
///    and its phase at 4 s follows the run's last bits: the same run with
///    its pair sums added in three orders (the code of 2026-12-17 evening,
///    its lists kept for several steps, and the same lists rebuilt every
///    step) read +0.28 %, +0.54 % and −0.51 % at H/Δx 20 (+0.17 % and
///    +0.54 % at 40), the line from the crest −2.34 % and −1.40 %.
fn gauge_at(n: f64) {
    let mut s = Scene::builtin("weir").unwrap();
    s.set_h_over_dx(n).unwrap();
    s.discharge_line.push(DischargeLine {
        name: "from_crest".into(),
        x: 1.5,
        z: [0.3, 10.0],
    });
    let x_in = s.inflow.as_ref().unwrap().x;
    let mut sim = Simulation::new(s).unwrap();
    sim.advance_to(4.0).unwrap();
    let (in0, _, l0) = sim.cumulative_volumes();
    let st0 = stored_upstream(&sim, x_in, 1.5);
    sim.advance_to(6.0).unwrap();
    let (in1, _, l1) = sim.cumulative_volumes();
    let st1 = stored_upstream(&sim, x_in, 1.5);
    let (v_in, v_weir, v_crest) = (in1 - in0, l1[0] - l0[0], l1[1] - l0[1]);
    let ds = st1 - st0;
    let balance = (v_in - v_weir - ds) / v_in;
    assert!(
        balance.abs() < 1e-6,
        "H/dx {n}: in {v_in}, weir {v_weir}, stored {ds}: {balance:e}"
    );
    let crest_balance = (v_in - v_crest - ds) / v_in;
    assert!(
        crest_balance > 0.008,
        "H/dx {n}: the crest line misses {:+.2} %",
        100.0 * crest_balance
    );
    let q_steady = (v_in - ds) / 2.0;
    assert!((v_weir / 2.0 / q_steady - 1.0).abs() < 0.003, "H/dx {n}");
    let raw = v_weir / v_in - 1.0;
    assert!(
        raw.abs() < 0.01,
        "H/dx {n}: gauge {:+.2} % off the inflow over 4–6 s",
        100.0 * raw
    );
}

#[test]
fn the_weir_gauge_reads_the_inflow_at_steady_state_at_h_over_dx_20() {
    gauge_at(20.0);
}

#[test]
fn the_weir_gauge_reads_the_inflow_at_steady_state_at_h_over_dx_40() {
    gauge_at(40.0);
}

/// One point of the rating curve: h/w = 1 (a head well away from the
/// paper's 0.73) at H/Δx 20 settles (judged from the series) and gives Cd
/// within 3 % of (12), the coarse target. `sweep heads` measured −1.1 %
/// there (settled at 5.5 s) and 0.8–2.1 % over h/w 0.33–1 at H/Δx 20; with
/// the outflow 1.75 h past the plate instead of 5 h it was −4.2 %.
#[test]
fn one_point_of_the_rating_curve_settles_near_the_law() {
    let scene = rating_curve::scene_for_head(1.0, 20.0).unwrap();
    let mut sim = Simulation::new(scene).unwrap();
    let (_, a, err) = rating_curve::run_until_settled(&mut sim, 12.0);
    assert!(err.is_none(), "{err:?}");
    assert!(a.settled, "{a}");
    assert!(a.cd_error.abs() < 0.03, "{a}");
    assert!((a.head / W - 1.0).abs() < 0.03, "{a}");
}

/// The weir runs dry and the nappe re-forms: q from 0.2 m²/s to 0 and back
/// (h_in following by (12)) at H/Δx 15, 25 s, through `set_inflow` as an
/// FMU master drives it. No stop; when dry the head falls to within Δx of
/// 0; after re-wetting it returns to (12)'s head within 6 %.
#[test]
fn the_weir_runs_dry_and_rewets() {
    let h = rehbock_head(9.81, W, 0.2) / W;
    let n = 15.0;
    let r = envelope::run_one(Drive::DryRewet, h, h, n, 25.0, None).unwrap();
    assert!(r.failure.is_none(), "{:?}", r.failure);
    let dx = (W + h * W) / n;
    assert!(
        r.head_range[0] < dx,
        "lowest head {} (dx {dx})",
        r.head_range[0]
    );
    let [end, law] = r.head_end;
    assert!((end / law - 1.0).abs() < 0.06, "head {end} vs (12) {law}");
}
