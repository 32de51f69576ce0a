//! The studies behind `weirsph validate | bench | sweep`: the paper's cases
//! against its figures, the benchmarks, the sweeps over resolution, domain,
//! envelope and rating curve, and the stability matrix. Each sits on the
//! library's safe [`Simulation`](weirsph::Simulation) API and the run driver
//! in [`crate::runner`].

pub mod bench;
pub mod domain_study;
pub mod envelope;
pub mod rating_curve;
pub mod reference;
pub mod stability;
pub mod stability_report;
pub mod sweep;
pub mod validate;
