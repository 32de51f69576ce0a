//! The one table of co-simulation variables.
//!
//! Used twice: by [`super::model`] (value references, types, ranges,
//! settability) and by [`super::model_description`] (`modelDescription.xml`
//! and the FMU documentation). Adding a variable here adds it everywhere;
//! its meaning is its [`Role`], which the model binds to the simulation.

use crate::scene::{Scene, MIN_H_OVER_DX};

/// FMI causality.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    /// Set by the importer before initialization (or between steps if tunable).
    Parameter,
    /// Computed by the FMU at initialization; read-only.
    CalculatedParameter,
    /// Set by the importer at any time.
    Input,
    /// Computed by the FMU.
    Output,
}

impl Causality {
    /// The FMI attribute value.
    pub fn as_str(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Input => "input",
            Causality::Output => "output",
        }
    }
}

/// FMI variability.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    /// Fixed after initialization.
    Fixed,
    /// May change between communication steps.
    Tunable,
    /// Changes only at communication points (Integer/Boolean outputs).
    Discrete,
    /// Real variables that change over time.
    Continuous,
}

impl Variability {
    /// The FMI attribute value.
    pub fn as_str(self) -> &'static str {
        match self {
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

/// FMI base type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VarType {
    /// `fmi2Real` (double).
    Real,
    /// `fmi2Integer` (int).
    Integer,
    /// `fmi2Boolean` (int, 0 or 1).
    Boolean,
    /// `fmi2String` (UTF-8).
    String,
}

impl VarType {
    /// The FMI element name.
    pub fn as_str(self) -> &'static str {
        match self {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
            VarType::String => "String",
        }
    }
}

/// A value of one of the four types.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// Real.
    Real(f64),
    /// Integer.
    Integer(i32),
    /// Boolean.
    Boolean(bool),
    /// String.
    String(String),
}

impl Value {
    /// Its type.
    pub fn ty(&self) -> VarType {
        match self {
            Value::Real(_) => VarType::Real,
            Value::Integer(_) => VarType::Integer,
            Value::Boolean(_) => VarType::Boolean,
            Value::String(_) => VarType::String,
        }
    }

    /// The value as it appears in XML `start` attributes and documentation.
    pub fn to_xml(&self) -> String {
        match self {
            Value::Real(v) => format!("{v:?}"),
            Value::Integer(v) => v.to_string(),
            Value::Boolean(v) => v.to_string(),
            Value::String(s) => s.clone(),
        }
    }
}

/// What a variable means; the model binds each role to the simulation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// Inflow discharge per unit width (m²/s).
    QIn,
    /// Inflow depth (m).
    HIn,
    /// `Outputs::weir_head`.
    WeirHead,
    /// `Outputs::weir_discharge`.
    WeirDischarge,
    /// `Outputs::upstream_level`.
    UpstreamLevel,
    /// `Outputs::outflow_discharge`.
    OutflowDischarge,
    /// `Outputs::probes[k]` (0-based k), 0 beyond the scene's probe count.
    ProbePressure(usize),
    /// `Outputs::fluid_particles`.
    FluidParticles,
    /// Fluid particles × Δx² (m² per unit width).
    FluidVolume,
    /// Cumulative volume entered through the inflow boundary (m²).
    InflowVolume,
    /// Cumulative volume left through the outflow boundary (m²).
    OutflowVolume,
    /// Scene: built-in name, path or TOML text.
    Scene,
    /// Resolution H/Δx (applied to the scene).
    HOverDx,
    /// `scheme.hydrostatic_correction`.
    HydrostaticCorrection,
    /// Worker threads (0: all cores).
    Threads,
    /// Weir height (reserved).
    WeirHeight,
    /// Weir position (reserved).
    WeirX,
    /// Flume length (reserved).
    FlumeLength,
    /// x of probe k (0-based).
    ProbeX(usize),
    /// z of probe k (0-based).
    ProbeZ(usize),
    /// Whether the scene has an inflow boundary (q_in/h_in act).
    HasInflow,
    /// Particle spacing Δx (m).
    Dx,
    /// `PlateLoads::force` (N/m).
    PlateForce,
    /// `PlateLoads::moment` (N·m/m).
    PlateMoment,
    /// Structural parameter: points of the face pressure array (FMI 3.0).
    NFace,
    /// Structural parameter: stations of the surface array (FMI 3.0).
    NSurface,
}

/// One scalar variable.
#[derive(Clone, Copy, Debug)]
pub struct Var {
    /// Value reference (unique across all types).
    pub vr: u32,
    /// Name (flat naming convention).
    pub name: &'static str,
    /// Meaning.
    pub role: Role,
    /// Type.
    pub ty: VarType,
    /// Causality.
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
    /// Unit name (declared in `UnitDefinitions`).
    pub unit: Option<&'static str>,
    /// Inclusive lower bound (Real/Integer).
    pub min: Option<f64>,
    /// Inclusive upper bound (Real/Integer).
    pub max: Option<f64>,
    /// One-line description.
    pub description: &'static str,
}

/// Number of probe slots the FMU exposes.
pub const PROBE_SLOTS: usize = 4;

/// Default resolution H/Δx: coarse, so that the default FMU runs fast.
pub const DEFAULT_H_OVER_DX: f64 = 10.0;

/// Default inflow (paper case D): q = 0.203 m²/s, h_in = 0.52 m.
pub const DEFAULT_Q_IN: f64 = 0.203;
/// See [`DEFAULT_Q_IN`].
pub const DEFAULT_H_IN: f64 = 0.52;

#[allow(clippy::too_many_arguments)]
const fn var(
    vr: u32,
    name: &'static str,
    role: Role,
    ty: VarType,
    causality: Causality,
    variability: Variability,
    unit: Option<&'static str>,
    description: &'static str,
) -> Var {
    Var {
        vr,
        name,
        role,
        ty,
        causality,
        variability,
        unit,
        min: None,
        max: None,
        description,
    }
}

const fn ranged(mut v: Var, min: f64, max: f64) -> Var {
    v.min = Some(min);
    v.max = Some(max);
    v
}

use Causality::{CalculatedParameter as Calc, Input, Output, Parameter};
use Role as R;
use VarType::{Boolean, Integer, Real, String as Str};
use Variability::{Continuous, Discrete, Fixed, Tunable};

const M: Option<&str> = Some("m");
const Q: Option<&str> = Some("m2/s");
const PA: Option<&str> = Some("Pa");

/// The table. Value references: inputs 0.., outputs 100.., parameters
/// 200.., probe positions 300.., calculated parameters 400.., structural
/// parameters (FMI 3.0) 500.. (arrays: [`super::arrays::ARRAYS`]).
#[rustfmt::skip]
pub const VARIABLES: &[Var] = &[
    ranged(var(0, "q_in", R::QIn, Real, Input, Continuous, Q,
        "Inflow discharge per unit width (applied before the next step; ignored by scenes without inflow). min/max are the default scene's: max is the discharge whose reservoir level by the weir law (12) stays 15 % of the height below the domain top (and q_in/h_in <= c0/10). Another scene's own limits, and q_in against h_in (q_in/h_in <= c0/10; the reservoir level (12) gives for q_in at most dx above h_in), are checked at fmi2ExitInitializationMode and fmi2DoStep"), 0.0, 10.0),
    ranged(var(1, "h_in", R::HIn, Real, Input, Continuous, M,
        "Inflow depth (ignored by scenes without inflow). min/max are the default scene's: min is the weir crest (a shallower inflow is flooded by the reservoir), max the domain top less 15 % headroom. Another scene's own bounds, and h_in against q_in (the reservoir level the weir law (12) gives for q_in at most dx above h_in), are checked at fmi2ExitInitializationMode and fmi2DoStep"), 0.0, 10.0),
    var(100, "weir_head", R::WeirHead, Real, Output, Continuous, M,
        "Weir head: level at the head gauge minus the weir height (0 without a weir)"),
    var(101, "weir_discharge", R::WeirDischarge, Real, Output, Continuous, Q,
        "Discharge over the weir crest per unit width, over the last output interval"),
    var(102, "upstream_level", R::UpstreamLevel, Real, Output, Continuous, M,
        "Water level at the head gauge"),
    var(103, "outflow_discharge", R::OutflowDischarge, Real, Output, Continuous, Q,
        "Discharge through the outflow boundary per unit width"),
    var(104, "p_probe_1", R::ProbePressure(0), Real, Output, Continuous, PA,
        "Pressure at probe 1 (0 if the scene has fewer probes or no fluid is near)"),
    var(105, "p_probe_2", R::ProbePressure(1), Real, Output, Continuous, PA,
        "Pressure at probe 2 (0 if the scene has fewer probes or no fluid is near)"),
    var(106, "p_probe_3", R::ProbePressure(2), Real, Output, Continuous, PA,
        "Pressure at probe 3 (0 if the scene has fewer probes or no fluid is near)"),
    var(107, "p_probe_4", R::ProbePressure(3), Real, Output, Continuous, PA,
        "Pressure at probe 4 (0 if the scene has fewer probes or no fluid is near)"),
    var(108, "fluid_particles", R::FluidParticles, Integer, Output, Discrete, None,
        "Number of fluid particles"),
    var(109, "fluid_volume", R::FluidVolume, Real, Output, Continuous, Some("m2"),
        "Fluid volume per unit width: fluid particles times dx squared"),
    var(110, "inflow_volume", R::InflowVolume, Real, Output, Continuous, Some("m2"),
        "Volume per unit width entered through the inflow boundary since the start"),
    var(111, "outflow_volume", R::OutflowVolume, Real, Output, Continuous, Some("m2"),
        "Volume per unit width left through the outflow boundary since the start"),
    var(200, "scene", R::Scene, Str, Parameter, Fixed, None,
        "Scene: built-in name, path of a TOML file (relative paths also tried in the FMU resources) or TOML text; the default name loads resources/scene.toml"),
    var(201, "h_over_dx", R::HOverDx, Real, Parameter, Fixed, None,
        "Resolution H/dx (reference depth over particle spacing), applied to the scene. min is the coarsest any scene accepts; max the finest within the default scene's particle budget (scheme.max_particles, 200000 by default, estimated before anything is allocated); another scene's budget is checked at fmi2ExitInitializationMode"),
    var(202, "hydrostatic_correction", R::HydrostaticCorrection, Boolean, Parameter, Fixed, None,
        "Hydrostatic correction of the density diffusion (if not set, the scene's own)"),
    ranged(var(203, "threads", R::Threads, Integer, Parameter, Tunable, None,
        "Worker threads (0: all cores); results do not depend on it"), 0.0, 1024.0),
    ranged(var(204, "weir_height", R::WeirHeight, Real, Parameter, Fixed, M,
        "Weir height above the bed; 0 keeps the scene's (the reservoir starts at w + h0 from the discharge law)"), 0.0, 100.0),
    ranged(var(205, "weir_x", R::WeirX, Real, Parameter, Fixed, M,
        "x of the weir plate's upstream face; 0 keeps the scene's"), 0.0, 1000.0),
    ranged(var(206, "flume_length", R::FlumeLength, Real, Parameter, Fixed, M,
        "Flume length from the inflow to the outflow threshold; 0 keeps the scene's"), 0.0, 1000.0),
    var(300, "probe_1_x", R::ProbeX(0), Real, Parameter, Fixed, M, "x of probe 1 (if not set, the scene's)"),
    var(301, "probe_1_z", R::ProbeZ(0), Real, Parameter, Fixed, M, "z of probe 1 (if not set, the scene's)"),
    var(302, "probe_2_x", R::ProbeX(1), Real, Parameter, Fixed, M, "x of probe 2 (if not set, the scene's)"),
    var(303, "probe_2_z", R::ProbeZ(1), Real, Parameter, Fixed, M, "z of probe 2 (if not set, the scene's)"),
    var(304, "probe_3_x", R::ProbeX(2), Real, Parameter, Fixed, M, "x of probe 3 (if not set, the scene's)"),
    var(305, "probe_3_z", R::ProbeZ(2), Real, Parameter, Fixed, M, "z of probe 3 (if not set, the scene's)"),
    var(306, "probe_4_x", R::ProbeX(3), Real, Parameter, Fixed, M, "x of probe 4 (if not set, the scene's)"),
    var(307, "probe_4_z", R::ProbeZ(3), Real, Parameter, Fixed, M, "z of probe 4 (if not set, the scene's)"),
    var(400, "has_inflow", R::HasInflow, Boolean, Calc, Fixed, None,
        "Whether the scene has an inflow boundary, i.e. whether q_in and h_in act"),
    var(401, "dx", R::Dx, Real, Calc, Fixed, M, "Particle spacing"),
    var(112, "plate_force", R::PlateForce, Real, Output, Continuous, Some("N/m"),
        "Horizontal force per unit width on the weir plate's upstream face (positive downstream), the integral of the pressure from the bed to the crest sampled half a spacing upstream of the face; 0 without a weir"),
    var(113, "plate_moment", R::PlateMoment, Real, Output, Continuous, Some("N.m/m"),
        "Overturning moment per unit width about the weir plate's foot, the integral of the face pressure times the height above the bed; 0 without a weir"),
    ranged(var(500, "n_face", R::NFace, Integer, Parameter, Fixed, None,
        "Structural parameter (FMI 3.0 only): number of points of p_face, the midpoints of equal segments from the bed to the crest"), 1.0, 1024.0),
    ranged(var(501, "n_surface", R::NSurface, Integer, Parameter, Fixed, None,
        "Structural parameter (FMI 3.0 only): number of stations of surface_z, evenly from the head gauge to the plate's upstream face"), 1.0, 1024.0),
];

/// Units used by the table: (name, SI base-unit exponents kg, m, s).
pub const UNITS: &[(&str, [i32; 3])] = &[
    ("m", [0, 1, 0]),
    ("m2", [0, 2, 0]),
    ("m2/s", [0, 2, -1]),
    ("Pa", [1, -1, -2]),
    ("N/m", [1, 0, -2]),
    ("N.m/m", [1, 1, -2]),
];

/// Default of `n_face`.
pub const DEFAULT_N_FACE: i32 = 16;
/// Default of `n_surface`.
pub const DEFAULT_N_SURFACE: i32 = 8;

/// Position in [`VARIABLES`] of a value reference.
pub fn index_of(vr: u32) -> Option<usize> {
    VARIABLES.iter().position(|v| v.vr == vr)
}

/// Position in [`VARIABLES`] of a role.
pub fn index_of_role(role: Role) -> usize {
    VARIABLES
        .iter()
        .position(|v| v.role == role)
        .expect("every role is in the table")
}

/// The variable with a name.
pub fn by_name(name: &str) -> Option<&'static Var> {
    VARIABLES.iter().find(|v| v.name == name)
}

impl Var {
    /// The inclusive range [min, max] declared in `modelDescription.xml`
    /// and enforced by fmi2SetReal: the table's own, except for `q_in` and
    /// `h_in` ([`Scene::inflow_limits`] of `default_scene`: h_in within
    /// [crest, domain top less headroom], q_in up to the largest discharge
    /// it accepts) and `h_over_dx` (from [`MIN_H_OVER_DX`] to the finest
    /// H/Δx within `default_scene`'s particle budget,
    /// [`Scene::finest_h_over_dx`]). Rounded inwards (mm, 0.001 m²/s,
    /// whole H/Δx), so every declared value passes the run-time checks of
    /// the default scene too.
    pub fn range(&self, default_scene: &Scene) -> (Option<f64>, Option<f64>) {
        let down = |x: f64, step: f64| (x / step + 1e-9).floor() * step;
        let up = |x: f64, step: f64| (x / step - 1e-9).ceil() * step;
        let round = |x: f64| (x * 1e6).round() / 1e6;
        let limits = default_scene.inflow_limits();
        match (self.role, limits) {
            (R::QIn, Some(l)) => (Some(0.0), Some(round(down(l.q_max, 1e-3)))),
            (R::HIn, Some(l)) => (
                Some(round(up(l.depth_min, 1e-3))),
                Some(round(down(l.depth_max, 1e-3))),
            ),
            (R::HOverDx, _) => (
                Some(MIN_H_OVER_DX),
                default_scene
                    .finest_h_over_dx()
                    .map(f64::floor)
                    .or(Some(MIN_H_OVER_DX)),
            ),
            _ => (self.min, self.max),
        }
    }

    /// Start value, or None for calculated variables (outputs and
    /// calculated parameters). Probe positions and the hydrostatic
    /// correction start from the default scene.
    pub fn start(&self, default_scene: &Scene, default_name: &str) -> Option<Value> {
        let probe = |k: usize| default_scene.probe.get(k);
        Some(match self.role {
            R::QIn => Value::Real(DEFAULT_Q_IN),
            R::HIn => Value::Real(DEFAULT_H_IN),
            R::Scene => Value::String(default_name.to_string()),
            R::HOverDx => Value::Real(DEFAULT_H_OVER_DX),
            R::HydrostaticCorrection => Value::Boolean(default_scene.scheme.hydrostatic_correction),
            R::Threads => Value::Integer(1),
            R::NFace => Value::Integer(DEFAULT_N_FACE),
            R::NSurface => Value::Integer(DEFAULT_N_SURFACE),
            R::WeirHeight | R::WeirX | R::FlumeLength => Value::Real(0.0),
            R::ProbeX(k) => Value::Real(probe(k).map_or(0.0, |p| p.x)),
            R::ProbeZ(k) => Value::Real(probe(k).map_or(0.0, |p| p.z)),
            _ => return None,
        })
    }

    /// The value an unset calculated variable reads before it is computed.
    pub fn zero(&self) -> Value {
        match self.ty {
            VarType::Real => Value::Real(0.0),
            VarType::Integer => Value::Integer(0),
            VarType::Boolean => Value::Boolean(false),
            VarType::String => Value::String(String::new()),
        }
    }

    /// Whether it is a structural parameter (an array size): FMI 3.0
    /// only, neither in the FMI 2.0 description nor settable through FMI 2.0.
    pub fn is_structural(&self) -> bool {
        matches!(self.role, Role::NFace | Role::NSurface)
    }

    /// Whether the importer may set it in the given phase.
    pub fn settable(&self, initialized: bool) -> bool {
        match self.causality {
            Causality::Input => true,
            Causality::Parameter => !initialized || self.variability == Variability::Tunable,
            Causality::CalculatedParameter | Causality::Output => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_is_consistent() {
        for (i, a) in VARIABLES.iter().enumerate() {
            for b in &VARIABLES[i + 1..] {
                assert_ne!(
                    a.vr, b.vr,
                    "{} and {} share a value reference",
                    a.name, b.name
                );
                assert_ne!(a.name, b.name);
                assert_ne!(a.role, b.role);
            }
            if let Some(u) = a.unit {
                assert!(UNITS.iter().any(|(n, _)| *n == u), "unit {u}");
            }
            let calc = matches!(
                a.causality,
                Causality::Output | Causality::CalculatedParameter
            );
            let s = Scene::builtin("tank").unwrap();
            assert_eq!(a.start(&s, "tank").is_none(), calc, "{}", a.name);
            if let Some(v) = a.start(&s, "tank") {
                assert_eq!(v.ty(), a.ty, "{}", a.name);
            }
        }
        for k in 0..PROBE_SLOTS {
            index_of_role(Role::ProbePressure(k));
            index_of_role(Role::ProbeX(k));
            index_of_role(Role::ProbeZ(k));
        }
    }
}
