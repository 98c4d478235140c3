//! `cargo xtask identify`: the arm's dynamic parameters identified from its logs, and
//! `identify excite`: an excitation trajectory to record such a log.
//!
//! `identify --robot R --log FILE… [--format franka|rtde|ros2|csv] [--columns MAP]
//! [--validate FILE…] --out DIR [--armature] [--drive-gains [--payload-kg M]]` reads each log
//! with ftarm-log's readers, identifies with [`ftarm_ident::identify`] and writes, through the
//! one writer, DIR/robot.json (the identified robot file, which every other command takes),
//! DIR/report.json and report.md (parameters with σ, per-joint RMS errors in N·m and % of
//! range, whether least squares was physically consistent) and DIR/torque_*.svg.
//!
//! `identify excite --robot R --harmonics L --period T --out traj.csv` designs a finite
//! Fourier series (Swevers et al. 1997) of least base-regressor condition number within the
//! joint limits and the speed and acceleration bounds given, and writes it sampled
//! (t, q, q̇, q̈ per joint). It does not check self-collision, and says so.

use crate::cli_util;
use anyhow::{Context, Result, bail};
use ftarm_ident::excitation::{self, Bounds, DesignOptions};
use ftarm_ident::identify::{self, DriveGains, Options};
use ftarm_ident::{BaseOptions, Columns, Regressor, base};
use ftarm_kinematics::Robot;
use ftarm_log::{Budget, InputKind, NameMap, Table};
use ftarm_report::identify::{NamedLog, identify_outputs};
use ftarm_report::output::Table as OutTable;
use std::path::{Path, PathBuf};

/// Subcommands of this module.
#[derive(clap::Subcommand)]
pub enum Cmd {
    /// Identify the dynamic parameters (inertial, friction, offset) from joint-torque logs;
    /// writes DIR/robot.json, DIR/report.json, DIR/report.md and DIR/torque_*.svg.
    Identify(IdentifyArgs),
}

/// Log formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum LogFormat {
    /// Franka RobotState files (Gaz et al.'s layout): FILE is the prefix, `dir/exciting_traj`
    /// for `dir/exciting_traj_{time,positions,velocity,torques}.txt`.
    Franka,
    /// UR RTDE recording with `target_moment_*` [N·m].
    Rtde,
    /// ROS 2 bag (sqlite3 or MCAP) of JointState, effort read as joint torque.
    Ros2,
    /// Any CSV, with `--columns`.
    Csv,
}

/// Arguments of `identify`.
#[derive(clap::Args, Debug)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct IdentifyArgs {
    /// `identify excite`: design an excitation trajectory.
    #[command(subcommand)]
    pub sub: Option<IdentifySub>,
    /// Robot file (.json) or URDF: its chain; its link figures are the prior of the fit.
    #[arg(long, required = true)]
    pub robot: Option<PathBuf>,
    /// The chain in a URDF tree.
    #[command(flatten)]
    pub chain: cli_util::ChainArgs,
    /// Identification logs.
    #[arg(long, num_args = 1.., required = true)]
    pub log: Vec<PathBuf>,
    /// Validation logs (not fitted).
    #[arg(long, num_args = 1..)]
    pub validate: Vec<PathBuf>,
    /// Log format (default: from the path: a folder, .db3 or .mcap is ros2; .csv is rtde, or
    /// csv with --columns; else franka).
    #[arg(long, value_enum)]
    pub format: Option<LogFormat>,
    /// Column map of a csv log (docs/logs.md), as text.
    #[arg(long)]
    pub columns: Option<String>,
    /// Output directory.
    #[arg(long, required = true)]
    pub out: Option<PathBuf>,
    /// Identify the armature (rotor inertia through the gear) too: for torques measured
    /// before the gear (motor side), not for a joint-torque sensor.
    #[arg(long)]
    pub armature: bool,
    /// Identify drive gains (current logs): needs a known payload.
    #[arg(long)]
    pub drive_gains: bool,
    /// The known payload's mass [kg] for --drive-gains.
    #[arg(long, requires = "drive_gains")]
    pub payload_kg: Option<f64>,
}

/// Subcommands of `identify`.
#[derive(clap::Subcommand, Debug)]
pub enum IdentifySub {
    /// Design an excitation trajectory (finite Fourier series) and write it as CSV.
    Excite(ExciteArgs),
}

/// Arguments of `identify excite`.
#[derive(clap::Args, Debug)]
pub struct ExciteArgs {
    /// Robot file (.json) or URDF.
    #[arg(long)]
    pub robot: PathBuf,
    /// The chain in a URDF tree.
    #[command(flatten)]
    pub chain: cli_util::ChainArgs,
    /// Harmonics L.
    #[arg(long, default_value_t = 5)]
    pub harmonics: usize,
    /// Period T [s].
    #[arg(long, default_value_t = 10.0)]
    pub period: f64,
    /// Speed bound, every joint [rad/s].
    #[arg(long, default_value_t = 1.0)]
    pub velocity: f64,
    /// Acceleration bound, every joint [rad/s²].
    #[arg(long, default_value_t = 3.0)]
    pub acceleration: f64,
    /// Candidates tried.
    #[arg(long, default_value_t = 300)]
    pub iterations: usize,
    /// Seed of the search.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Rate of the written trajectory [Hz].
    #[arg(long, default_value_t = 100.0)]
    pub rate: f64,
    /// Output CSV.
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs one subcommand.
pub fn run(cmd: Cmd) -> Result<()> {
    match cmd {
        Cmd::Identify(a) => match &a.sub {
            Some(IdentifySub::Excite(e)) => excite(e),
            None => identify_cmd(&a),
        },
    }
}

fn format_of(path: &Path, a: &IdentifyArgs) -> LogFormat {
    if let Some(f) = a.format {
        return f;
    }
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    match ext {
        _ if path.is_dir() => LogFormat::Ros2,
        "db3" | "mcap" => LogFormat::Ros2,
        "csv" if a.columns.is_some() => LogFormat::Csv,
        "csv" => LogFormat::Rtde,
        _ => LogFormat::Franka,
    }
}

/// One log read by its format, its joints in the robot's order where it names them.
fn read_log(path: &Path, a: &IdentifyArgs, robot: &Robot) -> Result<Table> {
    use ftarm_log::{columns, franka, ros2, rtde};
    let budget = Budget::default();
    let t = match format_of(path, a) {
        LogFormat::Franka => {
            let dir = path.parent().unwrap_or(Path::new("."));
            let prefix = path.file_name().and_then(|p| p.to_str()).unwrap_or("");
            franka::read_franka(&franka::FrankaFiles::gaz(dir, prefix), budget)?
        }
        LogFormat::Rtde => rtde::read_rtde(path, rtde::RtdeInput::TargetMoment, budget)?,
        LogFormat::Ros2 => {
            let opts = ros2::Ros2Options {
                effort: Some(InputKind::Torque),
                ..ros2::Ros2Options::default()
            };
            ros2::read_ros2(path, &opts)?
        }
        LogFormat::Csv => {
            let text = a
                .columns
                .as_deref()
                .context("--format csv needs --columns")?;
            let map = columns::ColumnMap::parse(Path::new("--columns"), text)?;
            columns::read_csv(path, &map, budget)?
        }
    };
    let names: Vec<&str> = robot
        .chain()
        .joints()
        .iter()
        .map(|j| j.name.as_str())
        .collect();
    if names.iter().all(|n| t.joint_index(n).is_some()) {
        return Ok(t.select(path, &NameMap::new(), &names)?);
    }
    if t.n() != names.len() {
        bail!(
            "{}: {} joints logged, the robot has {}",
            path.display(),
            t.n(),
            names.len()
        );
    }
    Ok(t)
}

fn named_logs(
    paths: &[PathBuf],
    a: &IdentifyArgs,
    robot: &Robot,
    o: &Options,
) -> Result<Vec<NamedLog>> {
    paths
        .iter()
        .map(|p| {
            let table = read_log(p, a, robot)?;
            let name = p.display().to_string();
            let samples = identify::samples_of(&table, &name, &o.prepare)?;
            Ok(NamedLog { name, samples })
        })
        .collect()
}

fn identify_cmd(a: &IdentifyArgs) -> Result<()> {
    let (Some(robot_path), Some(out)) = (&a.robot, &a.out) else {
        bail!("--robot and --out are required");
    };
    let asked = if a.drive_gains {
        DriveGains::Asked(a.payload_kg)
    } else {
        DriveGains::No
    };
    identify::check_drive_gains(asked)?;
    let robot = cli_util::load_robot_in(robot_path, &a.chain)?;
    let opts = Options {
        columns: Columns {
            armature: a.armature,
            ..Options::default().columns
        },
        ..Options::default()
    };
    let fit = named_logs(&a.log, a, &robot, &opts)?;
    let val = named_logs(&a.validate, a, &robot, &opts)?;
    let o = identify_outputs(&robot, &fit, &val, &opts)?;
    cli_util::write_set(out, &o.files)?;
    for l in &o.headline {
        outln!("{l}");
    }
    outln!("wrote {} files to {}", o.files.len(), out.display());
    Ok(())
}

fn excite(e: &ExciteArgs) -> Result<()> {
    let robot = cli_util::load_robot_in(&e.robot, &e.chain)?;
    if !(e.rate.is_finite() && e.rate > 0.0 && e.period.is_finite() && e.period > 0.0) {
        bail!(
            "--rate {} and --period {} must be positive",
            e.rate,
            e.period
        );
    }
    let samples = (e.period * e.rate).round();
    if samples > 1e7 {
        bail!("--period × --rate = {samples} samples, over the limit of 1e7");
    }
    let reg = Regressor::new(
        &robot,
        Columns {
            offset: false,
            ..Columns::default()
        },
    );
    let b = base::base_parameters(&reg, &robot, &BaseOptions::default())?;
    let bounds = Bounds::uniform(&robot, e.velocity, e.acceleration);
    let opts = DesignOptions {
        harmonics: e.harmonics,
        period: e.period,
        iterations: e.iterations,
        seed: e.seed,
        ..DesignOptions::default()
    };
    let d = excitation::design(&reg, &b, &bounds, &opts)?;
    let n = robot.dof();
    let mut header = vec!["t [s]".to_owned()];
    for (sig, unit) in [("q", "rad"), ("qd", "rad/s"), ("qdd", "rad/s^2")] {
        header.extend((1..=n).map(|j| format!("{sig}{j} [{unit}]")));
    }
    let mut table = OutTable::new(header);
    for k in 0..samples as usize {
        let t = k as f64 / e.rate;
        let (q, qd, qdd) = d.trajectory.at(t);
        table.push(std::iter::once(t).chain(q).chain(qd).chain(qdd).collect());
    }
    cli_util::write_file(&e.out, &table.to_csv()?)?;
    outln!(
        "condition number of the base regressor over one period: {:.3e}",
        d.condition
    );
    outln!(
        "within the joint limits, |q̇| ≤ {} rad/s, |q̈| ≤ {} rad/s²",
        e.velocity,
        e.acceleration
    );
    outln!(
        "not checked: self-collision and collision with the surroundings; check before running it"
    );
    outln!("wrote {}", e.out.display());
    Ok(())
}
