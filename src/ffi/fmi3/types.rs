//! FMI 3.0 platform and function types, as in the standard headers
//! `fmi3PlatformTypes.h` and `fmi3FunctionTypes.h`.
//!
//! `fmi3Boolean` (C `bool`, one byte) is read as `u8` here: a C caller may
//! pass any byte, and a Rust `bool` other than 0 or 1 would be undefined
//! behaviour. Any non-zero byte is true.
#![allow(non_camel_case_types, non_snake_case, non_upper_case_globals)]

use std::ffi::{c_char, c_void};

/// Pointer to an FMU instance.
pub type fmi3Instance = *mut c_void;
/// Pointer to the importer's environment, passed back to the callbacks.
pub type fmi3InstanceEnvironment = *mut c_void;
/// Pointer to an FMU state.
pub type fmi3FMUState = *mut c_void;
/// Value reference.
pub type fmi3ValueReference = u32;
/// Float64.
pub type fmi3Float64 = f64;
/// Float32.
pub type fmi3Float32 = f32;
/// Int32.
pub type fmi3Int32 = i32;
/// UInt64.
pub type fmi3UInt64 = u64;
/// Boolean (C `bool`, one byte).
pub type fmi3Boolean = u8;
/// Character.
pub type fmi3Char = c_char;
/// NUL-terminated UTF-8 string.
pub type fmi3String = *const fmi3Char;
/// Byte of a serialized FMU state.
pub type fmi3Byte = u8;
/// Binary value (out-of-band length).
pub type fmi3Binary = *const fmi3Byte;
/// Clock (C `bool`).
pub type fmi3Clock = u8;

/// `fmi3True`.
pub const fmi3True: fmi3Boolean = 1;
/// `fmi3False`.
pub const fmi3False: fmi3Boolean = 0;

/// Status returned by the functions (an `int`-sized C enum).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum fmi3Status {
    /// All well.
    fmi3OK = 0,
    /// Things are not quite right, but the computation can continue.
    fmi3Warning = 1,
    /// The call was rejected or the step could not be completed.
    fmi3Discard = 2,
    /// The instance cannot continue (restore an FMU state or reset).
    fmi3Error = 3,
    /// All instances are unusable.
    fmi3Fatal = 4,
}

/// `fmi3DependencyKind` (an `int`-sized C enum; never written here).
pub type fmi3DependencyKind = std::ffi::c_int;
/// `fmi3IntervalQualifier` (an `int`-sized C enum; never written here).
pub type fmi3IntervalQualifier = std::ffi::c_int;

/// `fmi3LogMessageCallback`: `(env, status, category, message)`.
pub type fmi3LogMessageCallback =
    Option<unsafe extern "C" fn(fmi3InstanceEnvironment, fmi3Status, fmi3String, fmi3String)>;

/// `fmi3IntermediateUpdateCallback` (not used: providesIntermediateUpdate=false).
pub type fmi3IntermediateUpdateCallback = Option<
    unsafe extern "C" fn(
        fmi3InstanceEnvironment,
        fmi3Float64,
        fmi3Boolean,
        fmi3Boolean,
        fmi3Boolean,
        fmi3Boolean,
        *mut fmi3Boolean,
        *mut fmi3Float64,
    ),
>;

/// `fmi3ClockUpdateCallback` (Scheduled Execution; not supported).
pub type fmi3ClockUpdateCallback = Option<unsafe extern "C" fn(fmi3InstanceEnvironment)>;
/// `fmi3LockPreemptionCallback` (Scheduled Execution; not supported).
pub type fmi3LockPreemptionCallback = Option<unsafe extern "C" fn()>;
/// `fmi3UnlockPreemptionCallback` (Scheduled Execution; not supported).
pub type fmi3UnlockPreemptionCallback = Option<unsafe extern "C" fn()>;
