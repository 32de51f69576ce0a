//! Struct-of-arrays particle storage.

/// What a particle is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Kind {
    /// A fluid particle: integrated in time.
    Fluid = 0,
    /// A dummy wall particle (inner layers).
    Wall = 1,
    /// A dummy wall particle of the first layer (exerts the soft repulsion).
    WallFirst = 2,
    /// An inflow buffer particle: prescribed velocity, pressure by (11).
    Inflow = 3,
    /// An outflow buffer particle: field variables frozen, position advected.
    Outflow = 4,
}

impl Kind {
    /// Whether it is a wall particle of any layer.
    #[inline(always)]
    pub fn is_wall(self) -> bool {
        matches!(self, Kind::Wall | Kind::WallFirst)
    }

    /// Whether its pressure is extrapolated from the fluid (walls, inflow buffer).
    #[inline(always)]
    pub fn is_extrapolated(self) -> bool {
        matches!(self, Kind::Wall | Kind::WallFirst | Kind::Inflow)
    }

    /// Whether it moves (fluid and both buffers).
    #[inline(always)]
    pub fn moves(self) -> bool {
        matches!(self, Kind::Fluid | Kind::Inflow | Kind::Outflow)
    }

    /// Decodes the `u8` tag used in saved states.
    pub fn from_u8(v: u8) -> Option<Kind> {
        match v {
            0 => Some(Kind::Fluid),
            1 => Some(Kind::Wall),
            2 => Some(Kind::WallFirst),
            3 => Some(Kind::Inflow),
            4 => Some(Kind::Outflow),
            _ => None,
        }
    }
}

/// Particle state, one array per field, all of the same length.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Particles {
    /// Horizontal position (m).
    pub x: Vec<f64>,
    /// Vertical position (m).
    pub z: Vec<f64>,
    /// Horizontal velocity (m/s).
    pub u: Vec<f64>,
    /// Vertical velocity (m/s).
    pub w: Vec<f64>,
    /// Density (kg/m³).
    pub rho: Vec<f64>,
    /// Mass per unit width (kg/m).
    pub mass: Vec<f64>,
    /// Kind.
    pub kind: Vec<Kind>,
    /// Stable identity (creation order), kept through re-sorting.
    pub id: Vec<u64>,
}

impl Particles {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Appends one particle.
    #[allow(clippy::too_many_arguments)]
    pub fn push(
        &mut self,
        x: f64,
        z: f64,
        u: f64,
        w: f64,
        rho: f64,
        mass: f64,
        kind: Kind,
        id: u64,
    ) {
        self.x.push(x);
        self.z.push(z);
        self.u.push(u);
        self.w.push(w);
        self.rho.push(rho);
        self.mass.push(mass);
        self.kind.push(kind);
        self.id.push(id);
    }

    /// Reorders every array by `order` (new index k takes old index order\[k\]).
    pub fn permute(&mut self, order: &[usize], scratch: &mut Vec<f64>) {
        fn apply<T: Copy + Send + Sync>(v: &mut Vec<T>, order: &[usize], tmp: &mut Vec<T>) {
            use rayon::prelude::*;
            tmp.clear();
            tmp.par_extend(order.par_iter().with_min_len(2048).map(|&k| v[k]));
            std::mem::swap(v, tmp);
        }
        for v in [
            &mut self.x,
            &mut self.z,
            &mut self.u,
            &mut self.w,
            &mut self.rho,
            &mut self.mass,
        ] {
            apply(v, order, scratch);
        }
        let mut tk = Vec::with_capacity(order.len());
        apply(&mut self.kind, order, &mut tk);
        let mut ti = Vec::with_capacity(order.len());
        apply(&mut self.id, order, &mut ti);
    }

    /// Keeps the particles for which `keep(i)` holds (order preserved).
    pub fn retain(&mut self, keep: &[bool]) {
        fn apply<T: Copy>(v: &mut Vec<T>, keep: &[bool]) {
            let mut k = 0;
            v.retain(|_| {
                k += 1;
                keep[k - 1]
            });
        }
        apply(&mut self.x, keep);
        apply(&mut self.z, keep);
        apply(&mut self.u, keep);
        apply(&mut self.w, keep);
        apply(&mut self.rho, keep);
        apply(&mut self.mass, keep);
        apply(&mut self.kind, keep);
        apply(&mut self.id, keep);
    }

    /// Number of particles of one kind.
    pub fn count(&self, kind: Kind) -> usize {
        self.kind.iter().filter(|&&k| k == kind).count()
    }
}
