//! adl-figures: every chart adl draws, described once as plain data and drawn by one function
//! into both SVG and PNG.
//!
//! A chart is a value of [`Chart`]: the block-insertion figure ([`LineChart`], mean cost with
//! 95 % error bars against the number of pre-trained skills), small multiples of it
//! ([`Panels`]), the Lego bar plot ([`BarChart`]), the model's reliability diagram
//! ([`CalibrationChart`]), the transfer heatmap ([`Heatmap`]) and the top-down picture of a
//! rollout ([`TopDown`]). [`svg`] and [`png`] call the same drawing function of the chart
//! with plotters' SVG backend or with a raster backend, so the two files cannot disagree.
//! Text is set in a font the crate carries ([`text`]), so a PNG is the same on every machine.
//!
//! The crate knows nothing of tasks, models or plans: callers turn their results into these
//! specs. No file IO: [`svg`] returns the text and [`png`] the encoded bytes.

use plotters::coord::Shift;
use plotters::prelude::*;
use serde::{Deserialize, Serialize};

mod bars;
mod calibration;
mod heatmap;
mod lines;
#[doc(hidden)]
pub mod sample;
pub mod text;
mod topdown;

pub use bars::{Bar, BarChart};
pub use calibration::{CalibrationBin, CalibrationChart, CalibrationSeries};
pub use heatmap::{Group, Heatmap};
pub use lines::{ErrorPoint, LineChart, Panels, Series};
pub use topdown::{Marker, Rect, TopDown};

/// A chart to draw.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Chart {
    /// Lines with error bars.
    Lines(LineChart),
    /// A grid of line charts, each titled.
    Panels(Panels),
    /// Bars with error bars and annotations.
    Bars(BarChart),
    /// A reliability diagram.
    Calibration(CalibrationChart),
    /// A matrix of values in [0, 1] with a colour scale.
    Heatmap(Heatmap),
    /// A top-down view of a rollout.
    TopDown(TopDown),
}

/// A chart could not be drawn (a plotters error, or a chart with nothing to draw).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("cannot draw the chart: {0}")]
pub struct FigureError(pub String);

impl FigureError {
    pub(crate) fn of<E: std::fmt::Display>(e: E) -> FigureError {
        FigureError(e.to_string())
    }
}

/// What a chart's drawing function returns: plotters' errors, whichever the backend.
pub(crate) type Drawn = Result<(), Box<dyn std::error::Error + Send + Sync>>;

/// The series colours, in order (Tableau 10).
pub const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Colour of series `k`.
pub fn series_color(k: usize) -> RGBColor {
    PALETTE[k % PALETTE.len()]
}

/// Font sizes of the charts (plotters' sizes, pixels).
pub(crate) mod size {
    /// Tick labels, legends, annotations.
    pub const LABEL: f64 = 13.0;
    /// Axis titles.
    pub const AXIS: f64 = 14.0;
    /// Chart titles.
    pub const TITLE: f64 = 16.0;
}

/// The font size of a chart title drawn across `width` pixels: [`size::TITLE`], or smaller for
/// a title too long for it (never below 9 px), so a long title is never clipped at the picture's
/// edges.
pub(crate) fn title_size(title: &str, width: u32) -> f64 {
    let room = f64::from(width) - 20.0;
    let wide = text::text_width(title, size::TITLE);
    if wide <= room {
        size::TITLE
    } else {
        (size::TITLE * room / wide).max(9.0)
    }
}

pub(crate) fn font(size: f64) -> TextStyle<'static> {
    (text::FAMILY, size).into_font().color(&BLACK)
}

impl Chart {
    /// Width and height of the picture, pixels.
    pub fn size(&self) -> (u32, u32) {
        match self {
            Chart::Lines(c) => (c.width, c.height),
            Chart::Panels(c) => c.size(),
            Chart::Bars(c) => (c.width, c.height),
            Chart::Calibration(c) => (c.size, c.size),
            Chart::Heatmap(c) => c.size(),
            Chart::TopDown(c) => c.size(),
        }
    }

    /// Draw the chart on `area` (any plotters backend).
    pub fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), FigureError>
    where
        DB::ErrorType: 'static,
    {
        let drawn: Drawn = (|| {
            area.fill(&WHITE)?;
            match self {
                Chart::Lines(c) => c.draw(area),
                Chart::Panels(c) => c.draw(area),
                Chart::Bars(c) => c.draw(area),
                Chart::Calibration(c) => c.draw(area),
                Chart::Heatmap(c) => c.draw(area),
                Chart::TopDown(c) => c.draw(area),
            }?;
            area.present()?;
            Ok(())
        })();
        drawn.map_err(FigureError::of)
    }
}

/// The chart as an SVG document (opens in any browser).
pub fn svg(chart: &Chart) -> Result<String, FigureError> {
    text::register();
    let mut out = String::new();
    {
        let area = SVGBackend::with_string(&mut out, chart.size()).into_drawing_area();
        chart.draw(&area)?;
    }
    Ok(out)
}

/// The chart as an 8-bit RGB PNG.
pub fn png(chart: &Chart) -> Result<Vec<u8>, FigureError> {
    let pixels = raster(chart)?;
    let (w, h) = chart.size();
    let mut out = Vec::new();
    let mut encoder = ::png::Encoder::new(&mut out, w, h);
    encoder.set_color(::png::ColorType::Rgb);
    encoder.set_depth(::png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(FigureError::of)?;
    writer.write_image_data(&pixels).map_err(FigureError::of)?;
    writer.finish().map_err(FigureError::of)?;
    Ok(out)
}

/// The chart's pixels, RGB, row by row (what [`png`] encodes).
pub fn raster(chart: &Chart) -> Result<Vec<u8>, FigureError> {
    text::register();
    let (w, h) = chart.size();
    if w == 0 || h == 0 {
        return Err(FigureError("the chart has no area".into()));
    }
    let mut pixels = vec![255u8; 3 * w as usize * h as usize];
    {
        let area = text::RasterBackend::new(&mut pixels, (w, h)).into_drawing_area();
        chart.draw(&area)?;
    }
    Ok(pixels)
}

/// A linear f64 axis from `lo` to `hi` whose ticks (and grid lines) are exactly `ticks`;
/// labels come from each chart's formatter.
#[derive(Clone, Debug)]
pub(crate) struct Axis {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
}

impl Axis {
    pub(crate) fn new(lo: f64, hi: f64, ticks: Vec<f64>) -> Axis {
        let hi = if hi > lo { hi } else { lo + 1.0 };
        Axis { lo, hi, ticks }
    }
}

impl plotters::coord::ranged1d::Ranged for Axis {
    type ValueType = f64;
    type FormatOption = plotters::coord::ranged1d::DefaultFormatting;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let t = (v - self.lo) / (self.hi - self.lo);
        let length = f64::from(limit.1 - limit.0);
        limit.0 + (length * t + 1e-3 * length.signum()).floor() as i32
    }

    fn key_points<H: plotters::coord::ranged1d::KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

/// Room above an axis' top tick, as a fraction of the axis, so that the top tick's label fits
/// inside the label area (plotters leaves out labels that would stick out of it).
pub(crate) const HEADROOM: f64 = 0.03;

/// A round axis step (1, 2 or 5 times a power of ten) at least `raw`.
pub fn nice_step(raw: f64) -> f64 {
    let raw = raw.max(1e-9);
    let magnitude = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * magnitude)
        .find(|s| *s >= raw * (1.0 - 1e-12))
        .unwrap_or(10.0 * magnitude)
}

/// Ticks 0, step, 2 step, ... up to a round top at least `max` (about five intervals).
pub(crate) fn ticks_from_zero(max: f64) -> (f64, Vec<f64>) {
    let max = if max.is_finite() && max > 0.0 {
        max
    } else {
        1.0
    };
    let step = nice_step(max / 5.0);
    let top = (max / step).ceil() * step;
    let n = (top / step).round() as usize;
    (top, (0..=n).map(|k| k as f64 * step).collect())
}

/// A tick value as text: no decimals for whole numbers, else as few as the step needs.
pub(crate) fn tick_text(v: f64) -> String {
    let v = if v == 0.0 { 0.0 } else { v };
    if (v - v.round()).abs() < 1e-9 {
        format!("{}", v.round())
    } else {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

#[cfg(test)]
mod tests;
