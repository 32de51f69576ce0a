//! Coarse CI versions of the validation cases that use the studies' code
//! (nappe profiles, the analytic drain, the envelope and the stability
//! matrix); the cases that need only the library are in `tests/`.

mod envelope;
mod stability;
mod weir;
