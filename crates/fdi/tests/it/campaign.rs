//! Campaign specs: validation errors, determinism and coverage of the run plan.

use crate::common;

use common::*;
use ftarm_fdi::{ArmLimits, CampaignSpec, FaultKind, FdiError};
use std::collections::BTreeMap;

fn arm() -> ArmLimits {
    paper_arm_limits()
}

#[test]
fn reference_spec_is_valid_on_the_paper_arm() {
    reference_campaign(1000, 1).validate(&arm()).unwrap();
}

#[test]
fn negative_magnitude_is_a_typed_error() {
    let mut s = reference_campaign(10, 1);
    s.families[1].magnitude = [-0.1, 0.5];
    let e = s.validate(&arm()).unwrap_err();
    assert!(
        matches!(e, FdiError::NegativeMagnitude { family: 1, magnitude, .. } if magnitude == -0.1),
        "{e}"
    );
}

#[test]
fn joint_six_on_a_five_joint_arm_is_a_typed_error() {
    // Joint 6 in the file is index 5 in Rust.
    let text = serde_json::to_string(&reference_campaign(10, 1))
        .unwrap()
        .replacen("\"joints\":[1,2,3,4,5]", "\"joints\":[2,6]", 1);
    let s = CampaignSpec::from_json_str(&text).unwrap();
    let e = s.validate(&arm()).unwrap_err();
    assert!(
        matches!(e, FdiError::JointOutOfRange { joint: 6, dof: 5 }),
        "{e}"
    );
    assert!(e.to_string().contains("joint 6"));
    // Joint 0 does not exist either: refused when the file is read.
    let text = text.replacen("[2,6]", "[0]", 1);
    assert!(matches!(
        CampaignSpec::from_json_str(&text).unwrap_err(),
        FdiError::Json { .. }
    ));
}

#[test]
fn onset_past_the_end_is_a_typed_error() {
    let mut s = reference_campaign(10, 1);
    s.families[2].onset_s = [0.5, 1.2];
    let e = s.validate(&arm()).unwrap_err();
    assert!(
        matches!(e, FdiError::OnsetPastEnd { onset_s, duration_s } if onset_s == 1.2 && duration_s == 1.2)
    );
}

#[test]
fn other_bad_fields_are_refused() {
    let base = reference_campaign(10, 1);
    let mut bad = Vec::new();
    let mut s = base.clone();
    s.runs = 0;
    bad.push(s);
    let mut s = base.clone();
    s.dt_s = f64::NAN;
    bad.push(s);
    let mut s = base.clone();
    s.families[0].magnitude = [5.0, 11.0]; // beyond the ±10 V amplifier
    bad.push(s);
    let mut s = base.clone();
    s.families[1].magnitude = [0.5, 1.5]; // more than all of the gain
    bad.push(s);
    let mut s = base.clone();
    s.families[0].magnitude = [5.0, 2.0]; // min above max
    bad.push(s);
    let mut s = base.clone();
    s.families[0].joints.clear();
    bad.push(s);
    let mut s = base.clone();
    s.deadline_s = 0.0;
    bad.push(s);
    for (i, s) in bad.iter().enumerate() {
        assert!(s.validate(&arm()).is_err(), "case {i} accepted");
    }
    assert!(matches!(
        bad[2].validate(&arm()).unwrap_err(),
        FdiError::MagnitudeOutOfRange { max, .. } if max == 10.0
    ));
}

#[test]
fn runs_are_reproducible_and_cover_every_cell() {
    // Each run depends on (seed, id) only; 18 slots per cycle (15 cells + 3 fault-free), so
    // 180 runs give every cell exactly 10 runs and 30 fault-free runs.
    let s = reference_campaign(180, 42);
    let a: Vec<_> = (0..s.runs).map(|i| s.run(i)).collect();
    let b: Vec<_> = (0..s.runs).rev().map(|i| s.run(i)).collect();
    assert!(a.iter().eq(b.iter().rev()));
    let mut cells: BTreeMap<(Option<FaultKind>, Option<usize>), usize> = BTreeMap::new();
    for r in &a {
        *cells
            .entry((r.fault.map(|f| f.kind), r.fault.map(|f| f.joint)))
            .or_default() += 1;
        if let Some(f) = r.fault {
            let fam = s.families.iter().find(|fam| fam.kind == f.kind).unwrap();
            assert!(f.onset_s >= fam.onset_s[0] && f.onset_s <= fam.onset_s[1]);
            let m = f.magnitude.abs();
            assert!(m >= fam.magnitude[0] && m <= fam.magnitude[1]);
            assert!(fam.signed || f.magnitude >= 0.0);
        }
    }
    assert_eq!(cells.len(), 16);
    assert_eq!(cells[&(None, None)], 30);
    assert!(
        cells
            .iter()
            .filter(|(k, _)| k.0.is_some())
            .all(|(_, &n)| n == 10)
    );
    // Another seed gives other draws.
    let t = reference_campaign(180, 43);
    assert_ne!(s.run(0), t.run(0));
    // Signs are mixed for the signed families.
    let signs: Vec<bool> = a
        .iter()
        .filter_map(|r| r.fault.filter(|f| f.kind == FaultKind::EncoderOffset))
        .map(|f| f.magnitude > 0.0)
        .collect();
    assert!(signs.contains(&true) && signs.contains(&false));
}
