//! The particle figure of a run: the fluid coloured by pressure over the
//! walls and buffers, drawn from a [`weirsph::Simulation`] (used by `run`
//! and by the validation cases).

use crate::plot::FieldPlot;
use std::path::Path;
use weirsph::error::{Error, Result};
use weirsph::sph::particles::Kind;

/// Wall particles' colour in the particle figures.
pub const WALL_COLOR: [u8; 3] = [96, 96, 96];
/// Inflow and outflow buffer particles' colour in the particle figures.
pub const BUFFER_COLOR: [u8; 3] = [200, 200, 200];

/// Renders the particles of the current state: the fluid coloured by
/// p/`p_scale` on [0, 1] (the paper's p/(ρ g H) figures), the walls (bed,
/// plate, gate) dark grey and the inflow and outflow buffers light grey
/// beneath it.
pub fn fluid_pressure_png(
    sim: &mut weirsph::Simulation,
    p_scale: f64,
    title: &str,
    path: &Path,
) -> Result<()> {
    sim.evaluate_fields()?;
    let p = sim.particles();
    let of = |keep: &dyn Fn(Kind) -> bool| -> (Vec<f64>, Vec<f64>) {
        (0..p.len())
            .filter(|&i| keep(p.kind[i]))
            .map(|i| (p.x[i], p.z[i]))
            .unzip()
    };
    let (x, z) = of(&|k| k == Kind::Fluid);
    let v: Vec<f64> = (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Fluid)
        .map(|i| sim.pressures()[i] / p_scale)
        .collect();
    let (wx, wz) = of(&|k| matches!(k, Kind::Wall | Kind::WallFirst));
    let (bx, bz) = of(&|k| matches!(k, Kind::Inflow | Kind::Outflow));
    let mut fp = FieldPlot::new(title, "x (m)", "z (m)")
        .colorbar_label("p / (rho0 g H)")
        .size(1000, 560)
        .value_range(0.0, 1.0);
    fp.solid_points(&wx, &wz, WALL_COLOR, 2);
    fp.solid_points(&bx, &bz, BUFFER_COLOR, 2);
    fp.points(&x, &z, &v, 2);
    fp.save(path)
        .map_err(|e| Error::Io(format!("{}: {e}", path.display())))
}
