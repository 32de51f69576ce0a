//! The safe simulation API that the CLI, the C API and the FMI shell sit on.
//!
//! One [`Simulation`] owns its particles, scratch buffers and its own rayon
//! thread pool: there is no global state, and two instances in two threads do
//! not interfere. All parallel loops are per-particle gathers writing only
//! their own output slot, so results are bit-identical for any thread count.

use crate::colagrossi2003_kernel::Kernel;
use crate::error::{Error, Result};
use crate::gauges::{self, Line};
use crate::mahdavi2015_walls as walls;
use crate::monaghan1994_eos::Eos;
use crate::neighbours::{CellGrid, NeighbourList};
use crate::open_boundaries::{self as ob, InflowState};
use crate::operators::{self, Derived, Packed, Params, Rates, View};
use crate::particles::{Kind, Particles};
use crate::rk4;
use crate::scene::Scene;
use crate::state;
use rayon::prelude::*;

/// Chunk of particles per rayon task.
/// Particles per parallel work item: about 16 items per pass, within
/// 128–512 (small scenes need several items per thread to balance; large
/// ones fewer, larger items). The split never changes a result.
fn chunk_len(n: usize) -> usize {
    (n / 16).clamp(128, 512)
}

/// The neighbour lists' largest reach beyond the support, in Δx: it bounds
/// the step to (SKIN − SKIN_MARGIN) Δx / (2 max|u|), i.e. 0.125 Δx / max|u|,
/// above the CFL limit 1.35 Δx / (c0 + max|u|) for the case-D scenes
/// (c0 = 10 u_ref ≥ 10 max|u|).
const SKIN: f64 = 0.3;

/// The part of [`SKIN`] kept for the particles' accelerations within a step.
const SKIN_MARGIN: f64 = 0.05;

/// Time-step limits of the last step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepInfo {
    /// The step taken (s).
    pub dt: f64,
    /// CFL limit cfl·d/(c0 + max|u|) (s).
    pub dt_cfl: f64,
    /// Force limit force_factor·sqrt(d/max|a|) (s).
    pub dt_force: f64,
    /// Max |u| over the fluid at the start of the step (m/s).
    pub max_speed: f64,
    /// Ordered neighbour pairs evaluated in the step (all four stages).
    pub pairs: u64,
}

/// A snapshot of integral quantities and probes.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Diagnostics {
    /// Simulated time (s).
    pub t: f64,
    /// Steps taken.
    pub steps: u64,
    /// Potential energy g Σ m z of the fluid (J/m), bed as datum.
    pub e_pot: f64,
    /// Kinetic energy ½ Σ m |u|² of the fluid (J/m).
    pub e_kin: f64,
    /// max |ρ − ρ0| / ρ0 over the fluid.
    pub max_density_variation: f64,
    /// Max |u| over the fluid (m/s).
    pub max_speed: f64,
    /// Fluid particles.
    pub fluid_particles: usize,
    /// Wall particles.
    pub wall_particles: usize,
    /// Highest fluid particle (m).
    pub max_z: f64,
    /// Probe pressures (Pa), in scene order; 0 where no fluid is near.
    pub probes: Vec<f64>,
}

/// The co-simulation outputs (what the C API and the FMU expose).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Outputs {
    /// Simulated time (s).
    pub t: f64,
    /// Weir head: water level at the head gauge minus the weir height (m); 0 without a weir.
    pub weir_head: f64,
    /// Discharge over the weir crest per unit width (m²/s), over the last output interval.
    pub weir_discharge: f64,
    /// Water level at the head gauge (m).
    pub upstream_level: f64,
    /// Discharge through the outflow boundary (m²/s).
    pub outflow_discharge: f64,
    /// Fluid particles.
    pub fluid_particles: usize,
    /// Probe pressures (Pa), in scene order.
    pub probes: Vec<f64>,
    /// Discharge entering from the inflow buffer (m²/s), over the window.
    pub inflow_discharge: f64,
    /// Discharge through each line of [`Simulation::line_names`] (m²/s).
    pub line_discharges: Vec<f64>,
    /// Mean water level over `weir.level_span` minus the weir crest (m); 0 without a span.
    pub reservoir_head: f64,
}

/// A running simulation.
pub struct Simulation {
    scene: Scene,
    dx: f64,
    eos: Eos,
    prm: Params,
    p: Particles,
    grid: CellGrid,
    nbrs: NeighbourList,
    skin: f64,
    domain: [[f64; 2]; 2],
    // Derived per-particle fields at the current stage.
    pres: Vec<f64>,
    vol: Vec<f64>,
    packed: Vec<Packed>,
    /// Walls' and inflow buffer's extrapolated fields of the stage (double precision).
    extrapolated: Vec<Derived>,
    rates: Vec<Rates>,
    // RK4 start-of-step state and accumulators.
    y0: [Vec<f64>; 5],
    acc: [Vec<f64>; 5],
    order: Vec<usize>,
    /// Largest speed in each cell (scratch of [`Self::sort`]).
    cell_speed: Vec<f64>,
    /// Scratch of [`Self::sort`], one value per cell.
    scratch_cells: Vec<f64>,
    scratch: Vec<f64>,
    time: f64,
    steps: u64,
    last: StepInfo,
    total_pairs: u64,
    threads: usize,
    pool: std::sync::Arc<rayon::ThreadPool>,
    /// Outward normal of each wall particle by id (ids 0.. are the walls):
    /// the direction of the first layer's repulsion.
    wall_normal: Vec<[f64; 2]>,
    open: Open,
    /// Particles were added or removed since the last sort.
    stale: bool,
}

/// Open-boundary state, counters and gauges.
#[derive(Clone, Debug, Default)]
struct Open {
    inflow: Option<InflowState>,
    next_id: u64,
    /// Particles ever created (initial fluid + injected buffer particles).
    created: u64,
    /// Particles removed (outflow, sinks, inflow rows taken away).
    removed: u64,
    /// Volume (m²) entered from the inflow buffer into the fluid.
    vol_in: f64,
    /// Volume (m²) entered into the outflow buffer.
    vol_out: f64,
    /// Lines: [weir crest (if any), scene discharge lines…].
    lines: Vec<Line>,
    /// Cumulative volume through each line (m²).
    line_vol: Vec<f64>,
    /// (t, vol_in, vol_out, line_vol…) samples within the averaging window.
    history: std::collections::VecDeque<Vec<f64>>,
    window: f64,
}

/// The particle-count ledger: `created − removed − stored = 0` exactly.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Ledger {
    /// Initial fluid and buffer particles plus every injected one.
    pub created: u64,
    /// Removed by the outflow, sinks, or inflow rows taken away.
    pub removed: u64,
    /// Fluid + buffer particles present now.
    pub stored: u64,
}

/// Replaces each value of a row-major `nx × nz` cell array (values ≥ 0) by
/// the largest over the 3 × 3 cells around it: a row pass into `rows`, then
/// a column pass.
fn max_over_3x3(v: &mut [f64], nx: usize, nz: usize, rows: &mut Vec<f64>) {
    rows.clear();
    rows.extend((0..nx * nz).map(|c| {
        let (cx, base) = (c % nx, c - c % nx);
        (cx.saturating_sub(1)..(cx + 2).min(nx))
            .map(|k| v[base + k])
            .fold(0.0, f64::max)
    }));
    for (c, out) in v.iter_mut().enumerate() {
        let (cx, cz) = (c % nx, c / nx);
        *out = (cz.saturating_sub(1)..(cz + 2).min(nz))
            .map(|k| rows[k * nx + cx])
            .fold(0.0, f64::max);
    }
}

fn build_pool(threads: usize) -> Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::Input(format!("cannot start {threads} threads: {e}")))
}

impl Simulation {
    /// Builds the particles of a scene (already validated by the parser;
    /// validated again here). A scene over its particle budget
    /// (`scheme.max_particles`, [`Scene::check_particle_budget`]) is
    /// refused before anything is allocated.
    pub fn new(scene: Scene) -> Result<Simulation> {
        scene.validate()?;
        scene.check_particle_budget()?;
        let dx = scene.dx();
        let s = &scene.scheme;
        let ph = &scene.physics;
        let c0 = scene.c0();
        let eos = Eos::new(ph.rho0, c0, ph.gamma);
        let kernel = Kernel::new(dx, s.kappa);
        let r0 = s.repulsion_radius * dx;
        let prm = Params {
            kernel,
            eos,
            g: ph.g,
            hydrostatic_correction: s.hydrostatic_correction,
            density_diffusion: s.density_diffusion,
            repulsion: s.wall_repulsion,
            repulsion_r0: r0,
            repulsion_a: s.repulsion_strength * c0 * c0 / r0,
        };
        let support = kernel.support();
        let domain = scene.domain_box();
        let mut p = Particles::default();
        let mass = ph.rho0 * dx * dx;
        let mut id = 0u64;
        // Wall ids are 0.. in generation order: the repulsion normals by id.
        let mut wall_normal: Vec<[f64; 2]> = Vec::new();
        // Wall nodes farther than the support from the domain never meet fluid.
        let reach = support + dx;
        for n in walls::generate(&scene.wall, dx, s.wall_layers, s.wall_offset) {
            if n.x < domain[0][0] - reach
                || n.x > domain[0][1] + reach
                || n.z < domain[1][0] - reach
                || n.z > domain[1][1] + reach
            {
                continue;
            }
            let kind = if n.first { Kind::WallFirst } else { Kind::Wall };
            p.push(n.x, n.z, 0.0, 0.0, ph.rho0, n.weight * mass, kind, id);
            wall_normal.push(n.normal);
            id += 1;
        }
        let q_law = scene
            .weir
            .as_ref()
            .filter(|w| w.start == "discharge_law")
            .map(|w| crate::scene::rehbock_discharge(ph.g, w.height, w.design_head));
        for f in &scene.fluid {
            let surface = f.surface.unwrap_or(f.z[1]);
            // Discharge-law start (§4): upstream blocks move at q/depth.
            // With an inflow the block moves uniformly; a closed reservoir
            // (no inflow) starts with the potential flow of a horizontal
            // surface falling at q/L: u = q ξ/(L D), w = −q ζ/(L D), with ξ
            // from the upstream end, ζ above the bed (zero at the closed
            // wall and the bed, the surface falling uniformly).
            let mut field: Option<(f64, f64, f64)> = None;
            if let (Some(q), Some(w)) = (q_law, &scene.weir) {
                if f.x[1] <= w.crest_x + 1e-9 {
                    let depth = surface - w.bed_z;
                    field = Some(if scene.inflow.is_some() {
                        (q / depth, 0.0, w.bed_z)
                    } else {
                        let k = q / ((w.crest_x - f.x[0]) * depth);
                        (0.0, k, w.bed_z)
                    });
                }
            }
            let velocity = |x: f64, z: f64| match field {
                None => f.velocity,
                Some((u, k, bed)) => [u + k * (x - f.x[0]), -k * (z - bed)],
            };
            let nx = ((f.x[1] - f.x[0]) / dx + 1e-9).floor() as i64;
            let nz = ((f.z[1] - f.z[0]) / dx + 1e-9).floor() as i64;
            for j in 0..nz {
                let z = f.z[0] + (j as f64 + 0.5) * dx;
                for i in 0..nx {
                    let x = f.x[0] + (i as f64 + 0.5) * dx;
                    if walls::inside_any(&scene.wall, x, z, 0.25 * dx) {
                        continue;
                    }
                    let rho = eos.density(ph.rho0 * ph.g * (surface - z).max(0.0));
                    let vel = velocity(x, z);
                    p.push(x, z, vel[0], vel[1], rho, mass, Kind::Fluid, id);
                    id += 1;
                }
            }
        }
        if p.count(Kind::Fluid) == 0 {
            return Err(crate::error::scene_err(
                "fluid",
                "no fluid particle fits outside the walls",
            ));
        }
        let bound = s.max_density_deviation;
        if let Some(worst) = (0..p.len())
            .filter(|&i| p.kind[i] == Kind::Fluid)
            .map(|i| (p.rho[i] - ph.rho0).abs() / ph.rho0)
            .reduce(f64::max)
        {
            if worst > bound {
                return Err(crate::error::scene_err(
                    "physics.c0",
                    format!(
                        "c0 = {c0:.3} m/s is too small: the initial hydrostatic compression ({:.1} %) already exceeds scheme.max_density_deviation ({:.1} %)",
                        100.0 * worst,
                        100.0 * bound
                    ),
                ));
            }
        }
        let mut open = Open {
            next_id: id,
            ..Default::default()
        };
        if let Some(cfg) = &scene.inflow {
            let st = InflowState::new(cfg, dx);
            let surface = cfg.bed_z + st.rows as f64 * dx;
            st.fill(&mut p, &mut open.next_id, mass, |z| {
                eos.density(ph.rho0 * ph.g * (surface - z))
            });
            if cfg.bed_z + cfg.depth > domain[1][1] {
                return Err(crate::error::scene_err(
                    "inflow.depth",
                    "reaches above the domain",
                ));
            }
            open.inflow = Some(st);
        }
        open.created = p.kind.iter().filter(|k| k.moves()).count() as u64;
        if let Some(w) = &scene.weir {
            open.lines.push(Line {
                name: "weir".into(),
                x: w.crest_x,
                z: [w.gauge_foot(&scene.wall), f64::INFINITY],
            });
            open.window = w.discharge_window;
        } else {
            open.window = 0.25;
        }
        for l in &scene.discharge_line {
            open.lines.push(Line {
                name: l.name.clone(),
                x: l.x,
                z: l.z,
            });
        }
        open.line_vol = vec![0.0; open.lines.len()];
        for i in 0..p.len() {
            if p.kind[i] == Kind::Fluid
                && !(p.x[i] >= domain[0][0]
                    && p.x[i] <= domain[0][1]
                    && p.z[i] >= domain[1][0]
                    && p.z[i] <= domain[1][1])
            {
                return Err(crate::error::scene_err(
                    "domain",
                    format!(
                        "fluid at ({:.4}, {:.4}) lies outside the domain",
                        p.x[i], p.z[i]
                    ),
                ));
            }
        }
        let skin = SKIN * dx;
        let cell = support + skin;
        let grid = CellGrid::new(
            [domain[0][0] - cell, domain[0][1] + cell],
            [domain[1][0] - cell, domain[1][1] + cell],
            cell,
        );
        let threads = std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1);
        let n = p.len();
        let mut sim = Simulation {
            scene,
            dx,
            eos,
            prm,
            p,
            grid,
            nbrs: NeighbourList::default(),
            skin,
            domain,
            pres: vec![0.0; n],
            vol: vec![0.0; n],
            packed: vec![Packed::default(); n],
            extrapolated: vec![Derived::default(); n],
            rates: vec![Rates::default(); n],
            y0: Default::default(),
            acc: Default::default(),
            order: Vec::new(),
            cell_speed: Vec::new(),
            scratch_cells: Vec::new(),
            scratch: Vec::new(),
            time: 0.0,
            steps: 0,
            last: StepInfo::default(),
            total_pairs: 0,
            threads,
            pool: std::sync::Arc::new(build_pool(threads)?),
            wall_normal,
            open,
            stale: false,
        };
        sim.record_history();
        sim.sort(None)?;
        sim.derive();
        Ok(sim)
    }

    /// Sets the number of worker threads (≥ 1). Results do not depend on it.
    pub fn set_threads(&mut self, threads: usize) -> Result<()> {
        if threads == 0 || threads > 1024 {
            return Err(Error::Input(format!(
                "thread count must be within 1..1024, got {threads}"
            )));
        }
        self.pool = std::sync::Arc::new(build_pool(threads)?);
        self.threads = threads;
        Ok(())
    }

    /// Worker threads in use.
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// The scene this simulation was built from.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Steps taken so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Particle spacing Δx (m).
    pub fn dx(&self) -> f64 {
        self.dx
    }

    /// Reference sound speed c0 (m/s).
    pub fn c0(&self) -> f64 {
        self.eos.c0
    }

    /// Limits of the last step.
    pub fn last_step(&self) -> StepInfo {
        self.last
    }

    /// Ordered neighbour pairs evaluated since the start.
    pub fn total_pairs(&self) -> u64 {
        self.total_pairs
    }

    /// The particles (cell-sorted; use `id` to follow one).
    pub fn particles(&self) -> &Particles {
        &self.p
    }

    /// Pressure of every particle at the last evaluated stage (Pa).
    pub fn pressures(&self) -> &[f64] {
        &self.pres
    }

    /// The computational box [[x0, x1], [z0, z1]] (m).
    pub fn domain(&self) -> [[f64; 2]; 2] {
        self.domain
    }

    /// Sorts the particles by cell and rebuilds the neighbour lists.
    ///
    /// Without `reach`, every list reaches support + skin. With `reach`, an
    /// upper bound of the coming step's dt, particle i's list reaches
    /// support + 0.05 Δx + reach · (|u_i| + the largest speed in the 3 × 3
    /// cells around i's): two particles close in by at most (|u_i| + |u_j|) dt
    /// within the step, and the 0.05 Δx ([`SKIN_MARGIN`]) covers their
    /// accelerations, as it does for the fixed skin ([`SKIN`] Δx ≥ 2 max|u|
    /// dt + 0.05 Δx). Slow water gets shorter lists, so fewer neighbours
    /// beyond the support are visited (27.5 instead of 34 per fluid particle
    /// in case D at H/Δx = 20).
    fn sort(&mut self, reach: Option<f64>) -> Result<()> {
        self.stale = false;
        self.ensure_buffers(self.p.len());
        let mut order = std::mem::take(&mut self.order);
        self.grid.sort(&self.p.x, &self.p.z, &mut order);
        self.p.permute(&order, &mut self.scratch);
        self.order = order;
        let support = self.prm.kernel.support();
        let full = support + self.skin;
        let margin = SKIN_MARGIN * self.dx;
        let g = &self.grid;
        let (x, z, u, w) = (&self.p.x, &self.p.z, &self.p.u, &self.p.w);
        let speed = |i: usize| (u[i] * u[i] + w[i] * w[i]).sqrt();
        // The largest speed in each cell, then over the 3 × 3 cells around it.
        let (nx, nz) = (g.nx, g.nz);
        let mut cell_speed = std::mem::take(&mut self.cell_speed);
        cell_speed.clear();
        if reach.is_some() {
            cell_speed.extend(
                g.start
                    .windows(2)
                    .map(|r| (r[0]..r[1]).map(speed).fold(0.0, f64::max)),
            );
            max_over_3x3(&mut cell_speed, nx, nz, &mut self.scratch_cells);
        }
        let radius2 = |i: usize| match reach {
            None => full * full,
            Some(dt) => {
                let (ix, iz) = g.cell_coords(x[i], z[i]);
                let fastest = cell_speed[iz * nx + ix];
                let r = (support + margin + dt * (speed(i) + fastest)).min(full);
                r * r
            }
        };
        let over = self.nbrs.build(&self.pool, g, x, z, radius2);
        self.cell_speed = cell_speed;
        if let Some(i) = over {
            return Err(Error::Unstable {
                t: self.time,
                cause: format!(
                    "particles clustered at ({:.4}, {:.4}): more than {} neighbours",
                    self.p.x[i],
                    self.p.z[i],
                    crate::neighbours::MAX_NEIGHBOURS - 1
                ),
            });
        }
        Ok(())
    }

    fn view(&self) -> View<'_> {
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
    fn derive(&mut self) {
        self.eos_pass();
        self.pack_pass();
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
        self.pool.install(|| {
            (self.pres.par_chunks_mut(len), self.vol.par_chunks_mut(len))
                .into_par_iter()
                .enumerate()
                .for_each(|(c, (pres, vol))| {
                    for k in 0..pres.len() {
                        let i = c * len + k;
                        if matches!(p.kind[i], Kind::Fluid | Kind::Outflow) {
                            (pres[k], vol[k]) = eos.derived(p.rho[i], p.mass[i]);
                        }
                    }
                })
        })
    }

    /// The packed copy the pair loop reads (one parallel pass). Walls and
    /// inflow-buffer particles get their pressure by extrapolation from the
    /// fluid (11) and their density from the inverse EOS; it goes into the
    /// packed copy only, and [`Self::rates_pass`] copies it back.
    fn pack_pass(&mut self) {
        let len = chunk_len(self.p.len());
        let eos = self.eos;
        let prm = self.prm;
        let inflow_top = self
            .open
            .inflow
            .as_ref()
            .map(|f| f.bed + f.rows as f64 * self.dx)
            .unwrap_or(0.0);
        let rho0 = eos.rho0;
        let mut packed = std::mem::take(&mut self.packed);
        let mut extrapolated = std::mem::take(&mut self.extrapolated);
        {
            let v = self.view();
            let (normals, ids) = (&self.wall_normal, &self.p.id);
            self.pool.install(|| {
                packed
                    .par_chunks_mut(len)
                    .zip(extrapolated.par_chunks_mut(len))
                    .enumerate()
                    .for_each(|(c, (out, ext))| {
                        for (k, (q, e)) in out.iter_mut().zip(ext.iter_mut()).enumerate() {
                            let i = c * len + k;
                            let kind = v.kind[i];
                            let (rho, vol) = if kind.is_extrapolated() {
                                let (num, den) = operators::extrapolated_pressure(&v, &prm, i);
                                let pw = if kind == Kind::Inflow {
                                    // Buffer particles beyond the fluid's reach keep
                                    // the hydrostatic pressure of the inflow depth.
                                    if den > 0.05 {
                                        num / den
                                    } else {
                                        eos.rho0 * prm.g * (inflow_top - v.z[i])
                                    }
                                } else if den > 0.0 {
                                    num / den
                                } else {
                                    0.0
                                };
                                let rho = eos.density(pw);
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
                    })
            });
        }
        self.extrapolated = extrapolated;
        self.packed = packed;
    }

    /// One parallel pass: the rates of every fluid particle from the packed
    /// copy; the extrapolated density and pressure copied into the arrays;
    /// and, given a stage, that stage applied to each moving particle (with
    /// the EOS of its new density, unless it is the last stage). Returns the
    /// ordered pairs evaluated and max |a|² over the fluid. Without
    /// `compute`, the rates of the last pass are applied again.
    fn rates_pass(&mut self, compute: bool, stage: Option<rk4::Stage>) -> (u64, f64) {
        let len = chunk_len(self.p.len());
        let eos = self.eos;
        let prm = self.prm;
        let Particles {
            x,
            z,
            u,
            w,
            rho,
            mass,
            kind,
            ..
        } = &mut self.p;
        let (kind, mass) = (&*kind, &*mass);
        let pv = operators::PairView {
            nbrs: &self.nbrs,
            kind,
            mass,
            packed: &self.packed,
        };
        let y0 = &self.y0;
        let ext = &self.extrapolated;
        let [ax, az, au, aw, ar] = &mut self.acc;
        self.pool.install(|| {
            (
                (
                    self.rates.par_chunks_mut(len),
                    x.par_chunks_mut(len),
                    z.par_chunks_mut(len),
                    u.par_chunks_mut(len),
                    w.par_chunks_mut(len),
                    rho.par_chunks_mut(len),
                ),
                (self.pres.par_chunks_mut(len), self.vol.par_chunks_mut(len)),
                (
                    ax.par_chunks_mut(len),
                    az.par_chunks_mut(len),
                    au.par_chunks_mut(len),
                    aw.par_chunks_mut(len),
                    ar.par_chunks_mut(len),
                ),
            )
                .into_par_iter()
                .enumerate()
                .map(|(c, ((rates, x, z, u, w, rho), (pres, vol), acc))| {
                    let first = c * len;
                    if compute {
                        operators::fluid_rates_block(&pv, &prm, first, rates);
                    }
                    let (ax, az, au, aw, ar) = acc;
                    let mut pairs = 0u64;
                    let mut amax2: f64 = 0.0;
                    for k in 0..rates.len() {
                        let i = first + k;
                        let r = &rates[k];
                        pairs += if compute { r.pairs as u64 } else { 0 };
                        if kind[i] == Kind::Fluid {
                            amax2 = amax2.max(r.du * r.du + r.dw * r.dw);
                        }
                        if kind[i].is_extrapolated() {
                            let d = &ext[i];
                            (rho[k], pres[k], vol[k]) = (d.rho, d.p, d.vol);
                        }
                        let Some(st) = stage else { continue };
                        if !kind[i].moves() {
                            continue;
                        }
                        let s0 = [y0[0][i], y0[1][i], y0[2][i], y0[3][i], y0[4][i]];
                        st.apply(
                            [&mut x[k], &mut z[k], &mut u[k], &mut w[k], &mut rho[k]],
                            [&mut ax[k], &mut az[k], &mut au[k], &mut aw[k], &mut ar[k]],
                            s0,
                            r,
                        );
                        if !st.is_last() && matches!(kind[i], Kind::Fluid | Kind::Outflow) {
                            (pres[k], vol[k]) = eos.derived(rho[k], mass[i]);
                        }
                    }
                    (pairs, amax2)
                })
                .reduce(|| (0, 0.0), |a, b| (a.0 + b.0, a.1.max(b.1)))
        })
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

    fn step_inner(&mut self, t_limit: f64) -> Result<StepInfo> {
        if !(t_limit > self.time) {
            return Err(Error::Input(format!(
                "step target {t_limit} is not after t = {}",
                self.time
            )));
        }
        let n = self.p.len();
        let s = &self.scene.scheme;
        let umax = (0..n)
            .filter(|&i| self.p.kind[i] == Kind::Fluid)
            .map(|i| self.p.u[i] * self.p.u[i] + self.p.w[i] * self.p.w[i])
            .fold(0.0, f64::max)
            .sqrt();
        let dt_cfl = s.cfl * self.dx / (self.eos.c0 + umax);
        // The neighbour lists' skin must cover the relative motion of two
        // particles within the step (≤ 2 max|u| dt), beside the margin.
        let dt_skin = if umax > 0.0 {
            (SKIN - SKIN_MARGIN) * self.dx / (2.0 * umax)
        } else {
            f64::INFINITY
        };
        let remaining = t_limit - self.time;
        self.sort(Some(dt_cfl.min(dt_skin).min(remaining)))?;
        self.ensure_buffers(n);
        // Stage 1: derived fields, packed copy, rates; the time step from them.
        self.eos_pass();
        self.pack_pass();
        let (mut pairs, amax2) = self.rates_pass(true, None);
        let amax = amax2.sqrt();
        let s = &self.scene.scheme;
        let dt_force = if amax > 0.0 {
            s.force_factor * (self.dx / amax).sqrt()
        } else {
            f64::INFINITY
        };
        let mut dt = dt_cfl.min(dt_force).min(dt_skin);
        if remaining < dt * (1.0 + 1e-9) {
            dt = remaining;
        } else if remaining < 2.0 * dt {
            dt = 0.5 * remaining; // avoid a tiny last step
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::Unstable {
                t: self.time,
                cause: format!("time step is {dt}"),
            });
        }
        // y0 ← state; acc ← 0.
        for (dst, src) in
            self.y0
                .iter_mut()
                .zip([&self.p.x, &self.p.z, &self.p.u, &self.p.w, &self.p.rho])
        {
            dst.copy_from_slice(src);
        }
        for a in self.acc.iter_mut() {
            a.iter_mut().for_each(|v| *v = 0.0);
        }
        // Stage 1 applied; then each of stages 2–4 as a packing pass and a
        // pass that computes its rates and applies them.
        self.rates_pass(false, Some(rk4::Stage::new(0, dt)));
        for stage in 1..4 {
            self.pack_pass();
            pairs += self.rates_pass(true, Some(rk4::Stage::new(stage, dt))).0;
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
        self.check()?;
        self.open_boundaries(dt);
        Ok(self.last)
    }

    /// Between steps: discharge counting, inflow conversion and injection,
    /// outflow freezing and removal, sinks.
    fn open_boundaries(&mut self, dt: f64) {
        let rho0 = self.eos.rho0;
        let mut dvol = vec![0.0; self.open.lines.len()];
        let flowing = [Kind::Fluid, Kind::Outflow];
        gauges::crossings(
            &self.p,
            &self.y0[0],
            rho0,
            self.dx,
            &self.open.lines,
            &flowing,
            &mut dvol,
        );
        for (c, d) in self.open.line_vol.iter_mut().zip(dvol) {
            *c += d;
        }
        // Inflow and outflow discharges through their thresholds, the same way.
        let mut io = [0.0; 2];
        let open_lines = [
            Line {
                name: "inflow".into(),
                x: self.open.inflow.as_ref().map_or(f64::NAN, |f| f.x),
                z: [f64::MIN, f64::MAX],
            },
            Line {
                name: "outflow".into(),
                x: self.scene.outflow.as_ref().map_or(f64::NAN, |o| o.x),
                z: [f64::MIN, f64::MAX],
            },
        ];
        gauges::crossings(
            &self.p,
            &self.y0[0],
            rho0,
            self.dx,
            &open_lines[..1],
            &[Kind::Inflow, Kind::Fluid],
            &mut io[..1],
        );
        gauges::crossings(
            &self.p,
            &self.y0[0],
            rho0,
            self.dx,
            &open_lines[1..],
            &flowing,
            &mut io[1..],
        );
        if self.open.inflow.is_some() {
            self.open.vol_in += io[0];
        }
        if self.scene.outflow.is_some() {
            self.open.vol_out += io[1];
        }
        let mass = rho0 * self.dx * self.dx;
        let (eos, g) = (self.eos, self.prm.g);
        if let Some(inf) = &mut self.open.inflow {
            let before = self.p.len();
            let surface = inf.bed + inf.rows as f64 * self.dx;
            inf.after_step(&mut self.p, dt, &mut self.open.next_id, mass, |z| {
                eos.density(rho0 * g * (surface - z))
            });
            self.open.created += (self.p.len() - before) as u64;
        }
        let mut keep = vec![true; self.p.len()];
        let mut removed = 0;
        if let Some(o) = &self.scene.outflow {
            let (_, rem) =
                ob::outflow_after_step(&mut self.p, o.x, o.columns as f64 * self.dx, &mut keep);
            removed += rem;
        }
        removed += ob::sinks_after_step(&self.p, &self.scene.sink, &mut keep);
        if let Some(inf) = &self.open.inflow {
            // The domain's upstream end is a bound too, should the
            // threshold lie within half a spacing of it.
            let edge = inf.backflow_x().max(self.domain[0][0] + 0.5 * self.dx);
            removed += ob::backflow_after_step(&self.p, edge, &mut keep);
        }
        if removed > 0 {
            self.p.retain(&keep);
            self.open.removed += removed as u64;
        }
        self.stale = self.stale || removed > 0 || self.p.len() != self.rates.len();
        self.record_history();
    }

    fn record_history(&mut self) {
        let mut row = vec![self.time, self.open.vol_in, self.open.vol_out];
        row.extend_from_slice(&self.open.line_vol);
        self.open.history.push_back(row);
        while self.open.history.len() > 2 && self.open.history[1][0] <= self.time - self.open.window
        {
            self.open.history.pop_front();
        }
    }

    /// Mean discharges over the averaging window: (inflow, outflow, lines…).
    fn window_discharges(&self) -> Vec<f64> {
        let (Some(a), Some(b)) = (self.open.history.front(), self.open.history.back()) else {
            return Vec::new();
        };
        let span = b[0] - a[0];
        (1..a.len())
            .map(|k| {
                if span > 0.0 {
                    (b[k] - a[k]) / span
                } else {
                    0.0
                }
            })
            .collect()
    }

    /// The particle ledger.
    pub fn ledger(&self) -> Ledger {
        Ledger {
            created: self.open.created,
            removed: self.open.removed,
            stored: self.p.kind.iter().filter(|k| k.moves()).count() as u64,
        }
    }

    /// Cumulative volumes (m²): (inflow, outflow, each discharge line), since t = 0.
    pub fn cumulative_volumes(&self) -> (f64, f64, Vec<f64>) {
        (
            self.open.vol_in,
            self.open.vol_out,
            self.open.line_vol.clone(),
        )
    }

    /// Names of the discharge lines (`weir` first when the scene has a weir).
    pub fn line_names(&self) -> Vec<String> {
        self.open.lines.iter().map(|l| l.name.clone()).collect()
    }

    /// Stored fluid volume (m²): fluid particles × their cell volume m/ρ0.
    pub fn fluid_volume(&self) -> f64 {
        let rho0 = self.eos.rho0;
        (0..self.p.len())
            .filter(|&i| self.p.kind[i] == Kind::Fluid)
            .map(|i| self.p.mass[i] / rho0)
            .sum()
    }

    /// Water level (m) at x.
    pub fn water_level(&self, x: f64) -> f64 {
        let bed = self.scene.weir.as_ref().map(|w| w.bed_z).unwrap_or(0.0);
        gauges::water_level(&self.p, x, self.dx, bed)
    }

    /// Whether the scene has an inflow boundary (so [`Simulation::set_inflow`] can succeed).
    pub fn has_inflow(&self) -> bool {
        self.open.inflow.is_some()
    }

    /// Current inflow (q, h_in), if the scene has one.
    pub fn inflow(&self) -> Option<(f64, f64)> {
        self.open.inflow.as_ref().map(|f| (f.q, f.depth))
    }

    fn ensure_buffers(&mut self, n: usize) {
        for v in self.y0.iter_mut().chain(self.acc.iter_mut()) {
            v.resize(n, 0.0);
        }
        for v in [&mut self.pres, &mut self.vol] {
            v.resize(n, 0.0);
        }
        self.rates.resize(n, Rates::default());
        self.packed.resize(n, Packed::default());
        self.extrapolated.resize(n, Derived::default());
    }

    /// Failure detection after a step: non-finite state, density beyond the
    /// bound, a particle out of the domain or through a wall.
    fn check(&self) -> Result<()> {
        let p = &self.p;
        let rho0 = self.eos.rho0;
        let bound = self.scene.scheme.max_density_deviation;
        let d = &self.domain;
        // Deeper than the staircase of a bevelled face (≈ Δx/√2) plus the lattice offset.
        let deep = (1.0 + self.scene.scheme.wall_offset) * self.dx;
        for i in 0..p.len() {
            if p.kind[i] != Kind::Fluid {
                if p.kind[i] == Kind::Outflow && !(p.x[i].is_finite() && p.z[i].is_finite()) {
                    return Err(Error::Unstable {
                        t: self.time,
                        cause: "non-finite outflow particle".into(),
                    });
                }
                continue;
            }
            let (x, z) = (p.x[i], p.z[i]);
            if !(x.is_finite()
                && z.is_finite()
                && p.u[i].is_finite()
                && p.w[i].is_finite()
                && p.rho[i].is_finite())
            {
                return Err(Error::Unstable {
                    t: self.time,
                    cause: format!("non-finite state of particle {}", p.id[i]),
                });
            }
            let dev = (p.rho[i] - rho0).abs() / rho0;
            if dev > bound {
                return Err(Error::Unstable {
                    t: self.time,
                    cause: format!(
                        "density deviation {:.1} % at ({x:.4}, {z:.4}) exceeds the bound {:.1} %",
                        100.0 * dev,
                        100.0 * bound
                    ),
                });
            }
            if !(x >= d[0][0] && x <= d[0][1] && z >= d[1][0] && z <= d[1][1]) {
                return Err(Error::Unstable {
                    t: self.time,
                    cause: format!("a fluid particle left the domain at ({x:.4}, {z:.4})"),
                });
            }
            if walls::strictly_inside_any(&self.scene.wall, x, z, deep) {
                return Err(Error::Unstable {
                    t: self.time,
                    cause: format!("a fluid particle penetrated a wall at ({x:.4}, {z:.4})"),
                });
            }
        }
        Ok(())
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

    /// Sets the inflow discharge `q` (m²/s per unit width) and depth `h_in` (m).
    /// Requests the scene does not accept return an [`Error::Input`] naming
    /// the value, the bound and why, and change nothing: non-finite values,
    /// q < 0, h_in ≤ 0, and everything [`Scene::check_inflow`] refuses
    /// (h_in within [crest, domain top less headroom], q up to the
    /// discharge that keeps the reservoir that low and the inflow below
    /// c0/10, and the inflow's top row at most Δx under the reservoir's
    /// level by (12)).
    pub fn set_inflow(&mut self, q: f64, h_in: f64) -> Result<()> {
        self.scene.check_inflow(q, h_in, self.dx)?;
        let Some(inf) = &mut self.open.inflow else {
            return Err(Error::Input(format!(
                "scene `{}` has no inflow boundary",
                self.scene.name
            )));
        };
        let rho0 = self.eos.rho0;
        let (eos, g) = (self.eos, self.prm.g);
        let mass = rho0 * self.dx * self.dx;
        let before = self.p.len();
        let surface = inf.bed + ((h_in / self.dx).round().max(1.0)) * self.dx;
        let keep = inf.set(
            q,
            h_in,
            self.domain[1][1],
            &mut self.p,
            &mut self.open.next_id,
            mass,
            |z| eos.density(rho0 * g * (surface - z)),
        )?;
        self.open.created += (self.p.len() - before) as u64;
        let removed = keep.iter().filter(|k| !**k).count();
        if removed > 0 {
            self.p.retain(&keep);
            self.open.removed += removed as u64;
        }
        let n = self.p.len();
        self.ensure_buffers(n);
        self.sort(None)?;
        self.derive();
        Ok(())
    }

    /// The co-simulation outputs at the current state.
    pub fn outputs(&mut self) -> Outputs {
        self.diagnostics_and_outputs().1
    }

    /// [`Simulation::diagnostics`] and [`Simulation::outputs`] of the current
    /// state, from one evaluation of the derived fields and probes.
    pub fn diagnostics_and_outputs(&mut self) -> (Diagnostics, Outputs) {
        let d = self.diagnostics();
        let diag = d.clone();
        let q = self.window_discharges();
        let mut o = Outputs {
            t: d.t,
            fluid_particles: d.fluid_particles,
            probes: d.probes,
            ..Default::default()
        };
        if let Some(w) = &self.scene.weir {
            let gx = w.head_gauge_x.unwrap_or(w.crest_x - 4.0 * w.design_head);
            o.upstream_level = self.water_level(gx);
            o.weir_head = o.upstream_level - (w.bed_z + w.height);
            o.weir_discharge = q.get(2).copied().unwrap_or(0.0);
            if let Some(sp) = w.level_span {
                let prof = gauges::surface_profiles(&self.p, sp[0], sp[1], self.dx, &|_| {
                    f64::NEG_INFINITY
                });
                if !prof.is_empty() {
                    let mean = prof.iter().map(|c| c.1).sum::<f64>() / prof.len() as f64;
                    o.reservoir_head = mean - (w.bed_z + w.height);
                }
            }
        }
        o.outflow_discharge = q.get(1).copied().unwrap_or(0.0);
        o.inflow_discharge = q.first().copied().unwrap_or(0.0);
        o.line_discharges = q.get(2..).map(|v| v.to_vec()).unwrap_or_default();
        // After a stop on a non-finite state, report zeros rather than NaN
        // (the stop itself was reported as an error).
        let fin = |v: &mut f64| {
            if !v.is_finite() {
                *v = 0.0;
            }
        };
        for v in [
            &mut o.weir_head,
            &mut o.weir_discharge,
            &mut o.upstream_level,
            &mut o.outflow_discharge,
            &mut o.inflow_discharge,
        ] {
            fin(v);
        }
        o.probes
            .iter_mut()
            .chain(o.line_discharges.iter_mut())
            .for_each(fin);
        (diag, o)
    }

    /// The full state as bytes (see [`crate::state`]).
    pub fn save_state(&self) -> Vec<u8> {
        let mut w = state::Writer::default();
        state::write_header(&mut w, &self.scene.to_toml_string());
        w.f64(self.time);
        w.u64(self.steps);
        w.u64(self.total_pairs);
        state::write_particles(&mut w, &self.p);
        let o = &self.open;
        w.u64(o.next_id);
        w.u64(o.created);
        w.u64(o.removed);
        w.f64(o.vol_in);
        w.f64(o.vol_out);
        w.f64s(&o.line_vol);
        w.f64s(&o.inflow.as_ref().map(|f| f.to_floats()).unwrap_or_default());
        w.u64(o.history.len() as u64);
        for row in &o.history {
            w.f64s(row);
        }
        w.0
    }

    /// A new simulation from bytes written by [`Simulation::save_state`]
    /// (possibly in another process).
    pub fn from_state(bytes: &[u8]) -> Result<Simulation> {
        let mut r = state::Reader::new(bytes);
        let scene = Scene::from_toml_str(state::read_header(&mut r)?)
            .map_err(|e| Error::State(format!("scene in state: {e}")))?;
        let mut sim = Simulation::new(scene)?;
        sim.restore_body(&mut r)?;
        Ok(sim)
    }

    /// Restores bytes written by [`Simulation::save_state`] of the same scene.
    pub fn restore_state(&mut self, bytes: &[u8]) -> Result<()> {
        let mut r = state::Reader::new(bytes);
        let text = state::read_header(&mut r)?;
        let scene =
            Scene::from_toml_str(text).map_err(|e| Error::State(format!("scene in state: {e}")))?;
        if scene != self.scene {
            return Err(Error::State(
                "the state belongs to a different scene".into(),
            ));
        }
        self.restore_body(&mut r)
    }

    fn restore_body(&mut self, r: &mut state::Reader) -> Result<()> {
        let time = r.f64()?;
        let steps = r.u64()?;
        let pairs = r.u64()?;
        let p = state::read_particles(r)?;
        let mut o = self.open.clone();
        o.next_id = r.u64()?;
        o.created = r.u64()?;
        o.removed = r.u64()?;
        o.vol_in = r.f64()?;
        o.vol_out = r.f64()?;
        o.line_vol = r.f64s()?;
        if o.line_vol.len() != o.lines.len() {
            return Err(Error::State(
                "discharge lines do not match the scene".into(),
            ));
        }
        let inf = r.f64s()?;
        match &mut o.inflow {
            Some(f) => f.from_floats(&inf)?,
            None if inf.is_empty() => {}
            None => {
                return Err(Error::State(
                    "inflow state for a scene without inflow".into(),
                ))
            }
        }
        let nh = r.u64()? as usize;
        if nh > 10_000_000 {
            return Err(Error::State("corrupt history length".into()));
        }
        o.history.clear();
        for _ in 0..nh {
            o.history.push_back(r.f64s()?);
        }
        if !r.done() {
            return Err(Error::State("trailing bytes after the state".into()));
        }
        if !time.is_finite() || time < 0.0 {
            return Err(Error::State(format!("bad time {time} in state")));
        }
        self.time = time;
        self.steps = steps;
        self.total_pairs = pairs;
        self.p = p;
        self.open = o;
        self.ensure_buffers(self.p.len());
        self.sort(None)?;
        self.derive();
        Ok(())
    }

    /// SPH interpolation of the fluid's [p, u, w] at points (None where dry).
    pub fn sample_points(&mut self, pts: &[(f64, f64)]) -> Vec<Option<[f64; 3]>> {
        self.at_points(pts, operators::interpolate)
    }

    /// The fluid's colour function Σ V W (≈ 1 in water, ½ at a free
    /// surface, 0 in air) at points.
    pub fn colour_at(&mut self, pts: &[(f64, f64)]) -> Vec<f64> {
        self.at_points(pts, operators::colour)
    }

    /// Evaluates a point operator on the current, derived state.
    fn at_points<T>(
        &mut self,
        pts: &[(f64, f64)],
        op: impl Fn(&View, &Params, f64, f64) -> T,
    ) -> Vec<T> {
        if self.stale {
            let _ = self.sort(None);
        }
        self.derive();
        let v = self.view();
        pts.iter().map(|&(x, z)| op(&v, &self.prm, x, z)).collect()
    }

    /// Integral quantities and probes at the current state.
    pub fn diagnostics(&mut self) -> Diagnostics {
        if self.stale {
            // Only fails on clustering, which the next step reports.
            let _ = self.sort(None);
        }
        self.derive();
        let g = self.prm.g;
        let rho0 = self.eos.rho0;
        let p = &self.p;
        let mut d = Diagnostics {
            t: self.time,
            steps: self.steps,
            max_z: f64::MIN,
            ..Default::default()
        };
        for i in 0..p.len() {
            match p.kind[i] {
                Kind::Fluid => {
                    d.fluid_particles += 1;
                    d.e_pot += g * p.mass[i] * p.z[i];
                    let v2 = p.u[i] * p.u[i] + p.w[i] * p.w[i];
                    d.e_kin += 0.5 * p.mass[i] * v2;
                    d.max_speed = d.max_speed.max(v2.sqrt());
                    d.max_density_variation =
                        d.max_density_variation.max((p.rho[i] - rho0).abs() / rho0);
                    d.max_z = d.max_z.max(p.z[i]);
                }
                _ => d.wall_particles += 1,
            }
        }
        let v = self.view();
        d.probes = self
            .scene
            .probe
            .iter()
            .map(|pr| operators::interpolate_pressure(&v, &self.prm, pr.x, pr.z).unwrap_or(0.0))
            .collect();
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn coarse_tank() -> Scene {
        let mut s = Scene::builtin("tank").unwrap();
        s.set_h_over_dx(10.0).unwrap();
        s.set_t_end(0.2).unwrap();
        s
    }

    #[test]
    fn particle_counts_match_the_paper_lattice() {
        let mut s = Scene::builtin("tank").unwrap();
        s.set_h_over_dx(20.0).unwrap();
        let sim = Simulation::new(s).unwrap();
        assert_eq!(sim.particles().count(Kind::Fluid), 800);
    }

    #[test]
    fn serial_and_parallel_runs_are_bit_identical() {
        let mut a = Simulation::new(coarse_tank()).unwrap();
        let mut b = Simulation::new(coarse_tank()).unwrap();
        a.set_threads(1).unwrap();
        b.set_threads(2).unwrap();
        a.advance_to(0.05).unwrap();
        b.advance_to(0.05).unwrap();
        assert_eq!(a.particles(), b.particles());
        assert_eq!(a.steps(), b.steps());
    }

    /// The lists cut to each neighbourhood's motion (`sort` with a reach)
    /// still hold, at the end of every step, every particle within the
    /// support that the rates (fluid) or the extrapolation (walls, inflow
    /// buffer: fluid neighbours) read: case D at H/Δx = 10 to 0.6 s, past
    /// the nappe's landing, where it runs at 2–3 m/s beside a reservoir at
    /// 0.3 m/s; every step that adds or removes no particle is checked.
    #[test]
    fn per_neighbourhood_lists_cover_the_support_through_the_step() {
        let mut s = Scene::builtin("weir").unwrap();
        s.set_h_over_dx(10.0).unwrap();
        let mut sim = Simulation::new(s).unwrap();
        let support2 = sim.prm.kernel.support2;
        let mut checked = 0;
        while sim.time() < 0.6 {
            sim.step_until(0.6).unwrap();
            if sim.stale {
                continue;
            }
            let p = &sim.p;
            for i in 0..p.len() {
                let reads = |j: usize| match p.kind[i] {
                    Kind::Fluid => true,
                    Kind::Outflow => false,
                    _ => p.kind[j] == Kind::Fluid,
                };
                let list = sim.nbrs.of(i);
                for j in (0..p.len()).filter(|&j| j != i && reads(j)) {
                    let d2 = (p.x[i] - p.x[j]).powi(2) + (p.z[i] - p.z[j]).powi(2);
                    assert!(
                        d2 >= support2 || list.contains(&(j as u32)),
                        "t = {}: {j} ({:?}) within the support of {i} ({:?}) but not in its list",
                        sim.time(),
                        p.kind[j],
                        p.kind[i]
                    );
                }
            }
            checked += 1;
        }
        assert!(checked > 100, "{checked} steps checked");
    }

    #[test]
    fn state_round_trip_continues_bit_exactly() {
        let mut a = Simulation::new(coarse_tank()).unwrap();
        a.advance_to(0.02).unwrap();
        let bytes = a.save_state();
        let mut b = Simulation::from_state(&bytes).unwrap();
        a.advance_to(0.04).unwrap();
        b.advance_to(0.04).unwrap();
        assert_eq!(a.particles(), b.particles());
        assert!(Simulation::from_state(&bytes[..bytes.len() - 3]).is_err());
        assert!(b.restore_state(b"junk").is_err());
    }
}
