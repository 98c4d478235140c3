//! The task of long fault-free runs ([`ftarm_fdi::task`]) and the monitored loop that follows
//! it: the reference's derivatives against finite differences, its waypoints inside the limits,
//! and the arm actually moving and settling on the waypoints.

use crate::common::reference_campaign;
use ftarm_control::Arm;
use ftarm_fdi::task::{LIMIT_MARGIN_RAD, TaskSpec};
use ftarm_fdi::{CampaignSetup, CampaignSpec};

fn spec() -> TaskSpec {
    TaskSpec {
        amplitude_deg: 15.0,
        move_s: [1.0, 2.0],
        hold_s: [1.0, 2.0],
    }
}

#[test]
fn the_reference_is_smooth_and_its_derivatives_are_its_derivatives() {
    let q_e = [0.3, -0.2, 1.0];
    let lim = [(-1.0, 1.0), (-0.3, 0.6), (f64::NEG_INFINITY, f64::INFINITY)];
    let task = spec().draw(11, &q_e, &lim, 60.0);
    assert!(task.moves() >= 15, "{} moves in 60 s", task.moves());
    let (mut q, mut qd, mut qdd) = ([0.0; 3], [0.0; 3], [0.0; 3]);
    let (mut a, mut ad, mut add) = ([0.0; 3], [0.0; 3], [0.0; 3]);
    let (mut b, mut bd, mut bdd) = ([0.0; 3], [0.0; 3], [0.0; 3]);
    let h = 1e-6;
    let mut moved = 0.0f64;
    for k in 0..6000 {
        let t = 0.01 * k as f64 + 0.003;
        task.sample(t, &mut q, &mut qd, &mut qdd);
        task.sample(t - h, &mut a, &mut ad, &mut add);
        task.sample(t + h, &mut b, &mut bd, &mut bdd);
        for j in 0..3 {
            // Central differences: O(h²) truncation, O(ε/h) rounding.
            assert!(
                (qd[j] - (b[j] - a[j]) / (2.0 * h)).abs() < 1e-6,
                "θ̇ at t = {t}"
            );
            assert!(
                (qdd[j] - (bd[j] - ad[j]) / (2.0 * h)).abs() < 1e-5,
                "θ̈ at t = {t}"
            );
            // Inside the limits less the margin, and within the amplitude of θe.
            let (lo, hi) = lim[j];
            assert!(q[j] >= lo + LIMIT_MARGIN_RAD - 1e-12 && q[j] <= hi - LIMIT_MARGIN_RAD + 1e-12);
            assert!((q[j] - q_e[j]).abs() <= 15f64.to_radians() + 1e-12);
            moved = moved.max((q[j] - q_e[j]).abs());
        }
    }
    assert!(moved > 5f64.to_radians(), "the task moves: {moved} rad");
    // It starts holding at θe, at rest.
    task.sample(0.0, &mut q, &mut qd, &mut qdd);
    assert_eq!((q, qd, qdd), (q_e, [0.0; 3], [0.0; 3]));
    // Same seed, same task; another seed, another one.
    assert_eq!(task, spec().draw(11, &q_e, &lim, 60.0));
    assert_ne!(task, spec().draw(12, &q_e, &lim, 60.0));
}

#[test]
fn a_bad_task_is_refused_by_name() {
    for (t, field) in [
        (
            TaskSpec {
                amplitude_deg: -1.0,
                ..spec()
            },
            "task.amplitude_deg",
        ),
        (
            TaskSpec {
                amplitude_deg: f64::NAN,
                ..spec()
            },
            "task.amplitude_deg",
        ),
        (
            TaskSpec {
                move_s: [0.0, 1.0],
                ..spec()
            },
            "task.move_s",
        ),
        (
            TaskSpec {
                hold_s: [2.0, 1.0],
                ..spec()
            },
            "task.hold_s",
        ),
    ] {
        let e = t.validate().unwrap_err().to_string();
        assert!(e.contains(field), "{e}");
    }
}

/// The paper's arm following a 20-s task with the nominal model: the arm goes where the task
/// says (within 0.5° at the end of every hold), and the default monitor stays quiet.
#[test]
fn the_arm_follows_the_task_and_the_default_monitor_stays_quiet() {
    let arm = Arm::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/sirts.json"
    ))
    .unwrap();
    let spec = CampaignSpec {
        runs: 2,
        duration_s: 20.0,
        families: Vec::new(),
        fault_free_per_cycle: 1,
        task: Some(spec()),
        ..reference_campaign(2, 5)
    };
    let setup = CampaignSetup::new(&arm, &spec, None).unwrap();
    let n = setup.dof();
    let q_e = setup.design().op.q_e.clone();
    let limits: Vec<(f64, f64)> = arm
        .model()
        .limits()
        .iter()
        .map(|l| (l.min, l.max))
        .collect();
    for id in 0..2 {
        let run = spec.run_for(id, n);
        let task = spec
            .task
            .unwrap()
            .draw(run.task_seed.unwrap(), q_e.as_slice(), &limits, 20.0);
        let (mut r, mut rd, mut rdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        // At the end of each hold (the tick before the next move starts): the tracking error.
        let (mut worst_hold, mut holds, mut farthest, mut alarms) = (0.0f64, 0, 0.0f64, 0);
        let mut err_if_still: Option<f64> = None;
        setup
            .trace(&run, |tk| {
                task.sample(tk.t, &mut r, &mut rd, &mut rdd);
                let still = rd.iter().all(|v| *v == 0.0);
                if !still && let Some(e) = err_if_still.take() {
                    worst_hold = worst_hold.max(e);
                    holds += 1;
                }
                if still {
                    let e = (0..n).map(|j| (tk.q[j] - r[j]).abs()).fold(0.0, f64::max);
                    err_if_still = Some(e);
                    for j in 0..n {
                        farthest = farthest.max((tk.q[j] - q_e[j]).abs());
                    }
                }
                alarms += usize::from(tk.monitor.raised.is_some());
                true
            })
            .unwrap();
        assert!(holds >= 5, "run {id}: {holds} holds");
        assert!(
            worst_hold < 0.5f64.to_radians(),
            "run {id}: {worst_hold} rad off at a hold's end"
        );
        assert!(
            farthest > 5f64.to_radians(),
            "run {id}: held at most {farthest} rad from θe"
        );
        assert_eq!(alarms, 0, "run {id}: false alarms of the default monitor");
    }
}
