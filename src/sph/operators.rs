//! The pair operators. [`fluid_pairs`] computes each fluid pair once, for
//! both particles: it returns what particle `i` needs and adds its
//! partners' shares into a buffer the caller owns (one per cell column, see
//! [`fluid_pairs_column`]); the walls' pressure extrapolation
//! ([`extrapolated_pressure`]) is a pure gather. The loops and their
//! execution policy live in [`crate::simulation`].

use crate::sph::colagrossi2003_kernel::{exp_neg_lanes_f32, Kernel, LANES};
use crate::sph::ferrari2009_diffusion::{hydrostatic_correction, pair_term};
use crate::sph::hu_adams2006_pressure::{pair_force_factor, pair_pressure};
use crate::sph::lanes::{self, Moves};
use crate::sph::mahdavi2015_walls::{repulsion_acceleration, repulsion_magnitude};
use crate::sph::monaghan1994_eos::{Eos, EosF32};
use crate::sph::neighbours::{entry_index, CellGrid, NeighbourList, SYMMETRIC};
use crate::sph::particles::Kind;
use crate::sph::real::mul_add;
use multiversion::multiversion;

/// Constants every operator needs.
#[derive(Clone, Copy, Debug)]
pub struct Params {
    /// The kernel.
    pub kernel: Kernel,
    /// The equation of state.
    pub eos: Eos,
    /// Gravity (m/s², acting in −z).
    pub g: f64,
    /// Apply Π_ij.
    pub hydrostatic_correction: bool,
    /// Apply the density diffusion at all.
    pub density_diffusion: bool,
    /// Wall repulsion on.
    pub repulsion: bool,
    /// Repulsion range (m).
    pub repulsion_r0: f64,
    /// Peak repulsion acceleration (m/s²).
    pub repulsion_a: f64,
}

/// Read-only view of the particle state at one Runge–Kutta stage, with the
/// derived per-particle fields (pressure, volume).
#[derive(Clone, Copy)]
pub struct View<'a> {
    /// Cell grid (particles sorted by cell).
    pub grid: &'a CellGrid,
    /// Neighbour lists of this step (radius support + skin).
    pub nbrs: &'a NeighbourList,
    /// Horizontal position.
    pub x: &'a [f64],
    /// Vertical position.
    pub z: &'a [f64],
    /// Horizontal velocity.
    pub u: &'a [f64],
    /// Vertical velocity.
    pub w: &'a [f64],
    /// Density.
    pub rho: &'a [f64],
    /// Mass.
    pub mass: &'a [f64],
    /// Kind.
    pub kind: &'a [Kind],
    /// Pressure.
    pub p: &'a [f64],
    /// Volume m/ρ.
    pub vol: &'a [f64],
    /// The same fields packed per particle.
    pub packed: &'a [Packed],
}

/// What the pair loop reads: the neighbour lists and the packed fields (and
/// kind and mass, per particle). It holds no reference to the per-field
/// arrays, so a pass can compute rates and update those arrays at once.
#[derive(Clone, Copy)]
pub struct PairView<'a> {
    /// Neighbour lists of this step (radius support + skin).
    pub nbrs: &'a NeighbourList,
    /// Kind.
    pub kind: &'a [Kind],
    /// Mass.
    pub mass: &'a [f64],
    /// The per-particle fields of the stage, packed.
    pub packed: &'a [Packed],
}

impl<'a> View<'a> {
    /// The part of the view the pair loop reads.
    pub fn pairs(&self) -> PairView<'a> {
        PairView {
            nbrs: self.nbrs,
            kind: self.kind,
            mass: self.mass,
            packed: self.packed,
        }
    }
}

/// A wall's or inflow-buffer particle's extrapolated fields in double
/// precision: density, pressure and volume.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Derived {
    /// ρ.
    pub rho: f64,
    /// p.
    pub p: f64,
    /// V = m/ρ.
    pub vol: f64,
}

/// The per-particle fields a pair interaction reads, packed into 32 bytes
/// (aligned, so one record is one load from one cache line), rebuilt at
/// every RK stage.
///
/// Mixed precision (measured in `docs/BENCHMARKS.md`: case A's drift and
/// case D's metrics stay within their tolerances): positions stay in double
/// precision, so x_ij is exact before it is rounded to single; the density
/// is stored as its deviation ρ − ρ0, so ρ_i − ρ_j loses nothing to the
/// large ρ0, and p, c and ρ/c² are derived from it in the pair loop
/// ([`EosF32`]) rather than loaded: loads, not arithmetic, bound that loop.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(32))]
pub struct Packed {
    /// (x, z): one 16-byte half of the record.
    pub pos: [f64; 2],
    /// (u, w, ρ − ρ0, V), V negated for a first-layer (repulsive) wall
    /// particle: the other 16-byte half.
    pub fields: [f32; 4],
}

impl Packed {
    /// Packs position, velocity, density (ρ0 for the deviation) and volume.
    #[inline(always)]
    pub fn new(x: [f64; 2], vel: [f64; 2], rho: f64, rho0: f64, vol: f64, first: bool) -> Packed {
        let v = vol as f32;
        Packed {
            pos: x,
            fields: [
                vel[0] as f32,
                vel[1] as f32,
                (rho - rho0) as f32,
                if first { -v } else { v },
            ],
        }
    }

    /// x.
    #[inline(always)]
    pub fn x(&self) -> f64 {
        self.pos[0]
    }

    /// z.
    #[inline(always)]
    pub fn z(&self) -> f64 {
        self.pos[1]
    }

    /// u (a first-layer wall particle's outward normal, x).
    #[inline(always)]
    pub fn u(&self) -> f32 {
        self.fields[0]
    }

    /// w (a first-layer wall particle's outward normal, z).
    #[inline(always)]
    pub fn w(&self) -> f32 {
        self.fields[1]
    }

    /// ρ − ρ0.
    #[inline(always)]
    pub fn rho_dev(&self) -> f32 {
        self.fields[2]
    }

    /// V, negated for a first-layer wall particle.
    #[inline(always)]
    pub fn vol_signed(&self) -> f32 {
        self.fields[3]
    }

    /// V = m/ρ.
    #[inline(always)]
    pub fn vol(&self) -> f32 {
        self.vol_signed().abs()
    }

    /// Whether it is a first-layer wall particle.
    #[inline(always)]
    pub fn first(&self) -> bool {
        self.vol_signed().is_sign_negative()
    }
}

/// Sum of the lanes by pairwise halving (a fixed order), in double precision.
#[inline(always)]
fn lane_sum(a: [f32; LANES]) -> f64 {
    lanes::sum(&a)
}

/// Rates of one fluid particle: Dρ/Dt, Du/Dt, Dw/Dt, and the number of
/// neighbours within the support (for the pair-interaction count).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Rates {
    /// Dρ/Dt.
    pub drho: f64,
    /// Du/Dt.
    pub du: f64,
    /// Dw/Dt.
    pub dw: f64,
    /// Neighbours inside the support.
    pub pairs: u32,
}

/// The pair sums one particle collects, before its own factors: the
/// continuity sum Σ V_j (u_ij · x_ij) F_ij, the diffusion sum, and the
/// Hu–Adams force sums Σ (V_i² + V_j²) p̃_ij F_ij x_ij (x and z).
pub type PairSums = [f32; 4];

/// What the pair pass leaves for one fluid particle: its [`PairSums`] (its
/// own pairs and what the earlier particles of its cell column gave it),
/// its wall repulsion, its density and its pair count. [`Partial::rates`]
/// adds what the column to its left gave it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Partial {
    /// The pair sums.
    pub sums: [f64; 4],
    /// The repulsion acceleration (x, z).
    pub rep: [f64; 2],
    /// ρ_i as the pair loop saw it.
    pub rho: f64,
    /// Ordered pairs inside the support counted by this particle's list
    /// (each symmetric pair twice).
    pub pairs: u32,
}

impl Partial {
    /// The particle's rates, with `left` (what the cell column to the left gave it)
    /// added to its sums: continuity (7) with diffusion, momentum (10) with
    /// gravity and repulsion.
    #[inline(always)]
    pub fn rates(&self, left: &PairSums, prm: &Params, mass: f64) -> Rates {
        let s: [f64; 4] = std::array::from_fn(|k| self.sums[k] + left[k] as f64);
        let diffusion = if prm.density_diffusion { 1.0 } else { 0.0 };
        let inv_m = 1.0 / mass;
        Rates {
            drho: self.rho * s[0] - diffusion * s[1],
            du: -s[2] * inv_m + self.rep[0],
            dw: -s[3] * inv_m + self.rep[1] - prm.g,
            pairs: self.pairs,
        }
    }
}

/// What every chunk of particle i's list needs: i's fields and the
/// constants of the pair terms, in single precision.
#[derive(Clone, Copy)]
struct ChunkConsts {
    xi: f64,
    zi: f64,
    ui: f32,
    wi: f32,
    dev_i: f32,
    vol_i: f32,
    rho_i: f32,
    p_i: f32,
    roc2_i: f32,
    half_g: f32,
    vol_i2: f32,
    f0: f32,
    inv_d2: f32,
    support2: f32,
    r02: f32,
    inv_r0: f32,
    a_rep: f32,
    eos: EosF32,
}

/// The per-lane sums of particle i's pairs.
#[derive(Clone, Copy, Default)]
struct LaneSums {
    div: [f32; LANES],
    diff: [f32; LANES],
    ax: [f32; LANES],
    az: [f32; LANES],
    rx: [f32; LANES],
    rz: [f32; LANES],
    inside_count: [u32; LANES],
}

/// Where the chunks of particle i's list put what they compute: i's lane
/// sums, and the shares of its symmetric neighbours (`buf[j − base]`, with
/// `LANES` scratch slots from `spare` on).
struct ListOut<'a> {
    acc: LaneSums,
    buf: &'a mut [PairSums],
    base: usize,
    spare: usize,
}

/// Half a chunk: the lanes computed of a list's last chunk when it holds
/// at most this many entries.
const HALF: usize = LANES / 2;

/// A chunk of [`chunk_lanes`] with no symmetric entry: its shares are zero
/// and go nowhere.
const GIVE_NONE: u8 = 0;
/// A chunk of [`chunk_lanes`] with symmetric entries and others: each
/// lane's share is scattered, zero for the others.
const GIVE_SOME: u8 = 1;
/// A chunk of [`chunk_lanes`] of symmetric entries only: every lane's share
/// is scattered to its neighbour (the factor 1 of [`GIVE_SOME`] left out).
const GIVE_ALL: u8 = 2;

/// One chunk of [`LANES`] list entries of particle i (see [`fluid_pairs`]).
/// `GIVE`: which of the chunk's entries are symmetric ([`GIVE_NONE`],
/// [`GIVE_SOME`], [`GIVE_ALL`]), whose shares are scattered into `buf`.
/// `REPEL`: the chunk may hold first-layer wall particles; without it no
/// lane is one, so their velocity and volume are taken as they are and the
/// repulsion (zero) is not computed. `W`: the lanes computed, [`LANES`] or
/// the first 4 (a list's last chunk with at most 4 entries: its other
/// lanes are copies of i, whose terms are zero and whose shares go to
/// scratch slots, so leaving them out changes no bit). `FUSED`: products
/// and sums by fused multiply-add where the CPU has it ([`mul_add`]).
#[inline(always)]
fn chunk_lanes<
    M: Moves,
    const SEVEN: bool,
    const FUSED: bool,
    const GIVE: u8,
    const REPEL: bool,
    const W: usize,
>(
    moves: M,
    v: &PairView,
    c: &ChunkConsts,
    chunk: &[u32],
    out: &mut ListOut,
) {
    let ListOut {
        acc,
        buf,
        base,
        spare,
    } = out;
    let (base, spare) = (*base, *spare);
    let eos = &c.eos;
    let (xi, zi, ui, wi, dev_i, vol_i) = (c.xi, c.zi, c.ui, c.wi, c.dev_i, c.vol_i);
    let idx: [usize; W] = std::array::from_fn(|l| entry_index(chunk[l]));
    let sym: [bool; W] = std::array::from_fn(|l| chunk[l] & SYMMETRIC != 0);
    let q = moves.gather(v.packed, &idx);
    let fma = mul_add::<FUSED>;
    let mut dx = [0.0f32; W];
    let mut dz = [0.0f32; W];
    let mut e = [0.0f32; W];
    for l in 0..W {
        dx[l] = (xi - q.x[l]) as f32;
        dz[l] = (zi - q.z[l]) as f32;
        e[l] = -fma(dx[l], dx[l], dz[l] * dz[l]) * c.inv_d2;
    }
    let ex = exp_neg_lanes_f32::<FUSED, W>(e);
    // What each lane gives its neighbour (zero unless symmetric).
    let mut give = [[0.0f32; W]; 4];
    for l in 0..W {
        let r2 = fma(dx[l], dx[l], dz[l] * dz[l]);
        let inside = r2 < c.support2;
        acc.inside_count[l] += inside as u32 + (inside & sym[l]) as u32;
        let f = if inside { c.f0 * ex[l] } else { 0.0 };
        let first = REPEL && q.vol[l].is_sign_negative();
        // A first-layer wall particle carries its outward normal in the
        // velocity slots (walls are at rest).
        let (uj, wj) = if first { (0.0, 0.0) } else { (q.u[l], q.w[l]) };
        let vol_j = q.vol[l].abs();
        let (rho_j, p_j, roc2_j) = eos.fields::<SEVEN, FUSED>(q.dev[l]);
        let r = r2.sqrt();
        // Continuity: ρ_i Σ V_j (u_i − u_j)·∇_i W_ij; for j the same
        // with V_i (both factors change sign).
        let cont = fma(ui - uj, dx[l], (wi - wj) * dz[l]) * f;
        acc.div[l] = fma(vol_j, cont, acc.div[l]);
        // Diffusion, n_ij·∇_i W_ij = −F r (n_ij = −x_ij / r), with Π_ij
        // (9); antisymmetric (Π_ji = −Π_ij).
        let pi = hydrostatic_correction(c.half_g, c.roc2_i, roc2_j, dz[l]);
        let cmax = eos.max_sound_speed::<SEVEN>(dev_i, q.dev[l]);
        let dterm = pair_term(cmax, 1.0, dev_i, q.dev[l], pi, -f * r);
        acc.diff[l] = fma(vol_j, dterm, acc.diff[l]);
        // Hu–Adams (10): equal and opposite.
        let pt = pair_pressure(c.rho_i, rho_j, c.p_i, p_j);
        let ff = pair_force_factor(c.vol_i2, vol_j, pt, f);
        acc.ax[l] = fma(ff, dx[l], acc.ax[l]);
        acc.az[l] = fma(ff, dz[l], acc.az[l]);
        if GIVE == GIVE_SOME {
            let s = if sym[l] { 1.0 } else { 0.0 };
            give[0][l] = s * vol_i * cont;
            give[1][l] = -s * vol_i * dterm;
            give[2][l] = -s * ff * dx[l];
            give[3][l] = -s * ff * dz[l];
        } else if GIVE == GIVE_ALL {
            give[0][l] = vol_i * cont;
            give[1][l] = -vol_i * dterm;
            give[2][l] = -ff * dx[l];
            give[3][l] = -ff * dz[l];
        }
        if REPEL {
            // Repulsion from first-layer wall particles: radial from the
            // node, or along its outward normal for a particle behind it.
            let near = first && r2 < c.r02 && r2 > 0.0;
            let rs = if r2 > 0.0 { r } else { 1.0 };
            let mag = if near {
                repulsion_magnitude(r, c.inv_r0, c.a_rep)
            } else {
                0.0
            };
            let [ra, rb] = repulsion_acceleration(mag, dx[l], dz[l], rs, [q.u[l], q.w[l]]);
            acc.rx[l] += ra;
            acc.rz[l] += rb;
        }
    }
    if GIVE == GIVE_SOME {
        // A lane that gives nothing adds its zeros to a scratch slot of its
        // own at the end of `buf`, so such lanes do not queue on one slot.
        let slot = std::array::from_fn(|l| if sym[l] { idx[l] - base } else { spare + l });
        moves.scatter(buf, &slot, &give);
    } else if GIVE == GIVE_ALL {
        let slot = std::array::from_fn(|l| idx[l] - base);
        moves.scatter(buf, &slot, &give);
    }
}

/// [`chunk_lanes`] of the kind of the chunk whose first `W` lanes are the
/// list entries from `lo` on, given the list's `count` entries of which the
/// first `shared` are [`SYMMETRIC`] (`[lo, count, shared]`).
#[inline(always)]
fn chunk_of_kind<M: Moves, const SEVEN: bool, const FUSED: bool, const W: usize>(
    moves: M,
    v: &PairView,
    c: &ChunkConsts,
    chunk: &[u32],
    [lo, count, shared]: [usize; 3],
    out: &mut ListOut,
) {
    let hi = lo + W;
    let other = lo.max(shared) < hi.min(count);
    if hi <= shared {
        chunk_lanes::<M, SEVEN, FUSED, GIVE_ALL, false, W>(moves, v, c, chunk, out);
    } else if lo >= shared {
        chunk_lanes::<M, SEVEN, FUSED, GIVE_NONE, true, W>(moves, v, c, chunk, out);
    } else if other {
        chunk_lanes::<M, SEVEN, FUSED, GIVE_SOME, true, W>(moves, v, c, chunk, out);
    } else {
        chunk_lanes::<M, SEVEN, FUSED, GIVE_SOME, false, W>(moves, v, c, chunk, out);
    }
}

/// The pairs of fluid particle `i`'s list: continuity (7) with Ferrari
/// diffusion and Π_ij, momentum (10), and the wall repulsion. A
/// [`SYMMETRIC`] entry j is computed once for both particles: i keeps its
/// terms, and j's (the same terms with V_i for V_j, and the antisymmetric
/// ones negated) are added to `buf[j − base]`. `buf[i − base]` holds what
/// earlier particles gave i; it is read at the end. `own` is i's ρ, p and
/// ρ/c² ([`EosF32::fields`] of its ρ − ρ0, which the caller takes for a
/// whole column ahead of its pairs); `moves` gathers and scatters the
/// chunks.
///
/// Neighbours go [`LANES`] at a time: each lane gathers one neighbour, the
/// arithmetic is branch-free (pairs beyond the support are masked, not
/// skipped) so the compiler can vectorise it, and each lane keeps its own
/// sums, added in a fixed order at the end. The list is padded with `i`
/// itself ([`NeighbourList::padded`]), whose terms are exactly zero
/// (x_ii = 0); a lane that gives nothing to its neighbour adds zeros to one
/// of the [`LANES`] scratch slots at the end of `buf` instead.
#[inline(always)]
pub fn fluid_pairs<M: Moves, const SEVEN: bool, const FUSED: bool>(
    moves: M,
    v: &PairView,
    prm: &Params,
    i: usize,
    own: [f32; 4],
    buf: &mut [PairSums],
    base: usize,
) -> Partial {
    let k = &prm.kernel;
    let eos = EosF32::new(&prm.eos);
    let pi_ = v.packed[i];
    let (xi, zi, ui, wi) = (pi_.x(), pi_.z(), pi_.u(), pi_.w());
    let (dev_i, vol_i) = (pi_.rho_dev(), pi_.vol());
    let [rho_i, p_i, roc2_i, _] = own;
    let corr = if prm.hydrostatic_correction { 1.0 } else { 0.0 };
    let rep = if prm.repulsion { 1.0 } else { 0.0 };
    let half_g = (0.5 * prm.g * corr) as f32;
    let vol_i2 = vol_i * vol_i;
    let f0 = (-2.0 * k.phi * k.inv_d2) as f32;
    let inv_d2 = k.inv_d2 as f32;
    let support2 = k.support2 as f32;
    let (r0, a_rep) = (prm.repulsion_r0, (prm.repulsion_a * rep) as f32);
    let r02 = (r0 * r0) as f32;
    let inv_r0 = (1.0 / r0) as f32;
    let (list, pads) = v.nbrs.padded(i);
    let c = ChunkConsts {
        xi,
        zi,
        ui,
        wi,
        dev_i,
        vol_i,
        rho_i,
        p_i,
        roc2_i,
        half_g,
        vol_i2,
        f0,
        inv_d2,
        support2,
        r02,
        inv_r0,
        a_rep,
        eos,
    };
    let spare = buf.len() - LANES;
    let mut out = ListOut {
        acc: LaneSums::default(),
        buf,
        base,
        spare,
    };
    let (count, shared) = v.nbrs.sizes(i);
    // Copies of i the loop computes (whose pair counts come off).
    let mut pads = pads;
    for (k, chunk) in list.chunks_exact(LANES).enumerate() {
        // A fluid list holds the fluid ahead (symmetric) first, then the
        // walls and buffers, then copies of i: a chunk with no symmetric
        // entry gives nothing, one with no other entry but i has no wall
        // to repel from. Each kind of chunk runs the general lane code with
        // the terms that are zero for it left out, so the bits are those of
        // the general code.
        let lo = k * LANES;
        let at = [lo, count, shared];
        if count - lo <= HALF {
            // The last chunk, at most half of it entries: its first half only.
            pads -= LANES - HALF;
            chunk_of_kind::<M, SEVEN, FUSED, HALF>(moves, v, &c, chunk, at, &mut out);
        } else {
            chunk_of_kind::<M, SEVEN, FUSED, LANES>(moves, v, &c, chunk, at, &mut out);
        }
    }
    let LaneSums {
        div,
        diff,
        ax,
        az,
        rx,
        rz,
        inside_count,
    } = out.acc;
    let buf = out.buf;
    let sum = lane_sum;
    let mine = buf[i - base];
    Partial {
        sums: [
            sum(div) + mine[0] as f64,
            sum(diff) + mine[1] as f64,
            sum(ax) + mine[2] as f64,
            sum(az) + mine[3] as f64,
        ],
        rep: [sum(rx), sum(rz)],
        rho: rho_i as f64,
        pairs: inside_count.iter().sum::<u32>() - pads as u32,
    }
}

/// A neighbour's packed fields in double precision, for the reference.
#[cfg(test)]
struct Reference {
    x: f64,
    z: f64,
    u: f64,
    w: f64,
    rho: f64,
    rho_dev: f64,
    p: f64,
    vol: f64,
    c: f64,
    roc2: f64,
    first: bool,
}

/// The straightforward one-pair-at-a-time form of the pair pass for
/// particle i, in double precision (from the same packed values), over
/// every other particle (no lists), each pair seen from i: the reference
/// the symmetric lane form is tested against.
#[cfg(test)]
fn fluid_rates_reference(v: &PairView, prm: &Params, i: usize) -> Rates {
    let k = &prm.kernel;
    let e = &prm.eos;
    let unpack = |p: &Packed| {
        let rho = e.rho0 + p.rho_dev() as f64;
        let c = e.sound_speed(rho);
        Reference {
            x: p.x(),
            z: p.z(),
            u: p.u() as f64,
            w: p.w() as f64,
            rho,
            rho_dev: p.rho_dev() as f64,
            p: e.pressure(rho),
            vol: p.vol() as f64,
            c,
            roc2: rho / (c * c),
            first: p.first(),
        }
    };
    let me = unpack(&v.packed[i]);
    let (xi, zi, ui, wi) = (me.x, me.z, me.u, me.w);
    let (rho_i, dev_i, p_i, vol_i, c_i, roc2_i) = (me.rho, me.rho_dev, me.p, me.vol, me.c, me.roc2);
    let corr = if prm.hydrostatic_correction { 1.0 } else { 0.0 };
    let diffusion = if prm.density_diffusion { 1.0 } else { 0.0 };
    let half_g = 0.5 * prm.g * corr;
    let vol_i2 = vol_i * vol_i;
    let mut div = 0.0;
    let mut diff = 0.0;
    let mut ax = 0.0;
    let mut az = 0.0;
    let mut rx = 0.0;
    let mut rz = 0.0;
    let mut pairs = 0u32;
    for j in (0..v.packed.len()).filter(|&j| j != i) {
        let q = unpack(&v.packed[j]);
        let dx = xi - q.x;
        let dz = zi - q.z;
        let r2 = dx * dx + dz * dz;
        if r2 >= k.support2 {
            continue;
        }
        pairs += 1;
        let gf = k.grad_factor(r2);
        let vol_j = q.vol;
        // Continuity: ρ_i Σ V_j (u_i − u_j)·∇_i W_ij (a first-layer wall
        // particle is at rest; its velocity slots hold its normal).
        let (uj, wj) = if q.first { (0.0, 0.0) } else { (q.u, q.w) };
        div += vol_j * ((ui - uj) * dx + (wi - wj) * dz) * gf;
        // Diffusion, n_ij·∇_i W_ij = −F r (n_ij = −x_ij / r), with Π_ij (9).
        let r = r2.sqrt();
        let pi = hydrostatic_correction(half_g, roc2_i, q.roc2, zi - q.z);
        diff += pair_term(c_i.max(q.c), vol_j, dev_i, q.rho_dev, pi, -gf * r);
        // Hu–Adams (10).
        let pt = pair_pressure(rho_i, q.rho, p_i, q.p);
        let ff = pair_force_factor(vol_i2, vol_j, pt, gf);
        ax += ff * dx;
        az += ff * dz;
        let r0 = prm.repulsion_r0;
        if q.first && prm.repulsion && r2 < r0 * r0 && r2 > 0.0 {
            let mag = repulsion_magnitude(r, 1.0 / r0, prm.repulsion_a);
            let [ra, rb] = repulsion_acceleration(mag, dx, dz, r, [q.u, q.w]);
            rx += ra;
            rz += rb;
        }
    }
    let inv_m = 1.0 / v.mass[i];
    Rates {
        drho: rho_i * div - diffusion * diff,
        du: -ax * inv_m + rx,
        dw: -az * inv_m + rz - prm.g,
        pairs,
    }
}

/// The pair pass over one cell column, particles `cols[0]..cols[1]`, whose
/// symmetric partners lie in the column itself or the next one to the
/// right, `cols[1]..cols[2]`: each particle's [`Partial`] into `out` (all
/// of them were fluid when the lists were built; the rates use the fluid's
/// only), and what the column gave the next one into
/// `right` (the next column's own pass gives nothing to this one, so the
/// columns can run in any order, and in parallel). `buf` is scratch.
/// Compiled once per CPU feature level and dispatched at run time (AVX2
/// where the CPU has it); the AVX2 and AVX-512 versions use fused
/// multiply-add, so they give the same bits, and the versions for CPUs
/// without FMA round each product and sum apart ([`mul_add`]).
#[multiversion(targets(
    "x86_64+avx512f+avx512dq+avx512vl+avx2+avx+fma",
    "x86_64+avx2+avx+fma",
    "x86_64+avx"
))]
pub fn fluid_pairs_column(
    v: &PairView,
    prm: &Params,
    cols: [usize; 3],
    out: &mut [Partial],
    right: &mut [PairSums],
    buf: &mut Vec<PairSums>,
) {
    #[cfg(target_arch = "x86_64")]
    {
        let target = multiversion::target::selected_target!();
        if target.supports_feature_str("avx") {
            if let Some(avx) = lanes::Avx::detect() {
                return if target.supports_feature_str("fma") {
                    column_pairs::<_, true>(avx, v, prm, cols, out, right, buf)
                } else {
                    column_pairs::<_, false>(avx, v, prm, cols, out, right, buf)
                };
            }
        }
    }
    column_pairs::<_, false>(lanes::Sse, v, prm, cols, out, right, buf)
}

/// [`fluid_pairs_column`] with the chunks' records moved by `moves`, fused
/// multiply-add if `FUSED`.
#[inline(always)]
fn column_pairs<M: Moves, const FUSED: bool>(
    moves: M,
    v: &PairView,
    prm: &Params,
    cols: [usize; 3],
    out: &mut [Partial],
    right: &mut [PairSums],
    buf: &mut Vec<PairSums>,
) {
    let seven = prm.eos.is_seven();
    let [a, b, c] = cols;
    let sums = c - a + LANES;
    // The shares start at zero; the own fields are all written below.
    if buf.len() < sums + (b - a) {
        buf.resize(sums + (b - a), [0.0; 4]);
    }
    buf[..sums].fill([0.0; 4]);
    let (buf, own) = buf.split_at_mut(sums);
    let own = &mut own[..b - a];
    // The fields each particle's pairs need of its own EOS (ρ, p, ρ/c²),
    // for the whole column first: some 20 dependent operations a particle,
    // independent from one particle to the next, are then off the chain
    // that leads into its pairs.
    let eos = EosF32::new(&prm.eos);
    for (o, p) in own.iter_mut().zip(&v.packed[a..b]) {
        let (rho, p, roc2) = if seven {
            eos.fields::<true, FUSED>(p.rho_dev())
        } else {
            eos.fields::<false, FUSED>(p.rho_dev())
        };
        *o = [rho, p, roc2, 0.0];
    }
    for ((k, r), &own) in out.iter_mut().enumerate().zip(&*own) {
        let i = a + k;
        // Every particle of the span was fluid when the lists were built;
        // one turned outflow since still gives its partners their share
        // (its own sums go unused).
        *r = if seven {
            fluid_pairs::<M, true, FUSED>(moves, v, prm, i, own, buf, a)
        } else {
            fluid_pairs::<M, false, FUSED>(moves, v, prm, i, own, buf, a)
        };
    }
    right.copy_from_slice(&buf[b - a..c - a]);
}

/// The rates of every particle (zero for all but fluid) by the pair pass
/// ([`fluid_pairs_column`], column by column, serially), for tests and
/// checks; the simulation runs the columns in parallel.
pub fn fluid_rates_all(v: &PairView, grid: &CellGrid, prm: &Params) -> Vec<Rates> {
    rates_all_by(v, grid, prm, fluid_pairs_column)
}

/// [`fluid_rates_all`] with `column` as the pair pass of a column (a test
/// runs the version for CPUs without FMA through it).
fn rates_all_by<F>(v: &PairView, grid: &CellGrid, prm: &Params, column: F) -> Vec<Rates>
where
    F: Fn(&PairView, &Params, [usize; 3], &mut [Partial], &mut [PairSums], &mut Vec<PairSums>),
{
    let n = v.packed.len();
    let mut partial = vec![Partial::default(); n];
    let mut left = vec![[0.0f32; 4]; n];
    let mut buf = Vec::new();
    for [a, b, c] in grid.column_spans() {
        let mut right = vec![[0.0f32; 4]; c - b];
        column(v, prm, [a, b, c], &mut partial[a..b], &mut right, &mut buf);
        left[b..c].copy_from_slice(&right);
    }
    (0..n)
        .map(|i| match v.kind[i] {
            Kind::Fluid => partial[i].rates(&left[i], prm, v.mass[i]),
            _ => Rates::default(),
        })
        .collect()
}

/// The code path [`fluid_pairs_column`] runs on this CPU: `avx512`, `avx2`,
/// `avx` or `baseline`. Logged at initialization, so that runs on two
/// platforms can be checked to have taken the same one.
pub fn simd_path() -> &'static str {
    ["baseline", "avx", "avx2", "avx512"][simd_level()]
}

/// The index into [`simd_path`]'s names of the target the run-time
/// dispatch picks: the same target list as [`fluid_pairs_column`], so the
/// same choice.
#[multiversion(targets(
    "x86_64+avx512f+avx512dq+avx512vl+avx2+avx+fma",
    "x86_64+avx2+avx+fma",
    "x86_64+avx"
))]
fn simd_level() -> usize {
    let t = multiversion::target::selected_target!();
    ["avx", "avx2", "avx512f"]
        .iter()
        .filter(|f| t.supports_feature_str(f))
        .count()
}

/// Pressure extrapolation for a wall or inflow-buffer particle `i`, the
/// hydrostatic form (11): returns `(Σ_f (p_f + ρ_f g (z_f − z_i)) W V_f, Σ_f W V_f)`
/// over fluid neighbours f; the caller divides (and decides what an empty
/// or weak support means).
#[inline]
pub fn extrapolated_pressure(v: &View, prm: &Params, i: usize) -> (f64, f64) {
    let k = &prm.kernel;
    let (xi, zi) = (v.x[i], v.z[i]);
    let mut num = 0.0;
    let mut den = 0.0;
    for &j in v.nbrs.of(i) {
        let j = j as usize;
        if v.kind[j] != Kind::Fluid {
            continue;
        }
        let dx = xi - v.x[j];
        let dz = zi - v.z[j];
        let r2 = dx * dx + dz * dz;
        if r2 >= k.support2 {
            continue;
        }
        let wv = k.w(r2) * v.vol[j];
        num += (v.p[j] + v.rho[j] * prm.g * (v.z[j] - zi)) * wv;
        den += wv;
    }
    (num, den)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Hu–Adams sum reproduces ∇p/ρ of a linear pressure field at an
    /// (tolerance 0.5 %: the lattice first moment of the truncated kernel, see
    /// the kernel tests)
    /// interior lattice particle, and the continuity sum the divergence of a
    /// linear velocity field.
    #[test]
    fn linear_fields_are_differentiated_exactly_enough() {
        let dx = 0.01;
        let n = 15;
        let (mut x, mut z) = (Vec::new(), Vec::new());
        for j in 0..n {
            for i in 0..n {
                x.push(i as f64 * dx);
                z.push(j as f64 * dx);
            }
        }
        let m = x.len();
        let rho0 = 1000.0;
        let (b, c) = (300.0, -9810.0); // ∂p/∂x, ∂p/∂z
        let (ux, wz) = (0.7, -0.2); // u = ux·x, w = wz·z: div = ux + wz
        let p: Vec<f64> = (0..m).map(|k| 5000.0 + b * x[k] + c * z[k]).collect();
        let u: Vec<f64> = x.iter().map(|&v| ux * v).collect();
        let w: Vec<f64> = z.iter().map(|&v| wz * v).collect();
        // Density from the EOS (the pair loop derives p from ρ), and the mass
        // that keeps every volume dx².
        let eos = Eos::new(rho0, 30.0, 7.0);
        let rho_of = |p: &[f64]| p.iter().map(|&v| eos.density(v)).collect::<Vec<f64>>();
        let rho = rho_of(&p);
        let mass: Vec<f64> = rho.iter().map(|r| r * dx * dx).collect();
        let vol = vec![dx * dx; m];
        let kind = vec![Kind::Fluid; m];
        let kernel = Kernel::new(dx, 3.0);
        let mut grid = CellGrid::new([-0.05, 0.2], [-0.05, 0.2], kernel.support() + 0.25 * dx);
        let mut order = Vec::new();
        grid.sort(&x, &z, &kind, &mut order);
        let perm = |v: &Vec<f64>| order.iter().map(|&k| v[k]).collect::<Vec<f64>>();
        let (x, z, p, u, w) = (perm(&x), perm(&z), perm(&p), perm(&u), perm(&w));
        let (rho, mass) = (perm(&rho), perm(&mass));
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let mut nbrs = NeighbourList::default();
        let reach2 = |_| (kernel.support() + 0.25 * dx).powi(2);
        assert!(nbrs.build(&pool, &grid, &x, &z, &kind, reach2).is_none());
        let pk = |rho: &[f64]| {
            (0..m)
                .map(|k| Packed::new([x[k], z[k]], [u[k], w[k]], rho[k], rho0, vol[k], false))
                .collect::<Vec<_>>()
        };
        let packed = pk(&rho);
        let v = View {
            packed: &packed,
            grid: &grid,
            nbrs: &nbrs,
            x: &x,
            z: &z,
            u: &u,
            w: &w,
            rho: &rho,
            mass: &mass,
            kind: &kind,
            p: &p,
            vol: &vol,
        };
        let prm = Params {
            kernel,
            eos,
            g: 0.0,
            hydrostatic_correction: false,
            density_diffusion: false,
            repulsion: false,
            repulsion_r0: 0.5 * dx,
            repulsion_a: 0.0,
        };
        let centre = (0..m)
            .find(|&k| (x[k] - 0.07).abs() < 1e-9 && (z[k] - 0.07).abs() < 1e-9)
            .unwrap();
        let r = fluid_rates_all(&v.pairs(), &grid, &prm)[centre];
        // The single-precision lane form agrees with the double-precision
        // one-pair-at-a-time form everywhere, with gravity, Π, diffusion and
        // repulsion switched on, to f32 rounding of the terms: scales
        // p/(ρ0 dx) for the accelerations and ρ0 · 1/s for Dρ/Dt.
        // Every fifth particle a first-layer wall particle (no rates, no
        // symmetric pairs, repulsion for its fluid neighbours), sorted into
        // the grid's class order; densities off ρ0, positions jittered.
        let kind_w: Vec<Kind> = (0..m)
            .map(|k| {
                if k % 5 == 0 {
                    Kind::WallFirst
                } else {
                    Kind::Fluid
                }
            })
            .collect();
        let mut grid_w = grid.clone();
        let mut order_w = Vec::new();
        grid_w.sort(&x, &z, &kind_w, &mut order_w);
        let first: Vec<Packed> = order_w
            .iter()
            .map(|&k| {
                let q = &packed[k];
                // Jitter in both directions, from many values, so no pair
                // sits exactly at the support's edge (where the f32 and f64
                // tests may disagree).
                let jitter = |a: usize| 0.16 * dx * (((k * a) % 1009) as f64 / 1009.0 - 0.5);
                Packed::new(
                    [q.x() + jitter(104729), q.z() + jitter(7919)],
                    [q.u() as f64, q.w() as f64],
                    rho0 + rho0 * 1e-3 * ((k * 7919) % 13) as f64,
                    rho0,
                    q.vol() as f64,
                    kind_w[k] == Kind::WallFirst,
                )
            })
            .collect();
        let by_w = |v: &[f64]| order_w.iter().map(|&k| v[k]).collect::<Vec<f64>>();
        let (x_w, z_w, mass_w) = (by_w(&x), by_w(&z), by_w(&mass));
        let kind_w: Vec<Kind> = order_w.iter().map(|&k| kind_w[k]).collect();
        let mut nbrs_w = NeighbourList::default();
        assert!(nbrs_w
            .build(&pool, &grid_w, &x_w, &z_w, &kind_w, reach2)
            .is_none());
        let vf = View {
            packed: &first,
            kind: &kind_w,
            nbrs: &nbrs_w,
            mass: &mass_w,
            ..v
        };
        let full = Params {
            g: 9.81,
            hydrostatic_correction: true,
            density_diffusion: true,
            repulsion: true,
            repulsion_a: 50.0,
            ..prm
        };
        let (acc_scale, rho_scale) = (5000.0 / (rho0 * dx), rho0);
        let mut worst: [f64; 2] = [0.0; 2];
        let all = fluid_rates_all(&vf.pairs(), &grid_w, &full);
        // The version for CPUs without FMA (each product and sum rounded
        // apart), which this CPU's dispatch may not pick, against the same
        // reference.
        let split = rates_all_by(
            &vf.pairs(),
            &grid_w,
            &full,
            |v: &PairView, p: &Params, c, o: &mut [Partial], r: &mut [PairSums], b: &mut Vec<_>| {
                column_pairs::<_, false>(lanes::Sse, v, p, c, o, r, b)
            },
        );
        let mut pair_counts = [0u32; 3];
        for k in (0..m).filter(|&k| kind_w[k] == Kind::Fluid) {
            let b = fluid_rates_reference(&vf.pairs(), &full, k);
            let s = split[k];
            worst[0] = worst[0].max((s.drho - b.drho).abs() / rho_scale);
            for (x, y) in [(s.du, b.du), (s.dw, b.dw)] {
                worst[1] = worst[1].max((x - y).abs() / acc_scale);
            }
            pair_counts[2] += s.pairs;
            let a = all[k];
            // A symmetric pair is counted twice by its first particle.
            pair_counts[0] += a.pairs;
            pair_counts[1] += b.pairs;
            worst[0] = worst[0].max((a.drho - b.drho).abs() / rho_scale);
            for (x, y) in [(a.du, b.du), (a.dw, b.dw)] {
                worst[1] = worst[1].max((x - y).abs() / acc_scale);
            }
        }
        assert_eq!(pair_counts[0], pair_counts[1]);
        assert_eq!(pair_counts[2], pair_counts[1]);
        assert!(worst[0] < 1e-5 && worst[1] < 2e-6, "{worst:?}");
        let rho_c = rho[centre];
        assert!(
            (r.du + b / rho_c).abs() < 5e-3 * (b / rho_c).abs(),
            "du {} vs {}",
            r.du,
            -b / rho_c
        );
        assert!(
            (r.dw + c / rho_c).abs() < 5e-3 * (c / rho_c).abs(),
            "dw {} vs {}",
            r.dw,
            -c / rho_c
        );
        let div = -r.drho / rho_c;
        assert!(
            (div - (ux + wz)).abs() < 5e-3 * (ux + wz).abs(),
            "div {div}"
        );
        let centre_pairs = fluid_rates_reference(&v.pairs(), &prm, centre).pairs;
        assert!((24..=32).contains(&centre_pairs), "{centre_pairs}");
        // A constant field gives no force at all (exact lattice symmetry).
        let pc = vec![5000.0; m];
        let packed_c = pk(&rho_of(&pc));
        let vc = View {
            p: &pc,
            packed: &packed_c,
            ..v
        };
        let rc = fluid_rates_all(&vc.pairs(), &grid, &prm)[centre];
        // Zero to the f32 rounding of the pair terms.
        let scale = 5000.0 / (rho0 * dx);
        assert!(
            rc.du.abs() < 1e-6 * scale && rc.dw.abs() < 1e-6 * scale,
            "{} {}",
            rc.du,
            rc.dw
        );
    }
}
