//! Ferrari et al. (2009) density diffusion, the second sum of (7), with the
//! paper's hydrostatic correction Π_ij (9) (Mahdavi 2018).
//!
//! Pair term: `c_ij V_j (ρ_i − ρ_j + Π_ij) n_ij·∇_i W_ij`, with
//! `c_ij = max(c_i, c_j)` and `Π_ij = (g/2)(ρ_i/c_i² + ρ_j/c_j²)(z_i − z_j)`.
//! For a fluid at rest in hydrostatic equilibrium `ρ_i − ρ_j + Π_ij ≈ 0`, so
//! the diffusion no longer drives the column away from equilibrium.

use crate::real::Real;

/// Hydrostatic correction Π_ij of (9), `half_g (ρ_i/c_i² + ρ_j/c_j²)(z_i − z_j)`
/// with `half_g` = g/2 (0 turns the correction off). `roc2` is ρ/c² of each
/// particle, `dz` = z_i − z_j.
#[inline(always)]
pub fn hydrostatic_correction<R: Real>(half_g: R, roc2_i: R, roc2_j: R, dz: R) -> R {
    half_g * (roc2_i + roc2_j) * dz
}

/// The diffusion pair term `c_ij V_j (ρ_i − ρ_j + Π_ij) n_ij·∇_i W_ij`
/// (to be subtracted from Dρ_i/Dt), with `c_max` = c_ij = max(c_i, c_j).
/// `rho_i`, `rho_j` may be the densities or their deviations from ρ0 (only
/// their difference enters); `n_dot_grad` = n_ij·∇_i W_ij ≥ 0.
#[inline(always)]
pub fn pair_term<R: Real>(c_max: R, v_j: R, rho_i: R, rho_j: R, pi_ij: R, n_dot_grad: R) -> R {
    c_max * v_j * (rho_i - rho_j + pi_ij) * n_dot_grad
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::monaghan1994_eos::Eos;

    #[test]
    fn correction_cancels_a_hydrostatic_density_difference() {
        let eos = Eos::new(1000.0, 31.3, 7.0);
        let g = 9.81;
        let (zi, zj) = (0.10, 0.13);
        let rho_at = |z: f64| eos.density(1000.0 * g * (0.5 - z));
        let (ri, rj) = (rho_at(zi), rho_at(zj));
        let roc2 = |r: f64| r / eos.sound_speed(r).powi(2);
        let pi = hydrostatic_correction(0.5 * g, roc2(ri), roc2(rj), zi - zj);
        let raw = ri - rj;
        // Without Π the pair sees the full hydrostatic difference; with it, a
        // residual of second order only.
        assert!(raw > 1e-3);
        // Residual of relative order Δρ/ρ (here the column was built with ρ0 g).
        assert!((raw + pi).abs() < 1e-2 * raw, "{raw} {pi}");
        let c = eos.sound_speed(ri).max(eos.sound_speed(rj));
        let t = pair_term(c, 1e-4, ri, rj, pi, 1.0);
        assert!(t.abs() < 1e-2 * pair_term(eos.c0, 1e-4, ri, rj, 0.0, 1.0).abs());
        // The same terms in single precision (the pair loop's lanes), on the
        // deviations ρ − ρ0.
        let pi32 = hydrostatic_correction(
            0.5 * g as f32,
            roc2(ri) as f32,
            roc2(rj) as f32,
            (zi - zj) as f32,
        );
        assert!((pi32 as f64 - pi).abs() < 1e-5 * pi.abs(), "{pi32} {pi}");
        let t32 = pair_term(
            c as f32,
            1e-4,
            (ri - 1000.0) as f32,
            (rj - 1000.0) as f32,
            pi32,
            1.0,
        );
        assert!(
            (t32 as f64 - t).abs() < 1e-3 * (raw * c * 1e-4),
            "{t32} {t}"
        );
    }
}
