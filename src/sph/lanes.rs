//! Moving a chunk of [`LANES`] neighbours between the particle records and
//! the pair loop's lanes: the gather of their packed fields, field by field
//! ([`gather`]), and the scatter of what each lane gives its neighbour
//! ([`scatter`]).
//!
//! Both are transposes: 8 records of 8 words into 8 lanes of each field, and
//! 4 sums of 8 lanes into 8 slots of 4 sums. Written element by element, the
//! compiler builds them from one scalar load or store per word (measured in
//! `docs/BENCHMARKS.md`); on x86-64 they are written here as SSE transposes
//! of 4 × 4 blocks (one 16-byte load per record half, one 16-byte
//! read-add-write per slot), through `safe_arch`'s safe wrappers of the
//! SSE/SSE2 instructions every x86-64 CPU has. Only values are moved, and each
//! slot's four additions are the same IEEE additions as in the element form,
//! so the two forms give the same bits (tested below).

use crate::sph::colagrossi2003_kernel::LANES;
use crate::sph::operators::{Packed, PairSums};

/// The neighbour fields of one lane chunk of `N` lanes ([`LANES`] or a
/// half chunk of 4), field by field.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lanes<const N: usize = LANES> {
    /// x.
    pub x: [f64; N],
    /// z.
    pub z: [f64; N],
    /// u (a first-layer wall particle's normal, x).
    pub u: [f32; N],
    /// w (a first-layer wall particle's normal, z).
    pub w: [f32; N],
    /// ρ − ρ0.
    pub dev: [f32; N],
    /// V, negated for a first-layer wall particle.
    pub vol: [f32; N],
}

impl<const N: usize> Default for Lanes<N> {
    fn default() -> Self {
        Lanes {
            x: [0.0; N],
            z: [0.0; N],
            u: [0.0; N],
            w: [0.0; N],
            dev: [0.0; N],
            vol: [0.0; N],
        }
    }
}

const _: () = assert!(LANES == 8);

/// The packed fields of the records `idx`, lane by lane (`N` a multiple of 4).
#[inline(always)]
pub fn gather<const N: usize>(packed: &[Packed], idx: &[usize; N]) -> Lanes<N> {
    #[cfg(target_arch = "x86_64")]
    {
        gather_sse(packed, idx)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        gather_elementwise(packed, idx)
    }
}

/// Adds `give[k][l]` to `buf[slot[l]][k]` for every lane l and sum k. The
/// slots must be distinct (a lane that gives nothing has a scratch slot of
/// its own).
#[inline(always)]
pub fn scatter<const N: usize>(buf: &mut [PairSums], slot: &[usize; N], give: &[[f32; N]; 4]) {
    #[cfg(target_arch = "x86_64")]
    {
        scatter_sse(buf, slot, give)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        scatter_elementwise(buf, slot, give)
    }
}

/// The sum of the lanes in double precision by pairwise halving: (a0 +
/// a4) + (a2 + a6) + ((a1 + a5) + (a3 + a7)), in that order.
#[inline(always)]
pub fn sum(a: &[f32; LANES]) -> f64 {
    #[cfg(target_arch = "x86_64")]
    {
        sum_sse(a)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        sum_elementwise(a)
    }
}

/// [`sum`], one element at a time.
#[inline(always)]
pub fn sum_elementwise(a: &[f32; LANES]) -> f64 {
    let mut a = a.map(f64::from);
    let mut w = LANES;
    while w > 1 {
        w /= 2;
        for l in 0..w {
            a[l] += a[l + w];
        }
    }
    a[0]
}

#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn sum_sse(a: &[f32; LANES]) -> f64 {
    use safe_arch::{
        add_m128d, add_m128d_s, convert_to_m128d_from_lower2_m128, get_f64_from_m128d_s,
        load_unaligned_m128, move_high_low_m128, unpack_high_m128d,
    };
    let lo = load_unaligned_m128(a[..4].try_into().unwrap());
    let hi = load_unaligned_m128(a[4..].try_into().unwrap());
    let cvt = convert_to_m128d_from_lower2_m128;
    // [a0 + a4, a1 + a5] and [a2 + a6, a3 + a7].
    let s01 = add_m128d(cvt(lo), cvt(hi));
    let s23 = add_m128d(
        cvt(move_high_low_m128(lo, lo)),
        cvt(move_high_low_m128(hi, hi)),
    );
    let t = add_m128d(s01, s23);
    get_f64_from_m128d_s(add_m128d_s(t, unpack_high_m128d(t, t)))
}

/// [`gather`], one element at a time.
#[inline(always)]
pub fn gather_elementwise<const N: usize>(packed: &[Packed], idx: &[usize; N]) -> Lanes<N> {
    let mut q = Lanes::default();
    for (l, &j) in idx.iter().enumerate() {
        let p = &packed[j];
        q.x[l] = p.x();
        q.z[l] = p.z();
        q.u[l] = p.u();
        q.w[l] = p.w();
        q.dev[l] = p.rho_dev();
        q.vol[l] = p.vol_signed();
    }
    q
}

/// [`scatter`], one element at a time.
#[inline(always)]
pub fn scatter_elementwise<const N: usize>(
    buf: &mut [PairSums],
    slot: &[usize; N],
    give: &[[f32; N]; 4],
) {
    for (l, &t) in slot.iter().enumerate() {
        for (s, g) in buf[t].iter_mut().zip(give) {
            *s += g[l];
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn gather_sse<const N: usize>(packed: &[Packed], idx: &[usize; N]) -> Lanes<N> {
    use safe_arch::{
        load_unaligned_m128, load_unaligned_m128d, transpose_four_m128, unpack_high_m128d,
        unpack_low_m128d,
    };
    const { assert!(N % 4 == 0) };
    let r: [&Packed; N] = idx.map(|j| &packed[j]);
    let mut q = Lanes::default();
    for h in 0..N / 4 {
        // The second halves of four records, [u w ρ−ρ0 V] each, transposed.
        let mut f = [0, 1, 2, 3].map(|k| load_unaligned_m128(&r[4 * h + k].fields));
        let [a, b, c, d] = &mut f;
        transpose_four_m128(a, b, c, d);
        let s = 4 * h..4 * h + 4;
        q.u[s.clone()].copy_from_slice(&f[0].to_array());
        q.w[s.clone()].copy_from_slice(&f[1].to_array());
        q.dev[s.clone()].copy_from_slice(&f[2].to_array());
        q.vol[s].copy_from_slice(&f[3].to_array());
    }
    for k in 0..N / 2 {
        // The first halves of two records, [x z] each.
        let (a, b) = (r[2 * k], r[2 * k + 1]);
        let (a, b) = (load_unaligned_m128d(&a.pos), load_unaligned_m128d(&b.pos));
        let s = 2 * k..2 * k + 2;
        q.x[s.clone()].copy_from_slice(&unpack_low_m128d(a, b).to_array());
        q.z[s].copy_from_slice(&unpack_high_m128d(a, b).to_array());
    }
    q
}

#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn scatter_sse<const N: usize>(buf: &mut [PairSums], slot: &[usize; N], give: &[[f32; N]; 4]) {
    use safe_arch::{add_m128, m128, transpose_four_m128};
    const { assert!(N % 4 == 0) };
    for h in 0..N / 4 {
        let mut g = [0, 1, 2, 3].map(|k| {
            let v = &give[k];
            m128::from_array([v[4 * h], v[4 * h + 1], v[4 * h + 2], v[4 * h + 3]])
        });
        let [a, b, c, d] = &mut g;
        transpose_four_m128(a, b, c, d);
        for (l, v) in g.into_iter().enumerate() {
            let s = &mut buf[slot[4 * h + l]];
            *s = add_m128(m128::from_array(*s), v).to_array();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn records() -> Vec<Packed> {
        (0..40)
            .map(|k| {
                let f = k as f64;
                Packed::new(
                    [0.1 * f + 1e-9 * f * f, -0.3 * f],
                    [0.01 * f, -0.02 * f],
                    1000.0 + 0.7 * f,
                    1000.0,
                    1e-4 * (1.0 + f),
                    k % 5 == 0,
                )
            })
            .collect()
    }

    #[test]
    fn sum_matches_the_elementwise_form_bit_for_bit() {
        for k in 0..50 {
            let a: [f32; LANES] = std::array::from_fn(|l| {
                let v = ((k * 7 + l * 13) % 17) as f32 - 8.0;
                v * 1.37e-3f32.powi(l as i32 % 3) * (1.0 + 1e-7 * k as f32)
            });
            assert_eq!(sum(&a).to_bits(), sum_elementwise(&a).to_bits(), "{a:?}");
        }
        assert_eq!(sum(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]), 36.0);
    }

    #[test]
    fn gather_matches_the_elementwise_form() {
        let p = records();
        let idx = [3, 17, 0, 39, 8, 8, 21, 5];
        assert_eq!(gather(&p, &idx), gather_elementwise(&p, &idx));
        assert_eq!(gather(&p, &idx).vol[2], -p[0].vol());
    }

    #[test]
    fn scatter_matches_the_elementwise_form_bit_for_bit() {
        let start: Vec<PairSums> = (0..20)
            .map(|k| [0.1, -0.2, 1e-3, 7.0].map(|v: f32| v * (k as f32 + 0.3)))
            .collect();
        let give: [[f32; LANES]; 4] =
            std::array::from_fn(|k| std::array::from_fn(|l| (1.0 + k as f32) / (3.0 + l as f32)));
        let slot = [4, 19, 0, 7, 12, 3, 18, 9];
        let (mut a, mut b) = (start.clone(), start);
        for _ in 0..3 {
            scatter(&mut a, &slot, &give);
            scatter_elementwise(&mut b, &slot, &give);
        }
        let bits = |v: &[PairSums]| v.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a), bits(&b));
        assert_ne!(a[4], [0.0; 4]);
    }
}
