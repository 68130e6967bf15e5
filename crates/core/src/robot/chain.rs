//! The links of a robot's URDF tree as the kinematic model places them (for drawing and for
//! the collision bodies attached to them).

use serde::Serialize;

use crate::math::Pose;

/// A link whose frame the model can compute (for drawing): every link of the URDF tree, placed
/// relative to the last chain joint before it; off-chain movable joints are held at zero.
#[derive(Clone, Debug, Serialize)]
pub struct ChainLink {
    /// URDF link name.
    pub name: String,
    /// Index of the last movable chain joint on the path from the root, or `None` when the link
    /// is rigidly attached to the root.
    pub after_joint: Option<usize>,
    /// True when the link lies on the root → tip path.
    pub on_chain: bool,
    /// Index (into [`super::Model::links`]) of the URDF parent link; `None` for the root.
    pub parent: Option<usize>,
    /// Internal: internal frame of `after_joint` (or the root) → link frame.
    #[serde(skip)]
    pub(crate) from_joint: Pose,
    /// The link's mass properties (its URDF `<inertial>`; zero mass when it has none).
    #[serde(skip)]
    pub inertial: Inertial,
}

/// A link's mass properties as its URDF `<inertial>` gives them (REP 103 units): the inertial
/// frame, the mass, and the rotational inertia about the centre of mass in the inertial frame's
/// axes. Read and checked when the model is built; the kinematics never use them (the
/// dynamics do: inverse dynamics needs each link's spatial inertia).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertial {
    /// `link_from_inertial`: origin at the centre of mass.
    pub origin: Pose,
    /// Mass (kg), ≥ 0.
    pub mass: f64,
    /// `[ixx, ixy, ixz, iyy, iyz, izz]` (kg m²) about the centre of mass.
    pub inertia: [f64; 6],
}

impl Default for Inertial {
    fn default() -> Self {
        Self {
            origin: Pose::IDENTITY,
            mass: 0.0,
            inertia: [0.0; 6],
        }
    }
}
