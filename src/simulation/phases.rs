//! Where a step's wall time goes, by phase: a diagnostic the stepping keeps
//! as it goes (20 clock reads a step, against a step of 0.5 ms or
//! more), read with [`Simulation::phase_times`] and reported by `weirsph
//! bench`. The laps partition [`Simulation::step_until`]'s work: the
//! phases add up to the time spent inside the steps. The clock changes no
//! result.
//!
//! [`Simulation::phase_times`]: super::Simulation::phase_times
//! [`Simulation::step_until`]: super::Simulation::step_until

use std::time::Instant;

/// Seconds spent in each phase of the steps so far.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct PhaseTimes {
    /// The largest speed and the time-step limits before each step.
    pub limits: f64,
    /// The list check, and the cell sort and list build where the check
    /// fails.
    pub neighbours: f64,
    /// The EOS pass (pressure and volume from density).
    pub eos: f64,
    /// The packed records, with the walls' and the inflow buffer's
    /// extrapolated pressure.
    pub packing: f64,
    /// The pair pass (continuity, diffusion, momentum, repulsion).
    pub pairs: f64,
    /// The rates from the pair sums and the RK4 stage update (with, since
    /// 2026-12-24, the failure check in the step's last stage).
    pub rates: f64,
    /// What is left of the failure check after each step once the last
    /// rates pass has run it: the hand-over of its result (the key is kept
    /// for `bench.json`'s readers).
    pub check: f64,
    /// Open-boundary bookkeeping: inflow, outflow, sinks, discharges.
    pub open_boundaries: f64,
}

impl PhaseTimes {
    /// The phases' sum (s).
    pub fn total(&self) -> f64 {
        self.fields().iter().sum()
    }

    /// The phases in their order, with their names ([`PHASE_NAMES`]).
    pub fn named(&self) -> [(&'static str, f64); 8] {
        let f = self.fields();
        std::array::from_fn(|k| (PHASE_NAMES[k], f[k]))
    }

    /// What was spent since `earlier` (a reading of the same stepping).
    pub fn since(&self, earlier: &PhaseTimes) -> PhaseTimes {
        let (a, b) = (self.fields(), earlier.fields());
        PhaseTimes::from_fields(std::array::from_fn(|k| a[k] - b[k]))
    }

    fn fields(&self) -> [f64; 8] {
        [
            self.limits,
            self.neighbours,
            self.eos,
            self.packing,
            self.pairs,
            self.rates,
            self.check,
            self.open_boundaries,
        ]
    }

    fn from_fields(f: [f64; 8]) -> PhaseTimes {
        let [limits, neighbours, eos, packing, pairs, rates, check, open_boundaries] = f;
        PhaseTimes {
            limits,
            neighbours,
            eos,
            packing,
            pairs,
            rates,
            check,
            open_boundaries,
        }
    }
}

/// The phases' names, in the order of [`PhaseTimes::named`] (the keys of
/// `phases_s` in `bench.json`).
pub const PHASE_NAMES: [&str; 8] = [
    "limits",
    "neighbours",
    "eos",
    "packing",
    "pairs",
    "rates",
    "check",
    "open_boundaries",
];

/// A stopwatch that gives each phase the time since the last lap.
pub(super) struct Laps(Instant);

impl Laps {
    /// Starts the laps now.
    pub(super) fn start() -> Laps {
        Laps(Instant::now())
    }

    /// Adds the time since the last lap to `phase`.
    pub(super) fn lap(&mut self, phase: &mut f64) {
        let now = Instant::now();
        *phase += (now - self.0).as_secs_f64();
        self.0 = now;
    }
}
