//! The links of a robot's URDF tree as the kinematic model places them (for drawing and for
//! the collision bodies attached to them).

use serde::Serialize;

use crate::math::{Mat3, Pose, Vec3};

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

/// A rigid body's mass properties in a joint's internal frame: the mass, the centre of mass and
/// the rotational inertia about the centre of mass (kg m²).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyInertia {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass (m).
    pub com: Vec3,
    /// Rotational inertia about `com`.
    pub inertia: Mat3,
}

impl Default for BodyInertia {
    fn default() -> Self {
        Self {
            mass: 0.0,
            com: Vec3::zeros(),
            inertia: Mat3::zeros(),
        }
    }
}

impl BodyInertia {
    /// A URDF `<inertial>` (`[ixx, ixy, ixz, iyy, iyz, izz]` about the centre of mass, in the
    /// inertial frame) placed at `frame_from_inertial`.
    pub fn from_urdf(mass: f64, inertia: [f64; 6], frame_from_inertial: &Pose) -> Self {
        let [xx, xy, xz, yy, yz, zz] = inertia;
        let i = Mat3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz);
        let r = frame_from_inertial.rot;
        Self {
            mass,
            com: frame_from_inertial.pos,
            inertia: r * i * r.transpose(),
        }
    }

    /// The two bodies as one (parallel-axis theorem).
    pub fn add(&self, o: &Self) -> Self {
        let m = self.mass + o.mass;
        if m <= 0.0 {
            return Self::default();
        }
        let c = (self.com * self.mass + o.com * o.mass) / m;
        let shift = |b: &Self| {
            let d = b.com - c;
            (Mat3::identity() * d.norm_squared() - d * d.transpose()) * b.mass
        };
        Self {
            mass: m,
            com: c,
            inertia: self.inertia + o.inertia + shift(self) + shift(o),
        }
    }

    /// This body seen from another frame: `other_from_this`.
    pub fn moved(&self, other_from_this: &Pose) -> Self {
        let r = other_from_this.rot;
        Self {
            mass: self.mass,
            com: other_from_this.transform_point(&self.com),
            inertia: r * self.inertia * r.transpose(),
        }
    }
}
