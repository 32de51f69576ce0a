//! Modified Gaussian kernel with compact support (Colagrossi & Landrini 2003),
//! equations (5)–(6) of the paper.
//!
//! `W(r) = φ [exp(-(r/d)²) - exp(-κ²)]` for `r ≤ κ d`, zero beyond, with
//! `φ = 1 / (π d² (1 - (1 + κ²) exp(-κ²)))` so that `∫ W dA = 1` in 2-D.
//! The gradient needs no square root: `∇_i W_ij = -(2φ/d²) exp(-r²/d²) x_ij`.

use crate::sph::real::mul_add;

/// exp(x) for x ≤ 0, to about 1e-11 relative error: x = −(k + f)/64 with
/// 0 ≤ f < 1, exp(−k/64) from a table of exp(−k/64) and exp(−f/64) from a
/// degree-4 polynomial evaluated in Estrin form (short dependency chain).
/// Deterministic and several times cheaper than libm's `exp` in the pair loop.
#[inline(always)]
pub fn exp_neg(x: f64) -> f64 {
    let t = (-x * 64.0).max(0.0);
    if t >= (EXP_TABLE_LEN - 1) as f64 {
        return if t.is_nan() { f64::NAN } else { (x).exp() };
    }
    let k = t as usize;
    let y = -(t - k as f64) * (1.0 / 64.0);
    let y2 = y * y;
    let p = (1.0 + y) + y2 * ((0.5 + y * (1.0 / 6.0)) + y2 * (1.0 / 24.0));
    EXP_TABLE[k] * p
}

/// Lanes of the pair loop: neighbours are processed `LANES` at a time with
/// one accumulator per lane, summed in a fixed order at the end, so results
/// do not depend on how wide the CPU's vector unit is.
pub const LANES: usize = 8;

/// exp(x) for x ≤ 0, lane by lane in single precision, for the pair loop,
/// without a table (so it vectorises): x = n ln2 + r with |r| ≤ ln2/2,
/// exp(r) by a degree-7 Taylor polynomial in Estrin form (relative error
/// ≲ 2e-7, the rounding of f32), 2ⁿ built from the exponent bits. Inputs
/// below −80 are clamped (the result is then ≈ 2e-35, not 0). `FUSED`:
/// the products and sums by fused multiply-add ([`mul_add`]).
#[inline(always)]
pub fn exp_neg_lanes_f32<const FUSED: bool, const N: usize>(x: [f32; N]) -> [f32; N] {
    let fma = mul_add::<FUSED>;
    const MAGIC: f32 = 12_582_912.0; // 1.5 · 2²³: adding it rounds to an integer
    const LN2_HI: f32 = 0.693_359_4; // ln 2 to 12 bits, so n·LN2_HI is exact
    const LN2_LO: f32 = -2.121_944_4e-4;
    let mut out = [0.0; N];
    for l in 0..N {
        let xl = if x[l] > -80.0 { x[l] } else { -80.0 };
        let big = fma(xl, std::f32::consts::LOG2_E, MAGIC);
        let n = big - MAGIC;
        let r = fma(-n, LN2_LO, fma(-n, LN2_HI, xl));
        let ni = (big.to_bits() as i32).wrapping_sub(MAGIC.to_bits() as i32);
        let scale = f32::from_bits(((ni + 127) as u32) << 23);
        let r2 = r * r;
        let r4 = r2 * r2;
        let a0 = 1.0 + r;
        let a1 = fma(r, 1.0 / 6.0, 0.5);
        let a2 = fma(r, 1.0 / 120.0, 1.0 / 24.0);
        let a3 = fma(r, 1.0 / 5_040.0, 1.0 / 720.0);
        let p = fma(fma(a3, r2, a2), r4, fma(a1, r2, a0));
        out[l] = p * scale;
    }
    out
}

/// Entries of the exp(−k/64) table: covers x ≥ −16.
const EXP_TABLE_LEN: usize = 1025;

/// exp(x) by its Taylor series, for |x| ≤ 1/64 (compile time only).
const fn exp_taylor_small(x: f64) -> f64 {
    let mut term = 1.0;
    let mut sum = 1.0;
    let mut n = 1;
    while n < 20 {
        term = term * x / n as f64;
        sum += term;
        n += 1;
    }
    sum
}

/// exp(−k/64), k = 0 … 1024, built at compile time by repeated
/// multiplication (relative error below 1e-13).
static EXP_TABLE: [f64; EXP_TABLE_LEN] = {
    let e1 = exp_taylor_small(-1.0 / 64.0);
    let mut t = [0.0; EXP_TABLE_LEN];
    t[0] = 1.0;
    let mut k = 1;
    while k < EXP_TABLE_LEN {
        t[k] = t[k - 1] * e1;
        k += 1;
    }
    t
};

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
            self.phi * (exp_neg(-r2 * self.inv_d2) - self.tail)
        }
    }

    /// The factor `F` with `∇_i W_ij = F x_ij` (F ≤ 0), for `r2` inside the support.
    #[inline(always)]
    pub fn grad_factor(&self, r2: f64) -> f64 {
        -2.0 * self.phi * self.inv_d2 * exp_neg(-r2 * self.inv_d2)
    }

    /// Both W and the gradient factor from one exponential (inside the support).
    #[inline(always)]
    pub fn w_and_grad_factor(&self, r2: f64) -> (f64, f64) {
        let e = exp_neg(-r2 * self.inv_d2);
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
    fn fast_exp_matches_libm() {
        let mut worst: f64 = 0.0;
        for i in 0..=100_000 {
            let x = -12.0 * i as f64 / 100_000.0;
            worst = worst.max((exp_neg(x) - x.exp()).abs() / x.exp());
        }
        assert!(worst < 2e-11, "{worst}");
        assert_eq!(exp_neg(0.0), 1.0);
        assert!(exp_neg(-1e6) >= 0.0 && exp_neg(-1e6) < 1e-300);
    }

    #[test]
    fn single_precision_lane_exp_matches_libm() {
        fn check<const FUSED: bool>() {
            let mut worst: f64 = 0.0;
            for i in 0..=100_000 / LANES {
                let x: [f32; LANES] =
                    std::array::from_fn(|l| -12.0 * (i * LANES + l) as f32 / 100_000.0);
                let e = exp_neg_lanes_f32::<FUSED, LANES>(x);
                for l in 0..LANES {
                    let exact = (x[l] as f64).exp();
                    worst = worst.max((e[l] as f64 - exact).abs() / exact);
                }
            }
            assert!(worst < 3e-7, "{FUSED}: {worst}");
            assert_eq!(
                exp_neg_lanes_f32::<FUSED, LANES>([0.0; LANES]),
                [1.0; LANES]
            );
            let tiny = exp_neg_lanes_f32::<FUSED, LANES>([-1e6; LANES]);
            assert!(tiny[0] > 0.0 && tiny[0] < 1e-34, "{}", tiny[0]);
        }
        check::<false>();
        check::<true>();
    }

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
