//! The FMU-state bytes of a [`Model`]: every value of the variable table,
//! the time, and the simulation's own bytes ([`Simulation::save_state`]).
//! Floats are stored as raw bits, so a restored model continues bit-exactly.

use super::{thread_count, Inflow, Model};
use crate::error::{Error, Result};
use crate::ffi::variables::{index_of_role, Role, Value, VarType, VARIABLES};
use crate::simulation::state::{Reader, Writer};
use crate::simulation::Simulation;

const STATE_MAGIC: u64 = u64::from_le_bytes(*b"WSPHFMU1");

impl Model {
    /// The complete model state: every value, the time, and the simulation
    /// bytes ([`Simulation::save_state`]); `tag` identifies the model
    /// (the FMU's GUID) and is checked by [`Model::restore`].
    pub fn save(&self, tag: &str) -> Vec<u8> {
        let mut w = Writer::default();
        w.u64(STATE_MAGIC);
        w.bytes(tag.as_bytes());
        w.u64(self.values.len() as u64);
        for (v, set) in self.values.iter().zip(&self.user_set) {
            match v {
                Value::Real(x) => w.f64(*x),
                Value::Integer(i) => w.u64(*i as i64 as u64),
                Value::Boolean(b) => w.u64(*b as u64),
                Value::String(s) => w.bytes(s.as_bytes()),
            }
            w.u64(*set as u64);
        }
        w.f64(self.start_time);
        w.f64(self.time);
        w.u64(self.inflow as u64);
        let (q, h) = self.applied.unwrap_or((f64::NAN, f64::NAN));
        w.u64(self.applied.is_some() as u64);
        w.f64(q);
        w.f64(h);
        match self.sim.as_ref().filter(|_| !self.dirty) {
            Some(sim) => w.bytes(&sim.save_state()),
            None => w.bytes(&[]),
        }
        w.0
    }

    /// Checks the header of bytes from [`Model::save`] (cheap).
    pub fn check_state(bytes: &[u8], tag: &str) -> Result<()> {
        let mut r = Reader::new(bytes);
        if r.u64()? != STATE_MAGIC {
            return Err(Error::State("not a weirsph FMU state".into()));
        }
        if r.bytes()? != tag.as_bytes() {
            return Err(Error::State(
                "the state belongs to another FMU (GUID differs)".into(),
            ));
        }
        Ok(())
    }

    /// Restores bytes from [`Model::save`] (possibly of another process).
    /// On error nothing changes.
    pub fn restore(&mut self, bytes: &[u8], tag: &str) -> Result<()> {
        Model::check_state(bytes, tag)?;
        let mut r = Reader::new(bytes);
        r.u64()?;
        r.bytes()?;
        let bad = |m: &str| Error::State(m.to_string());
        if r.u64()? != VARIABLES.len() as u64 {
            return Err(bad("variable count differs"));
        }
        let mut values = Vec::with_capacity(VARIABLES.len());
        let mut user_set = Vec::with_capacity(VARIABLES.len());
        for var in VARIABLES {
            values.push(match var.ty {
                VarType::Real => Value::Real(r.f64()?),
                VarType::Integer => Value::Integer(r.u64()? as i64 as i32),
                VarType::Boolean => Value::Boolean(r.u64()? != 0),
                VarType::String => Value::String(
                    String::from_utf8(r.bytes()?.to_vec()).map_err(|_| bad("string not UTF-8"))?,
                ),
            });
            user_set.push(r.u64()? != 0);
        }
        let start_time = r.f64()?;
        let time = r.f64()?;
        let inflow = match r.u64()? {
            0 => Inflow::Unknown,
            1 => Inflow::Absent,
            2 => Inflow::Present,
            _ => return Err(bad("bad inflow flag")),
        };
        let has_applied = r.u64()? != 0;
        let (q, h) = (r.f64()?, r.f64()?);
        let sim_bytes = r.bytes()?;
        if !r.done() {
            return Err(bad("trailing bytes after the FMU state"));
        }
        let threads = match values[index_of_role(Role::Threads)] {
            Value::Integer(n) => thread_count(n),
            _ => return Err(bad("bad thread count")),
        };
        if sim_bytes.is_empty() {
            self.sim = None;
        } else {
            // Restore in place when the scene is the same (cheaper); else rebuild.
            // Either fails before changing anything.
            let in_place = self
                .sim
                .as_mut()
                .is_some_and(|s| s.restore_state(sim_bytes).is_ok());
            if !in_place {
                self.sim = Some(Simulation::from_state(sim_bytes)?);
            }
        }
        self.dirty = self.sim.is_none();
        if let Some(s) = self.sim.as_mut().filter(|s| s.threads() != threads) {
            s.set_threads(threads)?;
        }
        self.values = values;
        self.user_set = user_set;
        self.start_time = start_time;
        self.time = time;
        self.inflow = inflow;
        // Hand the inputs to the simulation again before the next step: the
        // simulation's own state need not carry them (set_inflow with the
        // values in force is a no-op otherwise).
        let _ = (has_applied, q, h);
        self.applied = None;
        self.arrays_current = false;
        Ok(())
    }
}
