//! Gauges: water level at a vertical line, discharge through vertical line
//! segments (counted exactly from particle crossings), free-surface profiles.

use crate::sph::particles::{Kind, Particles};

/// Water level (m) at `x`: the highest fluid particle within Δx of the line,
/// plus Δx/2 (the top of its cell); `bed` if there is none.
pub fn water_level(p: &Particles, x: f64, dx: f64, bed: f64) -> f64 {
    let mut top = f64::NEG_INFINITY;
    for i in 0..p.len() {
        if p.kind[i] == Kind::Fluid && (p.x[i] - x).abs() < dx && p.z[i] > top {
            top = p.z[i];
        }
    }
    if top.is_finite() {
        (top + 0.5 * dx).max(bed)
    } else {
        bed
    }
}

/// A vertical segment x = `x`, z ∈ `z`, through which volume is counted.
#[derive(Clone, Debug, PartialEq)]
pub struct Line {
    /// Name.
    pub name: String,
    /// x (m).
    pub x: f64,
    /// [z0, z1] (m).
    pub z: [f64; 2],
}

/// Fraction of a particle's cell (width Δx, centred at `x`) that lies past
/// the line at `x_line`.
#[inline]
fn past(x: f64, x_line: f64, dx: f64) -> f64 {
    ((x - x_line) / dx + 0.5).clamp(0.0, 1.0)
}

/// Adds the signed volume per unit width (m²) that crossed each line in +x
/// during a step, from the start-of-step x `x0` to the end-of-step state.
/// A particle carries its cell volume m/ρ0 and crosses a line gradually,
/// as its cell of width Δx passes it: the count telescopes exactly over
/// time, and a lattice of particles gives a smooth, not bursty, discharge.
/// `kinds` selects which particles count.
pub fn crossings(
    p: &Particles,
    x0: &[f64],
    rho0: f64,
    dx: f64,
    lines: &[Line],
    kinds: &[Kind],
    out: &mut [f64],
) {
    for i in 0..p.len() {
        if !kinds.contains(&p.kind[i]) {
            continue;
        }
        for (k, l) in lines.iter().enumerate() {
            if let Some(d) = crossed(l, [x0[i], p.x[i]], p.z[i], dx) {
                out[k] += d * p.mass[i] / rho0;
            }
        }
    }
}

/// The signed fraction of its cell a particle at height `z` carried
/// through `line` while moving from x = `from_to[0]` to `from_to[1]`, if
/// any (see [`crossings`], which adds these times m/ρ0 in particle order).
#[inline]
pub fn crossed(line: &Line, from_to: [f64; 2], z: f64, dx: f64) -> Option<f64> {
    // A cell wholly on one side at both ends carried nothing through: its
    // `past` is 0 or 1 exactly at both (x − x_line ≥ Δx/2 gives a quotient
    // ≥ 0.5, division being monotone), so this skips only zeros, and the
    // divisions of nearly every particle.
    let (a, b, half) = (from_to[0] - line.x, from_to[1] - line.x, 0.5 * dx);
    if (a >= half && b >= half) || (a <= -half && b <= -half) {
        return None;
    }
    if z < line.z[0] || z > line.z[1] {
        return None;
    }
    let d = past(from_to[1], line.x, dx) - past(from_to[0], line.x, dx);
    (d != 0.0).then_some(d)
}

/// One column of a surface profile: centre x, upper surface, lower surface
/// (where there is a nappe).
pub type Column = (f64, f64, Option<f64>);

/// Upper and lower free surfaces over columns of width Δx: for each column
/// centre x, the top of the highest fluid particle (`upper`) and, where the
/// column has an air gap beneath the top water (a nappe), the bottom of the
/// water just above the widest gap (`lower`). `floor(x)` is the top of the
/// solid under the column (or −∞): a gap between the water and the solid
/// counts like one between water and water, so a nappe over a dry cavity
/// has a lower surface too.
pub fn surface_profiles(
    p: &Particles,
    x_from: f64,
    x_to: f64,
    dx: f64,
    floor: &dyn Fn(f64) -> f64,
) -> Vec<Column> {
    let ncol = ((x_to - x_from) / dx).ceil().max(0.0) as usize;
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); ncol];
    for i in 0..p.len() {
        if p.kind[i] == Kind::Fluid && p.x[i] >= x_from && p.x[i] < x_to {
            let c = ((p.x[i] - x_from) / dx) as usize;
            if c < ncol {
                cols[c].push(p.z[i]);
            }
        }
    }
    let mut out = Vec::new();
    for (c, zs) in cols.iter_mut().enumerate() {
        if zs.is_empty() {
            continue;
        }
        let x = x_from + (c as f64 + 0.5) * dx;
        zs.sort_by(|a, b| b.partial_cmp(a).unwrap_or(std::cmp::Ordering::Equal));
        let upper = zs[0] + 0.5 * dx;
        // The solid's top acts as a particle centre half a spacing below it.
        let f = floor(x);
        if f.is_finite() {
            zs.push(f - 0.5 * dx);
        }
        // The air cavity under the nappe is the column's largest gap; a
        // smaller hole inside a splashing jet must not be taken for it.
        let mut lower = None;
        let mut widest = 2.5 * dx;
        for k in 1..zs.len() {
            let gap = zs[k - 1] - zs[k];
            if gap > widest {
                widest = gap;
                lower = Some(zs[k - 1] - 0.5 * dx);
            }
        }
        out.push((x, upper, lower));
    }
    out
}

/// The fewest particle spacings a weir head should span. The rating curve
/// (`weirsph sweep heads`, docs/VALIDATION.md) reads Cd within 2.1 % of
/// (12) wherever h/Δx ≥ 6.7 and 7–60 % high wherever h/Δx ≤ 3.6, likely as
/// the kernel's support (3 Δx) rounds a sharp crest that the nappe spans with
/// only a few particles, and a rounded crest discharges more.
pub const MIN_HEAD_OVER_DX: f64 = 6.0;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profiles_take_the_widest_gap_as_the_nappe_cavity() {
        let dx = 0.01;
        let mut p = Particles::default();
        // One column: jet at z = 0.50..0.46 with a small hole (0.47 missing
        // and 0.455 present), cavity down to a pool at z = 0.10..0.00.
        let zs = [0.50, 0.49, 0.48, 0.445, 0.435, 0.10, 0.09, 0.05, 0.0];
        for (k, z) in zs.iter().enumerate() {
            p.push(0.005, *z, 0.0, 0.0, 1000.0, 0.1, Kind::Fluid, k as u64);
        }
        let no_floor = |_: f64| f64::NEG_INFINITY;
        let prof = surface_profiles(&p, 0.0, 0.01, dx, &no_floor);
        assert_eq!(prof.len(), 1);
        let (_, upper, lower) = prof[0];
        assert!((upper - 0.505).abs() < 1e-12);
        assert!((lower.unwrap() - 0.43).abs() < 1e-12, "{lower:?}");
        // Over a dry cavity (the bed at z = 0, nothing on it) the nappe's
        // lower surface is found against the bed.
        let mut jet = Particles::default();
        for (k, z) in [0.50, 0.49, 0.48].iter().enumerate() {
            jet.push(0.005, *z, 0.0, 0.0, 1000.0, 0.1, Kind::Fluid, k as u64);
        }
        let bed = |_: f64| 0.0;
        assert_eq!(surface_profiles(&jet, 0.0, 0.01, dx, &no_floor)[0].2, None);
        let l = surface_profiles(&jet, 0.0, 0.01, dx, &bed)[0].2.unwrap();
        assert!((l - 0.475).abs() < 1e-12, "{l}");
        // Water lying on the bed has no lower surface.
        let mut pool = Particles::default();
        for (k, z) in [0.025, 0.015, 0.005].iter().enumerate() {
            pool.push(0.005, *z, 0.0, 0.0, 1000.0, 0.1, Kind::Fluid, k as u64);
        }
        assert_eq!(surface_profiles(&pool, 0.0, 0.01, dx, &bed)[0].2, None);
        assert!((water_level(&p, 0.005, dx, 0.0) - 0.505).abs() < 1e-12);
    }
}
