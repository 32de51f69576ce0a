//! Hu & Adams (2006) pressure gradient, the momentum equation (10):
//! `Du_i/Dt = −(1/m_i) Σ_j (V_i² + V_j²) p̃_ij ∇_i W_ij`, with the
//! density-weighted inter-particle pressure `p̃_ij = (ρ_j p_i + ρ_i p_j)/(ρ_i + ρ_j)`.
//! Pair forces are equal and opposite, so momentum is conserved exactly.

use crate::real::Real;

/// The inter-particle pressure p̃_ij.
#[inline(always)]
pub fn pair_pressure<R: Real>(rho_i: R, rho_j: R, p_i: R, p_j: R) -> R {
    (rho_j * p_i + rho_i * p_j) / (rho_i + rho_j)
}

/// The scalar `(V_i² + V_j²) p̃_ij F` whose product with x_ij is the pair's
/// force on i (before dividing by −m_i), where `∇_i W_ij = F x_ij`;
/// `v_i2` is V_i² (the same for all of i's pairs).
#[inline(always)]
pub fn pair_force_factor<R: Real>(v_i2: R, v_j: R, p_tilde: R, grad_factor: R) -> R {
    (v_i2 + v_j * v_j) * p_tilde * grad_factor
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn symmetric_pair_pressure() {
        assert_eq!(
            pair_pressure(1000.0, 1010.0, 5.0, 7.0),
            pair_pressure(1010.0, 1000.0, 7.0, 5.0)
        );
        assert_eq!(pair_pressure(1000.0, 1000.0, 4.0, 4.0), 4.0);
        // Between the two pressures, nearer the denser particle's partner's.
        let pt: f32 = pair_pressure(1000.0, 1100.0, 0.0, 10.0);
        assert!((pt - 1000.0 * 10.0 / 2100.0).abs() < 1e-5, "{pt}");
    }

    #[test]
    fn pair_forces_are_equal_and_opposite() {
        // Force on i: −(V_i² + V_j²) p̃ F x_ij; on j the same with x_ji = −x_ij.
        let (vi, vj, f) = (1.1e-4, 0.9e-4, -3.0e5);
        let pt = pair_pressure(1000.0, 1010.0, 5.0, 7.0);
        let fij = pair_force_factor(vi * vi, vj, pt, f);
        let fji = pair_force_factor(vj * vj, vi, pair_pressure(1010.0, 1000.0, 7.0, 5.0), f);
        assert_eq!(fij, fji);
        assert_eq!(fij, (vi * vi + vj * vj) * pt * f);
    }
}
