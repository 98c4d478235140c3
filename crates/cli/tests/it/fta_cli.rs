//! `cargo xtask fta`: results on SCRAM's two-train tree, and hostile input (issue 25): a gate
//! cycle, an undefined event, a probability outside [0, 1], k > n, malformed XML, a missing
//! file, bad options and a BDD over budget each give one `error:` line naming the element
//! and exit 2, within seconds.

use crate::common;

use common::{assert_one_line_error, ftarm, json_of, scratch, stderr};
use std::time::{Duration, Instant};

const TWO_TRAIN: &str = "../shared/data/fta/scram/fta/correct_tree_input_with_probs.xml";

fn tree(body: &str) -> String {
    format!(
        r#"<opsa-mef><define-fault-tree name="t">
{body}
<define-basic-event name="a"><float value="0.1"/></define-basic-event>
<define-basic-event name="b"><float value="0.2"/></define-basic-event>
</define-fault-tree></opsa-mef>"#
    )
}

fn run_on(name: &str, text: &str, extra: &[&str]) -> std::process::Output {
    let dir = scratch(name);
    let p = dir.join(format!("{name}.xml"));
    std::fs::write(&p, text).unwrap();
    let path = p.display().to_string();
    let mut args = vec!["fta", path.as_str()];
    args.extend_from_slice(extra);
    let t = Instant::now();
    let o = ftarm(&args);
    assert!(
        t.elapsed() < Duration::from_secs(20),
        "{name}: {:?}",
        t.elapsed()
    );
    o
}

#[test]
fn two_train_json_has_scrams_values() {
    let o = ftarm(&["fta", TWO_TRAIN, "--mcs", "--importance", "--json"]);
    let v = json_of(&o);
    assert!((v["probability"].as_f64().unwrap() - 0.646).abs() < 1e-12);
    assert_eq!(v["products"]["count"], "4");
    assert!((v["products"]["mcub"].as_f64().unwrap() - 0.766144).abs() < 1e-9);
    let imp = v["importance"].as_array().unwrap();
    let pump1 = imp.iter().find(|i| i["event"] == "PumpOne").unwrap();
    assert!((pump1["birnbaum"].as_f64().unwrap() - 0.51).abs() < 1e-12);
    assert!((pump1["rrw"].as_f64().unwrap() - 1.9).abs() < 1e-12);
}

#[test]
fn text_output_lists_the_cut_sets() {
    let o = ftarm(&["fta", TWO_TRAIN, "--mcs"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = String::from_utf8(o.stdout).unwrap();
    assert!(out.contains("P(top) = 6.460000e-1"), "{out}");
    assert!(out.contains("{ValveOne, ValveTwo}"), "{out}");
}

#[test]
fn gate_cycle() {
    let x = tree(
        r#"<define-gate name="top"><or><gate name="g"/><basic-event name="a"/></or></define-gate>
<define-gate name="g"><and><gate name="top"/><basic-event name="b"/></and></define-gate>"#,
    );
    assert_one_line_error(
        &run_on("cycle", &x, &["--top", "top"]),
        &["gate cycle: top → g → top"],
    );
}

#[test]
fn undefined_event() {
    let x = tree(r#"<define-gate name="top"><or><event name="ghost"/></or></define-gate>"#);
    assert_one_line_error(
        &run_on("undefined", &x, &[]),
        &[
            "undefined.xml",
            "gate `top` refers to undefined event `ghost`",
        ],
    );
}

#[test]
fn probability_outside_unit_interval() {
    let x = tree(
        r#"<define-gate name="top"><or><basic-event name="a"/><basic-event name="c"/></or></define-gate>
<define-basic-event name="c"><float value="-0.5"/></define-basic-event>"#,
    );
    assert_one_line_error(
        &run_on("prob", &x, &[]),
        &["basic event `c`", "-0.5", "[0, 1]"],
    );
}

#[test]
fn k_larger_than_n() {
    let x = tree(
        r#"<define-gate name="top"><atleast min="3"><basic-event name="a"/><basic-event name="b"/></atleast></define-gate>"#,
    );
    assert_one_line_error(
        &run_on("kofn", &x, &[]),
        &["gate `top`", "min=\"3\"", "n = 2"],
    );
}

#[test]
fn malformed_xml() {
    let o = run_on(
        "malformed",
        "<opsa-mef><define-gate name=\"x\"></opsa-mef>",
        &[],
    );
    assert_one_line_error(&o, &["malformed.xml", "malformed XML"]);
}

#[test]
fn missing_file_and_bad_options() {
    assert_one_line_error(
        &ftarm(&["fta", "/no/such/tree.xml"]),
        &["cannot read /no/such/tree.xml"],
    );
    assert_one_line_error(
        &ftarm(&["fta", TWO_TRAIN, "--mission-time=-3"]),
        &["--mission-time", "-3"],
    );
    assert_one_line_error(
        &ftarm(&["fta", TWO_TRAIN, "--top", "Nope"]),
        &["no gate named `Nope`"],
    );
    assert_one_line_error(&ftarm(&["fta"]), &["FILES"]);
}

#[test]
fn bdd_over_budget_is_refused() {
    let o = ftarm(&[
        "fta",
        "../shared/data/fta/aralia/das9701.xml",
        "--max-bdd-nodes",
        "50000",
    ]);
    assert_one_line_error(&o, &["das9701.xml", "budget exceeded: BDD nodes", "50000"]);
}

#[test]
fn mttf_of_constant_probabilities_is_reported_not_fatal() {
    let o = ftarm(&["fta", TWO_TRAIN, "--mission-time", "100", "--json"]);
    let v = json_of(&o);
    assert!(
        v["mttf"]["undefined"]
            .as_str()
            .unwrap()
            .contains("exponential")
    );
    assert_eq!(v["unavailability"].as_array().unwrap().len(), 11);
}

#[test]
fn deep_nesting_is_one_line_not_a_crash() {
    let n = 50_000;
    let x = tree(&format!(
        r#"<define-gate name="top">{}<basic-event name="a"/>{}</define-gate>"#,
        "<or>".repeat(n),
        "</or>".repeat(n)
    ));
    assert_one_line_error(
        &run_on("deep", &x, &[]),
        &["deep.xml", "nested deeper than 256"],
    );
}
