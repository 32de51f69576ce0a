//! Open boundaries: the inflow buffer (Federico et al. 2012, modified as in
//! the paper), the outflow buffer (Aristodemo et al. 2015) and sinks.
//!
//! These act between time steps on the particle arrays; they know nothing of
//! the SPH sums (the buffer particles' pressure (11) is set by
//! [`crate::sph::operators::extrapolated_pressure`] with the walls').
//!
//! Inflow: `rows = round(h_in/Δx)` rows of `columns` buffer particles occupy
//! `[x − columns·Δx, x]`, moving at `U = q / (rows·Δx)` (= q/h_in when h_in is
//! a multiple of Δx, and the injected discharge is then exactly q), vertical
//! position fixed. A buffer particle crossing `x` becomes fluid; a new one is
//! injected at the inlet edge of its row as soon as there is room.

use crate::error::{Error, Result};
use crate::scene::Inflow;
use crate::sph::particles::{Kind, Particles};

/// Run-time state of the inflow buffer.
#[derive(Clone, Debug, PartialEq)]
pub struct InflowState {
    /// Threshold x (m).
    pub x: f64,
    /// Bed level (m).
    pub bed: f64,
    /// Requested discharge q (m²/s).
    pub q: f64,
    /// Requested depth h_in (m).
    pub depth: f64,
    /// Rows of buffer particles.
    pub rows: usize,
    /// Buffer width in Δx.
    pub columns: usize,
    /// Buffer velocity U (m/s).
    pub u: f64,
    /// x of the most upstream particle of each row (m).
    pub row_tail: Vec<f64>,
    dx: f64,
}

impl InflowState {
    /// The buffer for a scene's inflow at spacing `dx`.
    pub fn new(cfg: &Inflow, dx: f64) -> InflowState {
        let rows = ((cfg.depth / dx).round() as usize).max(1);
        InflowState {
            x: cfg.x,
            bed: cfg.bed_z,
            q: cfg.q,
            depth: cfg.depth,
            rows,
            columns: cfg.columns,
            u: cfg.q / (rows as f64 * dx),
            row_tail: vec![cfg.x - (cfg.columns as f64 - 0.5) * dx; rows],
            dx,
        }
    }

    /// Inlet edge x (m).
    pub fn edge(&self) -> f64 {
        self.x - self.columns as f64 * self.dx
    }

    /// Fluid upstream of this x (m) has gone back out through the inflow
    /// boundary: half a spacing upstream of the threshold, where a fluid
    /// particle no longer overlaps the fluid side's first column.
    pub fn backflow_x(&self) -> f64 {
        self.x - 0.5 * self.dx
    }

    fn row_z(&self, k: usize) -> f64 {
        self.bed + (k as f64 + 0.5) * self.dx
    }

    /// Adds the initial buffer particles; returns how many.
    pub fn fill(
        &self,
        p: &mut Particles,
        next_id: &mut u64,
        mass: f64,
        rho: impl Fn(f64) -> f64,
    ) -> usize {
        let mut n = 0;
        for k in 0..self.rows {
            for c in 0..self.columns {
                self.push(
                    p,
                    next_id,
                    self.x - (c as f64 + 0.5) * self.dx,
                    self.row_z(k),
                    mass,
                    &rho,
                );
                n += 1;
            }
        }
        n
    }

    fn push(
        &self,
        p: &mut Particles,
        next_id: &mut u64,
        x: f64,
        z: f64,
        mass: f64,
        rho: &impl Fn(f64) -> f64,
    ) {
        p.push(x, z, self.u, 0.0, rho(z), mass, Kind::Inflow, *next_id);
        *next_id += 1;
    }

    /// The buffer's rows moved on by `dt`: a new buffer particle at the
    /// inlet edge of each row wherever there is room for one.
    pub fn inject(
        &mut self,
        p: &mut Particles,
        dt: f64,
        next_id: &mut u64,
        mass: f64,
        rho: impl Fn(f64) -> f64,
    ) {
        let edge = self.edge();
        for k in 0..self.rows {
            self.row_tail[k] += self.u * dt;
            while self.row_tail[k] - self.dx >= edge {
                self.row_tail[k] -= self.dx;
                let z = self.row_z(k);
                self.push(p, next_id, self.row_tail[k], z, mass, &rho);
            }
        }
    }

    /// Changes q and h_in. Rows are added (filled like the bottom row) or
    /// removed (their buffer particles are marked in `remove`). `z_top` is the
    /// top of the domain. Unphysical requests change nothing.
    pub fn set(
        &mut self,
        q: f64,
        depth: f64,
        z_top: f64,
        p: &mut Particles,
        next_id: &mut u64,
        mass: f64,
        rho: impl Fn(f64) -> f64,
    ) -> Result<Vec<bool>> {
        if !(q.is_finite() && q >= 0.0) {
            return Err(Error::Input(format!(
                "inflow discharge must be finite and ≥ 0, got {q}"
            )));
        }
        if !(depth.is_finite() && depth > 0.0) {
            return Err(Error::Input(format!(
                "inflow depth must be finite and > 0, got {depth}"
            )));
        }
        if self.bed + depth > z_top {
            return Err(Error::Input(format!(
                "inflow depth {depth} m reaches above the domain top z = {z_top} m"
            )));
        }
        let rows = ((depth / self.dx).round() as usize).max(1);
        let mut keep = vec![true; p.len()];
        if rows > self.rows {
            let tail = self.row_tail[0];
            for k in self.rows..rows {
                let z = self.row_z(k);
                let mut x = tail;
                while x < self.x {
                    self.push(p, next_id, x, z, mass, &rho);
                    x += self.dx;
                }
                self.row_tail.push(tail);
            }
            keep.resize(p.len(), true);
        } else if rows < self.rows {
            let z_cut = self.bed + rows as f64 * self.dx;
            for i in 0..p.len() {
                if p.kind[i] == Kind::Inflow && p.z[i] > z_cut {
                    keep[i] = false;
                }
            }
            self.row_tail.truncate(rows);
        }
        self.rows = rows;
        self.q = q;
        self.depth = depth;
        self.u = q / (rows as f64 * self.dx);
        for i in 0..p.len() {
            if p.kind[i] == Kind::Inflow {
                p.u[i] = self.u;
                p.w[i] = 0.0;
            }
        }
        Ok(keep)
    }

    /// Saved-state fields.
    pub fn to_floats(&self) -> Vec<f64> {
        let mut v = vec![self.q, self.depth, self.rows as f64, self.u];
        v.extend_from_slice(&self.row_tail);
        v
    }

    /// Restores from [`InflowState::to_floats`].
    pub fn from_floats(&mut self, v: &[f64]) -> Result<()> {
        if v.len() < 4 || v[2] < 1.0 || v.len() != 4 + v[2] as usize {
            return Err(Error::State("corrupt inflow state".into()));
        }
        self.q = v[0];
        self.depth = v[1];
        self.rows = v[2] as usize;
        self.u = v[3];
        self.row_tail = v[4..].to_vec();
        Ok(())
    }
}

/// Where the open boundaries act on the particles after a step
/// ([`after_step_of`]); `None` where a scene has no such boundary.
#[derive(Clone, Copy, Debug, Default)]
pub struct Thresholds<'a> {
    /// The inflow threshold's x: a buffer particle at or past it becomes
    /// fluid.
    pub inflow: Option<f64>,
    /// The outflow buffer's x: fluid at or past it is frozen (becomes
    /// [`Kind::Outflow`], and moves on at its velocity).
    pub outflow: Option<f64>,
    /// Backflow through the inflow boundary: fluid upstream of this x
    /// ([`InflowState::backflow_x`]) has left the model there and is
    /// removed. It happens when the reservoir stands above the requested
    /// inflow depth (a master lowering h_in with q faster than the
    /// reservoir drains): the water above the buffer then runs back over
    /// it. Left in the buffer's region, such a particle sank between the
    /// buffer's rows, which keep their places and velocity, and was crushed
    /// there (the flood wave at H/Δx 40 stopped at 23.70 s with a 66.7 %
    /// density deviation); before that, with no removal at all, it ran out
    /// of the domain and stopped the run.
    pub backflow: Option<f64>,
    /// Fluid and outflow particles inside any of these rectangles are
    /// removed.
    pub sinks: &'a [crate::scene::Sink],
}

/// What the open boundaries do after a step to a particle of `kind` at
/// (`x`, `z`), in this order: an inflow-buffer particle past the inflow
/// threshold becomes fluid, fluid past the outflow buffer's x becomes
/// outflow, fluid or outflow inside a sink is removed, and fluid upstream
/// of the backflow line is removed. Returns the particle's new kind,
/// whether it is kept, and whether it has just become fluid. Each
/// particle's fate is its own, so the simulation decides them all in one
/// parallel pass.
#[inline]
pub fn after_step_of(kind: Kind, x: f64, z: f64, t: &Thresholds) -> (Kind, bool, bool) {
    let entered = kind == Kind::Inflow && t.inflow.is_some_and(|xi| x >= xi);
    let mut kind = if entered { Kind::Fluid } else { kind };
    if kind == Kind::Fluid && t.outflow.is_some_and(|xo| x >= xo) {
        kind = Kind::Outflow;
    }
    let sunk = matches!(kind, Kind::Fluid | Kind::Outflow)
        && t.sinks
            .iter()
            .any(|s| x >= s.x[0] && x <= s.x[1] && z >= s.z[0] && z <= s.z[1]);
    let back = kind == Kind::Fluid && t.backflow.is_some_and(|e| x < e);
    (kind, !(sunk || back), entered)
}

/// Outflow-buffer particles past the buffer's far end `end` are marked for
/// removal; returns how many.
pub fn spent_outflow(p: &Particles, end: f64, keep: &mut [bool]) -> usize {
    let mut removed = 0;
    for ((k, kind), x) in keep.iter_mut().zip(&p.kind).zip(&p.x) {
        if *k && *kind == Kind::Outflow && *x >= end {
            *k = false;
            removed += 1;
        }
    }
    removed
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> Inflow {
        Inflow {
            x: 0.0,
            bed_z: 0.0,
            q: 0.2,
            depth: 0.5,
            columns: 4,
        }
    }

    #[test]
    fn fluid_upstream_of_the_inlet_edge_leaves_and_nothing_else() {
        let mut p = Particles::default();
        p.push(0.05, 0.4, -0.1, 0.0, 1000.0, 0.1, Kind::Fluid, 0);
        p.push(0.15, 0.4, -0.1, 0.0, 1000.0, 0.1, Kind::Fluid, 1);
        p.push(0.05, 0.1, 0.2, 0.0, 1000.0, 0.1, Kind::Inflow, 2);
        p.push(0.05, -0.1, 0.0, 0.0, 1000.0, 0.1, Kind::Wall, 3);
        let t = Thresholds {
            backflow: Some(0.1),
            ..Thresholds::default()
        };
        let keep: Vec<bool> = (0..4)
            .map(|i| after_step_of(p.kind[i], p.x[i], p.z[i], &t).1)
            .collect();
        assert_eq!(keep, [false, true, true, true]);
    }

    #[test]
    fn fluid_back_among_the_buffer_rows_leaves_at_half_a_spacing() {
        let dx = 0.05;
        let s = InflowState::new(&cfg(), dx);
        assert_eq!(s.backflow_x(), -0.025);
        let mut p = Particles::default();
        // Inside the buffer's region (between the inlet edge and the
        // threshold), upstream of the threshold by less and by more than Δx/2.
        p.push(-0.10, 0.2, -0.1, 0.0, 1000.0, 0.1, Kind::Fluid, 0);
        p.push(-0.02, 0.2, -0.1, 0.0, 1000.0, 0.1, Kind::Fluid, 1);
        p.push(-0.10, 0.175, 0.2, 0.0, 1000.0, 0.1, Kind::Inflow, 2);
        assert!(-0.10 > s.edge());
        let t = Thresholds {
            backflow: Some(s.backflow_x()),
            ..Thresholds::default()
        };
        let keep: Vec<bool> = (0..3)
            .map(|i| after_step_of(p.kind[i], p.x[i], p.z[i], &t).1)
            .collect();
        assert_eq!(keep, [false, true, true]);
    }

    #[test]
    fn steady_buffer_keeps_its_particle_count_and_injects_q() {
        let dx = 0.05;
        let mut s = InflowState::new(&cfg(), dx);
        let mut p = Particles::default();
        let mut id = 0;
        assert_eq!(s.fill(&mut p, &mut id, 2.5, |_| 1000.0), 40);
        let dt = 0.001;
        let mut entered = 0;
        for _ in 0..1000 {
            for i in 0..p.len() {
                if p.kind[i] == Kind::Inflow {
                    p.x[i] += p.u[i] * dt;
                }
            }
            let t = Thresholds {
                inflow: Some(s.x),
                ..Thresholds::default()
            };
            for i in 0..p.len() {
                let (kind, _, turned) = after_step_of(p.kind[i], p.x[i], p.z[i], &t);
                p.kind[i] = kind;
                entered += turned as usize;
            }
            s.inject(&mut p, dt, &mut id, 2.5, |_| 1000.0);
        }
        assert_eq!(p.count(Kind::Inflow), 40);
        // 1 s of q = 0.2 m²/s is 0.2 m² = 80 particles of dx².
        let vol = entered as f64 * dx * dx;
        assert!((vol - 0.2).abs() <= 10.0 * dx * dx, "{vol}");
    }

    #[test]
    fn depth_changes_add_and_remove_rows_and_bad_requests_change_nothing() {
        let dx = 0.05;
        let mut s = InflowState::new(&cfg(), dx);
        let mut p = Particles::default();
        let mut id = 0;
        s.fill(&mut p, &mut id, 2.5, |_| 1000.0);
        let before = (s.clone(), p.clone());
        assert!(s
            .set(f64::NAN, 0.5, 1.0, &mut p, &mut id, 2.5, |_| 1000.0)
            .is_err());
        assert!(s
            .set(-1.0, 0.5, 1.0, &mut p, &mut id, 2.5, |_| 1000.0)
            .is_err());
        assert!(s
            .set(0.2, 0.0, 1.0, &mut p, &mut id, 2.5, |_| 1000.0)
            .is_err());
        assert!(s
            .set(0.2, 2.0, 1.0, &mut p, &mut id, 2.5, |_| 1000.0)
            .is_err());
        assert_eq!((s.clone(), p.clone()), before);
        let keep = s
            .set(0.3, 0.6, 1.0, &mut p, &mut id, 2.5, |_| 1000.0)
            .unwrap();
        assert!(keep.iter().all(|&k| k));
        assert_eq!(s.rows, 12);
        assert_eq!(p.count(Kind::Inflow), 48);
        assert!((s.u - 0.3 / 0.6).abs() < 1e-12);
        let keep = s
            .set(0.3, 0.4, 1.0, &mut p, &mut id, 2.5, |_| 1000.0)
            .unwrap();
        assert_eq!(keep.iter().filter(|&&k| !k).count(), 16);
    }
}
