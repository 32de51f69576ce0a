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
}

impl Kind {
    /// Whether it is a wall particle of any layer.
    #[inline(always)]
    pub fn is_wall(self) -> bool {
        matches!(self, Kind::Wall | Kind::WallFirst)
    }

    /// Decodes the `u8` tag used in saved states.
    pub fn from_u8(v: u8) -> Option<Kind> {
        match v {
            0 => Some(Kind::Fluid),
            1 => Some(Kind::Wall),
            2 => Some(Kind::WallFirst),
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

    /// Reorders every array by `order` (new index k takes old index order[k]).
    pub fn permute(&mut self, order: &[usize], scratch: &mut Vec<f64>) {
        fn apply<T: Copy>(v: &mut Vec<T>, order: &[usize], tmp: &mut Vec<T>) {
            tmp.clear();
            tmp.extend(order.iter().map(|&k| v[k]));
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

    /// Number of fluid particles.
    pub fn count(&self, kind: Kind) -> usize {
        self.kind.iter().filter(|&&k| k == kind).count()
    }
}
