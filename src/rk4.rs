//! Classic four-stage Runge–Kutta on (x, z, u, w, ρ), as two parallel
//! passes over chunks of particles: [`stage`] adds the stage's rates to the
//! weighted sum and sets the next stage's state from the step's start
//! state; [`finish`] applies the weighted sum. Only particles that move
//! (fluid and both buffers) are touched.

use crate::operators::Rates;
use crate::particles::Particles;
use rayon::prelude::*;

/// Particles per parallel work item.
const CHUNK: usize = 512;

/// Stage weights of the classic scheme (sum 6).
const WEIGHT: [f64; 4] = [1.0, 2.0, 2.0, 1.0];

/// Fraction of dt at which stages 2, 3 and 4 are evaluated.
const ADVANCE: [f64; 3] = [0.5, 0.5, 1.0];

/// After the rates of `stage` (0–3) are known: `acc += w_s · rates` (with
/// the velocities as the position rates) and, for stages 0–2, the state of
/// the next stage `y = y0 + a_{s+1} dt · rates`.
pub fn stage(
    pool: &rayon::ThreadPool,
    p: &mut Particles,
    rates: &[Rates],
    y0: &[Vec<f64>; 5],
    acc: &mut [Vec<f64>; 5],
    stage: usize,
    dt: f64,
) {
    let wgt = WEIGHT[stage];
    let adv = ADVANCE.get(stage).map(|a| a * dt);
    let [ax, az, au, aw, ar] = acc;
    let [x0, z0, u0, w0, r0] = y0;
    let kind = &p.kind;
    pool.install(|| {
        (
            (
                ax.par_chunks_mut(CHUNK),
                az.par_chunks_mut(CHUNK),
                au.par_chunks_mut(CHUNK),
                aw.par_chunks_mut(CHUNK),
                ar.par_chunks_mut(CHUNK),
            ),
            (
                p.x.par_chunks_mut(CHUNK),
                p.z.par_chunks_mut(CHUNK),
                p.u.par_chunks_mut(CHUNK),
                p.w.par_chunks_mut(CHUNK),
                p.rho.par_chunks_mut(CHUNK),
            ),
        )
            .into_par_iter()
            .enumerate()
            .for_each(|(c, ((ax, az, au, aw, ar), (x, z, u, w, rho)))| {
                for k in 0..x.len() {
                    let i = c * CHUNK + k;
                    if !kind[i].moves() {
                        continue;
                    }
                    let r = &rates[i];
                    ax[k] += wgt * u[k];
                    az[k] += wgt * w[k];
                    au[k] += wgt * r.du;
                    aw[k] += wgt * r.dw;
                    ar[k] += wgt * r.drho;
                    if let Some(adv) = adv {
                        x[k] = x0[i] + adv * u[k];
                        z[k] = z0[i] + adv * w[k];
                        u[k] = u0[i] + adv * r.du;
                        w[k] = w0[i] + adv * r.dw;
                        rho[k] = r0[i] + adv * r.drho;
                    }
                }
            })
    });
}

/// The step's end state `y = y0 + dt/6 · acc`.
pub fn finish(
    pool: &rayon::ThreadPool,
    p: &mut Particles,
    y0: &[Vec<f64>; 5],
    acc: &[Vec<f64>; 5],
    dt: f64,
) {
    let h6 = dt / 6.0;
    let [ax, az, au, aw, ar] = acc;
    let [x0, z0, u0, w0, r0] = y0;
    let kind = &p.kind;
    pool.install(|| {
        (
            p.x.par_chunks_mut(CHUNK),
            p.z.par_chunks_mut(CHUNK),
            p.u.par_chunks_mut(CHUNK),
            p.w.par_chunks_mut(CHUNK),
            p.rho.par_chunks_mut(CHUNK),
        )
            .into_par_iter()
            .enumerate()
            .for_each(|(c, (x, z, u, w, rho))| {
                for k in 0..x.len() {
                    let i = c * CHUNK + k;
                    if kind[i].moves() {
                        x[k] = x0[i] + h6 * ax[i];
                        z[k] = z0[i] + h6 * az[i];
                        u[k] = u0[i] + h6 * au[i];
                        w[k] = w0[i] + h6 * aw[i];
                        rho[k] = r0[i] + h6 * ar[i];
                    }
                }
            })
    });
}
