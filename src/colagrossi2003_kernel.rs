//! Modified Gaussian kernel with compact support (Colagrossi & Landrini 2003),
//! equations (5)–(6) of the paper.
//!
//! `W(r) = φ [exp(-(r/d)²) - exp(-κ²)]` for `r ≤ κ d`, zero beyond, with
//! `φ = 1 / (π d² (1 - (1 + κ²) exp(-κ²)))` so that `∫ W dA = 1` in 2-D.
//! The gradient needs no square root: `∇_i W_ij = -(2φ/d²) exp(-r²/d²) x_ij`.

/// The kernel for one smoothing length `d` and support factor `κ`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kernel {
    /// Smoothing length d (the initial particle spacing Δx).
    pub d: f64,
    /// Support factor κ (support radius κ d).
    pub kappa: f64,
    /// Normalisation φ of (6).
    pub phi: f64,
    /// exp(-κ²), the offset that makes W vanish at the support edge.
    pub tail: f64,
    /// 1/d².
    pub inv_d2: f64,
    /// (κ d)², squared support radius.
    pub support2: f64,
}

impl Kernel {
    /// Builds the kernel for smoothing length `d` and support factor `kappa`.
    pub fn new(d: f64, kappa: f64) -> Kernel {
        let tail = (-kappa * kappa).exp();
        let phi = 1.0 / (std::f64::consts::PI * d * d * (1.0 - (1.0 + kappa * kappa) * tail));
        Kernel {
            d,
            kappa,
            phi,
            tail,
            inv_d2: 1.0 / (d * d),
            support2: kappa * kappa * d * d,
        }
    }

    /// Support radius κ d.
    #[inline]
    pub fn support(&self) -> f64 {
        self.kappa * self.d
    }

    /// W for a squared distance `r2` (zero outside the support).
    #[inline(always)]
    pub fn w(&self, r2: f64) -> f64 {
        if r2 >= self.support2 {
            0.0
        } else {
            self.phi * ((-r2 * self.inv_d2).exp() - self.tail)
        }
    }

    /// The factor `F` with `∇_i W_ij = F x_ij` (F ≤ 0), for `r2` inside the support.
    #[inline(always)]
    pub fn grad_factor(&self, r2: f64) -> f64 {
        -2.0 * self.phi * self.inv_d2 * (-r2 * self.inv_d2).exp()
    }

    /// Both W and the gradient factor from one exponential (inside the support).
    #[inline(always)]
    pub fn w_and_grad_factor(&self, r2: f64) -> (f64, f64) {
        let e = (-r2 * self.inv_d2).exp();
        (
            self.phi * (e - self.tail),
            -2.0 * self.phi * self.inv_d2 * e,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phi_matches_paper_value() {
        let k = Kernel::new(0.01, 3.0);
        // METHOD.md (6): φ d² ≈ 0.318703 for κ = 3.
        assert!(
            (k.phi * k.d * k.d - 0.318703).abs() < 1e-6,
            "{}",
            k.phi * k.d * k.d
        );
    }

    #[test]
    fn lattice_sum_is_one_and_gradient_sums_vanish() {
        let dx = 0.02;
        let k = Kernel::new(dx, 3.0);
        let (mut s, mut gx, mut gz, mut m2) = (0.0, 0.0, 0.0, 0.0);
        for i in -5..=5 {
            for j in -5..=5 {
                let (x, z) = (i as f64 * dx, j as f64 * dx);
                let r2 = x * x + z * z;
                s += k.w(r2) * dx * dx;
                if r2 < k.support2 && r2 > 0.0 {
                    let f = k.grad_factor(r2);
                    // x_ij = x_i - x_j with x_i = 0.
                    gx += f * (-x) * dx * dx;
                    gz += f * (-z) * dx * dx;
                    // Σ V_j x_ji ⊗ ∇_i W_ij ≈ identity (xx component).
                    m2 += f * (-x) * x * dx * dx;
                }
            }
        }
        assert!((s - 1.0).abs() < 2e-3, "lattice sum {s}");
        assert!(gx.abs() < 1e-9 && gz.abs() < 1e-9);
        assert!((m2 - 1.0).abs() < 5e-3, "first moment {m2}");
    }

    #[test]
    fn gradient_is_antisymmetric_and_matches_finite_difference() {
        let k = Kernel::new(0.01, 3.0);
        let (xi, zi, xj, zj) = (0.0031, -0.0042, -0.0057, 0.0018);
        let r2 = (xi - xj) * (xi - xj) + (zi - zj) * (zi - zj);
        let f = k.grad_factor(r2);
        let gij = (f * (xi - xj), f * (zi - zj));
        let gji = (f * (xj - xi), f * (zj - zi));
        assert_eq!(gij.0, -gji.0);
        assert_eq!(gij.1, -gji.1);
        let h = 1e-7;
        let wp = k.w((xi + h - xj).powi(2) + (zi - zj).powi(2));
        let wm = k.w((xi - h - xj).powi(2) + (zi - zj).powi(2));
        let fd = (wp - wm) / (2.0 * h);
        assert!(
            (fd - gij.0).abs() < 1e-6 * gij.0.abs().max(1.0),
            "{fd} vs {}",
            gij.0
        );
        assert_eq!(k.w(k.support2 * 1.0001), 0.0);
    }
}
