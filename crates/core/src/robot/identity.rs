//! A robot's identity by content, not by path: the chain's joints (names, types, axes, origins,
//! limits), the tip and the TCP offset. Two models built from the same URDF through different
//! paths (`a/../a/robot.urdf`, a scene-relative path, a copy) have the same identity; a QGMM
//! prior stores it (its model file's `meta.identity`) so that a mismatch names what differs.

use serde::{Deserialize, Serialize};
use sha2::Digest as _;

use super::model::{JointKind, Model};

/// One chain joint as the identity sees it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointIdentity {
    /// URDF joint name.
    pub name: String,
    /// `revolute`, `continuous` or `prismatic`.
    pub kind: JointKind,
    /// Unit axis in the joint frame.
    pub axis: [f64; 3],
    /// The joint's `<origin>` as `[x, y, z, qx, qy, qz, qw]` (w ≥ 0).
    pub origin: [f64; 7],
    /// Lower and upper position limits.
    pub limits: [f64; 2],
}

/// The content identity of a model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotIdentity {
    /// SHA-256 (hex) of the canonical JSON of `joints`, `tip` and `tcp_offset`.
    pub sha256: String,
    /// The chain's joints, root to tip.
    pub joints: Vec<JointIdentity>,
    /// Tip link.
    pub tip: String,
    /// TCP offset `tip_from_tcp` as `[x, y, z, qx, qy, qz, qw]`.
    pub tcp_offset: [f64; 7],
}

/// Two numbers agree when they differ by less than this (URDF text round trips exactly; this
/// absorbs `rpy` → quaternion conversions on other machines).
const TOL: f64 = 1e-9;

fn close(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= TOL)
}

impl RobotIdentity {
    /// The identity of `model`.
    pub fn of(model: &Model) -> Self {
        let joints: Vec<JointIdentity> = model
            .joints
            .iter()
            .map(|j| JointIdentity {
                name: j.name.clone(),
                kind: j.kind,
                axis: j.axis,
                origin: j.origin.to_row(),
                limits: [j.lower, j.upper],
            })
            .collect();
        let tcp_offset = model.tcp_offset.to_row();
        let canonical = serde_json::json!({
            "joints": joints,
            "tip": model.tip_link,
            "tcp_offset": tcp_offset,
        });
        let sha256 = format!(
            "{:x}",
            sha2::Sha256::digest(canonical.to_string().as_bytes())
        );
        Self {
            sha256,
            joints,
            tip: model.tip_link.clone(),
            tcp_offset,
        }
    }

    /// `None` when `other` is the same robot (equal within 1e-9), else what differs first: the
    /// number of joints, a joint (by index and name, and which property), the tip, or the TCP
    /// offset.
    pub fn difference(&self, other: &Self) -> Option<String> {
        if self.sha256 == other.sha256 {
            return None;
        }
        if self.joints.len() != other.joints.len() {
            return Some(format!(
                "the chain has {} joints ({}), not {} ({})",
                other.joints.len(),
                names(&other.joints),
                self.joints.len(),
                names(&self.joints)
            ));
        }
        for (i, (a, b)) in self.joints.iter().zip(&other.joints).enumerate() {
            let what = if a.name != b.name {
                Some(format!("is \"{}\", not \"{}\"", b.name, a.name))
            } else if a.kind != b.kind {
                Some(format!("is {:?}, not {:?}", b.kind, a.kind))
            } else if !close(&a.axis, &b.axis) {
                Some(format!("has axis {:?}, not {:?}", b.axis, a.axis))
            } else if !close(&a.origin, &b.origin) {
                Some(format!("has origin {:?}, not {:?}", b.origin, a.origin))
            } else if !close(&a.limits, &b.limits) {
                Some(format!("has limits {:?}, not {:?}", b.limits, a.limits))
            } else {
                None
            };
            if let Some(w) = what {
                return Some(format!("joint {i} (\"{}\") {w}", a.name));
            }
        }
        if self.tip != other.tip {
            return Some(format!(
                "the tip is \"{}\", not \"{}\"",
                other.tip, self.tip
            ));
        }
        if !close(&self.tcp_offset, &other.tcp_offset) {
            return Some(format!(
                "the TCP offset is {:?}, not {:?}",
                other.tcp_offset, self.tcp_offset
            ));
        }
        // Equal within the tolerance: the same robot.
        None
    }
}

fn names(j: &[JointIdentity]) -> String {
    j.iter()
        .map(|j| j.name.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::{Robot, TipChoice};

    #[test]
    fn identity_names_the_first_difference() {
        let a = RobotIdentity::of(&Robot::load("rm75", &TipChoice::Default).unwrap());
        assert_eq!(a.sha256.len(), 64);
        assert_eq!(a.difference(&a.clone()), None);
        let no_tcp = RobotIdentity::of(&Robot::load("rm75", &TipChoice::DefaultNoTcp).unwrap());
        assert!(a.difference(&no_tcp).unwrap().contains("TCP offset"));
        let short =
            RobotIdentity::of(&Robot::load("rm75", &TipChoice::Link("link_6".into())).unwrap());
        assert!(a.difference(&short).unwrap().contains("6 joints"));
        let mut moved = a.clone();
        moved.sha256.clear();
        moved.joints[3].limits[1] += 0.1;
        let d = a.difference(&moved).unwrap();
        assert!(d.starts_with("joint 3 (\"joint_4\") has limits"), "{d}");
        let panda = RobotIdentity::of(&Robot::load("panda", &TipChoice::Default).unwrap());
        assert!(a.difference(&panda).unwrap().contains("panda_joint1"));
    }
}
