//! Ferrari et al. (2009) density diffusion, the second sum of (7), with the
//! paper's hydrostatic correction Π_ij (9) (Mahdavi 2018).
//!
//! Pair term: `c_ij V_j (ρ_i − ρ_j + Π_ij) n_ij·∇_i W_ij`, with
//! `c_ij = max(c_i, c_j)` and `Π_ij = (g/2)(ρ_i/c_i² + ρ_j/c_j²)(z_i − z_j)`.
//! For a fluid at rest in hydrostatic equilibrium `ρ_i − ρ_j + Π_ij ≈ 0`, so
//! the diffusion no longer drives the column away from equilibrium.

/// Hydrostatic correction Π_ij of (9). `roc2` is ρ/c² of each particle.
#[inline(always)]
pub fn hydrostatic_correction(g: f64, roc2_i: f64, roc2_j: f64, z_i: f64, z_j: f64) -> f64 {
    0.5 * g * (roc2_i + roc2_j) * (z_i - z_j)
}

/// The diffusion pair term `c_ij V_j (ρ_i − ρ_j + Π_ij) n_ij·∇_i W_ij`
/// (to be subtracted from Dρ_i/Dt). `n_dot_grad` = n_ij·∇_i W_ij ≥ 0.
#[inline(always)]
pub fn pair_term(
    c_i: f64,
    c_j: f64,
    v_j: f64,
    rho_i: f64,
    rho_j: f64,
    pi_ij: f64,
    n_dot_grad: f64,
) -> f64 {
    c_i.max(c_j) * v_j * (rho_i - rho_j + pi_ij) * n_dot_grad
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
        let pi = hydrostatic_correction(g, roc2(ri), roc2(rj), zi, zj);
        let raw = ri - rj;
        // Without Π the pair sees the full hydrostatic difference; with it, a
        // residual of second order only.
        assert!(raw > 1e-3);
        // Residual of relative order Δρ/ρ (here the column was built with ρ0 g).
        assert!((raw + pi).abs() < 1e-2 * raw, "{raw} {pi}");
        let t = pair_term(
            eos.sound_speed(ri),
            eos.sound_speed(rj),
            1e-4,
            ri,
            rj,
            pi,
            1.0,
        );
        assert!(t.abs() < 1e-2 * pair_term(eos.c0, eos.c0, 1e-4, ri, rj, 0.0, 1.0).abs());
    }
}
