//! The paper's reported numbers (Mahdavi 2018, Table 1 and §5), copied into
//! the crate so that tests and validation need no outside file.

/// Case A, hydrostatic tank: H/Δx of Table 1.
pub const TANK_H_OVER_DX: [f64; 4] = [20.0, 30.0, 40.0, 60.0];
/// Case A: fluid particles at each resolution.
pub const TANK_FLUID_PARTICLES: [usize; 4] = [800, 1800, 3200, 7200];
/// Case A: relative potential-energy drift [E(100) − E(0)]/E(0) with Π.
pub const TANK_EPOT_DRIFT: [f64; 4] = [-0.001258, -0.001131, -0.0011, -0.0009062];
/// Case A: steps the paper took at H/Δx = 40 to t* = 100.
pub const TANK_STEPS_AT_40: u64 = 68_000;

/// The paper's drift at H/Δx = `n`, if Table 1 has it.
pub fn tank_drift(n: f64) -> Option<f64> {
    TANK_H_OVER_DX
        .iter()
        .position(|&h| (h - n).abs() < 1e-9)
        .map(|k| TANK_EPOT_DRIFT[k])
}
