//! The files of a figure: the evaluation's points turned into a chart ([`adl_figures`]), drawn
//! as SVG and PNG, beside the points as CSV and the whole report as JSON; and the same for the
//! cost study's small multiples.

use std::path::Path;

use adl_data::fsutil::{write_atomic, write_json};
use adl_figures::{Bar, BarChart, Chart, ErrorPoint, LineChart, Panels, Series};
use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};

use crate::evaluation::{
    EvaluationReport, Point, cba_grid_csv, costs_title, display_name, points_csv, shown_points,
};

/// How a figure shows its points.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ChartKind {
    /// Mean cost against the number of pre-trained skills, one line per policy (the paper's
    /// block-insertion figure).
    Lines,
    /// One bar per policy at the first pretraining level (the paper's Lego figure).
    Bars,
}

/// The block-insertion figure: mean realised total cost of the sequence (y) against the number
/// of pre-trained skills (x), one line per policy with its 95 % interval as error bars.
pub fn line_chart(points: &[Point], n_tasks: usize, title: Option<String>) -> LineChart {
    let mut policies: Vec<&str> = Vec::new();
    for p in points {
        if !policies.contains(&p.policy.as_str()) {
            policies.push(&p.policy);
        }
    }
    LineChart {
        width: 720,
        height: 440,
        title,
        x_label: "number of pre-trained skills".into(),
        y_label: format!("total cost of {n_tasks} tasks (mean, 95 % CI)"),
        series: policies
            .iter()
            .map(|policy| Series {
                name: display_name(policy),
                points: points
                    .iter()
                    .filter(|p| p.policy == *policy)
                    .map(|p| ErrorPoint {
                        x: p.pretrained as f64,
                        y: p.mean_cost,
                        low: p.ci95_low,
                        high: p.ci95_high,
                    })
                    .collect(),
            })
            .collect(),
        log_x: false,
    }
}

/// The bar plot of one pretraining level: the mean realised cost of each policy with its 95 %
/// interval, the mean demonstrations (D), delegations (H, to the human) and failures (F) per
/// sequence above each bar, the mean cost under its name.
pub fn bar_chart(points: &[Point], n_tasks: usize, title: String) -> BarChart {
    BarChart {
        width: 760,
        height: 460,
        title,
        y_label: format!("total cost of {n_tasks} tasks (mean, 95 % CI)"),
        bars: points
            .iter()
            .map(|p| Bar {
                name: display_name(&p.policy),
                value: p.mean_cost,
                low: p.ci95_low,
                high: p.ci95_high,
                above: vec![
                    format!("D {:.1}", p.mean_demos),
                    format!("H {:.1}", p.mean_delegations),
                    format!("F {:.1}", p.mean_failures),
                ],
                value_label: format!("{:.0}", p.mean_cost),
            })
            .collect(),
        note: Some("D demos, H delegations, F failures per sequence (means)".into()),
    }
}

/// The chart of a report: its compared policies (the CBA grid's extra thresholds left out) as
/// lines, or as bars at its first pretraining level titled with `domain_title`. A report of a
/// shifted world says so in the title (the lines have a title only then).
pub fn report_chart(report: &EvaluationReport, kind: ChartKind, domain_title: &str) -> Chart {
    let shown = shown_points(report);
    let c = &report.config;
    let shifted = c
        .shift
        .as_ref()
        .map(|s| format!("executed in a shifted world: {s}"));
    match kind {
        ChartKind::Lines => Chart::Lines(line_chart(
            &shown,
            c.n_tasks,
            shifted.map(|s| format!("{domain_title}, {s}")),
        )),
        ChartKind::Bars => {
            let level = c.pretrained_levels.first().copied().unwrap_or(0);
            let bars: Vec<Point> = shown
                .into_iter()
                .filter(|p| p.pretrained == level)
                .collect();
            let k = &c.costs;
            let mut title = format!(
                "{domain_title}: {} sets of {} tasks, {level} pre-trained, rob/hum/fail/demo {}/{}/{}/{}",
                c.sequences, c.n_tasks, k.rob, k.hum, k.fail, k.demo
            );
            if let Some(s) = shifted {
                title = format!("{title}, {s}");
            }
            Chart::Bars(bar_chart(&bars, c.n_tasks, title))
        }
    }
}

/// Write a figure's files into `out` (atomically): `figure.svg` and `figure.png` (the chart of
/// [`report_chart`]), `figure.csv` (the points shown), `cba-grid.csv` when the report has a
/// CBA grid, `report.json` (the report without its trace) and `trace.json` (the trace: each
/// sequence task by task, with the model's and the measured success tables; `view figure`
/// reads it).
pub fn write_figure(
    out: &Path,
    report: &EvaluationReport,
    kind: ChartKind,
    domain_title: &str,
) -> Result<()> {
    let chart = report_chart(report, kind, domain_title);
    write_chart(&out.join("figure"), &chart)?;
    write_atomic(&out.join("figure.csv"), &points_csv(&shown_points(report))?)?;
    if let Some(grid) = &report.cba_grid {
        write_atomic(&out.join("cba-grid.csv"), &cba_grid_csv(grid)?)?;
    }
    write_json(&out.join("trace.json"), &report.trace_file())?;
    write_json(&out.join("report.json"), &report.without_trace())
}

/// Draw `chart` to `<stem>.svg` and `<stem>.png` (atomically).
pub fn write_chart(stem: &Path, chart: &Chart) -> Result<()> {
    let svg = adl_figures::svg(chart).context("cannot draw the SVG")?;
    let png = adl_figures::png(chart).context("cannot draw the PNG")?;
    write_atomic(&stem.with_extension("svg"), svg.as_bytes())?;
    write_atomic(&stem.with_extension("png"), &png)
}

/// The cost study as small multiples: one [`line_chart`] per report, titled by its costs, two
/// per row.
pub fn cost_sweep_chart(reports: &[EvaluationReport]) -> Chart {
    Chart::Panels(Panels {
        columns: 2,
        panels: reports
            .iter()
            .map(|r| {
                line_chart(
                    &shown_points(r),
                    r.config.n_tasks,
                    Some(costs_title(&r.config.costs)),
                )
            })
            .collect(),
    })
}

/// Write the cost study into `out` (atomically): `costs.svg` and `costs.png` (the small
/// multiples), `costs.csv` (the points of every setting, a `costs` column first) and
/// `costs.json` (the reports).
pub fn write_cost_sweep(out: &Path, reports: &[EvaluationReport]) -> Result<()> {
    write_chart(&out.join("costs"), &cost_sweep_chart(reports))?;
    let mut csv = Vec::new();
    for (k, r) in reports.iter().enumerate() {
        let block = String::from_utf8(points_csv(&shown_points(r))?).context("CSV is UTF-8")?;
        let title = costs_title(&r.config.costs);
        for (line_no, line) in block.lines().enumerate() {
            if line_no == 0 {
                if k == 0 {
                    csv.push(format!("costs,{line}"));
                }
            } else {
                csv.push(format!("\"{title}\",{line}"));
            }
        }
    }
    let mut text = csv.join("\n");
    text.push('\n');
    write_atomic(&out.join("costs.csv"), text.as_bytes())?;
    let reports: Vec<EvaluationReport> = reports.iter().map(|r| r.without_trace()).collect();
    write_json(&out.join("costs.json"), &reports)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::evaluation::{EvaluationConfig, Point};

    fn point(level: usize, policy: &str, cost: f64) -> Point {
        Point {
            pretrained: level,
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

    fn report() -> EvaluationReport {
        EvaluationReport {
            config: EvaluationConfig {
                pretrained_levels: vec![0, 2],
                sequences: 14,
                policies: ["adl", "cba:0.2"].map(String::from).to_vec(),
                ..crate::testing::config()
            },
            points: vec![
                point(0, "adl", 700.0),
                point(0, "cba:0.2", 900.0),
                point(0, "cba:0.9", 950.0),
                point(2, "adl", 400.0),
                point(2, "cba:0.2", 500.0),
            ],
            executions: Vec::new(),
            cba_grid: None,
            replan: Vec::new(),
            work: Vec::new(),
            trace: Vec::new(),
        }
    }

    #[test]
    fn a_report_becomes_lines_of_its_compared_policies_or_bars_of_its_first_level() {
        let r = report();
        let Chart::Lines(lines) = report_chart(&r, ChartKind::Lines, "x") else {
            panic!("lines")
        };
        let names: Vec<&str> = lines.series.iter().map(|s| s.name.as_str()).collect();
        assert_eq!(
            names,
            ["ADL", "CBA (θ=0.2)"],
            "the grid's cba:0.9 is not shown"
        );
        assert_eq!(lines.series[0].points.len(), 2);
        assert_eq!(lines.y_label, "total cost of 20 tasks (mean, 95 % CI)");
        let Chart::Bars(bars) = report_chart(&r, ChartKind::Bars, "Lego") else {
            panic!("bars")
        };
        assert_eq!(bars.bars.len(), 2, "level 0 only");
        assert_eq!(bars.bars[1].above, ["D 1.0", "H 2.0", "F 0.5"]);
        assert!(
            bars.title
                .starts_with("Lego: 14 sets of 20 tasks, 0 pre-trained")
        );
        let Chart::Panels(p) = cost_sweep_chart(&[r.clone(), r]) else {
            panic!("panels")
        };
        assert_eq!(p.panels.len(), 2);
        assert_eq!(
            p.panels[0].title.as_deref(),
            Some("rob 10, hum 100, fail 100, demo 200")
        );
        assert_eq!(lines.title, None, "the nominal world's lines have no title");
    }

    #[test]
    fn a_shifted_world_is_named_in_the_chart_title() {
        let mut r = report();
        r.config.shift = Some("friction=0.6".parse().unwrap());
        let Chart::Lines(lines) = report_chart(&r, ChartKind::Lines, "Block insertion") else {
            panic!("lines")
        };
        assert_eq!(
            lines.title.as_deref(),
            Some("Block insertion, executed in a shifted world: friction=0.6")
        );
        let Chart::Bars(bars) = report_chart(&r, ChartKind::Bars, "Lego") else {
            panic!("bars")
        };
        assert!(
            bars.title
                .ends_with(", executed in a shifted world: friction=0.6"),
            "{}",
            bars.title
        );
    }

    #[test]
    fn the_figure_files_are_written_whole() {
        let dir = tempfile::tempdir().unwrap();
        write_figure(dir.path(), &report(), ChartKind::Lines, "x").unwrap();
        for f in [
            "figure.svg",
            "figure.png",
            "figure.csv",
            "report.json",
            "trace.json",
        ] {
            assert!(dir.path().join(f).is_file(), "{f}");
        }
        let csv = std::fs::read_to_string(dir.path().join("figure.csv")).unwrap();
        assert_eq!(csv.lines().count(), 1 + 4);
        write_cost_sweep(dir.path(), &[report(), report()]).unwrap();
        let csv = std::fs::read_to_string(dir.path().join("costs.csv")).unwrap();
        assert!(csv.starts_with("costs,pretrained,policy"));
        assert_eq!(csv.lines().count(), 1 + 2 * 4);
    }
}
