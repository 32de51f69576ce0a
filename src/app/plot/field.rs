//! [`FieldPlot`]: particles coloured by a scalar, with a colour bar and
//! equal aspect ratio, on a [`Chart`]'s frame.

use super::*;

/// Particle scatter coloured by a scalar, with a colour bar and equal
/// aspect ratio (SPH snapshots in the x-z plane), plus overlay curves.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldPlot {
    /// Frame, axes and overlay curves (always equal aspect).
    chart: Chart,
    /// Particles as (x, z, value, radius).
    pts: Vec<(f64, f64, f64, u32)>,
    /// Particles of one colour, drawn beneath `pts`, as (x, z, colour, radius).
    solid: Vec<(f64, f64, [u8; 3], u32)>,
    /// Fixed colour range, or `None` for the finite data extent.
    vrange: Option<(f64, f64)>,
    /// Colour bar title.
    cb_label: String,
}

impl FieldPlot {
    /// Creates an empty 900x600 field plot.
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Self {
        FieldPlot {
            chart: Chart::new(title, x_label, y_label).equal_aspect(true),
            pts: Vec::new(),
            solid: Vec::new(),
            vrange: None,
            cb_label: String::new(),
        }
    }

    /// Appends particles at (`x[i]`, `z[i]`) coloured by `value[i]`, drawn
    /// as discs of `radius` pixels (0 = single pixel). Uses the shortest of
    /// the three slices; particles with a non-finite coordinate or value are
    /// skipped when drawing.
    pub fn points(&mut self, x: &[f64], z: &[f64], value: &[f64], radius: u32) {
        let it = x.iter().zip(z).zip(value);
        self.pts.extend(it.map(|((&x, &z), &v)| (x, z, v, radius)));
    }

    /// Appends particles at (`x[i]`, `z[i]`) drawn in one `color` (e.g. the
    /// walls), beneath the coloured ones, as discs of `radius` pixels. They
    /// count for the plotted extent but not for the colour range.
    pub fn solid_points(&mut self, x: &[f64], z: &[f64], color: [u8; 3], radius: u32) {
        let it = x.iter().zip(z);
        self.solid.extend(it.map(|(&x, &z)| (x, z, color, radius)));
    }

    /// Fixes the colour-bar range (values outside are clamped in colour).
    pub fn value_range(mut self, lo: f64, hi: f64) -> Self {
        self.vrange = Some((lo, hi));
        self
    }

    /// Sets the colour-bar title (drawn rotated right of the bar).
    pub fn colorbar_label(mut self, s: &str) -> Self {
        self.cb_label = s.to_string();
        self
    }

    /// Sets the image size in pixels.
    pub fn size(mut self, w: u32, h: u32) -> Self {
        self.chart = self.chart.size(w, h);
        self
    }

    /// Image dimensions actually used (each at least 1).
    pub fn dims(&self) -> (u32, u32) {
        self.chart.dims()
    }

    /// Colour range actually used: the fixed range if valid, else the
    /// finite value extent (widened if degenerate), else `(0, 1)`.
    pub fn color_range(&self) -> (f64, f64) {
        let auto = || {
            let vals = self
                .pts
                .iter()
                .filter(|p| p.0.is_finite() && p.1.is_finite());
            let vals = vals
                .map(|p| p.2)
                .filter(|v| v.is_finite() && v.abs() < 1e300);
            let (lo, hi) = vals.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
            if lo <= hi {
                (lo, hi)
            } else {
                (0.0, 1.0)
            }
        };
        let (lo, hi) = match self.vrange {
            Some((a, b)) if a.is_finite() && b.is_finite() => (a.min(b), a.max(b)),
            _ => auto(),
        };
        if hi > lo {
            (lo, hi)
        } else {
            let d = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
            (lo - d, hi + d)
        }
    }

    /// Colour-bar ticks, their labels, the widest label width and the
    /// right margin the colour bar needs.
    fn colorbar_layout(&self) -> (Vec<f64>, Vec<String>, i64, i64) {
        let s = scale_for(self.dims());
        let (vlo, vhi) = self.color_range();
        let ticks = nice_ticks(vlo, vhi, 7);
        let labels = format_ticks(&ticks, false);
        let lab_w = labels.iter().map(|t| text_w(t, s)).max().unwrap_or(0);
        let title = if self.cb_label.is_empty() {
            0
        } else {
            10 + 7 * s
        };
        let extra = 16 + 10 * s + TICK + 8 + lab_w + title;
        (ticks, labels, lab_w, extra)
    }

    /// Renders to a row-major RGB buffer of `dims().0 * dims().1 * 3` bytes.
    #[cfg(test)]
    pub fn render(&self) -> Vec<u8> {
        self.draw().buf
    }

    /// Writes the figure as a PNG file at `path` and as SVG beside it.
    pub fn save(&self, path: &Path) -> std::io::Result<()> {
        save_both(&self.draw(), path)
    }

    /// Draws the figure (raster and SVG at once).
    fn draw(&self) -> Canvas {
        let s = scale_for(self.dims());
        let (vlo, vhi) = self.color_range();
        let (bar_ticks, bar_labels, lab_w, extra) = self.colorbar_layout();
        let bar_w = 10 * s;
        let xz: Vec<(f64, f64)> = (self.pts.iter().map(|p| (p.0, p.1)))
            .chain(self.solid.iter().map(|p| (p.0, p.1)))
            .collect();
        let (mut c, l) = self.chart.frame(&xz, extra);
        c.clip = (l.x0, l.y0, l.x1, l.y1);
        for &(x, z, col, r) in &self.solid {
            if let Some((px, py)) = l.px(x, z) {
                c.disk(px.round() as i64, py.round() as i64, r as i64, col);
            }
        }
        for &(x, z, v, r) in &self.pts {
            if let (Some((px, py)), true) = (l.px(x, z), v.is_finite()) {
                let col = colormap_viridis((v - vlo) / (vhi - vlo));
                c.disk(px.round() as i64, py.round() as i64, r as i64, col);
            }
        }
        self.chart.finish(&mut c, &l);
        // Colour bar.
        let (bx0, bx1) = (l.x1 + 16, l.x1 + 16 + bar_w);
        for y in l.y0..=l.y1 {
            let t = (l.y1 - y) as f64 / (l.y1 - l.y0).max(1) as f64;
            c.fill(bx0, y, bx1, y, colormap_viridis(t));
        }
        c.rect(bx0, l.y0, bx1, l.y1, BLACK);
        for (v, lab) in bar_ticks.iter().zip(&bar_labels) {
            let f = (v - vlo) / (vhi - vlo);
            let y = (l.y1 as f64 - f * (l.y1 - l.y0) as f64).round() as i64;
            c.fill(bx1, y, bx1 + TICK, y, BLACK);
            c.text(bx1 + TICK + 8, y - 7 * s / 2, lab, s, BLACK);
        }
        let lx = bx1 + TICK + 8 + lab_w + 10;
        let yc = (l.y0 + l.y1) / 2 + text_w(&self.cb_label, s) / 2;
        c.text_up(lx, yc, &self.cb_label, s, BLACK);
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::tests::px;

    #[test]
    fn field_plot_colours_points() {
        let mut fp = FieldPlot::new("field", "x [m]", "z [m]").colorbar_label("p [Pa]");
        fp.points(&[0.0, 1.0], &[0.0, 0.5], &[0.0, 10.0], 5);
        let buf = fp.render();
        let xz = [(0.0, 0.0), (1.0, 0.5)];
        let l2 = Layout::new(&fp.chart, &xz, fp.colorbar_layout().3);
        let (x, y) = l2.px(1.0, 0.5).unwrap();
        assert_eq!(
            px(&buf, 900, x.round() as i64, y.round() as i64),
            colormap_viridis(1.0)
        );
        let (x, y) = l2.px(0.0, 0.0).unwrap();
        assert_eq!(
            px(&buf, 900, x.round() as i64, y.round() as i64),
            colormap_viridis(0.0)
        );
        // Equal aspect: same data units per pixel on both axes.
        let ux = (l2.xa.hi - l2.xa.lo) / (l2.x1 - l2.x0) as f64;
        let uy = (l2.ya.hi - l2.ya.lo) / (l2.y1 - l2.y0) as f64;
        assert!((ux - uy).abs() < 1e-12 * ux.max(uy));
    }

    #[test]
    fn field_plot_draws_solid_points_beneath() {
        let grey = [96, 96, 96];
        let mut fp = FieldPlot::new("walls", "x", "z");
        fp.solid_points(&[-1.0, 0.0], &[-1.0, 0.0], grey, 3);
        fp.points(&[0.0, 1.0], &[0.0, 0.5], &[0.0, 10.0], 3);
        let buf = fp.render();
        let xz = [(0.0, 0.0), (1.0, 0.5), (-1.0, -1.0), (0.0, 0.0)];
        let l = Layout::new(&fp.chart, &xz, fp.colorbar_layout().3);
        let at = |x: f64, z: f64| {
            let (x, y) = l.px(x, z).unwrap();
            px(&buf, 900, x.round() as i64, y.round() as i64)
        };
        // The solid point widens the extent and is drawn in its colour ...
        assert_eq!(at(-1.0, -1.0), grey);
        // ... beneath a coloured point at the same place; the colour range
        // is the coloured points' only.
        assert_eq!(at(0.0, 0.0), colormap_viridis(0.0));
        assert_eq!(at(1.0, 0.5), colormap_viridis(1.0));
    }
}
