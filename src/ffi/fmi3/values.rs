//! The FMI 3.0 getters and setters of the types the model has: Float64
//! (scalars, `time` and the arrays), Int32, UInt64 (the structural
//! parameters), Boolean and String. Same safety contract as
//! [`crate::ffi::fmi3`].
#![allow(non_snake_case, clippy::missing_safety_doc)]

use super::instance::*;
use super::types::*;
use super::with_instance;
use crate::ffi::fmi2::{slice, slice_mut};
use crate::ffi::variables::Value;
use crate::ffi::{c_str, c_string};

/// Reads Float64 variables: scalars, `time` and the arrays (flattened in
/// the order requested; `nValues` is their total length).
#[no_mangle]
pub unsafe extern "C" fn fmi3GetFloat64(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *mut fmi3Float64,
    nValues: usize,
) -> fmi3Status {
    let f = |inst: &mut Instance| {
        // SAFETY: the counts per the calling convention; distinct arrays.
        let (vrs, out) = unsafe {
            (
                slice(valueReferences, nValueReferences),
                slice_mut(values, nValues),
            )
        };
        let (Some(vrs), Some(out)) = (vrs, out) else {
            return inst.error("fmi3GetFloat64: NULL array");
        };
        inst.get_f64("fmi3GetFloat64", vrs, out)
    };
    // SAFETY: `instance` is NULL or live (calling convention).
    unsafe { with_instance(instance, Call::GetFloat64, f) }
}

macro_rules! getter {
    ($(#[$doc:meta])* $fname:ident, $call:ident, $t:ty, $ty:literal, $conv:expr) => {
        $(#[$doc])*
        #[no_mangle]
        pub unsafe extern "C" fn $fname(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            values: *mut $t,
            nValues: usize,
        ) -> fmi3Status {
            let f = |inst: &mut Instance| {
                // SAFETY: the counts per the calling convention; distinct arrays.
                let (vrs, out) = unsafe {
                    (slice(valueReferences, nValueReferences), slice_mut(values, nValues))
                };
                let (Some(vrs), Some(out)) = (vrs, out) else {
                    return inst.error(concat!(stringify!($fname), ": NULL array"));
                };
                inst.get_scalars(stringify!($fname), $ty, vrs, out, $conv)
            };
            // SAFETY: `instance` is NULL or live (calling convention).
            unsafe { with_instance(instance, Call::$call, f) }
        }
    };
}

getter!(
    /// Reads Int32 variables.
    fmi3GetInt32, GetInt32, fmi3Int32, "Int32", |v| match v { Value::Integer(x) => *x, _ => 0 });
getter!(
    /// Reads UInt64 variables (the structural parameters).
    fmi3GetUInt64, GetUInt64, fmi3UInt64, "UInt64",
    |v| match v { Value::Integer(x) => u64::try_from(*x).unwrap_or(0), _ => 0 });
getter!(
    /// Reads Boolean variables.
    fmi3GetBoolean, GetBoolean, fmi3Boolean, "Boolean", |v| match v { Value::Boolean(b) => u8::from(*b), _ => 0 });

/// Reads String variables; the strings stay valid until the next call on
/// this instance.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetString(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *mut fmi3String,
    nValues: usize,
) -> fmi3Status {
    let f = |inst: &mut Instance| {
        // SAFETY: the counts per the calling convention; distinct arrays.
        let (vrs, out) = unsafe {
            (
                slice(valueReferences, nValueReferences),
                slice_mut(values, nValues),
            )
        };
        let (Some(vrs), Some(out)) = (vrs, out) else {
            return inst.error("fmi3GetString: NULL array");
        };
        let mut texts = vec![String::new(); out.len()];
        let s = inst.get_scalars("fmi3GetString", "String", vrs, &mut texts, |v| match v {
            Value::String(s) => s.clone(),
            _ => String::new(),
        });
        inst.strings = texts.iter().map(|t| c_string(t)).collect();
        for (o, cs) in out.iter_mut().zip(&inst.strings) {
            *o = cs.as_ptr();
        }
        s
    };
    // SAFETY: `instance` is NULL or live (calling convention).
    unsafe { with_instance(instance, Call::GetString, f) }
}

macro_rules! setter {
    ($(#[$doc:meta])* $fname:ident, $call:ident, $t:ty, $ty:literal, $conv:expr) => {
        $(#[$doc])*
        #[no_mangle]
        pub unsafe extern "C" fn $fname(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            values: *const $t,
            nValues: usize,
        ) -> fmi3Status {
            let f = |inst: &mut Instance| {
                // SAFETY: the counts per the calling convention.
                let (vrs, vals) = unsafe {
                    (slice(valueReferences, nValueReferences), slice(values, nValues))
                };
                let (Some(vrs), Some(vals)) = (vrs, vals) else {
                    return inst.error(concat!(stringify!($fname), ": NULL array"));
                };
                inst.set_scalars(stringify!($fname), $ty, vrs, vals.iter().map($conv))
            };
            // SAFETY: `instance` is NULL or live (calling convention).
            unsafe { with_instance(instance, Call::$call, f) }
        }
    };
}

setter!(
    /// Sets Float64 parameters and inputs; NaN and out-of-range values are
    /// refused with fmi3Error (nothing changes). Arrays are not settable.
    fmi3SetFloat64, SetFloat64, fmi3Float64, "Float64", |x: &f64| Ok(Value::Real(*x)));
setter!(
    /// Sets Int32 parameters.
    fmi3SetInt32, SetInt32, fmi3Int32, "Int32", |x: &i32| Ok(Value::Integer(*x)));
setter!(
    /// Sets the structural parameters (UInt64, Instantiated or
    /// Configuration Mode).
    fmi3SetUInt64, SetUInt64, fmi3UInt64, "UInt64",
    |x: &u64| i32::try_from(*x).map(Value::Integer).map_err(|_| format!("{x} is too large")));
setter!(
    /// Sets Boolean parameters.
    fmi3SetBoolean, SetBoolean, fmi3Boolean, "Boolean", |x: &u8| Ok(Value::Boolean(*x != 0)));
setter!(
    /// Sets String parameters.
    fmi3SetString, SetString, fmi3String, "String",
    // SAFETY: each string is NULL or NUL-terminated and alive for the call.
    |s: &fmi3String| unsafe { c_str(*s, "value") }.map(|s| Value::String(s.to_string())));
