//! Lines with error bars (the block-insertion figure) and small multiples of them.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters_backend::text_anchor::{HPos, Pos, VPos};
use serde::{Deserialize, Serialize};

use crate::{
    Axis, Drawn, HEADROOM, font, series_color, size, text, tick_text, ticks_from_zero, title_size,
};

/// One point of a series: the mean `y` at `x` and its interval `[low, high]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ErrorPoint {
    /// Position on the x axis.
    pub x: f64,
    /// The value (drawn as a disc, joined by the series' line).
    pub y: f64,
    /// Low end of the interval (drawn as an error bar; clipped at the axis' bottom, 0).
    pub low: f64,
    /// High end of the interval.
    pub high: f64,
}

/// One line of a [`LineChart`], in the legend's order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Series {
    /// The legend's text.
    pub name: String,
    /// The points, in x order.
    pub points: Vec<ErrorPoint>,
}

/// Lines with error bars: one series per entry, coloured by position, a legend on the right.
/// The y axis starts at 0 and ends at a round value above the highest interval; the x axis
/// has a tick at every distinct x of the points, spaced linearly or, with `log_x`, by their
/// logarithms (for x values spanning orders of magnitude, such as a learning curve's budgets).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LineChart {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// Title above the plot, if any.
    pub title: Option<String>,
    /// The x axis' title.
    pub x_label: String,
    /// The y axis' title.
    pub y_label: String,
    /// The series.
    pub series: Vec<Series>,
    /// Space the x axis logarithmically (every x must then be positive; the others are left
    /// out of the plot).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub log_x: bool,
}

/// Small multiples: [`LineChart`]s in a grid, row by row; each panel keeps its own title.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Panels {
    /// Panels per row.
    pub columns: usize,
    /// The panels (each drawn at its own width and height).
    pub panels: Vec<LineChart>,
}

impl Panels {
    /// Width and height of the whole grid: the largest panel's size times columns and rows.
    pub fn size(&self) -> (u32, u32) {
        let cols = self.columns.max(1);
        let rows = self.panels.len().div_ceil(cols).max(1);
        let w = self.panels.iter().map(|p| p.width).max().unwrap_or(1);
        let h = self.panels.iter().map(|p| p.height).max().unwrap_or(1);
        (
            w * cols.min(self.panels.len().max(1)) as u32,
            h * rows as u32,
        )
    }

    pub(crate) fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        let cols = self.columns.max(1).min(self.panels.len().max(1));
        let rows = self.panels.len().div_ceil(cols).max(1);
        for (panel, cell) in self.panels.iter().zip(area.split_evenly((rows, cols))) {
            panel.draw(&cell)?;
        }
        Ok(())
    }
}

impl LineChart {
    /// The y axis: its top and its ticks (from 0; a round top above the highest value, so
    /// values below 1, such as scores, get an axis of their own size; 1 when nothing is
    /// positive).
    pub fn y_axis(&self) -> (f64, Vec<f64>) {
        let max = self
            .series
            .iter()
            .flat_map(|s| s.points.iter())
            .map(|p| p.high.max(p.y))
            .fold(0.0_f64, f64::max);
        ticks_from_zero(max)
    }

    /// The distinct x values, ascending (the x ticks; with `log_x`, the positive ones).
    pub fn x_ticks(&self) -> Vec<f64> {
        let mut xs: Vec<f64> = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.x))
            .filter(|x| x.is_finite() && (!self.log_x || *x > 0.0))
            .collect();
        xs.sort_by(f64::total_cmp);
        xs.dedup();
        xs
    }

    /// The legend's width: the longest name plus the swatch, pixels.
    fn legend_width(&self) -> u32 {
        let longest = self
            .series
            .iter()
            .map(|s| text::text_width(&s.name, size::LABEL))
            .fold(0.0, f64::max);
        (longest + 56.0).ceil() as u32
    }

    pub(crate) fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        let (w, _) = area.dim_in_pixel();
        let legend_w = self.legend_width().min(w / 2);
        let (plot_area, legend_area) = area.split_horizontally(w - legend_w);
        let (y_top, y_ticks) = self.y_axis();
        // Positions on the x axis: x itself, or its logarithm (a point that has none is left
        // out, as x_ticks leaves it out).
        let log_x = self.log_x;
        let at = move |x: f64| if log_x { x.log10() } else { x };
        let shown = move |x: f64| x.is_finite() && (!log_x || x > 0.0);
        let xs: Vec<f64> = self.x_ticks().into_iter().map(at).collect();
        let (x0, x1) = match (xs.first(), xs.last()) {
            (Some(&a), Some(&b)) if b > a => (a, b),
            (Some(&a), _) => (a - 1.0, a + 1.0),
            _ => (0.0, 1.0),
        };
        let pad = 0.04 * (x1 - x0);
        let mut builder = ChartBuilder::on(&plot_area);
        builder
            .margin_top(if self.title.is_some() { 8 } else { 20 })
            .margin_right(10)
            .margin_bottom(6)
            .x_label_area_size(50)
            .y_label_area_size(64);
        if let Some(title) = &self.title {
            builder.caption(title, font(title_size(title, plot_area.dim_in_pixel().0)));
        }
        let mut chart = builder.build_cartesian_2d(
            Axis::new(x0 - pad, x1 + pad, xs.clone()),
            Axis::new(0.0, y_top * (1.0 + HEADROOM), y_ticks.clone()),
        )?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .bold_line_style(RGBColor(221, 221, 221))
            .light_line_style(TRANSPARENT)
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .label_style(font(size::LABEL))
            .axis_desc_style(font(size::AXIS))
            .x_label_formatter(&|v| {
                if log_x {
                    // The tick's own x, rounded off the logarithm's last bits.
                    let x = 10f64.powf(*v);
                    let scale = 10f64.powf(6.0 - x.log10().floor());
                    tick_text((x * scale).round() / scale)
                } else {
                    tick_text(*v)
                }
            })
            .y_label_formatter(&|v| tick_text(*v))
            .draw()?;
        // The first series on top: where policies make the same plans their lines coincide,
        // and the first (ADL in the figure) must be the one that shows.
        for (k, series) in self.series.iter().enumerate().rev() {
            let color = series_color(k);
            chart.draw_series(LineSeries::new(
                series
                    .points
                    .iter()
                    .filter(|p| shown(p.x))
                    .map(|p| (at(p.x), p.y)),
                color.stroke_width(2),
            ))?;
            chart.draw_series(series.points.iter().filter(|p| shown(p.x)).map(|p| {
                // Intervals are clipped to the axis, the same way in every format.
                let low = p.low.clamp(0.0, y_top);
                let high = p.high.clamp(0.0, y_top);
                ErrorBar::new_vertical(at(p.x), low, p.y, high, color.filled(), 8)
            }))?;
        }
        // The legend, top-aligned with the plot.
        let top = 30;
        for (k, series) in self.series.iter().enumerate() {
            let y = top + 20 * k as i32;
            let color = series_color(k);
            legend_area.draw(&PathElement::new(
                vec![(8, y), (32, y)],
                color.stroke_width(3),
            ))?;
            legend_area.draw(&Text::new(
                series.name.clone(),
                (40, y),
                font(size::LABEL).pos(Pos::new(HPos::Left, VPos::Center)),
            ))?;
        }
        Ok(())
    }
}
