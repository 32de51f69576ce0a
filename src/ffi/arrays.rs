//! The array variables (FMI 3.0 only; FMI 2.0 has scalars only): each a
//! Float64 array whose length is the value of a structural parameter of
//! [`super::variables::VARIABLES`] (`n_face`, `n_surface`). Like the scalar
//! table, one table used by the model ([`super::model::Model::array`]) and
//! by the FMI 3.0 description (`<Dimension valueReference=…/>`).

use super::variables::{Causality, Role, Variability};

/// What an array means; the model binds each to the simulation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ArrayRole {
    /// `PlateLoads::p_face` (Pa).
    FacePressure,
    /// `PlateLoads::z_face` (m).
    FaceZ,
    /// Water level at the surface stations (m).
    SurfaceLevel,
    /// x of the surface stations (m).
    SurfaceX,
}

/// One Float64 array variable.
#[derive(Clone, Copy, Debug)]
pub struct ArrayVar {
    /// Value reference (unique across scalars and arrays).
    pub vr: u32,
    /// Name.
    pub name: &'static str,
    /// Meaning.
    pub role: ArrayRole,
    /// The structural parameter holding its length.
    pub size: Role,
    /// Causality (output or calculated parameter).
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
    /// Unit.
    pub unit: &'static str,
    /// One-line description.
    pub description: &'static str,
}

/// The table: outputs 150.., calculated parameters 450...
pub const ARRAYS: &[ArrayVar] = &[
    ArrayVar {
        vr: 150,
        name: "p_face",
        role: ArrayRole::FacePressure,
        size: Role::NFace,
        causality: Causality::Output,
        variability: Variability::Continuous,
        unit: "Pa",
        description: "Pressure along the weir plate's upstream face at the heights z_face, \
                      half a spacing upstream of the face (0 where dry; 0 without a weir)",
    },
    ArrayVar {
        vr: 151,
        name: "surface_z",
        role: ArrayRole::SurfaceLevel,
        size: Role::NSurface,
        causality: Causality::Output,
        variability: Variability::Continuous,
        unit: "m",
        description: "Free-surface elevation at the stations surface_x",
    },
    ArrayVar {
        vr: 450,
        name: "z_face",
        role: ArrayRole::FaceZ,
        size: Role::NFace,
        causality: Causality::CalculatedParameter,
        variability: Variability::Fixed,
        unit: "m",
        description: "Heights of the p_face points: midpoints of n_face equal segments \
                      from the bed to the crest",
    },
    ArrayVar {
        vr: 451,
        name: "surface_x",
        role: ArrayRole::SurfaceX,
        size: Role::NSurface,
        causality: Causality::CalculatedParameter,
        variability: Variability::Fixed,
        unit: "m",
        description: "x of the surface_z stations: evenly from the head gauge to the plate's \
                      upstream face (across the domain without a weir)",
    },
];

/// Position in [`ARRAYS`] of a value reference.
pub fn array_index_of(vr: u32) -> Option<usize> {
    ARRAYS.iter().position(|a| a.vr == vr)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ffi::variables::{index_of, index_of_role, VARIABLES};

    #[test]
    fn arrays_are_sized_by_structural_parameters_and_their_vrs_are_unique() {
        for (i, a) in ARRAYS.iter().enumerate() {
            assert!(index_of(a.vr).is_none(), "{} shares a scalar's vr", a.name);
            assert!(VARIABLES[index_of_role(a.size)].is_structural());
            for b in &ARRAYS[i + 1..] {
                assert_ne!(a.vr, b.vr);
                assert_ne!(a.name, b.name);
            }
        }
    }
}
