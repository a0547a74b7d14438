//! The evaluation's tables as CSV (header row, one record per line): the figure's points and
//! the CBA grid.

use anyhow::{Context, Result};

use super::report::{CbaGrid, Point};

/// The CBA grid as CSV: one row per threshold, `theta`, then the mean cost at each level
/// (`cost_at_K` columns) and over all levels.
pub fn cba_grid_csv(grid: &CbaGrid) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header = vec!["theta".to_string()];
    header.extend(grid.levels.iter().map(|l| format!("cost_at_{l}")));
    header.push("mean_over_levels".to_string());
    w.write_record(&header)?;
    for (theta, row) in grid.thetas.iter().zip(&grid.mean_cost) {
        let mut record = vec![theta.to_string()];
        record.extend(row.iter().map(|c| format!("{c:.3}")));
        record.push(format!(
            "{:.3}",
            row.iter().sum::<f64>() / row.len().max(1) as f64
        ));
        w.write_record(&record)?;
    }
    w.into_inner().context("cannot render CSV")
}

/// The figure's data as CSV with a header row.
pub fn points_csv(points: &[Point]) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for p in points {
        w.serialize(p)?;
    }
    w.into_inner().context("cannot render CSV")
}
