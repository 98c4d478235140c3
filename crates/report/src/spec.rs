//! The scenario file format (`fixtures/scenarios/*.json`) and its validation.
//!
//! A scenario is data: which robot, where the arm starts, what drives it (open-loop voltages or
//! the state-feedback controller of §4.2), which faults strike and when, the detector (§4.3),
//! the accommodation policy (§5.1), how long to simulate and with which steps, and a seed. One
//! function per `kind` runs it (the sibling modules of this one).
//!
//! Conventions: degrees in `_deg` fields, seconds in `_s` fields, volts in `_v`; joints numbered
//! from 1; unknown fields are refused. A path (`robot`, `fmea`) is looked up relative to the
//! scenario file's folder first, then the repository root.
//!
//! ```json
//! {
//!   "kind": "detection", "name": "detection",
//!   "robot": "fixtures/sirts.json",
//!   "initial_state": {"q_deg": [0, 0, 0, 0, 0]},
//!   "target": {"q_deg": [60, -4, 45, -31, 0]},
//!   "faults": [{"onset_s": 3.0, "model": {"kind": "amplifier_stuck", "joint": 3, "voltage": 5}}],
//!   "duration_s": 4.0, "step_s": 0.001, "seed": 1
//! }
//! ```
//!
//! Validation turns every mistake into one line that names the field: an unknown field, a
//! missing robot, a negative duration, a fault on a joint the robot does not have.

use crate::error::{Context, Result, bail};
use ftarm_fmea::FaultLink;
use ftarm_kinematics::Robot;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Most integration steps (and CSV rows) one scenario may take, `duration_s / step_s`: a
/// simulating scenario keeps its time series in memory until it is written (a few hundred bytes
/// a row), and 10⁶ steps are already seconds of simulation per case; the committed scenarios
/// take at most 10⁴. A finer step is refused with the count and this limit.
pub const MAX_STEPS: f64 = 1e6;

/// What a scenario computes; one runner per kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Kind {
    /// §2, Table 1: rank FMEA files.
    Fmea,
    /// §5, Fig. 8: the workspace, with and without locked joints.
    Workspace,
    /// §3.2, Fig. 3: 0 V on every motor, nominal vs faulty friction.
    FreeFall,
    /// §4.1–4.2, Fig. 5: the closed-loop move to the operating point.
    OperatingPoint,
    /// §4.3, Fig. 7: residuals, thresholds and alarms for an injected fault.
    Detection,
    /// §5.1, Fig. 9: locked-joint reconfiguration after a detected fault.
    Accommodation,
    /// FMEA → simulation → detection → accommodation, chained.
    Pipeline,
}

impl Kind {
    /// The kind as written in files (`"free-fall"`).
    pub fn as_str(self) -> &'static str {
        match self {
            Kind::Fmea => "fmea",
            Kind::Workspace => "workspace",
            Kind::FreeFall => "free-fall",
            Kind::OperatingPoint => "operating-point",
            Kind::Detection => "detection",
            Kind::Accommodation => "accommodation",
            Kind::Pipeline => "pipeline",
        }
    }

    /// Whether the kind simulates over time (and so needs `duration_s` and `step_s`).
    pub fn simulates(self) -> bool {
        !matches!(self, Kind::Fmea | Kind::Workspace)
    }
}

/// The scenario file, as written.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// What to compute.
    pub kind: Kind,
    /// Short name (letters, digits, `-`, `_`); names the outputs.
    pub name: String,
    /// One sentence for the report.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// The robot file (see the module docs for how the path is resolved): a robot file
    /// (joints, or over a URDF) or a URDF.
    pub robot: String,
    /// Tip link of the chain when the robot is a URDF tree (replaces a robot file's `"tip"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tip: Option<String>,
    /// Base link of the chain when the robot is a URDF tree (replaces a robot file's `"base"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base: Option<String>,
    /// FMEA files (kinds `fmea`, `pipeline`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub fmea: Vec<String>,
    /// Where the arm starts, at rest (default: θ = 0, the paper's Figure 2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_state: Option<StateSpec>,
    /// The operating point the controller drives to (§4.1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target: Option<TargetSpec>,
    /// Open-loop inputs (kind `free-fall`: the paper's 0 V).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inputs: Option<InputsSpec>,
    /// The state-feedback controller and observer (§4.2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller: Option<ControllerSpec>,
    /// Faults with their onset times (§3.3).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub faults: Vec<FaultSpec>,
    /// The residual-based detector (§4.3).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub detector: Option<DetectorSpec>,
    /// What to do once a fault is detected (§5.1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub accommodation: Option<AccommodationSpec>,
    /// Workspace sampling (§5, Fig. 8).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub workspace: Option<WorkspaceSpec>,
    /// The FMEA-driven chain (kind `pipeline`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pipeline: Option<PipelineSpec>,
    /// Mechanical stops at the joint limits (default off, paper-notes #8).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mechanical_stops: Option<bool>,
    /// Simulated time [s].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration_s: Option<f64>,
    /// Integration (and controller) step [s].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step_s: Option<f64>,
    /// Time between two rows of the CSV [s] (default: every step).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub output_step_s: Option<f64>,
    /// Seed of every random draw (noise, sampling).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
}

/// An arm state (at rest).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateSpec {
    /// Joint angles [deg], one per joint.
    pub q_deg: Vec<f64>,
}

/// The operating point: joint angles, or a Cartesian target solved by the IK of §4.1.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetSpec {
    /// Joint angles [deg].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub q_deg: Option<Vec<f64>>,
    /// Tool position in the base frame [m].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position_m: Option<[f64; 3]>,
    /// Pitch θ234 [deg].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pitch_deg: Option<f64>,
    /// Yaw θ5 [deg].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub yaw_deg: Option<f64>,
    /// With `position_m`, the tool orientation as roll, pitch, yaw about the fixed x, y, z axes
    /// [deg] (URDF's rpy): the operating point from the tool pose by the numeric IK, any arm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rpy_deg: Option<[f64; 3]>,
    /// With `position_m`, the tool orientation as a unit quaternion (w, x, y, z).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quaternion_wxyz: Option<[f64; 4]>,
}

impl TargetSpec {
    /// The tool pose of a `position_m` + `rpy_deg` / `quaternion_wxyz` target (`None` for the
    /// other forms).
    pub fn pose(&self) -> Option<nalgebra::Isometry3<f64>> {
        let p = self.position_m?;
        let r = match (self.rpy_deg, self.quaternion_wxyz) {
            (Some([r, pi, y]), None) => nalgebra::UnitQuaternion::from_euler_angles(
                r.to_radians(),
                pi.to_radians(),
                y.to_radians(),
            ),
            (None, Some([w, x, y, z])) => {
                nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z))
            }
            _ => return None,
        };
        Some(nalgebra::Isometry3::from_parts(
            nalgebra::Translation3::new(p[0], p[1], p[2]),
            r,
        ))
    }
}

/// Constant open-loop motor input voltages.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InputsSpec {
    /// One voltage per joint [V].
    pub voltage_v: Vec<f64>,
}

/// The state-feedback controller and observer of §4.2.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSpec {
    /// One real pole pair per joint [rad/s] (default: the control crate's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub poles: Option<Vec<[f64; 2]>>,
    /// Observer poles = this × the controller's (default: the control crate's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub observer_speedup: Option<f64>,
    /// Pole-placement method (default: the control crate's, the canonical form of §4.2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub method: Option<Method>,
    /// Integral action (default off).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub integral: Option<bool>,
    /// With `"method": "lqr"`: the state weights Q = diag(q_diag), 2n entries ≥ 0 (positions
    /// [1/rad²], then speeds [s²/rad²]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub q_diag: Option<Vec<f64>>,
    /// With `"method": "lqr"`: the input weights R = diag(r_diag), n entries > 0 [1/V²].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub r_diag: Option<Vec<f64>>,
    /// With `"method": "lqr"`, instead of q_diag/r_diag: the weights by Bryson's rule.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bryson: Option<BrysonSpec>,
    /// Observer design (default: canonical pole placement, `observer_speedup` × the
    /// controller's poles).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub observer: Option<ObserverMethod>,
    /// With `"observer": "kalman"`: process-noise intensities W = diag(w_diag), 2n entries ≥ 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub w_diag: Option<Vec<f64>>,
    /// With `"observer": "kalman"`: measurement-noise intensities V = diag(v_diag), n entries
    /// > 0 [rad²·s].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub v_diag: Option<Vec<f64>>,
}

/// Bryson's rule for the LQR weights: Q = diag(1/θ_max², …, 1/θ̇_max², …), R = diag(1/v_max²),
/// every joint alike.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BrysonSpec {
    /// The largest joint error the loop is meant to take at full voltage [deg].
    pub max_joint_error_deg: f64,
    /// The largest acceptable joint speed [deg/s]; absent: speeds are not weighted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_joint_speed_deg_s: Option<f64>,
    /// The voltage budget [V] (typically the amplifier range).
    pub max_voltage_v: f64,
}

/// Controller design method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Controllability canonical form (§4.2).
    Canonical,
    /// Robust eigenstructure assignment.
    Robust,
    /// Linear–quadratic regulator (weights q_diag/r_diag or bryson).
    Lqr,
}

/// Observer design method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ObserverMethod {
    /// Observability canonical form (§4.2).
    Canonical,
    /// Robust eigenstructure assignment on the dual.
    Robust,
    /// Steady-state Kalman observer (w_diag/v_diag).
    Kalman,
}

/// One fault and when it starts.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultSpec {
    /// Onset time [s].
    pub onset_s: f64,
    /// The fault model, as in FMEA files: `{"kind": "amplifier_stuck", "joint": 3, "voltage": 5}`.
    pub model: FaultLink,
}

/// The residual-based detector of §4.3 (the fdi crate's detection stage).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DetectorSpec {
    /// Quantise the encoder readings at the robot file's resolution (default on).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quantise: Option<bool>,
    /// Gaussian measurement noise, standard deviation [deg] (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_std_deg: Option<f64>,
    /// Consecutive exceeding samples before an alarm (default: the fdi crate's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub persistence: Option<usize>,
    /// Threshold of the fixed rule on the normalised residuals [1] (default: the fdi crate's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub threshold: Option<f64>,
}

/// Where the failed joint is locked.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LockAt {
    /// Where the brake stopped it.
    WhereBraked,
    /// Brought back to its initial angle during the maintenance stop (the paper's §5.1).
    Initial,
}

/// Which task the locked-joint IK meets first (paper-notes #6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Priority {
    /// Exact pose (an error when unreachable).
    Pose,
    /// Position first, orientation secondary.
    Position,
    /// Orientation first, position secondary (the paper's implicit choice).
    Orientation,
}

/// The accommodation policy of §5.1.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AccommodationSpec {
    /// Where the failed joint is locked.
    pub lock_at: LockAt,
    /// The IK's task priority.
    pub priority: Priority,
    /// With `lock_at = where-braked`: where the brake is taken to have stopped the failed
    /// joint for the static (kinematic) analysis [deg]; default its angle at the operating
    /// point. The end-to-end run finds the braking angle by simulation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub braked_deg: Option<f64>,
    /// With `priority = pose`: the priority used when the joints left cannot reach the pose
    /// (a 6R arm with a joint locked, in general). Default `position`; `pose` makes an
    /// unreachable pose an error.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fallback: Option<Priority>,
    /// What the end-to-end run acts on: `"alarm"` (default: the joint the first alarm names,
    /// the paper's one residual per joint) or `"isolation"` (the fdi isolator's verdict, which a
    /// coupled arm needs: its first alarm may come on another joint's channel).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub act_on: Option<ActOn>,
    /// Holding torque of the failed joint's brake, joint side [N·m], for the end-to-end run.
    /// Default: 70 % of that joint's stall torque N·Kc·K·V_max (an assumption,
    /// `ftarm_accommodation::supervisor::DEFAULT_BRAKE_STALL_FRACTION`); the paper's file
    /// gives the paper arm's 60 N·m (fixtures/scenarios/accommodation.json).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub brake_capacity_nm: Option<f64>,
}

/// What the end-to-end accommodation acts on ([`AccommodationSpec::act_on`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActOn {
    /// The first alarm's joint.
    Alarm,
    /// The isolator's verdict.
    Isolation,
}

/// A joint locked at an angle.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LockSpec {
    /// Joint number (1-based).
    pub joint: usize,
    /// Lock angle [deg].
    pub angle_deg: f64,
}

/// Workspace sampling (Fig. 8).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorkspaceSpec {
    /// Number of random configurations per case.
    pub samples: usize,
    /// Locked-joint cases besides the full arm.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub locks: Vec<LockSpec>,
    /// Voxel side of the volume estimate [m] (default: the kinematics crate's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub voxel_m: Option<f64>,
}

/// The FMEA-driven chain: every linked failure mode injected at one onset.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PipelineSpec {
    /// Onset of each injected fault [s].
    pub onset_s: f64,
}

/// A validated scenario: the file, its resolved paths, and the robot loaded.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The file as written.
    pub file: ScenarioFile,
    /// The robot file, resolved.
    pub robot_path: PathBuf,
    /// The robot.
    pub robot: Robot,
    /// The FMEA files, resolved.
    pub fmea_paths: Vec<PathBuf>,
}

impl Scenario {
    /// Duration [s] (validated present for simulating kinds).
    pub fn duration(&self) -> f64 {
        self.file.duration_s.unwrap_or(0.0)
    }
    /// Seed (default 0).
    pub fn seed(&self) -> u64 {
        self.file.seed.unwrap_or(0)
    }
    /// Initial joint angles [rad] (default zero).
    pub fn q0(&self) -> Vec<f64> {
        match &self.file.initial_state {
            Some(s) => s.q_deg.iter().map(|d| d.to_radians()).collect(),
            None => vec![0.0; self.robot.dof()],
        }
    }
    /// Target joint angles [rad], when given as joint angles.
    pub fn target_q(&self) -> Option<Vec<f64>> {
        self.file
            .target
            .as_ref()
            .and_then(|t| t.q_deg.as_ref())
            .map(|v| v.iter().map(|d| d.to_radians()).collect())
    }
}

/// Finds `rel` next to the scenario file first, then under the repository root.
pub fn resolve(rel: &str, file_dir: &Path, repo: &Path, what: &str) -> Result<PathBuf> {
    let p = Path::new(rel);
    if p.is_absolute() {
        if p.is_file() {
            return Ok(p.to_path_buf());
        }
        bail!("{what} '{rel}' not found");
    }
    let candidates = [file_dir.join(p), repo.join(p)];
    for c in &candidates {
        if c.is_file() {
            return Ok(c.clone());
        }
    }
    bail!(
        "{what} '{rel}' not found (looked in {} and {})",
        file_dir.display(),
        repo.display()
    )
}

/// Reads, parses and validates a scenario file. Every error is one line naming the file and
/// the field.
pub fn load(path: &Path, repo: &Path) -> Result<Scenario> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading scenario file {}", path.display()))?;
    let file: ScenarioFile =
        serde_json::from_str(&text).with_context(|| format!("scenario file {}", path.display()))?;
    let dir = path.parent().unwrap_or(Path::new("."));
    validate(file, dir, repo).with_context(|| format!("scenario file {}", path.display()))
}

fn positive(name: &str, v: f64, unit: &str) -> Result<()> {
    if !(v.is_finite() && v > 0.0) {
        bail!("{name} = {v} {unit}: must be a positive number");
    }
    Ok(())
}

fn per_joint(name: &str, v: &[f64], dof: usize) -> Result<()> {
    if v.len() != dof {
        bail!("{name} has {} values: the robot has {dof} joints", v.len());
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        bail!("{name}: joint {} is not finite", i + 1);
    }
    Ok(())
}

/// Entries of a diagonal weight: `count` finite values, ≥ 0 (or > 0 when `definite`).
fn weight(name: &str, v: &[f64], count: usize, definite: bool) -> Result<()> {
    if v.len() != count {
        bail!("{name} has {} entries: expected {count}", v.len());
    }
    for (i, &x) in v.iter().enumerate() {
        if !x.is_finite() || x < 0.0 || (definite && x == 0.0) {
            let need = if definite {
                "> 0 (positive definite)"
            } else {
                "≥ 0"
            };
            bail!(
                "{name}[{}] = {x}: every entry must be finite and {need}",
                i + 1
            );
        }
    }
    Ok(())
}

/// The LQR and Kalman fields of a controller block: present exactly with their method.
fn check_weights(c: &ControllerSpec, dof: usize) -> Result<()> {
    let lqr = c.method == Some(Method::Lqr);
    match (&c.q_diag, &c.r_diag, &c.bryson, lqr) {
        (Some(q), Some(r), None, true) => {
            weight("controller.q_diag", q, 2 * dof, false)?;
            weight("controller.r_diag", r, dof, true)?;
        }
        (None, None, Some(b), true) => {
            positive(
                "controller.bryson.max_joint_error_deg",
                b.max_joint_error_deg,
                "deg",
            )?;
            positive("controller.bryson.max_voltage_v", b.max_voltage_v, "V")?;
            if let Some(s) = b.max_joint_speed_deg_s {
                positive("controller.bryson.max_joint_speed_deg_s", s, "deg/s")?;
            }
        }
        (None, None, None, false) => {}
        (_, _, _, true) => {
            bail!("controller: \"method\": \"lqr\" needs either q_diag and r_diag, or bryson")
        }
        (_, _, _, false) => {
            bail!("controller: q_diag, r_diag and bryson are only used with \"method\": \"lqr\"")
        }
    }
    if c.poles.is_some() && lqr {
        bail!("controller: poles are not used with \"method\": \"lqr\" (give weights)");
    }
    if c.integral == Some(true) && lqr {
        bail!(
            "controller: integral action is designed by pole placement, not with \"method\": \"lqr\""
        );
    }
    let kalman = c.observer == Some(ObserverMethod::Kalman);
    match (&c.w_diag, &c.v_diag, kalman) {
        (Some(w), Some(v), true) => {
            weight("controller.w_diag", w, 2 * dof, false)?;
            weight("controller.v_diag", v, dof, true)?;
        }
        (None, None, false) => {}
        (_, _, true) => bail!("controller: \"observer\": \"kalman\" needs w_diag and v_diag"),
        (_, _, false) => {
            bail!("controller: w_diag and v_diag are only used with \"observer\": \"kalman\"")
        }
    }
    Ok(())
}

fn check_joint(what: &str, joint: usize, dof: usize) -> Result<()> {
    if joint == 0 || joint > dof {
        bail!("{what}: joint {joint} does not exist (the robot has joints 1…{dof})");
    }
    Ok(())
}

/// Validates a parsed file against its robot (see [`load`]): its name, its robot, then each
/// section, then what its kind needs.
pub fn validate(file: ScenarioFile, dir: &Path, repo: &Path) -> Result<Scenario> {
    let f = &file;
    if f.name.is_empty()
        || !f
            .name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
    {
        bail!("name '{}': use letters, digits, '-' and '_' only", f.name);
    }
    let robot_path = resolve(&f.robot, dir, repo, "robot file")?;
    let selection = ftarm_kinematics::ChainSelection {
        base: f.base.clone(),
        tip: f.tip.clone(),
    };
    let robot = ftarm_kinematics::load(&robot_path, &selection)
        .with_context(|| format!("robot file {}", robot_path.display()))?
        .robot;
    let dof = robot.dof();
    check_times(f)?;
    if let Some(s) = &f.initial_state {
        per_joint("initial_state.q_deg", &s.q_deg, dof)?;
    }
    if let Some(t) = &f.target {
        check_target(t, dof)?;
    }
    if let Some(i) = &f.inputs {
        per_joint("inputs.voltage_v", &i.voltage_v, dof)?;
    }
    if let Some(c) = &f.controller {
        check_controller(c, dof)?;
    }
    if let Some(d) = &f.detector {
        check_detector(d)?;
    }
    check_faults(f, dof)?;
    if let Some(w) = &f.workspace {
        check_workspace(w, dof)?;
    }
    if let Some(c) = f.accommodation.as_ref().and_then(|a| a.brake_capacity_nm) {
        positive("accommodation.brake_capacity_nm", c, "N·m")?;
    }
    check_needs(f)?;
    let fmea_paths = f
        .fmea
        .iter()
        .map(|p| resolve(p, dir, repo, "FMEA file"))
        .collect::<Result<Vec<_>>>()?;
    Ok(Scenario {
        file,
        robot_path,
        robot,
        fmea_paths,
    })
}

/// Times and steps: positive, and a simulation's step count within [`MAX_STEPS`].
fn check_times(f: &ScenarioFile) -> Result<()> {
    if let Some(d) = f.duration_s {
        positive("duration_s", d, "s")?;
    }
    if let Some(h) = f.step_s {
        positive("step_s", h, "s")?;
    }
    if let Some(h) = f.output_step_s {
        positive("output_step_s", h, "s")?;
    }
    if !f.kind.simulates() {
        return Ok(());
    }
    let Some(d) = f.duration_s else {
        bail!("duration_s is required for a {} scenario", f.kind.as_str());
    };
    let h = f.step_s.unwrap_or(1e-3);
    if h > d {
        bail!("step_s = {h} s is longer than duration_s = {d} s");
    }
    // A step that passes `> 0` can still mean forever (5e-324 s): refuse a step count over
    // the stated budget before anything runs.
    let steps = d / h;
    if steps > MAX_STEPS {
        bail!(
            "step_s = {h:e} s over duration_s = {d} s is {steps:.3e} steps, over the limit of {MAX_STEPS:e}"
        );
    }
    if let Some(o) = f.output_step_s
        && d / o > MAX_STEPS
    {
        bail!(
            "output_step_s = {o:e} s over duration_s = {d} s is {:.3e} rows, over the limit of {MAX_STEPS:e}",
            d / o
        );
    }
    if let Some(o) = f.output_step_s
        && o < h
    {
        bail!("output_step_s = {o} s is shorter than step_s = {h} s");
    }
    Ok(())
}

/// The target: joint angles, or a position with one orientation.
fn check_target(t: &TargetSpec, dof: usize) -> Result<()> {
    match (&t.q_deg, &t.position_m) {
        (Some(q), None) => {
            per_joint("target.q_deg", q, dof)?;
            if t.pitch_deg.is_some() || t.yaw_deg.is_some() {
                bail!("target: pitch_deg and yaw_deg go with position_m, not q_deg");
            }
        }
        (None, Some(p)) => {
            if p.iter().any(|x| !x.is_finite()) {
                bail!("target.position_m is not finite");
            }
            check_orientation(t)?;
        }
        _ => bail!(
            "target: give either q_deg or position_m (with pitch_deg + yaw_deg, rpy_deg or \
             quaternion_wxyz)"
        ),
    }
    Ok(())
}

/// A position target's orientation: pitch and yaw (the paper's 5R), rpy, or a quaternion.
fn check_orientation(t: &TargetSpec) -> Result<()> {
    let paper = t.pitch_deg.is_some() || t.yaw_deg.is_some();
    match (paper, t.rpy_deg, t.quaternion_wxyz) {
        (true, None, None) => {
            if t.pitch_deg.is_none() || t.yaw_deg.is_none() {
                bail!("target: position_m with pitch_deg needs yaw_deg too");
            }
        }
        (false, Some(r), None) => {
            if r.iter().any(|x| !x.is_finite()) {
                bail!("target.rpy_deg is not finite");
            }
        }
        (false, None, Some(q)) => {
            let norm = q.iter().map(|x| x * x).sum::<f64>().sqrt();
            if !(norm.is_finite() && norm > 1e-9) {
                bail!("target.quaternion_wxyz is not a rotation (norm {norm})");
            }
        }
        _ => bail!(
            "target: position_m needs one orientation: pitch_deg + yaw_deg (the \
             paper's 5R), rpy_deg, or quaternion_wxyz"
        ),
    }
    Ok(())
}

/// The controller's poles (one negative pair per joint), speed-up and weights.
fn check_controller(c: &ControllerSpec, dof: usize) -> Result<()> {
    if let Some(p) = &c.poles {
        if p.len() != dof {
            bail!(
                "controller.poles has {} pairs: the robot has {dof} joints",
                p.len()
            );
        }
        for (j, pair) in p.iter().enumerate() {
            if pair.iter().any(|x| !(x.is_finite() && *x < 0.0)) {
                bail!(
                    "controller.poles: joint {} has {pair:?}: poles must be negative real numbers [rad/s]",
                    j + 1
                );
            }
        }
    }
    if let Some(s) = c.observer_speedup {
        positive("controller.observer_speedup", s, "")?;
    }
    check_weights(c, dof)
}

/// The detector's threshold, persistence and noise.
fn check_detector(d: &DetectorSpec) -> Result<()> {
    if let Some(t) = d.threshold {
        positive("detector.threshold", t, "")?;
    }
    if d.persistence == Some(0) {
        bail!("detector.persistence must be at least 1 sample");
    }
    if let Some(s) = d.noise_std_deg
        && !(s.is_finite() && s >= 0.0)
    {
        bail!("detector.noise_std_deg = {s}: must be ≥ 0");
    }
    Ok(())
}

/// Each fault on a joint of the robot, from an onset before the end; the pipeline's onset too.
fn check_faults(f: &ScenarioFile, dof: usize) -> Result<()> {
    for (i, fault) in f.faults.iter().enumerate() {
        let what = format!("faults[{}] ({})", i + 1, fault.model.kind());
        check_joint(&what, fault.model.joint() + 1, dof)?;
        if !(fault.onset_s.is_finite() && fault.onset_s >= 0.0) {
            bail!("{what}: onset_s = {} s must be ≥ 0", fault.onset_s);
        }
        if let Some(d) = f.duration_s
            && fault.onset_s >= d
        {
            bail!(
                "{what}: onset_s = {} s is not before the end (duration_s = {d} s)",
                fault.onset_s
            );
        }
    }
    if let Some(p) = &f.pipeline {
        if !(p.onset_s.is_finite() && p.onset_s >= 0.0) {
            bail!("pipeline.onset_s = {} s must be ≥ 0", p.onset_s);
        }
        if let Some(d) = f.duration_s
            && p.onset_s >= d
        {
            bail!(
                "pipeline.onset_s = {} s is not before the end (duration_s = {d} s)",
                p.onset_s
            );
        }
    }
    Ok(())
}

/// The workspace's samples (within the kinematics crate's budget), voxel and locks (one per
/// joint: each lock's points go to points_lock<joint>.csv).
fn check_workspace(w: &WorkspaceSpec, dof: usize) -> Result<()> {
    if w.samples == 0 {
        bail!("workspace.samples must be at least 1");
    }
    let max = ftarm_kinematics::workspace::MAX_SAMPLES;
    if w.samples > max {
        bail!(
            "workspace.samples = {} is over the limit of {max} samples per workspace",
            w.samples
        );
    }
    for (i, l) in w.locks.iter().enumerate() {
        if let Some(k) = w.locks[..i].iter().position(|o| o.joint == l.joint) {
            bail!(
                "workspace.locks[{}] and workspace.locks[{}] both lock joint {}: one lock per joint",
                k + 1,
                i + 1,
                l.joint
            );
        }
    }
    if let Some(v) = w.voxel_m {
        positive("workspace.voxel_m", v, "m")?;
    }
    for (i, l) in w.locks.iter().enumerate() {
        check_joint(&format!("workspace.locks[{}]", i + 1), l.joint, dof)?;
        if !l.angle_deg.is_finite() {
            bail!("workspace.locks[{}].angle_deg is not finite", i + 1);
        }
    }
    Ok(())
}

/// What each kind needs.
fn check_needs(f: &ScenarioFile) -> Result<()> {
    let need = |ok: bool, field: &str| -> Result<()> {
        if !ok {
            bail!("{field} is required for a {} scenario", f.kind.as_str());
        }
        Ok(())
    };
    match f.kind {
        Kind::Fmea => need(!f.fmea.is_empty(), "fmea")?,
        Kind::Workspace => need(f.workspace.is_some(), "workspace")?,
        Kind::FreeFall => need(f.inputs.is_some(), "inputs")?,
        Kind::OperatingPoint => need(f.target.is_some(), "target")?,
        Kind::Detection => {
            need(f.target.is_some(), "target")?;
            need(!f.faults.is_empty(), "faults")?;
        }
        Kind::Accommodation => {
            need(f.target.is_some(), "target")?;
            need(!f.faults.is_empty(), "faults")?;
            need(f.accommodation.is_some(), "accommodation")?;
        }
        Kind::Pipeline => {
            need(!f.fmea.is_empty(), "fmea")?;
            need(f.pipeline.is_some(), "pipeline")?;
            need(f.target.is_some(), "target")?;
            need(f.accommodation.is_some(), "accommodation")?;
        }
    }
    Ok(())
}

// The seeded mutations shared with crates/cli/tests/it/hostile_input.rs (a path relative to this file's
// folder: the loader lives in the binary, so its property test is a unit test).
#[cfg(test)]
#[path = "../../cli/tests/common/mutate.rs"]
#[allow(dead_code)] // the URDF-only edits are used by hostile_input.rs, not here
mod mutate;

#[cfg(test)]
mod hostile {
    //! The scenario loader under seeded mutations of every named scenario (issue 16): a typed
    //! error or a valid scenario, never a panic; a valid one respects the step budget.

    use super::mutate::{config, edits, mutate};
    use super::*;
    use proptest::prelude::*;

    fn bases() -> Vec<String> {
        let dir = crate::scenarios_dir();
        let mut v: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|x| x == "json"))
            .map(|p| std::fs::read_to_string(p).unwrap())
            .collect();
        v.sort();
        v
    }

    proptest! {
        #![proptest_config(config())]

        #[test]
        fn mutated_scenarios_load_or_are_refused(which in 0usize..7, e in edits()) {
            let all = bases();
            let text = mutate(&all[which % all.len()], &e);
            let Ok(file) = serde_json::from_str::<ScenarioFile>(&text) else {
                return Ok(());
            };
            let root = crate::repo_root();
            if let Ok(s) = validate(file, &crate::scenarios_dir(), &root)
                && s.file.kind.simulates()
            {
                let d = s.duration();
                let h = s.file.step_s.unwrap_or(1e-3);
                prop_assert!(d.is_finite() && h > 0.0 && d / h <= MAX_STEPS);
                prop_assert_eq!(s.robot.dof(), s.q0().len());
            }
        }
    }
}
