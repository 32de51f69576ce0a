//! Classic four-stage Runge–Kutta on (x, z, u, w, ρ), one particle at a
//! time, so that the simulation can apply a stage in the same parallel pass
//! that computes its rates: [`Stage::apply`] adds the stage's rates to the
//! particle's weighted sum and sets its state for the next stage (from the
//! step's start state), or, after the last stage, its end state
//! `y0 + dt/6 · acc`. Only particles that move (fluid and both buffers) are
//! touched.

use crate::sph::operators::Rates;

/// Stage weights of the classic scheme (sum 6).
const WEIGHT: [f64; 4] = [1.0, 2.0, 2.0, 1.0];

/// Fraction of dt at which stages 2, 3 and 4 are evaluated.
const ADVANCE: [f64; 3] = [0.5, 0.5, 1.0];

/// One particle's (x, z, u, w, ρ), as mutable references into the arrays.
pub type StateMut<'a> = [&'a mut f64; 5];

/// What is done with the rates of one stage (0–3) of a step of length dt.
#[derive(Clone, Copy, Debug)]
pub struct Stage {
    weight: f64,
    /// `a_{s+1} dt` for stages 0–2, dt/6 after the last stage.
    coef: f64,
    /// Stage 0.
    first: bool,
    /// Stage 3.
    last: bool,
}

impl Stage {
    /// Stage `stage` (0–3) of a step of length `dt`.
    pub fn new(stage: usize, dt: f64) -> Stage {
        Stage {
            weight: WEIGHT[stage],
            coef: ADVANCE.get(stage).map_or(dt / 6.0, |a| a * dt),
            first: stage == 0,
            last: stage == 3,
        }
    }

    /// Whether this is the first stage (whose pass takes the step's start state).
    pub fn is_first(&self) -> bool {
        self.first
    }

    /// Whether this is the last stage (the step's end state is set).
    pub fn is_last(&self) -> bool {
        self.last
    }

    /// `acc += w_s · (u, w, rates)` (`acc ← 0 + w_s · …` in the first
    /// stage, whatever `acc` held); then the next stage's state
    /// `y = y0 + a_{s+1} dt · (u, w, rates)`, or after the last stage
    /// `y = y0 + dt/6 · acc`.
    #[inline(always)]
    pub fn apply(&self, y: StateMut, acc: StateMut, y0: [f64; 5], r: &Rates) {
        match (self.first, self.last) {
            (true, _) => self.apply_as::<true, false>(y, acc, y0, r),
            (false, false) => self.apply_as::<false, false>(y, acc, y0, r),
            (false, true) => self.apply_as::<false, true>(y, acc, y0, r),
        }
    }

    /// [`Self::apply`] for a stage known to be the first (`FIRST`), the
    /// last (`LAST`) or neither, so that a loop over the particles of one
    /// stage has no branch inside (the caller matches the stage once).
    #[inline(always)]
    pub fn apply_as<const FIRST: bool, const LAST: bool>(
        &self,
        y: StateMut,
        acc: StateMut,
        y0: [f64; 5],
        r: &Rates,
    ) {
        debug_assert!(FIRST == self.first && LAST == self.last);
        let [x, z, u, w, rho] = y;
        let [ax, az, au, aw, ar] = acc;
        let wgt = self.weight;
        // The first stage starts the sum from zero (0 + w·k, the same
        // addition as on a zeroed sum), so the sums need no clearing.
        let sum = |a: &mut f64, k: f64| *a = if FIRST { 0.0 } else { *a } + wgt * k;
        sum(ax, *u);
        sum(az, *w);
        sum(au, r.du);
        sum(aw, r.dw);
        sum(ar, r.drho);
        let [x0, z0, u0, w0, r0] = y0;
        let c = self.coef;
        if LAST {
            *x = x0 + c * *ax;
            *z = z0 + c * *az;
            *u = u0 + c * *au;
            *w = w0 + c * *aw;
            *rho = r0 + c * *ar;
        } else {
            *x = x0 + c * *u;
            *z = z0 + c * *w;
            *u = u0 + c * r.du;
            *w = w0 + c * r.dw;
            *rho = r0 + c * r.drho;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// dy/dt = y (as ρ' = ρ) over one step is the degree-4 Taylor
    /// polynomial of e^dt; the positions follow a velocity constant in time.
    #[test]
    fn one_step_is_fourth_order_taylor() {
        let dt = 0.1;
        let y0 = [1.0, 2.0, 3.0, 0.0, 1.0];
        let mut y = y0;
        // What the sums held before (the first stage does not read them).
        let mut acc = [f64::NAN; 5];
        for s in 0..4 {
            let r = Rates {
                drho: y[4],
                du: 0.0,
                dw: 0.0,
                pairs: 0,
            };
            let [a, b, c, d, e] = &mut y;
            let [p, q, r_, t, v] = &mut acc;
            Stage::new(s, dt).apply([a, b, c, d, e], [p, q, r_, t, v], y0, &r);
        }
        let taylor = 1.0 + dt + dt * dt / 2.0 + dt.powi(3) / 6.0 + dt.powi(4) / 24.0;
        assert!((y[4] - taylor).abs() < 1e-15, "{} vs {taylor}", y[4]);
        assert!((y[0] - (1.0 + 3.0 * dt)).abs() < 1e-15);
        assert_eq!(y[1], 2.0);
    }
}
