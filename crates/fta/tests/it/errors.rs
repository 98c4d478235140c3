//! Bad input: one error naming the element, never a panic; budgets refused before building.

use ftarm_fta::{Analysis, Budget, FtaError, Options};

fn tree(body: &str) -> String {
    format!(
        r#"<?xml version="1.0"?>
<opsa-mef>
<define-fault-tree name="t">
{body}
<define-basic-event name="a"><float value="0.1"/></define-basic-event>
<define-basic-event name="b"><float value="0.2"/></define-basic-event>
<define-basic-event name="c"><float value="0.3"/></define-basic-event>
</define-fault-tree>
</opsa-mef>"#
    )
}

fn analyse(xml: &str) -> Result<Analysis, FtaError> {
    let t = ftarm_fta::load_mef_str("t.xml", xml)?;
    Analysis::new(t, Options::default())
}

fn message(xml: &str) -> String {
    analyse(xml).expect_err("refused").to_string()
}

#[test]
fn gate_cycle_names_the_chain() {
    let xml = tree(
        r#"<define-gate name="top"><or><gate name="g1"/><basic-event name="a"/></or></define-gate>
<define-gate name="g1"><and><gate name="g2"/><basic-event name="b"/></and></define-gate>
<define-gate name="g2"><or><gate name="g1"/><basic-event name="c"/></or></define-gate>"#,
    );
    assert_eq!(message(&xml), "gate cycle: g1 → g2 → g1");
}

#[test]
fn undefined_event_names_the_gate() {
    let xml = tree(
        r#"<define-gate name="top"><or><event name="zz"/><basic-event name="a"/></or></define-gate>"#,
    );
    assert_eq!(message(&xml), "gate `top` refers to undefined event `zz`");
}

#[test]
fn probability_outside_unit_interval_names_the_event() {
    let xml = tree(
        r#"<define-gate name="top"><or><basic-event name="a"/><basic-event name="x"/></or></define-gate>
<define-basic-event name="x"><float value="1.5"/></define-basic-event>"#,
    );
    assert_eq!(
        message(&xml),
        "basic event `x`: probability at t = 8760 = 1.5 is outside [0, 1]"
    );
    let neg = tree(
        r#"<define-gate name="top"><or><basic-event name="a"/><basic-event name="x"/></or></define-gate>
<define-basic-event name="x"><exponential><float value="-1e-3"/><system-mission-time/></exponential></define-basic-event>"#,
    );
    assert!(message(&neg).contains("basic event `x`: rate λ of exponential = -0.001"));
}

#[test]
fn k_larger_than_the_arguments_names_the_gate() {
    let xml = tree(
        r#"<define-gate name="vote"><atleast min="4"><basic-event name="a"/><basic-event name="b"/><basic-event name="c"/></atleast></define-gate>"#,
    );
    assert_eq!(
        message(&xml),
        "gate `vote`: <atleast min=\"4\"> needs 1 ≤ k ≤ n, with n = 3 arguments"
    );
}

#[test]
fn malformed_xml_names_the_file_and_position() {
    let m = message("<opsa-mef><define-fault-tree name=\"t\"></opsa-mef>");
    assert!(m.starts_with("t.xml: malformed XML: "), "{m}");
    assert!(m.contains("1:"), "position in {m}");
}

#[test]
fn unsupported_element_names_the_element_and_line() {
    let xml = tree(
        r#"<define-gate name="top"><majority><basic-event name="a"/></majority></define-gate>"#,
    );
    assert_eq!(
        message(&xml),
        "t.xml:4: <majority>: <majority> is not a formula or an event reference (in gate `top`)"
    );
}

#[test]
fn several_tops_ask_for_one_and_unknown_top_is_named() {
    let xml = tree(
        r#"<define-gate name="g1"><or><basic-event name="a"/><basic-event name="b"/></or></define-gate>
<define-gate name="g2"><or><basic-event name="b"/><basic-event name="c"/></or></define-gate>"#,
    );
    assert_eq!(
        message(&xml),
        "top event: 2 gates are used by no other (g1, g2): name one"
    );
    let t = ftarm_fta::load_mef_str("t.xml", &xml).unwrap();
    let o = Options {
        top: Some("g9".into()),
        ..Options::default()
    };
    assert_eq!(
        Analysis::new(t, o).unwrap_err().to_string(),
        "top event: no gate named `g9`"
    );
}

#[test]
fn duplicate_definition_is_refused() {
    let xml = tree(
        r#"<define-gate name="top"><or><basic-event name="a"/></or></define-gate>
<define-basic-event name="a"><float value="0.5"/></define-basic-event>"#,
    );
    assert_eq!(message(&xml), "basic event `a` is defined twice");
}

#[test]
fn bdd_budget_is_refused_before_it_is_exceeded() {
    // A 10-of-20 vote needs far more than 20 nodes.
    let args: String = (0..20)
        .map(|i| format!(r#"<basic-event name="e{i}"/>"#))
        .collect();
    let events: String = (0..20)
        .map(|i| {
            format!(r#"<define-basic-event name="e{i}"><float value="0.1"/></define-basic-event>"#)
        })
        .collect();
    let xml = format!(
        r#"<opsa-mef><define-fault-tree name="v"><define-gate name="top"><atleast min="10">{args}</atleast></define-gate>{events}</define-fault-tree></opsa-mef>"#
    );
    let t = ftarm_fta::load_mef_str("v.xml", &xml).unwrap();
    let o = Options {
        budget: Budget {
            max_bdd_nodes: 20,
            ..Budget::default()
        },
        ..Options::default()
    };
    let e = Analysis::new(t.clone(), o).unwrap_err();
    assert_eq!(
        e.to_string(),
        "budget exceeded: BDD nodes needs more than 20 (raise the budget or simplify the tree)"
    );
    // With the default budget it is built: the BDD of a k-of-n vote has k·(n − k + 1) = 110
    // decision nodes.
    let a = Analysis::new(t, Options::default()).unwrap();
    assert_eq!(a.bdd_size(), 110);
}

#[test]
fn enumeration_and_input_budgets_are_checked_first() {
    let xml = tree(
        r#"<define-gate name="top"><or><basic-event name="a"/><basic-event name="b"/><basic-event name="c"/></or></define-gate>"#,
    );
    let a = analyse(&xml).unwrap();
    let mcs = a.minimal_cut_sets().unwrap();
    assert!(matches!(
        mcs.enumerate(2),
        Err(FtaError::Budget {
            what: "enumerated products",
            limit: 2
        })
    ));
    let dir = std::env::temp_dir().join("ftarm-fta-budget");
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("big.xml");
    std::fs::write(&p, &xml).unwrap();
    let small = Budget {
        max_input_bytes: 10,
        ..Budget::default()
    };
    assert!(matches!(
        ftarm_fta::load_path(&p, &small),
        Err(FtaError::Budget {
            what: "input bytes",
            ..
        })
    ));
}

#[test]
fn json_form_errors_name_the_field() {
    let bad = r#"{"gates": [{"name": "top", "op": "and", "args": ["a", "q"]}],
                  "basic_events": [{"name": "a", "probability": 0.1}]}"#;
    assert_eq!(
        ftarm_fta::load_json_str("t.json", bad)
            .unwrap_err()
            .to_string(),
        "gate `top` refers to undefined event `q`"
    );
    let two = r#"{"gates": [{"name": "top", "op": "or", "args": ["a"]}],
                  "basic_events": [{"name": "a", "probability": 0.1, "lambda": 1e-3}]}"#;
    assert_eq!(
        ftarm_fta::load_json_str("t.json", two)
            .unwrap_err()
            .to_string(),
        "basic event `a`: give exactly one of `probability`, `lambda`, `glm`"
    );
    let typo = r#"{"gates": [], "basic_event": []}"#;
    assert!(
        ftarm_fta::load_json_str("t.json", typo)
            .unwrap_err()
            .to_string()
            .starts_with("t.json: unknown field `basic_event`")
    );
}

#[test]
fn long_chains_are_handled_or_refused_without_overflow() {
    // A 20 000-gate chain: built iteratively (no recursion along gates).
    let n = 20_000;
    let mut gates = String::new();
    for i in 0..n {
        let next = if i + 1 < n {
            format!(r#"<gate name="g{}"/>"#, i + 1)
        } else {
            r#"<basic-event name="c"/>"#.to_string()
        };
        gates.push_str(&format!(
            r#"<define-gate name="g{i}"><or>{next}<basic-event name="a"/></or></define-gate>"#
        ));
    }
    let a = analyse(&tree(&gates)).unwrap();
    assert!(a.is_coherent());
    assert!((a.probability() - (1.0 - 0.9 * 0.7)).abs() < 1e-15);
    // A 5 000-deep parameter chain is refused before any evaluation.
    let mut params =
        String::from(r#"<define-parameter name="p0"><float value="0.1"/></define-parameter>"#);
    for i in 1..5000 {
        params.push_str(&format!(
            r#"<define-parameter name="p{i}"><parameter name="p{}"/></define-parameter>"#,
            i - 1
        ));
    }
    let body = format!(
        r#"<define-gate name="top"><or><basic-event name="x"/></or></define-gate>
<define-basic-event name="x"><parameter name="p4999"/></define-basic-event>{params}"#
    );
    let m = message(&tree(&body));
    assert!(m.contains("chain of more than 1000 parameters"), "{m}");
}

#[test]
fn too_many_events_are_refused_before_the_bdd() {
    let args: String = (0..50)
        .map(|i| format!(r#"<basic-event name="e{i}"/>"#))
        .collect();
    let events: String = (0..50)
        .map(|i| {
            format!(r#"<define-basic-event name="e{i}"><float value="0.1"/></define-basic-event>"#)
        })
        .collect();
    let xml = format!(
        r#"<opsa-mef><define-fault-tree name="w"><define-gate name="top"><and>{args}</and></define-gate>{events}</define-fault-tree></opsa-mef>"#
    );
    let t = ftarm_fta::load_mef_str("w.xml", &xml).unwrap();
    let o = Options {
        budget: Budget {
            max_events: 49,
            ..Budget::default()
        },
        ..Options::default()
    };
    assert_eq!(
        Analysis::new(t, o).unwrap_err().to_string(),
        "budget exceeded: basic events under the top needs more than 49 (raise the budget or simplify the tree)"
    );
}

#[test]
fn deeply_nested_formulas_are_refused_not_overflowed() {
    let n = 100_000;
    let xml = tree(&format!(
        r#"<define-gate name="top">{}<basic-event name="a"/>{}</define-gate>"#,
        "<and>".repeat(n),
        "</and>".repeat(n)
    ));
    let m = message(&xml);
    assert!(
        m.contains("<and>: formulas or expressions nested deeper than 256"),
        "{m}"
    );
}
