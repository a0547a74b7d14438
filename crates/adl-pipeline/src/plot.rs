//! A tiny raster canvas for the figures the pipeline writes (heatmaps, top-down rollouts,
//! calibration and cost plots), encoded as PNG in memory. No fonts: labels live in the
//! accompanying CSV/JSON and in the figure's caption; plots carry axes, ticks and legends as
//! colour swatches only.

/// An RGB colour.
pub type Rgb = [u8; 3];

/// Some named colours used across figures.
pub mod colors {
    use super::Rgb;
    /// White background.
    pub const WHITE: Rgb = [255, 255, 255];
    /// Black, for axes and outlines.
    pub const BLACK: Rgb = [0, 0, 0];
    /// Light grey, for grids.
    pub const GREY: Rgb = [200, 200, 200];
    /// A palette of distinct series colours (Tableau 10).
    pub const SERIES: [Rgb; 10] = [
        [31, 119, 180],
        [255, 127, 14],
        [44, 160, 44],
        [214, 39, 40],
        [148, 103, 189],
        [140, 86, 75],
        [227, 119, 194],
        [127, 127, 127],
        [188, 189, 34],
        [23, 190, 207],
    ];
}

/// A width x height RGB image, origin at the top-left, y pointing down.
#[derive(Clone, Debug)]
pub struct Canvas {
    width: usize,
    height: usize,
    pixels: Vec<u8>,
}

impl Canvas {
    /// A canvas filled with `background`.
    pub fn new(width: usize, height: usize, background: Rgb) -> Self {
        let mut pixels = Vec::with_capacity(width * height * 3);
        for _ in 0..width * height {
            pixels.extend_from_slice(&background);
        }
        Self {
            width,
            height,
            pixels,
        }
    }

    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Colour of one pixel; `None` outside the canvas.
    pub fn pixel(&self, x: usize, y: usize) -> Option<Rgb> {
        (x < self.width && y < self.height).then(|| {
            let i = (y * self.width + x) * 3;
            [self.pixels[i], self.pixels[i + 1], self.pixels[i + 2]]
        })
    }

    /// Copy `other` onto this canvas with its top-left corner at `(x, y)` (clipped).
    pub fn blit(&mut self, other: &Canvas, x: i64, y: i64) {
        for oy in 0..other.height {
            for ox in 0..other.width {
                if let Some(c) = other.pixel(ox, oy) {
                    self.set(x + ox as i64, y + oy as i64, c);
                }
            }
        }
    }

    /// Set one pixel; coordinates outside the canvas are ignored.
    pub fn set(&mut self, x: i64, y: i64, color: Rgb) {
        if x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height {
            let i = (y as usize * self.width + x as usize) * 3;
            self.pixels[i..i + 3].copy_from_slice(&color);
        }
    }

    /// Fill the axis-aligned rectangle with corners (x0, y0) and (x1, y1), inclusive.
    pub fn fill_rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, color: Rgb) {
        let (xa, xb) = (x0.min(x1), x0.max(x1));
        let (ya, yb) = (y0.min(y1), y0.max(y1));
        for y in ya..=yb {
            for x in xa..=xb {
                self.set(x, y, color);
            }
        }
    }

    /// Outline of a rectangle, one pixel wide.
    pub fn rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, color: Rgb) {
        self.line(x0, y0, x1, y0, color);
        self.line(x1, y0, x1, y1, color);
        self.line(x1, y1, x0, y1, color);
        self.line(x0, y1, x0, y0, color);
    }

    /// A one-pixel line from (x0, y0) to (x1, y1) (Bresenham).
    pub fn line(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, color: Rgb) {
        let (dx, dy) = ((x1 - x0).abs(), -(y1 - y0).abs());
        let (sx, sy) = (if x0 < x1 { 1 } else { -1 }, if y0 < y1 { 1 } else { -1 });
        let (mut x, mut y, mut err) = (x0, y0, dx + dy);
        loop {
            self.set(x, y, color);
            if x == x1 && y == y1 {
                break;
            }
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

    /// A line `width` pixels thick (a square brush along the Bresenham line).
    pub fn thick_line(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, width: i64, color: Rgb) {
        let r = (width - 1) / 2;
        for ox in -r..=r {
            for oy in -r..=r {
                self.line(x0 + ox, y0 + oy, x1 + ox, y1 + oy, color);
            }
        }
    }

    /// A filled disc of radius `r` pixels centred at (cx, cy).
    pub fn disc(&mut self, cx: i64, cy: i64, r: i64, color: Rgb) {
        for y in -r..=r {
            for x in -r..=r {
                if x * x + y * y <= r * r {
                    self.set(cx + x, cy + y, color);
                }
            }
        }
    }

    /// A circle outline of radius `r` pixels centred at (cx, cy).
    pub fn circle(&mut self, cx: i64, cy: i64, r: i64, color: Rgb) {
        let steps = (8 * r).max(16);
        for k in 0..steps {
            let a = k as f64 / steps as f64 * std::f64::consts::TAU;
            self.set(
                cx + (r as f64 * a.cos()).round() as i64,
                cy + (r as f64 * a.sin()).round() as i64,
                color,
            );
        }
    }

    /// Draw `text` with its top-left corner at (`x`, `y`) in the 8 x 8 pixel glyphs of the
    /// public-domain VGA font (`font8x8`), each glyph pixel drawn as a `scale` x `scale` square.
    /// Characters outside Basic Latin are drawn as `?`.
    pub fn text(&mut self, x: i64, y: i64, text: &str, scale: i64, color: Rgb) {
        use font8x8::UnicodeFonts;
        let scale = scale.max(1);
        for (k, ch) in text.chars().enumerate() {
            let glyph = font8x8::BASIC_FONTS
                .get(ch)
                .or_else(|| font8x8::GREEK_FONTS.get(ch))
                .or_else(|| font8x8::BASIC_FONTS.get('?'))
                .unwrap_or([0; 8]);
            let gx = x + k as i64 * GLYPH * scale;
            for (row, bits) in glyph.iter().enumerate() {
                for col in 0..8 {
                    // Bit 0 is the leftmost column.
                    if bits & (1 << col) != 0 {
                        let (px, py) = (gx + col * scale, y + row as i64 * scale);
                        self.fill_rect(px, py, px + scale - 1, py + scale - 1, color);
                    }
                }
            }
        }
    }

    /// [`Canvas::text`] centred horizontally on `cx`.
    pub fn text_centred(&mut self, cx: i64, y: i64, text: &str, scale: i64, color: Rgb) {
        self.text(cx - text_width(text, scale) / 2, y, text, scale, color);
    }

    /// [`Canvas::text`] ending at `right` (right-aligned).
    pub fn text_right(&mut self, right: i64, y: i64, text: &str, scale: i64, color: Rgb) {
        self.text(right - text_width(text, scale), y, text, scale, color);
    }

    /// `text` read bottom to top (rotated a quarter turn counter-clockwise), centred vertically
    /// on `cy`, its glyph tops at column `x` (for a y-axis title).
    pub fn text_vertical(&mut self, x: i64, cy: i64, text: &str, scale: i64, color: Rgb) {
        let mut flat = Canvas::new(
            text_width(text, scale).max(1) as usize,
            (GLYPH * scale.max(1)) as usize,
            [0, 0, 0],
        );
        flat.text(0, 0, text, scale, [255, 255, 255]);
        let length = flat.width as i64;
        for fy in 0..flat.height {
            for fx in 0..flat.width {
                if flat.pixel(fx, fy) == Some([255, 255, 255]) {
                    // (fx, fy) -> (x + fy, cy + length / 2 - fx)
                    self.set(x + fy as i64, cy + length / 2 - fx as i64, color);
                }
            }
        }
    }

    /// Encode as an 8-bit RGB PNG.
    pub fn to_png(&self) -> Vec<u8> {
        let mut out = Vec::new();
        {
            let mut encoder = png::Encoder::new(&mut out, self.width as u32, self.height as u32);
            encoder.set_color(png::ColorType::Rgb);
            encoder.set_depth(png::BitDepth::Eight);
            // Writing into a Vec cannot fail; the dimensions are non-zero by construction.
            let mut writer = encoder.write_header().expect("PNG header into memory");
            writer
                .write_image_data(&self.pixels)
                .expect("PNG data into memory");
        }
        out
    }
}

/// Width and height of one glyph of [`Canvas::text`] at scale 1, pixels.
pub const GLYPH: i64 = 8;

/// Width in pixels of `text` drawn by [`Canvas::text`] at `scale`.
pub fn text_width(text: &str, scale: i64) -> i64 {
    text.chars().count() as i64 * GLYPH * scale.max(1)
}

/// Map a value in [0, 1] to a colour of the "viridis"-like ramp used by heatmaps
/// (dark purple at 0, yellow at 1); values outside are clamped, NaN is grey.
pub fn ramp(value: f64) -> Rgb {
    if value.is_nan() {
        return colors::GREY;
    }
    const STOPS: [Rgb; 5] = [
        [68, 1, 84],
        [59, 82, 139],
        [33, 145, 140],
        [94, 201, 98],
        [253, 231, 37],
    ];
    let v = value.clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
    let i = (v.floor() as usize).min(STOPS.len() - 2);
    let t = v - i as f64;
    let mix = |a: u8, b: u8| (a as f64 + (b as f64 - a as f64) * t).round() as u8;
    [
        mix(STOPS[i][0], STOPS[i + 1][0]),
        mix(STOPS[i][1], STOPS[i + 1][1]),
        mix(STOPS[i][2], STOPS[i + 1][2]),
    ]
}

/// Render a matrix of values in [0, 1] as a heatmap, `cell` pixels per entry, with a colour bar
/// on the right (0 at the bottom, 1 at the top).
pub fn heatmap(values: &[Vec<f64>], cell: usize) -> Canvas {
    let rows = values.len();
    let cols = values.iter().map(Vec::len).max().unwrap_or(0);
    let bar = 3 * cell.max(4);
    let (w, h) = (cols * cell + bar + 3 * cell.max(4), rows * cell.max(1));
    let mut canvas = Canvas::new(w.max(1), h.max(1), colors::WHITE);
    for (r, row) in values.iter().enumerate() {
        for (c, &v) in row.iter().enumerate() {
            let (x, y) = ((c * cell) as i64, (r * cell) as i64);
            canvas.fill_rect(x, y, x + cell as i64 - 1, y + cell as i64 - 1, ramp(v));
        }
    }
    let x0 = (cols * cell + 2 * cell.max(4)) as i64;
    for y in 0..h {
        let v = 1.0 - y as f64 / (h.max(2) - 1) as f64;
        canvas.fill_rect(x0, y as i64, x0 + bar as i64 - 1, y as i64, ramp(v));
    }
    canvas
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn png_has_signature_and_drawn_pixels_are_set() {
        let mut c = Canvas::new(10, 8, colors::WHITE);
        c.line(0, 0, 9, 7, colors::BLACK);
        assert_eq!(c.pixel(0, 0), Some(colors::BLACK));
        assert_eq!(c.pixel(9, 7), Some(colors::BLACK));
        assert_eq!(c.pixel(9, 0), Some(colors::WHITE));
        assert_eq!(c.pixel(10, 0), None);
        let png = c.to_png();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    }

    #[test]
    fn text_draws_glyphs_where_expected() {
        let mut c = Canvas::new(40, 20, colors::WHITE);
        c.text(2, 3, "L", 1, colors::BLACK);
        let inked = |c: &Canvas, x0: usize, x1: usize, y0: usize, y1: usize| {
            (x0..x1)
                .flat_map(|x| (y0..y1).map(move |y| (x, y)))
                .filter(|&(x, y)| c.pixel(x, y) == Some(colors::BLACK))
                .count()
        };
        // "L": a stem on the left half for all rows of the glyph, a foot only in the last rows.
        assert!(inked(&c, 2, 6, 3, 9) >= 6, "stem missing");
        assert_eq!(
            inked(&c, 6, 10, 3, 7),
            0,
            "ink right of the stem at the top"
        );
        assert!(inked(&c, 6, 10, 8, 10) > 0, "foot missing");
        // Nothing outside the glyph box.
        assert_eq!(inked(&c, 10, 40, 0, 20), 0);
        assert_eq!(text_width("abc", 2), 48);
        // Vertical text occupies a tall, narrow box.
        let mut v = Canvas::new(20, 60, colors::WHITE);
        v.text_vertical(2, 30, "LL", 1, colors::BLACK);
        assert!(inked(&v, 0, 20, 0, 60) > 0);
        assert_eq!(
            inked(&v, 10, 20, 0, 60),
            0,
            "vertical text wider than a glyph"
        );
        assert_eq!(
            inked(&v, 0, 20, 0, 13),
            0,
            "vertical text longer than two glyphs"
        );
    }

    #[test]
    fn ramp_is_clamped_and_monotone_in_brightness_at_the_ends() {
        assert_eq!(ramp(-1.0), ramp(0.0));
        assert_eq!(ramp(2.0), ramp(1.0));
        let sum = |c: Rgb| c.iter().map(|&v| v as u32).sum::<u32>();
        assert!(sum(ramp(1.0)) > sum(ramp(0.0)));
    }
}
