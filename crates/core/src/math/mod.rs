//! Rigid-body and SPD math on nalgebra.
//!
//! - [`Pose`]: a rigid transform with a rotation matrix (the kinematics' working type).
//! - [`so3`]: exp / log on SO(3) and the geodesic rotation error (Eq. 9, `eq:rotation_error`).
//! - [`se3`]: exp / log on SE(3) for twists `[v, ω]` (translational part first), used by the
//!   left-multiplied waypoint update (Eq. 14, `eq:se3_base_update`).
//! - [`quat`]: quaternion canonicalisation to one hemisphere (the double-cover rule).
//! - [`spd`]: SPD square root, inverse square root, log and the AIRM distance (Eq. 17, `eq:airm`).
//! - [`spline`]: the clamped C² cubic joint path through waypoints (the path model).
//! - [`series`]: per-frame, per-joint values stored flat ([`series::FrameSeries`]).
//! - [`sym6`]: eigenvalues of a symmetric 6 × 6 matrix (no eigenvectors, no allocation).

pub mod pose;
pub mod quat;
pub mod se3;
pub mod series;
pub mod so3;
pub mod spd;
pub mod spline;
pub mod sym6;
#[allow(clippy::excessive_precision)]
mod trig;

pub use pose::Pose;

/// 3-vector of f64.
pub type Vec3 = nalgebra::Vector3<f64>;
/// 3×3 matrix of f64.
pub type Mat3 = nalgebra::Matrix3<f64>;
/// 4×4 matrix of f64.
pub type Mat4 = nalgebra::Matrix4<f64>;
/// 6-vector of f64 (twists, Jacobian columns; translational part first).
pub type Vec6 = nalgebra::Vector6<f64>;
/// 6×6 matrix of f64.
pub type Mat6 = nalgebra::Matrix6<f64>;

pub use trig::{sin_cos, sin_cos_lanes};

/// Wraps an angle to `[-π, π)`.
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if (-PI..PI).contains(&a) {
        a
    } else {
        (a + PI).rem_euclid(TAU) - PI
    }
}
