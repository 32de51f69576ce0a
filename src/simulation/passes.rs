//! The passes of a step: the cell sort and neighbour lists with their
//! per-particle reach, the derived fields (EOS), the packed copy the pair
//! loop reads (with the walls' extrapolated pressure), the rates pass that
//! applies an RK4 stage, the step itself with its time-step limits, and the
//! failure check after it.

use super::fluid_blocks::{self, FluidBlocks, BLOCK};
use super::list_reuse::{closing_speed, grown, list_radius2, union, EMPTY_BOX, LIST_STEPS};
use super::phases::Laps;
use super::{affine, cells};
use super::{chunk_len, Simulation, StepInfo, SKIN_MARGIN};
use crate::error::{Error, Instability, Result};
use crate::sph::mahdavi2015_walls as walls;
use crate::sph::monaghan1994_eos::Eos;
use crate::sph::operators::{self, Derived, Packed, Partial, Rates, View};
use crate::sph::particles::{Kind, Particles};
use crate::sph::rk4;
use rayon::prelude::*;

impl Simulation {
    /// Sorts the particles by cell and rebuilds the neighbour lists.
    ///
    /// Without `reach`, every list reaches support + skin, and the lists are
    /// not kept beyond the next step. With `reach`, an upper bound of the
    /// time the lists are built for ([`LIST_STEPS`] steps' dt), particle i's
    /// list reaches support + 0.05 Δx + [`LIST_EXTRA`] Δx + [`LIST_SLACK`] ·
    /// reach · the closing speed of the 3 × 3 cells around i's (the
    /// farthest corner of their velocities' box from u_i), at most
    /// support + skin: that is the bound [`Self::lists_cover`] checks the
    /// relative motion against, and the 0.05 Δx ([`SKIN_MARGIN`]) covers the
    /// accelerations, as it does for the fixed skin ([`super::SKIN`] Δx ≥ 2
    /// max|u| dt + 0.05 Δx). Water that moves together gets short lists, so
    /// few neighbours beyond the support are visited. What the lists were
    /// built from is kept for [`Self::lists_cover`].
    pub(super) fn sort(&mut self, reach: Option<f64>) -> Result<()> {
        self.stale = false;
        self.ensure_buffers(self.p.len());
        let mut order = std::mem::take(&mut self.order);
        let (grid, p, scratch) = (&mut self.grid, &mut self.p, &mut self.scratch);
        self.pool.install(|| {
            grid.sort(&p.x, &p.z, &p.kind, &mut order);
            p.permute(&order, scratch);
        });
        self.order = order;
        let support = self.prm.kernel.support();
        let full = support + self.skin;
        let dx = self.dx;
        let g = &self.grid;
        let (x, z, u, w) = (&self.p.x, &self.p.z, &self.p.u, &self.p.w);
        // The box of the velocities in each cell (both classes: the
        // buffers move too), then over the 3 × 3 cells around it.
        let mut cell_velocities = std::mem::take(&mut self.cell_velocities);
        cell_velocities.clear();
        if reach.is_some() {
            let mut spans = Vec::new();
            let pool = &self.pool;
            cells::reduce(
                pool,
                g,
                &mut cell_velocities,
                &mut spans,
                EMPTY_BOX,
                |m, j| grown(m, [u[j], w[j]]),
            );
            let tmp = &mut self.scratch_cells;
            let dims = [g.nx, g.nz];
            // Read at the particles' cells only, which the spans hold.
            cells::union_3x3(
                pool,
                &mut cell_velocities,
                &mut spans,
                dims,
                tmp,
                EMPTY_BOX,
                union,
            );
        }
        // The radii, kept with the positions and kinds for
        // [`Self::lists_cover`] (and the saved state), with what that
        // check derives from them, in one pass.
        let mut built = std::mem::take(&mut self.built);
        if let Some(dt) = reach {
            let radius2 = |i: usize| {
                let (ix, iz) = g.cell_coords(x[i], z[i]);
                let around = &cell_velocities[g.cell_index(ix, iz)];
                list_radius2([support, full], dx, dt, closing_speed([u[i], w[i]], around))
            };
            let consts = self.record_consts();
            built.record(&self.pool, g, [x, z], &self.p.kind, radius2, consts);
        } else {
            built.r2.clear();
            built.r2.resize(x.len(), full * full);
        }
        let r2 = &built.r2;
        let over = self
            .nbrs
            .build(&self.pool, g, x, z, &self.p.kind, |i| r2[i]);
        built.reusable = reach.is_some();
        self.built = built;
        self.cell_velocities = cell_velocities;
        if let Some(i) = over {
            return Err(Error::Unstable {
                t: self.time,
                cause: Instability::Clustered {
                    at: [self.p.x[i], self.p.z[i]],
                    max_neighbours: crate::sph::neighbours::MAX_NEIGHBOURS - 1,
                },
            });
        }
        Ok(())
    }

    pub(super) fn view(&self) -> View<'_> {
        View {
            grid: &self.grid,
            nbrs: &self.nbrs,
            x: &self.p.x,
            z: &self.p.z,
            u: &self.p.u,
            w: &self.p.w,
            rho: &self.p.rho,
            mass: &self.p.mass,
            kind: &self.p.kind,
            p: &self.pres,
            vol: &self.vol,
            packed: &self.packed,
        }
    }

    /// Derived fields of the current state, for output and point sampling:
    /// [`Self::eos_pass`], [`Self::pack_pass`], then the walls' and inflow
    /// buffer's extrapolated density and pressure copied into the arrays.
    pub(super) fn derive(&mut self) {
        self.eos_pass();
        self.pack_pass(0);
        let p = &mut self.p;
        for (i, d) in self.extrapolated.iter().enumerate() {
            if p.kind[i].is_extrapolated() {
                p.rho[i] = d.rho;
                self.pres[i] = d.p;
                self.vol[i] = d.vol;
            }
        }
    }

    /// Fluid and outflow-buffer p and V from ρ (one parallel pass).
    fn eos_pass(&mut self) {
        let len = chunk_len(self.p.len());
        let eos = self.eos;
        let p = &self.p;
        affine::run(
            &self.pool,
            affine::chunk_pairs(&mut self.pres, &mut self.vol, len),
            |_| 1,
            |(c, (pres, vol))| {
                let span = c * len..c * len + pres.len();
                let (kind, rho, mass) =
                    (&p.kind[span.clone()], &p.rho[span.clone()], &p.mass[span]);
                let vol = &mut vol[..pres.len()];
                // Computed for every particle and kept for the fluid and
                // outflow ones, without a branch (so in vector lanes).
                for k in 0..pres.len() {
                    let (pk, vk) = eos.derived(rho[k], mass[k]);
                    let keep = matches!(kind[k], Kind::Fluid | Kind::Outflow);
                    pres[k] = if keep { pk } else { pres[k] };
                    vol[k] = if keep { vk } else { vol[k] };
                }
            },
        );
    }

    /// The packed copy the pair loop reads (one parallel pass), of every
    /// particle from `first` on (the fluid come first: from
    /// [`CellGrid::fluid_count`] on, the rest). Walls and
    /// inflow-buffer particles get their pressure by extrapolation from the
    /// fluid (11) and their density from the inverse EOS; it goes into the
    /// packed copy only, and [`Self::rates_pass`] copies it back. Within a
    /// step, [`Self::rates_pass`] packs the fluid and outflow particles it
    /// moves itself, so the later stages pack the rest only, less the walls
    /// with empty lists (their records stay those of the step's first
    /// packing).
    ///
    /// [`CellGrid::fluid_count`]: crate::sph::neighbours::CellGrid::fluid_count
    fn pack_pass(&mut self, first: usize) {
        let len = chunk_len(self.p.len() - first);
        let eos = self.eos;
        let prm = self.prm;
        let inflow_top = self
            .open
            .inflow
            .as_ref()
            .map(|f| f.bed + f.rows as f64 * self.dx)
            .unwrap_or(0.0);
        let rho0 = eos.rho0;
        let rho_dry = eos.density(0.0);
        // A wall particle with an empty list has no fluid within its
        // support while the lists hold (about 44 % of the walls in case D
        // at H/Δx 80): the step's first packing gave it the record of
        // p = 0, which its later stages keep.
        let keep_dry = first > 0;
        let mut packed = std::mem::take(&mut self.packed);
        let mut extrapolated = std::mem::take(&mut self.extrapolated);
        {
            let v = self.view();
            let (normals, ids) = (&self.wall_normal, &self.p.id);
            affine::run(
                &self.pool,
                affine::chunk_pairs(&mut packed[first..], &mut extrapolated[first..], len),
                |_| 1,
                |(c, (out, ext))| {
                    for (k, (q, e)) in out.iter_mut().zip(ext.iter_mut()).enumerate() {
                        let i = first + c * len + k;
                        let kind = v.kind[i];
                        if keep_dry && kind.is_wall() && v.nbrs.sizes(i).0 == 0 {
                            continue;
                        }
                        let (rho, vol) = if kind.is_extrapolated() {
                            let (num, den) = operators::extrapolated_pressure(&v, &prm, i);
                            let (pw, rho) = if kind == Kind::Inflow {
                                // Buffer particles beyond the fluid's reach keep
                                // the hydrostatic pressure of the inflow depth.
                                let pw = if den > 0.05 {
                                    num / den
                                } else {
                                    eos.rho0 * prm.g * (inflow_top - v.z[i])
                                };
                                (pw, eos.density(pw))
                            } else if den > 0.0 {
                                (num / den, eos.density(num / den))
                            } else {
                                // No fluid within the support (about half
                                // the walls in case D): the density of p = 0,
                                // taken once for the pass.
                                (0.0, rho_dry)
                            };
                            let (_, vol) = eos.derived(rho, v.mass[i]);
                            *e = Derived { rho, p: pw, vol };
                            (rho, vol)
                        } else {
                            (v.rho[i], v.vol[i])
                        };
                        // A first-layer wall particle (at rest) carries
                        // its repulsion's direction in the velocity slots.
                        let vel = if kind == Kind::WallFirst {
                            normals.get(ids[i] as usize).copied().unwrap_or([0.0; 2])
                        } else {
                            [v.u[i], v.w[i]]
                        };
                        *q = Packed::new(
                            [v.x[i], v.z[i]],
                            vel,
                            rho,
                            rho0,
                            vol,
                            kind == Kind::WallFirst,
                        );
                    }
                },
            );
        }
        self.extrapolated = extrapolated;
        self.packed = packed;
    }

    /// The pair pass (one parallel pass over the cell columns): each pair
    /// computed once, for both particles ([`operators::fluid_pairs_column`]).
    /// A column's symmetric partners lie in the column itself or the next
    /// one to the right, so each column task writes its own particles'
    /// [`Partial`]s and its gift to the next column (`left` of that
    /// column), and nothing else: no two tasks write the same place, and
    /// each sum is added in an order fixed by the particles' order, whatever
    /// the thread count.
    fn pair_pass(&mut self) {
        let n = self.p.len();
        let pv = operators::PairView {
            nbrs: &self.nbrs,
            kind: &self.p.kind,
            mass: &self.p.mass,
            packed: &self.packed,
        };
        let prm = self.prm;
        // The first column has none to its left.
        let first = self.grid.column_spans().next().map_or(0, |[_, b, _]| b);
        self.left[..first].iter_mut().for_each(|b| *b = [0.0; 4]);
        let mut tasks = Vec::with_capacity(self.grid.nx);
        let (mut own, mut next) = (&mut self.partial[..n], &mut self.left[first..n]);
        for [a, b, c] in self.grid.column_spans() {
            let (mine, rest) = std::mem::take(&mut own).split_at_mut(b - a);
            own = rest;
            let (right, rest) = std::mem::take(&mut next).split_at_mut(c - b);
            next = rest;
            if a == b {
                // No fluid: nothing to give (and no task to schedule).
                right.iter_mut().for_each(|g| *g = [0.0; 4]);
            } else {
                tasks.push(([a, b, c], mine, right));
            }
        }
        // One item per column, split among the threads by their fluid
        // ([`affine::run`]): the fluid may fill a few columns only (a dam
        // break's first quarter), which a split by count would leave on one
        // thread (measured with rayon's halving: 1.27× on 2 threads). Each
        // item has a buffer of its own, kept from pass to pass. (Items in
        // order of their fluid, most first, were 7 % slower at H/Δx 20 on
        // 2 threads: consecutive columns share their particles in cache.)
        let bufs = &mut self.column_bufs;
        if bufs.len() < tasks.len() {
            bufs.resize_with(tasks.len(), Vec::new);
        }
        let items: Vec<_> = tasks.into_iter().zip(bufs.iter_mut()).collect();
        affine::run(
            &self.pool,
            items,
            |(([a, b, _], _, _), _)| b - a,
            |((span, out, right), buf)| {
                operators::fluid_pairs_column(&pv, &prm, span, out, right, buf)
            },
        );
    }

    /// One parallel pass: with `compute`, the rates of every fluid particle
    /// from the pair pass's sums (run first); the extrapolated density and
    /// pressure copied into the arrays; and, given a stage, that stage
    /// applied to each moving particle (with the EOS of its new density,
    /// unless it is the last stage). Returns the ordered pairs evaluated,
    /// max |a|² over the fluid and, in the step's last stage, the first
    /// particle's failure in index order ([`FailureBounds`]), each chunk's
    /// particles checked once it has moved them. Without `compute`, the
    /// rates of the last pass are applied again. A pass of the step's
    /// first stage sets y0 ← state first, or, `again`, state ← y0 (the
    /// first stage applied again, with another dt). The pair pass's time
    /// and the rest's go to their phases.
    fn rates_pass(
        &mut self,
        compute: bool,
        stage: Option<rk4::Stage>,
        again: bool,
        laps: &mut Laps,
    ) -> (u64, f64, Option<Instability>) {
        if compute {
            self.pair_pass();
            laps.lap(&mut self.phases.pairs);
        }
        let len = chunk_len(self.p.len());
        let eos = self.eos;
        let rho0 = eos.rho0;
        let prm = self.prm;
        // The step's last stage checks what it has moved for failure.
        let check = stage.is_some_and(|st| st.is_last());
        let bounds = failure_bounds(&self.scene, self.eos, self.domain, self.dx);
        let Particles {
            x,
            z,
            u,
            w,
            rho,
            mass,
            kind,
            id,
            ..
        } = &mut self.p;
        let (kind, mass, id) = (&*kind, &*mass, &*id);
        let (partial, left) = (&self.partial, &self.left);
        let [y0x, y0z, y0u, y0w, y0r] = &mut self.y0;
        let ext = &self.extrapolated;
        let [ax, az, au, aw, ar] = &mut self.acc;
        // The step's first stage starts from the state as it is: y0 ← state
        // (and [`rk4::Stage::apply`] starts the sums acc from zero).
        let begin = stage.is_some_and(|st| st.is_first());
        let vector_rates = self.vector_rates && eos.is_seven();
        // The items: the 21 arrays cut into chunks side by side, zipped by
        // rayon's tuple zip (std zips only pairs) and collected in one
        // piece, serially (`with_min_len`), inside the pool it belongs to.
        let out = self.pool.install(|| {
            let items = (
                (
                    x.par_chunks_mut(len),
                    z.par_chunks_mut(len),
                    u.par_chunks_mut(len),
                    w.par_chunks_mut(len),
                    rho.par_chunks_mut(len),
                ),
                (
                    self.pres.par_chunks_mut(len),
                    self.vol.par_chunks_mut(len),
                    self.packed.par_chunks_mut(len),
                ),
                (
                    ax.par_chunks_mut(len),
                    az.par_chunks_mut(len),
                    au.par_chunks_mut(len),
                    aw.par_chunks_mut(len),
                    ar.par_chunks_mut(len),
                ),
                (
                    y0x.par_chunks_mut(len),
                    y0z.par_chunks_mut(len),
                    y0u.par_chunks_mut(len),
                    y0w.par_chunks_mut(len),
                    y0r.par_chunks_mut(len),
                ),
            )
                .into_par_iter()
                .enumerate()
                .with_min_len(usize::MAX)
                .collect::<Vec<_>>();
            let fluid = self.grid.fluid_count();
            affine::run(
                &self.pool,
                items,
                |(c, _)| {
                    let span = [c * len, (c + 1) * len];
                    let f = span.map(|e| e.min(fluid));
                    4 * (f[1] - f[0]) + (span[1] - span[0])
                },
                |(c, ((x, z, u, w, rho), (pres, vol, packed), acc, y0))| {
                    let first = c * len;
                    // Every array sliced to the chunk's length, so the
                    // loops below index them without bounds checks.
                    let n = x.len();
                    let span = first..first + n;
                    let (kind, mass, ext) =
                        (&kind[span.clone()], &mass[span.clone()], &ext[span.clone()]);
                    let (partial, left) = (&partial[span.clone()], &left[span.clone()]);
                    let id = &id[span];
                    let [x, z, u, w, rho] = [x, z, u, w, rho].map(|a| &mut a[..n]);
                    let (pres, vol, packed) = (&mut pres[..n], &mut vol[..n], &mut packed[..n]);
                    let [y0x, y0z, y0u, y0w, y0r] = {
                        let (a, b, c, d, e) = y0;
                        [a, b, c, d, e].map(|a| &mut a[..n])
                    };
                    let [ax, az, au, aw, ar] = {
                        let (a, b, c, d, e) = acc;
                        [a, b, c, d, e].map(|a| &mut a[..n])
                    };
                    // The extrapolated fields first: an inflow-buffer
                    // particle's y0 holds its density of this step.
                    for k in 0..n {
                        if kind[k].is_extrapolated() {
                            let d = &ext[k];
                            (rho[k], pres[k], vol[k]) = (d.rho, d.p, d.vol);
                        }
                    }
                    if begin {
                        let y0 = [&mut *y0x, &mut *y0z, &mut *y0u, &mut *y0w, &mut *y0r];
                        for (y0, y) in y0
                            .into_iter()
                            .zip([&mut *x, &mut *z, &mut *u, &mut *w, &mut *rho])
                        {
                            if again {
                                y.copy_from_slice(y0);
                            } else {
                                y0.copy_from_slice(y);
                            }
                        }
                    }
                    // The chunk's fluid in whole blocks, in vector lanes,
                    // up to its first particle turned outflow since the
                    // sort (if any: [`fluid_blocks`]).
                    let nf = fluid.saturating_sub(first).min(n);
                    let nf = kind[..nf]
                        .iter()
                        .position(|&k| k != Kind::Fluid)
                        .unwrap_or(nf);
                    let nb = if vector_rates { nf / BLOCK * BLOCK } else { 0 };
                    let t = fluid_blocks::run(
                        FluidBlocks {
                            partial: &partial[..nb],
                            left: &left[..nb],
                            mass: &mass[..nb],
                            y: [&mut *x, &mut *z, &mut *u, &mut *w, &mut *rho]
                                .map(|a| &mut a[..nb]),
                            acc: [&mut *ax, &mut *az, &mut *au, &mut *aw, &mut *ar]
                                .map(|a| &mut a[..nb]),
                            y0: [&*y0x, &*y0z, &*y0u, &*y0w, &*y0r].map(|a| &a[..nb]),
                            pres: &mut pres[..nb],
                            vol: &mut vol[..nb],
                            packed: &mut packed[..nb],
                        },
                        &prm,
                        &eos,
                        stage,
                    );
                    let mut pairs = if compute { t.pairs } else { 0 };
                    let mut amax2: f64 = t.amax2();
                    for k in nb..n {
                        // The rates from the pair pass's sums, which a
                        // pass that only applies the stage again reads
                        // as the pass that computed them did.
                        let fluid = kind[k] == Kind::Fluid;
                        let r = &if fluid {
                            partial[k].rates(&left[k], &prm, mass[k])
                        } else {
                            Rates::default()
                        };
                        pairs += if compute { r.pairs as u64 } else { 0 };
                        if fluid {
                            amax2 = amax2.max(r.du * r.du + r.dw * r.dw);
                        }
                        let Some(st) = stage else { continue };
                        if !kind[k].moves() {
                            continue;
                        }
                        let s0 = [y0x[k], y0z[k], y0u[k], y0w[k], y0r[k]];
                        st.apply(
                            [&mut x[k], &mut z[k], &mut u[k], &mut w[k], &mut rho[k]],
                            [&mut ax[k], &mut az[k], &mut au[k], &mut aw[k], &mut ar[k]],
                            s0,
                            r,
                        );
                        if !st.is_last() && matches!(kind[k], Kind::Fluid | Kind::Outflow) {
                            (pres[k], vol[k]) = eos.derived(rho[k], mass[k]);
                            // The next stage's packed record, as
                            // [`Self::pack_pass`] would make it.
                            packed[k] = Packed::new(
                                [x[k], z[k]],
                                [u[k], w[k]],
                                rho[k],
                                rho0,
                                vol[k],
                                false,
                            );
                        }
                    }
                    let failed = if check {
                        (0..n).find_map(|k| {
                            bounds.of(kind[k], id[k], [x[k], z[k], u[k], w[k], rho[k]])
                        })
                    } else {
                        None
                    };
                    (pairs, amax2, failed)
                },
            )
            .into_iter()
            .fold((0u64, 0.0f64, None), |a, b| {
                (a.0 + b.0, a.1.max(b.1), a.2.or(b.2))
            })
        });
        laps.lap(&mut self.phases.rates);
        out
    }

    /// Advances one classic RK4 step, not beyond `t_limit`. Returns the step info.
    pub fn step_until(&mut self, t_limit: f64) -> Result<StepInfo> {
        // The whole step runs on a worker of the instance's pool, so its
        // many short parallel passes do not each hand work over from the
        // caller's thread (measured: a third of the time at H/Δx = 20 went
        // to waking and parking threads).
        let pool = std::sync::Arc::clone(&self.pool);
        pool.install(|| self.step_inner(t_limit))
    }

    pub(super) fn step_inner(&mut self, t_limit: f64) -> Result<StepInfo> {
        if !(t_limit > self.time) {
            return Err(Error::Input(format!(
                "step target {t_limit} is not after t = {}",
                self.time
            )));
        }
        let mut laps = Laps::start();
        let n = self.p.len();
        let s = &self.scene.scheme;
        let umax = {
            let p = &self.p;
            affine::run(
                &self.pool,
                affine::ranges(n, chunk_len(n)),
                |r| r.len(),
                |r| {
                    r.filter(|&i| p.kind[i] == Kind::Fluid)
                        .map(|i| p.u[i] * p.u[i] + p.w[i] * p.w[i])
                        .fold(0.0, f64::max)
                },
            )
            .into_iter()
            .fold(0.0, f64::max)
            .sqrt()
        };
        let dt_cfl = s.cfl * self.dx / (self.eos.c0 + umax);
        // The neighbour lists' skin must cover the relative motion of two
        // particles within the step (≤ 2 max|u| dt), beside the margin.
        let dt_skin = if umax > 0.0 {
            (self.skin - SKIN_MARGIN * self.dx) / (2.0 * umax)
        } else {
            f64::INFINITY
        };
        let remaining = t_limit - self.time;
        laps.lap(&mut self.phases.limits);
        // The lists of an earlier step are kept while they hold every pair
        // within the support through this one; new ones are built for
        // [`LIST_STEPS`] steps.
        let (t_step, reach) = (
            dt_cfl.min(dt_skin).min(remaining),
            LIST_STEPS * dt_cfl.min(dt_skin),
        );
        if self.lists_cover(t_step, umax) {
            self.list_reuses += 1;
        } else if self.refresh_lists(t_step, reach) {
            self.list_refreshes += 1;
        } else {
            self.remove_spent_outflow();
            self.sort(Some(reach))?;
        }
        let n = self.p.len();
        self.ensure_buffers(n);
        laps.lap(&mut self.phases.neighbours);
        // Stage 1: derived fields, packed copy, rates; the time step from them.
        self.eos_pass();
        laps.lap(&mut self.phases.eos);
        self.pack_pass(0);
        laps.lap(&mut self.phases.packing);
        // The step, not beyond the target (and no tiny last step).
        let ending = |dt: f64| {
            if remaining < dt * (1.0 + 1e-9) {
                remaining
            } else if remaining < 2.0 * dt {
                0.5 * remaining
            } else {
                dt
            }
        };
        let valid = |dt: f64| dt.is_finite() && dt > 0.0;
        // The force limit needs the first stage's rates, but it has not
        // bound in any scene measured (`docs/BENCHMARKS.md`): the stage is
        // applied in the pass that computes its rates with the step the
        // other limits give, and applied again, from y0, only where the
        // force limit turns out shorter (the same bits either way).
        let hoped = ending(dt_cfl.min(dt_skin));
        let first = (self.fuse_first_stage && valid(hoped)).then(|| rk4::Stage::new(0, hoped));
        let (mut pairs, amax2, _) = self.rates_pass(true, first, false, &mut laps);
        let amax = amax2.sqrt();
        let s = &self.scene.scheme;
        let dt_force = if amax > 0.0 {
            s.force_factor * (self.dx / amax).sqrt()
        } else {
            f64::INFINITY
        };
        let dt = ending(dt_cfl.min(dt_force).min(dt_skin));
        if !valid(dt) {
            if first.is_some() {
                self.restore_start();
            }
            return Err(Error::Unstable {
                t: self.time,
                cause: Instability::TimeStep { dt },
            });
        }
        laps.lap(&mut self.phases.limits);
        if first.is_none() || dt.to_bits() != hoped.to_bits() {
            let again = first.is_some();
            self.rates_pass(false, Some(rk4::Stage::new(0, dt)), again, &mut laps);
        }
        // Stages 2–4, each as a packing pass and a pass that computes its
        // rates and applies them; the last one checks the step's result.
        let mut failed = None;
        for stage in 1..4 {
            self.pack_pass(self.grid.fluid_count());
            laps.lap(&mut self.phases.packing);
            let (p, _, f) =
                self.rates_pass(true, Some(rk4::Stage::new(stage, dt)), false, &mut laps);
            (pairs, failed) = (pairs + p, f);
        }
        self.time = if dt == remaining {
            t_limit
        } else {
            self.time + dt
        };
        self.steps += 1;
        self.total_pairs += pairs;
        self.last = StepInfo {
            dt,
            dt_cfl,
            dt_force,
            max_speed: umax,
            pairs,
        };
        if let Some(cause) = failed {
            return Err(Error::Unstable {
                t: self.time,
                cause,
            });
        }
        laps.lap(&mut self.phases.check);
        self.open_boundaries(dt);
        laps.lap(&mut self.phases.open_boundaries);
        Ok(self.last)
    }

    /// Sets the moving particles back to the step's start state y0 (and
    /// their p and V with it), after a first stage applied with a step that
    /// turned out invalid.
    fn restore_start(&mut self) {
        let p = &mut self.p;
        let [y0x, y0z, y0u, y0w, y0r] = &self.y0;
        for k in (0..p.len()).filter(|&k| p.kind[k].moves()) {
            (p.x[k], p.z[k], p.u[k], p.w[k], p.rho[k]) = (y0x[k], y0z[k], y0u[k], y0w[k], y0r[k]);
        }
        self.eos_pass();
    }

    pub(super) fn ensure_buffers(&mut self, n: usize) {
        for v in self.y0.iter_mut().chain(self.acc.iter_mut()) {
            v.resize(n, 0.0);
        }
        for v in [&mut self.pres, &mut self.vol] {
            v.resize(n, 0.0);
        }
        self.partial.resize(n, Partial::default());
        self.left.resize(n, [0.0; 4]);
        self.packed.resize(n, Packed::default());
        self.extrapolated.resize(n, Derived::default());
    }

    /// Steps until `t` is reached exactly (the last step is shortened).
    pub fn advance_to(&mut self, t: f64) -> Result<()> {
        if !t.is_finite() || t < self.time {
            return Err(Error::Input(format!(
                "cannot advance to t = {t} from t = {}",
                self.time
            )));
        }
        let pool = std::sync::Arc::clone(&self.pool);
        pool.install(|| {
            while self.time < t {
                self.step_inner(t)?;
            }
            Ok(())
        })
    }
}

/// What the failure check holds each particle to ([`FailureBounds::of`]).
pub(super) fn failure_bounds(
    scene: &crate::scene::Scene,
    eos: Eos,
    domain: [[f64; 2]; 2],
    dx: f64,
) -> FailureBounds<'_> {
    FailureBounds {
        rho0: eos.rho0,
        bound: scene.scheme.max_density_deviation,
        domain,
        // Deeper than the staircase of a bevelled face (≈ Δx/√2) plus the
        // lattice offset.
        deep: (1.0 + scene.scheme.wall_offset) * dx,
        walls: &scene.wall,
    }
}

/// Failure detection after a step: non-finite state, density beyond the
/// bound, a particle out of the domain or through a wall. The step's last
/// [`Simulation::rates_pass`] checks each chunk's particles once it has
/// moved them, and the failure reported is that of the first failing
/// particle in index order, whatever the thread count.
#[derive(Clone, Copy)]
pub(super) struct FailureBounds<'a> {
    rho0: f64,
    bound: f64,
    domain: [[f64; 2]; 2],
    deep: f64,
    walls: &'a [crate::scene::WallBlock],
}

impl FailureBounds<'_> {
    /// What is wrong with a particle of `kind` and `id` at state
    /// `[x, z, u, w, ρ]`, if anything.
    #[inline]
    pub(super) fn of(
        &self,
        kind: Kind,
        id: u64,
        [x, z, u, w, rho]: [f64; 5],
    ) -> Option<Instability> {
        if kind != Kind::Fluid {
            let lost = kind == Kind::Outflow && !(x.is_finite() && z.is_finite());
            return lost.then_some(Instability::NonFiniteState { particle: None });
        }
        if !(x.is_finite() && z.is_finite() && u.is_finite() && w.is_finite() && rho.is_finite()) {
            return Some(Instability::NonFiniteState { particle: Some(id) });
        }
        let dev = (rho - self.rho0).abs() / self.rho0;
        if dev > self.bound {
            return Some(Instability::DensityBound {
                deviation: dev,
                bound: self.bound,
                at: [x, z],
            });
        }
        let d = &self.domain;
        if !(x >= d[0][0] && x <= d[0][1] && z >= d[1][0] && z <= d[1][1]) {
            return Some(Instability::LeftDomain { at: [x, z] });
        }
        if walls::strictly_inside_any(self.walls, x, z, self.deep) {
            return Some(Instability::WallPenetration { at: [x, z] });
        }
        None
    }
}
