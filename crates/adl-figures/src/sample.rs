//! Made-up charts of every kind: the tests draw them, and `cargo run -p adl-figures --example
//! gallery -- DIR` writes them as SVG and PNG to look at.

use crate::*;

/// A two-series line chart; one interval reaches below 0 (it must be clipped at the axis in
/// both formats) and one name carries a θ.
pub fn line_chart() -> LineChart {
    let point = |x: f64, y: f64, half: f64| ErrorPoint {
        x,
        y,
        low: y - half,
        high: y + half,
    };
    LineChart {
        width: 720,
        height: 440,
        title: None,
        x_label: "number of pre-trained skills".into(),
        y_label: "total cost of 20 tasks (mean, 95 % CI)".into(),
        series: vec![
            Series {
                name: "ADL".into(),
                points: vec![
                    point(0.0, 650.0, 90.0),
                    point(2.0, 390.0, 60.0),
                    point(4.0, 60.0, 150.0),
                ],
            },
            Series {
                name: "CBA (θ=0.2)".into(),
                points: vec![
                    point(0.0, 900.0, 80.0),
                    point(2.0, 500.0, 70.0),
                    point(4.0, 300.0, 50.0),
                ],
            },
        ],
        log_x: false,
    }
}

/// One chart of every kind, with made-up data, named.
pub fn gallery() -> Vec<(&'static str, Chart)> {
    let lines = line_chart();
    let mut second = lines.clone();
    second.title = Some("rob 10, hum 100, fail 100, demo 400".into());
    let mut first = lines.clone();
    first.title = Some("rob 10, hum 100, fail 100, demo 200".into());
    let bins = |shift: f64| -> Vec<CalibrationBin> {
        (0..10)
            .map(|b| {
                let lo = b as f64 / 10.0;
                CalibrationBin {
                    lo,
                    hi: lo + 0.1,
                    count: 10 + 7 * b,
                    mean_predicted: Some(lo + 0.05),
                    mean_observed: Some(
                        (lo + 0.05 + shift * (b as f64 - 5.0) / 50.0).clamp(0.0, 1.0),
                    ),
                }
            })
            .collect()
    };
    let n = 12;
    let values: Vec<Vec<f64>> = (0..n)
        .map(|r| {
            (0..n)
                .map(|c| (-(r as f64 - c as f64).abs() / 3.0).exp())
                .collect()
        })
        .collect();
    let rect = |x: f64, z: f64, hx: f64, hz: f64| Rect {
        x,
        z,
        half_x: hx,
        half_z: hz,
    };
    vec![
        ("lines", Chart::Lines(lines.clone())),
        (
            "panels",
            Chart::Panels(Panels {
                columns: 2,
                panels: vec![first, second.clone(), second],
            }),
        ),
        (
            "bars",
            Chart::Bars(BarChart {
                width: 760,
                height: 460,
                title: "Lego: 10 sets of 10 tasks, 0 pre-trained".into(),
                y_label: "total cost of 10 tasks (mean, 95 % CI)".into(),
                bars: [
                    "ADL",
                    "AD",
                    "CBA (θ=0.5)",
                    "ALM",
                    "ADL (free order)",
                    "ADL (oracle)",
                ]
                .iter()
                .enumerate()
                .map(|(k, name)| Bar {
                    name: name.to_string(),
                    value: 600.0 + 80.0 * k as f64,
                    low: 480.0 + 80.0 * k as f64,
                    high: 720.0 + 80.0 * k as f64,
                    above: vec!["D 1.1".into(), "H 2.8".into(), "F 0.4".into()],
                    value_label: format!("{:.0}", 600.0 + 80.0 * k as f64),
                })
                .collect(),
                note: Some("D demos, H delegations, F failures per sequence (means)".into()),
            }),
        ),
        (
            "calibration",
            Chart::Calibration(CalibrationChart {
                size: 480,
                title: "calibration on the validation split".into(),
                x_label: "predicted success probability".into(),
                y_label: "observed success rate".into(),
                series: vec![
                    CalibrationSeries {
                        name: "mlp".into(),
                        bins: bins(0.0),
                    },
                    CalibrationSeries {
                        name: "logistic".into(),
                        bins: bins(1.0),
                    },
                    CalibrationSeries {
                        name: "knn".into(),
                        bins: bins(-1.0),
                    },
                ],
            }),
        ),
        (
            "heatmap",
            Chart::Heatmap(Heatmap {
                cell: 24,
                title: "success of each skill on each task".into(),
                x_label: "task (ordered by family)".into(),
                y_label: "skill (learned on the task of that row)".into(),
                scale_label: "success rate".into(),
                values,
                groups: vec![
                    Group {
                        name: "a".into(),
                        len: 4,
                    },
                    Group {
                        name: "b".into(),
                        len: 5,
                    },
                    Group {
                        name: "c".into(),
                        len: 3,
                    },
                ],
            }),
        ),
        (
            "topdown",
            Chart::TopDown(TopDown {
                width: 640,
                title: "env2@0.0734,-0.0412".into(),
                board_m: 0.2,
                walls: vec![rect(0.0, 0.05, 0.08, 0.005), rect(-0.05, 0.0, 0.005, 0.04)],
                slot: rect(0.02, 0.03, 0.006, 0.006),
                estimate: rect(0.023, 0.028, 0.006, 0.006),
                path: vec![(0.023, 0.028), (0.023, 0.04), (0.02, 0.042), (0.02, 0.03)],
                footprint: Some(rect(0.02, 0.03, 0.005, 0.005)),
                waypoint_ends: vec![(0.023, 0.04), (0.02, 0.042), (0.02, 0.03)],
                targets: vec![(0.023, 0.045), (0.02, 0.045), (0.02, 0.03)],
                success: true,
            }),
        ),
    ]
}
