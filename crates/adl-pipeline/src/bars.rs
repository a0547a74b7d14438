//! The bar plot of the Lego figure: mean realised total cost per policy with its 95 %
//! confidence interval, and the mean numbers of demonstrations, delegations and failures
//! printed above each bar (SVG and PNG with the same content and colours).

use crate::evaluation::{Point, display_name};
use crate::plot::{Canvas, GLYPH, colors};

/// Plot geometry shared by [`bar_svg`] and [`bar_png`], pixels.
const W: f64 = 760.0;
const H: f64 = 460.0;
const LEFT: f64 = 80.0;
const RIGHT: f64 = 20.0;
const TOP: f64 = 40.0;
const BOTTOM: f64 = 70.0;

/// A round axis step (1, 2 or 5 times a power of ten) close to `raw`.
fn nice_step(raw: f64) -> f64 {
    let raw = raw.max(1e-9);
    let magnitude = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * magnitude)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * magnitude)
}

/// The y axis: top of the axis and tick step.
fn y_axis(points: &[Point]) -> (f64, f64) {
    let y_max = points.iter().map(|p| p.ci95_high).fold(1.0_f64, f64::max) * 1.2;
    let step = nice_step(y_max / 5.0);
    ((y_max / step).ceil() * step, step)
}

/// Centre x of bar `k` of `n`, and the bar width.
fn bar_x(k: usize, n: usize) -> (f64, f64) {
    let slot = (W - LEFT - RIGHT) / n.max(1) as f64;
    (LEFT + slot * (k as f64 + 0.5), slot * 0.6)
}

/// A policy's name under its bar: one line when it fits the bar's slot (`slot_chars`
/// characters), else split before its parenthesis (`ADL` / `(free order)`).
fn label_lines(policy: &str, slot_chars: usize) -> Vec<String> {
    let name = display_name(policy);
    match name.find(" (") {
        Some(at) if name.chars().count() > slot_chars => {
            vec![name[..at].to_string(), name[at + 1..].to_string()]
        }
        _ => vec![name],
    }
}

/// The three lines printed above a bar, top to bottom.
fn counts_lines(p: &Point) -> [String; 3] {
    [
        format!("D {:.1}", p.mean_demos),
        format!("H {:.1}", p.mean_delegations),
        format!("F {:.1}", p.mean_failures),
    ]
}

/// The bar plot as SVG: one bar per point (in order), error bars of the 95 % interval, the
/// mean demos (D), delegations (H, to the human) and failures (F) per sequence above each bar.
pub fn bar_svg(points: &[Point], n_tasks: usize, title: &str) -> String {
    use std::fmt::Write;
    let (y_top, step) = y_axis(points);
    let py = |y: f64| H - BOTTOM - (y / y_top) * (H - TOP - BOTTOM);
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="{:.1}" y="20" text-anchor="middle" font-size="14">{title}</text>"#,
        (LEFT + W - RIGHT) / 2.0
    );
    let mut y = 0.0;
    while y <= y_top + 1e-9 {
        let _ = writeln!(
            s,
            r##"<line x1="{LEFT}" y1="{0:.1}" x2="{1}" y2="{0:.1}" stroke="#ddd"/><text x="{2}" y="{3:.1}" text-anchor="end">{y}</text>"##,
            py(y),
            W - RIGHT,
            LEFT - 6.0,
            py(y) + 4.0
        );
        y += step;
    }
    let _ = writeln!(
        s,
        r#"<line x1="{LEFT}" y1="{0}" x2="{1}" y2="{0}" stroke="black"/><line x1="{LEFT}" y1="{TOP}" x2="{LEFT}" y2="{0}" stroke="black"/>"#,
        H - BOTTOM,
        W - RIGHT
    );
    let _ = writeln!(
        s,
        r#"<text x="18" y="{0:.1}" text-anchor="middle" transform="rotate(-90 18 {0:.1})">total cost of {n_tasks} tasks (mean, 95 % CI)</text>"#,
        (TOP + H - BOTTOM) / 2.0
    );
    for (k, p) in points.iter().enumerate() {
        let [r, g, b] = colors::SERIES[k % 10];
        let (x, bw) = bar_x(k, points.len());
        let _ = writeln!(
            s,
            r#"<rect x="{:.1}" y="{:.1}" width="{bw:.1}" height="{:.1}" fill="rgb({r},{g},{b})"/>"#,
            x - bw / 2.0,
            py(p.mean_cost),
            (H - BOTTOM) - py(p.mean_cost)
        );
        let _ = writeln!(
            s,
            r#"<line x1="{x:.1}" y1="{0:.1}" x2="{x:.1}" y2="{1:.1}" stroke="black"/><line x1="{2:.1}" y1="{0:.1}" x2="{3:.1}" y2="{0:.1}" stroke="black"/><line x1="{2:.1}" y1="{1:.1}" x2="{3:.1}" y2="{1:.1}" stroke="black"/>"#,
            py(p.ci95_low.max(0.0)),
            py(p.ci95_high),
            x - 6.0,
            x + 6.0
        );
        for (line, text) in counts_lines(p).iter().enumerate() {
            let _ = writeln!(
                s,
                r#"<text x="{x:.1}" y="{:.1}" text-anchor="middle" font-size="11">{text}</text>"#,
                py(p.ci95_high) - 6.0 - 13.0 * (2 - line) as f64
            );
        }
        let slot_chars = ((W - LEFT - RIGHT) / points.len().max(1) as f64 / 7.0) as usize;
        let lines = label_lines(&p.policy, slot_chars);
        for (l, text) in lines.iter().enumerate() {
            let _ = writeln!(
                s,
                r#"<text x="{x:.1}" y="{:.1}" text-anchor="middle">{text}</text>"#,
                H - BOTTOM + 16.0 + 13.0 * l as f64,
            );
        }
        let _ = writeln!(
            s,
            r#"<text x="{x:.1}" y="{:.1}" text-anchor="middle" font-size="11">{:.0}</text>"#,
            H - BOTTOM + 20.0 + 13.0 * lines.len() as f64,
            p.mean_cost
        );
    }
    let _ = writeln!(
        s,
        r#"<text x="{:.1}" y="{}" text-anchor="middle" font-size="11">D demos, H delegations, F failures per sequence (means)</text>"#,
        (LEFT + W - RIGHT) / 2.0,
        H - 10.0
    );
    s.push_str("</svg>\n");
    s
}

/// The bar plot as a PNG raster (same content and colours as [`bar_svg`], 8-pixel bitmap font).
pub fn bar_png(points: &[Point], n_tasks: usize, title: &str) -> Canvas {
    let mut c = Canvas::new(W as usize, H as usize, colors::WHITE);
    let (y_top, step) = y_axis(points);
    let py = |y: f64| (H - BOTTOM - (y / y_top) * (H - TOP - BOTTOM)).round() as i64;
    let (left, right, bottom) = (LEFT as i64, (W - RIGHT) as i64, (H - BOTTOM) as i64);
    c.text_centred((left + right) / 2, 12, title, 1, colors::BLACK);
    let mut y = 0.0;
    while y <= y_top + 1e-9 {
        c.line(left, py(y), right, py(y), colors::GREY);
        c.text_right(
            left - 6,
            py(y) - GLYPH / 2,
            &format!("{y}"),
            1,
            colors::BLACK,
        );
        y += step;
    }
    c.line(left, bottom, right, bottom, colors::BLACK);
    c.line(left, TOP as i64, left, bottom, colors::BLACK);
    c.text_vertical(
        8,
        (TOP as i64 + bottom) / 2,
        &format!("total cost of {n_tasks} tasks (mean, 95 % CI)"),
        1,
        colors::BLACK,
    );
    for (k, p) in points.iter().enumerate() {
        let (x, bw) = bar_x(k, points.len());
        let (x, half) = (x.round() as i64, (bw / 2.0).round() as i64);
        c.fill_rect(
            x - half,
            py(p.mean_cost),
            x + half,
            bottom,
            colors::SERIES[k % 10],
        );
        let (lo, hi) = (py(p.ci95_low.max(0.0)), py(p.ci95_high));
        c.line(x, lo, x, hi, colors::BLACK);
        c.line(x - 6, lo, x + 6, lo, colors::BLACK);
        c.line(x - 6, hi, x + 6, hi, colors::BLACK);
        for (line, text) in counts_lines(p).iter().enumerate() {
            c.text_centred(x, hi - 14 - 12 * (2 - line) as i64, text, 1, colors::BLACK);
        }
        let slot_chars = ((W - LEFT - RIGHT) / points.len().max(1) as f64 / 8.0) as usize;
        let lines = label_lines(&p.policy, slot_chars.saturating_sub(1));
        for (l, text) in lines.iter().enumerate() {
            c.text_centred(x, bottom + 10 + 11 * l as i64, text, 1, colors::BLACK);
        }
        c.text_centred(
            x,
            bottom + 16 + 11 * lines.len() as i64,
            &format!("{:.0}", p.mean_cost),
            1,
            colors::BLACK,
        );
    }
    c.text_centred(
        (left + right) / 2,
        H as i64 - 16,
        "D demos, H delegations, F failures per sequence (means)",
        1,
        colors::BLACK,
    );
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(policy: &str, cost: f64) -> Point {
        Point {
            pretrained: 0,
            policy: policy.into(),
            sequences: 10,
            mean_cost: cost,
            sem_cost: 10.0,
            ci95_low: cost - 20.0,
            ci95_high: cost + 20.0,
            diff_vs_adl: None,
            diff_ci95_low: None,
            diff_ci95_high: None,
            mean_expected_cost: cost,
            mean_demos: 1.0,
            mean_delegations: 2.0,
            mean_failures: 0.5,
        }
    }

    #[test]
    fn bars_have_one_rect_per_policy_and_fit_the_axis() {
        let points = vec![
            point("adl", 700.0),
            point("ad", 1000.0),
            point("alm", 900.0),
        ];
        let svg = bar_svg(&points, 10, "Lego");
        assert_eq!(svg.matches("<rect x=").count(), 3);
        assert!(svg.contains("ADL") && svg.contains("D 1.0") && svg.contains("F 0.5"));
        let (top, _) = y_axis(&points);
        assert!(top >= 1020.0);
        let png = bar_png(&points, 10, "Lego").to_png();
        assert!(png.starts_with(b"\x89PNG"));
    }
}
