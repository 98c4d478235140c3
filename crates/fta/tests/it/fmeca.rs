//! The FMECA of the paper's robot (fixtures/fmeca/sirts.json) extends the FMEA rows of
//! fixtures/fmea/sirts.json: every row is covered, the severity classes follow the FMEA's S,
//! and, no rate citing a source, every figure is reported as illustrative.

use ftarm_fta::fmeca::{Fmeca, Severity, criticality_matrix_svg};
use std::collections::BTreeSet;

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

#[test]
fn sirts_fmeca_extends_the_fmea() {
    let fmea: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(format!("{ROOT}/fixtures/fmea/sirts.json")).unwrap(),
    )
    .unwrap();
    let rows: Vec<(String, u64)> = fmea["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            (
                r["id"].as_str().unwrap().to_string(),
                r["severity"].as_u64().unwrap(),
            )
        })
        .collect();
    let text = std::fs::read_to_string(format!("{ROOT}/fixtures/fmeca/sirts.json")).unwrap();
    let f = Fmeca::from_json_str("sirts.json", &text).unwrap();
    let ids: Vec<&str> = rows.iter().map(|(i, _)| i.as_str()).collect();
    f.validate(Some(&ids)).unwrap();
    let covered: BTreeSet<&str> = f
        .items
        .iter()
        .flat_map(|i| i.modes.iter().map(|m| m.fmea_row.as_str()))
        .collect();
    assert_eq!(covered, ids.iter().copied().collect());
    for it in &f.items {
        for m in &it.modes {
            let s = rows.iter().find(|(i, _)| *i == m.fmea_row).unwrap().1;
            let want = [Severity::IV, Severity::III, Severity::II, Severity::I][s as usize - 1];
            assert_eq!(m.severity, want, "{}", m.fmea_row);
        }
    }
    let r = f.report().unwrap();
    assert!(r.modes.iter().all(|m| m.illustrative));
    // Σ over modes of Cm = Σ over items of Σ_class Cr (each mode counted once).
    let total_cm: f64 = r.modes.iter().map(|m| m.cm).sum();
    let total_cr: f64 = r.items.iter().map(|i| i.cr.iter().sum::<f64>()).sum();
    assert!((total_cm - total_cr).abs() < 1e-15 * total_cm.max(1.0));
    let svg = criticality_matrix_svg(&r, "Sirts criticality matrix (illustrative rates)").unwrap();
    assert!(svg.contains("limit-inopportune"));
}
