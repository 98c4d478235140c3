//! Which log, in which format, and how it is read into a [`Table`] in the model's joint order.
//!
//! The format is the user's `--format`, or told from the path: a folder holding `.db3` or
//! `.mcap` files (a ROS 2 bag folder) or one `*_time.txt` file (a Franka log in Gaz et al.'s
//! layout); a file starting with the SQLite or MCAP magic (a bare bag); with a column map, a
//! CSV; any other file, a UR RTDE recording. The input's kind is the user's statement where
//! the format does not fix it (a JointState's `effort`: a UR driver publishes motor current
//! there, a Panda joint torque).

use crate::error::{Context, Result, bail};
use ftarm_log::columns::{ColumnMap, CsvSamples, read_csv};
use ftarm_log::franka::{FrankaFiles, FrankaSamples, read_franka};
use ftarm_log::ros2::{Ros2Options, Ros2Samples, read_ros2};
use ftarm_log::rtde::{RtdeInput, RtdeSamples, read_rtde};
use ftarm_log::{Budget, InputKind, NameMap, Samples, Selected, Table};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// A log format (`--format`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum LogFormat {
    /// UR RTDE recording (`record.py` or ur_rtde), see [`ftarm_log::rtde`].
    UrRtde,
    /// ROS 2 bag, sqlite3 or MCAP, see [`ftarm_log::ros2`].
    Ros2,
    /// Franka RobotState dump, see [`ftarm_log::franka`].
    Franka,
    /// Any CSV with a column map, see [`ftarm_log::columns`].
    Csv,
}

impl LogFormat {
    /// Parses `ur-rtde`, `ros2`, `franka` or `csv`.
    pub fn parse(text: &str) -> Result<Self> {
        Ok(match text {
            "ur-rtde" => Self::UrRtde,
            "ros2" => Self::Ros2,
            "franka" => Self::Franka,
            "csv" => Self::Csv,
            _ => bail!("--format {text:?}: expected ur-rtde, ros2, franka or csv"),
        })
    }
}

/// Parses an input kind, `torque`, `current` or `voltage`.
pub fn parse_input(text: &str) -> Result<InputKind> {
    Ok(match text {
        "torque" => InputKind::Torque,
        "current" => InputKind::Current,
        "voltage" => InputKind::Voltage,
        _ => bail!("--input {text:?}: expected torque, current or voltage"),
    })
}

/// One log and how to read it.
#[derive(Debug, Clone, Default)]
pub struct LogSource {
    /// The file or folder.
    pub path: PathBuf,
    /// The format; `None`: told from the path (module docs).
    pub format: Option<LogFormat>,
    /// ROS 2: the JointState topic (`None`: the bag's only one).
    pub joint_topic: Option<String>,
    /// ROS 2: the input's topic. Only the joint-state topic's `effort` is read as the input
    /// so far; another topic is refused.
    pub input_topic: Option<String>,
    /// The input's kind (ROS 2 `effort`, RTDE's choice of column; Franka and CSV fix it).
    pub input: Option<InputKind>,
    /// RTDE: the input column prefix (`target_moment`, `actual_current_as_torque`,
    /// `target_current`, `actual_current`); default by `input`: torque → `target_moment`,
    /// current → `actual_current`.
    pub input_field: Option<String>,
    /// CSV: the column map, its text or a file holding it.
    pub columns: Option<String>,
    /// Log joint name → model joint name.
    pub joint_map: NameMap,
    /// Most samples held (the reader's budget); `None`: the default (4 M).
    pub max_samples: Option<usize>,
}

impl LogSource {
    fn budget(&self) -> Budget {
        self.max_samples
            .map_or_else(Budget::default, |max_samples| Budget { max_samples })
    }
}

/// The format of `src` (module docs).
pub fn format_of(src: &LogSource) -> Result<LogFormat> {
    if let Some(f) = src.format {
        return Ok(f);
    }
    let p = &src.path;
    if p.is_dir() {
        let names: Vec<String> = std::fs::read_dir(p)
            .with_context(|| format!("{}: cannot list the folder", p.display()))?
            .filter_map(|e| e.ok().map(|e| e.file_name().to_string_lossy().into_owned()))
            .collect();
        if names
            .iter()
            .any(|n| n.ends_with(".db3") || n.ends_with(".mcap"))
        {
            return Ok(LogFormat::Ros2);
        }
        if names.iter().any(|n| n.ends_with("_time.txt")) {
            return Ok(LogFormat::Franka);
        }
        bail!(
            "{}: a folder with no .db3, .mcap or *_time.txt file: give --format",
            p.display()
        );
    }
    let mut head = [0u8; 16];
    let n = std::fs::File::open(p)
        .and_then(|f| std::io::Read::read(&mut std::io::Read::take(f, 16), &mut head))
        .with_context(|| format!("{}: cannot read", p.display()))?;
    let head = &head[..n];
    if head.starts_with(b"SQLite format 3\0") || head.starts_with(b"\x89MCAP") {
        Ok(LogFormat::Ros2)
    } else if src.columns.is_some() {
        Ok(LogFormat::Csv)
    } else {
        Ok(LogFormat::UrRtde)
    }
}

/// Reads `src` into a table whose joints are `order` (the model's), matched by name through
/// the joint map. Returns the table and the format read.
pub fn read_log(src: &LogSource, order: &[String]) -> Result<(Table, LogFormat)> {
    let format = format_of(src)?;
    let order: Vec<&str> = order.iter().map(String::as_str).collect();
    let table = match format {
        LogFormat::Ros2 => return Ok((read_bag(src, &order)?, format)),
        LogFormat::UrRtde => read_rtde(&src.path, rtde_input(src)?, src.budget())?,
        LogFormat::Franka => read_franka(&franka_files(src)?, src.budget())?,
        LogFormat::Csv => read_csv(&src.path, &column_map(src)?, src.budget())?,
    };
    check_kind(src, format, table.input_kind())?;
    Ok((table.select(&src.path, &src.joint_map, &order)?, format))
}

/// Opens `src` as a stream of samples whose joints are `order` (the model's), matched by name
/// through the joint map: what [`read_log`] reads, one sample at a time, so that memory does
/// not grow with the log (a ROS 2 sqlite bag is read a page of messages at a time, an MCAP
/// bag a record or chunk at a time, the text formats a line at a time). Returns the stream and
/// the format read.
pub fn open_log(src: &LogSource, order: &[String]) -> Result<(Box<dyn Samples>, LogFormat)> {
    let format = format_of(src)?;
    let order: Vec<&str> = order.iter().map(String::as_str).collect();
    let raw: Box<dyn Samples> = match format {
        LogFormat::Ros2 => {
            return Ok((
                Box::new(Ros2Samples::open(&src.path, &bag_options(src, &order)?)?),
                format,
            ));
        }
        LogFormat::UrRtde => Box::new(RtdeSamples::open(&src.path, rtde_input(src)?)?),
        LogFormat::Franka => Box::new(FrankaSamples::open(&franka_files(src)?)?),
        LogFormat::Csv => Box::new(CsvSamples::open(&src.path, &column_map(src)?)?),
    };
    check_kind(src, format, raw.input_kind())?;
    Ok((
        Box::new(Selected::new(raw, &src.joint_map, &order)?),
        format,
    ))
}

/// `--input` given and the format's own input of another kind: refused.
fn check_kind(src: &LogSource, format: LogFormat, got: Option<InputKind>) -> Result<()> {
    if let (Some(want), Some(got)) = (src.input, got)
        && want != got
    {
        bail!(
            "{}: --input {want:?}, but the {} log's input is a {got:?} [{}]",
            src.path.display(),
            format_name(format),
            got.unit()
        );
    }
    Ok(())
}

fn format_name(f: LogFormat) -> &'static str {
    match f {
        LogFormat::UrRtde => "UR RTDE",
        LogFormat::Ros2 => "ROS 2",
        LogFormat::Franka => "Franka",
        LogFormat::Csv => "CSV",
    }
}

/// A ROS 2 bag: the JointState topic, `effort` as the input of the stated kind.
fn read_bag(src: &LogSource, order: &[&str]) -> Result<Table> {
    Ok(read_ros2(&src.path, &bag_options(src, order)?)?)
}

/// What to read from a bag: the JointState topic, the model's joints, `effort` as the input.
fn bag_options(src: &LogSource, order: &[&str]) -> Result<Ros2Options> {
    let topic = match (&src.joint_topic, &src.input_topic) {
        (Some(j), Some(i)) if j != i => bail!(
            "--input-topic {i}: only the effort of the joint-state topic ({j}) is read as the \
             input so far"
        ),
        (j, i) => j.clone().or_else(|| i.clone()),
    };
    let opts = Ros2Options {
        topic,
        joints: order.iter().map(|s| (*s).to_string()).collect(),
        names: src.joint_map.clone(),
        effort: src.input,
        budget: src.budget(),
    };
    Ok(opts)
}

/// The RTDE input column: `input_field`, else by `input` (see [`LogSource::input_field`]).
fn rtde_input(src: &LogSource) -> Result<RtdeInput> {
    if let Some(f) = &src.input_field {
        return Ok(match f.as_str() {
            "target_moment" => RtdeInput::TargetMoment,
            "actual_current_as_torque" => RtdeInput::ActualCurrentAsTorque,
            "target_current" => RtdeInput::TargetCurrent,
            "actual_current" => RtdeInput::ActualCurrent,
            _ => bail!(
                "--input-field {f:?}: expected target_moment, actual_current_as_torque, \
                 target_current or actual_current"
            ),
        });
    }
    Ok(match src.input {
        None => RtdeInput::None,
        Some(InputKind::Torque) => RtdeInput::TargetMoment,
        Some(InputKind::Current) => RtdeInput::ActualCurrent,
        Some(InputKind::Voltage) => bail!(
            "{}: --input voltage: an RTDE recording logs no motor voltage",
            src.path.display()
        ),
    })
}

/// A Franka log folder: the one `PREFIX_time.txt` names the others (Gaz et al.'s layout).
fn franka_files(src: &LogSource) -> Result<FrankaFiles> {
    let dir = &src.path;
    let mut prefixes: Vec<String> = std::fs::read_dir(dir)
        .with_context(|| format!("{}: cannot list the folder", dir.display()))?
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            let n = e.file_name().to_string_lossy().into_owned();
            n.strip_suffix("_time.txt").map(str::to_string)
        })
        .collect();
    prefixes.sort();
    match prefixes.as_slice() {
        [p] => Ok(FrankaFiles::gaz(dir, p)),
        [] => bail!(
            "{}: no *_time.txt file (a Franka log folder)",
            dir.display()
        ),
        _ => bail!(
            "{}: several Franka logs ({}): give the folder of one",
            dir.display(),
            prefixes.join(", ")
        ),
    }
}

/// The CSV column map: `columns` is the map's text, or the path of a file holding it.
fn column_map(src: &LogSource) -> Result<ColumnMap> {
    let Some(text) = &src.columns else {
        bail!(
            "{}: a CSV log needs a column map (--columns)",
            src.path.display()
        );
    };
    let from_file = Path::new(text);
    let text = if from_file.is_file() {
        std::fs::read_to_string(from_file)
            .with_context(|| format!("{}: cannot read", from_file.display()))?
    } else {
        text.clone()
    };
    Ok(ColumnMap::parse(&src.path, &text)?)
}

/// The joint map: `text` is `log=model,…` or the path of a file holding it.
pub fn joint_map(text: &str) -> Result<NameMap> {
    let p = Path::new(text);
    if p.is_file() {
        let body =
            std::fs::read_to_string(p).with_context(|| format!("{}: cannot read", p.display()))?;
        return Ok(NameMap::parse(p, &body.replace('\n', ","))?);
    }
    Ok(NameMap::parse(Path::new("--joint-map"), text)?)
}
