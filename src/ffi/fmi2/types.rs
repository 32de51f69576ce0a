//! FMI 2.0 platform types, as in the standard headers `fmi2TypesPlatform.h`
//! and `fmi2FunctionTypes.h` (default platform).
#![allow(non_camel_case_types, non_snake_case, non_upper_case_globals)]

use std::ffi::{c_char, c_int, c_uint, c_void};

/// Pointer to an FMU instance.
pub type fmi2Component = *mut c_void;
/// Pointer to the importer's environment, passed back to the callbacks.
pub type fmi2ComponentEnvironment = *mut c_void;
/// Pointer to an FMU state.
pub type fmi2FMUstate = *mut c_void;
/// Value reference.
pub type fmi2ValueReference = c_uint;
/// Real.
pub type fmi2Real = f64;
/// Integer.
pub type fmi2Integer = c_int;
/// Boolean (`fmi2True` = 1, `fmi2False` = 0).
pub type fmi2Boolean = c_int;
/// Character.
pub type fmi2Char = c_char;
/// NUL-terminated UTF-8 string.
pub type fmi2String = *const fmi2Char;
/// Byte of a serialized FMU state.
pub type fmi2Byte = c_char;

/// `fmi2True`.
pub const fmi2True: fmi2Boolean = 1;
/// `fmi2False`.
pub const fmi2False: fmi2Boolean = 0;

/// Status returned by every function (an `int`-sized C enum).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum fmi2Status {
    /// All well.
    fmi2OK = 0,
    /// Things are not quite right, but the computation can continue.
    fmi2Warning = 1,
    /// The call was rejected or the step could not be completed; the
    /// instance remains usable.
    fmi2Discard = 2,
    /// The instance cannot continue (restore an FMU state or reset).
    fmi2Error = 3,
    /// All instances are unusable.
    fmi2Fatal = 4,
    /// An asynchronous step is running (never returned here).
    fmi2Pending = 5,
}

/// `fmi2Type::fmi2ModelExchange` (passed as `int`).
pub const fmi2ModelExchange: c_int = 0;
/// `fmi2Type::fmi2CoSimulation` (passed as `int`).
pub const fmi2CoSimulation: c_int = 1;

/// `fmi2StatusKind` values (passed as `int`).
pub const fmi2DoStepStatus: c_int = 0;
/// See [`fmi2DoStepStatus`].
pub const fmi2PendingStatus: c_int = 1;
/// See [`fmi2DoStepStatus`].
pub const fmi2LastSuccessfulTime: c_int = 2;
/// See [`fmi2DoStepStatus`].
pub const fmi2Terminated: c_int = 3;

/// `fmi2CallbackLogger`: `(env, instanceName, status, category, message, ...)`,
/// `message` a printf format. Called here with `"%s"` and the text.
pub type fmi2CallbackLogger = Option<
    unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, c_int, fmi2String, fmi2String, ...),
>;
/// `fmi2CallbackAllocateMemory` (`calloc`-like; not used by this FMU).
pub type fmi2CallbackAllocateMemory = Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>;
/// `fmi2CallbackFreeMemory` (not used by this FMU).
pub type fmi2CallbackFreeMemory = Option<unsafe extern "C" fn(*mut c_void)>;
/// `fmi2StepFinished` (asynchronous stepping; not used by this FMU).
pub type fmi2StepFinished = Option<unsafe extern "C" fn(fmi2ComponentEnvironment, c_int)>;

/// `fmi2CallbackFunctions`.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct fmi2CallbackFunctions {
    /// Message sink (may be NULL here).
    pub logger: fmi2CallbackLogger,
    /// Allocator.
    pub allocateMemory: fmi2CallbackAllocateMemory,
    /// Deallocator.
    pub freeMemory: fmi2CallbackFreeMemory,
    /// Asynchronous-step notification.
    pub stepFinished: fmi2StepFinished,
    /// Passed back as the first argument of the callbacks.
    pub componentEnvironment: fmi2ComponentEnvironment,
}
