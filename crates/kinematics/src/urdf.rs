//! URDF in and out: load a revolute chain out of a URDF tree (via urdf-rs) into a
//! [`RobotFile`] with general placements, and write any [`Robot`] out as URDF so it can be
//! viewed in the usual tools (RViz, urdf-viz, …) and loaded in other libraries.
//!
//! Reading ([`import_str`], [`import_file`], [`Robot::from_urdf_str`]). A URDF is a tree of
//! links; ftarm takes one chain out of it, as KDL's `Tree::getChain` and Pinocchio's
//! `buildReducedModel` do ([`ChainSelection`]):
//! - the chain runs from the base link (default: the root) to the tip link (default: the only
//!   leaf reached through the most revolute joints; when several are, such as the UR5's
//!   `ee_link` and `tool0`, [`KinematicsError::UrdfAmbiguousTip`] lists them);
//! - its joints are the revolute and continuous joints on the path from base to tip. A
//!   continuous joint is revolute with limits ±∞ ([`JointKind::Continuous`]). A prismatic,
//!   planar or floating joint on the path is [`KinematicsError::UrdfUnsupportedJoint`];
//! - fixed joints on the path are folded into the next joint's placement, or into the tool;
//! - every other branch (fixed frames, fingers, mimic or prismatic joints off the chain, what
//!   hangs below the tip) is welded at its zero, or at its `<mimic>` position
//!   (multiplier · leader + offset, the leader itself welded), and its mass is lumped into the
//!   chain link it hangs from (parallel axis theorem, Featherstone 2008 §2.13). Masses on the
//!   base side of the first joint never move and are dropped; what lies above the base link
//!   is the fixed world.
//!
//! Each link's `<inertial>` is expressed in the link frame (= the ftarm joint frame): the centre
//! of mass is the inertial origin, the inertia tensor is rotated by its rpy, `I = R·I'·Rᵀ`. A
//! link without `<inertial>` is massless (mass 0). URDF has no gravity (the file gets
//! (0, 0, −9.81) m/s²) and no motor data (no actuators: see [`crate::robot::UrdfRobotFile`]).
//! The import returns an [`ImportSummary`] naming what was welded, lumped and dropped
//! ([`ImportSummary::line`]).
//!
//! Writing ([`to_urdf`]). Links `base_link`, `link1` … `linkn`, `tool`; joints with their
//! placement as origin xyz/rpy, axis, limits (type `continuous` without limits), `effort` =
//! N·Kc·K·Vmax (the torque at full amplifier input) when the actuator is known, `<dynamics>`
//! with the joint-side viscous N²·Fv and Coulomb N·Fs friction; a fixed joint `tool_joint`
//! places the tool frame.
//!
//! ```
//! use ftarm_kinematics::Robot;
//! let robot = Robot::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/sirts.json"))?;
//! let back = Robot::from_urdf_str(&robot.to_urdf())?;
//! let q = [1.0, 0.2, -0.3, 0.4, 2.0];
//! let (a, b) = (robot.chain().forward(&q)?, back.chain().forward(&q)?);
//! assert!((a.translation.vector - b.translation.vector).norm() < 1e-12);
//! assert_eq!(back.link(1).unwrap().mass, 4.0);
//! # Ok::<(), ftarm_kinematics::KinematicsError>(())
//! ```

use crate::chain::{Chain, Joint};
use crate::error::{KinematicsError, Result};
use crate::robot::{
    GeneralPlacement, JointFile, JointKind, LinkFile, LinkInertia, Placement, Robot, RobotFile,
};
use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::Path;

/// Gravity given to robots read from URDF, which has none [m/s²].
pub const URDF_GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];

/// Which chain of a URDF tree to take: its base and tip links (see the module docs for the
/// defaults).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ChainSelection {
    /// Base link (default: the URDF's root).
    pub base: Option<String>,
    /// Tip link (default: the only leaf reached through the most revolute joints).
    pub tip: Option<String>,
}

impl ChainSelection {
    /// The first end that is given, as (field name, link): `("base", …)` or `("tip", …)`.
    pub fn given(&self) -> Option<(&'static str, &str)> {
        self.base
            .as_deref()
            .map(|b| ("base", b))
            .or(self.tip.as_deref().map(|t| ("tip", t)))
    }
}

/// A joint off the chain, welded at a fixed position.
#[derive(Debug, Clone, PartialEq)]
pub struct WeldedJoint {
    /// The joint's name.
    pub name: String,
    /// Its URDF type (`revolute`, `prismatic`, …).
    pub kind: String,
    /// The position it is welded at [rad or m]: 0, or its `<mimic>` position.
    pub value: f64,
    /// The joint it mimics, if any.
    pub mimics: Option<String>,
}

/// What an import took out of the tree, for the one line it prints.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ImportSummary {
    /// The URDF's root link.
    pub root: String,
    /// The chain's base link.
    pub base: String,
    /// The chain's tip link.
    pub tip: String,
    /// The chain's joints, base to tip.
    pub joints: Vec<String>,
    /// Fixed joints on the path, folded into the placements.
    pub folded: Vec<String>,
    /// Joints off the chain, welded.
    pub welded: Vec<WeldedJoint>,
    /// Links with mass off the chain, each with the chain link it was lumped into.
    pub lumped: Vec<(String, String)>,
    /// Links with mass fixed to the base (never moving: their mass is dropped).
    pub dropped: Vec<String>,
    /// Continuous joints of the chain (limits ±∞).
    pub continuous: Vec<String>,
}

impl ImportSummary {
    /// One line naming the chain and what was welded, lumped and dropped.
    pub fn line(&self) -> String {
        let mut s = format!(
            "URDF chain {} → {}: {} joints",
            self.base,
            self.tip,
            self.joints.len()
        );
        if self.base != self.root {
            let _ = write!(s, " (links above {} are the fixed world)", self.base);
        }
        if !self.welded.is_empty() {
            let w: Vec<String> = self
                .welded
                .iter()
                .map(|w| match &w.mimics {
                    Some(m) => format!("{} at {} (mimics {m})", w.name, w.value),
                    None => format!("{} at {}", w.name, w.value),
                })
                .collect();
            let _ = write!(s, "; welded {}", w.join(", "));
        }
        if !self.lumped.is_empty() {
            let mut by_into: Vec<(String, Vec<&str>)> = Vec::new();
            for (link, into) in &self.lumped {
                match by_into.iter_mut().find(|(i, _)| i == into) {
                    Some((_, v)) => v.push(link),
                    None => by_into.push((into.clone(), vec![link])),
                }
            }
            let l: Vec<String> = by_into
                .iter()
                .map(|(into, v)| format!("{} into {into}", v.join(", ")))
                .collect();
            let _ = write!(s, "; lumped {}", l.join("; "));
        }
        if !self.dropped.is_empty() {
            let _ = write!(
                s,
                "; fixed to the base (mass dropped): {}",
                self.dropped.join(", ")
            );
        }
        if !self.continuous.is_empty() {
            let _ = write!(s, "; continuous (±∞): {}", self.continuous.join(", "));
        }
        s
    }
}

/// A URDF import: the robot file and what was taken out of the tree.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfImport {
    /// The robot file (not yet validated: see [`Robot::new`]).
    pub file: RobotFile,
    /// What was welded, lumped and dropped.
    pub summary: ImportSummary,
}

/// Reads a URDF document and takes the chosen chain out of its tree.
pub fn import_str(text: &str, selection: &ChainSelection) -> Result<UrdfImport> {
    let u = urdf_rs::read_from_string(text).map_err(|e| KinematicsError::UrdfParse {
        reason: e.to_string(),
    })?;
    let (file, summary) = convert_full(&u, selection)?;
    Ok(UrdfImport { file, summary })
}

/// Reads a URDF file and takes the chosen chain out of its tree.
pub fn import_file(path: impl AsRef<Path>, selection: &ChainSelection) -> Result<UrdfImport> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|e| KinematicsError::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    })?;
    import_str(&text, selection)
}

/// Reads a URDF document into a robot file, with the default chain (see [`import_str`]).
pub fn robot_file_from_urdf_str(text: &str) -> Result<RobotFile> {
    Ok(import_str(text, &ChainSelection::default())?.file)
}

/// Reads a URDF file into a robot file, with the default chain (see [`import_file`]).
pub fn robot_file_from_urdf_file(path: impl AsRef<Path>) -> Result<RobotFile> {
    Ok(import_file(path, &ChainSelection::default())?.file)
}

impl Robot {
    /// Loads and validates a robot from a URDF document, default chain (see the
    /// [module docs](crate::urdf)).
    pub fn from_urdf_str(text: &str) -> Result<Self> {
        Self::new(robot_file_from_urdf_str(text)?)
    }

    /// Loads and validates a robot from a URDF file, default chain.
    pub fn from_urdf_file(path: impl AsRef<Path>) -> Result<Self> {
        Self::new(robot_file_from_urdf_file(path)?)
    }

    /// The robot as a URDF document ([`to_urdf`]).
    pub fn to_urdf(&self) -> String {
        to_urdf(self)
    }
}

/// A rigid body's inertial parameters in some frame: mass [kg], centre of mass [m], inertia
/// about the centre of mass [kg·m²].
#[derive(Clone, Copy)]
struct Body {
    mass: f64,
    com: Vector3<f64>,
    inertia: Matrix3<f64>,
}

impl Body {
    fn from_urdf(i: &urdf_rs::Inertial) -> Option<Self> {
        if i.mass.value == 0.0 {
            return None;
        }
        let t = &i.inertia;
        let local = Matrix3::new(
            t.ixx, t.ixy, t.ixz, //
            t.ixy, t.iyy, t.iyz, //
            t.ixz, t.iyz, t.izz,
        );
        let [r, p, y] = *i.origin.rpy;
        let rot = UnitQuaternion::from_euler_angles(r, p, y).to_rotation_matrix();
        Some(Self {
            mass: i.mass.value,
            com: Vector3::from(*i.origin.xyz),
            inertia: rot.matrix() * local * rot.matrix().transpose(),
        })
    }

    /// The body seen from a frame in which its own frame sits at `x`.
    fn transformed(&self, x: &Isometry3<f64>) -> Self {
        let r = x.rotation.to_rotation_matrix();
        Self {
            mass: self.mass,
            com: (x * nalgebra::Point3::from(self.com)).coords,
            inertia: r.matrix() * self.inertia * r.matrix().transpose(),
        }
    }

    /// Two rigidly joined bodies as one (parallel axis theorem, Featherstone 2008 §2.13).
    fn merged(&self, o: &Self) -> Self {
        let mass = self.mass + o.mass;
        let com = (self.com * self.mass + o.com * o.mass) / mass;
        let shift = |b: &Body| {
            let d = b.com - com;
            b.inertia + b.mass * (Matrix3::identity() * d.norm_squared() - d * d.transpose())
        };
        Self {
            mass,
            com,
            inertia: shift(self) + shift(o),
        }
    }

    fn to_link_file(self) -> LinkFile {
        let i = self.inertia;
        LinkFile {
            mass: self.mass,
            com: self.com.into(),
            inertia: [
                [i[(0, 0)], i[(0, 1)], i[(0, 2)]],
                [i[(1, 0)], i[(1, 1)], i[(1, 2)]],
                [i[(2, 0)], i[(2, 1)], i[(2, 2)]],
            ],
            triangle_inequality: true,
        }
    }
}

fn pose_of(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let [r, pi, y] = *p.rpy;
    Isometry3::from_parts(
        Translation3::from(Vector3::from(*p.xyz)),
        UnitQuaternion::from_euler_angles(r, pi, y),
    )
}

fn general(x: &Isometry3<f64>, axis: [f64; 3]) -> GeneralPlacement {
    let (r, p, y) = x.rotation.euler_angles();
    GeneralPlacement {
        xyz: x.translation.vector.into(),
        rpy_deg: [r.to_degrees(), p.to_degrees(), y.to_degrees()],
        axis,
    }
}

fn not_serial(link: &str, reason: String) -> KinematicsError {
    KinematicsError::UrdfNotSerial {
        link: link.to_owned(),
        reason,
    }
}

fn urdf_kind(t: &urdf_rs::JointType) -> String {
    format!("{t:?}").to_lowercase()
}

fn is_revolute(t: &urdf_rs::JointType) -> bool {
    matches!(
        t,
        urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous
    )
}

/// The tree's structure, checked: every joint names defined links, no link has two parents,
/// and no chain of parents comes back to itself.
struct Tree<'a> {
    links: HashMap<&'a str, &'a urdf_rs::Link>,
    parent: HashMap<&'a str, &'a urdf_rs::Joint>,
    children: HashMap<&'a str, Vec<&'a urdf_rs::Joint>>,
    joints: HashMap<&'a str, &'a urdf_rs::Joint>,
}

/// The elements by name; a name given twice is an error naming it (a map built with `collect`
/// would keep the last silently, and the chain walk would then index past the chain).
fn unique_names<'a, T>(
    element: &'static str,
    items: impl Iterator<Item = (&'a str, T)>,
) -> Result<HashMap<&'a str, T>> {
    let mut map = HashMap::new();
    for (name, item) in items {
        if map.insert(name, item).is_some() {
            return Err(KinematicsError::UrdfDuplicateName {
                element,
                name: name.to_owned(),
            });
        }
    }
    Ok(map)
}

impl<'a> Tree<'a> {
    fn new(u: &'a urdf_rs::Robot) -> Result<Self> {
        let links = unique_names("link", u.links.iter().map(|l| (l.name.as_str(), l)))?;
        let joints = unique_names("joint", u.joints.iter().map(|j| (j.name.as_str(), j)))?;
        let mut parent: HashMap<&str, &urdf_rs::Joint> = HashMap::new();
        let mut children: HashMap<&str, Vec<&urdf_rs::Joint>> = HashMap::new();
        for j in &u.joints {
            for l in [&j.parent.link, &j.child.link] {
                if !links.contains_key(l.as_str()) {
                    return Err(not_serial(
                        l,
                        format!("joint '{}' names an undefined link", j.name),
                    ));
                }
            }
            if let Some(other) = parent.insert(&j.child.link, j) {
                return Err(KinematicsError::UrdfCycle {
                    cycle: format!(
                        "link '{}' is the child of two joints, '{}' (from '{}') and '{}' (from \
                         '{}'): a closed loop",
                        j.child.link, other.name, other.parent.link, j.name, j.parent.link
                    ),
                });
            }
            children.entry(&j.parent.link).or_default().push(j);
        }
        let tree = Self {
            links,
            parent,
            children,
            joints,
        };
        for l in &u.links {
            tree.ancestors(&l.name)?;
        }
        Ok(tree)
    }

    /// The links from `link` up to its root, `link` first; a cycle is an error.
    fn ancestors(&self, link: &'a str) -> Result<Vec<&'a str>> {
        let mut up = vec![link];
        let mut at = link;
        while let Some(j) = self.parent.get(at) {
            at = j.parent.link.as_str();
            if let Some(k) = up.iter().position(|l| *l == at) {
                let mut cycle: Vec<&str> = up[k..].to_vec();
                cycle.reverse();
                cycle.push(at);
                return Err(KinematicsError::UrdfCycle {
                    cycle: cycle.join(" → "),
                });
            }
            up.push(at);
        }
        Ok(up)
    }

    fn check_link(&self, role: &str, link: &str, u: &urdf_rs::Robot) -> Result<()> {
        if self.links.contains_key(link) {
            return Ok(());
        }
        let names: Vec<&str> = u.links.iter().map(|l| l.name.as_str()).collect();
        Err(KinematicsError::UrdfNoSuchLink {
            role: role.to_owned(),
            link: link.to_owned(),
            links: names.join(", "),
        })
    }

    fn kids(&self, link: &str) -> &[&'a urdf_rs::Joint] {
        self.children
            .get(link)
            .map(Vec::as_slice)
            .unwrap_or_default()
    }

    /// The default tip: the only leaf below `base` reached through the most revolute joints.
    fn default_tip(&self, base: &'a str) -> Result<&'a str> {
        let mut best: (usize, Vec<&str>) = (0, Vec::new());
        let mut stack = vec![(base, 0usize)];
        while let Some((link, n)) = stack.pop() {
            let kids = self.kids(link);
            if kids.is_empty() {
                if n > best.0 || best.1.is_empty() {
                    best = (n, vec![link]);
                } else if n == best.0 {
                    best.1.push(link);
                }
            }
            for j in kids.iter().rev() {
                stack.push((&j.child.link, n + usize::from(is_revolute(&j.joint_type))));
            }
        }
        match best.1.as_slice() {
            [one] => Ok(one),
            _ => Err(KinematicsError::UrdfAmbiguousTip {
                joints: best.0,
                candidates: best.1.iter().map(|s| (*s).to_owned()).collect(),
            }),
        }
    }
}

/// The position an off-chain joint is welded at: its `<mimic>` position (multiplier · leader +
/// offset, the leader welded too) or zero.
fn weld_value(
    tree: &Tree,
    j: &urdf_rs::Joint,
    chain: &HashMap<&str, usize>,
    depth: usize,
) -> Result<(f64, Option<String>)> {
    let Some(m) = &j.mimic else {
        return Ok((0.0, None));
    };
    if chain.contains_key(m.joint.as_str()) {
        return Err(KinematicsError::UrdfUnsupportedJoint {
            joint: j.name.clone(),
            kind: "mimic".to_owned(),
            reason: format!(
                "it mimics the chain joint '{}': a coupled joint off the chain cannot be welded \
                 (choose a tip that includes it, or a chain without it)",
                m.joint
            ),
        });
    }
    let leader =
        tree.joints
            .get(m.joint.as_str())
            .ok_or_else(|| KinematicsError::UrdfUnsupportedJoint {
                joint: j.name.clone(),
                kind: "mimic".to_owned(),
                reason: format!("it mimics '{}', which is not a joint of the URDF", m.joint),
            })?;
    if depth > tree.joints.len() {
        return Err(KinematicsError::UrdfCycle {
            cycle: format!("the <mimic> joints through '{}' mimic each other", j.name),
        });
    }
    let (lead, _) = weld_value(tree, leader, chain, depth + 1)?;
    Ok((
        m.multiplier.unwrap_or(1.0) * lead + m.offset.unwrap_or(0.0),
        Some(m.joint.clone()),
    ))
}

/// A joint's own motion at `value`: rotation about, or translation along, its axis.
fn joint_motion(j: &urdf_rs::Joint, value: f64) -> Isometry3<f64> {
    let axis = Vector3::from(*j.axis.xyz);
    match j.joint_type {
        urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
            match Unit::try_new(axis, 1e-12) {
                Some(a) => Isometry3::from_parts(
                    Translation3::identity(),
                    UnitQuaternion::from_axis_angle(&a, value),
                ),
                None => Isometry3::identity(),
            }
        }
        urdf_rs::JointType::Prismatic => {
            Isometry3::translation(axis.x * value, axis.y * value, axis.z * value)
        }
        _ => Isometry3::identity(),
    }
}

/// The URDF's chain from `selection`'s base to its tip as a robot file: the chain's revolute
/// and continuous joints, fixed joints folded in, the bodies below each chain joint lumped into
/// its link, joints off the chain welded at their zero (or mimic) value, and what was done
/// recorded in the summary.
fn convert_full(
    u: &urdf_rs::Robot,
    selection: &ChainSelection,
) -> Result<(RobotFile, ImportSummary)> {
    let tree = Tree::new(u)?;
    let base = select_base(&tree, u, selection)?;
    let root = *tree.ancestors(base)?.last().unwrap_or(&base);
    let tip: &str = match &selection.tip {
        Some(t) => {
            tree.check_link("tip", t, u)?;
            tree.links
                .get_key_value(t.as_str())
                .map(|(k, _)| *k)
                .unwrap_or_default()
        }
        None => tree.default_tip(base)?,
    };
    let mut summary = ImportSummary {
        root: root.to_owned(),
        base: base.to_owned(),
        tip: tip.to_owned(),
        ..Default::default()
    };
    let path = chain_path(&tree, base, tip)?;
    let chain = chain_joints(&path, base, tip, &mut summary)?;
    let walk = walk_subtree(&tree, &path, &chain, base, tip, &mut summary)?;
    let joints = joint_files(&path, &chain, &walk, &mut summary);
    let note = format!(
        "Imported from URDF: {}; gravity assumed (0, 0, -9.81) m/s^2; no actuator data.",
        summary.line()
    );
    let name = if u.name.trim().is_empty() {
        "urdf".to_owned()
    } else {
        u.name.clone()
    };
    let file = RobotFile {
        name,
        note: Some(note),
        gravity: URDF_GRAVITY,
        joints,
        tool: (walk.tool != Isometry3::identity()).then(|| general(&walk.tool, [0.0, 0.0, 1.0])),
    };
    Ok((file, summary))
}

/// The base link: the one chosen, or else the tree's only root.
fn select_base<'a>(
    tree: &Tree<'a>,
    u: &'a urdf_rs::Robot,
    selection: &ChainSelection,
) -> Result<&'a str> {
    if let Some(b) = &selection.base {
        tree.check_link("base", b, u)?;
        return Ok(tree
            .links
            .get_key_value(b.as_str())
            .map(|(k, _)| *k)
            .unwrap_or_default());
    }
    let roots: Vec<&str> = u
        .links
        .iter()
        .map(|l| l.name.as_str())
        .filter(|l| !tree.parent.contains_key(l))
        .collect();
    match roots.as_slice() {
        [r] => Ok(r),
        [] => Err(not_serial("", "no root link".to_owned())),
        many => Err(not_serial(
            many[1],
            format!(
                "several root links: {} (choose the base with --base)",
                many.join(", ")
            ),
        )),
    }
}

/// The joints on the path base → tip, in that order.
fn chain_path<'a>(tree: &Tree<'a>, base: &str, tip: &'a str) -> Result<Vec<&'a urdf_rs::Joint>> {
    let up = tree.ancestors(tip)?;
    let Some(k) = up.iter().position(|l| *l == base) else {
        return Err(KinematicsError::UrdfTipNotBelowBase {
            tip: tip.to_owned(),
            base: base.to_owned(),
            above: up[1..].join(", "),
        });
    };
    Ok(up[..k].iter().rev().map(|l| tree.parent[l]).collect())
}

/// The path's moving joints, each with its 1-based place in the chain; fixed joints are
/// folded in, and any other kind on the path is refused.
fn chain_joints<'a>(
    path: &[&'a urdf_rs::Joint],
    base: &str,
    tip: &str,
    summary: &mut ImportSummary,
) -> Result<HashMap<&'a str, usize>> {
    let mut chain: HashMap<&str, usize> = HashMap::new();
    for j in path {
        match j.joint_type {
            urdf_rs::JointType::Fixed => summary.folded.push(j.name.clone()),
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                chain.insert(&j.name, chain.len() + 1);
                summary.joints.push(j.name.clone());
            }
            ref other => {
                return Err(KinematicsError::UrdfUnsupportedJoint {
                    joint: j.name.clone(),
                    kind: urdf_kind(other),
                    reason: format!(
                        "it lies on the chain {base} → {tip}; ftarm models revolute chains \
                         (revolute and continuous joints, fixed ones folded in); choose \
                         another tip, or a base below it"
                    ),
                });
            }
        }
    }
    Ok(chain)
}

/// What the walk of the base's subtree finds: each chain joint's placement in its parent
/// segment, each segment's lumped body (0 = fixed to the base), and the tip's pose in the last
/// segment.
struct Walk {
    placements: Vec<Isometry3<f64>>,
    bodies: Vec<Option<Body>>,
    tool: Isometry3<f64>,
}

/// Walks the base's subtree. Segment s (0 = fixed to the base, k = moved by chain joint k) and
/// the link's pose in the segment's frame (the chain joint's frame after rotation).
fn walk_subtree(
    tree: &Tree<'_>,
    path: &[&urdf_rs::Joint],
    chain: &HashMap<&str, usize>,
    base: &str,
    tip: &str,
    summary: &mut ImportSummary,
) -> Result<Walk> {
    let n = chain.len();
    let mut placements = vec![Isometry3::identity(); n];
    let mut bodies: Vec<Option<Body>> = vec![None; n + 1];
    let mut tool = Isometry3::identity();
    let mut segment_link: Vec<&str> = vec![base; n + 1];
    let mut stack: Vec<(&str, usize, Isometry3<f64>)> = vec![(base, 0, Isometry3::identity())];
    while let Some((link, seg, x)) = stack.pop() {
        if link == tip {
            tool = x;
        }
        if let Some(b) = Body::from_urdf(&tree.links[link].inertial) {
            if seg == 0 {
                summary.dropped.push(link.to_owned());
            } else {
                if link != segment_link[seg] {
                    summary
                        .lumped
                        .push((link.to_owned(), segment_link[seg].to_owned()));
                }
                let b = b.transformed(&x);
                bodies[seg] = Some(match bodies[seg] {
                    Some(acc) => acc.merged(&b),
                    None => b,
                });
            }
        }
        // Children in document order; pushed reversed so that they are visited in that order.
        let mut next = Vec::new();
        for j in tree.kids(link) {
            let origin = x * pose_of(&j.origin);
            if let Some(&k) = chain.get(j.name.as_str()) {
                placements[k - 1] = origin;
                segment_link[k] = &j.child.link;
                next.push((j.child.link.as_str(), k, Isometry3::identity()));
            } else {
                let on_path = path.iter().any(|p| p.name == j.name);
                debug_assert!(!on_path || j.joint_type == urdf_rs::JointType::Fixed);
                let motion = welded_motion(tree, j, chain, summary)?;
                next.push((j.child.link.as_str(), seg, origin * motion));
            }
        }
        stack.extend(next.into_iter().rev());
    }
    Ok(Walk {
        placements,
        bodies,
        tool,
    })
}

/// The motion of a joint off the chain, welded at its zero (or mimic) value and recorded as
/// welded; none for a fixed joint.
fn welded_motion(
    tree: &Tree<'_>,
    j: &urdf_rs::Joint,
    chain: &HashMap<&str, usize>,
    summary: &mut ImportSummary,
) -> Result<Isometry3<f64>> {
    if j.joint_type == urdf_rs::JointType::Fixed {
        return Ok(Isometry3::identity());
    }
    let (value, mimics) = weld_value(tree, j, chain, 0)?;
    summary.welded.push(WeldedJoint {
        name: j.name.clone(),
        kind: urdf_kind(&j.joint_type),
        value,
        mimics,
    });
    Ok(joint_motion(j, value))
}

/// The robot file's joints: kind, limits, placement and lumped link of each chain joint.
fn joint_files(
    path: &[&urdf_rs::Joint],
    chain: &HashMap<&str, usize>,
    walk: &Walk,
    summary: &mut ImportSummary,
) -> Vec<JointFile> {
    let mut joints = Vec::with_capacity(chain.len());
    for (i, j) in path
        .iter()
        .filter(|j| chain.contains_key(j.name.as_str()))
        .enumerate()
    {
        let (kind, limits_deg) = if j.joint_type == urdf_rs::JointType::Continuous {
            summary.continuous.push(j.name.clone());
            (JointKind::Continuous, [f64::NEG_INFINITY, f64::INFINITY])
        } else {
            (
                JointKind::Revolute,
                [j.limit.lower.to_degrees(), j.limit.upper.to_degrees()],
            )
        };
        // A link without mass is massless, not unknown: the dynamics can use it.
        let link = walk.bodies[i + 1].map_or(
            LinkFile {
                mass: 0.0,
                com: [0.0; 3],
                inertia: [[0.0; 3]; 3],
                triangle_inequality: true,
            },
            Body::to_link_file,
        );
        joints.push(JointFile {
            name: Some(j.name.clone()),
            kind,
            placement: Placement::General(general(&walk.placements[i], *j.axis.xyz)),
            limits_deg,
            link: Some(link),
            actuator: None,
            servo_poles_rad_s: None,
        });
    }
    joints
}

/// XML attribute escaping.
fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&apos;")
}

/// Magnitudes below this are rounding noise of the placement arithmetic (e.g. cos 90° · r) and
/// are written as 0 [m, rad, kg·m², …].
const WRITE_ZERO_BELOW: f64 = 1e-15;

/// A number as written in the URDF: the shortest decimal that reads back to the same f64, with
/// −0 and noise below [`WRITE_ZERO_BELOW`] written as 0.
fn num(v: f64) -> f64 {
    if v.abs() < WRITE_ZERO_BELOW { 0.0 } else { v }
}

fn origin_attrs(x: &Isometry3<f64>) -> String {
    let t = x.translation.vector;
    let (r, p, y) = x.rotation.euler_angles();
    format!(
        r#"xyz="{} {} {}" rpy="{} {} {}""#,
        num(t.x),
        num(t.y),
        num(t.z),
        num(r),
        num(p),
        num(y)
    )
}

/// The robot as a URDF document (links with inertial, joints with origin xyz/rpy, axis and
/// limits, and a fixed tool joint). Reading it back with [`Robot::from_urdf_str`] gives the same
/// forward kinematics and inertial parameters.
pub fn to_urdf(robot: &Robot) -> String {
    let chain: &Chain = robot.chain();
    let mut s = String::new();
    let _ = writeln!(s, r#"<?xml version="1.0"?>"#);
    let _ = writeln!(
        s,
        "<!-- {} : written by ftarm-kinematics. Lengths in m, angles in rad, masses in kg, \
         inertias in kg m^2 about the centre of mass. effort = N*Kc*K*Vmax (joint torque at full \
         amplifier input) where the actuator is known, else 0; velocity 0 = not specified (the \
         ftarm robot file has no speed limits); dynamics = joint-side viscous N^2*Fv and \
         Coulomb N*Fs friction. -->",
        esc(robot.name()).replace("--", "- -")
    );
    let _ = writeln!(s, r#"<robot name="{}">"#, esc(robot.name()));
    let _ = writeln!(s, r#"  <link name="base_link"/>"#);
    let mut parent = "base_link".to_owned();
    for (i, j) in chain.joints().iter().enumerate() {
        let child = format!("link{}", i + 1);
        link_xml(&mut s, &child, robot.link(i));
        joint_xml(&mut s, robot, i, j, &parent, &child);
        parent = child;
    }
    let _ = writeln!(s, r#"  <link name="tool"/>"#);
    let _ = writeln!(s, r#"  <joint name="tool_joint" type="fixed">"#);
    let _ = writeln!(s, r#"    <parent link="{parent}"/>"#);
    let _ = writeln!(s, r#"    <child link="tool"/>"#);
    let _ = writeln!(s, "    <origin {}/>", origin_attrs(chain.tool()));
    let _ = writeln!(s, "  </joint>");
    let _ = writeln!(s, "</robot>");
    s
}

/// A `<link>` element: with its `<inertial>` (origin at the centre of mass) where the link's
/// inertial parameters are known, else empty.
fn link_xml(s: &mut String, child: &str, link: Option<&LinkInertia>) {
    let Some(l) = link else {
        let _ = writeln!(s, r#"  <link name="{child}"/>"#);
        return;
    };
    let c = l.com;
    let t = l.inertia;
    let _ = writeln!(s, r#"  <link name="{child}">"#);
    let _ = writeln!(s, "    <inertial>");
    let _ = writeln!(
        s,
        r#"      <origin xyz="{} {} {}" rpy="0 0 0"/>"#,
        num(c.x),
        num(c.y),
        num(c.z)
    );
    let _ = writeln!(s, r#"      <mass value="{}"/>"#, l.mass);
    let _ = writeln!(
        s,
        r#"      <inertia ixx="{}" ixy="{}" ixz="{}" iyy="{}" iyz="{}" izz="{}"/>"#,
        num(t[(0, 0)]),
        num(t[(0, 1)]),
        num(t[(0, 2)]),
        num(t[(1, 1)]),
        num(t[(1, 2)]),
        num(t[(2, 2)])
    );
    let _ = writeln!(s, "    </inertial>");
    let _ = writeln!(s, "  </link>");
}

/// Chain joint `i` as a `<joint>` element from `parent` to `child`: its origin, axis, limits
/// (the effort at full amplifier input where the actuator is known) and joint-side friction.
fn joint_xml(s: &mut String, robot: &Robot, i: usize, j: &Joint, parent: &str, child: &str) {
    let a = j.axis;
    let (effort, dynamics) = match robot.actuator(i) {
        Some(act) => (
            act.gear_ratio * act.torque_constant * act.amplifier_gain * act.voltage_limit,
            Some((
                act.gear_ratio * act.gear_ratio * act.viscous,
                act.gear_ratio * act.coulomb,
            )),
        ),
        None => (0.0, None),
    };
    // A joint without limits is URDF's `continuous` (its <limit> then carries only the effort).
    let unbounded = !j.limits.min.is_finite() && !j.limits.max.is_finite();
    let kind = if unbounded { "continuous" } else { "revolute" };
    let _ = writeln!(s, r#"  <joint name="{}" type="{kind}">"#, esc(&j.name));
    let _ = writeln!(s, r#"    <parent link="{parent}"/>"#);
    let _ = writeln!(s, r#"    <child link="{child}"/>"#);
    let _ = writeln!(s, "    <origin {}/>", origin_attrs(&j.placement));
    let _ = writeln!(
        s,
        r#"    <axis xyz="{} {} {}"/>"#,
        num(a.x),
        num(a.y),
        num(a.z)
    );
    if unbounded {
        let _ = writeln!(s, r#"    <limit effort="{}" velocity="0"/>"#, num(effort));
    } else {
        let _ = writeln!(
            s,
            r#"    <limit lower="{}" upper="{}" effort="{}" velocity="0"/>"#,
            num(j.limits.min),
            num(j.limits.max),
            num(effort)
        );
    }
    if let Some((damping, friction)) = dynamics {
        let _ = writeln!(
            s,
            r#"    <dynamics damping="{damping}" friction="{friction}"/>"#
        );
    }
    let _ = writeln!(s, "  </joint>");
}
