//! The paper's reported numbers (Mahdavi 2018, Table 1 and §5), copied into
//! the crate so that tests and validation need no outside file.

/// Case A, hydrostatic tank: H/Δx of Table 1.
pub const TANK_H_OVER_DX: [f64; 4] = [20.0, 30.0, 40.0, 60.0];
/// Case A: fluid particles at each resolution.
pub const TANK_FLUID_PARTICLES: [usize; 4] = [800, 1800, 3200, 7200];
/// Case A: relative potential-energy drift [E(100) − E(0)]/E(0) with Π.
pub const TANK_EPOT_DRIFT: [f64; 4] = [-0.001258, -0.001131, -0.0011, -0.0009062];

/// The paper's drift at H/Δx = `n`, if Table 1 has it.
pub fn tank_drift(n: f64) -> Option<f64> {
    TANK_H_OVER_DX
        .iter()
        .position(|&h| (h - n).abs() < 1e-9)
        .map(|k| TANK_EPOT_DRIFT[k])
}

/// Case B, draining reservoir: tank length L, weir height w̄, initial head δ (m).
pub const DRAIN_L: f64 = 1.0;
/// Case B: weir height (m).
pub const DRAIN_W: f64 = 0.4;
/// Case B: initial head δ (m).
pub const DRAIN_DELTA: f64 = 0.1;
/// Case B: the paper's tabulated analytic solution, h/δ …
pub const DRAIN_HEAD_RATIO: [f64; 9] = [1.0, 0.8, 0.6, 0.5, 0.4, 0.3, 0.2, 0.15, 0.1];
/// … reached at these times (s).
pub const DRAIN_TIME_S: [f64; 9] = [0.0, 0.403, 0.996, 1.421, 1.998, 2.847, 4.274, 5.481, 7.507];

/// Γ(θ) of (14).
pub fn drain_gamma(theta: f64, l: f64, w: f64, g: f64) -> f64 {
    let a = 0.075 / (0.611 * w);
    3.0 * l / (0.611 * (2.0 * g).sqrt())
        * (1.0 / theta.sqrt() + a.sqrt() * (a * theta).sqrt().atan())
}

/// The analytic head h(t) of (13) for the draining reservoir (bisection).
pub fn drain_head(t: f64, l: f64, w: f64, delta: f64, g: f64) -> f64 {
    if t <= 0.0 {
        return delta;
    }
    let target = t + drain_gamma(delta, l, w, g);
    let (mut lo, mut hi) = (1e-9 * delta, delta);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if drain_gamma(mid, l, w, g) > target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Case D: weir height, head, discharge, position (m, m, m²/s, m).
#[cfg(test)]
pub const WEIR_W: f64 = 0.3;
/// Case D: head h̄0 (m).
#[cfg(test)]
pub const WEIR_H0: f64 = 0.22;
/// Case D: inflow discharge (m²/s).
pub const WEIR_Q: f64 = 0.203;
/// Case D: upstream level far from the weir (m).
pub const WEIR_LEVEL: f64 = 0.52;
/// Lodomez et al. (2014) upper nappe Z(X), highest power first, valid −1 < X < 2.
pub const LODOMEZ_UPPER: [f64; 4] = [-0.0455, -0.2269, -0.2217, 0.8729];
/// Lodomez et al. (2014) lower nappe Z(X), valid 0 < X < 1.5.
pub const LODOMEZ_LOWER: [f64; 5] = [-0.2871, 1.1018, -1.9044, 0.8773, 0.0217];

/// Evaluates a polynomial given highest power first.
pub fn poly(c: &[f64], x: f64) -> f64 {
    c.iter().fold(0.0, |acc, &k| acc * x + k)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn analytic_drain_matches_the_papers_table() {
        for (r, t) in DRAIN_HEAD_RATIO.iter().zip(DRAIN_TIME_S) {
            let h = drain_head(t, DRAIN_L, DRAIN_W, DRAIN_DELTA, 9.81);
            assert!(
                (h / DRAIN_DELTA - r).abs() < 2e-3,
                "t = {t}: {} vs {r}",
                h / DRAIN_DELTA
            );
        }
    }

    #[test]
    fn discharge_law_gives_the_papers_inflow() {
        let q = weirsph::scene::rehbock_discharge(9.81, WEIR_W, WEIR_H0);
        assert!((q - WEIR_Q).abs() < 5e-4, "{q}");
        let h = weirsph::scene::rehbock_head(9.81, WEIR_W, q);
        assert!((h - WEIR_H0).abs() < 1e-9);
    }
}
