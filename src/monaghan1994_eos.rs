//! Tait equation of state (Monaghan 1994), equation (4), and the sound speed (8).
//!
//! `p = B ((ρ/ρ0)^γ - 1)` with `B = ρ0 c0² / γ`. The paper uses γ = 7; the
//! powers are evaluated by multiplication for that case.

/// Equation of state parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Eos {
    /// Reference density ρ0 (kg/m³).
    pub rho0: f64,
    /// Reference sound speed c0 (m/s).
    pub c0: f64,
    /// Polytropic exponent γ.
    pub gamma: f64,
    /// Stiffness B = ρ0 c0² / γ (Pa).
    pub b: f64,
    seven: bool,
}

impl Eos {
    /// Builds the EOS.
    pub fn new(rho0: f64, c0: f64, gamma: f64) -> Eos {
        Eos {
            rho0,
            c0,
            gamma,
            b: rho0 * c0 * c0 / gamma,
            seven: gamma == 7.0,
        }
    }

    /// Pressure from density, (4).
    #[inline(always)]
    pub fn pressure(&self, rho: f64) -> f64 {
        let r = rho / self.rho0;
        if self.seven {
            let r2 = r * r;
            let r3 = r2 * r;
            self.b * (r3 * r3 * r - 1.0)
        } else {
            self.b * (r.powf(self.gamma) - 1.0)
        }
    }

    /// Sound speed c = c0 (ρ/ρ0)^((γ-1)/2), (8).
    #[inline(always)]
    pub fn sound_speed(&self, rho: f64) -> f64 {
        let r = rho / self.rho0;
        if self.seven {
            self.c0 * r * r * r
        } else {
            self.c0 * r.powf(0.5 * (self.gamma - 1.0))
        }
    }

    /// (p, V = m/ρ, c, ρ/c²) of a particle of mass m at density ρ.
    #[inline(always)]
    pub fn derived(&self, rho: f64, m: f64) -> (f64, f64, f64, f64) {
        let c = self.sound_speed(rho);
        (self.pressure(rho), m / rho, c, rho / (c * c))
    }

    /// Density from pressure, the inverse of (4). Pressures below −B (which
    /// would give zero or negative density) are clamped to 1 % of ρ0.
    #[inline]
    pub fn density(&self, p: f64) -> f64 {
        let a = (1.0 + p / self.b).max(1e-14);
        (self.rho0 * a.powf(1.0 / self.gamma)).max(0.01 * self.rho0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eos_and_inverse() {
        let e = Eos::new(1000.0, 30.0, 7.0);
        assert_eq!(e.pressure(1000.0), 0.0);
        for p in [-5000.0, 0.0, 10.0, 4905.0, 2.0e5] {
            let rho = e.density(p);
            assert!((e.pressure(rho) - p).abs() < 1e-8 * e.b, "{p}");
        }
        let rho = 1003.0;
        let general = Eos::new(1000.0, 30.0, 7.000000001);
        assert!((e.pressure(rho) - general.pressure(rho)).abs() < 1e-3);
        assert!((e.sound_speed(rho) - general.sound_speed(rho)).abs() < 1e-6);
        // c² = dp/dρ
        let h = 1e-4;
        let dpdrho = (e.pressure(rho + h) - e.pressure(rho - h)) / (2.0 * h);
        assert!((dpdrho.sqrt() - e.sound_speed(rho)).abs() < 1e-6);
    }
}
