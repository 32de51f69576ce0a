//! The scalar of the pair terms: one definition of each paper's term serves
//! the single-precision lanes of [`crate::sph::operators::fluid_pairs`] and the
//! double-precision reference it is tested against; and how the lanes round
//! a product and a sum ([`mul_add`]).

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

/// a·b + c in single precision: with one rounding (the CPU's fused
/// multiply-add) when `FUSED`, else with two. The pair loop is compiled
/// fused where the CPU has FMA (every x86-64 CPU with AVX2 since 2013) and
/// split elsewhere, where a software FMA would cost many times the loop: so
/// the bits are the same on every CPU with FMA, whatever the vector width
/// or the thread count, and may differ in the last place on a CPU without.
#[inline(always)]
pub fn mul_add<const FUSED: bool>(a: f32, b: f32, c: f32) -> f32 {
    if FUSED {
        a.mul_add(b, c)
    } else {
        a * b + c
    }
}
