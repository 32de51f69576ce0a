//! Axis ranges, plot-box layout, series and legend drawing.

use super::canvas::{text_w, Canvas};
use super::ticks::{format_ticks, log_ticks, nice_ticks, pow10m};
use super::{Chart, Series, BLACK, GRID, PAD, TICK, WHITE};

/// Font scale for an image size: 2 at 900x600, at least 1.
pub(super) fn scale_for((w, h): (u32, u32)) -> i64 {
    ((w.min(h) as f64 / 300.0).round() as i64).clamp(1, 6)
}

/// One axis: range in transformed space (log10 for log axes).
#[derive(Debug, Clone, Copy)]
pub(super) struct Axis {
    /// Lower bound (transformed).
    pub(super) lo: f64,
    /// Upper bound (transformed).
    pub(super) hi: f64,
    /// Log10 axis.
    pub(super) log: bool,
}

impl Axis {
    /// Transformed coordinate of `v`, or `None` if it cannot be shown.
    fn t(&self, v: f64) -> Option<f64> {
        match (self.log, v.is_finite() && v.abs() < 1e300) {
            (_, false) => None,
            (true, _) if v <= 0.0 => None,
            (true, _) => Some(v.log10()),
            (false, _) => Some(v),
        }
    }

    /// Range from an explicit setting or from `vals` (transformed values).
    fn new(log: bool, fixed: Option<(f64, f64)>, vals: impl Iterator<Item = f64>) -> Axis {
        let mut a = Axis {
            lo: f64::INFINITY,
            hi: f64::NEG_INFINITY,
            log,
        };
        let fixed = fixed.and_then(|(p, q)| Some((a.t(p)?, a.t(q)?)));
        let fixed = fixed.map(|(p, q)| (p.min(q), p.max(q)));
        let padded = fixed.is_none();
        let (lo, hi) =
            fixed.unwrap_or_else(|| vals.fold((a.lo, a.hi), |(l, h), v| (l.min(v), h.max(v))));
        (a.lo, a.hi) = if lo <= hi { (lo, hi) } else { (0.0, 1.0) };
        let span = a.hi - a.lo;
        if span == 0.0 {
            let d = if log {
                0.5
            } else if a.lo == 0.0 {
                1.0
            } else {
                a.lo.abs() * 0.1
            };
            (a.lo, a.hi) = (a.lo - d, a.hi + d);
        } else if padded {
            (a.lo, a.hi) = (a.lo - 0.05 * span, a.hi + 0.05 * span);
        }
        a
    }

    /// Major ticks (transformed value, label) and minor transformed values.
    fn ticks(&self, max: usize) -> (Vec<(f64, String)>, Vec<f64>) {
        if !self.log {
            let t = nice_ticks(self.lo, self.hi, max);
            let labels = format_ticks(&t, false);
            return (t.into_iter().zip(labels).collect(), Vec::new());
        }
        let (vlo, vhi) = (10f64.powf(self.lo), 10f64.powf(self.hi));
        let t = log_ticks(vlo, vhi, max);
        let labels = format_ticks(&t, true);
        let decades: Vec<i32> = t.iter().map(|v| v.log10().round() as i32).collect();
        let is_dec = t
            .iter()
            .zip(&decades)
            .all(|(v, k)| (v.log10() - *k as f64).abs() < 1e-9);
        let sparse = is_dec && decades.windows(2).any(|w| w[1] - w[0] > 1);
        let mult: &[u32] = if sparse {
            &[1]
        } else {
            &[1, 2, 3, 4, 5, 6, 7, 8, 9]
        };
        let (k0, k1) = (self.lo.floor() as i32, self.hi.ceil() as i32);
        let minor = (k0..=k1)
            .flat_map(|k| mult.iter().map(move |&m| pow10m(m, k).log10()))
            .filter(|m| *m >= self.lo && *m <= self.hi)
            .filter(|m| t.iter().all(|v| (v.log10() - m).abs() > 1e-9))
            .collect();
        (t.iter().map(|v| v.log10()).zip(labels).collect(), minor)
    }
}

/// Pixel geometry of a rendered chart.
#[derive(Debug, Clone)]
pub(super) struct Layout {
    /// Plot box, inclusive pixel bounds (x0 < x1, y0 < y1).
    pub(super) x0: i64,
    /// Right edge of the plot box.
    pub(super) x1: i64,
    /// Top edge of the plot box.
    pub(super) y0: i64,
    /// Bottom edge of the plot box.
    pub(super) y1: i64,
    /// Horizontal axis.
    pub(super) xa: Axis,
    /// Vertical axis.
    pub(super) ya: Axis,
    /// Major ticks: pixel position and label.
    pub(super) xt: Vec<(i64, String)>,
    /// Major y ticks: pixel position and label.
    pub(super) yt: Vec<(i64, String)>,
    /// Minor tick pixel positions.
    pub(super) xminor: Vec<i64>,
    /// Minor y tick pixel positions.
    pub(super) yminor: Vec<i64>,
    /// Font scale.
    pub(super) s: i64,
}

impl Layout {
    /// Lays out `ch`, with ranges also covering `extra` points and
    /// `right_extra` pixels reserved right of the plot box.
    pub(super) fn new(ch: &Chart, extra: &[(f64, f64)], right_extra: i64) -> Layout {
        let (w, h) = ch.dims();
        let (w, h, s) = (w as i64, h as i64, scale_for((w, h)));
        let th = 7 * s;
        let mut xa = Axis {
            lo: 0.0,
            hi: 1.0,
            log: ch.log_x,
        };
        let mut ya = Axis {
            lo: 0.0,
            hi: 1.0,
            log: ch.log_y,
        };
        // Only points valid on *both* axes count towards the ranges.
        let pts = ch
            .series
            .iter()
            .flat_map(|s| s.x.iter().zip(&s.y).map(|(a, b)| (*a, *b)));
        let pts: Vec<(f64, f64)> = pts
            .chain(extra.iter().copied())
            .filter_map(|(x, y)| Some((xa.t(x)?, ya.t(y)?)))
            .collect();
        let xa0 = Axis::new(ch.log_x, ch.x_range, pts.iter().map(|p| p.0));
        let ya0 = Axis::new(ch.log_y, ch.y_range, pts.iter().map(|p| p.1));
        let title_h = if ch.title.is_empty() {
            0
        } else {
            7 * (s + 1) + PAD
        };
        let top = PAD + title_h + th / 2;
        let bottom = TICK + 4 + th + if ch.x_label.is_empty() { 0 } else { 8 + th } + PAD;
        let ylab = if ch.y_label.is_empty() { 0 } else { th + PAD };
        let right = 4 * 6 * s + right_extra;
        let mut left = PAD + ylab + text_w("0.000", s) + 6 + TICK;
        let (mut yt, mut ymin) = (Vec::new(), Vec::new());
        let (y0, y1) = (top, (h - 1 - bottom).max(top + 1));
        let ny = ((y1 - y0) / (th * 4)).clamp(2, 10) as usize;
        for _ in 0..3 {
            let (x0, x1) = (left, (w - 1 - right).max(left + 1));
            (xa, ya) = (xa0, ya0);
            if ch.equal_aspect {
                let u =
                    ((xa.hi - xa.lo) / (x1 - x0) as f64).max((ya.hi - ya.lo) / (y1 - y0) as f64);
                let grow = |a: &mut Axis, n: i64| {
                    let (c, half) = ((a.lo + a.hi) / 2.0, u * n as f64 / 2.0);
                    (a.lo, a.hi) = (c - half, c + half);
                };
                grow(&mut xa, x1 - x0);
                grow(&mut ya, y1 - y0);
            }
            (yt, ymin) = ya.ticks(ny);
            let lw = yt.iter().map(|t| text_w(&t.1, s)).max().unwrap_or(0);
            let new_left = PAD + ylab + lw + 6 + TICK;
            if new_left == left {
                break;
            }
            left = new_left;
        }
        let (x0, x1) = (left, (w - 1 - right).max(left + 1));
        let mut nx = ((x1 - x0) / (6 * s * 7)).clamp(2, 10) as usize;
        let (xt, xmin) = loop {
            let (t, m) = xa.ticks(nx);
            let lw = t
                .iter()
                .map(|t| text_w(&t.1, s) + 3 * 6 * s)
                .max()
                .unwrap_or(0);
            if nx <= 2 || lw * t.len() as i64 <= x1 - x0 {
                break (t, m);
            }
            nx -= 1;
        };
        let px = |a: &Axis, v: f64, p0: i64, p1: i64| {
            (p0 as f64 + (v - a.lo) / (a.hi - a.lo) * (p1 - p0) as f64).round() as i64
        };
        Layout {
            x0,
            x1,
            y0,
            y1,
            xa,
            ya,
            xt: xt
                .into_iter()
                .map(|(v, l)| (px(&xa, v, x0, x1), l))
                .collect(),
            yt: yt
                .into_iter()
                .map(|(v, l)| (px(&ya, v, y1, y0), l))
                .collect(),
            xminor: xmin.into_iter().map(|v| px(&xa, v, x0, x1)).collect(),
            yminor: ymin.into_iter().map(|v| px(&ya, v, y1, y0)).collect(),
            s,
        }
    }

    /// Pixel position (fractional) of a data point, if representable.
    pub(super) fn px(&self, x: f64, y: f64) -> Option<(f64, f64)> {
        let (tx, ty) = (self.xa.t(x)?, self.ya.t(y)?);
        let fx = (tx - self.xa.lo) / (self.xa.hi - self.xa.lo);
        let fy = (ty - self.ya.lo) / (self.ya.hi - self.ya.lo);
        let p = (
            self.x0 as f64 + fx * (self.x1 - self.x0) as f64,
            self.y1 as f64 - fy * (self.y1 - self.y0) as f64,
        );
        (p.0.is_finite() && p.1.is_finite()).then_some(p)
    }
}

/// Draws one series (lines broken at unplottable points, then markers and
/// point labels) with the canvas clip set to the plot box.
pub(super) fn draw_series(c: &mut Canvas, l: &Layout, s: &Series) {
    let pts: Vec<Option<(f64, f64)>> = s.x.iter().zip(&s.y).map(|(&x, &y)| l.px(x, y)).collect();
    if let Some((w, dashed)) = s.style.line() {
        let mut dash = 0u32;
        let pat = dashed.then_some((4 + 3 * w, 3 + 2 * w));
        for seg in pts.windows(2) {
            if let [Some(a), Some(b)] = seg {
                c.line(*a, *b, w, s.color, pat, &mut dash);
            }
        }
    }
    let r = s.style.marker();
    for (i, p) in pts.iter().enumerate() {
        let Some((x, y)) = *p else { continue };
        if x.abs() > 1e7 || y.abs() > 1e7 {
            continue;
        }
        let (x, y) = (x.round() as i64, y.round() as i64);
        if let Some(r) = r {
            c.disk(x, y, r as i64, s.color);
        }
        if let Some(text) = s.point_labels.get(i).filter(|t| !t.is_empty()) {
            // Above-right of the point, flipped to stay inside the plot box.
            let (off, tw, th) = (r.unwrap_or(0) as i64 + 3, text_w(text, l.s), 7 * l.s);
            let tx = if x + off + tw > l.x1 - 2 {
                x - off - tw
            } else {
                x + off
            };
            let ty = if y - off - th < l.y0 + 2 {
                y + off
            } else {
                y - off - th
            };
            c.text(tx, ty, text, l.s, BLACK);
        }
    }
}

/// Draws the legend box in the plot corner that hides the fewest data pixels.
pub(super) fn draw_legend(c: &mut Canvas, l: &Layout, series: &[Series]) {
    let items: Vec<&Series> = series.iter().filter(|s| !s.label.is_empty()).collect();
    if items.is_empty() {
        return;
    }
    let s = l.s;
    let (row, sample) = (7 * s + 8, 15 * s);
    let lw = items.iter().map(|i| text_w(&i.label, s)).max().unwrap_or(0);
    let (bw, bh) = (8 + sample + 8 + lw + 8, 6 + row * items.len() as i64);
    let (m, count) = (8, |c: &Canvas, x: i64, y: i64| {
        let mut n = 0;
        for yy in y..y + bh {
            for xx in x..x + bw {
                let p = c.get(xx, yy);
                n += usize::from(p != WHITE && p != GRID);
            }
        }
        n
    });
    let corners = [
        (l.x1 - m - bw, l.y0 + m),
        (l.x0 + m, l.y0 + m),
        (l.x1 - m - bw, l.y1 - m - bh),
        (l.x0 + m, l.y1 - m - bh),
    ];
    let &(x, y) = corners
        .iter()
        .min_by_key(|p| count(c, p.0, p.1))
        .unwrap_or(&corners[0]);
    c.fill(x, y, x + bw, y + bh, WHITE);
    c.rect(x, y, x + bw, y + bh, BLACK);
    for (k, it) in items.iter().enumerate() {
        let cy = y + 3 + row * k as i64 + row / 2;
        let (sx0, sx1) = (x + 8, x + 8 + sample);
        if let Some((w, dashed)) = it.style.line() {
            let pat = dashed.then_some((4 + 3 * w, 3 + 2 * w));
            let (a, b) = ((sx0 as f64, cy as f64), (sx1 as f64, cy as f64));
            c.line(a, b, w, it.color, pat, &mut 0);
        }
        if let Some(r) = it.style.marker() {
            c.disk((sx0 + sx1) / 2, cy, r as i64, it.color);
        }
        c.text(sx1 + 8, cy - 7 * s / 2, &it.label, s, BLACK);
    }
}
