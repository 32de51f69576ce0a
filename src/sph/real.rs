//! The scalar of the pair terms: one definition of each paper's term serves
//! the single-precision lanes of [`crate::sph::operators::fluid_pairs`] and the
//! double-precision reference it is tested against.

use std::ops::{Add, Mul, Neg, Sub};

/// `f32` or `f64`, as far as the pair terms need.
pub trait Real:
    Copy
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + std::ops::Div<Output = Self>
    + Neg<Output = Self>
{
    /// 0.
    const ZERO: Self;
    /// 1.
    const ONE: Self;
    /// The larger of two (the first when they are equal).
    #[inline(always)]
    fn max_of(self, other: Self) -> Self {
        if other > self {
            other
        } else {
            self
        }
    }
}

impl Real for f32 {
    const ZERO: f32 = 0.0;
    const ONE: f32 = 1.0;
}

impl Real for f64 {
    const ZERO: f64 = 0.0;
    const ONE: f64 = 1.0;
}
