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
//! SSE/SSE2 instructions every x86-64 CPU has, and, where the CPU has AVX,
//! as AVX transposes of 8 × 4 blocks ([`Avx`], through `pulp`'s safe
//! wrappers behind a run-time-detected token), whose lanes come out whole
//! rather than in halves to be joined. Only values are moved, and each
//! slot's four additions are the same IEEE additions as in the element form,
//! so the forms give the same bits (tested below).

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

/// How a chunk's records move into the lanes and its shares back out:
/// [`Sse`] (every x86-64 CPU, and the element form elsewhere) or, where
/// the CPU has AVX, [`Avx`]. Both move the same values and make the same
/// additions, so they give the same bits (tested below).
pub trait Moves: Copy {
    /// [`gather`].
    fn gather<const N: usize>(self, packed: &[Packed], idx: &[usize; N]) -> Lanes<N>;
    /// [`scatter`].
    fn scatter<const N: usize>(self, buf: &mut [PairSums], slot: &[usize; N], give: &[[f32; N]; 4]);
}

/// [`gather`] and [`scatter`] as they are: SSE 4 × 4 transposes.
#[derive(Clone, Copy, Debug, Default)]
pub struct Sse;

impl Moves for Sse {
    #[inline(always)]
    fn gather<const N: usize>(self, packed: &[Packed], idx: &[usize; N]) -> Lanes<N> {
        gather(packed, idx)
    }

    #[inline(always)]
    fn scatter<const N: usize>(
        self,
        buf: &mut [PairSums],
        slot: &[usize; N],
        give: &[[f32; N]; 4],
    ) {
        scatter(buf, slot, give)
    }
}

/// The 8-lane gather and scatter as AVX transposes of 8 × 4 blocks (two
/// records' halves per 32-byte register, so the lanes come out whole, not
/// in 4-lane halves to be joined), through `pulp`'s safe wrappers of the
/// AVX instructions: a value of this type exists only where the CPU has
/// AVX ([`Avx::detect`]). Half chunks of 4 go the [`Sse`] way.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy, Debug)]
pub struct Avx(pulp::core_arch::x86::Avx);

#[cfg(target_arch = "x86_64")]
impl Avx {
    /// The token, if this CPU has AVX.
    #[inline(always)]
    pub fn detect() -> Option<Avx> {
        pulp::core_arch::x86::Avx::try_new().map(Avx)
    }
}

#[cfg(target_arch = "x86_64")]
impl Moves for Avx {
    #[inline(always)]
    fn gather<const N: usize>(self, packed: &[Packed], idx: &[usize; N]) -> Lanes<N> {
        if N != LANES {
            return gather(packed, idx);
        }
        let q = gather_avx(self.0, packed, idx[..].try_into().unwrap());
        let mut out = Lanes::<N>::default();
        out.x.copy_from_slice(&q.x);
        out.z.copy_from_slice(&q.z);
        out.u.copy_from_slice(&q.u);
        out.w.copy_from_slice(&q.w);
        out.dev.copy_from_slice(&q.dev);
        out.vol.copy_from_slice(&q.vol);
        out
    }

    #[inline(always)]
    fn scatter<const N: usize>(
        self,
        buf: &mut [PairSums],
        slot: &[usize; N],
        give: &[[f32; N]; 4],
    ) {
        if N != LANES {
            return scatter(buf, slot, give);
        }
        let give: [[f32; LANES]; 4] = std::array::from_fn(|k| give[k][..].try_into().unwrap());
        scatter_avx(self.0, buf, slot[..].try_into().unwrap(), &give)
    }
}

/// [`gather`] of 8 records in AVX: the lanes' positions from the records'
/// first halves, two per register ([r0 | r2], [r1 | r3], [r4 | r6],
/// [r5 | r7]), interleaved in f64; their other fields from the second
/// halves ([r0 | r4] … [r3 | r7]), a 4 × 4 transpose in each 16-byte half.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn gather_avx(avx: pulp::core_arch::x86::Avx, packed: &[Packed], idx: &[usize; LANES]) -> Lanes {
    use bytemuck::cast;
    use std::arch::x86_64::{__m128, __m128d, __m256, __m256d};
    let r: [&Packed; LANES] = idx.map(|j| &packed[j]);
    let pos = |a: usize, b: usize| {
        let lo: __m128d = cast(r[a].pos);
        let hi: __m128d = cast(r[b].pos);
        avx._mm256_insertf128_pd::<1>(avx._mm256_castpd128_pd256(lo), hi)
    };
    let fields = |a: usize| {
        let lo: __m128 = cast(r[a].fields);
        let hi: __m128 = cast(r[a + 4].fields);
        avx._mm256_insertf128_ps::<1>(avx._mm256_castps128_ps256(lo), hi)
    };
    let (a0, a1, a2, a3) = (pos(0, 2), pos(1, 3), pos(4, 6), pos(5, 7));
    let join = |lo: __m256d, hi: __m256d| -> [f64; LANES] {
        let (lo, hi): ([f64; 4], [f64; 4]) = (cast(lo), cast(hi));
        std::array::from_fn(|l| if l < 4 { lo[l] } else { hi[l - 4] })
    };
    let x = join(
        avx._mm256_unpacklo_pd(a0, a1),
        avx._mm256_unpacklo_pd(a2, a3),
    );
    let z = join(
        avx._mm256_unpackhi_pd(a0, a1),
        avx._mm256_unpackhi_pd(a2, a3),
    );
    let (b0, b1, b2, b3) = (fields(0), fields(1), fields(2), fields(3));
    // [u0 u1 w0 w1 | u4 u5 w4 w5], [ρ0 ρ1 V0 V1 | …], and the same of 2, 3.
    let t0 = avx._mm256_unpacklo_ps(b0, b1);
    let t1 = avx._mm256_unpackhi_ps(b0, b1);
    let t2 = avx._mm256_unpacklo_ps(b2, b3);
    let t3 = avx._mm256_unpackhi_ps(b2, b3);
    let lanes = |v: __m256| -> [f32; LANES] { cast(v) };
    Lanes {
        x,
        z,
        u: lanes(avx._mm256_shuffle_ps::<0x44>(t0, t2)),
        w: lanes(avx._mm256_shuffle_ps::<0xEE>(t0, t2)),
        dev: lanes(avx._mm256_shuffle_ps::<0x44>(t1, t3)),
        vol: lanes(avx._mm256_shuffle_ps::<0xEE>(t1, t3)),
    }
}

/// [`scatter`] of 8 lanes in AVX: the 4 sums' lanes transposed 4 × 4 in
/// each 16-byte half, so that register k holds the shares of lanes k and
/// k + 4, each added to its slot by one 16-byte read-add-write.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn scatter_avx(
    avx: pulp::core_arch::x86::Avx,
    buf: &mut [PairSums],
    slot: &[usize; LANES],
    give: &[[f32; LANES]; 4],
) {
    use bytemuck::cast;
    use safe_arch::{add_m128, m128};
    use std::arch::x86_64::__m256;
    let g: [__m256; 4] = give.map(cast);
    let t0 = avx._mm256_unpacklo_ps(g[0], g[1]);
    let t1 = avx._mm256_unpackhi_ps(g[0], g[1]);
    let t2 = avx._mm256_unpacklo_ps(g[2], g[3]);
    let t3 = avx._mm256_unpackhi_ps(g[2], g[3]);
    let s = [
        avx._mm256_shuffle_ps::<0x44>(t0, t2),
        avx._mm256_shuffle_ps::<0xEE>(t0, t2),
        avx._mm256_shuffle_ps::<0x44>(t1, t3),
        avx._mm256_shuffle_ps::<0xEE>(t1, t3),
    ];
    for (k, v) in s.into_iter().enumerate() {
        let halves = [
            avx._mm256_castps256_ps128(v),
            avx._mm256_extractf128_ps::<1>(v),
        ];
        for (h, part) in halves.into_iter().enumerate() {
            let t = &mut buf[slot[k + 4 * h]];
            *t = add_m128(m128::from_array(*t), m128(part)).to_array();
        }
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

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx_moves_match_the_elementwise_form_bit_for_bit() {
        let Some(avx) = Avx::detect() else {
            eprintln!("no AVX on this CPU: the AVX moves are not run");
            return;
        };
        let p = records();
        for idx in [[3, 17, 0, 39, 8, 8, 21, 5], [39, 38, 1, 2, 30, 10, 11, 12]] {
            assert_eq!(avx.gather(&p, &idx), gather_elementwise(&p, &idx));
            let half: [usize; 4] = idx[..4].try_into().unwrap();
            assert_eq!(avx.gather(&p, &half), gather_elementwise(&p, &half));
        }
        scatter_matches_the_elementwise_form(|b, s, g| avx.scatter(b, s, g));
    }

    /// `scatter` three times into a buffer, against the element form.
    fn scatter_matches_the_elementwise_form(
        scatter: impl Fn(&mut [PairSums], &[usize; LANES], &[[f32; LANES]; 4]),
    ) {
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

    #[test]
    fn scatter_matches_the_elementwise_form_bit_for_bit() {
        scatter_matches_the_elementwise_form(|b, s, g| scatter(b, s, g));
    }
}
