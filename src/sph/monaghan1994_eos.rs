//! Tait equation of state (Monaghan 1994), equation (4), and the sound speed (8).
//!
//! `p = B ((ρ/ρ0)^γ - 1)` with `B = ρ0 c0² / γ`. The paper uses γ = 7; the
//! powers are evaluated by multiplication for that case.

use crate::sph::real::mul_add;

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
        if self.seven {
            self.pressure_seven(rho)
        } else {
            self.b * ((rho / self.rho0).powf(self.gamma) - 1.0)
        }
    }

    /// Pressure from density with γ = 7, by multiplication (no branch, so
    /// loops over particles run it in vector lanes).
    #[inline(always)]
    pub fn pressure_seven(&self, rho: f64) -> f64 {
        let r = rho / self.rho0;
        let r2 = r * r;
        let r3 = r2 * r;
        self.b * (r3 * r3 * r - 1.0)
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

    /// Whether γ = 7 (the powers are then products).
    #[inline(always)]
    pub fn is_seven(&self) -> bool {
        self.seven
    }

    /// (p, V = m/ρ) of a particle of mass m at density ρ (the pair loop
    /// derives c and ρ/c² itself, [`EosF32`]).
    #[inline(always)]
    pub fn derived(&self, rho: f64, m: f64) -> (f64, f64) {
        (self.pressure(rho), m / rho)
    }

    /// [`Self::derived`] with γ = 7 ([`Self::pressure_seven`]).
    #[inline(always)]
    pub fn derived_seven(&self, rho: f64, m: f64) -> (f64, f64) {
        (self.pressure_seven(rho), m / rho)
    }

    /// Density from pressure, the inverse of (4). Pressures below −B (which
    /// would give zero or negative density) are clamped to 1 % of ρ0.
    /// With γ = 7 the root is [`seventh_root`]'s.
    #[inline]
    pub fn density(&self, p: f64) -> f64 {
        let a = (1.0 + p / self.b).max(1e-14);
        let r = if self.seven {
            seventh_root(a)
        } else {
            a.powf(1.0 / self.gamma)
        };
        (self.rho0 * r).max(0.01 * self.rho0)
    }
}

/// a^(1/7) for a > 0, the density ratio of a pressure with γ = 7. Where
/// |a − 1| ≤ 1/8 (densities within 1.7 % of ρ0: the walls' extrapolated
/// pressures, but at an impact), the degree-6 Taylor polynomial of
/// (1 + t)^(1/7) (error below 7e-9 there) and one Newton step on y⁷ = a
/// (error then below 2e-16, about an ulp): a third of `powf`'s time, which
/// the walls' packing took every stage. Elsewhere `powf`.
#[inline(always)]
pub fn seventh_root(a: f64) -> f64 {
    let t = a - 1.0;
    if !(t.abs() <= 0.125) {
        return a.powf(1.0 / 7.0);
    }
    // The Taylor coefficients c_k = Π_{m<k} (1/7 − m) / k!.
    const C: [f64; 6] = {
        let mut c = [0.0; 6];
        let (mut acc, mut k) = (1.0, 0);
        while k < 6 {
            acc = acc * (1.0 / 7.0 - k as f64) / (k + 1) as f64;
            c[k] = acc;
            k += 1;
        }
        c
    };
    let y = 1.0 + t * (C[0] + t * (C[1] + t * (C[2] + t * (C[3] + t * (C[4] + t * C[5])))));
    // y − (y⁷ − a) / (7 y⁶), written as a small correction to y.
    let y2 = y * y;
    let y7 = y2 * y2 * y2 * y;
    y + y * (a / y7 - 1.0) * (1.0 / 7.0)
}

/// The EOS in single precision on the density deviation ε ρ0 = ρ − ρ0,
/// for the pair loop, which derives p, c and ρ/c² of a neighbour from its
/// density instead of loading them. With γ = 7, (1 + ε)^7 − 1 is expanded
/// in powers of ε, so p keeps its relative precision near the free
/// surface, where ε is small.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EosF32 {
    rho0: f32,
    inv_rho0: f32,
    b: f32,
    c0: f32,
    gamma: f32,
}

impl EosF32 {
    /// From the double-precision EOS.
    pub fn new(e: &Eos) -> EosF32 {
        EosF32 {
            rho0: e.rho0 as f32,
            inv_rho0: (1.0 / e.rho0) as f32,
            b: e.b as f32,
            c0: e.c0 as f32,
            gamma: e.gamma as f32,
        }
    }

    /// (ρ, p, ρ/c²) from the deviation ρ − ρ0; `SEVEN` selects γ = 7,
    /// `FUSED` its polynomial by fused multiply-add ([`mul_add`]).
    #[inline(always)]
    pub fn fields<const SEVEN: bool, const FUSED: bool>(&self, dev: f32) -> (f32, f32, f32) {
        let eps = dev * self.inv_rho0;
        let a = 1.0 + eps;
        let rho = self.rho0 + dev;
        if SEVEN {
            let fma = |a, b| mul_add::<FUSED>(eps, a, b);
            let p = self.b * eps * fma(fma(fma(fma(fma(eps + 7.0, 21.0), 35.0), 35.0), 21.0), 7.0);
            let a2 = a * a;
            let c = self.c0 * a2 * a;
            (rho, p, rho / (c * c))
        } else {
            let l = eps.ln_1p();
            let p = self.b * (self.gamma * l).exp_m1();
            let c = self.c0 * (0.5 * (self.gamma - 1.0) * l).exp();
            (rho, p, rho / (c * c))
        }
    }

    /// max(c_i, c_j) from the two deviations (c grows with ρ).
    #[inline(always)]
    pub fn max_sound_speed<const SEVEN: bool>(&self, dev_i: f32, dev_j: f32) -> f32 {
        let a = 1.0 + (if dev_i > dev_j { dev_i } else { dev_j }) * self.inv_rho0;
        if SEVEN {
            self.c0 * a * a * a
        } else {
            self.c0 * a.powf(0.5 * (self.gamma - 1.0))
        }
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

    /// The seventh root agrees with `powf` to 2 ulp over the polynomial's
    /// range and across its ends, and is `powf` beyond them.
    #[test]
    fn seventh_root_matches_powf() {
        let ulps = |a: f64, b: f64| (a.to_bits() as i64 - b.to_bits() as i64).abs();
        let mut worst = 0;
        for k in 0..=100_000 {
            let a = 0.87 + 0.26 * k as f64 / 100_000.0;
            let (got, want) = (seventh_root(a), a.powf(1.0 / 7.0));
            worst = worst.max(ulps(got, want));
        }
        for a in [
            0.875,
            1.125,
            0.875f64.next_down(),
            1.125f64.next_up(),
            1.0,
            1e-14,
            40.0,
        ] {
            worst = worst.max(ulps(seventh_root(a), a.powf(1.0 / 7.0)));
        }
        assert!(worst <= 2, "{worst} ulp");
        assert_eq!(seventh_root(1.0), 1.0);
        assert!(seventh_root(f64::NAN).is_nan());
    }

    /// The single-precision form agrees with the double-precision EOS to
    /// f32 rounding, also for the small deviations near a free surface.
    #[test]
    fn single_precision_fields_match() {
        for gamma in [7.0, 7.5] {
            let e = Eos::new(1000.0, 31.9, gamma);
            let f = EosF32::new(&e);
            for dev in [-20.0, -0.5, 1e-4, 0.003, 0.7, 12.0, 35.0] {
                let rho = 1000.0 + dev;
                let (r, p, roc2) = if gamma == 7.0 {
                    let split = f.fields::<true, false>(dev as f32);
                    let fused = f.fields::<true, true>(dev as f32);
                    let (pf, ps) = (fused.1 as f64, split.1 as f64);
                    assert!((pf - ps).abs() <= 1e-6 * ps.abs(), "{dev}: {pf} vs {ps}");
                    fused
                } else {
                    f.fields::<false, false>(dev as f32)
                };
                let c = e.sound_speed(rho);
                let tol = if gamma == 7.0 { 1e-6 } else { 2e-6 };
                assert!(((r as f64) - rho).abs() < 1e-6 * rho);
                let pe = e.pressure(rho);
                assert!(
                    ((p as f64) - pe).abs() <= tol * pe.abs(),
                    "{gamma} {dev}: {p} vs {pe}"
                );
                assert!(((roc2 as f64) - rho / (c * c)).abs() < 1e-6 * rho / (c * c));
                let cm = if gamma == 7.0 {
                    f.max_sound_speed::<true>(dev as f32, -1.0)
                } else {
                    f.max_sound_speed::<false>(dev as f32, -1.0)
                };
                let ce = c.max(e.sound_speed(999.0));
                assert!(((cm as f64) - ce).abs() < 1e-6 * ce);
            }
        }
    }
}
