//! The two residuals on the same runs: the voltage-level fault-torque observer of the
//! detection stage ([`ftarm_fdi::Monitor`], inside the monitored loop) and the generalized-
//! momentum observer ([`MomentumMonitor`] at [`InputLevel::Voltage`]), fed the same ticks of
//! the paper's arm (fixtures/sirts.json) on its detection move θ0 = 0 → θe, 1 ms digital loop,
//! quantised encoders, with a fault from 3 s: the paper's amplifier 3 stuck at +5 V, an
//! additive 5 N·m on joint 2, an encoder offset of 2 mrad on joint 4.
//!
//! The fault-torque observer needs only the encoders and the voltages. The momentum observer
//! needs q̇ too; this arm logs none, so it is given either the simulator's true q̇ (a
//! tachometer) or the backward difference of the quantised encoder readings (what an
//! encoder-only arm offers). Its thresholds are calibrated on the fault-free run of the same
//! move (the runs are deterministic: before 3 s each fault run *is* that run, so this compares
//! detection, not false alarms). Figures are printed (`--nocapture`) and given in docs/fdi.md.

use crate::common;

use common::paper_detection;
use ftarm_control::{Arm, DesignOptions, design};
use ftarm_dynamics::{Fault, FaultKind, FaultSet, TorqueModel};
use ftarm_fdi::{
    InputHold, InputLevel, LoopOptions, MomentumChannel, MomentumMonitor, MomentumObserver,
    MomentumOptions, MonitorOptions, MonitoredLoop, ThresholdCalibrator, ThresholdOptions,
};

const DURATION: f64 = 3.1;
const ONSET: f64 = 3.0;
const GAIN: f64 = 50.0;

fn arm() -> Arm {
    Arm::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/sirts.json"
    ))
    .unwrap()
}

/// One tick as both monitors see it, with the existing monitor's verdict of that tick.
struct Tick {
    t: f64,
    y: Vec<f64>,
    qd_true: Vec<f64>,
    v: Vec<f64>,
    /// (joint, torque channel?) of an alarm the existing monitor raised at this tick.
    raised: Option<(usize, bool)>,
    /// (joint, actuator?) of a diagnosis it completed at this tick.
    diagnosis: Option<(usize, bool)>,
}

fn run(fault: Option<Fault>) -> Vec<Tick> {
    let arm = arm();
    let o = paper_detection(DURATION);
    let model = arm.model().clone();
    let op = o.target.operating_point(&arm, &o.q0).unwrap();
    let dopts: DesignOptions =
        ftarm_fdi::campaign_sim::default_design_options(&arm, op.q_e.as_slice(), o.period).unwrap();
    let d = design(&arm, &op, &dopts).unwrap();
    let lopts = LoopOptions {
        faults: fault.map_or_else(FaultSet::new, |f| FaultSet::new().with(f)),
        ..Default::default()
    };
    let mopts = MonitorOptions::for_model(&model, &lopts.noise).unwrap();
    let mut ml = MonitoredLoop::new(d, model.clone(), &o.q0, &lopts, &mopts).unwrap();
    let n = model.dof();
    let ticks = (DURATION / ml.dt()).round() as usize;
    let mut out = Vec::with_capacity(ticks);
    for _ in 0..ticks {
        let qd_true = ml.arm().qd().to_vec();
        let tk = ml.tick().unwrap();
        let m = &tk.monitor;
        out.push(Tick {
            t: tk.t,
            y: tk.y.iter().copied().collect(),
            qd_true,
            v: tk.v_command.iter().copied().collect(),
            raised: m.raised.map(|(c, _)| (c % n, c < n)),
            diagnosis: m.diagnosis.map(|d| {
                (
                    d.location.joint,
                    d.location.component == ftarm_fdi::Component::Actuator,
                )
            }),
        });
    }
    out
}

/// q̇ per tick: the true one, or the backward difference of y (0 at the first tick).
fn velocities(ticks: &[Tick], differenced: bool) -> Vec<Vec<f64>> {
    (0..ticks.len())
        .map(|k| {
            if !differenced {
                ticks[k].qd_true.clone()
            } else if k == 0 {
                vec![0.0; ticks[0].y.len()]
            } else {
                let dt = ticks[k].t - ticks[k - 1].t;
                (0..ticks[k].y.len())
                    .map(|j| (ticks[k].y[j] - ticks[k - 1].y[j]) / dt)
                    .collect()
            }
        })
        .collect()
}

fn observer() -> MomentumObserver {
    let model = arm().model().clone();
    let n = model.dof();
    let side = TorqueModel::from_actuators(&model).unwrap();
    // The loop holds v_k over the tick after its sample.
    let opts = MomentumOptions::uniform(n, GAIN).with_input_hold(InputHold::ZeroOrder);
    MomentumObserver::new(model, side, InputLevel::Voltage, &opts).unwrap()
}

fn calibrate(healthy: &[Tick], qd: &[Vec<f64>]) -> Vec<f64> {
    let mut obs = observer();
    let names = obs.model().joint_names().to_vec();
    let mut cal = ThresholdCalibrator::new(&names, &ThresholdOptions::default()).unwrap();
    let n = names.len();
    let mut tau = vec![0.0; n];
    for (tk, v) in healthy.iter().zip(qd) {
        obs.step(tk.t, &tk.y, v, &tk.v).unwrap();
        for (j, x) in tau.iter_mut().enumerate() {
            *x = obs.input_torque(j);
        }
        cal.push(tk.t, obs.residual(), obs.encoder(), &tau);
    }
    cal.finish(InputLevel::Voltage, &obs.options())
        .unwrap()
        .channels()
}

/// The momentum monitor's first alarm at or after the onset: (delay [s], joint, channel), and
/// the alarms before it.
fn momentum_first(
    ticks: &[Tick],
    qd: &[Vec<f64>],
    h: &[f64],
) -> (Option<(f64, usize, MomentumChannel)>, usize) {
    let mut mon = MomentumMonitor::new(observer(), h, 3).unwrap();
    let mut before = 0;
    for (tk, v) in ticks.iter().zip(qd) {
        if let Some(a) = mon.step(tk.t, &tk.y, v, &tk.v).unwrap().raised {
            if tk.t < ONSET {
                before += 1;
            } else {
                return (Some((tk.t - ONSET, a.joint, a.channel)), before);
            }
        }
    }
    (None, before)
}

/// (delay from the onset [s], joint, torque channel or actuator?) of an alarm or a diagnosis.
type Verdict = Option<(f64, usize, bool)>;

fn existing_first(ticks: &[Tick]) -> (Verdict, Verdict) {
    let after = || ticks.iter().filter(|tk| tk.t >= ONSET);
    let det = after().find_map(|tk| tk.raised.map(|(j, tq)| (tk.t - ONSET, j, tq)));
    let iso = after().find_map(|tk| tk.diagnosis.map(|(j, act)| (tk.t - ONSET, j, act)));
    (det, iso)
}

/// Runs one fault case through both monitors, prints the figures and checks them.
fn check_case(
    name: &str,
    kind: FaultKind,
    joint: usize,
    actuator: bool,
    h: &[f64],
    differenced: bool,
) {
    let what = if differenced {
        "q̇ differenced from y"
    } else {
        "true q̇"
    };
    let ticks = run(Some(Fault::new(kind, ONSET)));
    let (mom, before) = momentum_first(&ticks, &velocities(&ticks, differenced), h);
    let (det, iso) = existing_first(&ticks);
    eprintln!(
        "{name}: fault-torque observer: alarm {det:?}, diagnosis {iso:?}; \
         momentum ({what}): first alarm {mom:?}, {before} before the onset"
    );
    // The existing stage on its own runs: detected and isolated (tests/detection.rs holds it
    // to 20 ms on the paper's case).
    let (_, j, act) = iso.expect("the fault-torque observer isolates");
    assert_eq!((j, act), (joint, actuator), "{name}");
    assert_eq!(
        before, 0,
        "{name}: the momentum monitor alarmed before the onset"
    );
    let want = if actuator {
        MomentumChannel::Torque
    } else {
        MomentumChannel::Encoder
    };
    match (mom, differenced, actuator) {
        // q̇ differenced from the same encoder follows the offset: the consistency of q with
        // ∫q̇ sees one sample's spike only, under its threshold (docs/fdi.md).
        (None, true, false) => {}
        (Some((delay, j, ch)), _, _) => {
            assert_eq!((j, ch), (joint, want), "{name} ({what})");
            if !differenced {
                assert!(delay <= 0.020, "{name} ({what}): {delay} s");
            }
        }
        (m, _, _) => panic!("{name} ({what}): {m:?}"),
    }
}

#[test]
fn both_observers_on_the_same_voltage_level_runs() {
    let healthy = run(None);
    let cases = [
        (
            "amplifier 3 stuck at +5 V",
            FaultKind::AmplifierStuck {
                joint: 2,
                voltage: 5.0,
            },
            2,
            true,
        ),
        (
            "additive 5 N·m on joint 2",
            FaultKind::AdditiveTorque {
                joint: 1,
                torque: 5.0,
            },
            1,
            true,
        ),
        (
            "encoder 4 offset 2 mrad",
            FaultKind::EncoderOffset {
                joint: 3,
                offset: 2e-3,
            },
            3,
            false,
        ),
    ];
    for differenced in [false, true] {
        let h = calibrate(&healthy, &velocities(&healthy, differenced));
        let n = h.len() / 2;
        let enc: Vec<String> = h[n..].iter().map(|x| format!("{x:.2e}")).collect();
        eprintln!(
            "momentum thresholds (q̇ differenced: {differenced}): torque {:.3?} N·m, encoder \
             {enc:?} rad",
            &h[..n]
        );
        for (name, kind, joint, actuator) in cases {
            check_case(name, kind, joint, actuator, &h, differenced);
        }
    }
}
