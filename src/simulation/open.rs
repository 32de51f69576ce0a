//! Open-boundary bookkeeping between steps: discharges through the lines
//! and thresholds, inflow injection and [`Simulation::set_inflow`], outflow
//! and sink removal, the averaging window, the particle ledger and the
//! cumulative volumes.

use super::{Ledger, Simulation};
use crate::error::{Error, Result};
use crate::sph::gauges::{self, Line};
use crate::sph::open_boundaries as ob;
use crate::sph::particles::Kind;

impl Simulation {
    /// Between steps: discharge counting, inflow conversion and injection,
    /// outflow freezing and removal, sinks.
    pub(super) fn open_boundaries(&mut self, dt: f64) {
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
            let entered = inf.after_step(&mut self.p, dt, &mut self.open.next_id, mass, |z| {
                eos.density(rho0 * g * (surface - z))
            });
            // New fluid among the others in the sort: new lists.
            self.stale = self.stale || entered > 0;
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

    pub(super) fn record_history(&mut self) {
        let mut row = vec![self.time, self.open.vol_in, self.open.vol_out];
        row.extend_from_slice(&self.open.line_vol);
        self.open.history.push_back(row);
        while self.open.history.len() > 2 && self.open.history[1][0] <= self.time - self.open.window
        {
            self.open.history.pop_front();
        }
    }

    /// Mean discharges over the averaging window: (inflow, outflow, lines…).
    pub(super) fn window_discharges(&self) -> Vec<f64> {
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

    /// Whether the scene has an inflow boundary (so [`Simulation::set_inflow`] can succeed).
    pub fn has_inflow(&self) -> bool {
        self.open.inflow.is_some()
    }

    /// Current inflow (q, h_in), if the scene has one.
    pub fn inflow(&self) -> Option<(f64, f64)> {
        self.open.inflow.as_ref().map(|f| (f.q, f.depth))
    }

    /// Sets the inflow discharge `q` (m²/s per unit width) and depth `h_in` (m).
    /// Requests the scene does not accept return an [`Error::Input`] naming
    /// the value, the bound and why, and change nothing: non-finite values,
    /// q < 0, h_in ≤ 0, and everything
    /// [`Scene::check_inflow`](crate::Scene::check_inflow) refuses (h_in
    /// within [crest, domain top less headroom], q up to the discharge that
    /// keeps the reservoir that low and the inflow below c0/10, and the
    /// inflow's top row at most Δx under the reservoir's level by (12)).
    pub fn set_inflow(&mut self, q: f64, h_in: f64) -> Result<()> {
        self.scene.check_inflow(q, h_in, self.dx)?;
        if self.inflow() == Some((q, h_in)) {
            // The values in force: nothing to change (not even the sort, so
            // a master that hands the same inputs again after restoring a
            // state continues as the run that saved it).
            return Ok(());
        }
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
}
