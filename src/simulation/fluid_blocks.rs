//! The rates pass's path for the fluid: blocks of [`BLOCK`] fluid particles,
//! each read into local arrays, advanced by one RK4 stage lane by lane,
//! and written back, so that the compiler runs the lanes in vector
//! registers. Every lane does what [`Simulation::rates_pass`]'s
//! per-particle loop does for a fluid particle, with the same operations
//! in the same order: the same bits, whichever path a particle takes.
//!
//! The fluid come first in the particle order ([`CellGrid::fluid_count`]),
//! so a chunk's fluid are its first particles; the pass hands their whole
//! blocks here and runs its per-particle loop on the rest. A fluid
//! particle that has entered the outflow buffer since the sort keeps its
//! place among them until the next one (with zero rates, it moves on at
//! its speed): the blocks end before the first such particle of a chunk,
//! and the per-particle loop takes it and the chunk's rest.
//!
//! [`Simulation::rates_pass`]: super::Simulation
//! [`CellGrid::fluid_count`]: crate::sph::neighbours::CellGrid::fluid_count

use crate::sph::monaghan1994_eos::Eos;
use crate::sph::operators::{Packed, PairSums, Params, Partial};
use crate::sph::rk4::Stage;
use multiversion::multiversion;

/// Lanes per block: one AVX-512 register of f64.
pub(super) const BLOCK: usize = 8;

/// A chunk's fluid particles, whole blocks of them: the pair pass's sums,
/// the masses, the state y = (x, z, u, w, ρ), the stage sums, the step's
/// start state y0, and the outputs of a stage that is not the last (p, V
/// and the packed record of the next stage's pair pass).
pub(super) struct FluidBlocks<'a> {
    /// The pair pass's sums of each particle.
    pub partial: &'a [Partial],
    /// What the column to the left gave each.
    pub left: &'a [PairSums],
    /// m.
    pub mass: &'a [f64],
    /// (x, z, u, w, ρ).
    pub y: [&'a mut [f64]; 5],
    /// The stage sums.
    pub acc: [&'a mut [f64]; 5],
    /// The step's start state.
    pub y0: [&'a [f64]; 5],
    /// p.
    pub pres: &'a mut [f64],
    /// V.
    pub vol: &'a mut [f64],
    /// The packed records.
    pub packed: &'a mut [Packed],
}

/// The sums the pass reports of its particles: the ordered pairs counted
/// and max |a|² (the bits of a non-negative f64 order as the values do,
/// so the maximum is taken on them, in integer lanes; a NaN counts as 0,
/// as `f64::max` leaves it out).
#[derive(Clone, Copy, Default)]
pub(super) struct Tally {
    /// Ordered pairs inside the support.
    pub pairs: u64,
    /// max |a|² over the particles, as bits.
    pub amax2_bits: u64,
}

impl Tally {
    /// max |a|².
    pub fn amax2(&self) -> f64 {
        f64::from_bits(self.amax2_bits)
    }
}

/// Runs `stage` (or, without one, only the rates) on the blocks, whose
/// length is a multiple of [`BLOCK`], all fluid; `eos` has γ = 7.
/// Compiled once per CPU feature level and dispatched at run time; fused
/// multiply-add is not enabled, so every version gives the same bits.
#[multiversion(targets("x86_64+avx512f+avx512dq+avx512vl+avx2+avx", "x86_64+avx2+avx"))]
pub(super) fn run(b: FluidBlocks, prm: &Params, eos: &Eos, stage: Option<Stage>) -> Tally {
    debug_assert!(eos.is_seven() && b.mass.len() % BLOCK == 0);
    match stage {
        None => blocks::<false, false, false>(b, prm, eos, None),
        Some(st) => match (st.is_first(), st.is_last()) {
            (true, _) => blocks::<true, true, false>(b, prm, eos, Some(st)),
            (false, false) => blocks::<true, false, false>(b, prm, eos, Some(st)),
            (false, true) => blocks::<true, false, true>(b, prm, eos, Some(st)),
        },
    }
}

/// [`run`] for one shape of stage: `APPLY` a stage at all, the `FIRST`,
/// the `LAST`.
#[inline(always)]
fn blocks<const APPLY: bool, const FIRST: bool, const LAST: bool>(
    b: FluidBlocks,
    prm: &Params,
    eos: &Eos,
    stage: Option<Stage>,
) -> Tally {
    let FluidBlocks {
        partial,
        left,
        mass,
        y,
        acc,
        y0,
        pres,
        vol,
        packed,
    } = b;
    let [yx, yz, yu, yw, yr] = y;
    let [ax, az, au, aw, ar] = acc;
    let rho0 = eos.rho0;
    let mut tally = Tally::default();
    for k in (0..mass.len()).step_by(BLOCK) {
        let s = k..k + BLOCK;
        // Every read first, into local arrays, then the lanes, then every
        // write: the compiler need not prove that the arrays do not overlap.
        let part: &[Partial; BLOCK] = block(&partial[s.clone()]);
        let lft: &[PairSums; BLOCK] = block(&left[s.clone()]);
        let m: [f64; BLOCK] = *block(&mass[s.clone()]);
        let load = |a: &[f64]| -> [f64; BLOCK] { *block(&a[s.clone()]) };
        let mut yb = [&*yx, &*yz, &*yu, &*yw, &*yr].map(load);
        let mut ab = [&*ax, &*az, &*au, &*aw, &*ar].map(load);
        let y0b = y0.map(load);
        let mut pb = [0.0; BLOCK];
        let mut vb = [0.0; BLOCK];
        for l in 0..BLOCK {
            let r = part[l].rates(&lft[l], prm, m[l]);
            tally.pairs += r.pairs as u64;
            let a2 = r.du * r.du + r.dw * r.dw;
            let bits = if a2.is_nan() { 0 } else { a2.to_bits() };
            tally.amax2_bits = tally.amax2_bits.max(bits);
            let Some(st) = stage.filter(|_| APPLY) else {
                continue;
            };
            let [x, z, u, w, rho] = &mut yb;
            let [sx, sz, su, sw, sr] = &mut ab;
            st.apply_as::<FIRST, LAST>(
                [&mut x[l], &mut z[l], &mut u[l], &mut w[l], &mut rho[l]],
                [&mut sx[l], &mut sz[l], &mut su[l], &mut sw[l], &mut sr[l]],
                [0, 1, 2, 3, 4].map(|f| y0b[f][l]),
                &r,
            );
            if !LAST {
                (pb[l], vb[l]) = eos.derived_seven(rho[l], m[l]);
            }
        }
        if !APPLY {
            continue;
        }
        let store = |a: &mut [f64], v: &[f64; BLOCK]| a[s.clone()].copy_from_slice(v);
        for (a, v) in [&mut *yx, &mut *yz, &mut *yu, &mut *yw, &mut *yr]
            .into_iter()
            .zip(&yb)
        {
            store(a, v);
        }
        for (a, v) in [&mut *ax, &mut *az, &mut *au, &mut *aw, &mut *ar]
            .into_iter()
            .zip(&ab)
        {
            store(a, v);
        }
        if LAST {
            continue;
        }
        store(pres, &pb);
        store(vol, &vb);
        let [x, z, u, w, rho] = &yb;
        for (l, q) in packed[s.clone()].iter_mut().enumerate() {
            // The next stage's packed record, as the packing pass makes it.
            *q = Packed::new([x[l], z[l]], [u[l], w[l]], rho[l], rho0, vb[l], false);
        }
    }
    tally
}

/// A block of a slice whose length is [`BLOCK`].
#[inline(always)]
fn block<T>(a: &[T]) -> &[T; BLOCK] {
    a.try_into().expect("a whole block")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sph::colagrossi2003_kernel::Kernel;

    /// Deterministic values in [lo, hi), different for every (k, f).
    fn val(k: usize, f: usize, lo: f64, hi: f64) -> f64 {
        let h = (k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
            ^ (f as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
        let u = (h.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }

    /// The block path gives, bit for bit, what one particle at a time
    /// through [`Partial::rates`], [`Stage::apply`], [`Eos::derived`] and
    /// [`Packed::new`] gives, for every shape of stage (and none).
    #[test]
    fn blocks_give_the_bits_of_one_particle_at_a_time() {
        let n = 3 * BLOCK;
        let eos = Eos::new(1000.0, 30.0, 7.0);
        let prm = Params {
            kernel: Kernel::new(0.01, 3.0),
            eos,
            g: 9.81,
            hydrostatic_correction: true,
            density_diffusion: true,
            repulsion: true,
            repulsion_r0: 0.005,
            repulsion_a: 1.0,
        };
        let partial: Vec<Partial> = (0..n)
            .map(|k| Partial {
                sums: std::array::from_fn(|f| val(k, f, -50.0, 50.0)),
                rep: [val(k, 4, -1.0, 1.0), val(k, 5, -1.0, 1.0)],
                rho: val(k, 6, 990.0, 1010.0),
                pairs: k as u32 % 17 + 20,
            })
            .collect();
        let left: Vec<PairSums> = (0..n)
            .map(|k| std::array::from_fn(|f| val(k, f + 7, -5.0, 5.0) as f32))
            .collect();
        let mass: Vec<f64> = (0..n).map(|k| val(k, 11, 0.09, 0.11)).collect();
        let start = |f: usize, k: usize| match f {
            4 => val(k, 12, 995.0, 1005.0),
            _ => val(k, 12 + f, -1.0, 1.0),
        };
        let stages = [None, Some(0), Some(1), Some(3)];
        for s in stages {
            let stage = s.map(|s| Stage::new(s, 1e-4));
            let y0: Vec<Vec<f64>> = (0..5)
                .map(|f| (0..n).map(|k| start(f, k)).collect())
                .collect();
            let mut y = y0.clone();
            for (f, yf) in y.iter_mut().enumerate() {
                yf.iter_mut()
                    .enumerate()
                    .for_each(|(k, v)| *v += val(k, 20 + f, 0.0, 1e-3));
            }
            let acc0: Vec<Vec<f64>> = (0..5)
                .map(|f| (0..n).map(|k| val(k, 30 + f, -1.0, 1.0)).collect())
                .collect();
            // One particle at a time.
            let (mut ys, mut accs) = (y.clone(), acc0.clone());
            let (mut pres_s, mut vol_s) = (vec![0.0; n], vec![0.0; n]);
            let mut packed_s = vec![Packed::default(); n];
            let (mut pairs, mut amax2) = (0u64, 0.0f64);
            for k in 0..n {
                let r = partial[k].rates(&left[k], &prm, mass[k]);
                pairs += r.pairs as u64;
                amax2 = amax2.max(r.du * r.du + r.dw * r.dw);
                let Some(st) = stage else { continue };
                let [a, b, c, d, e] = &mut ys[..] else {
                    unreachable!()
                };
                let [p, q, t, u, v] = &mut accs[..] else {
                    unreachable!()
                };
                st.apply(
                    [&mut a[k], &mut b[k], &mut c[k], &mut d[k], &mut e[k]],
                    [&mut p[k], &mut q[k], &mut t[k], &mut u[k], &mut v[k]],
                    std::array::from_fn(|f| y0[f][k]),
                    &r,
                );
                if !st.is_last() {
                    (pres_s[k], vol_s[k]) = eos.derived(ys[4][k], mass[k]);
                    packed_s[k] = Packed::new(
                        [ys[0][k], ys[1][k]],
                        [ys[2][k], ys[3][k]],
                        ys[4][k],
                        eos.rho0,
                        vol_s[k],
                        false,
                    );
                }
            }
            // The blocks.
            let (mut yb, mut accb) = (y.clone(), acc0.clone());
            let (mut pres_b, mut vol_b) = (vec![0.0; n], vec![0.0; n]);
            let mut packed_b = vec![Packed::default(); n];
            let [a, b, c, d, e] = &mut yb[..] else {
                unreachable!()
            };
            let [p, q, t, u, v] = &mut accb[..] else {
                unreachable!()
            };
            let tally = run(
                FluidBlocks {
                    partial: &partial,
                    left: &left,
                    mass: &mass,
                    y: [a, b, c, d, e].map(|a| &mut a[..]),
                    acc: [p, q, t, u, v].map(|a| &mut a[..]),
                    y0: std::array::from_fn(|f| &y0[f][..]),
                    pres: &mut pres_b,
                    vol: &mut vol_b,
                    packed: &mut packed_b,
                },
                &prm,
                &eos,
                stage,
            );
            let bits = |v: &Vec<Vec<f64>>| -> Vec<u64> {
                v.iter().flatten().map(|x| x.to_bits()).collect()
            };
            assert_eq!(tally.pairs, pairs, "{s:?}");
            assert_eq!(tally.amax2().to_bits(), amax2.to_bits(), "{s:?}");
            assert!(amax2 > 0.0);
            assert_eq!(bits(&yb), bits(&ys), "{s:?}");
            assert_eq!(bits(&accb), bits(&accs), "{s:?}");
            assert_eq!(
                bits(&vec![pres_b, vol_b]),
                bits(&vec![pres_s, vol_s]),
                "{s:?}"
            );
            assert_eq!(packed_b, packed_s, "{s:?}");
            if s.is_some() {
                assert_ne!(bits(&yb), bits(&y), "the stage moved nothing: {s:?}");
            }
        }
    }
}
