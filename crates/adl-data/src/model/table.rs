//! The validation metrics as an aligned text table (what `adl train` prints).

use adl_precond::Comparison;

/// The validation metrics as an aligned text table (MLP vs baselines).
pub fn metrics_table(cmp: &Comparison) -> String {
    let mut out = format!(
        "validation split: {} pairs from {} unseen skills (training: {} pairs, {} skills), positives {:.1} %\n",
        cmp.validation_pairs,
        cmp.validation_skills,
        cmp.train_pairs,
        cmp.train_skills,
        100.0 * cmp.mlp.positive_fraction
    );
    out.push_str(&format!(
        "{:<20} {:>8} {:>9} {:>8} {:>11} {:>8} {:>8}\n",
        "model", "ROC AUC", "acc@0.5", "Brier", "Brier(rate)", "ECE", "logloss"
    ));
    let knn_name = format!("k-NN (k = {})", cmp.knn_k);
    let mut rows = vec![("MLP", &cmp.mlp)];
    if let Some(m) = &cmp.mlp_undescribed {
        rows[0].0 = "MLP (skill known)";
        rows.push(("MLP (skill unknown)", m));
    }
    rows.extend([("logistic", &cmp.logistic), (knn_name.as_str(), &cmp.knn)]);
    for (name, m) in rows {
        out.push_str(&format!(
            "{:<20} {:>8.4} {:>9.4} {:>8.4} {:>11.4} {:>8.4} {:>8.4}\n",
            name, m.roc_auc, m.accuracy, m.brier, m.brier_rate, m.ece, m.log_loss
        ));
    }
    out
}
