//! `ftarm fmeca`: the criticality outputs of the paper arm's FMECA, and bad input (one
//! `error:` line naming the item or row, exit 2, nothing written).

use crate::common;

use common::{assert_one_line_error, fixture, ftarm, scratch, stderr};

#[test]
fn sirts_fmeca_writes_the_table_and_the_matrix() {
    let dir = scratch("fmeca-sirts");
    let out = dir.join("out");
    let o = ftarm(&[
        "fmeca",
        &fixture("fmeca/sirts.json"),
        "--fmea",
        &fixture("fmea/sirts.json"),
        "--out",
        &out.display().to_string(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let md = std::fs::read_to_string(out.join("criticality.md")).unwrap();
    // motor-loss: β·α·λp·t = 1 · 0.333333 · 5e-6 · 8760 = 1.460e-2.
    assert!(
        md.contains("| motor-loss | Motor | III | 5e-6* | 0.333333 | 1 | 1.460e-2 |"),
        "{md}"
    );
    let svg = std::fs::read_to_string(out.join("criticality_matrix.svg")).unwrap();
    assert!(
        svg.starts_with("<svg") && svg.contains("motor-loss") && svg.contains("I (catastrophic)")
    );
    let csv = std::fs::read_to_string(out.join("criticality.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 27, "{csv}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("criticality.json")).unwrap())
            .unwrap();
    assert_eq!(json["modes"].as_array().unwrap().len(), 27);
}

#[test]
fn bad_fmeca_is_one_line_and_writes_nothing() {
    let dir = scratch("fmeca-bad");
    let text = std::fs::read_to_string(fixture("fmeca/sirts.json"))
        .unwrap()
        .replacen("\"alpha\": 0.5", "\"alpha\": 1.5", 1);
    let bad = dir.join("bad.json");
    std::fs::write(&bad, text).unwrap();
    let out = dir.join("out");
    let o = ftarm(&[
        "fmeca",
        &bad.display().to_string(),
        "--out",
        &out.display().to_string(),
    ]);
    assert_one_line_error(&o, &["Computer / computer-loss", "α = 1.5"]);
    assert!(!out.exists());
    let o = ftarm(&[
        "fmeca",
        &fixture("fmeca/sirts.json"),
        "--fmea",
        &fixture("fmea/actuators.json"),
        "--out",
        &out.display().to_string(),
    ]);
    assert_one_line_error(&o, &["undefined FMEA row `computer-loss`"]);
    assert!(!out.exists());
}
