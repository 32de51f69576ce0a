//! One FMI 3.0 Co-Simulation instance: THE state machine ([`Call::allowed`],
//! one table), the logger and the value-reference lookup (scalars, arrays
//! and the independent variable) around a [`Model`]. The `extern "C"`
//! entry points in [`crate::ffi::fmi3`] only convert pointers and call in here.

use super::model_description::{fmi3_type, TIME_VR};
use super::types::*;
use crate::ffi::arrays::{array_index_of, ARRAYS};
use crate::ffi::c_string;
use crate::ffi::fmi2::instance::{FmuState, Instance as Fmi2Instance};
use crate::ffi::model::Model;
use crate::ffi::model_description::LOG_CATEGORIES;
use crate::ffi::variables::{index_of, Value, VARIABLES};
use std::ffi::CString;
use std::path::PathBuf;

/// Tags a live [`Instance`] (cleared when freed) to catch stale handles.
pub(crate) const INSTANCE_MAGIC: u64 = u64::from_le_bytes(*b"WSPHINS3");

/// Category indices into [`LOG_CATEGORIES`].
pub(crate) const CAT_ERROR: usize = 0;
/// See [`CAT_ERROR`].
pub(crate) const CAT_WARNING: usize = 1;
/// See [`CAT_ERROR`].
pub(crate) const CAT_INFO: usize = 2;

/// The FMI 3.0 Co-Simulation states this FMU can be in. Not reached, so
/// without a column: Event Mode (`hasEventMode=false`: instantiation with
/// `eventModeUsed` is refused), Intermediate Update Mode
/// (`providesIntermediateUpdate=false`), Reconfiguration Mode (no tunable
/// structural parameters) and Step Discarded (fmi3DoStep never discards).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub(crate) enum Phase {
    /// After fmi3InstantiateCoSimulation / fmi3Reset.
    Instantiated = 0,
    /// Between fmi3EnterConfigurationMode and fmi3ExitConfigurationMode.
    Configuration = 1,
    /// Between fmi3EnterInitializationMode and fmi3ExitInitializationMode.
    Initialization = 2,
    /// Ready for fmi3DoStep.
    Step = 3,
    /// After fmi3Terminate.
    Terminated = 4,
    /// After a failure that ends the simulation (solver failure, panic).
    Error = 5,
}

impl Phase {
    /// Every phase.
    pub const ALL: [Phase; 6] = [
        Phase::Instantiated,
        Phase::Configuration,
        Phase::Initialization,
        Phase::Step,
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

/// Declares [`Call`] and, for the tests, the list of all its variants.
macro_rules! calls {
    ($($name:ident,)*) => {
        /// The FMI 3.0 functions that take an instance (fmi3GetVersion and
        /// the fmi3Instantiate* take none). `fmi3` + the variant's name is
        /// the function's name.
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
    SetDebugLogging, FreeInstance, EnterInitializationMode, ExitInitializationMode,
    EnterEventMode, Terminate, Reset,
    GetFloat32, GetFloat64, GetInt8, GetUInt8, GetInt16, GetUInt16, GetInt32, GetUInt32,
    GetInt64, GetUInt64, GetBoolean, GetString, GetBinary, GetClock,
    SetFloat32, SetFloat64, SetInt8, SetUInt8, SetInt16, SetUInt16, SetInt32, SetUInt32,
    SetInt64, SetUInt64, SetBoolean, SetString, SetBinary, SetClock,
    GetNumberOfVariableDependencies, GetVariableDependencies,
    GetFMUState, SetFMUState, FreeFMUState, SerializedFMUStateSize, SerializeFMUState,
    DeserializeFMUState, GetDirectionalDerivative, GetAdjointDerivative,
    EnterConfigurationMode, ExitConfigurationMode,
    GetIntervalDecimal, GetIntervalFraction, GetShiftDecimal, GetShiftFraction,
    SetIntervalDecimal, SetIntervalFraction, SetShiftDecimal, SetShiftFraction,
    EvaluateDiscreteStates, UpdateDiscreteStates,
    EnterStepMode, GetOutputDerivatives, DoStep,
    EnterContinuousTimeMode, CompletedIntegratorStep, SetTime, SetContinuousStates,
    GetContinuousStateDerivatives, GetEventIndicators, GetContinuousStates,
    GetNominalsOfContinuousStates, GetNumberOfEventIndicators, GetNumberOfContinuousStates,
    ActivateModelPartition,
}

impl Call {
    /// THE state machine: the phases in which the function may be called,
    /// a mask of [`Phase::bit`]s, from the FMI 3.0 standard's state
    /// machine of Co-Simulation (section 4.2, "allowed function calls")
    /// restricted to the states this FMU reaches. Every function checks it
    /// first; a call outside its phases returns fmi3Error, logs why and
    /// changes nothing. Within a phase the model restricts the values: in
    /// Configuration Mode only the structural parameters, in Step Mode
    /// only inputs and tunable parameters may be set.
    pub const fn allowed(self) -> u8 {
        use Call::*;
        const I: u8 = Phase::Instantiated.bit();
        const K: u8 = Phase::Configuration.bit();
        const N: u8 = Phase::Initialization.bit();
        const S: u8 = Phase::Step.bit();
        const T: u8 = Phase::Terminated.bit();
        const E: u8 = Phase::Error.bit();
        match self {
            //                                               I   K   N   S   T   E
            SetDebugLogging | FreeInstance | Reset => I | K | N | S | T | E,
            FreeFMUState | SerializedFMUStateSize => I | K | N | S | T | E,
            SerializeFMUState | DeserializeFMUState => I | K | N | S | T | E,
            GetFMUState | SetFMUState => I | N | S | T | E,
            EnterInitializationMode | EnterConfigurationMode => I,
            ExitConfigurationMode => K,
            ExitInitializationMode => N,
            // Only with eventModeUsed (refused: hasEventMode=false).
            EnterEventMode | EnterStepMode => 0,
            Terminate => S,
            DoStep => S,
            GetFloat32 | GetFloat64 | GetInt8 | GetUInt8 | GetInt16 => K | N | S | T | E,
            GetUInt16 | GetInt32 | GetUInt32 | GetInt64 | GetUInt64 => K | N | S | T | E,
            GetBoolean | GetString | GetBinary => K | N | S | T | E,
            SetFloat32 | SetFloat64 | SetInt8 | SetUInt8 | SetInt16 => I | K | N | S,
            SetUInt16 | SetInt32 | SetUInt32 | SetInt64 | SetUInt64 => I | K | N | S,
            SetBoolean | SetString | SetBinary => I | K | N | S,
            // Clocks: Initialization, Event and Step Mode (no clocks here).
            GetClock | SetClock => N | S,
            GetNumberOfVariableDependencies | GetVariableDependencies => I | N | S | T | E,
            GetDirectionalDerivative | GetAdjointDerivative => N | S | T | E,
            GetOutputDerivatives => S | T | E,
            // Event Mode only (or Clock Activation Mode): never here.
            GetIntervalDecimal | GetIntervalFraction | GetShiftDecimal => 0,
            GetShiftFraction | EvaluateDiscreteStates | UpdateDiscreteStates => 0,
            // Configuration Mode (clocks' intervals and shifts; no clocks here).
            SetIntervalDecimal | SetIntervalFraction | SetShiftDecimal | SetShiftFraction => K,
            // Model Exchange and Scheduled Execution: never for a
            // Co-Simulation instance.
            EnterContinuousTimeMode | CompletedIntegratorStep | SetTime => 0,
            SetContinuousStates | GetContinuousStateDerivatives | GetEventIndicators => 0,
            GetContinuousStates | GetNominalsOfContinuousStates => 0,
            GetNumberOfEventIndicators | GetNumberOfContinuousStates => 0,
            ActivateModelPartition => 0,
        }
    }

    /// Whether the function may be called in phase `p`.
    pub const fn allows(self, p: Phase) -> bool {
        self.allowed() & p.bit() != 0
    }

    /// The function's name, e.g. `fmi3DoStep`.
    pub fn name(self) -> String {
        format!("fmi3{self:?}")
    }
}

#[cfg(test)]
thread_local! {
    /// Every message logged on this thread (tests read the reasons).
    pub(crate) static LOGGED: std::cell::RefCell<Vec<(fmi3Status, String)>> =
        const { std::cell::RefCell::new(Vec::new()) };
}

/// What the logger needs; also usable before an instance exists.
#[derive(Clone)]
pub(crate) struct Log {
    pub callback: fmi3LogMessageCallback,
    pub env: fmi3InstanceEnvironment,
    pub enabled: [bool; 3],
}

impl Log {
    /// Sends `msg` to the importer's logger (if any). Errors are always
    /// sent; other categories when enabled.
    pub fn send(&self, status: fmi3Status, cat: usize, msg: &str) {
        if !(self.enabled[cat] || matches!(status, fmi3Status::fmi3Error | fmi3Status::fmi3Fatal)) {
            return;
        }
        #[cfg(test)]
        LOGGED.with(|l| l.borrow_mut().push((status, msg.to_string())));
        let Some(logger) = self.callback else { return };
        let text = c_string(msg);
        let category = c_string(LOG_CATEGORIES[cat].0);
        // SAFETY: the importer supplied `logger` and `env` for this
        // purpose; both strings are NUL-terminated and outlive the call.
        unsafe { logger(self.env, status, category.as_ptr(), text.as_ptr()) }
    }
}

/// Where a value reference points.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Slot {
    /// Row of [`VARIABLES`].
    Scalar(usize),
    /// Row of [`ARRAYS`].
    Array(usize),
    /// The independent variable `time`.
    Time,
}

/// An FMU instance (`fmi3Instance` points to one).
pub(crate) struct Instance {
    pub magic: u64,
    pub log: Log,
    pub phase: Phase,
    pub model: Model,
    pub resources: Option<PathBuf>,
    pub token: String,
    /// Keeps the strings returned by fmi3GetString alive until the next call.
    pub strings: Vec<CString>,
    /// `stopTime` of fmi3EnterInitializationMode, if defined.
    pub stop_time: Option<f64>,
    /// The FMU states handed out and not freed yet (freed with the
    /// instance); an `fmi3FMUState` is the address of one of these boxes,
    /// only ever compared with them.
    #[allow(clippy::vec_box)]
    pub states: Vec<Box<FmuState>>,
}

impl Instance {
    /// Logs an error and returns fmi3Error.
    pub fn error(&self, msg: &str) -> fmi3Status {
        self.log.send(fmi3Status::fmi3Error, CAT_ERROR, msg);
        fmi3Status::fmi3Error
    }

    /// Logs an info message.
    pub fn info(&self, msg: &str) {
        self.log.send(fmi3Status::fmi3OK, CAT_INFO, msg);
    }

    /// Logs the model's pending warnings; fmi3Warning if there were any.
    pub fn flush(&mut self) -> fmi3Status {
        let w = self.model.take_warnings();
        for m in &w {
            self.log.send(fmi3Status::fmi3Warning, CAT_WARNING, m);
        }
        if w.is_empty() {
            fmi3Status::fmi3OK
        } else {
            fmi3Status::fmi3Warning
        }
    }

    /// Checks [`Call::allowed`]; if `call` is not allowed now, logs why and
    /// returns fmi3Error.
    pub fn require(&self, call: Call) -> Result<(), fmi3Status> {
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
    pub fn state_index(&self, s: fmi3FMUState) -> Option<usize> {
        crate::ffi::fmi2::instance::state_index(&self.states, s)
    }

    /// Takes ownership of a new state; returns the handle for the importer.
    pub fn track(&mut self, state: Box<FmuState>) -> fmi3FMUState {
        crate::ffi::fmi2::instance::track(&mut self.states, state)
    }

    /// Result of a model call: OK/Warning, or fmi3Error (a solver failure
    /// moves to the error phase; a refused call changes nothing).
    pub fn finish(&mut self, func: &str, r: crate::Result<()>) -> fmi3Status {
        match r {
            Ok(()) => self.flush(),
            Err(e) => {
                self.flush();
                let fatal = Fmi2Instance::is_fatal(&e);
                if fatal {
                    self.phase = Phase::Error;
                }
                let hint = if fatal {
                    "; restore an FMU state (fmi3SetFMUState) or call fmi3Reset"
                } else {
                    ""
                };
                self.error(&format!("{func}: {e}{hint}"))
            }
        }
    }

    /// Where `vr` points, if it is of FMI 3.0 type `ty` and accessible in
    /// this phase (Configuration Mode: structural parameters only).
    pub fn lookup(&self, func: &str, vr: fmi3ValueReference, ty: &str) -> Result<Slot, fmi3Status> {
        let (slot, vty, name, structural) = if vr == TIME_VR {
            (Slot::Time, "Float64", "time", false)
        } else if let Some(i) = index_of(vr) {
            let v = &VARIABLES[i];
            (Slot::Scalar(i), fmi3_type(v), v.name, v.is_structural())
        } else if let Some(a) = array_index_of(vr) {
            (Slot::Array(a), "Float64", ARRAYS[a].name, false)
        } else {
            return Err(self.error(&format!("{func}: unknown value reference {vr}")));
        };
        if vty != ty {
            return Err(self.error(&format!(
                "{func}: value reference {vr} (`{name}`) is a {vty} variable"
            )));
        }
        if self.phase == Phase::Configuration && !structural {
            return Err(self.error(&format!(
                "{func}: `{name}` is not a structural parameter: only those are accessible in \
                 Configuration Mode"
            )));
        }
        Ok(slot)
    }

    /// Reads Float64 values (scalars, `time`, arrays flattened in order)
    /// into `out`, which must hold exactly their total number of elements.
    pub fn get_f64(
        &mut self,
        func: &str,
        vrs: &[fmi3ValueReference],
        out: &mut [f64],
    ) -> fmi3Status {
        let mut at = 0;
        for &vr in vrs {
            let slot = match self.lookup(func, vr, "Float64") {
                Ok(s) => s,
                Err(s) => return s,
            };
            let r = match slot {
                Slot::Time => Ok(vec![self.model.time()]),
                Slot::Scalar(i) => self.model.get(i).map(|v| match v {
                    Value::Real(x) => vec![*x],
                    _ => vec![0.0],
                }),
                Slot::Array(a) => self.model.array(a).map(<[f64]>::to_vec),
            };
            let vals = match r {
                Ok(v) => v,
                Err(e) => return self.finish(func, Err(e)),
            };
            let Some(dst) = out.get_mut(at..at + vals.len()) else {
                return self.error(&format!(
                    "{func}: nValues = {} is too small for the variables requested",
                    out.len()
                ));
            };
            dst.copy_from_slice(&vals);
            at += vals.len();
        }
        if at != out.len() {
            return self.error(&format!(
                "{func}: nValues = {} but the variables requested have {at} elements",
                out.len()
            ));
        }
        self.flush()
    }

    /// Reads scalar values of FMI 3.0 type `ty` through `conv` (one value
    /// per reference).
    pub fn get_scalars<T>(
        &mut self,
        func: &str,
        ty: &str,
        vrs: &[fmi3ValueReference],
        out: &mut [T],
        conv: impl Fn(&Value) -> T,
    ) -> fmi3Status {
        if vrs.len() != out.len() {
            return self.error(&format!(
                "{func}: nValues = {} differs from nValueReferences = {} (no arrays of this type)",
                out.len(),
                vrs.len()
            ));
        }
        for (vr, o) in vrs.iter().zip(out.iter_mut()) {
            let i = match self.lookup(func, *vr, ty) {
                Ok(Slot::Scalar(i)) => i,
                Ok(_) => return self.error(&format!("{func}: {vr} is not a scalar")),
                Err(s) => return s,
            };
            match self.model.get(i) {
                Ok(v) => *o = conv(v),
                Err(e) => return self.finish(func, Err(e)),
            }
        }
        self.flush()
    }

    /// Sets scalar values of FMI 3.0 type `ty`; stops at the first rejected
    /// one. Structural parameters only before initialization.
    pub fn set_scalars(
        &mut self,
        func: &str,
        ty: &str,
        vrs: &[fmi3ValueReference],
        values: impl ExactSizeIterator<Item = Result<Value, String>>,
    ) -> fmi3Status {
        if vrs.len() != values.len() {
            return self.error(&format!(
                "{func}: nValues = {} differs from nValueReferences = {} (no settable arrays)",
                values.len(),
                vrs.len()
            ));
        }
        let initialized = !matches!(
            self.phase,
            Phase::Instantiated | Phase::Configuration | Phase::Initialization
        );
        for (vr, value) in vrs.iter().zip(values) {
            let i = match self.lookup(func, *vr, ty) {
                Ok(Slot::Scalar(i)) => i,
                Ok(_) => return self.error(&format!("{func}: value reference {vr} cannot be set")),
                Err(s) => return s,
            };
            let var = &VARIABLES[i];
            if var.is_structural() && self.phase == Phase::Initialization {
                return self.error(&format!(
                    "{func}: structural parameter `{}` can only be set before \
                     fmi3EnterInitializationMode",
                    var.name
                ));
            }
            let value = match value {
                Ok(v) => v,
                Err(m) => return self.error(&format!("{func}: `{}`: {m}", var.name)),
            };
            if let Err(e) = self.model.set(i, value, initialized) {
                return self.error(&format!("{func}: {e}"));
            }
        }
        fmi3Status::fmi3OK
    }
}
