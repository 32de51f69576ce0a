//! The weir across its operating envelope, coarse versions of
//! `weirsph sweep heads` and `sweep envelope` (docs/VALIDATION.md,
//! "Operating envelope").

use weirsph::envelope::{self, Drive};
use weirsph::rating_curve::{self, W};
use weirsph::scene::{rehbock_head, DischargeLine};
use weirsph::{Scene, Simulation};

/// Mean over t ∈ (t0, t1] of the weir gauge, the inflow and an extra line.
fn means(sim: &mut Simulation, t0: f64, t1: f64) -> (f64, f64, f64) {
    let (mut q, mut qi, mut ql, mut k) = (0.0, 0.0, 0.0, 0);
    let mut t = t0;
    while t < t1 - 1e-9 {
        t += 0.025;
        sim.advance_to(t).unwrap();
        let o = sim.outputs();
        q += o.weir_discharge;
        qi += o.inflow_discharge;
        ql += o.line_discharges.last().copied().unwrap_or(0.0);
        k += 1;
    }
    let k = k as f64;
    (q / k, qi / k, ql / k)
}

/// At steady state the weir gauge reads the inflow: mean over the last 2 s
/// of a 6 s run within 0.3 % (the bound; measured −0.04 % and
/// +0.25 % at H/Δx 20 and 40 with the normal repulsion). A line starting at
/// the crest — the gauge before — reads 1.1–2.6 % low: it drops the part of
/// each gradual crossing made below the crest. Its reading is asserted too,
/// so the test shows what it guards against.
fn gauge_at(n: f64) {
    let mut s = Scene::builtin("weir").unwrap();
    s.set_h_over_dx(n).unwrap();
    s.discharge_line.push(DischargeLine {
        name: "from_crest".into(),
        x: 1.5,
        z: [0.3, 10.0],
    });
    let mut sim = Simulation::new(s).unwrap();
    sim.advance_to(4.0).unwrap();
    let (q, qi, q_crest) = means(&mut sim, 4.0, 6.0);
    let e = q / qi - 1.0;
    assert!(
        e.abs() < 0.003,
        "H/dx {n}: gauge {q} vs inflow {qi} ({:+.2} %)",
        100.0 * e
    );
    let e_crest = q_crest / qi - 1.0;
    assert!(
        e_crest < -0.008,
        "H/dx {n}: a line from the crest reads {:+.2} %",
        100.0 * e_crest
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

/// One point of the rating curve: h/w = 0.5 at H/Δx 20 settles (judged
/// from the series) and gives Cd within 2 % of (12). `sweep heads`
/// measured −0.6 % there and −0.6 to −3.2 % over h/w 0.5–1 at H/Δx 20;
/// 2 % is 3× the point's error, below the coarse target of 3 %.
#[test]
fn one_point_of_the_rating_curve_settles_near_the_law() {
    let scene = rating_curve::scene_for_head(0.5, 20.0).unwrap();
    let mut sim = Simulation::new(scene).unwrap();
    let (_, a, err) = rating_curve::run_until_settled(&mut sim, 12.0);
    assert!(err.is_none(), "{err:?}");
    assert!(a.settled, "{a}");
    assert!(a.cd_error.abs() < 0.02, "{a}");
    assert!((a.head / (0.5 * W) - 1.0).abs() < 0.03, "{a}");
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
