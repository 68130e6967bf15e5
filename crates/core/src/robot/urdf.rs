//! URDF → [`Model`]: the serial chain from the root link to a tip link.
//!
//! Read: links, joints (revolute, continuous, prismatic, fixed), origins, axes, limits,
//! `<mimic>` (reported; the chain treats every chain joint as independent), and each link's
//! `<inertial>` (finite, mass ≥ 0; [`super::Inertial`]). The `<collision>` elements are the
//! geometry model's ([`super::collision::GeometryModel::from_urdf`]). Ignored: visuals, dynamics,
//! calibration, safety controllers, transmissions, gazebo tags. Off-chain movable joints are
//! held at zero when placing off-chain link frames.
//!
//! Errors name the element (urdf-rs keeps no line numbers): a tip that does not exist, a loop
//! or a link with two parents, a chain with no movable joint, a revolute/prismatic joint without
//! limits, non-finite numbers, an unsupported joint type on the chain.

use std::collections::{HashMap, HashSet};

use urdf_rs::JointType;

use super::chain::{ChainLink, Inertial};
use super::model::{Joint, JointKind, Model, OffChainJoint, SignedPerm};
use crate::math::{Mat3, Pose, Vec3};
use crate::{Error, Result};

/// True when link `start` is `ancestor` or lies below it (`parent_of`: child → parent link).
fn descends_from<'a>(
    parent_of: &HashMap<&'a str, &'a str>,
    ancestor: &str,
    start: &'a str,
) -> bool {
    let mut l = start;
    loop {
        if l == ancestor {
            return true;
        }
        match parent_of.get(l) {
            Some(p) => l = p,
            None => return false,
        }
    }
}

/// How to cut the chain out of the URDF tree.
#[derive(Clone, Debug, Default)]
pub struct ModelOptions {
    /// Tip link; `None` picks the unique deepest leaf (counting movable joints).
    pub tip: Option<String>,
    /// `tip_from_tcp` applied after the tip, or `None` for the tip frame itself.
    pub tcp_offset: Option<Pose>,
    /// Values (rad or m) of movable joints off the chain (fingers, a jaw): where their links are
    /// placed. Every other off-chain joint is held at 0.
    pub fixed_joints: std::collections::BTreeMap<String, f64>,
}

fn model_err(origin: &str, element: String, message: impl Into<String>) -> Error {
    Error::UrdfModel {
        origin: origin.to_owned(),
        element,
        message: message.into(),
    }
}

/// Rotation `A` with `A · e_z = axis`; exact for the signed coordinate axes.
fn align_z_to(axis: &Vec3) -> Mat3 {
    let exact = |x: f64, y: f64, z: f64| axis.x == x && axis.y == y && axis.z == z;
    if exact(0.0, 0.0, 1.0) {
        Mat3::identity()
    } else if exact(0.0, 0.0, -1.0) {
        Mat3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0)
    } else if exact(1.0, 0.0, 0.0) {
        Mat3::new(0.0, 0.0, 1.0, 0.0, 1.0, 0.0, -1.0, 0.0, 0.0)
    } else if exact(-1.0, 0.0, 0.0) {
        Mat3::new(0.0, 0.0, -1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0)
    } else if exact(0.0, 1.0, 0.0) {
        Mat3::new(1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -1.0, 0.0)
    } else if exact(0.0, -1.0, 0.0) {
        Mat3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0)
    } else {
        nalgebra::Rotation3::rotation_between(&Vec3::z(), axis)
            .map(|r| r.into_inner())
            .unwrap_or_else(|| Mat3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0))
    }
}

fn finite3(origin: &str, element: &str, what: &str, v: [f64; 3]) -> Result<[f64; 3]> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(v)
    } else {
        Err(model_err(
            origin,
            element.to_owned(),
            format!("{what} {v:?} is not finite"),
        ))
    }
}

/// A link's `<inertial>`, checked: finite numbers and a mass ≥ 0 (a link without one has mass 0).
fn inertial(origin: &str, link: &urdf_rs::Link) -> Result<Inertial> {
    let el = format!("link \"{}\" <inertial>", link.name);
    let i = &link.inertial;
    let xyz = finite3(origin, &el, "origin xyz", i.origin.xyz.0)?;
    let rpy = finite3(origin, &el, "origin rpy", i.origin.rpy.0)?;
    let m = i.mass.value;
    if !(m.is_finite() && m >= 0.0) {
        return Err(model_err(
            origin,
            el,
            format!("mass {m} must be a finite number >= 0"),
        ));
    }
    let t = &i.inertia;
    let inertia = [t.ixx, t.ixy, t.ixz, t.iyy, t.iyz, t.izz];
    if !inertia.iter().all(|v| v.is_finite()) {
        return Err(model_err(
            origin,
            el,
            format!("inertia {inertia:?} is not finite"),
        ));
    }
    Ok(Inertial {
        origin: Pose::from_xyz_rpy(xyz, rpy),
        mass: m,
        inertia,
    })
}

fn origin_pose(origin: &str, j: &urdf_rs::Joint) -> Result<Pose> {
    let el = format!("joint \"{}\"", j.name);
    let xyz = finite3(origin, &el, "origin xyz", j.origin.xyz.0)?;
    let rpy = finite3(origin, &el, "origin rpy", j.origin.rpy.0)?;
    Ok(Pose::from_xyz_rpy(xyz, rpy))
}

/// Parses URDF text and builds the chain model. `origin` names the source in errors.
pub fn model_from_urdf_str(text: &str, origin: &str, opts: &ModelOptions) -> Result<Model> {
    super::urdf_check::precheck(text, origin)?;
    let robot = urdf_rs::read_from_string(text).map_err(|e| Error::UrdfParse {
        origin: origin.to_owned(),
        message: e.to_string(),
    })?;
    model_from_urdf(&robot, origin, opts)
}

/// Builds the chain model from a parsed URDF.
pub fn model_from_urdf(robot: &urdf_rs::Robot, origin: &str, opts: &ModelOptions) -> Result<Model> {
    // --- Graph checks.
    let mut link_set = HashSet::new();
    for l in &robot.links {
        if !link_set.insert(l.name.as_str()) {
            return Err(model_err(
                origin,
                format!("link \"{}\"", l.name),
                "declared twice",
            ));
        }
    }
    if link_set.is_empty() {
        return Err(model_err(origin, "robot".into(), "has no links"));
    }
    let mut joint_names = HashSet::new();
    let mut parent_joint: HashMap<&str, usize> = HashMap::new();
    let mut children: HashMap<&str, Vec<usize>> = HashMap::new();
    for (ji, j) in robot.joints.iter().enumerate() {
        let el = format!("joint \"{}\"", j.name);
        if !joint_names.insert(j.name.as_str()) {
            return Err(model_err(origin, el, "declared twice"));
        }
        for (role, l) in [("parent", &j.parent.link), ("child", &j.child.link)] {
            if !link_set.contains(l.as_str()) {
                return Err(model_err(
                    origin,
                    el,
                    format!("{role} link \"{l}\" does not exist"),
                ));
            }
        }
        if j.parent.link == j.child.link {
            return Err(model_err(origin, el, "joins a link to itself (a loop)"));
        }
        if let Some(&other) = parent_joint.get(j.child.link.as_str()) {
            return Err(model_err(
                origin,
                format!("link \"{}\"", j.child.link),
                format!(
                    "has two parent joints (\"{}\" and \"{}\"): the URDF is not a tree (a loop)",
                    robot.joints[other].name, j.name
                ),
            ));
        }
        parent_joint.insert(j.child.link.as_str(), ji);
        children.entry(j.parent.link.as_str()).or_default().push(ji);
    }
    for j in &robot.joints {
        if let Some(m) = &j.mimic
            && !joint_names.contains(m.joint.as_str())
        {
            return Err(model_err(
                origin,
                format!("joint \"{}\"", j.name),
                format!(
                    "<mimic joint=\"{}\">: no joint of that name exists",
                    m.joint
                ),
            ));
        }
    }
    if robot.joints.len() > crate::limits::MAX_URDF_ELEMENTS
        || robot.links.len() > crate::limits::MAX_URDF_ELEMENTS
    {
        return Err(model_err(
            origin,
            "robot".into(),
            format!(
                "more than {} links or joints",
                crate::limits::MAX_URDF_ELEMENTS
            ),
        ));
    }
    let roots: Vec<&str> = robot
        .links
        .iter()
        .map(|l| l.name.as_str())
        .filter(|l| !parent_joint.contains_key(l))
        .collect();
    let root = match roots.as_slice() {
        [r] => *r,
        [] => {
            return Err(model_err(
                origin,
                "robot".into(),
                "every link has a parent joint: the joint graph has a loop",
            ));
        }
        many => {
            return Err(model_err(
                origin,
                "robot".into(),
                format!("several root links (not connected): {}", many.join(", ")),
            ));
        }
    };

    // Path (joint indices) from the root to every link; detects cycles not reachable from root.
    let path_to = |link: &str| -> Result<Vec<usize>> {
        let mut path = Vec::new();
        let mut cur = link;
        while let Some(&ji) = parent_joint.get(cur) {
            path.push(ji);
            if path.len() > robot.joints.len() {
                return Err(model_err(
                    origin,
                    format!("joint \"{}\"", robot.joints[ji].name),
                    "lies on a loop",
                ));
            }
            cur = robot.joints[ji].parent.link.as_str();
        }
        path.reverse();
        Ok(path)
    };
    for l in &robot.links {
        path_to(&l.name)?;
    }
    let is_movable = |j: &urdf_rs::Joint| {
        matches!(
            j.joint_type,
            JointType::Revolute | JointType::Continuous | JointType::Prismatic
        )
    };

    // --- Tip.
    let tip = match &opts.tip {
        Some(t) => {
            if !link_set.contains(t.as_str()) {
                let mut names: Vec<&str> = link_set.iter().copied().collect();
                names.sort_unstable();
                return Err(model_err(
                    origin,
                    format!("tip link \"{t}\""),
                    format!("does not exist (links: {})", names.join(", ")),
                ));
            }
            t.clone()
        }
        None => {
            let mut best: Vec<(&str, usize)> = Vec::new();
            for l in &robot.links {
                if children.contains_key(l.name.as_str()) {
                    continue;
                }
                let depth = path_to(&l.name)?
                    .iter()
                    .filter(|&&ji| is_movable(&robot.joints[ji]))
                    .count();
                match best.first() {
                    Some(&(_, d)) if depth < d => {}
                    Some(&(_, d)) if depth == d => best.push((&l.name, depth)),
                    _ => best = vec![(&l.name, depth)],
                }
            }
            match best.as_slice() {
                [(t, _)] => (*t).to_owned(),
                many => {
                    let names: Vec<&str> = many.iter().map(|(n, _)| *n).collect();
                    return Err(model_err(
                        origin,
                        "tip".into(),
                        format!(
                            "several deepest leaf links ({}); choose one with --tip",
                            names.join(", ")
                        ),
                    ));
                }
            }
        }
    };

    // --- Chain.
    let path = path_to(&tip)?;
    let mut joints = Vec::new();
    let mut chain_index: HashMap<usize, usize> = HashMap::new();
    let mut acc = Pose::IDENTITY; // current internal frame (or root) → current link frame
    for &ji in &path {
        let j = &robot.joints[ji];
        let el = format!("joint \"{}\"", j.name);
        let o = origin_pose(origin, j)?;
        let kind = match j.joint_type {
            JointType::Fixed => {
                acc = acc.mul(&o);
                continue;
            }
            JointType::Revolute => JointKind::Revolute,
            JointType::Continuous => JointKind::Continuous,
            JointType::Prismatic => JointKind::Prismatic,
            ref other => {
                return Err(model_err(
                    origin,
                    el,
                    format!("type {other:?} is not supported on the chain to \"{tip}\""),
                ));
            }
        };
        let axis = Vec3::from(finite3(origin, &el, "axis", j.axis.xyz.0)?);
        let n = axis.norm();
        if n < 1e-12 {
            return Err(model_err(origin, el, "axis has zero length"));
        }
        let axis = axis / n;
        let lim = &j.limit;
        let (lower, upper) = if kind == JointKind::Continuous {
            (-std::f64::consts::PI, std::f64::consts::PI)
        } else {
            let missing =
                lim.lower == 0.0 && lim.upper == 0.0 && lim.velocity == 0.0 && lim.effort == 0.0;
            if missing || !lim.lower.is_finite() || !lim.upper.is_finite() {
                return Err(model_err(
                    origin,
                    el,
                    format!(
                        "{} joint has no <limit lower upper> (only continuous joints may be unbounded)",
                        if kind == JointKind::Prismatic {
                            "prismatic"
                        } else {
                            "revolute"
                        }
                    ),
                ));
            }
            if lim.lower > lim.upper {
                return Err(model_err(
                    origin,
                    el,
                    format!("limit lower {} > upper {}", lim.lower, lim.upper),
                ));
            }
            (lim.lower, lim.upper)
        };
        let velocity = if lim.velocity > 0.0 && lim.velocity.is_finite() {
            lim.velocity
        } else {
            f64::INFINITY
        };
        let a = align_z_to(&axis);
        let prev_from_joint = acc.mul(&o).mul(&Pose::new(a, Vec3::zeros()));
        acc = Pose::new(a.transpose(), Vec3::zeros());
        chain_index.insert(ji, joints.len());
        joints.push(Joint {
            name: j.name.clone(),
            kind,
            lower,
            upper,
            velocity,
            effort: lim.effort,
            parent_link: j.parent.link.clone(),
            child_link: j.child.link.clone(),
            axis: [axis.x, axis.y, axis.z],
            origin: o,
            mimic: j.mimic.as_ref().map(|m| m.joint.clone()),
            perm: SignedPerm::detect(&prev_from_joint.rot),
            prev_from_joint,
            joint_to_link: a.transpose(),
        });
    }
    if joints.is_empty() {
        return Err(model_err(
            origin,
            format!("chain \"{root}\" → \"{tip}\""),
            "has no movable joint",
        ));
    }
    let has_tcp = opts.tcp_offset.is_some();
    let tcp_offset = opts.tcp_offset.unwrap_or(Pose::IDENTITY);
    let last_to_tcp = acc.mul(&tcp_offset);

    // --- Every link frame, relative to the last chain joint before it.
    let on_chain: HashSet<&str> = std::iter::once(root)
        .chain(path.iter().map(|&ji| robot.joints[ji].child.link.as_str()))
        .collect();
    let urdf_links: HashMap<&str, &urdf_rs::Link> =
        robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
    let mut links = Vec::with_capacity(robot.links.len());
    let mut stack = vec![(root, None::<usize>, Pose::IDENTITY, None::<usize>)];
    while let Some((name, after, from, parent)) = stack.pop() {
        let me = links.len();
        links.push(ChainLink {
            name: name.to_owned(),
            after_joint: after,
            on_chain: on_chain.contains(name),
            parent,
            from_joint: from,
            inertial: match urdf_links.get(name) {
                Some(l) => inertial(origin, l)?,
                None => Inertial::default(),
            },
        });
        for &ji in children
            .get(name)
            .map(Vec::as_slice)
            .unwrap_or(&[])
            .iter()
            .rev()
        {
            let j = &robot.joints[ji];
            let child = j.child.link.as_str();
            if let Some(&k) = chain_index.get(&ji) {
                stack.push((
                    child,
                    Some(k),
                    Pose::new(joints[k].joint_to_link, Vec3::zeros()),
                    Some(me),
                ));
            } else {
                let mut o = origin_pose(origin, j)?;
                if let Some(&v) = opts.fixed_joints.get(&j.name) {
                    let axis = Vec3::from(j.axis.xyz.0);
                    let axis = axis.try_normalize(1e-12).unwrap_or_else(Vec3::z);
                    o = o.mul(&match j.joint_type {
                        JointType::Prismatic => Pose::from_translation(axis * v),
                        _ => Pose::new(crate::math::so3::exp(&(axis * v)), Vec3::zeros()),
                    });
                }
                stack.push((child, after, from.mul(&o), Some(me)));
            }
        }
    }

    // Movable joints off the chain (fingers, a jaw below the tip, an ee_link's joint): held at 0.
    let parent_of: HashMap<&str, &str> = robot
        .joints
        .iter()
        .map(|j| (j.child.link.as_str(), j.parent.link.as_str()))
        .collect();
    let below_tip = |start: &str| descends_from(&parent_of, &tip, start);
    let off_chain: Vec<OffChainJoint> = robot
        .joints
        .iter()
        .enumerate()
        .filter(|(ji, j)| !chain_index.contains_key(ji) && j.joint_type != JointType::Fixed)
        .map(|(_, j)| OffChainJoint {
            name: j.name.clone(),
            kind: format!("{:?}", j.joint_type).to_lowercase(),
            parent_link: j.parent.link.clone(),
            child_link: j.child.link.clone(),
            below_tip: below_tip(&j.parent.link),
        })
        .collect();
    for (name, &v) in &opts.fixed_joints {
        let el = format!("fixed_joints.{name}");
        let Some(j) = robot.joints.iter().find(|j| &j.name == name) else {
            return Err(model_err(origin, el, "is not a joint of the URDF"));
        };
        if joints.iter().any(|c| &c.name == name) {
            return Err(model_err(
                origin,
                el,
                "is on the chain: its value comes from the trajectory",
            ));
        }
        if j.joint_type == JointType::Fixed {
            return Err(model_err(origin, el, "is a fixed joint"));
        }
        let bounded = matches!(j.joint_type, JointType::Revolute | JointType::Prismatic);
        if !v.is_finite() || (bounded && !(j.limit.lower..=j.limit.upper).contains(&v)) {
            return Err(model_err(
                origin,
                el,
                format!(
                    "{v} is not within the joint's limits [{}, {}]",
                    j.limit.lower, j.limit.upper
                ),
            ));
        }
    }
    if joints.len() > crate::limits::MAX_JOINTS {
        return Err(model_err(
            origin,
            format!("tip link \"{tip}\""),
            format!(
                "the chain has {} movable joints, more than the {} supported",
                joints.len(),
                crate::limits::MAX_JOINTS
            ),
        ));
    }
    // A tip picked automatically may end in a gripper's own joint (the Z1's jaw): say so.
    let mut warnings = Vec::new();
    if opts.tip.is_none()
        && let Some(last) = joints.last()
    {
        let looks = |n: &str| {
            let n = n.to_lowercase();
            ["grip", "finger", "jaw", "claw"]
                .iter()
                .any(|k| n.contains(k))
        };
        if looks(&last.name) || looks(&last.child_link) {
            warnings.push(format!(
                "{origin}: the automatically chosen tip \"{tip}\" puts joint \"{}\" (a gripper joint, by its name) on the chain as joint {} of {}; pass --tip {} (or the scene's robot.tip) to leave it out",
                last.name,
                joints.len(),
                joints.len(),
                last.parent_link
            ));
        }
    }
    let mut model = Model {
        off_chain,
        warnings,
        name: robot.name.clone(),
        origin: origin.to_owned(),
        root_link: root.to_owned(),
        tip_link: tip,
        tcp_offset,
        has_tcp,
        joints,
        links,
        last_to_tcp,
        inertias: Vec::new(),
        dynamic_limits: Vec::new(),
        limits_source: None,
    };
    model.inertias = model.lumped_inertias();
    model.dynamic_limits = model.urdf_dynamic_limits();
    Ok(model)
}
