//! The co-simulation model behind the FMU: parameter, input and output
//! values (one per row of [`VARIABLES`]), the scene built from them, the
//! [`Simulation`], communication steps and the FMU-state bytes.
//!
//! Safe Rust, independent of the FMI calling convention: [`super::fmi2`]
//! adds the state machine, the pointers and the logging on top.
//!
//! Parameters: `h_over_dx` is always applied (its default is coarse so the
//! FMU runs fast); `hydrostatic_correction` and the probe positions
//! override the scene only when the importer set them; the geometry
//! parameters move the weir and the outflow (see [`Model::apply_geometry`]).
//!
//! Values are checked twice. When set: finite and within the declared
//! range ([`Var::range`], derived from the FMU's default scene, the same
//! numbers as `modelDescription.xml`). At initialization (and, for the
//! inputs, before each step) against the scene actually used: its particle
//! budget for `h_over_dx` ([`Scene::check_particle_budget`], before
//! anything is allocated) and its inflow limits for `q_in`, `h_in`
//! together ([`Simulation::set_inflow`], [`Scene::check_inflow`]). A scene
//! without an inflow boundary ignores the inputs (one warning).

use super::variables::{
    index_of_role, Causality, Role, Value, Var, Variability, PROBE_SLOTS, VARIABLES,
};
use crate::error::{Error, Instability, Result};
use crate::scene::{Probe, Scene};
use crate::simulation::Simulation;
use std::path::{Path, PathBuf};

#[path = "model_arrays.rs"]
mod arrays;
#[path = "model_state.rs"]
mod state;

/// Name of the default scene file inside the FMU's resources folder.
pub const RESOURCE_SCENE: &str = "scene.toml";

/// Whether the scene reacts to `q_in` / `h_in`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Inflow {
    /// Not known before the inputs were first applied.
    Unknown = 0,
    /// The scene has no inflow boundary: inputs are ignored.
    Absent = 1,
    /// The scene has an inflow boundary.
    Present = 2,
}

/// The co-simulation model.
pub struct Model {
    values: Vec<Value>,
    user_set: Vec<bool>,
    resources: Option<PathBuf>,
    default_name: String,
    sim: Option<Simulation>,
    /// A fixed parameter changed since the simulation was built.
    dirty: bool,
    start_time: f64,
    time: f64,
    inflow: Inflow,
    applied: Option<(f64, f64)>,
    warnings: Vec<String>,
    /// The inflow last applied puts the weir head below
    /// [`crate::sph::gauges::MIN_HEAD_OVER_DX`] spacings (warned once per entry).
    low_head: bool,
    /// The declared range of each row of [`VARIABLES`] ([`Var::range`]).
    ranges: Vec<(Option<f64>, Option<f64>)>,
    /// The values of [`super::arrays::ARRAYS`], row by row.
    arrays: Vec<Vec<f64>>,
    /// Whether [`Model::arrays`] are those of the simulation's state
    /// (false after a restore until next read).
    arrays_current: bool,
}

fn input_err(msg: impl Into<String>) -> Error {
    Error::Input(msg.into())
}

impl Model {
    /// A model with every value at its start value. The default scene is
    /// `resources/scene.toml` if present, else the built-in default.
    pub fn new(resources: Option<PathBuf>) -> Result<Model> {
        let default_name = super::default_scene_name().to_string();
        let default = match resources.as_deref().map(|r| r.join(RESOURCE_SCENE)) {
            Some(p) if p.is_file() => Scene::from_file(&p)?,
            _ => Scene::builtin(&default_name)?,
        };
        let values = VARIABLES
            .iter()
            .map(|v| v.start(&default, &default_name).unwrap_or_else(|| v.zero()))
            .collect();
        // The ranges of modelDescription.xml: from the built-in default
        // scene it was generated from (resources/scene.toml may be edited;
        // its own limits are checked at initialization).
        let declared = super::default_scene()?;
        let ranges = VARIABLES.iter().map(|v| v.range(&declared)).collect();
        Ok(Model {
            values,
            user_set: vec![false; VARIABLES.len()],
            resources,
            default_name,
            sim: None,
            dirty: true,
            start_time: 0.0,
            time: 0.0,
            inflow: Inflow::Unknown,
            applied: None,
            warnings: Vec::new(),
            low_head: false,
            ranges,
            arrays: vec![Vec::new(); super::arrays::ARRAYS.len()],
            arrays_current: false,
        })
    }

    /// Warnings collected since the last call (for the importer's log).
    pub fn take_warnings(&mut self) -> Vec<String> {
        std::mem::take(&mut self.warnings)
    }

    /// The current time of the model (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Whether a simulation is built (and its outputs are current).
    pub fn is_built(&self) -> bool {
        self.sim.is_some() && !self.dirty
    }

    /// The simulation, once built.
    pub fn simulation(&self) -> Option<&Simulation> {
        self.sim.as_ref()
    }

    /// Whether the scene has an inflow boundary (known after [`Model::initialize`]).
    pub fn inflow(&self) -> Inflow {
        self.inflow
    }

    fn at(&self, role: Role) -> &Value {
        &self.values[index_of_role(role)]
    }

    fn real(&self, role: Role) -> f64 {
        match self.at(role) {
            Value::Real(v) => *v,
            _ => unreachable!("{role:?} is Real"),
        }
    }

    fn is_set(&self, role: Role) -> bool {
        self.user_set[index_of_role(role)]
    }

    fn put(&mut self, role: Role, v: Value) {
        let i = index_of_role(role);
        debug_assert_eq!(v.ty(), VARIABLES[i].ty);
        self.values[i] = v;
    }

    /// The value of row `idx` of [`VARIABLES`]. Calculated values are
    /// computed first (building the simulation) if they are not current.
    pub fn get(&mut self, idx: usize) -> Result<&Value> {
        let var = &VARIABLES[idx];
        if matches!(
            var.causality,
            Causality::Output | Causality::CalculatedParameter
        ) && !self.is_built()
        {
            self.ensure_built()?;
            self.refresh_outputs()?;
        }
        Ok(&self.values[idx])
    }

    /// Sets row `idx` of [`VARIABLES`]; `initialized`: after initialization
    /// (only inputs and tunable parameters may change then). A rejected
    /// value changes nothing.
    pub fn set(&mut self, idx: usize, value: Value, initialized: bool) -> Result<()> {
        let var: &Var = &VARIABLES[idx];
        if value.ty() != var.ty {
            return Err(input_err(format!(
                "`{}` is a {} variable, not {}",
                var.name,
                var.ty.as_str(),
                value.ty().as_str()
            )));
        }
        if !var.settable(initialized) {
            return Err(input_err(format!(
                "`{}` ({}, {}) cannot be set {}",
                var.name,
                var.causality.as_str(),
                var.variability.as_str(),
                if initialized {
                    "after initialization"
                } else {
                    "by the importer"
                }
            )));
        }
        check_range(var, self.ranges[idx], &value)?;
        if var.role == Role::Threads {
            if let (Some(sim), Value::Integer(n)) = (self.sim.as_mut(), &value) {
                sim.set_threads(thread_count(*n))?;
            }
        }
        if var.causality == Causality::Parameter
            && var.variability == Variability::Fixed
            && self.values[idx] != value
        {
            self.dirty = true;
        }
        self.values[idx] = value;
        self.user_set[idx] = true;
        Ok(())
    }

    /// Sets the start time (s) of the experiment.
    pub fn setup(&mut self, start_time: f64) -> Result<()> {
        if !start_time.is_finite() {
            return Err(input_err(format!(
                "start time must be finite, got {start_time}"
            )));
        }
        self.start_time = start_time;
        if self.sim.as_ref().is_none_or(|s| s.time() == 0.0) {
            self.time = start_time;
        }
        Ok(())
    }

    /// Builds the simulation (unless already built with the current
    /// parameters), applies the inputs and computes the outputs.
    pub fn initialize(&mut self) -> Result<()> {
        self.ensure_built()?;
        self.apply_inputs()?;
        self.refresh_outputs()
    }

    fn ensure_built(&mut self) -> Result<()> {
        if self.is_built() {
            return Ok(());
        }
        let scene = self.build_scene()?;
        let mut sim = Simulation::new(scene)?;
        sim.set_threads(thread_count(self.int(Role::Threads)))?;
        // Report what the scene actually uses.
        let sc = sim.scene();
        let synced: Vec<(Role, Value)> = sc
            .probe
            .iter()
            .take(PROBE_SLOTS)
            .enumerate()
            .flat_map(|(k, p)| {
                [
                    (Role::ProbeX(k), Value::Real(p.x)),
                    (Role::ProbeZ(k), Value::Real(p.z)),
                ]
            })
            .chain([
                (
                    Role::HydrostaticCorrection,
                    Value::Boolean(sc.scheme.hydrostatic_correction),
                ),
                (Role::Dx, Value::Real(sim.dx())),
            ])
            .collect();
        for (role, v) in synced {
            self.put(role, v);
        }
        self.sim = Some(sim);
        self.dirty = false;
        self.arrays_current = false;
        self.time = self.start_time;
        self.inflow = Inflow::Unknown;
        self.applied = None;
        Ok(())
    }

    fn int(&self, role: Role) -> i32 {
        match self.at(role) {
            Value::Integer(v) => *v,
            _ => unreachable!("{role:?} is Integer"),
        }
    }

    /// The scene named by the `scene` parameter with the parameters applied.
    pub fn build_scene(&mut self) -> Result<Scene> {
        let name = match self.at(Role::Scene) {
            Value::String(s) => s.clone(),
            _ => unreachable!("scene is a String"),
        };
        let mut scene = self.load_scene(&name)?;
        let n = self.real(Role::HOverDx);
        if n > 0.0 {
            scene.set_h_over_dx(n)?;
        }
        if self.is_set(Role::HydrostaticCorrection) {
            scene.scheme.hydrostatic_correction =
                matches!(self.at(Role::HydrostaticCorrection), Value::Boolean(true));
        }
        self.apply_geometry(&mut scene)?;
        for k in 0..PROBE_SLOTS {
            let (sx, sz) = (self.is_set(Role::ProbeX(k)), self.is_set(Role::ProbeZ(k)));
            if !(sx || sz) {
                continue;
            }
            // Setting probe k adds the slots up to k (at their current values).
            while scene.probe.len() <= k {
                let j = scene.probe.len();
                scene.probe.push(Probe {
                    name: format!("probe_{}", j + 1),
                    x: self.real(Role::ProbeX(j)),
                    z: self.real(Role::ProbeZ(j)),
                });
            }
            if sx {
                scene.probe[k].x = self.real(Role::ProbeX(k));
            }
            if sz {
                scene.probe[k].z = self.real(Role::ProbeZ(k));
            }
        }
        scene.validate()?;
        Ok(scene)
    }

    /// Built-in name, inline TOML (text with a newline), or a path (relative
    /// paths are tried as given, then inside the resources folder). The
    /// default name loads `resources/scene.toml` when present.
    fn load_scene(&self, name: &str) -> Result<Scene> {
        let res = self.resources.as_deref();
        if name == self.default_name {
            if let Some(p) = res.map(|r| r.join(RESOURCE_SCENE)).filter(|p| p.is_file()) {
                return Scene::from_file(&p);
            }
        }
        if name.contains('\n') {
            return Scene::from_toml_str(name);
        }
        if name.trim().is_empty() {
            return Err(input_err("parameter `scene` is empty"));
        }
        if let Ok(s) = Scene::builtin(name) {
            return Ok(s);
        }
        let path = Path::new(name);
        match res.map(|r| r.join(path)) {
            Some(p) if !path.is_file() && path.is_relative() && p.is_file() => Scene::from_file(&p),
            _ => Scene::load(name),
        }
    }

    /// The geometry parameters `weir_height`, `weir_x`, `flume_length`
    /// (0 = keep the scene's), through [`Scene::set_weir`] and
    /// [`Scene::set_flume_length`].
    pub fn apply_geometry(&mut self, scene: &mut Scene) -> Result<()> {
        let (h, x, l) = (
            self.real(Role::WeirHeight),
            self.real(Role::WeirX),
            self.real(Role::FlumeLength),
        );
        if h > 0.0 || x > 0.0 {
            scene.set_weir(h, x)?;
        }
        if l > 0.0 {
            scene.set_flume_length(l)?;
        }
        Ok(())
    }

    /// Hands `q_in`, `h_in` to the simulation if they changed.
    fn apply_inputs(&mut self) -> Result<()> {
        let q = self.real(Role::QIn);
        let h = self.real(Role::HIn);
        let sim = self
            .sim
            .as_mut()
            .ok_or_else(|| input_err("the model is not initialized"))?;
        if self.inflow == Inflow::Absent || self.applied == Some((q, h)) {
            return Ok(());
        }
        if self.inflow == Inflow::Unknown && !sim.has_inflow() {
            self.inflow = Inflow::Absent;
            self.warnings.push(format!(
                "scene `{}` has no inflow boundary: the inputs q_in and h_in are ignored",
                sim.scene().name
            ));
        } else {
            sim.set_inflow(q, h)?;
            self.inflow = Inflow::Present;
            self.applied = Some((q, h));
            self.check_head_resolution(q);
        }
        self.put(
            Role::HasInflow,
            Value::Boolean(self.inflow == Inflow::Present),
        );
        Ok(())
    }

    /// Warns (once each time it happens) when the inflow `q` (> 0) gives,
    /// by (12), a weir head of fewer than [`crate::sph::gauges::MIN_HEAD_OVER_DX`]
    /// spacings, where the measured discharge coefficient reads high.
    fn check_head_resolution(&mut self, q: f64) {
        let Some(sim) = &self.sim else { return };
        let Some(w) = &sim.scene().weir else { return };
        let head = crate::scene::rehbock_head(sim.scene().physics.g, w.height, q);
        let n = head / sim.dx();
        let low = q > 0.0 && n < crate::sph::gauges::MIN_HEAD_OVER_DX;
        if low && !self.low_head {
            self.warnings.push(format!(
                "q_in = {q} m²/s gives a weir head of {head:.4} m by (12), {n:.1} particle \
                 spacings (< {}): the weir head and discharge are under-resolved there \
                 (Cd 7–60 % high at ≤ 3.6 spacings); raise h_over_dx",
                crate::sph::gauges::MIN_HEAD_OVER_DX
            ));
        }
        self.low_head = low;
    }

    /// One communication step from `t` (must be the model's time) by `h` > 0.
    /// Input errors change nothing; a solver failure leaves the simulation
    /// unusable until [`Model::restore`] (the outputs keep their last values).
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<()> {
        if !(h.is_finite() && h > 0.0) {
            return Err(input_err(format!(
                "communication step size must be > 0, got {h}"
            )));
        }
        let tol = 1e-9 * self.time.abs().max(1.0);
        if !(t.is_finite() && (t - self.time).abs() <= tol) {
            return Err(input_err(format!(
                "communication point {t} differs from the FMU time {}",
                self.time
            )));
        }
        if !self.is_built() {
            return Err(input_err("the model is not initialized"));
        }
        self.apply_inputs()?;
        let target = t + h;
        let sim = self.sim.as_mut().expect("built");
        let local = target - self.start_time;
        if local <= sim.time() {
            return Err(input_err(format!(
                "step size {h} is below the time resolution at t = {t}"
            )));
        }
        sim.advance_to(local)?;
        self.refresh_outputs()?;
        self.time = target;
        Ok(())
    }

    /// Recomputes the output values; non-finite outputs are an error (the
    /// previous values are kept).
    fn refresh_outputs(&mut self) -> Result<()> {
        let sim = self.sim.as_mut().expect("built");
        let o = sim.outputs();
        let dx = sim.dx();
        let mut new: Vec<(Role, f64)> = vec![
            (Role::WeirHead, o.weir_head),
            (Role::WeirDischarge, o.weir_discharge),
            (Role::UpstreamLevel, o.upstream_level),
            (Role::OutflowDischarge, o.outflow_discharge),
            (Role::FluidVolume, o.fluid_particles as f64 * dx * dx),
        ];
        let (vol_in, vol_out, _) = sim.cumulative_volumes();
        new.extend([(Role::InflowVolume, vol_in), (Role::OutflowVolume, vol_out)]);
        let (force, moment) = self.refresh_arrays()?;
        new.extend([(Role::PlateForce, force), (Role::PlateMoment, moment)]);
        for k in 0..PROBE_SLOTS {
            new.push((
                Role::ProbePressure(k),
                o.probes.get(k).copied().unwrap_or(0.0),
            ));
        }
        if let Some((r, v)) = new.iter().find(|(_, v)| !v.is_finite()) {
            return Err(Error::Unstable {
                t: o.t,
                cause: Instability::NonFiniteOutput {
                    name: VARIABLES[index_of_role(*r)].name.to_string(),
                    value: *v,
                },
            });
        }
        for (r, v) in new {
            self.put(r, Value::Real(v));
        }
        let n = i32::try_from(o.fluid_particles).unwrap_or(i32::MAX);
        self.put(Role::FluidParticles, Value::Integer(n));
        Ok(())
    }
}

/// 0 → all cores.
pub(crate) fn thread_count(n: i32) -> usize {
    if n > 0 {
        n as usize
    } else {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    }
}

fn check_range(var: &Var, range: (Option<f64>, Option<f64>), value: &Value) -> Result<()> {
    let x = match value {
        Value::Real(x) => *x,
        Value::Integer(i) => *i as f64,
        Value::String(s) => {
            if s.trim().is_empty() {
                return Err(input_err(format!("`{}` must not be empty", var.name)));
            }
            return Ok(());
        }
        Value::Boolean(_) => return Ok(()),
    };
    if !x.is_finite() {
        return Err(input_err(format!("`{}` must be finite, got {x}", var.name)));
    }
    let (lo, hi) = (range.0.unwrap_or(f64::MIN), range.1.unwrap_or(f64::MAX));
    if !(lo..=hi).contains(&x) {
        let why = match var.role {
            Role::QIn | Role::HIn | Role::HOverDx => {
                " (the default scene's range; see the variable's description)"
            }
            _ => "",
        };
        return Err(input_err(format!(
            "`{}` = {x} is outside its declared range [{lo}, {hi}]{why}",
            var.name
        )));
    }
    if var.role == Role::HIn && x <= 0.0 {
        return Err(input_err(format!("`h_in` must be > 0, got {x}")));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ffi::variables::index_of;

    fn idx(name: &str) -> usize {
        VARIABLES.iter().position(|v| v.name == name).unwrap()
    }

    #[test]
    fn steps_saves_and_restores_bit_exactly() {
        let mut m = Model::new(None).unwrap();
        m.set(idx("scene"), Value::String("tank".into()), false)
            .unwrap();
        m.setup(0.0).unwrap();
        m.initialize().unwrap();
        assert!(m.take_warnings().iter().any(|w| w.contains("ignored")));
        m.do_step(0.0, 0.01).unwrap();
        let s = m.save("tag");
        m.do_step(0.01, 0.01).unwrap();
        let a = m.values.clone();
        let mut other = Model::new(None).unwrap();
        assert!(other.restore(&s, "other").is_err());
        other.restore(&s, "tag").unwrap();
        other.do_step(0.01, 0.01).unwrap();
        assert_eq!(a, other.values);
        assert!(m.do_step(0.5, 0.01).is_err());
        assert!(m.do_step(m.time(), 0.0).is_err());
        assert!(m.set(idx("q_in"), Value::Real(f64::NAN), true).is_err());
        assert!(m.set(idx("h_in"), Value::Real(0.0), true).is_err());
        assert!(m.set(idx("h_over_dx"), Value::Real(12.0), true).is_err());
        assert!(m.set(idx("weir_head"), Value::Real(1.0), false).is_err());
        assert!(index_of(9999).is_none());
    }
}
