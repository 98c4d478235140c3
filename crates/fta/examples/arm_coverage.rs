//! What the fault tolerance buys, on a first model of an n-joint arm: R(t) and the MTTF
//! with and without fault tolerance, with imperfect coverage (Amari–Dugan–Misra separable
//! method, `Analysis::probability_with_coverage`).
//!
//! - Without fault tolerance the task is lost at the first joint failure: top = OR(joints).
//! - With it, a first joint failure that is covered (detected within the deadline, isolated
//!   to the right joint, accommodated) keeps the task; a second one loses it, and so does an
//!   uncovered one: top = 2-of-n, coverage c per joint.
//!
//! The coverages are the campaigns' figures of docs/fdi.md (not re-run here): the paper's 5R
//! arm (the reference campaign, `cargo xtask campaign --runs 1000 --seed 1`): 667/667
//! effective faults detected within 50 ms, isolated 666/667, c = 666/667; the 7R xArm7
//! (fixtures/campaigns/xarm7.json, 1000 runs): 720/726 effective faults detected, isolated
//! 720/720, c = 720/726. P(accommodation succeeds) is NOT measured here and is taken as 1, so these
//! c are upper bounds. The joint failure rate λ = 1e-5 /h is ILLUSTRATIVE (no cited source).
//!
//! ```text
//! cargo run --release -p ftarm-fta --example arm_coverage
//! ```

use ftarm_fta::{Analysis, Options};

fn arm(n: usize, op: &str, k: u32, lambda: f64) -> Result<Analysis, ftarm_fta::FtaError> {
    let args: Vec<String> = (1..=n).map(|j| format!("\"joint{j}\"")).collect();
    let events: Vec<String> = (1..=n)
        .map(|j| format!(r#"{{"name": "joint{j}", "lambda": {lambda}}}"#))
        .collect();
    let json = format!(
        r#"{{"name": "{n}-joint arm", "gates": [{{"name": "task lost", "op": "{op}", "k": {k}, "args": [{}]}}],
            "basic_events": [{}]}}"#,
        args.join(", "),
        events.join(", ")
    );
    Analysis::new(ftarm_fta::load_json_str("arm", &json)?, Options::default())
}

fn main() -> Result<(), ftarm_fta::FtaError> {
    let lambda = 1e-5; // illustrative
    for (label, n, c) in [
        ("paper's 5R arm", 5, 666.0 / 667.0),
        ("7R xArm7", 7, 720.0 / 726.0),
    ] {
        let plain = arm(n, "or", 1, lambda)?;
        let ft = arm(n, "atleast", 2, lambda)?;
        let cov = vec![c; n];
        println!("{label}: n = {n}, λ = {lambda:e}/h (illustrative), coverage c = {c:.6}");
        println!(
            "  MTTF without FT {:.0} h, with FT {:.0} h (closed form 1/(nλ) + c/((n−1)λ) = {:.0} h)",
            plain.mttf()?,
            ft.mttf_with_coverage(&cov)?,
            1.0 / (n as f64 * lambda) + c / ((n as f64 - 1.0) * lambda)
        );
        for t in [1000.0, 8760.0, 20000.0, 50000.0] {
            println!(
                "  R({t:>6} h): without FT {:.6}, with FT {:.6}, with perfect coverage {:.6}",
                1.0 - plain.probability_at(t),
                1.0 - ft.probability_with_coverage(&cov, t)?,
                1.0 - ft.probability_at(t)
            );
        }
    }
    Ok(())
}
