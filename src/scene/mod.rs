//! Scene files (TOML): geometry, resolution, physics, scheme switches, probes.
//!
//! Every field has a documented default; unknown fields and invalid values
//! are rejected with an [`Error::Scene`] naming the field and the reason.
//! The built-in scenes are embedded in the binary (see [`Scene::builtin`]).

pub mod auto_resolution;

use crate::error::{scene_err, Error, Result};
pub use auto_resolution::HOverDx;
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

const TANK: &str = include_str!("../../examples/scenes/tank.toml");
const DRAIN: &str = include_str!("../../examples/scenes/drain.toml");
const WEIR_GATE: &str = include_str!("../../examples/scenes/weir-gate.toml");
const WEIR: &str = include_str!("../../examples/scenes/weir.toml");
const WEIR_PAPER: &str = include_str!("../../examples/scenes/weir-paper.toml");

/// Names of the embedded scenes.
pub const BUILTIN: &[&str] = &["weir", "tank", "drain", "weir-gate", "weir-paper"];

/// The built-in scene with case D on the paper's full domain (what
/// `validate weir` and the domain study start from).
pub const PAPER_WEIR: &str = "weir-paper";

/// The default scene of the main job.
pub const DEFAULT_SCENE: &str = "weir";

/// The discharge law (12): q per unit width (m²/s) of a full-width
/// sharp-crested weir of height `w` under head `h0`.
pub fn rehbock_discharge(g: f64, w: f64, h0: f64) -> f64 {
    if h0 <= 0.0 {
        return 0.0;
    }
    2.0 * (2.0 * g).sqrt() / 3.0 * (0.611 + 0.075 * h0 / w) * h0.powf(1.5)
}

/// The head h0 that (12) gives for discharge `q` (bisection).
pub fn rehbock_head(g: f64, w: f64, q: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, 10.0 * w.max(1.0));
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if rehbock_discharge(g, w, mid) < q {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

impl Scene {
    /// Parses and validates a scene from TOML text.
    pub fn from_toml_str(text: &str) -> Result<Scene> {
        let scene: Scene = toml::from_str(text).map_err(|e| {
            let msg = e.message().to_string();
            let field = toml_error_field(&msg, text, e.span());
            scene_err(&field, msg)
        })?;
        scene.validate()?;
        Ok(scene)
    }

    /// Reads a scene from a file.
    pub fn from_file(path: &std::path::Path) -> Result<Scene> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| Error::Io(format!("{}: {e}", path.display())))?;
        Scene::from_toml_str(&text)
    }

    /// One of the embedded scenes by name (see [`BUILTIN`]).
    pub fn builtin(name: &str) -> Result<Scene> {
        let text = match name {
            "tank" => TANK,
            "drain" => DRAIN,
            "weir-gate" => WEIR_GATE,
            "weir" => WEIR,
            "weir-paper" => WEIR_PAPER,
            _ => {
                return Err(Error::Input(format!(
                    "no built-in scene `{name}` (built-in: {})",
                    BUILTIN.join(", ")
                )))
            }
        };
        Scene::from_toml_str(text)
    }

    /// A built-in name or a path to a TOML file.
    pub fn load(name_or_path: &str) -> Result<Scene> {
        let path = std::path::Path::new(name_or_path);
        if BUILTIN.contains(&name_or_path) {
            Scene::builtin(name_or_path)
        } else if !path.exists() && !name_or_path.contains('/') && !name_or_path.ends_with(".toml")
        {
            Err(Error::Input(format!(
                "no built-in scene `{name_or_path}` and no such file (built-in: {})",
                BUILTIN.join(", ")
            )))
        } else {
            Scene::from_file(path)
        }
    }

    /// Serialises back to TOML.
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }

    /// Particle spacing Δx (m).
    pub fn dx(&self) -> f64 {
        match (self.resolution.dx, self.h_over_dx()) {
            (Some(dx), _) => dx,
            (None, Some(n)) => self.resolution.reference_depth / n,
            (None, None) => self.resolution.reference_depth / 40.0,
        }
    }

    /// H/Δx as a number: the given one, or the one `"auto"` picks (None if
    /// not set, or if `"auto"` cannot pick; [`Scene::validate`] reports that).
    pub fn h_over_dx(&self) -> Option<f64> {
        match self.resolution.h_over_dx {
            Some(HOverDx::Value(n)) => Some(n),
            Some(HOverDx::Auto) => self.auto_resolution().ok().flatten().map(|c| c.h_over_dx),
            None => None,
        }
    }

    /// The choice of `h_over_dx = "auto"` (None for a numeric or absent H/Δx).
    pub fn auto_resolution(&self) -> Result<Option<crate::scene::auto_resolution::Choice>> {
        const FIELD: &str = "resolution.h_over_dx";
        if self.resolution.h_over_dx != Some(HOverDx::Auto) {
            return Ok(None);
        }
        if self.weir.is_none() {
            return Err(scene_err(
                FIELD,
                "\"auto\" needs a [weir]: its table is measured on the weir (case D)",
            ));
        }
        let target = self.resolution.target_cd_error.ok_or_else(|| {
            scene_err(
                "resolution.target_cd_error",
                "h_over_dx = \"auto\" needs the accepted discharge-coefficient error, e.g. target_cd_error = 0.02",
            )
        })?;
        let w = self.weir.as_ref().expect("checked above");
        crate::scene::auto_resolution::pick_for(target, w.design_head / w.height).map(Some)
    }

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

    /// Sets the resolution to H/Δx = `n` (clears an explicit `dx`).
    pub fn set_h_over_dx(&mut self, n: f64) -> Result<()> {
        self.resolution.h_over_dx = Some(HOverDx::Value(n));
        self.resolution.target_cd_error = None;
        self.resolution.dx = None;
        self.validate()
    }

    /// Sets the end time (s).
    pub fn set_t_end(&mut self, t: f64) -> Result<()> {
        self.time.t_end = Some(t);
        self.time.t_star_end = None;
        self.validate()
    }

    /// Moves and/or resizes the weir plate (a value ≤ 0 keeps that one): the
    /// bevelled wall block whose face is at the crest, the weir gauges, the
    /// upstream fluid block (to depth w + h0, h0 from (12) for the inflow's
    /// q, the discharge-law start) and the inflow depth follow.
    pub fn set_weir(&mut self, height: f64, crest_x: f64) -> Result<()> {
        let w = self
            .weir
            .clone()
            .ok_or_else(|| scene_err("weir", "the scene has no [weir] to change"))?;
        let h = if height > 0.0 { height } else { w.height };
        let x = if crest_x > 0.0 { crest_x } else { w.crest_x };
        if !(h.is_finite() && x.is_finite()) {
            return Err(scene_err("weir", "height and crest_x must be finite"));
        }
        let k = self
            .wall
            .iter()
            .position(|b| (b.x[0] - w.crest_x).abs() < 1e-9)
            .ok_or_else(|| scene_err("wall", "no wall block has its face at weir.crest_x"))?;
        let thick = self.wall[k].x[1] - self.wall[k].x[0];
        let b = &mut self.wall[k];
        b.x = [x, x + thick];
        b.z[1] = w.bed_z + h;
        b.anchor = Some([x, w.bed_z + h]);
        let q = self
            .inflow
            .as_ref()
            .map(|f| f.q)
            .unwrap_or_else(|| rehbock_discharge(self.physics.g, w.height, w.design_head));
        let h0 = rehbock_head(self.physics.g, h, q);
        for f in self
            .fluid
            .iter_mut()
            .filter(|f| (f.x[1] - w.crest_x).abs() < 1e-9)
        {
            f.x[1] = x;
            f.z[1] = w.bed_z + h + h0;
        }
        if let Some(inf) = &mut self.inflow {
            inf.depth = h + h0;
        }
        let wm = self.weir.as_mut().expect("checked above");
        wm.height = h;
        wm.crest_x = x;
        wm.design_head = h0;
        if self.outflow.as_ref().is_some_and(|o| o.x <= x + thick) {
            return Err(scene_err(
                "weir.crest_x",
                format!("the weir at x = {x} m must lie upstream of the outflow"),
            ));
        }
        self.validate()
    }

    /// Sets the flume length from the inflow to the outflow threshold (m).
    pub fn set_flume_length(&mut self, length: f64) -> Result<()> {
        let x_in = self.inflow.as_ref().map(|f| f.x).unwrap_or(0.0);
        let x_out = x_in + length;
        let crest = self.weir.as_ref().map(|w| w.crest_x).unwrap_or(x_in);
        if !(length.is_finite() && x_out > crest + 0.2) {
            return Err(scene_err(
                "flume_length",
                format!("must put the outflow at least 0.2 m past the weir, got {length} m"),
            ));
        }
        let o = self
            .outflow
            .as_mut()
            .ok_or_else(|| scene_err("outflow", "the scene has no outflow to move"))?;
        let old = o.x;
        o.x = x_out;
        if let Some(d) = &mut self.domain {
            d.x[1] += x_out - old;
        }
        for b in self.wall.iter_mut().filter(|b| b.x[1] >= old) {
            b.x[1] = b.x[1].max(x_out + 1.0);
        }
        self.validate()
    }

    /// Checks every value; the error names the first bad field.
    pub fn validate(&self) -> Result<()> {
        fn pos(v: f64, field: &str) -> Result<()> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(scene_err(
                    field,
                    format!("must be a positive finite number, got {v}"),
                ))
            }
        }
        fn span(v: [f64; 2], field: &str) -> Result<()> {
            if v[0].is_finite() && v[1].is_finite() && v[1] > v[0] {
                Ok(())
            } else {
                Err(scene_err(
                    field,
                    format!("must be [low, high] with low < high, got {v:?}"),
                ))
            }
        }
        if self.name.trim().is_empty() {
            return Err(scene_err("name", "must not be empty"));
        }
        let r = &self.resolution;
        pos(r.reference_depth, "resolution.reference_depth")?;
        if r.h_over_dx == Some(HOverDx::Auto) {
            if r.dx.is_some() {
                return Err(scene_err(
                    "resolution.dx",
                    "cannot be combined with h_over_dx = \"auto\"",
                ));
            }
            self.auto_resolution()?;
        } else if r.target_cd_error.is_some() {
            return Err(scene_err(
                "resolution.target_cd_error",
                "only applies with h_over_dx = \"auto\"",
            ));
        }
        if let Some(HOverDx::Value(n)) = r.h_over_dx {
            pos(n, "resolution.h_over_dx")?;
            if n < MIN_H_OVER_DX {
                return Err(scene_err(
                    "resolution.h_over_dx",
                    format!(
                        "must be ≥ {MIN_H_OVER_DX} (the finest is bounded by scheme.max_particles), got {n}"
                    ),
                ));
            }
        }
        if let Some(dx) = r.dx {
            pos(dx, "resolution.dx")?;
        }
        let p = &self.physics;
        pos(p.g, "physics.g")?;
        pos(p.rho0, "physics.rho0")?;
        if !(p.gamma.is_finite() && p.gamma >= 1.0) {
            return Err(scene_err(
                "physics.gamma",
                format!("must be ≥ 1, got {}", p.gamma),
            ));
        }
        if let Some(c0) = p.c0 {
            pos(c0, "physics.c0")?;
        }
        pos(p.c0_factor, "physics.c0_factor")?;
        if let Some(u) = p.u_ref {
            pos(u, "physics.u_ref")?;
        }
        let s = &self.scheme;
        pos(s.kappa, "scheme.kappa")?;
        if !(1.5..=5.0).contains(&s.kappa) {
            return Err(scene_err(
                "scheme.kappa",
                format!("must be within 1.5..5, got {}", s.kappa),
            ));
        }
        pos(s.cfl, "scheme.cfl")?;
        if s.cfl > 5.0 {
            return Err(scene_err(
                "scheme.cfl",
                format!("must be ≤ 5, got {}", s.cfl),
            ));
        }
        pos(s.force_factor, "scheme.force_factor")?;
        if s.wall_layers == 0 || s.wall_layers > 10 {
            return Err(scene_err(
                "scheme.wall_layers",
                format!("must be within 1..10, got {}", s.wall_layers),
            ));
        }
        if !(s.wall_offset.is_finite() && (0.0..=1.0).contains(&s.wall_offset)) {
            return Err(scene_err(
                "scheme.wall_offset",
                format!("must be within 0..1 (in Δx), got {}", s.wall_offset),
            ));
        }
        pos(s.repulsion_radius, "scheme.repulsion_radius")?;
        if !(s.repulsion_strength.is_finite() && s.repulsion_strength >= 0.0) {
            return Err(scene_err("scheme.repulsion_strength", "must be ≥ 0"));
        }
        pos(s.max_density_deviation, "scheme.max_density_deviation")?;
        if s.max_particles == 0 {
            return Err(scene_err("scheme.max_particles", "must be ≥ 1"));
        }
        let t = &self.time;
        match (t.t_end, t.t_star_end) {
            (Some(v), _) => pos(v, "time.t_end")?,
            (None, Some(v)) => pos(v, "time.t_star_end")?,
            (None, None) => return Err(scene_err("time", "needs `t_end` (s) or `t_star_end`")),
        }
        if let Some(v) = t.output_interval {
            pos(v, "time.output_interval")?;
        }
        if let Some(v) = t.snapshot_interval {
            if !(v.is_finite() && v >= 0.0) {
                return Err(scene_err(
                    "time.snapshot_interval",
                    "must be ≥ 0 (0: first and last only)",
                ));
            }
        }
        if let Some(d) = &self.domain {
            span(d.x, "domain.x")?;
            span(d.z, "domain.z")?;
        }
        if self.fluid.is_empty() {
            return Err(scene_err("fluid", "at least one [[fluid]] block is needed"));
        }
        for (i, f) in self.fluid.iter().enumerate() {
            span(f.x, &format!("fluid[{i}].x"))?;
            span(f.z, &format!("fluid[{i}].z"))?;
            if !(f.velocity[0].is_finite() && f.velocity[1].is_finite()) {
                return Err(scene_err(&format!("fluid[{i}].velocity"), "must be finite"));
            }
            if let Some(sf) = f.surface {
                if !sf.is_finite() {
                    return Err(scene_err(&format!("fluid[{i}].surface"), "must be finite"));
                }
            }
        }
        for (i, w) in self.wall.iter().enumerate() {
            span(w.x, &format!("wall[{i}].x"))?;
            span(w.z, &format!("wall[{i}].z"))?;
            if let Some(a) = w.anchor {
                if !(a[0].is_finite() && a[1].is_finite()) {
                    return Err(scene_err(&format!("wall[{i}].anchor"), "must be finite"));
                }
            }
        }
        for (i, p) in self.probe.iter().enumerate() {
            if p.name.is_empty() || p.name.contains(',') {
                return Err(scene_err(
                    &format!("probe[{i}].name"),
                    "must be non-empty without commas",
                ));
            }
            if !(p.x.is_finite() && p.z.is_finite()) {
                return Err(scene_err(&format!("probe[{i}]"), "x and z must be finite"));
            }
        }
        if let Some(w) = &self.weir {
            pos(w.height, "weir.height")?;
            pos(w.design_head, "weir.design_head")?;
            pos(w.discharge_window, "weir.discharge_window")?;
            if !w.crest_x.is_finite()
                || !w.bed_z.is_finite()
                || w.head_gauge_x.is_some_and(|x| !x.is_finite())
            {
                return Err(scene_err(
                    "weir",
                    "crest_x, bed_z and head_gauge_x must be finite",
                ));
            }
            if let Some(sp) = w.level_span {
                span(sp, "weir.level_span")?;
            }
            if w.start != "discharge_law" && w.start != "still" {
                return Err(scene_err(
                    "weir.start",
                    format!("must be \"discharge_law\" or \"still\", got {:?}", w.start),
                ));
            }
        }
        if let Some(f) = &self.inflow {
            if !(f.q.is_finite() && f.q >= 0.0) {
                return Err(scene_err(
                    "inflow.q",
                    format!("must be finite and ≥ 0, got {}", f.q),
                ));
            }
            pos(f.depth, "inflow.depth")?;
            if !f.x.is_finite() || !f.bed_z.is_finite() {
                return Err(scene_err("inflow.x", "must be finite"));
            }
            if (f.columns as f64) < self.scheme.kappa {
                return Err(scene_err(
                    "inflow.columns",
                    format!("must be ≥ κ = {}", self.scheme.kappa),
                ));
            }
        }
        if let Some(o) = &self.outflow {
            if !o.x.is_finite() {
                return Err(scene_err("outflow.x", "must be finite"));
            }
            if (o.columns as f64) < self.scheme.kappa {
                return Err(scene_err(
                    "outflow.columns",
                    format!("must be ≥ κ = {}", self.scheme.kappa),
                ));
            }
        }
        for (i, k) in self.sink.iter().enumerate() {
            span(k.x, &format!("sink[{i}].x"))?;
            span(k.z, &format!("sink[{i}].z"))?;
        }
        for (i, l) in self.discharge_line.iter().enumerate() {
            span(l.z, &format!("discharge_line[{i}].z"))?;
            if !l.x.is_finite() || l.name.is_empty() || l.name.contains(',') {
                return Err(scene_err(
                    &format!("discharge_line[{i}]"),
                    "needs a finite x and a name without commas",
                ));
            }
        }
        Ok(())
    }

    /// The computation box [[x0, x1], [z0, z1]] (m): `domain`, or else the
    /// fluid blocks' bounds widened by (wall_layers + κ) Δx at the sides
    /// and the bottom and by the reference depth H at the top.
    pub fn domain_box(&self) -> [[f64; 2]; 2] {
        self.domain_box_at(self.dx())
    }

    fn domain_box_at(&self, dx: f64) -> [[f64; 2]; 2] {
        if let Some(d) = &self.domain {
            return [d.x, d.z];
        }
        let m = (self.scheme.wall_layers as f64 + self.scheme.kappa) * dx;
        let f = &self.fluid;
        let x0 = f.iter().map(|f| f.x[0]).fold(f64::MAX, f64::min);
        let x1 = f.iter().map(|f| f.x[1]).fold(f64::MIN, f64::max);
        let z0 = f.iter().map(|f| f.z[0]).fold(f64::MAX, f64::min);
        let z1 = f.iter().map(|f| f.z[1]).fold(f64::MIN, f64::max);
        [
            [x0 - m, x1 + m],
            [z0 - m, z1 + self.resolution.reference_depth],
        ]
    }

    /// An upper estimate of the particles [`crate::Simulation::new`] makes,
    /// from the geometry alone (nothing is allocated): the fluid blocks'
    /// lattices, the inflow buffer, and for each wall block `wall_layers`
    /// rows along the perimeter of its part near the domain (or its whole
    /// lattice, if smaller). Within a few % for `weir` (+2.4 % at
    /// H/Δx = 250: 165 k against 161 k). Infinite for a Δx so small that
    /// the counts overflow.
    pub fn estimated_particles(&self) -> f64 {
        self.particles_at(self.dx())
    }

    fn particles_at(&self, dx: f64) -> f64 {
        let cells = |len: f64| (len / dx + 1e-9).floor().max(0.0);
        let fluid: f64 = self
            .fluid
            .iter()
            .map(|f| cells(f.x[1] - f.x[0]) * cells(f.z[1] - f.z[0]))
            .sum();
        let inflow = self
            .inflow
            .as_ref()
            .map_or(0.0, |f| (f.depth / dx).round().max(1.0) * f.columns as f64);
        let d = self.domain_box_at(dx);
        let reach = (self.scheme.kappa + 1.0) * dx;
        let layers = self.scheme.wall_layers as f64;
        let walls: f64 = self
            .wall
            .iter()
            .map(|b| {
                let w = b.x[1].min(d[0][1] + reach) - b.x[0].max(d[0][0] - reach);
                let h = b.z[1].min(d[1][1] + reach) - b.z[0].max(d[1][0] - reach);
                if w <= 0.0 || h <= 0.0 {
                    return 0.0;
                }
                let lattice = (w / dx + 2.0) * (h / dx + 2.0);
                let band = 2.0 * (w + h) / dx * layers + 4.0 * layers * layers;
                lattice.min(band)
            })
            .sum();
        let n = fluid + inflow + walls;
        if n.is_finite() {
            n
        } else {
            f64::INFINITY
        }
    }

    /// The finest H/Δx whose [`Scene::estimated_particles`] stays within
    /// `scheme.max_particles` (None if not even H/Δx = 2 does).
    pub fn finest_h_over_dx(&self) -> Option<f64> {
        let budget = self.scheme.max_particles as f64;
        let h = self.resolution.reference_depth;
        let fits = |n: f64| self.particles_at(h / n) <= budget;
        if !fits(MIN_H_OVER_DX) {
            return None;
        }
        let (mut lo, mut hi) = (MIN_H_OVER_DX, 2.0 * MIN_H_OVER_DX);
        while fits(hi) {
            lo = hi;
            hi *= 2.0;
            if hi > 1e12 {
                return Some(lo);
            }
        }
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if fits(mid) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Some(lo)
    }

    /// Refuses a resolution whose [`Scene::estimated_particles`] exceeds
    /// `scheme.max_particles`, before anything is allocated (called first by
    /// [`crate::Simulation::new`]). The error is on `resolution.h_over_dx`
    /// (`resolution.dx` if Δx is given) and names the estimate, the budget
    /// and the finest H/Δx within it.
    pub fn check_particle_budget(&self) -> Result<()> {
        let n = self.estimated_particles();
        let budget = self.scheme.max_particles;
        if n <= budget as f64 {
            return Ok(());
        }
        let (field, what) = match self.resolution.dx {
            Some(dx) => ("resolution.dx", format!("Δx = {dx} m")),
            None => (
                "resolution.h_over_dx",
                format!(
                    "H/Δx = {}",
                    self.h_over_dx()
                        .unwrap_or(self.resolution.reference_depth / self.dx())
                ),
            ),
        };
        let finest = match self.finest_h_over_dx() {
            Some(f) => format!(
                "the finest within it for this scene is H/Δx = {}",
                f.floor()
            ),
            None => "not even H/Δx = 2 fits in it".to_string(),
        };
        Err(scene_err(
            field,
            format!(
                "{what} would make about {n:.0} particles (fluid, inflow buffer, wall layers), over the particle budget scheme.max_particles = {budget} (about 0.7 kB of memory each); {finest}"
            ),
        ))
    }

    /// What the scene's inflow accepts (None without an inflow), from the
    /// geometry and c0 alone (see [`InflowLimits`]).
    pub fn inflow_limits(&self) -> Option<InflowLimits> {
        let f = self.inflow.as_ref()?;
        let top = self.domain_box()[1][1];
        let depth_max = (1.0 - INFLOW_HEADROOM) * (top - f.bed_z);
        let speed_max = INFLOW_MAX_MACH * self.c0();
        let weir = self
            .weir
            .as_ref()
            .map(|w| (w.height, w.bed_z + w.height - f.bed_z));
        let q_speed = speed_max * depth_max.max(0.0);
        let q_law = weir.map_or(f64::INFINITY, |(w, crest)| {
            rehbock_discharge(self.physics.g, w, depth_max - crest)
        });
        Some(InflowLimits {
            depth_min: weir.map_or(0.0, |(_, crest)| crest.max(0.0)),
            depth_max,
            speed_max,
            q_max: q_law.min(q_speed),
            crest: weir.map(|(_, c)| c),
            top,
            bed: f.bed_z,
        })
    }

    /// Checks an inflow (q m²/s, h_in m) at spacing `dx` against
    /// [`Scene::inflow_limits`] and the checks that tie q, h_in and Δx
    /// together: the inflow speed q/(rows Δx) ≤ c0/10 (rows =
    /// max(1, round(h_in/Δx)), the buffer's rows); with a weir, the
    /// reservoir level that (12) gives for q at most Δx above the buffer's
    /// top. A buffer under the reservoir's surface by more has the
    /// reservoir spill back over it and out of the domain (measured on
    /// `weir`, 3 s: 1.25 Δx under ran, 2 Δx under stopped, at H/Δx 10 and
    /// 20). Only the inputs are checked, not the water standing at the
    /// inflow now: a master lowering h_in with q faster than the reservoir
    /// drains puts the buffer under it for a while. An error names the
    /// value, the bound and why.
    pub fn check_inflow(&self, q: f64, h_in: f64, dx: f64) -> Result<()> {
        // Bounds rounded for display (modelDescription.xml) pass.
        const SLACK: f64 = 1e-9;
        let bad = |m: String| Err(Error::Input(m));
        if !(q.is_finite() && q >= 0.0) {
            return bad(format!(
                "inflow discharge q must be finite and ≥ 0, got {q}"
            ));
        }
        if !(h_in.is_finite() && h_in > 0.0) {
            return bad(format!(
                "inflow depth h_in must be finite and > 0, got {h_in}"
            ));
        }
        let Some(l) = self.inflow_limits() else {
            return Ok(());
        };
        let headroom = format!(
            "the domain top z = {} m less {:.0} % headroom above the inflow bed z = {} m",
            l.top,
            100.0 * INFLOW_HEADROOM,
            l.bed
        );
        if h_in > l.depth_max + SLACK {
            return bad(format!(
                "inflow depth h_in = {h_in} m is above {:.4} m, the deepest this scene accepts: {headroom}",
                l.depth_max
            ));
        }
        if h_in < l.depth_min - SLACK {
            return bad(format!(
                "inflow depth h_in = {h_in} m is below the weir crest, {:.4} m above the inflow bed: the reservoir, which never drains below the crest, would flood the inflow",
                l.depth_min
            ));
        }
        if q > l.q_max + SLACK {
            let why = if l.crest.is_some() && l.q_max < l.speed_max * l.depth_max {
                format!("by the discharge law (12) a larger q holds the reservoir above {:.4} m, {headroom}", l.depth_max)
            } else {
                format!(
                    "a larger q needs an inflow faster than c0/10 = {:.4} m/s even at the deepest h_in",
                    l.speed_max
                )
            };
            return bad(format!(
                "inflow discharge q = {q} m²/s is above {:.4} m²/s, the largest this scene accepts: {why}",
                l.q_max
            ));
        }
        let rows = (h_in / dx).round().max(1.0);
        let depth = rows * dx;
        let u = q / depth;
        if u > l.speed_max + SLACK {
            return bad(format!(
                "inflow speed q/h_in = {u:.4} m/s (q = {q} m²/s over {rows} rows of Δx = {dx:.5} m for h_in = {h_in} m) exceeds c0/10 = {:.4} m/s, the weakly-compressible limit: raise h_in or lower q",
                l.speed_max
            ));
        }
        if let (Some(crest), Some(w)) = (l.crest, &self.weir) {
            let level = crest + rehbock_head(self.physics.g, w.height, q);
            if level > depth + dx + SLACK {
                return bad(format!(
                    "the reservoir that q = {q} m²/s holds by the discharge law (12) stands {level:.4} m above the inflow bed, more than Δx = {dx:.5} m over the inflow's top row at {depth:.4} m (h_in = {h_in} m): the reservoir would spill back over the inflow buffer; raise h_in to at least {level:.4} m or lower q"
                ));
            }
        }
        Ok(())
    }
}

/// The inflow a scene accepts ([`Scene::inflow_limits`]); depths are above
/// the inflow bed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InflowLimits {
    /// Shallowest h_in (m): the weir crest (0 without a weir): the
    /// reservoir behind a weir never drains below its crest, and an inflow
    /// below the reservoir's surface is flooded by it.
    pub depth_min: f64,
    /// Deepest h_in (m), also the highest reservoir level (12) may give:
    /// the domain top less [`INFLOW_HEADROOM`] of the height above the bed.
    pub depth_max: f64,
    /// Fastest inflow q/h_in (m/s): [`INFLOW_MAX_MACH`] · c0.
    pub speed_max: f64,
    /// Largest q (m²/s): the least of the discharge (12) with the
    /// reservoir at `depth_max` (with a weir) and `speed_max · depth_max`.
    pub q_max: f64,
    /// Weir crest above the inflow bed (m), with a weir.
    pub crest: Option<f64>,
    /// Domain top (m).
    pub top: f64,
    /// Inflow bed (m).
    pub bed: f64,
}

/// Names the field of a TOML parse error: from the message (serde names
/// unknown/missing fields) or from the key on the line of the error span.
fn toml_error_field(msg: &str, text: &str, span: Option<std::ops::Range<usize>>) -> String {
    for pat in ["unknown field `", "missing field `"] {
        if let Some(i) = msg.find(pat) {
            let rest = &msg[i + pat.len()..];
            if let Some(j) = rest.find('`') {
                return rest[..j].to_string();
            }
        }
    }
    if let Some(sp) = span {
        let start = sp.start.min(text.len());
        let line_start = text[..start].rfind('\n').map(|i| i + 1).unwrap_or(0);
        let line = text[line_start..].lines().next().unwrap_or("");
        if let Some(eq) = line.find('=') {
            let key = line[..eq].trim();
            // Prefix the enclosing [table] (not for [[arrays]]: no index known).
            let table = text[..line_start]
                .lines()
                .rev()
                .map(str::trim)
                .find(|l| l.starts_with('['))
                .filter(|l| !l.starts_with("[["))
                .and_then(|l| l[1..].split(']').next())
                .map(str::trim);
            return match table {
                Some(t) if !t.is_empty() && !key.contains('.') => format!("{t}.{key}"),
                _ => key.to_string(),
            };
        }
        return line.trim().to_string();
    }
    "(scene)".to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_tank_parses() {
        let s = Scene::builtin("tank").unwrap();
        assert_eq!(s.name, "tank");
        assert!((s.dx() - 0.5 / 40.0).abs() < 1e-15);
        assert!((s.t_end() - 100.0 * (0.5f64 / 9.81).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn weir_geometry_setters_move_the_plate_and_its_gauges() {
        let mut s = Scene::builtin("weir").unwrap();
        s.set_weir(0.25, 1.2).unwrap();
        let w = s.weir.clone().unwrap();
        assert_eq!((w.height, w.crest_x), (0.25, 1.2));
        assert!(s
            .wall
            .iter()
            .any(|b| b.bevel && b.x[0] == 1.2 && b.z[1] == 0.25));
        let q = rehbock_discharge(9.81, 0.25, w.design_head);
        assert!((q - 0.203).abs() < 1e-9);
        // The length runs from the inflow threshold (x = 0.2 m in `weir`).
        s.set_flume_length(2.4).unwrap();
        assert!((s.outflow.as_ref().unwrap().x - 2.6).abs() < 1e-12);
        assert!(s.set_flume_length(1.0).is_err());
        assert!(Scene::builtin("tank").unwrap().set_weir(0.3, 1.0).is_err());
    }

    #[test]
    fn bad_scenes_are_rejected_with_the_field() {
        let good = Scene::builtin("tank").unwrap().to_toml_string();
        let unknown = good.replacen("[scheme]", "[scheme]\nbogus_switch = true", 1);
        match Scene::from_toml_str(&unknown) {
            Err(Error::Scene { field, .. }) => assert_eq!(field, "bogus_switch"),
            other => panic!("{other:?}"),
        }
        let neg = good.replacen("h_over_dx = 40.0", "h_over_dx = -3.0", 1);
        match Scene::from_toml_str(&neg) {
            Err(Error::Scene { field, .. }) => assert_eq!(field, "resolution.h_over_dx"),
            other => panic!("{other:?}"),
        }
        let wrong_type = good.replacen("cfl = 0.8", "cfl = \"fast\"", 1);
        match Scene::from_toml_str(&wrong_type) {
            Err(Error::Scene { field, reason }) => {
                assert!(field.contains("cfl"), "{field}: {reason}")
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!(Scene::builtin("nope"), Err(Error::Input(_))));
    }
}
