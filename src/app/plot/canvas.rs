//! Bounds-checked RGB raster with lines, discs, rectangles and bitmap text,
//! which records the same drawing as SVG elements (for figures that go into
//! reports): rectangles, circles, lines (with their dashes) and text in a
//! monospace font sized to the bitmap font's cell, clipped as the raster is.

use super::font5x7;
use super::WHITE;

/// Width in pixels of `s` drawn at font scale `k`.
pub(super) fn text_w(s: &str, k: i64) -> i64 {
    let n = s.chars().count() as i64;
    if n == 0 {
        0
    } else {
        (n * font5x7::ADVANCE as i64 - 1) * k
    }
}

/// RGB raster with a clip rectangle; all drawing is bounds-checked.
pub(super) struct Canvas {
    /// Width in pixels.
    pub(super) w: i64,
    /// Height in pixels.
    pub(super) h: i64,
    /// Row-major RGB bytes.
    pub(super) buf: Vec<u8>,
    /// Inclusive clip rectangle (x0, y0, x1, y1).
    pub(super) clip: (i64, i64, i64, i64),
    /// The SVG elements drawn so far.
    svg: String,
    /// The clip rectangles the SVG elements refer to (`clip{k}`).
    clips: Vec<(i64, i64, i64, i64)>,
}

/// `rgb(r,g,b)` of a colour.
fn rgb(c: [u8; 3]) -> String {
    format!("rgb({},{},{})", c[0], c[1], c[2])
}

/// Text escaped for XML.
fn xml_text(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

impl Canvas {
    pub(super) fn new(w: i64, h: i64) -> Canvas {
        let buf = vec![255u8; (w * h * 3) as usize];
        Canvas {
            w,
            h,
            buf,
            clip: (0, 0, w - 1, h - 1),
            svg: String::new(),
            clips: Vec::new(),
        }
    }

    /// Appends an SVG element (`<tag attrs/>` or, with `text`, an element
    /// with content), clipped like the raster if a clip is set.
    fn emit(&mut self, tag: &str, attrs: &str, text: Option<&str>) {
        use std::fmt::Write;
        let clip = if self.clip == (0, 0, self.w - 1, self.h - 1) {
            String::new()
        } else {
            let k = match self.clips.iter().position(|c| *c == self.clip) {
                Some(k) => k,
                None => {
                    self.clips.push(self.clip);
                    self.clips.len() - 1
                }
            };
            format!(" clip-path=\"url(#clip{k})\"")
        };
        let _ = match text {
            Some(t) => writeln!(self.svg, "<{tag} {attrs}{clip}>{}</{tag}>", xml_text(t)),
            None => writeln!(self.svg, "<{tag} {attrs}{clip}/>"),
        };
    }

    /// The drawing as an SVG document of the raster's size.
    pub(super) fn to_svg(&self) -> String {
        let mut defs = String::new();
        for (k, &(x0, y0, x1, y1)) in self.clips.iter().enumerate() {
            defs.push_str(&format!(
                "<clipPath id=\"clip{k}\"><rect x=\"{x0}\" y=\"{y0}\" width=\"{}\" height=\"{}\"/></clipPath>\n",
                x1 - x0 + 1,
                y1 - y0 + 1
            ));
        }
        format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\">\n<defs>\n{defs}</defs>\n<rect width=\"{w}\" height=\"{h}\" fill=\"white\"/>\n{}</svg>\n",
            self.svg,
            w = self.w,
            h = self.h
        )
    }

    pub(super) fn set(&mut self, x: i64, y: i64, c: [u8; 3]) {
        let (x0, y0, x1, y1) = self.clip;
        if x >= x0.max(0) && x <= x1.min(self.w - 1) && y >= y0.max(0) && y <= y1.min(self.h - 1) {
            let i = ((y * self.w + x) * 3) as usize;
            self.buf[i..i + 3].copy_from_slice(&c);
        }
    }

    pub(super) fn get(&self, x: i64, y: i64) -> [u8; 3] {
        if x < 0 || y < 0 || x >= self.w || y >= self.h {
            return WHITE;
        }
        let i = ((y * self.w + x) * 3) as usize;
        [self.buf[i], self.buf[i + 1], self.buf[i + 2]]
    }

    /// Fills the inclusive rectangle spanned by two corners.
    pub(super) fn fill(&mut self, xa: i64, ya: i64, xb: i64, yb: i64, c: [u8; 3]) {
        self.emit(
            "rect",
            &format!(
                "x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{}\"",
                xa.min(xb),
                ya.min(yb),
                (xb - xa).abs() + 1,
                (yb - ya).abs() + 1,
                rgb(c)
            ),
            None,
        );
        let (x0, x1) = (xa.min(xb).max(-1), xa.max(xb).min(self.w));
        let (y0, y1) = (ya.min(yb).max(-1), ya.max(yb).min(self.h));
        for y in y0..=y1 {
            for x in x0..=x1 {
                self.set(x, y, c);
            }
        }
    }

    /// One-pixel rectangle outline.
    pub(super) fn rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, c: [u8; 3]) {
        self.fill(x0, y0, x1, y0, c);
        self.fill(x0, y1, x1, y1, c);
        self.fill(x0, y0, x0, y1, c);
        self.fill(x1, y0, x1, y1, c);
    }

    pub(super) fn disk(&mut self, cx: i64, cy: i64, r: i64, c: [u8; 3]) {
        self.emit(
            "circle",
            &format!(
                "cx=\"{}\" cy=\"{}\" r=\"{}\" fill=\"{}\"",
                cx as f64 + 0.5,
                cy as f64 + 0.5,
                r as f64 + 0.5,
                rgb(c)
            ),
            None,
        );
        for dy in -r..=r {
            for dx in -r..=r {
                if dx * dx + dy * dy <= r * r + r {
                    self.set(cx + dx, cy + dy, c);
                }
            }
        }
    }

    /// Round brush of diameter `w` pixels centred on (x, y) (raster only:
    /// the SVG line is one element).
    fn brush(&mut self, x: i64, y: i64, w: u32, c: [u8; 3]) {
        let w = w.max(1) as i64;
        let off = (w - 1) as f64 / 2.0;
        let r2 = (w * w) as f64 / 4.0 + 0.5;
        for j in 0..w {
            for i in 0..w {
                let (dx, dy) = (i as f64 - off, j as f64 - off);
                if dx * dx + dy * dy <= r2 {
                    self.set(x + i - (w - 1) / 2, y + j - (w - 1) / 2, c);
                }
            }
        }
    }

    /// Bresenham line of width `w`, clipped to the clip rectangle first.
    /// `dash` = (on, off) lengths in pixels; `phase` carries the dash
    /// position between consecutive segments.
    pub(super) fn line(
        &mut self,
        a: (f64, f64),
        b: (f64, f64),
        w: u32,
        c: [u8; 3],
        dash: Option<(u32, u32)>,
        phase: &mut u32,
    ) {
        let m = w as f64 + 1.0;
        let (x0, y0, x1, y1) = self.clip;
        let rect = (x0 as f64 - m, y0 as f64 - m, x1 as f64 + m, y1 as f64 + m);
        let Some((a, b)) = clip_segment(a, b, rect) else {
            return;
        };
        let dasharray = match dash {
            Some((on, off)) => format!(
                " stroke-dasharray=\"{on} {off}\" stroke-dashoffset=\"{}\"",
                *phase % (on + off)
            ),
            None => String::new(),
        };
        self.emit(
            "line",
            &format!(
                "x1=\"{:.1}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"{}\" stroke-width=\"{w}\" stroke-linecap=\"round\"{dasharray}",
                a.0 + 0.5,
                a.1 + 0.5,
                b.0 + 0.5,
                b.1 + 0.5,
                rgb(c)
            ),
            None,
        );
        let (mut x, mut y) = (a.0.round() as i64, a.1.round() as i64);
        let (xe, ye) = (b.0.round() as i64, b.1.round() as i64);
        let (dx, dy) = ((xe - x).abs(), -(ye - y).abs());
        let (sx, sy) = (if x < xe { 1 } else { -1 }, if y < ye { 1 } else { -1 });
        let mut err = dx + dy;
        loop {
            let on = match dash {
                Some((on, off)) => *phase % (on + off) < on,
                None => true,
            };
            if on {
                self.brush(x, y, w, c);
            }
            if x == xe && y == ye {
                break;
            }
            *phase = phase.wrapping_add(1);
            let e2 = 2 * err;
            if e2 >= dy {
                err += dy;
                x += sx;
            }
            if e2 <= dx {
                err += dx;
                y += sy;
            }
        }
    }

    /// Draws `s` with its top-left corner at (x, y), font scale `k`.
    pub(super) fn text(&mut self, x: i64, y: i64, s: &str, k: i64, c: [u8; 3]) {
        self.svg_text(&format!("translate({x},{y})"), s, k, c);
        self.glyphs(s, k, c, |gx, gy| (x + gx, y + gy));
    }

    /// The SVG text element of [`Self::text`] and [`Self::text_up`]: a
    /// monospace font whose advance (0.6 em) is the bitmap font's, on the
    /// baseline 7 font pixels below the top, in the frame `transform`.
    fn svg_text(&mut self, transform: &str, s: &str, k: i64, c: [u8; 3]) {
        if s.is_empty() {
            return;
        }
        let em = font5x7::ADVANCE as f64 * k as f64 / 0.6;
        self.emit(
            "text",
            &format!(
                "transform=\"{transform}\" y=\"{}\" font-family=\"DejaVu Sans Mono, Menlo, Consolas, monospace\" font-size=\"{em:.1}\" fill=\"{}\" xml:space=\"preserve\"",
                7 * k,
                rgb(c)
            ),
            Some(s),
        );
    }

    /// Draws `s` rotated 90° anticlockwise (reading upwards), starting at
    /// (x, y) = bottom-left corner of the rotated text.
    pub(super) fn text_up(&mut self, x: i64, y: i64, s: &str, k: i64, c: [u8; 3]) {
        self.svg_text(&format!("translate({x},{y}) rotate(-90)"), s, k, c);
        self.glyphs(s, k, c, |gx, gy| (x + gy, y - gx));
    }

    /// Rasterises glyphs; `map` turns (along, down) text pixels into canvas
    /// coordinates.
    pub(super) fn glyphs(
        &mut self,
        s: &str,
        k: i64,
        c: [u8; 3],
        map: impl Fn(i64, i64) -> (i64, i64),
    ) {
        let adv = font5x7::ADVANCE as i64 * k;
        for (n, ch) in s.chars().enumerate() {
            let drop = font5x7::descent(ch) as i64;
            for (row, bits) in font5x7::glyph(ch).iter().enumerate() {
                let row = row as i64 + drop;
                for col in 0..font5x7::GLYPH_W as i64 {
                    if bits >> (4 - col) & 1 == 0 {
                        continue;
                    }
                    for j in 0..k {
                        for i in 0..k {
                            let (px, py) = map(n as i64 * adv + col * k + i, row * k + j);
                            self.set(px, py, c);
                        }
                    }
                }
            }
        }
    }
}

/// Liang-Barsky clipping of segment a-b to `(xmin, ymin, xmax, ymax)`.
pub(super) fn clip_segment(
    a: (f64, f64),
    b: (f64, f64),
    (xmin, ymin, xmax, ymax): (f64, f64, f64, f64),
) -> Option<((f64, f64), (f64, f64))> {
    if ![a.0, a.1, b.0, b.1].iter().all(|v| v.is_finite()) {
        return None;
    }
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - xmin),
        (dx, xmax - a.0),
        (-dy, a.1 - ymin),
        (dy, ymax - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
            if t0 > t1 {
                return None;
            }
        }
    }
    Some((
        (a.0 + t0 * dx, a.1 + t0 * dy),
        (a.0 + t1 * dx, a.1 + t1 * dy),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    const RED: [u8; 3] = [255, 0, 0];

    #[test]
    fn segment_clipping() {
        let r = clip_segment((-10.0, 5.0), (20.0, 5.0), (0.0, 0.0, 10.0, 10.0));
        assert_eq!(r, Some(((0.0, 5.0), (10.0, 5.0))));
        let outside = clip_segment((-1.0, -1.0), (-2.0, 5.0), (0.0, 0.0, 10.0, 10.0));
        assert_eq!(outside, None);
        let nan = clip_segment((f64::NAN, 0.0), (1.0, 1.0), (0.0, 0.0, 10.0, 10.0));
        assert_eq!(nan, None);
    }

    #[test]
    fn drawing_respects_clip_and_bounds() {
        let mut c = Canvas::new(20, 10);
        c.clip = (0, 0, 9, 9);
        c.line((-100.0, 5.0), (1e9, 5.0), 1, RED, None, &mut 0);
        assert_eq!(c.get(0, 5), RED);
        assert_eq!(c.get(9, 5), RED);
        assert_eq!(c.get(10, 5), WHITE);
        c.disk(-5, -5, 3, RED);
        c.fill(-100, -100, 100, 100, RED);
        assert_eq!(c.get(15, 0), WHITE);
        assert_eq!(c.buf.len(), 20 * 10 * 3);
    }

    #[test]
    fn dashed_line_has_gaps() {
        let mut c = Canvas::new(100, 3);
        c.line((0.0, 1.0), (99.0, 1.0), 1, RED, Some((5, 5)), &mut 0);
        let on: Vec<bool> = (0..100).map(|x| c.get(x, 1) == RED).collect();
        assert!(on[0..5].iter().all(|&b| b) && on[5..10].iter().all(|&b| !b));
        assert_eq!(on.iter().filter(|&&b| b).count(), 50);
    }

    #[test]
    fn text_metrics_and_descenders() {
        assert_eq!(text_w("", 2), 0);
        assert_eq!(text_w("ab", 1), 11);
        let mut c = Canvas::new(40, 20);
        c.text(0, 0, "-", 1, RED);
        assert_eq!(c.get(0, 3), RED);
        assert_eq!(c.get(4, 3), RED);
        assert_eq!(c.get(0, 2), WHITE);
        // 'p' is drawn two rows lower: its stem reaches row 8.
        c.text(10, 0, "p", 1, RED);
        assert_eq!(c.get(10, 8), RED);
        assert_eq!(c.get(10, 0), WHITE);
        // Upward text: '-' becomes a vertical bar at column x + 3.
        c.text_up(30, 15, "-", 1, RED);
        assert_eq!(c.get(33, 15), RED);
        assert_eq!(c.get(33, 11), RED);
    }
}
