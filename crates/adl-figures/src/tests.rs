//! Each chart drawn from one spec into both formats: the same series, the same clipping and the
//! same labels in the SVG and in the PNG.

use super::*;
use crate::sample::{gallery, line_chart};

/// Decoded RGB pixels and the width of a PNG.
pub(crate) fn decode(png_bytes: &[u8]) -> (Vec<u8>, usize, usize) {
    let decoder = ::png::Decoder::new(std::io::Cursor::new(png_bytes));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    assert_eq!(info.color_type, ::png::ColorType::Rgb);
    (buf, info.width as usize, info.height as usize)
}

/// The content of every `<text>` element of an SVG, trimmed.
fn svg_texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .filter_map(|el| {
            Some(
                el.split_once('>')?
                    .1
                    .split("</text>")
                    .next()?
                    .trim()
                    .to_string(),
            )
        })
        .collect()
}

fn hex(c: RGBColor) -> String {
    format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)
}

/// The `y` coordinates of the SVG `<line>`s stroked in `color` at `x` (vertical ones).
fn svg_vertical_lines(svg: &str, color: &str) -> Vec<(f64, f64, f64)> {
    let attr = |el: &str, name: &str| -> Option<f64> {
        let at = el.find(&format!(" {name}=\""))? + name.len() + 3;
        el[at..].split('"').next()?.parse().ok()
    };
    svg.split('<')
        .filter(|el| el.starts_with("line") && el.contains(color))
        .filter_map(|el| {
            let (x1, y1, x2, y2) = (
                attr(el, "x1")?,
                attr(el, "y1")?,
                attr(el, "x2")?,
                attr(el, "y2")?,
            );
            (x1 == x2 && y1 != y2).then_some((x1, y1.min(y2), y1.max(y2)))
        })
        .collect()
}

#[test]
fn one_line_chart_spec_gives_the_same_series_clipping_and_labels_in_svg_and_png() {
    let spec = Chart::Lines(line_chart());
    let svg = svg(&spec).unwrap();
    let png_bytes = png(&spec).unwrap();
    let (pixels, w, h) = decode(&png_bytes);
    assert_eq!((w as u32, h as u32), spec.size());
    // Labels: every name, axis title and tick in the SVG's text, θ included.
    let texts = svg_texts(&svg);
    for label in [
        "ADL",
        "CBA (θ=0.2)",
        "number of pre-trained skills",
        "total cost of 20 tasks (mean, 95 % CI)",
        "0",
        "2",
        "4",
        "1000",
    ] {
        assert!(
            texts.iter().any(|t| t == label),
            "SVG lacks the label {label:?}: {texts:?}"
        );
    }
    // Series: both colours are stroked in the SVG and painted in the PNG.
    let count = |c: RGBColor| pixels.chunks(3).filter(|p| p == &[c.0, c.1, c.2]).count();
    for k in 0..2 {
        let c = series_color(k);
        assert!(svg.contains(&hex(c)), "SVG lacks series {k}");
        assert!(count(c) > 200, "PNG lacks series {k}: {} pixels", count(c));
    }
    // Clipping: ADL's last interval [-90, 210] ends at 0 in both formats. The SVG's vertical
    // error-bar line of that point ends at the gridline of 0; in the PNG no pixel of the series
    // colour lies below it in that column.
    let (y_top, _) = line_chart().y_axis();
    assert!(y_top >= 900.0);
    let adl = hex(series_color(0));
    let bars = svg_vertical_lines(&svg, &adl);
    let lowest = bars.iter().max_by(|a, b| a.0.total_cmp(&b.0)).unwrap();
    let axis_y = svg
        .split('<')
        .filter(|el| el.starts_with("line") && el.contains("#DDDDDD"))
        .filter_map(|el| {
            let y1 = el
                .split(" y1=\"")
                .nth(1)?
                .split('"')
                .next()?
                .parse::<f64>()
                .ok()?;
            let y2 = el
                .split(" y2=\"")
                .nth(1)?
                .split('"')
                .next()?
                .parse::<f64>()
                .ok()?;
            (y1 == y2).then_some(y1)
        })
        .fold(0.0, f64::max);
    assert!(
        (lowest.2 - axis_y).abs() <= 1.0,
        "SVG error bar ends at {} and the axis is at {axis_y}",
        lowest.2
    );
    let column = lowest.0.round() as usize;
    let c = series_color(0);
    let lowest_px = (0..h)
        .filter(|&y| {
            let i = 3 * (y * w + column);
            pixels[i..i + 3] == [c.0, c.1, c.2]
        })
        .max()
        .unwrap();
    assert!(
        (lowest_px as f64 - lowest.2).abs() <= 1.5,
        "PNG error bar ends at {lowest_px}, the SVG's at {}",
        lowest.2
    );
    // Text is inked in the PNG where the legend stands (right of the plot).
    let dark = (0..h)
        .flat_map(|y| (w - 150..w).map(move |x| (x, y)))
        .filter(|&(x, y)| pixels[3 * (y * w + x)] < 80 && pixels[3 * (y * w + x) + 1] < 80)
        .count();
    assert!(dark > 50, "no legend text in the PNG ({dark} dark pixels)");
}

#[test]
fn every_chart_draws_in_both_formats() {
    for (_, chart) in gallery() {
        let svg = svg(&chart).unwrap();
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        let (_, w, h) = decode(&png(&chart).unwrap());
        assert_eq!((w as u32, h as u32), chart.size());
    }
}

#[test]
fn a_title_too_long_for_its_chart_is_drawn_smaller_to_fit() {
    let short = "Lego: 10 sets of 10 tasks, 0 pre-trained";
    assert_eq!(title_size(short, 760), size::TITLE);
    let long = "Lego: 2 sets of 10 tasks, 0 pre-trained, rob/hum/fail/demo 10/100/100/200, \
                executed in a shifted world: noise=0.004";
    assert!(text::text_width(long, size::TITLE) > 740.0);
    let s = title_size(long, 760);
    assert!((9.0..size::TITLE).contains(&s), "{s}");
    assert!(text::text_width(long, s) <= 740.0 + 1e-6);
}

#[test]
fn a_log_x_axis_spaces_the_ticks_by_their_logarithms_and_labels_them_with_their_values() {
    // The first series' error bars at x = 10, 100 and 1000 (the second series left at 0, 2,
    // 4 would have no logarithm at 0: it is dropped, and so are its ticks).
    let chart = |log_x: bool| {
        let mut c = line_chart();
        c.log_x = log_x;
        c.series.truncate(1);
        for (p, x) in c.series[0].points.iter_mut().zip([10.0, 100.0, 1000.0]) {
            p.x = x;
        }
        c
    };
    let gaps = |log_x: bool| {
        let svg = svg(&Chart::Lines(chart(log_x))).unwrap();
        if log_x {
            let texts = svg_texts(&svg);
            for label in ["10", "100", "1000"] {
                assert!(
                    texts.iter().any(|t| t == label),
                    "no tick {label}: {texts:?}"
                );
            }
        }
        let mut xs: Vec<f64> = svg_vertical_lines(&svg, &hex(series_color(0)))
            .iter()
            .map(|l| l.0)
            .collect();
        xs.sort_by(f64::total_cmp);
        xs.dedup();
        assert_eq!(xs.len(), 3, "one error bar per point: {xs:?}");
        (xs[1] - xs[0], xs[2] - xs[1])
    };
    let (a, b) = gaps(true);
    assert!((a - b).abs() <= 2.0, "log spacing: gaps {a} and {b}");
    // The same points on a linear axis: the second gap is ten times the first.
    let (a, b) = gaps(false);
    assert!(
        (b / a - 10.0).abs() < 0.5,
        "linear spacing: gaps {a} and {b}"
    );
    // Both formats draw it.
    assert!(png(&Chart::Lines(chart(true))).is_ok());
}

#[test]
fn a_line_chart_of_small_values_gets_an_axis_of_their_size() {
    let mut c = line_chart();
    for s in &mut c.series {
        for p in &mut s.points {
            (p.y, p.low, p.high) = (p.y / 20_000.0, p.y / 20_000.0, p.y / 20_000.0);
        }
    }
    // The highest value is 0.045: a top of 0.05, not 1.
    let (top, ticks) = c.y_axis();
    assert!(
        (0.045..=0.05 + 1e-12).contains(&top),
        "top {top}, ticks {ticks:?}"
    );
    assert_eq!(ticks.first(), Some(&0.0));
}
