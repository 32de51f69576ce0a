//! One FMI 2.0 Co-Simulation instance: the FMI state machine, the logger
//! and the value-reference lookup around a [`Model`]. The `extern "C"`
//! entry points in [`crate::ffi::fmi2`] only convert pointers and call in here.

use super::types::*;
use crate::error::Error;
use crate::ffi::c_string;
use crate::ffi::model::Model;
use crate::ffi::model_description::LOG_CATEGORIES;
use crate::ffi::variables::{index_of, Value, VARIABLES};
use std::ffi::{c_int, CString};
use std::path::PathBuf;

/// Tags a live [`Instance`] (cleared when freed) to catch stale handles.
pub(crate) const INSTANCE_MAGIC: u64 = u64::from_le_bytes(*b"WSPHINST");

/// Category indices into [`LOG_CATEGORIES`].
pub(crate) const CAT_ERROR: usize = 0;
/// See [`CAT_ERROR`].
pub(crate) const CAT_WARNING: usize = 1;
/// See [`CAT_ERROR`].
pub(crate) const CAT_INFO: usize = 2;

/// The FMI 2.0 Co-Simulation states this FMU can be in (the standard's
/// `stepInProgress` and `stepCanceled` never occur: fmi2DoStep is
/// synchronous; `stepFailed` neither, since fmi2DoStep never returns
/// fmi2Discard, but it has its column in [`Call::allowed`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub(crate) enum Phase {
    /// After fmi2Instantiate / fmi2Reset.
    Instantiated = 0,
    /// Between fmi2EnterInitializationMode and fmi2ExitInitializationMode.
    Initialization = 1,
    /// Ready for fmi2DoStep.
    StepComplete = 2,
    /// After a step that returned fmi2Discard (not reached by this FMU).
    StepFailed = 3,
    /// After fmi2Terminate.
    Terminated = 4,
    /// After a failure that ends the simulation (solver failure, panic).
    Error = 5,
}

impl Phase {
    /// Every phase, in the order of the standard's table.
    pub const ALL: [Phase; 6] = [
        Phase::Instantiated,
        Phase::Initialization,
        Phase::StepComplete,
        Phase::StepFailed,
        Phase::Terminated,
        Phase::Error,
    ];

    /// The phase's bit in the masks of [`Call::allowed`].
    pub const fn bit(self) -> u8 {
        1 << self as u8
    }

    /// The phase with discriminant `n` (FMU-state bytes).
    pub fn from_u8(n: u8) -> Option<Phase> {
        Phase::ALL.get(usize::from(n)).copied()
    }
}

/// Declares [`Call`] and, for the tests, the list of all its variants
/// from one list of names.
macro_rules! calls {
    ($($name:ident,)*) => {
        /// The FMI 2.0 functions that take an instance (fmi2GetTypesPlatform,
        /// fmi2GetVersion and fmi2Instantiate take none and are always allowed).
        /// `fmi2` + the variant's name is the function's name.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub(crate) enum Call {
            $($name,)*
        }

        impl Call {
            /// Every function of [`Call`].
            #[cfg(test)]
            pub const ALL: &'static [Call] = &[$(Call::$name,)*];
        }
    };
}

calls! {
    SetDebugLogging,
    FreeInstance,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetFMUstate,
    SetFMUstate,
    FreeFMUstate,
    SerializedFMUstateSize,
    SerializeFMUstate,
    DeSerializeFMUstate,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
}

impl Call {
    /// THE state machine: the phases in which the function may be called,
    /// a mask of [`Phase::bit`]s. It is the FMI 2.0 standard's table of
    /// section 4.2.4 (Co-Simulation), with the masks of the Modelica
    /// Reference-FMUs (`fmi2Functions.c`). Every function checks it first
    /// (`with_instance`); a call outside its phases returns fmi2Error,
    /// logs why and changes nothing.
    pub const fn allowed(self) -> u8 {
        use Call::*;
        const I: u8 = Phase::Instantiated.bit();
        const N: u8 = Phase::Initialization.bit();
        const C: u8 = Phase::StepComplete.bit();
        const F: u8 = Phase::StepFailed.bit();
        const T: u8 = Phase::Terminated.bit();
        const E: u8 = Phase::Error.bit();
        match self {
            //                                       I   N   C   F   T   E
            SetDebugLogging | FreeInstance | Reset => I | N | C | F | T | E,
            GetFMUstate | SetFMUstate | FreeFMUstate => I | N | C | F | T | E,
            SerializedFMUstateSize | SerializeFMUstate => I | N | C | F | T | E,
            DeSerializeFMUstate => I | N | C | F | T | E,
            SetupExperiment | EnterInitializationMode => I,
            ExitInitializationMode => N,
            Terminate => C | F,
            GetReal | GetInteger | GetBoolean | GetString => N | C | F | T | E,
            SetReal | SetInteger | SetBoolean | SetString => I | N | C,
            GetDirectionalDerivative => N | C | F | T | E,
            SetRealInputDerivatives => I | N | C,
            GetRealOutputDerivatives => C | F | T | E,
            DoStep => C,
            // Only while an asynchronous step is in progress: never here.
            CancelStep => 0,
            GetStatus | GetRealStatus | GetIntegerStatus => C | F | T,
            GetBooleanStatus | GetStringStatus => C | F | T,
        }
    }

    /// Whether the function may be called in phase `p`.
    pub const fn allows(self, p: Phase) -> bool {
        self.allowed() & p.bit() != 0
    }

    /// The function's name, e.g. `fmi2DoStep`.
    pub fn name(self) -> String {
        format!("fmi2{self:?}")
    }
}

/// An FMU state handed to the importer (`fmi2FMUstate` points to one):
/// the sealed bytes of [`super::state::seal`] (phase, model state,
/// version, checksum). Owned by the instance that made it
/// ([`Instance::states`]) until fmi2FreeFMUstate or fmi2FreeInstance.
pub(crate) struct FmuState {
    pub bytes: Vec<u8>,
}

#[cfg(test)]
thread_local! {
    /// FMU states alive on this thread (tests: every state is freed).
    pub(crate) static LIVE_STATES: std::cell::Cell<isize> = const { std::cell::Cell::new(0) };
    /// Every message logged on this thread (tests read the reasons).
    pub(crate) static LOGGED: std::cell::RefCell<Vec<(fmi2Status, String)>> =
        const { std::cell::RefCell::new(Vec::new()) };
}

impl FmuState {
    /// A new state holding `bytes`.
    pub fn new(bytes: Vec<u8>) -> Box<FmuState> {
        #[cfg(test)]
        LIVE_STATES.with(|n| n.set(n.get() + 1));
        Box::new(FmuState { bytes })
    }
}

/// The index in `states` of the state the handle `s` points to (handles
/// are only compared with the boxes' addresses, never dereferenced).
#[allow(clippy::vec_box)]
pub(crate) fn state_index(states: &[Box<FmuState>], s: *mut std::ffi::c_void) -> Option<usize> {
    let p = s.cast::<FmuState>().cast_const();
    states.iter().position(|b| std::ptr::eq(&**b, p))
}

/// Keeps `state` in `states`; returns its handle for the importer (the
/// box's address, stable while the vector grows).
#[allow(clippy::vec_box)]
pub(crate) fn track(
    states: &mut Vec<Box<FmuState>>,
    state: Box<FmuState>,
) -> *mut std::ffi::c_void {
    states.push(state);
    let b = states.last_mut().expect("just pushed");
    std::ptr::from_mut::<FmuState>(b).cast()
}

#[cfg(test)]
impl Drop for FmuState {
    fn drop(&mut self) {
        LIVE_STATES.with(|n| n.set(n.get() - 1));
    }
}

/// What the logger needs; also usable before an instance exists.
#[derive(Clone)]
pub(crate) struct Log {
    pub callbacks: Option<fmi2CallbackFunctions>,
    pub name: CString,
    pub enabled: [bool; 3],
}

impl Log {
    /// Sends `msg` to the importer's logger (if any) with `"%s"` as format.
    /// Errors are always sent; other categories when enabled.
    pub fn send(&self, status: fmi2Status, cat: usize, msg: &str) {
        if !(self.enabled[cat] || matches!(status, fmi2Status::fmi2Error | fmi2Status::fmi2Fatal)) {
            return;
        }
        #[cfg(test)]
        LOGGED.with(|l| l.borrow_mut().push((status, msg.to_string())));
        let Some(cb) = self.callbacks else { return };
        let Some(logger) = cb.logger else { return };
        // `#` introduces value-reference escapes in FMI log messages.
        let text = c_string(&msg.replace('#', "##"));
        let category = c_string(LOG_CATEGORIES[cat].0);
        // SAFETY: the importer supplied `logger` for this purpose; all
        // strings are NUL-terminated and outlive the call; the format
        // "%s" consumes exactly the one string argument passed.
        unsafe {
            logger(
                cb.componentEnvironment,
                self.name.as_ptr(),
                status as c_int,
                category.as_ptr(),
                c"%s".as_ptr(),
                text.as_ptr(),
            )
        }
    }
}

/// An FMU instance (`fmi2Component` points to one).
pub(crate) struct Instance {
    pub magic: u64,
    pub log: Log,
    pub phase: Phase,
    pub model: Model,
    pub resources: Option<PathBuf>,
    pub guid: String,
    /// Keeps the strings returned by fmi2GetString alive until the next call.
    pub strings: Vec<CString>,
    /// `stopTime` of fmi2SetupExperiment, if defined: fmi2DoStep refuses
    /// to step past it.
    pub stop_time: Option<f64>,
    /// The FMU states this instance handed out and that are not freed yet
    /// (fmi2FreeInstance frees them with the instance). An `fmi2FMUstate`
    /// is the address of one of these boxes; it is only ever compared
    /// with them, never dereferenced. Boxed so that the address stays
    /// while the vector grows.
    #[allow(clippy::vec_box)]
    pub states: Vec<Box<FmuState>>,
}

impl Instance {
    /// Logs an error and returns fmi2Error.
    pub fn error(&self, msg: &str) -> fmi2Status {
        self.log.send(fmi2Status::fmi2Error, CAT_ERROR, msg);
        fmi2Status::fmi2Error
    }

    /// Logs an info message.
    pub fn info(&self, msg: &str) {
        self.log.send(fmi2Status::fmi2OK, CAT_INFO, msg);
    }

    /// Logs the model's pending warnings; fmi2Warning if there were any.
    pub fn flush(&mut self) -> fmi2Status {
        let w = self.model.take_warnings();
        for m in &w {
            self.log.send(fmi2Status::fmi2Warning, CAT_WARNING, m);
        }
        if w.is_empty() {
            fmi2Status::fmi2OK
        } else {
            fmi2Status::fmi2Warning
        }
    }

    /// Checks in the state table ([`Call::allowed`]) that `call` may be
    /// made in the current phase; if not, logs why and returns fmi2Error.
    pub fn require(&self, call: Call) -> Result<(), fmi2Status> {
        if call.allows(self.phase) {
            return Ok(());
        }
        let allowed: Vec<Phase> = Phase::ALL.into_iter().filter(|p| call.allows(*p)).collect();
        Err(self.error(&format!(
            "{} is not allowed in phase {:?} (allowed in: {allowed:?})",
            call.name(),
            self.phase
        )))
    }

    /// The index in [`Instance::states`] of the state `s` points to.
    pub fn state_index(&self, s: fmi2FMUstate) -> Option<usize> {
        state_index(&self.states, s)
    }

    /// Takes ownership of a new state; returns the handle for the importer.
    pub fn track(&mut self, state: Box<FmuState>) -> fmi2FMUstate {
        track(&mut self.states, state)
    }

    /// Whether an error of a model call ends the simulation (a solver
    /// failure, a broken state) rather than refusing the call (an input or
    /// parameter value, a scene or scene file the model does not accept:
    /// nothing changed, and the importer may correct it and call again).
    pub fn is_fatal(e: &Error) -> bool {
        !matches!(e, Error::Input(_) | Error::Scene { .. } | Error::Io(_))
    }

    /// Result of a model call: OK/Warning, or an error (a solver failure
    /// moves the instance to the error phase; a refused call changes nothing).
    pub fn finish(&mut self, func: &str, r: crate::Result<()>) -> fmi2Status {
        match r {
            Ok(()) => self.flush(),
            Err(e) => {
                self.flush();
                let fatal = Instance::is_fatal(&e);
                if fatal {
                    self.phase = Phase::Error;
                }
                let hint = if fatal {
                    "; restore an FMU state (fmi2SetFMUstate) or call fmi2Reset"
                } else {
                    ""
                };
                self.error(&format!("{func}: {e}{hint}"))
            }
        }
    }

    /// The table row of a value reference of type `ty`, readable now.
    fn lookup(&self, func: &str, vr: fmi2ValueReference, ty: &str) -> Result<usize, fmi2Status> {
        let Some(i) = index_of(vr).filter(|&i| !VARIABLES[i].is_structural()) else {
            return Err(self.error(&format!("{func}: unknown value reference {vr}")));
        };
        let v = &VARIABLES[i];
        if v.ty.as_str() != ty {
            return Err(self.error(&format!(
                "{func}: value reference {vr} (`{}`) is a {} variable",
                v.name,
                v.ty.as_str()
            )));
        }
        Ok(i)
    }

    /// Reads the values of `vrs` (all of type `ty`) through `conv`.
    pub fn get<T>(
        &mut self,
        func: &str,
        ty: &str,
        vrs: &[fmi2ValueReference],
        out: &mut [T],
        conv: impl Fn(&Value) -> T,
    ) -> fmi2Status {
        for (vr, o) in vrs.iter().zip(out.iter_mut()) {
            let i = match self.lookup(func, *vr, ty) {
                Ok(i) => i,
                Err(s) => return s,
            };
            match self.model.get(i) {
                Ok(v) => *o = conv(v),
                Err(e) => {
                    let r = self.finish(func, Err(e));
                    return r;
                }
            }
        }
        self.flush()
    }

    /// Sets the values of `vrs` (all of type `ty`); stops at the first rejected one.
    pub fn set(
        &mut self,
        func: &str,
        ty: &str,
        vrs: &[fmi2ValueReference],
        values: impl Iterator<Item = Result<Value, String>>,
    ) -> fmi2Status {
        // The state table allows the setters in these phases only.
        let initialized = !matches!(self.phase, Phase::Instantiated | Phase::Initialization);
        for (vr, value) in vrs.iter().zip(values) {
            let i = match self.lookup(func, *vr, ty) {
                Ok(i) => i,
                Err(s) => return s,
            };
            let value = match value {
                Ok(v) => v,
                Err(m) => return self.error(&format!("{func}: `{}`: {m}", VARIABLES[i].name)),
            };
            if let Err(e) = self.model.set(i, value, initialized) {
                return self.error(&format!("{func}: {e}"));
            }
        }
        fmi2Status::fmi2OK
    }
}

/// The folder of an `fmuResourceLocation` URI. Accepts `file:///p`,
/// `file:/p`, `file://localhost/p`, percent-encoding, with or without a
/// trailing slash, and (leniently) a plain path.
pub(crate) fn resource_path(uri: &str) -> Result<PathBuf, String> {
    let rest = if let Some(r) = uri.strip_prefix("file://") {
        if let Some(r) = r.strip_prefix("localhost/") {
            format!("/{r}")
        } else if r.starts_with('/') {
            r.to_string()
        } else {
            return Err(format!("resource location `{uri}` names a remote host"));
        }
    } else if let Some(r) = uri.strip_prefix("file:") {
        r.to_string()
    } else if uri.contains("://") {
        return Err(format!("resource location `{uri}` is not a file: URI"));
    } else {
        uri.to_string()
    };
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            let hex = std::str::from_utf8(&bytes[i + 1..i + 3]).ok();
            if let Some(b) = hex.and_then(|h| u8::from_str_radix(h, 16).ok()) {
                out.push(b);
                i += 3;
                continue;
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    let s =
        String::from_utf8(out).map_err(|_| format!("resource location `{uri}` is not UTF-8"))?;
    // `file:///C:/x` on Windows: drop the slash before the drive letter.
    let s = match s.as_bytes() {
        [b'/', d, b':', ..] if cfg!(windows) && d.is_ascii_alphabetic() => s[1..].to_string(),
        _ => s,
    };
    if s.is_empty() {
        return Err(format!("resource location `{uri}` is empty"));
    }
    Ok(PathBuf::from(s))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resource_uris() {
        let p = |u: &str| resource_path(u).unwrap().to_string_lossy().into_owned();
        assert_eq!(p("file:///tmp/a%20b/resources"), "/tmp/a b/resources");
        assert_eq!(p("file:///tmp/x/resources/"), "/tmp/x/resources/");
        assert_eq!(p("file:/tmp/x"), "/tmp/x");
        assert_eq!(p("file://localhost/tmp/x"), "/tmp/x");
        assert_eq!(p("/tmp/x"), "/tmp/x");
        assert_eq!(p("file:///tmp/100%"), "/tmp/100%");
        assert!(resource_path("file://server/share").is_err());
        assert!(resource_path("http://x/y").is_err());
    }
}
