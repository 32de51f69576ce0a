//! The safe simulation API that the CLI, the C API and the FMI shell sit on.
//!
//! One [`Simulation`] owns its particles, scratch buffers and its own rayon
//! thread pool: there is no global state, and two instances in two threads do
//! not interfere. Every parallel loop writes only places of its own: the
//! per-particle passes their particle's slot, the pair pass's column tasks
//! their column's sums and their gift to the next column (added in a fixed
//! order afterwards), so results are bit-identical for any thread count.
//!
//! This file has the types and the getters; the methods of [`Simulation`]
//! are split by concern: `setup.rs` ([`Simulation::new`]), `passes.rs` (the
//! cell sort, the EOS, packing and rates passes, the RK4 step and its
//! check, [`Simulation::advance_to`]), `fluid_blocks.rs` (the rates pass's
//! vector path for the fluid), `list_reuse.rs` (keeping the lists
//! for the next steps while they cover them), `open.rs` (open-boundary
//! bookkeeping, [`Simulation::set_inflow`], the discharge window, the
//! [`Ledger`]), `outputs.rs` ([`Outputs`], [`Diagnostics`], sampling) and
//! `persistence.rs` (save and restore, in the byte format of [`state`]).

use crate::error::{Error, Result};
use crate::scene::Scene;
use crate::sph::gauges::Line;
use crate::sph::monaghan1994_eos::Eos;
use crate::sph::neighbours::{CellGrid, NeighbourList};
use crate::sph::open_boundaries::InflowState;
use crate::sph::operators::{Derived, Packed, PairSums, Params, Partial};
use crate::sph::particles::Particles;

mod affine;
mod cells;
mod fluid_blocks;
mod list_reuse;
mod open;
mod outputs;
mod passes;
mod persistence;
mod phases;
pub use phases::{PhaseTimes, PHASE_NAMES};
mod plate;
pub use plate::PlateLoads;
mod setup;
pub mod state;
#[cfg(test)]
mod tests;

/// Particles per parallel work item ([`affine::run`]): about 16 items per
/// pass, within 128–512 (small scenes need several items per thread to
/// balance; large ones fewer, larger items). The split never changes a
/// result.
fn chunk_len(n: usize) -> usize {
    (n / 16).clamp(128, 512)
}

/// The neighbour lists' largest reach beyond the support, in Δx: it bounds
/// the step to (SKIN − SKIN_MARGIN) Δx / (2 max|u|), i.e. 0.325 Δx /
/// max|u|, which is below the CFL limit 1.2 Δx / (c0 + max|u|) only where
/// max|u| > 0.37 c0 (12 m/s in case D at H/Δx 80, never reached). The
/// cells are support + skin wide, and the gap from a particle to the cells
/// two away, which the list check bounds, is at least the skin less the
/// margin: with partial rebuilds ([`Simulation::refresh_lists`]) that gap
/// is what most often sends the lists to a full build, so the skin is
/// wider than the 0.45 of before; 0.55 and 0.6 measured slower or within
/// the noise (`docs/BENCHMARKS.md`, the table of changes).
const SKIN: f64 = 0.7;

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
    /// The pair pass's per-particle sums, and what each cell column gave
    /// the next one ([`crate::sph::operators::fluid_pairs_column`]).
    partial: Vec<Partial>,
    left: Vec<PairSums>,
    /// The pair pass's buffer of each cell column (kept, so the pass
    /// allocates nothing).
    column_bufs: Vec<Vec<PairSums>>,
    // RK4 start-of-step state and accumulators.
    y0: [Vec<f64>; 5],
    acc: [Vec<f64>; 5],
    order: Vec<usize>,
    /// The box of the velocities in each cell, then over the 3 × 3 cells
    /// around (scratch of [`Self::sort`]).
    cell_velocities: Vec<[f64; 4]>,
    /// Scratch of [`Self::sort`], one value per cell.
    scratch_cells: Vec<[f64; 4]>,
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
    /// What the neighbour lists were built from ([`list_reuse`]).
    built: list_reuse::BuiltLists,
    /// Steps that kept the lists of an earlier one.
    list_reuses: u64,
    /// Whether the last exact list check ([`Simulation::lists_cover_exactly`])
    /// left the partial rebuild a chance: no list it cannot mend, and no
    /// more short lists than it renews.
    mendable: bool,
    /// Apply the first RK stage in the pass that computes its rates, with
    /// the step the limits other than the force limit give (always, but in
    /// the test that compares it with the separate pass).
    fuse_first_stage: bool,
    /// Run the rates pass's fluid in vector blocks (`fluid_blocks.rs`;
    /// always, but in the test that compares them with one particle at a
    /// time).
    vector_rates: bool,
    /// Steps that renewed some of the lists only
    /// ([`Simulation::refresh_lists`]).
    list_refreshes: u64,
    /// Where the steps' wall time went ([`phases`]).
    phases: PhaseTimes,
    /// Scratch of [`Self::lists_cover`]: per cell, the boxes of the
    /// displacements over the 3 × 3 cells around and over each side's
    /// strip of the cells two away, and the union pass's.
    reuse_boxes: Vec<[f64; 8]>,
    reuse_ring: Vec<[f64; 8]>,
    reuse_tmp: Vec<[f64; 8]>,
    /// Scratch of [`Simulation::refresh_lists`]: per cell, the boxes of the
    /// coming step's displacements over the 3 × 3 cells around and over
    /// each side's strip, and the union pass's.
    refresh_boxes: [Vec<[f64; 4]>; 3],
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

fn build_pool(threads: usize) -> Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::Input(format!("cannot start {threads} threads: {e}")))
}

impl Simulation {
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

    /// Steps that kept the neighbour lists (and cell sort) of an earlier
    /// step instead of building new ones.
    pub fn list_reuses(&self) -> u64 {
        self.list_reuses
    }

    /// Steps that renewed only the lists that no longer covered them,
    /// keeping the others and the particles' order.
    pub fn list_refreshes(&self) -> u64 {
        self.list_refreshes
    }

    /// Wall time spent in each phase of the steps so far (s): a diagnostic
    /// (`weirsph bench` reports it); take the difference of two readings
    /// ([`PhaseTimes::since`]) for the steps between them.
    pub fn phase_times(&self) -> PhaseTimes {
        self.phases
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

    /// Pressure of every particle (Pa), in the order of
    /// [`Simulation::particles`], as of the last Runge–Kutta stage;
    /// [`Simulation::evaluate_fields`] brings it to the current state.
    pub fn pressures(&self) -> &[f64] {
        &self.pres
    }

    /// The computational box [[x0, x1], [z0, z1]] (m).
    pub fn domain(&self) -> [[f64; 2]; 2] {
        self.domain
    }
}
