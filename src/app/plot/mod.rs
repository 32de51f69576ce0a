//! Small chart renderer producing PNG images and the same drawing as SVG.
//!
//! * [`Chart`](crate::plot::Chart): line / marker charts with linear
//!   or logarithmic axes, "nice" 1-2-5 ticks (decades on log axes), grid,
//!   legend and titles.
//! * [`FieldPlot`](crate::plot::FieldPlot): particle scatter coloured by
//!   a scalar with a colour bar and equal aspect ratio, for SPH snapshots,
//!   with optional overlay curves.
//!
//! Text uses the embedded 5x7 bitmap font of
//! [`font5x7`](crate::plot::font5x7), drawn at an integer scale (2x at the
//! default 900x600 size). Non-finite data points, and non-positive ones on
//! log axes, are skipped; rendering never panics.

mod axes;
mod canvas;
/// Embedded 5x7 bitmap font used by the chart renderer.
pub mod font5x7;
/// The particle figure of a run (pressure over walls and buffers).
pub mod particle_figure;
/// PNG output for 8-bit RGB images (the `png` crate).
pub mod png;
mod ticks;

mod field;
pub use field::FieldPlot;

pub use ticks::{format_ticks, nice_ticks};

use axes::{draw_legend, draw_series, scale_for, Layout};
use canvas::{text_w, Canvas};
use std::path::Path;

/// Eight distinct series colours (Tableau-10 style).
pub const PALETTE: [[u8; 3]; 8] = [
    [31, 119, 180],
    [255, 127, 14],
    [44, 160, 44],
    [214, 39, 40],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [23, 190, 207],
];

const WHITE: [u8; 3] = [255, 255, 255];
const BLACK: [u8; 3] = [0, 0, 0];
const GRID: [u8; 3] = [228, 228, 228];
/// Length of major tick marks in pixels (minor ticks are half as long).
const TICK: i64 = 6;
/// Outer padding in pixels.
const PAD: i64 = 10;

/// Viridis colour map (piecewise-linear through 9 anchors); `t` is clamped
/// to `[0, 1]` and NaN maps to the low end.
pub fn colormap_viridis(t: f64) -> [u8; 3] {
    const C: [[f64; 3]; 9] = [
        [68.0, 1.0, 84.0],
        [71.0, 44.0, 122.0],
        [59.0, 81.0, 139.0],
        [44.0, 113.0, 142.0],
        [33.0, 144.0, 141.0],
        [39.0, 173.0, 129.0],
        [92.0, 200.0, 99.0],
        [170.0, 220.0, 50.0],
        [253.0, 231.0, 37.0],
    ];
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) } * 8.0;
    let i = (t.floor() as usize).min(7);
    let f = t - i as f64;
    let mut out = [0u8; 3];
    for (k, o) in out.iter_mut().enumerate() {
        *o = (C[i][k] + (C[i + 1][k] - C[i][k]) * f).round() as u8;
    }
    out
}

/// How a [`Series`] is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// Solid polyline of the given width in pixels.
    Line {
        /// Line width in pixels.
        width: u32,
    },
    /// Dashed polyline of the given width in pixels.
    Dashed {
        /// Line width in pixels.
        width: u32,
    },
    /// Filled circular markers only.
    Markers {
        /// Marker radius in pixels.
        radius: u32,
    },
    /// Solid polyline with a filled circular marker at every point.
    LineMarkers {
        /// Line width in pixels.
        width: u32,
        /// Marker radius in pixels.
        radius: u32,
    },
}

impl Style {
    /// Line width and dashed flag, if the style draws a line.
    fn line(&self) -> Option<(u32, bool)> {
        match *self {
            Style::Line { width } | Style::LineMarkers { width, .. } => Some((width, false)),
            Style::Dashed { width } => Some((width, true)),
            Style::Markers { .. } => None,
        }
    }

    /// Marker radius, if the style draws markers.
    fn marker(&self) -> Option<u32> {
        match *self {
            Style::Markers { radius } | Style::LineMarkers { radius, .. } => Some(radius),
            _ => None,
        }
    }
}

/// One data series of a [`Chart`] (or an overlay curve of a [`FieldPlot`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text; series with an empty label are left out of the legend.
    pub label: String,
    /// Abscissae; only the first `min(x.len(), y.len())` points are used.
    pub x: Vec<f64>,
    /// Ordinates.
    pub y: Vec<f64>,
    /// RGB colour.
    pub color: [u8; 3],
    /// Drawing style.
    pub style: Style,
    /// Optional text drawn next to each point (index-matched; may be empty
    /// or shorter than the data).
    pub point_labels: Vec<String>,
}

impl Series {
    /// Creates a series without point labels.
    pub fn new(label: &str, x: Vec<f64>, y: Vec<f64>, color: [u8; 3], style: Style) -> Series {
        Series {
            label: label.to_string(),
            x,
            y,
            color,
            style,
            point_labels: Vec::new(),
        }
    }

    /// Sets the per-point labels.
    pub fn with_point_labels(mut self, labels: Vec<String>) -> Series {
        self.point_labels = labels;
        self
    }
}

/// A 2-D chart with any number of series, rendered to an RGB image.
#[derive(Debug, Clone, PartialEq)]
pub struct Chart {
    /// Title drawn centred above the plot area (may be empty).
    pub title: String,
    /// Horizontal axis title (may be empty).
    pub x_label: String,
    /// Vertical axis title, drawn rotated (may be empty).
    pub y_label: String,
    /// Image width in pixels (values below 1 are treated as 1).
    pub width: u32,
    /// Image height in pixels (values below 1 are treated as 1).
    pub height: u32,
    /// Logarithmic (base 10) x axis.
    pub log_x: bool,
    /// Logarithmic (base 10) y axis.
    pub log_y: bool,
    /// Data series, drawn in order.
    pub series: Vec<Series>,
    /// Fixed x range; `None` means automatic (data extent padded by 5 %).
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range; `None` means automatic (data extent padded by 5 %).
    pub y_range: Option<(f64, f64)>,
    /// Same data units per pixel on both axes (ranges are widened to fit).
    pub equal_aspect: bool,
}

impl Chart {
    /// Creates an empty 900x600 chart with linear axes and automatic ranges.
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Chart {
        Chart {
            title: title.to_string(),
            x_label: x_label.to_string(),
            y_label: y_label.to_string(),
            width: 900,
            height: 600,
            log_x: false,
            log_y: false,
            series: Vec::new(),
            x_range: None,
            y_range: None,
            equal_aspect: false,
        }
    }

    /// Sets the image size in pixels.
    pub fn size(mut self, w: u32, h: u32) -> Chart {
        self.width = w;
        self.height = h;
        self
    }

    /// Switches the x axis to log scale.
    pub fn log_x(mut self, on: bool) -> Chart {
        self.log_x = on;
        self
    }

    /// Switches the y axis to log scale.
    pub fn log_y(mut self, on: bool) -> Chart {
        self.log_y = on;
        self
    }

    /// Fixes the x range (order of `lo`/`hi` does not matter). Invalid
    /// ranges (non-finite, or non-positive on a log axis) fall back to auto.
    pub fn x_range(mut self, lo: f64, hi: f64) -> Chart {
        self.x_range = Some((lo, hi));
        self
    }

    /// Fixes the y range; see [`Chart::x_range`].
    pub fn y_range(mut self, lo: f64, hi: f64) -> Chart {
        self.y_range = Some((lo, hi));
        self
    }

    /// Enables equal data units per pixel on both axes.
    pub fn equal_aspect(mut self, on: bool) -> Chart {
        self.equal_aspect = on;
        self
    }

    /// Appends a series.
    pub fn add(&mut self, s: Series) {
        self.series.push(s);
    }

    /// Image dimensions actually used (each at least 1).
    pub fn dims(&self) -> (u32, u32) {
        (self.width.max(1), self.height.max(1))
    }

    /// Renders to a row-major RGB buffer of `dims().0 * dims().1 * 3` bytes.
    pub fn render(&self) -> Vec<u8> {
        self.draw().buf
    }

    /// Draws the chart (raster and SVG at once).
    fn draw(&self) -> Canvas {
        let (mut c, l) = self.frame(&[], 0);
        self.finish(&mut c, &l);
        c
    }

    /// Writes the chart as a PNG file at `path` and as SVG beside it (the
    /// same name with `.svg`), for reports.
    pub fn save(&self, path: &Path) -> std::io::Result<()> {
        save_both(&self.draw(), path)
    }

    /// Computes the layout (ranges also covering `extra` points) leaving
    /// `right_extra` pixels on the right, and draws background and grid.
    fn frame(&self, extra: &[(f64, f64)], right_extra: i64) -> (Canvas, Layout) {
        let (w, h) = self.dims();
        let mut c = Canvas::new(w as i64, h as i64);
        let l = Layout::new(self, extra, right_extra);
        for &(p, _) in &l.xt {
            c.fill(p, l.y0, p, l.y1, GRID);
        }
        for &(p, _) in &l.yt {
            c.fill(l.x0, p, l.x1, p, GRID);
        }
        (c, l)
    }

    /// Draws series, axes, titles and legend on top of a [`Chart::frame`].
    fn finish(&self, c: &mut Canvas, l: &Layout) {
        let s = l.s;
        c.clip = (l.x0, l.y0, l.x1, l.y1);
        for ser in &self.series {
            draw_series(c, l, ser);
        }
        c.clip = (0, 0, c.w - 1, c.h - 1);
        // Frame, ticks and tick labels.
        let ch = 7 * s;
        c.rect(l.x0, l.y0, l.x1, l.y1, BLACK);
        for &(p, ref lab) in &l.xt {
            c.fill(p, l.y1, p, l.y1 + TICK, BLACK);
            c.text(p - text_w(lab, s) / 2, l.y1 + TICK + 4, lab, s, BLACK);
        }
        for &p in &l.xminor {
            c.fill(p, l.y1, p, l.y1 + TICK / 2, BLACK);
        }
        for &(p, ref lab) in &l.yt {
            c.fill(l.x0 - TICK, p, l.x0, p, BLACK);
            c.text(l.x0 - TICK - 6 - text_w(lab, s), p - ch / 2, lab, s, BLACK);
        }
        for &p in &l.yminor {
            c.fill(l.x0 - TICK / 2, p, l.x0, p, BLACK);
        }
        let xc = (l.x0 + l.x1) / 2;
        let (tx, ts) = title_place(&self.title, s, xc, c.w);
        c.text(tx, PAD, &self.title, ts, BLACK);
        let xl_y = l.y1 + TICK + 4 + ch + 8;
        c.text(
            xc - text_w(&self.x_label, s) / 2,
            xl_y,
            &self.x_label,
            s,
            BLACK,
        );
        let yc = (l.y0 + l.y1) / 2;
        c.text_up(
            PAD,
            yc + text_w(&self.y_label, s) / 2,
            &self.y_label,
            s,
            BLACK,
        );
        draw_legend(c, l, &self.series);
    }
}

/// Where the title goes and at which text scale: centred over the plot
/// box at scale `s + 1` if it fits the image's width, else at the largest
/// smaller scale that fits, shifted left or right as needed so that it stays
/// inside the image (`w` pixels wide) with a margin.
fn title_place(title: &str, s: i64, xc: i64, w: i64) -> (i64, i64) {
    let room = w - 2 * PAD;
    let ts = (1..=s + 1)
        .rev()
        .find(|&k| text_w(title, k) <= room)
        .unwrap_or(1);
    let tw = text_w(title, ts);
    ((xc - tw / 2).min(w - PAD - tw).max(PAD), ts)
}

/// Writes a drawing as PNG at `path` and as SVG at `path` with `.svg`.
fn save_both(c: &Canvas, path: &Path) -> std::io::Result<()> {
    png::write_rgb(path, c.w as u32, c.h as u32, &c.buf)?;
    std::fs::write(path.with_extension("svg"), c.to_svg())
}

#[cfg(test)]
mod tests {

    #[test]
    fn titles_stay_inside_the_image() {
        // Short: centred at the title scale.
        let (x, ts) = title_place("short", 2, 450, 900);
        assert_eq!((x, ts), (450 - text_w("short", 3) / 2, 3));
        // The nappe figure's title, centred right of the middle by the
        // y-axis labels: shifted left to end inside the image.
        let t = "Weir nappes at t = 3.01 s, H/dx=80 (paper Fig. 9)";
        let (x, ts) = title_place(t, 2, 472, 900);
        assert!(x >= PAD && x + text_w(t, ts) <= 900 - PAD, "{x} {ts}");
        // Too long at the title scale: a smaller one.
        let long = "x".repeat(70);
        let (x, ts) = title_place(&long, 2, 450, 900);
        assert!(ts < 3 && x >= PAD && x + text_w(&long, ts) <= 900 - PAD);
    }
    use super::*;

    fn be32(b: &[u8]) -> u32 {
        u32::from_be_bytes([b[0], b[1], b[2], b[3]])
    }

    /// The RGB pixel (x, y) of a rendered buffer of width `w`.
    pub(super) fn px(buf: &[u8], w: u32, x: i64, y: i64) -> [u8; 3] {
        let i = ((y * w as i64 + x) * 3) as usize;
        [buf[i], buf[i + 1], buf[i + 2]]
    }

    #[test]
    fn colormap_endpoints() {
        assert_eq!(colormap_viridis(-1.0), [68, 1, 84]);
        assert_eq!(colormap_viridis(0.5), [33, 144, 141]);
        assert_eq!(colormap_viridis(2.0), [253, 231, 37]);
        assert_eq!(colormap_viridis(f64::NAN), [68, 1, 84]);
    }

    #[test]
    fn chart_png_and_line_pixels() {
        let red = [255, 0, 0];
        let mut ch = Chart::new("Test chart", "x", "y")
            .x_range(0.0, 10.0)
            .y_range(0.0, 10.0);
        let diag = Series::new(
            "diag",
            vec![0.0, 10.0],
            vec![0.0, 10.0],
            red,
            Style::Line { width: 3 },
        );
        ch.add(diag);
        let (xs, ys) = (
            vec![1.0, 2.0, f64::NAN, 4.0],
            vec![8.0, 9.0, 1.0, f64::INFINITY],
        );
        ch.add(Series::new(
            "pts",
            xs,
            ys,
            PALETTE[0],
            Style::Markers { radius: 4 },
        ));
        let dir = std::env::temp_dir().join(format!("weirsph_plot_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("chart.png");
        ch.save(&path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        assert_eq!(&bytes[..8], &png::PNG_SIGNATURE);
        assert_eq!(&bytes[12..16], b"IHDR");
        assert_eq!((be32(&bytes[16..]), be32(&bytes[20..])), (900, 600));
        assert_eq!(&bytes[24..29], &[8, 2, 0, 0, 0]);
        // Pixels along the diagonal inside the plot box are red.
        let buf = ch.render();
        assert_eq!(buf.len(), 900 * 600 * 3);
        let l = Layout::new(&ch, &[], 0);
        for v in [2.5, 5.0, 7.5] {
            let (x, y) = l.px(v, v).unwrap();
            assert_eq!(
                px(&buf, 900, x.round() as i64, y.round() as i64),
                red,
                "at {v}"
            );
        }
        let (x, y) = l.px(1.0, 8.0).unwrap();
        assert_eq!(
            px(&buf, 900, x.round() as i64, y.round() as i64),
            PALETTE[0]
        );
        // Frame is black, background corner white.
        assert_eq!(px(&buf, 900, l.x0, (l.y0 + l.y1) / 2), BLACK);
        assert_eq!(px(&buf, 900, 899, 599), WHITE);
    }

    /// The SVG beside the PNG holds the same drawing: the title as
    /// escaped text, the series as lines clipped to the plot box, the
    /// markers as circles, and it is well-formed XML (checked with
    /// Python's parser where python3 is installed).
    #[test]
    fn chart_svg_beside_the_png() {
        let mut ch = Chart::new("h < 0.3 & Δx", "x", "y")
            .x_range(0.0, 10.0)
            .y_range(0.0, 10.0);
        ch.add(Series::new(
            "dashed",
            vec![0.0, 5.0, 20.0],
            vec![0.0, 5.0, 20.0],
            PALETTE[1],
            Style::Dashed { width: 2 },
        ));
        ch.add(Series::new(
            "pts",
            vec![1.0, 2.0],
            vec![8.0, 9.0],
            PALETTE[0],
            Style::Markers { radius: 4 },
        ));
        let dir = std::env::temp_dir().join(format!("weirsph_svg_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("chart.png");
        ch.save(&path).unwrap();
        let svg = std::fs::read_to_string(dir.join("chart.svg")).unwrap();
        assert!(std::fs::metadata(&path).unwrap().len() > 1000);
        assert!(svg
            .starts_with("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"900\" height=\"600\""));
        assert!(svg.ends_with("</svg>\n"));
        assert!(svg.contains(">h &lt; 0.3 &amp; Δx</text>"), "title");
        let dashed = svg
            .lines()
            .filter(|l| l.starts_with("<line") && l.contains("stroke-dasharray"));
        // The series' segments clipped to the plot box, the legend's sample not.
        let clipped = dashed
            .clone()
            .filter(|l| l.contains("clip-path=\"url(#clip0)\""));
        assert!(clipped.count() >= 2);
        assert_eq!(dashed.filter(|l| !l.contains("clip-path")).count(), 1);
        // Two markers plus their legend sample.
        let markers = svg
            .lines()
            .filter(|l| l.starts_with("<circle") && l.contains("r=\"4.5\""));
        assert!(markers.count() >= 2);
        let have_python = std::process::Command::new("python3")
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success());
        if have_python {
            let out = std::process::Command::new("python3")
                .args([
                    "-c",
                    "import sys, xml.etree.ElementTree as E; E.parse(sys.argv[1])",
                ])
                .arg(dir.join("chart.svg"))
                .output()
                .unwrap();
            assert!(
                out.status.success(),
                "{}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn degenerate_inputs_do_not_panic() {
        let mut ch = Chart::new("", "", "").log_x(true).log_y(true);
        ch.add(Series::new(
            "e",
            vec![],
            vec![],
            BLACK,
            Style::Line { width: 2 },
        ));
        ch.add(Series::new(
            "n",
            vec![-1.0, 0.0, f64::NAN],
            vec![1.0, 2.0, 3.0],
            BLACK,
            Style::Line { width: 1 },
        ));
        assert_eq!(ch.render().len(), 900 * 600 * 3);
        let mut one = Chart::new("one", "x", "y").size(50, 20);
        one.add(Series::new(
            "p",
            vec![1.0],
            vec![1.0],
            BLACK,
            Style::LineMarkers {
                width: 1,
                radius: 2,
            },
        ));
        assert_eq!(one.render().len(), 50 * 20 * 3);
        let zero = Chart::new("z", "x", "y")
            .size(0, 0)
            .x_range(5.0, 5.0)
            .y_range(f64::NAN, 1.0);
        assert_eq!(zero.render().len(), 3);
        let mut big = Chart::new("big", "x", "y").y_range(-1.0, 1.0);
        big.add(Series::new(
            "b",
            vec![0.0, 1.0, 2.0],
            vec![0.0, 1e250, -1e250],
            BLACK,
            Style::Dashed { width: 2 },
        ));
        assert_eq!(big.render().len(), 900 * 600 * 3);
        let mut fp = FieldPlot::new("f", "x", "z").value_range(1.0, 1.0);
        fp.points(&[0.0, f64::NAN], &[0.0, 1.0], &[1.0, 2.0], 3);
        assert_eq!(fp.render().len(), 900 * 600 * 3);
        assert_eq!(FieldPlot::new("", "", "").color_range(), (0.0, 1.0));
    }
}
