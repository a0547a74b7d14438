//! Bars with error bars, lines of text above each bar and its name and value below (the Lego
//! figure).

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters_backend::text_anchor::{HPos, Pos, VPos};
use serde::{Deserialize, Serialize};

use crate::{
    Axis, Drawn, HEADROOM, font, series_color, size, text, tick_text, ticks_from_zero, title_size,
};

/// One bar.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Bar {
    /// The name under the bar (split before its parenthesis onto two lines when it is wider
    /// than the bar's slot).
    pub name: String,
    /// The bar's height.
    pub value: f64,
    /// Low end of its interval (an error bar; clipped at 0).
    pub low: f64,
    /// High end of its interval.
    pub high: f64,
    /// Lines printed above the error bar, top to bottom.
    pub above: Vec<String>,
    /// The value as printed under the name.
    pub value_label: String,
}

/// Bars coloured by position on a y axis from 0.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BarChart {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// Title above the plot.
    pub title: String,
    /// The y axis' title.
    pub y_label: String,
    /// The bars, left to right.
    pub bars: Vec<Bar>,
    /// A line of explanation under the chart, if any.
    pub note: Option<String>,
}

impl BarChart {
    /// The y axis: its top (room above the highest interval for the lines above it) and ticks.
    pub fn y_axis(&self) -> (f64, Vec<f64>) {
        let max = self
            .bars
            .iter()
            .map(|b| b.high.max(b.value))
            .fold(1.0_f64, f64::max);
        ticks_from_zero(max * 1.2)
    }

    /// The lines of a bar's name in a slot `slot_px` pixels wide.
    pub fn name_lines(name: &str, slot_px: f64) -> Vec<String> {
        match name.find(" (") {
            Some(at) if text::text_width(name, size::LABEL) > slot_px - 4.0 => {
                vec![name[..at].to_string(), name[at + 1..].to_string()]
            }
            _ => vec![name.to_string()],
        }
    }

    pub(crate) fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Drawn
    where
        DB::ErrorType: 'static,
    {
        let n = self.bars.len().max(1);
        let (y_top, y_ticks) = self.y_axis();
        let (body, footer) = match &self.note {
            Some(_) => {
                let (_, h) = area.dim_in_pixel();
                area.split_vertically(h.saturating_sub(24))
            }
            None => area.split_vertically(area.dim_in_pixel().1),
        };
        let mut chart = ChartBuilder::on(&body)
            .caption(
                &self.title,
                font(title_size(&self.title, body.dim_in_pixel().0)),
            )
            .margin(10)
            .x_label_area_size(56)
            .y_label_area_size(64)
            .build_cartesian_2d(
                Axis::new(0.0, n as f64, Vec::new()),
                Axis::new(0.0, y_top * (1.0 + HEADROOM), y_ticks.clone()),
            )?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(0)
            .bold_line_style(RGBColor(221, 221, 221))
            .light_line_style(TRANSPARENT)
            .y_desc(&self.y_label)
            .label_style(font(size::LABEL))
            .axis_desc_style(font(size::AXIS))
            .y_label_formatter(&|v| tick_text(*v))
            .draw()?;
        let slot_px = f64::from(chart.plotting_area().dim_in_pixel().0) / n as f64;
        let plot = chart.plotting_area();
        for (k, bar) in self.bars.iter().enumerate() {
            let centre = k as f64 + 0.5;
            plot.draw(&Rectangle::new(
                [
                    (centre - 0.3, 0.0),
                    (centre + 0.3, bar.value.clamp(0.0, y_top)),
                ],
                series_color(k).filled(),
            ))?;
            let (low, high) = (bar.low.clamp(0.0, y_top), bar.high.clamp(0.0, y_top));
            for (from, to) in [
                ((centre, low), (centre, high)),
                ((centre - 0.05, low), (centre + 0.05, low)),
                ((centre - 0.05, high), (centre + 0.05, high)),
            ] {
                plot.draw(&PathElement::new(vec![from, to], BLACK))?;
            }
            let lines = bar.above.len() as i32;
            for (l, line) in bar.above.iter().enumerate() {
                let dy = -8 - 14 * (lines - 1 - l as i32);
                plot.draw(
                    &(EmptyElement::at((centre, high))
                        + Text::new(
                            line.clone(),
                            (0, dy),
                            font(size::LABEL - 1.0).pos(Pos::new(HPos::Center, VPos::Bottom)),
                        )),
                )?;
            }
            let mut below = Self::name_lines(&bar.name, slot_px);
            below.push(bar.value_label.clone());
            for (l, line) in below.iter().enumerate() {
                plot.draw(
                    &(EmptyElement::at((centre, 0.0))
                        + Text::new(
                            line.clone(),
                            (0, 8 + 15 * l as i32),
                            font(size::LABEL).pos(Pos::new(HPos::Center, VPos::Top)),
                        )),
                )?;
            }
        }
        if let Some(note) = &self.note {
            let (w, _) = footer.dim_in_pixel();
            footer.draw(&Text::new(
                note.clone(),
                (w as i32 / 2, 4),
                font(size::LABEL - 1.0).pos(Pos::new(HPos::Center, VPos::Top)),
            ))?;
        }
        Ok(())
    }
}
