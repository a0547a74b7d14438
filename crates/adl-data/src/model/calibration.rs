//! Calibration: the reliability table (`calibration.csv`) and diagram (`calibration.png`, an
//! `adl-figures` chart) of the validation split, one series per model.

use adl_precond::metrics::CalibrationBin;

fn fmt_opt(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        String::new()
    }
}

/// The reliability table as CSV: `model,bin,lo,hi,count,mean_predicted,mean_observed` (empty
/// means for empty bins).
pub fn calibration_csv(series: &[(&str, &Vec<CalibrationBin>)]) -> String {
    let mut out = String::from("model,bin,lo,hi,count,mean_predicted,mean_observed\n");
    for (name, bins) in series {
        for (i, b) in bins.iter().enumerate() {
            out.push_str(&format!(
                "{name},{i},{},{},{},{},{}\n",
                b.lo,
                b.hi,
                b.count,
                fmt_opt(b.mean_predicted),
                fmt_opt(b.mean_observed)
            ));
        }
    }
    out
}

/// The reliability diagram of the validation split: observed success rate against the mean
/// predicted success, bin by bin, one series per model, the first series' bin counts as bars.
pub fn calibration_chart(series: &[(&str, &Vec<CalibrationBin>)]) -> adl_figures::Chart {
    let finite = |v: f64| v.is_finite().then_some(v);
    adl_figures::Chart::Calibration(adl_figures::CalibrationChart {
        size: 480,
        title: "calibration on the validation split".into(),
        x_label: "predicted success probability".into(),
        y_label: "observed success rate".into(),
        series: series
            .iter()
            .map(|(name, bins)| adl_figures::CalibrationSeries {
                name: name.to_string(),
                bins: bins
                    .iter()
                    .map(|b| adl_figures::CalibrationBin {
                        lo: b.lo,
                        hi: b.hi,
                        count: b.count,
                        mean_predicted: finite(b.mean_predicted),
                        mean_observed: finite(b.mean_observed),
                    })
                    .collect(),
            })
            .collect(),
    })
}
