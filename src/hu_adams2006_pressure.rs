//! Hu & Adams (2006) pressure gradient, the momentum equation (10):
//! `Du_i/Dt = −(1/m_i) Σ_j (V_i² + V_j²) p̃_ij ∇_i W_ij`, with the
//! density-weighted inter-particle pressure `p̃_ij = (ρ_j p_i + ρ_i p_j)/(ρ_i + ρ_j)`.
//! Pair forces are equal and opposite, so momentum is conserved exactly.

/// The inter-particle pressure p̃_ij.
#[inline(always)]
pub fn pair_pressure(rho_i: f64, rho_j: f64, p_i: f64, p_j: f64) -> f64 {
    (rho_j * p_i + rho_i * p_j) / (rho_i + rho_j)
}

/// The scalar `(V_i² + V_j²) p̃_ij F` whose product with x_ij is the pair's
/// force on i (before dividing by −m_i), where `∇_i W_ij = F x_ij`.
#[inline(always)]
pub fn pair_force_factor(v_i: f64, v_j: f64, p_tilde: f64, grad_factor: f64) -> f64 {
    (v_i * v_i + v_j * v_j) * p_tilde * grad_factor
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
    }
}
