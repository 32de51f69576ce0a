//! Open-boundary bookkeeping between steps: discharges through the lines
//! and thresholds, inflow injection and [`Simulation::set_inflow`], outflow
//! and sink removal, the averaging window, the particle ledger and the
//! cumulative volumes.

use super::{affine, chunk_len, Ledger, Simulation};
use crate::error::{Error, Result};
use crate::sph::gauges::{self, Line};
use crate::sph::open_boundaries as ob;
use crate::sph::particles::Kind;
use rayon::prelude::*;

impl Simulation {
    /// Between steps: discharge counting, inflow conversion and injection,
    /// outflow freezing and removal, sinks.
    pub(super) fn open_boundaries(&mut self, dt: f64) {
        let rho0 = self.eos.rho0;
        let volumes = self.crossed_volumes();
        let lines = self.open.lines.len();
        for (c, d) in self.open.line_vol.iter_mut().zip(&volumes) {
            *c += d;
        }
        if self.open.inflow.is_some() {
            self.open.vol_in += volumes[lines];
        }
        if self.scene.outflow.is_some() {
            self.open.vol_out += volumes[lines + 1];
        }
        // Each particle's fate in one parallel pass: the inflow buffer's
        // particles past its threshold turn fluid, fluid past the outflow
        // buffer's x turns outflow, and sinks and backflow remove theirs.
        let t = ob::Thresholds {
            inflow: self.open.inflow.as_ref().map(|f| f.x),
            outflow: self.scene.outflow.as_ref().map(|o| o.x),
            // The domain's upstream end is a bound too, should the
            // threshold lie within half a spacing of it.
            backflow: (self.open.inflow.as_ref())
                .map(|f| f.backflow_x().max(self.domain[0][0] + 0.5 * self.dx)),
            sinks: &self.scene.sink,
        };
        let (n, len) = (self.p.len(), chunk_len(self.p.len()));
        let mut keep = vec![true; n];
        let (x, z) = (&self.p.x, &self.p.z);
        let counts = affine::run(
            &self.pool,
            affine::chunk_pairs(&mut self.p.kind, &mut keep, len),
            |_| 1,
            |(c, (kinds, keeps))| {
                let at = c * len;
                let mut count = [0usize; 2];
                for (k, (kind, kept)) in kinds.iter_mut().zip(keeps.iter_mut()).enumerate() {
                    let i = at + k;
                    let (now, stays, entered) = ob::after_step_of(*kind, x[i], z[i], &t);
                    (*kind, *kept) = (now, stays);
                    count[0] += entered as usize;
                    count[1] += !*kept as usize;
                }
                count
            },
        );
        let [entered, removed] = counts
            .into_iter()
            .fold([0, 0], |a, b| [a[0] + b[0], a[1] + b[1]]);
        // New fluid among the others in the sort: new lists.
        self.stale = self.stale || entered > 0;
        let mass = rho0 * self.dx * self.dx;
        let (eos, g) = (self.eos, self.prm.g);
        if let Some(inf) = &mut self.open.inflow {
            let surface = inf.bed + inf.rows as f64 * self.dx;
            inf.inject(&mut self.p, dt, &mut self.open.next_id, mass, |z| {
                eos.density(rho0 * g * (surface - z))
            });
            self.open.created += (self.p.len() - n) as u64;
            keep.resize(self.p.len(), true);
        }
        if removed > 0 {
            self.p.retain(&keep);
            self.open.removed += removed as u64;
        }
        self.stale = self.stale || removed > 0 || self.p.len() != self.partial.len();
        self.record_history();
    }

    /// Removes the outflow-buffer particles past the buffer's far end. It
    /// runs only when the lists are rebuilt (before the sort), so that the
    /// lists of the steps before are kept: the buffer is at least κ Δx
    /// wide, so those particles are beyond the support of the fluid.
    pub(super) fn remove_spent_outflow(&mut self) {
        let Some(o) = &self.scene.outflow else {
            return;
        };
        let end = o.x + o.columns as f64 * self.dx;
        let mut keep = vec![true; self.p.len()];
        let removed = ob::spent_outflow(&self.p, end, &mut keep);
        if removed > 0 {
            self.p.retain(&keep);
            self.open.removed += removed as u64;
        }
    }

    /// The volumes (m²) that crossed, in this step, each discharge line and
    /// then the inflow and outflow thresholds (0 where the scene has none):
    /// fluid and outflow particles through the lines and the outflow
    /// threshold, inflow and fluid through the inflow threshold. The
    /// crossings are found in parallel and added in particle order, as
    /// [`gauges::crossings`] adds them.
    pub(super) fn crossed_volumes(&self) -> Vec<f64> {
        let flowing: &[Kind] = &[Kind::Fluid, Kind::Outflow];
        let threshold = |x: f64| Line {
            name: String::new(),
            x,
            z: [f64::MIN, f64::MAX],
        };
        let inflow = self.open.inflow.as_ref().map(|f| threshold(f.x));
        let outflow_line = self.scene.outflow.as_ref().map(|o| threshold(o.x));
        let mut gauges: Vec<(&Line, &[Kind])> =
            self.open.lines.iter().map(|l| (l, flowing)).collect();
        let lines = gauges.len();
        if let Some(l) = &inflow {
            gauges.push((l, &[Kind::Inflow, Kind::Fluid]));
        }
        let outflow = gauges.len();
        if let Some(l) = &outflow_line {
            gauges.push((l, flowing));
        }
        let (p, x0, rho0, dx) = (&self.p, &self.y0[0], self.eos.rho0, self.dx);
        // Each chunk's crossings in particle order, the chunks in order (an
        // indexed collect): the sums below add them as `crossings` does.
        let len = chunk_len(p.len()).max(1024);
        let found: Vec<Vec<(usize, f64)>> = self.pool.install(|| {
            (0..p.len().div_ceil(len))
                .into_par_iter()
                .map(|c| {
                    let range = c * len..((c + 1) * len).min(p.len());
                    let mut out = Vec::new();
                    // Gauge by gauge: each gauge's crossings stay in particle
                    // order, and the sums add nothing across gauges.
                    for (k, (line, kinds)) in gauges.iter().enumerate() {
                        let (from, to) = (&x0[range.clone()], &p.x[range.clone()]);
                        for (j, ((&a, &b), &z)) in
                            from.iter().zip(to).zip(&p.z[range.clone()]).enumerate()
                        {
                            let i = range.start + j;
                            if let Some(d) = gauges::crossed(line, [a, b], z, dx) {
                                if kinds.contains(&p.kind[i]) {
                                    out.push((k, d * p.mass[i] / rho0));
                                }
                            }
                        }
                    }
                    out
                })
                .collect()
        });
        let mut sums = vec![0.0; gauges.len()];
        for (k, v) in found.into_iter().flatten() {
            sums[k] += v;
        }
        // The slots in fixed places: lines, inflow, outflow.
        let mut out = vec![0.0; lines + 2];
        out[..lines].copy_from_slice(&sums[..lines]);
        if self.open.inflow.is_some() {
            out[lines] = sums[lines];
        }
        if self.scene.outflow.is_some() {
            out[lines + 1] = sums[outflow];
        }
        out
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
