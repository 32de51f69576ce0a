//! The dam break (`dambreak`, the bench case against other SPH codes) at a
//! coarse resolution: what an SPH dam break must do whatever the code.
//!
//! - No particle is created or lost (the tank is closed).
//! - The total energy E_kin + E_pot never exceeds the initial E_pot by more
//!   than the elastic energy the EOS stores in the still column (ρ0 g² a³ /
//!   6 c0², 8.2 J per metre against E_pot 4 905 J): the scheme only
//!   dissipates (measured: at most 0.54 of it at H/Δx 20, 0.62 at 40).
//! - The surge front (the furthest fluid particle on the bed) follows the
//!   experiment of Martin & Moyce (1952), Z = x/a against T = t sqrt(2g/a)
//!   for a square column of side a (Z = 1.44 at T = 1.19, 1.89 at 1.63,
//!   2.33 at 1.98), ahead of it as inviscid SPH runs ahead (the experiment's
//!   gate took time to lift and its bed had friction), far behind Ritter's
//!   dry-bed front (Z = 3.31 at T = 1.63). Measured at T = 1.63: Z = 2.091
//!   at H/Δx 20, 2.128 at 40 (+10.6 %, +12.6 %); the bound is 0 to +20 %.

use weirsph::sph::particles::Kind;
use weirsph::{Scene, Simulation};

#[test]
fn the_dam_break_conserves_mass_dissipates_energy_and_runs_like_the_experiment() {
    let mut s = Scene::builtin("dambreak").unwrap();
    s.set_h_over_dx(20.0).unwrap();
    let mut sim = Simulation::new(s).unwrap();
    let d0 = sim.diagnostics();
    let e0 = d0.e_pot + d0.e_kin;
    let a: f64 = 1.0;
    let t_front = 1.63 / (2.0 * 9.81 / a).sqrt();
    // The elastic energy the EOS stores in the still column,
    // ρ0 g² a³ / (6 c0²) per unit width, may come back as kinetic energy.
    let e_el = 1000.0 * 9.81f64.powi(2) * a.powi(3) / (6.0 * sim.c0().powi(2));
    let mut growth: f64 = 0.0;
    let mut t = 0.0;
    while t < t_front {
        t = (t + 0.05).min(t_front);
        sim.advance_to(t).unwrap();
        let d = sim.diagnostics();
        assert_eq!(d.fluid_particles, d0.fluid_particles, "t = {t}");
        growth = growth.max(d.e_pot + d.e_kin - e0);
        assert!(
            d.e_pot + d.e_kin <= e0 + e_el,
            "t = {t}: energy grew by {}",
            d.e_pot + d.e_kin - e0
        );
    }
    let p = sim.particles();
    let front = (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Fluid && p.z[i] < 0.1 * a)
        .map(|i| p.x[i])
        .fold(f64::MIN, f64::max);
    let z = front / a;
    eprintln!(
        "front Z = {z:.3} at T = 1.63; energy growth {:.2} of the elastic energy {e_el:.2} J",
        growth / e_el
    );
    assert!(
        (1.89..=1.2 * 1.89).contains(&z),
        "front Z = {z} at T = 1.63"
    );
}
