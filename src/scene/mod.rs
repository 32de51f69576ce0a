//! Scene files (TOML): geometry, resolution, physics, scheme switches, probes.
//!
//! Every field has a documented default; unknown fields and invalid values
//! are rejected with an [`Error::Scene`](crate::Error::Scene) naming the
//! field and the reason. The built-in scenes are embedded in the binary (see
//! [`Scene::builtin`]).
//!
//! This file has the types; the methods of [`Scene`] are split by concern:
//! `parse.rs` (TOML in and out), `builtin.rs` (the embedded scenes,
//! [`Scene::load`]), `validate.rs` ([`Scene::validate`], table by table),
//! `resolution.rs` (Δx, the particle estimate and budget), `geometry.rs`
//! (setters, the computation box), `discharge.rs` (the discharge law (12),
//! the inflow limits) and [`auto_resolution`] (`h_over_dx = "auto"`).

pub mod auto_resolution;
mod builtin;
mod discharge;
mod geometry;
mod parse;
mod resolution;
#[cfg(test)]
mod tests;
mod validate;

pub use auto_resolution::HOverDx;
pub use builtin::{BUILTIN, DEFAULT_SCENE, PAPER_WEIR};
pub use discharge::{rehbock_discharge, rehbock_head, InflowLimits};
use serde::{Deserialize, Serialize};

/// A complete scene description.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Short name (used in output file names).
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Particle spacing.
    pub resolution: Resolution,
    /// Physical constants.
    #[serde(default)]
    pub physics: Physics,
    /// Numerical scheme switches.
    #[serde(default)]
    pub scheme: Scheme,
    /// End time and output cadence.
    pub time: Time,
    /// Bounding box of the computation (particles leaving it stop the run).
    #[serde(default)]
    pub domain: Option<Domain>,
    /// Rectangles initially filled with water at rest-state hydrostatic pressure.
    #[serde(default)]
    pub fluid: Vec<FluidBlock>,
    /// Solid rectangles, discretised as dummy-particle layers near their faces.
    #[serde(default)]
    pub wall: Vec<WallBlock>,
    /// Pressure probes.
    #[serde(default)]
    pub probe: Vec<Probe>,
    /// The weir: gauges for head and discharge, and the discharge-law start.
    #[serde(default)]
    pub weir: Option<Weir>,
    /// Inflow buffer at the upstream end.
    #[serde(default)]
    pub inflow: Option<Inflow>,
    /// Outflow buffer at the downstream end.
    #[serde(default)]
    pub outflow: Option<Outflow>,
    /// Regions where fluid particles are removed (water that simply leaves).
    #[serde(default)]
    pub sink: Vec<Sink>,
    /// Extra discharge lines (e.g. the gate of the weir-gate case).
    #[serde(default)]
    pub discharge_line: Vec<DischargeLine>,
}

/// The weir and its gauges.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Weir {
    /// x of the weir plate's upstream face, the vertical line over the crest
    /// where the discharge is counted (m).
    pub crest_x: f64,
    /// Weir height w̄ above the bed (m).
    pub height: f64,
    /// Design head h̄0 (m), for the discharge law (12) and the default gauge.
    pub design_head: f64,
    /// x of the head gauge (m); default crest_x − 4 h̄0.
    #[serde(default)]
    pub head_gauge_x: Option<f64>,
    /// Bed level (m).
    #[serde(default)]
    pub bed_z: f64,
    /// Optional [x0, x1] (m) over which the mean water level is also reported
    /// (`reservoir_head`): the horizontal reservoir surface that the
    /// draining-reservoir solution (13) assumes, free of sloshing modes.
    #[serde(default)]
    pub level_span: Option<[f64; 2]>,
    /// Averaging window of the discharge outputs (s).
    #[serde(default = "default_window")]
    pub discharge_window: f64,
    /// Start: "discharge_law" (the paper's: with an inflow the upstream
    /// fluid moves at q/depth from (12); a closed reservoir of length L and
    /// depth D starts with the potential flow of its surface falling at q/L,
    /// u = q ξ/(L D), w = −q ζ/(L D), ξ from its upstream end, ζ above the
    /// bed) or "still".
    #[serde(default = "default_start")]
    pub start: String,
}

fn default_window() -> f64 {
    0.25
}

fn default_start() -> String {
    "discharge_law".to_string()
}

impl Weir {
    /// The foot of the weir's discharge gauge (m): the vertical line x =
    /// `crest_x` counts the whole flux over the plate, so it runs from
    /// above down the plate's upstream face to the foot of the wall block
    /// whose face carries the crest (the bed for a plate standing on it; the
    /// top of a gate opening under the plate). A particle's cell crosses
    /// the line gradually, over Δx of travel: a line starting at the crest
    /// dropped the part of each crossing made below the crest, and read
    /// 1–3 % low at steady state. Without such a block, the bed.
    pub fn gauge_foot(&self, walls: &[WallBlock]) -> f64 {
        let crest = self.bed_z + self.height;
        walls
            .iter()
            .filter(|b| (b.x[0] - self.crest_x).abs() < 1e-9 && (b.z[1] - crest).abs() < 1e-9)
            .map(|b| b.z[0])
            .fold(None, |m: Option<f64>, z| Some(m.map_or(z, |m| m.min(z))))
            .unwrap_or(self.bed_z)
    }
}

/// The inflow buffer (Federico et al. 2012, modified): columns of buffer
/// particles upstream of `x`, moving at U = q / (rows Δx).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Inflow {
    /// Inflow threshold (m): buffer particles crossing it become fluid.
    pub x: f64,
    /// Bed level at the inflow (m).
    #[serde(default)]
    pub bed_z: f64,
    /// Discharge per unit width q (m²/s).
    pub q: f64,
    /// Depth h_in (m).
    pub depth: f64,
    /// Buffer width in Δx (≥ κ).
    #[serde(default = "default_columns")]
    pub columns: usize,
}

/// The outflow buffer (Aristodemo et al. 2015).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Outflow {
    /// Outflow threshold (m): fluid crossing it is frozen; removed past x + width.
    pub x: f64,
    /// Buffer width in Δx (≥ κ).
    #[serde(default = "default_columns")]
    pub columns: usize,
}

fn default_columns() -> usize {
    4
}

/// A rectangle that removes fluid particles entering it.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Sink {
    /// [x0, x1] (m).
    pub x: [f64; 2],
    /// [z0, z1] (m).
    pub z: [f64; 2],
}

/// A vertical line segment through which the discharge is counted.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DischargeLine {
    /// Name (column in `series.csv`).
    pub name: String,
    /// x (m).
    pub x: f64,
    /// [z0, z1] (m).
    pub z: [f64; 2],
}

/// Resolution: either `dx` directly, or `h_over_dx` relative to `reference_depth`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Resolution {
    /// Reference depth H (m): sets Δx = H / h_over_dx, the velocity scale
    /// sqrt(2 g H) for c0, and t* = t sqrt(g/H).
    pub reference_depth: f64,
    /// H/Δx (the paper's resolution measure): a number, or `"auto"` (weir
    /// scenes only: the coarsest H/Δx of the measured case-D table that
    /// meets `target_cd_error`, see [`crate::scene::auto_resolution`]). Default 40.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub h_over_dx: Option<HOverDx>,
    /// With `h_over_dx = "auto"` (and only then): the accepted relative
    /// error of the discharge coefficient against (12), e.g. 0.02.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target_cd_error: Option<f64>,
    /// Particle spacing Δx (m); overrides a numeric `h_over_dx` (not
    /// allowed with `"auto"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dx: Option<f64>,
}

/// Physical constants.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Physics {
    /// Gravity (m/s²), acting in −z.
    pub g: f64,
    /// Reference density ρ0 (kg/m³).
    pub rho0: f64,
    /// Tait exponent γ.
    pub gamma: f64,
    /// Sound speed c0 (m/s). If absent: `c0_factor · u_ref`.
    pub c0: Option<f64>,
    /// c0 in multiples of the expected maximum speed (default 10, i.e. ≤ 1 % density variation).
    pub c0_factor: f64,
    /// Expected maximum speed (m/s); default sqrt(2 g H_ref).
    pub u_ref: Option<f64>,
}

impl Default for Physics {
    fn default() -> Self {
        Physics {
            g: 9.81,
            rho0: 1000.0,
            gamma: 7.0,
            c0: None,
            c0_factor: 10.0,
            u_ref: None,
        }
    }
}

/// Scheme switches and numerical parameters.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Scheme {
    /// The paper's hydrostatic correction Π_ij in the density diffusion (9).
    pub hydrostatic_correction: bool,
    /// Ferrari density diffusion (second sum of (7)).
    pub density_diffusion: bool,
    /// Kernel support factor κ.
    pub kappa: f64,
    /// CFL number on d/(c0 + max|u|).
    pub cfl: f64,
    /// Force condition factor: dt ≤ factor · sqrt(d / max|a|).
    pub force_factor: f64,
    /// Number of dummy-particle layers in walls (≥ 4 per the paper).
    pub wall_layers: usize,
    /// Offset of the dummy lattice from the wall face, in Δx, into the solid.
    /// Default ½: fluid and dummy particles then form one uniform lattice and
    /// the first layer lies on the interface of the particle lattice (the
    /// fluid cells end at the face, the dummy cells begin there). 0 puts the
    /// first layer on the geometric face (measured worse: the tank at
    /// H/Δx = 20 gains +0.5 % E_pot in 4 s against −0.05 % with ½).
    pub wall_offset: f64,
    /// Soft repulsion of the first wall layer.
    pub wall_repulsion: bool,
    /// Repulsion range in Δx. 1 (the default) reaches exactly to the fluid's
    /// rest position Δx off the first layer, so still water feels nothing,
    /// while the ranges of neighbouring first-layer particles overlap and
    /// leave no gap. With ½ a particle aimed between two first-layer
    /// particles met no force at all: at H/Δx = 80 splash under the nappe
    /// went through the weir plate at t = 0.6 s (`validate weir`); with 1
    /// the same run stays clean, max Δρ/ρ0 7.5 % against 22.6 %.
    pub repulsion_radius: f64,
    /// Repulsion strength: peak acceleration = strength · c0² / range.
    pub repulsion_strength: f64,
    /// Stop the run if |ρ − ρ0|/ρ0 exceeds this anywhere in the fluid.
    pub max_density_deviation: f64,
    /// Particle budget: a simulation whose estimated particle count at the
    /// start ([`Scene::estimated_particles`]: fluid blocks, inflow buffer
    /// and wall layers, from the geometry alone) exceeds it is refused
    /// before anything is allocated, with an error on
    /// `resolution.h_over_dx` (or `resolution.dx`) naming the estimate and
    /// the finest H/Δx within the budget. Measured about 0.7 kB per
    /// particle (peak RSS of `weir` at H/Δx = 160 and 250, 67 k and 161 k
    /// particles, 1 and 2 threads), so the default 200 000 holds one
    /// simulation near 150 MB at the start and within about 300 MB as the
    /// flume downstream fills (case D: +25 % particles) and the particle
    /// arrays grow; a step then takes about 0.1 s on 2 cores. The finest
    /// resolution it allows for `weir` is H/Δx = 275 (the FMU's declared
    /// maximum of `h_over_dx`).
    pub max_particles: usize,
}

impl Default for Scheme {
    fn default() -> Self {
        Scheme {
            hydrostatic_correction: true,
            density_diffusion: true,
            kappa: 3.0,
            cfl: 0.8,
            force_factor: 0.25,
            wall_layers: 4,
            wall_offset: 0.5,
            wall_repulsion: true,
            repulsion_radius: 1.0,
            repulsion_strength: 0.05,
            max_density_deviation: 0.1,
            max_particles: DEFAULT_MAX_PARTICLES,
        }
    }
}

/// Default particle budget `scheme.max_particles` (see there).
pub const DEFAULT_MAX_PARTICLES: usize = 200_000;

/// The coarsest resolution a scene accepts, H/Δx ≥ 2.
pub const MIN_H_OVER_DX: f64 = 2.0;

/// Share of the height from the inflow bed to the domain top kept free
/// above the inflow depth and above the reservoir level that the discharge
/// law (12) gives for the inflow discharge ([`Scene::inflow_limits`]).
/// Measured on `weir` with the largest discharge this leaves (q = 0.681
/// m²/s at h_in = 0.765 m, the reservoir at 0.765 m under a top at 0.9 m):
/// the highest fluid particle in 3 s stays at 0.82 m (H/Δx 40); with
/// 10 % headroom (q = 0.794 at 0.81 m) it reached 0.875 m (H/Δx 30), and
/// q = 1 m²/s left the domain through the top.
pub const INFLOW_HEADROOM: f64 = 0.15;

/// Largest inflow speed q/h_in in multiples of c0: Mach 0.1, the
/// weakly-compressible assumption (density varies by about (U/c0)² = 1 %).
pub const INFLOW_MAX_MACH: f64 = 0.1;

/// Time control.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Time {
    /// End time (s). Either this or `t_star_end`.
    #[serde(default)]
    pub t_end: Option<f64>,
    /// End time in t* = t sqrt(g / H_ref).
    #[serde(default)]
    pub t_star_end: Option<f64>,
    /// Interval (s) between rows of `series.csv`; default t_end/200.
    #[serde(default)]
    pub output_interval: Option<f64>,
    /// Interval (s) between VTK snapshots; default: start and end only (0).
    #[serde(default)]
    pub snapshot_interval: Option<f64>,
}

/// Axis-aligned box.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Domain {
    /// [x_min, x_max] (m).
    pub x: [f64; 2],
    /// [z_min, z_max] (m).
    pub z: [f64; 2],
}

/// A rectangle of water.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FluidBlock {
    /// [x0, x1] (m).
    pub x: [f64; 2],
    /// [z0, z1] (m).
    pub z: [f64; 2],
    /// Initial velocity (m/s).
    #[serde(default)]
    pub velocity: [f64; 2],
    /// Free-surface level for the initial hydrostatic pressure; default z1.
    #[serde(default)]
    pub surface: Option<f64>,
}

/// A solid rectangle. Dummy particles sit on a lattice of spacing Δx anchored
/// at `anchor`, and fill only the `wall_layers` nearest the solid's faces.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct WallBlock {
    /// [x0, x1] (m).
    pub x: [f64; 2],
    /// [z0, z1] (m).
    pub z: [f64; 2],
    /// Lattice anchor (m): a point on the fluid-facing corner; default (0, 0).
    #[serde(default)]
    pub anchor: Option<[f64; 2]>,
    /// A sharp crest: the top face falls at 45° in +x from (x0, z1), as the
    /// downstream bevel of a sharp-crested weir plate.
    #[serde(default)]
    pub bevel: bool,
}

/// A pressure probe.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Probe {
    /// Name (column in `series.csv`).
    pub name: String,
    /// x (m).
    pub x: f64,
    /// z (m).
    pub z: f64,
}

impl Scene {
    /// Expected maximum speed u_ref (m/s).
    pub fn u_ref(&self) -> f64 {
        self.physics
            .u_ref
            .unwrap_or_else(|| (2.0 * self.physics.g * self.resolution.reference_depth).sqrt())
    }

    /// Reference sound speed c0 (m/s).
    pub fn c0(&self) -> f64 {
        self.physics
            .c0
            .unwrap_or(self.physics.c0_factor * self.u_ref())
    }

    /// End time (s).
    pub fn t_end(&self) -> f64 {
        match (self.time.t_end, self.time.t_star_end) {
            (Some(t), _) => t,
            (None, Some(ts)) => ts * self.t_scale(),
            (None, None) => 1.0,
        }
    }

    /// The time scale sqrt(H/g) (s) of t* = t / scale.
    pub fn t_scale(&self) -> f64 {
        (self.resolution.reference_depth / self.physics.g).sqrt()
    }
}
