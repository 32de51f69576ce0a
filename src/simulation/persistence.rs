//! Saving and restoring a simulation's full state as bytes
//! ([`Simulation::save_state`], [`Simulation::from_state`],
//! [`Simulation::restore_state`]), in the byte format of [`super::state`].

use super::list_reuse;
use super::state;
use super::Simulation;
use crate::error::{Error, Result};
use crate::scene::Scene;

impl Simulation {
    /// The full state as bytes (see [`crate::simulation::state`]).
    pub fn save_state(&self) -> Vec<u8> {
        let mut w = state::Writer::default();
        state::write_header(&mut w, &self.scene.to_toml_string());
        w.f64(self.time);
        w.u64(self.steps);
        w.u64(self.total_pairs);
        // The walls' and the inflow buffer's densities are derived: they
        // are extrapolated from the fluid at every stage and again on
        // restore, never read before. What the last stage left in them
        // depends in its last bit on the platform's `pow` (glibc's and
        // msvcrt's differ), so the state carries ρ0 for them and is the
        // same bytes on every platform.
        let mut p = self.p.clone();
        for (rho, kind) in p.rho.iter_mut().zip(&p.kind) {
            if kind.is_extrapolated() {
                *rho = self.eos.rho0;
            }
        }
        state::write_particles(&mut w, &p);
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
        // What the lists were built from, if the next step may keep them:
        // a restored run rebuilds the same lists and decides as this one.
        // After partial rebuilds (flag 2), also the re-based record and
        // the renewed lists.
        let b = &self.built;
        let reusable = b.reusable && !self.stale;
        let flag = match (reusable, b.refreshes > 0) {
            (false, _) => 0,
            (true, false) => 1,
            (true, true) => 2,
        };
        w.u64(flag);
        if reusable {
            for v in [&b.x, &b.z, &b.r2] {
                w.f64s(v);
            }
            state::write_kinds(&mut w, &b.kind);
        }
        if flag == 2 {
            self.write_refreshed(&mut w);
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
        let flag = r.u64()?;
        if flag > 2 {
            return Err(Error::State(format!("bad list flag {flag} in state")));
        }
        let reusable = flag > 0;
        let mut built = list_reuse::BuiltLists::default();
        if reusable {
            built.x = r.f64s()?;
            built.z = r.f64s()?;
            built.r2 = r.f64s()?;
            built.kind = state::read_kinds(r)?;
            let n = p.len();
            if [
                built.x.len(),
                built.z.len(),
                built.r2.len(),
                built.kind.len(),
            ]
            .iter()
            .any(|&l| l != n)
            {
                return Err(Error::State("list record of another length".into()));
            }
            built.reusable = true;
        }
        let refreshed = if flag == 2 {
            Some(list_reuse::Refreshed::read(r, p.len())?)
        } else {
            None
        };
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
        self.stale = false;
        if reusable {
            self.rebuild_lists(built)?;
            if let Some(f) = refreshed {
                self.restore_refreshed(f)?;
            }
        } else {
            self.sort(None)?;
        }
        self.derive();
        Ok(())
    }
}
