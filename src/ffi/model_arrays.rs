//! The array values of a [`Model`] ([`ARRAYS`]: the face pressure and the
//! surface levels, with their heights and stations) and the plate loads
//! computed with them ([`crate::Simulation::plate_loads`]).

use super::Model;
use crate::error::{Error, Instability, Result};
use crate::ffi::arrays::{ArrayRole, ARRAYS};
use crate::ffi::variables::{Role, Value};

impl Model {
    /// The length of array `a` (row of [`ARRAYS`]): the value of its
    /// structural parameter.
    pub fn array_len(&self, a: usize) -> usize {
        self.array_size(ARRAYS[a].size)
    }

    /// The values of array `a` (row of [`ARRAYS`]), of [`Model::array_len`]
    /// elements. Computed first (building the simulation) if not current.
    pub fn array(&mut self, a: usize) -> Result<&[f64]> {
        if !self.is_built() {
            self.ensure_built()?;
            self.refresh_outputs()?;
        } else if !self.arrays_current {
            self.refresh_arrays()?;
        }
        Ok(&self.arrays[a])
    }

    /// Recomputes the arrays from the simulation; returns the plate force
    /// and moment. A non-finite value is an error (nothing changes).
    pub(super) fn refresh_arrays(&mut self) -> Result<(f64, f64)> {
        let n_face = self.array_size(Role::NFace);
        let n_surface = self.array_size(Role::NSurface);
        let sim = self
            .sim
            .as_mut()
            .ok_or_else(|| Error::Input("the model is not initialized".into()))?;
        let loads = sim.plate_loads(n_face);
        let xs = sim.surface_stations(n_surface);
        let zs = sim.surface_levels(&xs);
        let new: Vec<Vec<f64>> = ARRAYS
            .iter()
            .map(|a| match a.role {
                ArrayRole::FacePressure => loads.p_face.clone(),
                ArrayRole::FaceZ => loads.z_face.clone(),
                ArrayRole::SurfaceLevel => zs.clone(),
                ArrayRole::SurfaceX => xs.clone(),
            })
            .collect();
        let scalars = [loads.force, loads.moment];
        let bad = new
            .iter()
            .zip(ARRAYS)
            .find_map(|(v, a)| v.iter().find(|x| !x.is_finite()).map(|x| (a.name, *x)))
            .or_else(|| {
                ["plate_force", "plate_moment"]
                    .into_iter()
                    .zip(scalars)
                    .find(|(_, x)| !x.is_finite())
            });
        if let Some((name, value)) = bad {
            return Err(Error::Unstable {
                t: sim.time(),
                cause: Instability::NonFiniteOutput {
                    name: name.to_string(),
                    value,
                },
            });
        }
        self.arrays = new;
        self.arrays_current = true;
        Ok((loads.force, loads.moment))
    }

    fn array_size(&self, role: Role) -> usize {
        match self.at(role) {
            Value::Integer(n) => usize::try_from(*n).unwrap_or(1).max(1),
            _ => 1,
        }
    }
}
