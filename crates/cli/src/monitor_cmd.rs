//! `cargo xtask monitor`: a real arm's recorded log through the momentum monitor, and
//! `monitor calibrate`: its thresholds from fault-free logs.
//!
//! `cargo xtask monitor --robot R --log FILE [--format ur-rtde|ros2|franka|csv]
//! [--joint-topic T] [--input-topic T --input torque|current|voltage] [--joint-map MAP]
//! [--columns MAP] [--torque-model F] [--thresholds T.json] --out DIR [--json]` writes
//! DIR/alarms.csv, residuals.csv, residuals.svg, encoder.svg and summary.json, whole or not
//! at all; `[--input-hold linear|zoh]` says how the input is taken between samples. The log
//! is streamed and the residuals CSV streamed into a staging file: memory does not grow with
//! the log.
//!
//! `cargo xtask monitor calibrate --log HEALTHY… --robot R --out T.json [--method gumbel|quantile]
//! [--false-alarms-per-hour λ]` writes the thresholds file and names the joints whose model
//! fits badly (residual against torque RMS; threshold against torque limit).
//!
//! The logic is ftarm-report's ([`ftarm_report::monitor`]); this module parses, loads and prints.

use crate::cli_util::{self, ChainArgs};
use anyhow::Result;
use ftarm_fdi::{InputHold, ThresholdMethod, ThresholdOptions};
use ftarm_report::monitor::{self, LogFormat, LogSource, MonitorConfig, joint_map, parse_input};
use std::path::PathBuf;

/// Subcommands of this module.
#[derive(clap::Subcommand)]
pub enum Cmd {
    /// A recorded log (UR RTDE, ROS 2 bag, Franka, CSV) through the momentum monitor: writes
    /// DIR/alarms.csv, residuals.csv, residuals.svg, encoder.svg and summary.json.
    Monitor(Box<MonitorArgs>),
}

/// How the log is read (shared by `monitor` and `monitor calibrate`).
#[derive(clap::Args, Debug, Clone)]
pub struct LogArgs {
    /// Log format (default: told from the path: a bag folder or file, a Franka folder, a CSV
    /// with --columns, else a UR RTDE recording).
    #[arg(long, value_parser = LogFormat::parse)]
    pub format: Option<LogFormat>,
    /// ROS 2: the sensor_msgs/msg/JointState topic (default: the bag's only one).
    #[arg(long, value_name = "TOPIC")]
    pub joint_topic: Option<String>,
    /// ROS 2: the input's topic; only the joint-state topic's effort is read so far.
    #[arg(long, value_name = "TOPIC")]
    pub input_topic: Option<String>,
    /// What the input is: torque [N·m], current [A] or voltage [V]. A bag's JointState effort
    /// has no unit of its own (a UR driver publishes motor current there): say which.
    #[arg(long, value_parser = parse_input)]
    pub input: Option<ftarm_log::InputKind>,
    /// UR RTDE: the input column (target_moment, actual_current_as_torque, target_current,
    /// actual_current; default by --input: torque → target_moment, current → actual_current).
    #[arg(long, value_name = "COLUMN")]
    pub input_field: Option<String>,
    /// CSV: the column map, `time=t[ms]; joints=1..7; q=pos_{j}[deg]; …` or a JSON file.
    #[arg(long, value_name = "MAP")]
    pub columns: Option<String>,
    /// Log joint name → model joint name, `fer_joint1=panda_joint1,…`, or a file of such pairs.
    #[arg(long, value_name = "MAP")]
    pub joint_map: Option<String>,
    /// Most samples read from one log (the reader's memory budget; default 4 000 000).
    #[arg(long)]
    pub max_samples: Option<usize>,
}

impl LogArgs {
    fn source(&self, path: PathBuf) -> Result<LogSource> {
        Ok(LogSource {
            path,
            format: self.format,
            joint_topic: self.joint_topic.clone(),
            input_topic: self.input_topic.clone(),
            input: self.input,
            input_field: self.input_field.clone(),
            columns: self.columns.clone(),
            joint_map: match &self.joint_map {
                Some(m) => joint_map(m)?,
                None => ftarm_log::NameMap::new(),
            },
            max_samples: self.max_samples,
        })
    }
}

/// The arm (shared by `monitor` and `monitor calibrate`).
#[derive(clap::Args, Debug, Clone)]
pub struct ArmArgs {
    /// Robot file (.json) or URDF (.urdf).
    #[arg(long)]
    pub robot: Option<PathBuf>,
    #[command(flatten)]
    pub chain: ChainArgs,
    /// Joint side: friction, armature and drive gains (a torque-model JSON, or a URDF's
    /// <dynamics>); default the robot file's actuators, else none (the rigid body alone).
    #[arg(long, value_name = "FILE")]
    pub torque_model: Option<PathBuf>,
    /// Observer gain K [1/s] on every joint (a thresholds file carries its own).
    #[arg(long, value_name = "K")]
    pub gain: Option<f64>,
    /// How the input is taken between samples: linear (the trapezoid rule: a measured torque
    /// or current) or zoh (the earlier sample held: a digital controller's command). Default
    /// the thresholds file's, else linear; one calibrated with the other is refused.
    #[arg(long, value_name = "linear|zoh", value_parser = parse_hold)]
    pub input_hold: Option<InputHold>,
}

fn parse_hold(s: &str) -> Result<InputHold, String> {
    monitor::parse_hold(s).map_err(|e| e.line())
}

/// Arguments of `monitor`.
#[derive(clap::Args, Debug)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct MonitorArgs {
    /// `monitor calibrate`: thresholds from fault-free logs.
    #[command(subcommand)]
    pub sub: Option<MonitorSub>,
    /// The log: a file, or a bag or Franka folder.
    #[arg(long, required = true)]
    pub log: Option<PathBuf>,
    #[command(flatten)]
    pub read: LogArgs,
    #[command(flatten)]
    pub arm: ArmArgs,
    /// Thresholds file from `monitor calibrate` (default: none, residuals only).
    #[arg(long, value_name = "T.json")]
    pub thresholds: Option<PathBuf>,
    /// The model's stated uncertainty (JSON: `coulomb_nm`, `viscous_nms` per joint, a
    /// `payload` {mass_kg, offset_m, radius_m}): each torque threshold grows by the bound of
    /// what it explains along the log (docs/fdi.md). Needs --thresholds.
    #[arg(long, value_name = "U.json")]
    pub uncertainty: Option<PathBuf>,
    /// Output folder.
    #[arg(long, required = true)]
    pub out: Option<PathBuf>,
    /// One residuals-CSV row in N samples (default 1: every sample).
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub csv_every: usize,
    /// Print the summary as one JSON line.
    #[arg(long)]
    pub json: bool,
}

/// Subcommands of `monitor`.
#[derive(clap::Subcommand, Debug)]
pub enum MonitorSub {
    /// Per-joint thresholds from fault-free logs; writes T.json.
    Calibrate(CalibrateArgs),
}

/// Arguments of `monitor calibrate`.
#[derive(clap::Args, Debug)]
pub struct CalibrateArgs {
    /// Fault-free logs, one or more.
    #[arg(long, required = true, num_args = 1..)]
    pub log: Vec<PathBuf>,
    #[command(flatten)]
    pub read: LogArgs,
    #[command(flatten)]
    pub arm: ArmArgs,
    /// The thresholds file to write.
    #[arg(long, required = true)]
    pub out: PathBuf,
    /// gumbel (an extreme-value fit of block maxima) or quantile (with a margin).
    #[arg(long, default_value = "gumbel", value_parser = parse_method)]
    pub method: ThresholdMethod,
    /// The false-alarm rate aimed at, per channel [1/h].
    #[arg(long, default_value_t = 1.0)]
    pub false_alarms_per_hour: f64,
    /// Margin over the largest block maximum (gumbel) or the quantile (quantile).
    #[arg(long, default_value_t = 0.1)]
    pub margin: f64,
    /// Block length [s].
    #[arg(long, default_value_t = 0.1)]
    pub block: f64,
    /// Consecutive exceeding samples before an alarm.
    #[arg(long, default_value_t = 3)]
    pub persistence: usize,
    /// Flag a joint whose threshold exceeds this share of its torque limit.
    #[arg(long, default_value_t = 0.05)]
    pub limit_fraction: f64,
    /// Print the result as one JSON line.
    #[arg(long)]
    pub json: bool,
}

fn parse_method(s: &str) -> Result<ThresholdMethod, String> {
    match s {
        "gumbel" => Ok(ThresholdMethod::Gumbel),
        "quantile" => Ok(ThresholdMethod::Quantile),
        _ => Err(format!("{s:?}: expected gumbel or quantile")),
    }
}

/// Runs the command.
pub fn run(cmd: Cmd) -> Result<()> {
    let Cmd::Monitor(a) = cmd;
    let a = *a;
    match a.sub {
        Some(MonitorSub::Calibrate(c)) => calibrate(c),
        None => monitor(a),
    }
}

fn robot_of(arm: &ArmArgs) -> Result<(ftarm_kinematics::Robot, PathBuf)> {
    let path = arm
        .robot
        .clone()
        .ok_or_else(|| anyhow::anyhow!("--robot: give the robot file or URDF"))?;
    Ok((cli_util::load_robot_in(&path, &arm.chain)?, path))
}

fn monitor(a: MonitorArgs) -> Result<()> {
    let (robot, robot_path) = robot_of(&a.arm)?;
    let log = a.log.clone().unwrap_or_default();
    let src = a.read.source(log)?;
    let cfg = MonitorConfig {
        torque_model: a.arm.torque_model.clone(),
        thresholds: a.thresholds.clone(),
        gain_per_s: a.arm.gain.unwrap_or(MonitorConfig::default().gain_per_s),
        csv_every: a.csv_every,
        input_hold: a.arm.input_hold,
        uncertainty: a.uncertainty.clone(),
    };
    let out = a.out.clone().unwrap_or_default();
    // Streams the residuals into a staging file of the output folder: whole or not at all.
    let run = monitor::monitor_into(&robot, &robot_path, &src, &cfg, &out)?;
    if a.json {
        cli_util::print_json(&run.summary)?;
    } else {
        for line in &run.headline {
            outln!("{line}");
        }
        outln!("wrote {} files in {}", run.written.len(), out.display());
    }
    Ok(())
}

fn calibrate(c: CalibrateArgs) -> Result<()> {
    let (robot, robot_path) = robot_of(&c.arm)?;
    let sources = c
        .log
        .iter()
        .map(|p| c.read.source(p.clone()))
        .collect::<Result<Vec<_>>>()?;
    let topts = ThresholdOptions {
        method: c.method,
        false_alarms_per_hour: c.false_alarms_per_hour,
        block_s: c.block,
        persistence: c.persistence,
        margin: c.margin,
        ..ThresholdOptions::default()
    };
    let run = monitor::calibrate(
        &robot,
        &robot_path,
        c.arm.torque_model.as_deref(),
        &sources,
        monitor::ObserverChoice {
            gain_per_s: c.arm.gain,
            input_hold: c.arm.input_hold.unwrap_or_default(),
        },
        &topts,
        c.limit_fraction,
    )?;
    cli_util::write_file(&c.out, &run.bytes)?;
    if c.json {
        cli_util::print_json(&serde_json::json!({
            "out": c.out.display().to_string(),
            "thresholds": run.thresholds,
            "torque_limits": run.limits,
            "limit_fraction": run.limit_fraction,
            "lines": run.lines,
        }))?;
    } else {
        for line in &run.lines {
            outln!("{line}");
        }
        outln!("wrote {}", c.out.display());
    }
    Ok(())
}
