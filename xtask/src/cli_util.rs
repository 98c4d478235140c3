//! Helpers shared by the subcommands: number lists, angle units, robot loading, JSON output and
//! whole-or-nothing file writes.

use anyhow::{Context, Result, bail};
use std::path::Path;

/// Parses a comma-separated list of finite numbers (`"60,-4,45"`), naming `what` in errors.
pub fn parse_list(text: &str, what: &str) -> Result<Vec<f64>> {
    text.split(',')
        .map(|s| {
            let s = s.trim();
            let v: f64 = s
                .parse()
                .with_context(|| format!("{what}: '{s}' is not a number"))?;
            if !v.is_finite() {
                bail!("{what}: '{s}' is not finite");
            }
            Ok(v)
        })
        .collect()
}

/// Parses a list of angles given in degrees when `deg` is set, radians otherwise; returns radians.
pub fn parse_angles(text: &str, what: &str, deg: bool) -> Result<Vec<f64>> {
    let mut v = parse_list(text, what)?;
    if deg {
        v.iter_mut().for_each(|a| *a = a.to_radians());
    }
    Ok(v)
}

/// Converts one angle given in degrees when `deg` is set, radians otherwise, to radians.
pub fn angle(value: f64, deg: bool) -> f64 {
    if deg { value.to_radians() } else { value }
}

/// Which chain of a URDF tree a command takes (`--tip`, `--base`); for a robot file over a
/// URDF they replace its `"tip"` and `"base"`.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct ChainArgs {
    /// Tip link of the chain in a URDF tree (default: the only leaf reached through the most
    /// revolute joints).
    #[arg(long, value_name = "LINK")]
    pub tip: Option<String>,
    /// Base link of the chain in a URDF tree (default: the root link).
    #[arg(long, value_name = "LINK")]
    pub base: Option<String>,
}

/// Lines for stderr once the command has succeeded (so that an error stays one line).
static NOTES: std::sync::Mutex<Vec<String>> = std::sync::Mutex::new(Vec::new());

/// Queues a line for stderr, printed by [`print_notes`] when the command succeeds.
pub fn note(line: String) {
    if let Ok(mut n) = NOTES.lock() {
        n.push(line);
    }
}

/// Prints the queued notes to stderr.
pub fn print_notes() {
    if let Ok(n) = NOTES.lock() {
        for line in n.iter() {
            eprintln!("note: {line}");
        }
    }
}

/// Loads and validates a robot: a robot file (joints, or over a URDF) or a URDF (`.urdf`),
/// default chain.
pub fn load_robot(path: &Path) -> Result<ftarm_kinematics::Robot> {
    load_robot_in(path, &ChainArgs::default())
}

/// [`load_robot`] with the chain chosen by `chain`. A URDF import queues one note naming what
/// was welded and lumped.
pub fn load_robot_in(path: &Path, chain: &ChainArgs) -> Result<ftarm_kinematics::Robot> {
    let selection = ftarm_kinematics::ChainSelection {
        base: chain.base.clone(),
        tip: chain.tip.clone(),
    };
    let what = if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("urdf"))
    {
        "URDF"
    } else {
        "robot file"
    };
    let loaded = ftarm_kinematics::load(path, &selection)
        .with_context(|| format!("{what} {}", path.display()))?;
    if let Some(s) = &loaded.import {
        note(s.line());
    }
    Ok(loaded.robot)
}

/// Prints one JSON object (compact, one line) on stdout.
pub fn print_json<T: serde::Serialize>(value: &T) -> Result<()> {
    println!("{}", serde_json::to_string(value)?);
    Ok(())
}

/// Writes `bytes` to `path` whole or not at all: a temporary file in the same folder, then a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let name = path.file_name().context("output path has no file name")?;
    let tmp = dir.join(format!(
        ".{}.tmp{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    std::fs::write(&tmp, bytes).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("renaming into {}", path.display()))?;
    Ok(())
}
