//! Locked-joint inverse kinematics on the command line: the `--lock`, `--priority`,
//! `--tolerance`, `--orientation` and `--start` options of `cargo xtask ik`
//! (ftarm-accommodation's [`LockedIk`]).
//!
//! [`LockArgs`] is flattened into `ik`'s arguments; when `--lock` is given, `ik` hands over to
//! [`run_locked_ik`]:
//!
//! ```text
//! cargo xtask ik --robot fixtures/sirts.json --position 0.3003,0.52014,0.79965 --pitch 10 \
//!     --yaw 0 --deg --lock 3=0 --priority orientation --json
//! ```
//!
//! prints `{"q": [...], "position_error": m, "orientation_error": rad, "active_limits": [...],
//! "met": "orientation", ...}`. A demanded bound (`--tolerance`, or `--priority pose`) that
//! cannot be met, and a solver that does not converge, are errors: one line on stderr carrying
//! the best errors, exit code 2.

use crate::cli_util;
use anyhow::{Context, Result, bail};
use ftarm_accommodation::{
    Lock, LockedIk, LockedIkOptions, LockedIkRequest, LockedIkSolution, OrientationComponents,
    Priority, Target, pitch_yaw_of_pose,
};
use ftarm_kinematics::Robot;
use nalgebra::Vector3;
use serde_json::{Value, json};

/// The task priority on the command line.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum PriorityArg {
    /// The exact pose, or an error carrying the best errors.
    Pose,
    /// Position first, orientation as close as the freedom left allows.
    Position,
    /// Orientation first (pitch and yaw held), position as close as possible (§5.1).
    Orientation,
}

impl From<PriorityArg> for Priority {
    fn from(p: PriorityArg) -> Self {
        match p {
            PriorityArg::Pose => Priority::Pose,
            PriorityArg::Position => Priority::PositionFirst,
            PriorityArg::Orientation => Priority::OrientationFirst,
        }
    }
}

/// Which orientation components count.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ComponentsArg {
    /// The whole rotation of eq. 8 (pitch and yaw).
    Full,
    /// The approach direction only (the pitch; the yaw is free).
    Approach,
}

/// Options of `ik` with a locked joint (flattened into `ik`'s arguments).
#[derive(clap::Args, Debug, Clone, PartialEq)]
pub struct LockArgs {
    /// Lock joint J at ANGLE (`J=ANGLE`, J from 1; ANGLE in degrees with --deg): solve the
    /// reduced arm with task priorities instead of the closed form.
    #[arg(long, value_name = "J=ANGLE", allow_hyphen_values = true)]
    pub lock: Option<String>,
    /// Which task comes first with a locked joint.
    #[arg(long, value_enum, requires = "lock", default_value_t = PriorityArg::Orientation)]
    pub priority: PriorityArg,
    /// Demand the primary residual stay below this bound ([m] for position and pose, the angle
    /// unit for orientation); an error (exit 2) with the best errors otherwise.
    #[arg(long, requires = "lock")]
    pub tolerance: Option<f64>,
    /// Orientation components that count.
    #[arg(long = "orientation", value_enum, requires = "lock", default_value_t = ComponentsArg::Full)]
    pub components: ComponentsArg,
    /// Start the solver from θ1,…,θn (e.g. where the arm stopped).
    #[arg(long, requires = "lock", allow_hyphen_values = true)]
    pub start: Option<String>,
}

/// Parses `J=ANGLE` (J from 1) into a 0-based [`Lock`], the angle in radians.
pub fn parse_lock(text: &str, deg: bool, dof: usize) -> Result<Lock> {
    let (j, a) = text
        .split_once('=')
        .with_context(|| format!("--lock: expected J=ANGLE, got '{text}'"))?;
    let j: usize = j
        .trim()
        .parse()
        .with_context(|| format!("--lock: joint '{}' is not a number", j.trim()))?;
    if j == 0 || j > dof {
        bail!("--lock: joint {j} does not exist (joints 1…{dof})");
    }
    let a: f64 = a
        .trim()
        .parse()
        .with_context(|| format!("--lock: angle '{}' is not a number", a.trim()))?;
    if !a.is_finite() {
        bail!("--lock: angle {a} is not finite");
    }
    Ok(Lock {
        joint: j - 1,
        angle: cli_util::angle(a, deg),
    })
}

/// Solves `ik` with a locked joint and prints the result (`--json`: one object). `position`
/// is the raw `Px,Py,Pz` text [m]; `pitch` and `yaw` are in degrees when `deg`, else radians.
pub fn run_locked_ik(
    robot: &Robot,
    position: &str,
    pitch: f64,
    yaw: f64,
    deg: bool,
    json: bool,
    args: &LockArgs,
) -> Result<()> {
    let value = locked_ik_value(robot, position, pitch, yaw, deg, args)?;
    if json {
        cli_util::print_json(&value)
    } else {
        print_text(&value, deg);
        Ok(())
    }
}

/// The result as the JSON object `run_locked_ik` prints (angles in the output unit).
pub fn locked_ik_value(
    robot: &Robot,
    position: &str,
    pitch: f64,
    yaw: f64,
    deg: bool,
    args: &LockArgs,
) -> Result<Value> {
    let text = args.lock.as_deref().context("--lock is required")?;
    let lock = parse_lock(text, deg, robot.dof())?;
    let p = cli_util::parse_list(position, "--position")?;
    let [px, py, pz] = p[..] else {
        bail!("--position: expected 3 values Px,Py,Pz, got {}", p.len());
    };
    for (name, v) in [("--pitch", pitch), ("--yaw", yaw)] {
        if !v.is_finite() {
            bail!("{name}: {v} is not finite");
        }
    }
    let mut target = Target::pitch_yaw(
        Vector3::new(px, py, pz),
        cli_util::angle(pitch, deg),
        cli_util::angle(yaw, deg),
    );
    if args.components == ComponentsArg::Approach {
        target.components = OrientationComponents::Approach;
    }
    let priority: Priority = args.priority.into();
    let tolerance = args.tolerance.map(|t| match priority {
        Priority::OrientationFirst => cli_util::angle(t, deg),
        _ => t,
    });
    let start = args
        .start
        .as_deref()
        .map(|s| cli_util::parse_angles(s, "--start", deg))
        .transpose()?;
    let ik = LockedIk::new(robot.chain(), LockedIkOptions::default())?;
    let req = LockedIkRequest {
        target,
        lock,
        priority,
        tolerance,
        start,
    };
    let sol = ik.solve(&req).context("locked-joint IK")?;
    Ok(solution_value(robot, &req, &sol, deg))
}

fn solution_value(
    robot: &Robot,
    req: &LockedIkRequest,
    sol: &LockedIkSolution,
    deg: bool,
) -> Value {
    let out = |v: f64| if deg { v.to_degrees() } else { v };
    let x = robot.chain().forward_unchecked(&sol.q);
    let p = x.translation.vector;
    // Pitch and yaw of the reached rotation, relative to the arm plane through the tool.
    let (pitch, yaw) = pitch_yaw_of_pose(&x);
    json!({
        "robot": robot.name(),
        "unit": if deg { "deg" } else { "rad" },
        "lock": { "joint": req.lock.joint + 1, "angle": out(req.lock.angle) },
        "priority": req.priority.name(),
        "q": sol.q.iter().map(|v| out(*v)).collect::<Vec<_>>(),
        "position_error": sol.position_error,
        "orientation_error": sol.orientation_error,
        "position_met": sol.position_met,
        "orientation_met": sol.orientation_met,
        "met": sol.met,
        "active_limits": sol.active_limits.iter().map(|a| json!({
            "joint": a.joint + 1,
            "side": a.side,
            "value": out(a.value),
        })).collect::<Vec<_>>(),
        "position": [p.x, p.y, p.z],
        "pitch": out(pitch),
        "yaw": out(yaw),
        "iterations": sol.iterations,
        "start": sol.start,
        "starts": sol.starts,
    })
}

fn print_text(v: &Value, deg: bool) {
    let unit = if deg { "°" } else { " rad" };
    let q: Vec<String> = v["q"]
        .as_array()
        .map(|a| {
            a.iter()
                .map(|x| format!("{:.4}", x.as_f64().unwrap_or(f64::NAN)))
                .collect()
        })
        .unwrap_or_default();
    outln!(
        "joint {} locked at {}{unit}, priority {}",
        v["lock"]["joint"],
        v["lock"]["angle"],
        v["priority"].as_str().unwrap_or("")
    );
    outln!("q = ({}){unit}", q.join(", "));
    outln!(
        "position error {:.6} m, orientation error {:.6} rad, met: {}",
        v["position_error"].as_f64().unwrap_or(f64::NAN),
        v["orientation_error"].as_f64().unwrap_or(f64::NAN),
        v["met"].as_str().unwrap_or("")
    );
    let active = v["active_limits"].as_array().cloned().unwrap_or_default();
    if active.is_empty() {
        outln!("no joint on a limit");
    } else {
        for a in active {
            outln!(
                "joint {} on its {} limit ({}{unit})",
                a["joint"],
                a["side"].as_str().unwrap_or(""),
                a["value"]
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn robot() -> Robot {
        Robot::from_file(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../fixtures/sirts.json"
        ))
        .unwrap()
    }

    fn args(lock: &str, priority: PriorityArg) -> LockArgs {
        LockArgs {
            lock: Some(lock.into()),
            priority,
            tolerance: None,
            components: ComponentsArg::Full,
            start: None,
        }
    }

    #[test]
    fn paper_case_through_the_glue() {
        // §5.1 in degrees: orientation first gives (60, 18.3, 0, −8.3, 0) with ≈ 5.1 cm.
        let r = robot();
        let v = locked_ik_value(
            &r,
            "0.30030,0.52014,0.79965",
            10.0,
            0.0,
            true,
            &args("3=0", PriorityArg::Orientation),
        )
        .unwrap();
        let q: Vec<f64> = v["q"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert!(
            (q[1] - 18.32).abs() < 0.01 && (q[3] + 8.32).abs() < 0.01,
            "{q:?}"
        );
        assert_eq!(v["met"], "orientation");
        assert!((v["pitch"].as_f64().unwrap() - 10.0).abs() < 1e-6);
        // Position first: joint 4 on its lower limit (−35°), reported 1-based.
        let v = locked_ik_value(
            &r,
            "0.30030,0.52014,0.79965",
            10.0,
            0.0,
            true,
            &args("3=0", PriorityArg::Position),
        )
        .unwrap();
        assert_eq!(v["active_limits"][0]["joint"], 4);
        assert_eq!(v["active_limits"][0]["side"], "min");
        assert!((v["active_limits"][0]["value"].as_f64().unwrap() + 35.0).abs() < 1e-9);
        // The exact pose is out of reach: an error naming the best errors.
        let e = locked_ik_value(
            &r,
            "0.30030,0.52014,0.79965",
            10.0,
            0.0,
            true,
            &args("3=0", PriorityArg::Pose),
        )
        .unwrap_err();
        assert!(format!("{e:#}").contains("unreachable"), "{e:#}");
    }

    #[test]
    fn lock_syntax() {
        assert_eq!(
            parse_lock("3=0", true, 5).unwrap(),
            Lock {
                joint: 2,
                angle: 0.0
            }
        );
        assert!(
            (parse_lock("2=-90", true, 5).unwrap().angle + std::f64::consts::FRAC_PI_2).abs()
                < 1e-15
        );
        for bad in ["3", "0=1", "6=0", "x=1", "3=y", "3=inf"] {
            assert!(parse_lock(bad, true, 5).is_err(), "{bad}");
        }
    }
}
