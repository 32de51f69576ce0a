//! One FMI 2.0 Co-Simulation instance: the FMI state machine, the logger
//! and the value-reference lookup around a [`Model`]. The `extern "C"`
//! entry points in [`crate::ffi::fmi2`] only convert pointers and call in here.

use super::types::*;
use crate::error::Error;
use crate::ffi::c_string;
use crate::ffi::model::Model;
use crate::ffi::model_description::LOG_CATEGORIES;
use crate::ffi::variables::{index_of, Causality, Value, VARIABLES};
use std::ffi::{c_int, CString};
use std::path::PathBuf;

/// Tags a live [`Instance`] (cleared when freed) to catch stale handles.
pub(crate) const INSTANCE_MAGIC: u64 = u64::from_le_bytes(*b"WSPHINST");
/// Tags a live [`FmuState`].
pub(crate) const FMU_STATE_MAGIC: u64 = u64::from_le_bytes(*b"WSPHSTAT");

/// Category indices into [`LOG_CATEGORIES`].
pub(crate) const CAT_ERROR: usize = 0;
/// See [`CAT_ERROR`].
pub(crate) const CAT_WARNING: usize = 1;
/// See [`CAT_ERROR`].
pub(crate) const CAT_INFO: usize = 2;

/// The FMI 2.0 Co-Simulation states.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Phase {
    /// After fmi2Instantiate / fmi2Reset.
    Instantiated,
    /// Between fmi2EnterInitializationMode and fmi2ExitInitializationMode.
    Initialization,
    /// Ready for fmi2DoStep.
    StepComplete,
    /// After fmi2Terminate.
    Terminated,
    /// After an error: only getters, fmi2SetFMUstate, fmi2Reset, fmi2FreeInstance.
    Error,
}

/// An FMU state handed to the importer (`fmi2FMUstate`).
pub(crate) struct FmuState {
    pub magic: u64,
    pub bytes: Vec<u8>,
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

    /// Checks that `func` may be called in the current phase.
    pub fn require(&self, func: &str, allowed: &[Phase]) -> Result<(), fmi2Status> {
        if allowed.contains(&self.phase) {
            Ok(())
        } else {
            Err(self.error(&format!(
                "{func} is not allowed in phase {:?} (allowed: {allowed:?})",
                self.phase
            )))
        }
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
    fn lookup(
        &self,
        func: &str,
        vr: fmi2ValueReference,
        ty: &str,
        set: bool,
    ) -> Result<usize, fmi2Status> {
        let Some(i) = index_of(vr) else {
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
        if !set
            && self.phase == Phase::Instantiated
            && matches!(
                v.causality,
                Causality::Output | Causality::CalculatedParameter
            )
        {
            return Err(self.error(&format!(
                "{func}: `{}` is calculated; read it after fmi2EnterInitializationMode",
                v.name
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
            let i = match self.lookup(func, *vr, ty, false) {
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
        let initialized = match self.phase {
            Phase::Instantiated | Phase::Initialization => false,
            Phase::StepComplete => true,
            _ => return self.error(&format!("{func} is not allowed in phase {:?}", self.phase)),
        };
        for (vr, value) in vrs.iter().zip(values) {
            let i = match self.lookup(func, *vr, ty, true) {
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
