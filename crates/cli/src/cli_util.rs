//! Helpers shared by the subcommands: number lists, angle units, robot loading, stdout output
//! that ends quietly on a closed pipe, and the one whole-or-nothing writer of every output (ftarm-report's).

use anyhow::{Context, Result, bail};
use std::io::Write;
use std::path::{Path, PathBuf};

/// ftarm-report's one writer of every output (see [`ftarm_report::writer::write_set`]): `files`
/// under `dir`, whole or not at all.
pub fn write_set(dir: &Path, files: &[(String, Vec<u8>)]) -> Result<Vec<PathBuf>> {
    Ok(ftarm_report::writer::write_set(dir, files)?)
}

/// One file, whole or not at all ([`ftarm_report::writer::write_file`]).
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    Ok(ftarm_report::writer::write_file(path, bytes)?)
}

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

/// A tool orientation from `--rpy r,p,y` (fixed x, y, z axes, URDF's convention:
/// R = Rz(y)·Ry(p)·Rx(r); degrees when `deg`) or `--quat w,x,y,z` (normalised; a zero
/// quaternion is refused).
pub fn orientation(
    rpy: Option<&str>,
    quat: Option<&str>,
    deg: bool,
) -> Result<nalgebra::UnitQuaternion<f64>> {
    match (rpy, quat) {
        (Some(r), None) => {
            let a = parse_angles(r, "--rpy", deg)?;
            let [roll, pitch, yaw] = a[..] else {
                bail!("--rpy: expected 3 angles roll,pitch,yaw, got {}", a.len());
            };
            Ok(nalgebra::UnitQuaternion::from_euler_angles(
                roll, pitch, yaw,
            ))
        }
        (None, Some(q)) => {
            let v = parse_list(q, "--quat")?;
            let [w, x, y, z] = v[..] else {
                bail!("--quat: expected 4 values w,x,y,z, got {}", v.len());
            };
            let q = nalgebra::Quaternion::new(w, x, y, z);
            if q.norm() < 1e-9 {
                bail!("--quat: the zero quaternion is not a rotation");
            }
            Ok(nalgebra::UnitQuaternion::from_quaternion(q))
        }
        _ => bail!("give the orientation as one of --rpy or --quat"),
    }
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
    let loaded = ftarm_kinematics::load(path, &selection)
        .with_context(|| ftarm_kinematics::load_label(path))?;
    if let Some(s) = &loaded.import {
        note(s.line());
    }
    Ok(loaded.robot)
}

/// Prints one JSON object (compact, one line) on stdout.
pub fn print_json<T: serde::Serialize>(value: &T) -> Result<()> {
    out(format_args!("{}\n", serde_json::to_string(value)?));
    Ok(())
}

/// Writes to stdout. A closed pipe (`cargo xtask fmea … | head`) is a quiet end: the reader
/// wanted no more, every file was written before anything is printed, so the process exits 0.
/// Rust ignores SIGPIPE, so `println!` would panic there instead; every command prints
/// through this (the macros `outln!` and `outp!` of main.rs). Any other
/// write error is the usual one `error:` line and exit 2.
pub fn out(args: std::fmt::Arguments<'_>) {
    let mut stdout = std::io::stdout().lock();
    if let Err(e) = stdout.write_fmt(args).and_then(|()| stdout.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("error: writing to stdout: {e}");
        std::process::exit(2);
    }
}
