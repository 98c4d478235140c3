//! ftarm-fdi: fault detection and isolation for the robot arm (§4.3 of Noureddine, Larroque &
//! Rotella 2009, "Fault tolerance in robotics", and beyond it).
//!
//! The pieces, in the order a monitored run uses them:
//!
//! - **decision rules** ([`decision`]): fixed threshold (the paper's), adaptive threshold
//!   (scheduled on the operating condition and on a moving noise estimate), CUSUM and GLR, all
//!   behind [`DecisionRule`];
//! - **alarms** ([`alarm`]): persistence over k samples, alarm events with their times, one
//!   channel per joint;
//! - **calibration** ([`calibrate`]): thresholds from fault-free residual sequences for a target
//!   false-alarm rate per hour (Gumbel fit of block maxima);
//! - **campaigns** ([`campaign`], [`runner`], [`stats`]): seeded specs of fault kind × joint ×
//!   onset × magnitude with typed validation errors, a parallel resumable runner writing one
//!   JSON line per run, and the statistics (detection rate, false alarms per hour, missed
//!   detections within a deadline, delay median and 95th percentile, confusion matrix).
//! - **the momentum observer** ([`momentum`]): the generalized-momentum residual of De Luca &
//!   Mattone (2003) on measured q, q̇ and a torque, current or voltage input, with an
//!   encoder-consistency channel, and [`MomentumMonitor`] (one allocation-free call per sample);
//!   [`replay`] of a recorded ftarm-log table and thresholds from fault-free logs
//!   ([`thresholds`], [`calibrate_on_tables`]);
//! - **the detection scenario** ([`scenario`]): one monitored closed-loop run of any arm from
//!   the caller's start to its target with the caller's fault, and the paper's residual r
//!   measured beside the detection stage (Fig. 7 is the paper's case, given by its scenario
//!   file; there is no default case).
//!
//! ```
//! use ftarm_fdi::{AlarmBank, ChannelOutput, RuleSpec, stats};
//!
//! // One fixed-threshold channel per joint, alarm after 3 consecutive exceedances.
//! let rules = vec![RuleSpec::Fixed { threshold: 0.5 }; 2];
//! let mut bank = AlarmBank::new(&rules, 3)?;
//! let mut out = [ChannelOutput::default(); 2];
//! // Joint 2's residual steps to 1.0 at t = 0.010 s (samples every 1 ms).
//! for k in 0..20 {
//!     let t = k as f64 * 1e-3;
//!     let r2 = if k >= 10 { 1.0 } else { 0.0 };
//!     bank.step(t, &[0.0, r2], 0.0, &mut out);
//! }
//! let (joint, event) = bank.first().expect("an alarm");
//! assert_eq!(joint, 1); // 0-based: joint 2
//! assert!((event.first_exceeded - 0.010).abs() < 1e-12);
//! assert!((event.time - 0.012).abs() < 1e-12); // the 3rd exceeding sample
//!
//! // Linear-interpolation percentiles, as in the campaign summaries.
//! assert_eq!(stats::quantile(&[4.0, 1.0, 3.0, 2.0], 0.5), Some(2.5));
//! # Ok::<(), ftarm_fdi::FdiError>(())
//! ```

pub mod adaptive;
pub mod alarm;
pub mod bounds;
pub mod calibrate;
pub mod campaign;
pub mod campaign_sim;
pub mod decision;
pub mod error;
pub mod fault_observer;
pub mod isolation;
pub mod layout;
pub mod momentum;
pub mod momentum_bound;
pub mod monitor;
pub mod monitored_loop;
mod one_based;
pub mod record;
pub mod replay;
pub mod runner;
pub mod scenario;
pub mod shard;
pub mod stats;
pub mod sweep;
pub mod task;
pub mod thresholds;
pub mod uncertainty;

pub use adaptive::{AdaptiveBound, ModelUncertainty};
pub use alarm::{AlarmBank, AlarmEvent, Channel, ChannelOutput, PersistentAlarm};
pub use calibrate::{Calibration, CalibrationOptions, calibrate};
pub use campaign::{
    ArmLimits, CalibrationSpec, CampaignSpec, ControllerSpec, FaultFamily, MAX_CALIBRATION_SAMPLES,
    MAX_RUNS, MAX_STEPS_PER_RUN, NoiseOptions, RunSpec,
};
pub use campaign_sim::{CampaignSetup, MonitorCalibration};
pub use decision::{
    AdaptiveThreshold, Cusum, Decision, DecisionRule, FixedThreshold, Glr, Rule, RuleSpec,
};
pub use error::{FdiError, Result};
pub use fault_observer::{FaultObserver, ObserverOptions, ObserverOutput};
pub use isolation::{Diagnosis, IsolationOptions, Isolator};
pub use momentum::{
    InputHold, InputLevel, MomentumAlarm, MomentumChannel, MomentumDecision, MomentumMonitor,
    MomentumObserver, MomentumOptions,
};
pub use momentum_bound::{MomentumBound, MomentumUncertainty, PayloadBound};
pub use monitor::{Monitor, MonitorOptions, MonitorSample, ScaleOptions, Scales, TorqueBound};
pub use monitored_loop::{LoopOptions, LoopTick, MonitoredLoop, Plant};
pub use record::{Component, FaultKind, FaultLocation, InjectedFault, RunRecord};
pub use replay::{
    ReplaySample, ReplaySummary, calibrate_on_tables, feed_calibrator, replay, replay_samples,
};
pub use runner::{CampaignOutcome, MAX_JOBS, RunnerOptions, run_campaign};
pub use scenario::{
    DetectionOptions, DetectionReport, DetectionRun, DetectionSeries, detection_scenario,
};
pub use shard::{MergedCampaign, Shard, merge_shards};
pub use stats::{CampaignStats, summarise};
pub use thresholds::{
    ChannelFit, FitReport, JointFit, MomentumThresholds, ThresholdCalibrator, ThresholdMethod,
    ThresholdOptions,
};
pub use uncertainty::{DriveDraw, LinkDraw, ModelDraw, PayloadDraw, PayloadSpec, UncertaintySpec};
