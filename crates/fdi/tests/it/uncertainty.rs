//! Model uncertainty in campaigns: the true arm drawn apart from the monitor's model.

use crate::common;

use common::*;
use ftarm_control::Arm;
use ftarm_fdi::{
    CampaignSetup, FdiError, PayloadSpec, RunRecord, RunnerOptions, UncertaintySpec, run_campaign,
};
use ftarm_kinematics::Robot;
use proptest::prelude::*;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn paper_arm() -> Arm {
    Arm::from_file(root().join("fixtures/sirts.json")).unwrap()
}

fn scratch(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("fdi_uncertainty")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The lines of a runs file, sorted by run id (workers finish in any order).
fn sorted_lines(path: &Path) -> Vec<String> {
    let mut lines: Vec<(u64, String)> = std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).unwrap();
            (v["id"].as_u64().unwrap(), l.to_owned())
        })
        .collect();
    lines.sort();
    lines.into_iter().map(|(_, l)| l).collect()
}

/// Runs `spec` (calibrated as the CLI does) into `dir` and returns its sorted runs lines.
fn run_calibrated(arm: &Arm, spec: &ftarm_fdi::CampaignSpec, dir: &Path) -> Vec<String> {
    let setup = CampaignSetup::new(arm, spec, None).unwrap();
    let setup = if spec.calibration.runs > 0 {
        let (_, monitor) = setup.calibrate(&spec.calibration).unwrap();
        setup.with_monitor(monitor)
    } else {
        setup
    };
    let limits = CampaignSetup::limits(arm);
    let opts = RunnerOptions {
        jobs: Some(2),
        ..RunnerOptions::default()
    };
    let out = run_campaign(spec, &limits, dir, &opts, |r| setup.simulate(r), &|_, _| {}).unwrap();
    sorted_lines(&out.runs_path)
}

/// The golden: the first 40 runs of the reference campaign (its seed, its calibration), minted
/// from the code before model uncertainty existed (commit a41c274). `FTARM_MINT=1` rewrites it.
const GOLDEN: &str = "fixtures/campaigns/golden/reference-40.runs.jsonl";

#[test]
fn reference_campaign_without_the_block_is_bit_identical_to_the_golden() {
    let spec = reference_campaign(40, 1);
    let lines = run_calibrated(&paper_arm(), &spec, &scratch("golden"));
    let text: String = lines.iter().map(|l| format!("{l}\n")).collect();
    let path = root().join(GOLDEN);
    if std::env::var_os("FTARM_MINT").is_some() {
        std::fs::write(&path, &text).unwrap();
    }
    let golden = std::fs::read_to_string(&path).unwrap();
    assert!(text == golden, "runs differ from {GOLDEN}");
}

/// Every figure uncertain by `level`, a 0–0.5 kg payload 5 cm out along the tool's z, a third
/// of the runs with smooth friction, some encoder and current noise.
fn block(level: f64) -> UncertaintySpec {
    UncertaintySpec {
        mass_rel: level,
        com_rel: level,
        inertia_rel: level,
        payload: Some(PayloadSpec {
            mass_kg: [0.0, 0.5],
            offset_m: [0.0, 0.0, 0.05],
            offset_spread_m: 0.01,
        }),
        viscous_rel: level,
        coulomb_rel: level,
        smooth_friction_probability: 1.0 / 3.0,
        torque_constant_rel: level,
        amplifier_gain_rel: level,
        gear_ratio_rel: level,
        rotor_inertia_rel: level,
        encoder_noise_std_rad: Some([0.0, 2e-4]),
        current_noise_std_a: Some([0.0, 0.01]),
    }
}

fn uncertain_campaign(runs: usize) -> ftarm_fdi::CampaignSpec {
    let mut spec = reference_campaign(runs, 11);
    spec.calibration.runs = 0;
    spec.uncertainty = Some(block(0.05));
    spec
}

#[test]
fn the_block_adds_one_draw_and_changes_nothing_else_of_a_run() {
    let with = uncertain_campaign(60);
    let mut without = with.clone();
    without.uncertainty = None;
    for id in 0..60 {
        let (a, b) = (with.run_for(id, 5), without.run_for(id, 5));
        assert_eq!(a.fault, b.fault);
        assert_eq!(a.start_offset_rad, b.start_offset_rad);
        assert_eq!(a.noise_seed, b.noise_seed);
        assert!(b.model.is_none());
        let d = a.model.expect("a draw with the block");
        assert_eq!((d.links.len(), d.drives.len()), (5, 5));
        // Drawn again, the same; another run, another draw.
        assert_eq!(Some(&d), with.run_for(id, 5).model.as_ref());
        assert_ne!(Some(&d), with.run_for((id + 1) % 60, 5).model.as_ref());
    }
}

#[test]
fn runs_record_their_draw_and_replay_alone_to_the_same_line() {
    let arm = paper_arm();
    let spec = uncertain_campaign(12);
    let dir = scratch("replay");
    let lines = run_calibrated(&arm, &spec, &dir);
    let setup = CampaignSetup::new(&arm, &spec, None).unwrap();
    let mut smooth = 0;
    for line in &lines {
        let rec: RunRecord = serde_json::from_str(line).unwrap();
        let draw = rec.model_draw.clone().expect("the run's draw is recorded");
        assert_eq!(Some(&draw), spec.run_for(rec.id, 5).model.as_ref());
        smooth += usize::from(draw.smooth_friction);
        // Replayed alone (a fresh setup, one run): the same line, byte for byte.
        let again = setup.replay(rec.id).unwrap();
        assert_eq!(&serde_json::to_string(&again).unwrap(), line);
        // The true arm rebuilt from the recorded draw alone has the drawn masses.
        let plant = setup.plant(&draw).unwrap();
        for j in 0..4 {
            let m = arm.model().link_mass(j) * draw.links[j].mass;
            assert!((plant.model.link_mass(j) - m).abs() <= 1e-12 * m.max(1.0));
        }
    }
    assert!(
        smooth > 0 && smooth < lines.len(),
        "{smooth} smooth of {}",
        lines.len()
    );
}

#[test]
fn a_campaign_with_uncertainty_runs_the_same_sharded() {
    let arm = paper_arm();
    let spec = uncertain_campaign(6);
    let whole = run_calibrated(&arm, &spec, &scratch("whole"));
    let setup = CampaignSetup::new(&arm, &spec, None).unwrap();
    let limits = CampaignSetup::limits(&arm);
    let mut parts = Vec::new();
    for k in 1..=2 {
        let opts = RunnerOptions {
            jobs: Some(1),
            shard: Some(format!("{k}/2").parse().unwrap()),
            ..RunnerOptions::default()
        };
        let dir = scratch(&format!("shard{k}"));
        let out = run_campaign(
            &spec,
            &limits,
            &dir,
            &opts,
            |r| setup.simulate(r),
            &|_, _| {},
        )
        .unwrap();
        parts.extend(sorted_lines(&out.runs_path));
    }
    parts.sort_by_key(|l| serde_json::from_str::<serde_json::Value>(l).unwrap()["id"].as_u64());
    assert_eq!(parts, whole);
}

fn field_of(e: FdiError) -> String {
    match e {
        FdiError::Invalid { field, .. } => field,
        other => panic!("not an Invalid error: {other}"),
    }
}

#[test]
fn bad_blocks_are_refused_by_name_before_any_run() {
    let arm = paper_arm();
    type Mutation = Box<dyn Fn(&mut UncertaintySpec)>;
    let cases: Vec<(&str, Mutation)> = vec![
        ("uncertainty.mass_rel", Box::new(|u| u.mass_rel = 1.0)),
        ("uncertainty.mass_rel", Box::new(|u| u.mass_rel = -0.1)),
        ("uncertainty.inertia_rel", Box::new(|u| u.inertia_rel = 1.5)),
        ("uncertainty.com_rel", Box::new(|u| u.com_rel = f64::NAN)),
        (
            "uncertainty.viscous_rel",
            Box::new(|u| u.viscous_rel = -0.01),
        ),
        (
            "uncertainty.gear_ratio_rel",
            Box::new(|u| u.gear_ratio_rel = 1.0),
        ),
        (
            "uncertainty.smooth_friction_probability",
            Box::new(|u| u.smooth_friction_probability = 1.2),
        ),
        (
            "uncertainty.encoder_noise_std_rad",
            Box::new(|u| u.encoder_noise_std_rad = Some([2e-4, 1e-4])),
        ),
        (
            "uncertainty.current_noise_std_a",
            Box::new(|u| u.current_noise_std_a = Some([-1.0, 1.0])),
        ),
        (
            "uncertainty.payload.mass_kg",
            Box::new(|u| u.payload.as_mut().unwrap().mass_kg = [-0.5, 1.0]),
        ),
    ];
    for (field, bad) in cases {
        let mut spec = uncertain_campaign(4);
        bad(spec.uncertainty.as_mut().unwrap());
        let limits = CampaignSetup::limits(&arm);
        assert_eq!(field_of(spec.validate(&limits).unwrap_err()), field);
        assert_eq!(
            field_of(CampaignSetup::new(&arm, &spec, None).unwrap_err()),
            field
        );
        // The runner refuses it too, before writing anything.
        let dir = scratch("refused");
        let r = run_campaign(
            &spec,
            &limits,
            &dir,
            &RunnerOptions::default(),
            |_| unreachable!(),
            &|_, _| {},
        );
        assert_eq!(field_of(r.unwrap_err()), field);
        assert!(!dir.join("runs.jsonl").exists());
    }
    // Read from JSON: an unknown field is refused too.
    let text = r#"{"runs": 1, "seed": 1, "duration_s": 1, "dt_s": 0.001, "deadline_s": 0.05,
        "families": [], "fault_free_per_cycle": 1, "uncertainty": {"mass": 0.1}}"#;
    assert!(ftarm_fdi::CampaignSpec::from_json_str(text).is_err());
}

/// A physical link keeps a positive-definite inertia under any level below 1 (Σ ⪰ 0); a
/// published one that breaks the triangle inequality (`triangle_inequality: false`) can lose
/// it, and the block is then refused naming the field.
#[test]
fn a_link_that_breaks_the_triangle_inequality_is_named() {
    let mut file = paper_arm().robot().description().clone();
    let link = file.joints[1].link.as_mut().unwrap();
    // Principal moments 0.01, 0.91, 1.1 (0.01 + 0.91 < 1.1): second moments σ = (1, 0.1,
    // −0.09), and I₁ = σ₂·f₂ + σ₃·f₃ goes negative for factors 0.5 and 1.5.
    link.inertia = [[0.01, 0.0, 0.0], [0.0, 0.91, 0.0], [0.0, 0.0, 1.1]];
    link.triangle_inequality = false;
    let robot = Robot::new(file).unwrap();
    let mut u = block(0.0);
    u.inertia_rel = 0.5;
    let e = u.check_arm(&robot).unwrap_err();
    assert_eq!(field_of(e), "uncertainty.inertia_rel");
    for ok in [0.0, 0.01] {
        u.inertia_rel = ok;
        u.check_arm(&robot).unwrap();
    }
}

fn assert_physical(i: &nalgebra::Matrix3<f64>) {
    let e = nalgebra::SymmetricEigen::new(*i).eigenvalues;
    let mut p = [e[0], e[1], e[2]];
    p.sort_by(f64::total_cmp);
    assert!(p[0] > 0.0, "not positive definite: {p:?}");
    assert!(
        p[0] + p[1] >= p[2] * (1.0 - 1e-12),
        "triangle inequality: {p:?}"
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    /// Any level below 1, any seed: the true arm is physical (masses > 0, inertias positive
    /// definite with the triangle inequality) on the 5R and on the UR5, and it is built.
    #[test]
    fn every_draw_is_physically_consistent(level in 0.0f64..0.99, seed in any::<u64>()) {
        for robot_file in ["fixtures/sirts.json", "fixtures/robots/ur5_assumed_motors.json"] {
            let arm = Arm::from_file(root().join(robot_file)).unwrap();
            let robot = arm.robot();
            let d = block(level).draw(seed, robot.dof());
            let truth = d.true_robot(robot).unwrap();
            let model = ftarm_dynamics::Model::new(&truth).unwrap();
            for j in 0..robot.dof() {
                let nominal = robot.link(j).unwrap();
                if nominal.mass > 0.0 {
                    prop_assert!(model.link_mass(j) > 0.0);
                }
                if j + 1 < robot.dof() {
                    let ratio = model.link_mass(j) / nominal.mass;
                    prop_assert!((ratio - d.links[j].mass).abs() < 1e-12);
                }
                assert_physical(&model.link_inertia(j));
                let a = (robot.actuator(j).unwrap(), truth.actuator(j).unwrap());
                prop_assert!((a.1.gear_ratio / a.0.gear_ratio - d.drives[j].gear_ratio).abs() < 1e-12);
            }
        }
    }
}

/// The payload alone (every level 0): the true arm's potential energy is the model's plus
/// that of a point mass at the payload's place, −m·gᵀ·p(θ) with p = X₀ₑ(θ)·offset (the tool
/// pose from the kinematics, an independent path); and with the level 0 and no payload the
/// true arm is the model to rounding.
#[test]
fn the_payload_is_a_point_mass_at_the_tool() {
    let arm = Arm::from_file(root().join("fixtures/robots/ur5_assumed_motors.json")).unwrap();
    let mut u = block(0.0);
    u.encoder_noise_std_rad = None;
    u.current_noise_std_a = None;
    let d = u.draw(3, 6);
    let p = d.payload.unwrap();
    assert!(p.mass_kg > 0.0);
    let truth = ftarm_dynamics::Model::new(&d.true_robot(arm.robot()).unwrap()).unwrap();
    let g = arm.model().gravity();
    for q in [
        [0.0; 6],
        [0.3, -1.1, 0.7, 0.2, -0.5, 1.3],
        [1.0, -0.4, -1.2, 2.0, 0.9, -2.5],
    ] {
        let x = arm.robot().chain().forward(&q).unwrap();
        let at = x * nalgebra::Point3::from(nalgebra::Vector3::from(p.offset_m));
        let expected =
            ftarm_dynamics::potential_energy(arm.model(), &q) - p.mass_kg * g.dot(&at.coords);
        let got = ftarm_dynamics::potential_energy(&truth, &q);
        assert!(
            (got - expected).abs() < 1e-9 * expected.abs().max(1.0),
            "{got} vs {expected}"
        );
    }
    let none = UncertaintySpec::default().draw(3, 6);
    let same = ftarm_dynamics::Model::new(&none.true_robot(arm.robot()).unwrap()).unwrap();
    for j in 0..6 {
        assert_eq!(same.link_mass(j), arm.model().link_mass(j));
        assert_eq!(same.link_com(j), arm.model().link_com(j));
        assert!(
            (same.link_inertia(j) - arm.model().link_inertia(j))
                .abs()
                .max()
                < 1e-15
        );
    }
}
