//! An independent forward-kinematics reference for tests: walks the parsed URDF tree with
//! nalgebra `Isometry3` products (`T(xyz) · R(rpy) · Rot(axis, q)`), sharing no code with the
//! library's chain model.

use std::collections::HashMap;

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};

// Used by tests/it (which includes this file with `#[path]`); the core's tests parse once.
#[allow(dead_code)]
pub(crate) fn link_pose(
    urdf: &str,
    link: &str,
    q_by_joint: &HashMap<String, f64>,
) -> Isometry3<f64> {
    link_pose_in(&urdf_rs::read_from_string(urdf).unwrap(), link, q_by_joint)
}

/// [`link_pose`] on a URDF parsed once (the checks below sample hundreds of configurations).
pub(crate) fn link_pose_in(
    robot: &urdf_rs::Robot,
    link: &str,
    q_by_joint: &HashMap<String, f64>,
) -> Isometry3<f64> {
    let mut parent_joint: HashMap<&str, &urdf_rs::Joint> = HashMap::new();
    for j in &robot.joints {
        parent_joint.insert(j.child.link.as_str(), j);
    }
    let mut chain = Vec::new();
    let mut cur = link;
    while let Some(j) = parent_joint.get(cur) {
        chain.push(*j);
        cur = j.parent.link.as_str();
    }
    chain.reverse();
    let mut t = Isometry3::identity();
    for j in chain {
        let o = &j.origin;
        let origin = Isometry3::from_parts(
            Translation3::new(o.xyz[0], o.xyz[1], o.xyz[2]),
            UnitQuaternion::from_euler_angles(o.rpy[0], o.rpy[1], o.rpy[2]),
        );
        let q = q_by_joint.get(&j.name).copied().unwrap_or(0.0);
        let axis = Unit::new_normalize(Vector3::new(j.axis.xyz[0], j.axis.xyz[1], j.axis.xyz[2]));
        let motion = match j.joint_type {
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&axis, q),
            ),
            urdf_rs::JointType::Prismatic => Isometry3::from_parts(
                Translation3::from(axis.into_inner() * q),
                UnitQuaternion::identity(),
            ),
            _ => Isometry3::identity(),
        };
        t = t * origin * motion;
    }
    t
}
