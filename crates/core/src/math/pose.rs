//! A rigid transform `a_from_b` stored as a rotation matrix and a translation.

use serde::{Deserialize, Serialize};

use super::{Mat3, Mat4, Vec3};

/// Rigid transform: `p_a = rot · p_b + pos`. Named `a_from_b` where it is stored.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Rotation part (orthonormal, det +1).
    pub rot: Mat3,
    /// Translation part, metres.
    pub pos: Vec3,
}

impl Default for Pose {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Pose {
    /// The identity transform.
    pub const IDENTITY: Self = Self {
        rot: Mat3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        pos: Vec3::new(0.0, 0.0, 0.0),
    };

    /// From rotation and translation.
    #[inline]
    pub fn new(rot: Mat3, pos: Vec3) -> Self {
        Self { rot, pos }
    }

    /// Pure translation.
    pub fn from_translation(pos: Vec3) -> Self {
        Self {
            rot: Mat3::identity(),
            pos,
        }
    }

    /// URDF origin: `T(xyz) · Rz(yaw) · Ry(pitch) · Rx(roll)`.
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        let rot = nalgebra::Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]).into_inner();
        Self {
            rot,
            pos: Vec3::new(xyz[0], xyz[1], xyz[2]),
        }
    }

    /// From a position and a unit quaternion `[x, y, z, w]` (normalised here).
    pub fn from_pos_quat(pos: [f64; 3], xyzw: [f64; 4]) -> Self {
        let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            xyzw[3], xyzw[0], xyzw[1], xyzw[2],
        ));
        Self {
            rot: q.to_rotation_matrix().into_inner(),
            pos: Vec3::new(pos[0], pos[1], pos[2]),
        }
    }

    /// Composition `self · other` (`a_from_b · b_from_c = a_from_c`).
    #[inline(always)]
    pub fn mul(&self, other: &Self) -> Self {
        // Written out: nalgebra's generic product is not fully unrolled for 3 × 3.
        let a = self.rot.as_slice(); // column-major
        let b = other.rot.as_slice();
        let mut r = [0.0; 9];
        for c in 0..3 {
            let (b0, b1, b2) = (b[3 * c], b[3 * c + 1], b[3 * c + 2]);
            r[3 * c] = a[0] * b0 + a[3] * b1 + a[6] * b2;
            r[3 * c + 1] = a[1] * b0 + a[4] * b1 + a[7] * b2;
            r[3 * c + 2] = a[2] * b0 + a[5] * b1 + a[8] * b2;
        }
        let (p0, p1, p2) = (other.pos.x, other.pos.y, other.pos.z);
        Self {
            rot: Mat3::from_column_slice(&r),
            pos: Vec3::new(
                a[0] * p0 + a[3] * p1 + a[6] * p2 + self.pos.x,
                a[1] * p0 + a[4] * p1 + a[7] * p2 + self.pos.y,
                a[2] * p0 + a[5] * p1 + a[8] * p2 + self.pos.z,
            ),
        }
    }

    /// Inverse transform (`b_from_a` from `a_from_b`).
    #[inline]
    pub fn inverse(&self) -> Self {
        let rt = self.rot.transpose();
        Self {
            rot: rt,
            pos: -(rt * self.pos),
        }
    }

    /// Applies the transform to a point.
    #[inline]
    pub fn transform_point(&self, p: &Vec3) -> Vec3 {
        self.rot * p + self.pos
    }

    /// Homogeneous 4×4 matrix.
    pub fn to_matrix(&self) -> Mat4 {
        let mut m = Mat4::identity();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rot);
        m.fixed_view_mut::<3, 1>(0, 3).copy_from(&self.pos);
        m
    }

    /// Row-major 4×4 array (the JSON layout used by the CLI and scene files).
    pub fn to_rows(&self) -> [[f64; 4]; 4] {
        let m = self.to_matrix();
        let mut rows = [[0.0; 4]; 4];
        for (r, row) in rows.iter_mut().enumerate() {
            for (c, v) in row.iter_mut().enumerate() {
                *v = m[(r, c)];
            }
        }
        rows
    }

    /// Quaternion `[x, y, z, w]` of the rotation, canonicalised with `w ≥ 0` (see
    /// [`super::quat::canonical_w_positive`]).
    pub fn quaternion_xyzw(&self) -> [f64; 4] {
        super::quat::canonical_w_positive(super::quat::from_rotation(&self.rot))
    }

    /// The pose as a row `[x, y, z, qx, qy, qz, qw]` with `w ≥ 0` (the files' pose rows).
    pub fn to_row(&self) -> [f64; 7] {
        let q = self.quaternion_xyzw();
        [self.pos.x, self.pos.y, self.pos.z, q[0], q[1], q[2], q[3]]
    }

    /// A row `[x, y, z, qx, qy, qz, qw]` as a pose (the inverse of [`Self::to_row`]).
    pub fn from_row(r: &[f64; 7]) -> Self {
        Self::from_pos_quat([r[0], r[1], r[2]], [r[3], r[4], r[5], r[6]])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_composes_to_identity() {
        let a = Pose::from_xyz_rpy([0.1, -0.2, 0.3], [0.4, -1.1, 2.0]);
        let i = a.mul(&a.inverse());
        assert!((i.rot - Mat3::identity()).norm() < 1e-15);
        assert!(i.pos.norm() < 1e-15);
    }

    #[test]
    fn rpy_is_fixed_axis_zyx() {
        let (r, p, y) = (0.3, -0.7, 1.2);
        let a = Pose::from_xyz_rpy([0.0; 3], [r, p, y]).rot;
        let rx = nalgebra::Rotation3::from_axis_angle(&Vec3::x_axis(), r);
        let ry = nalgebra::Rotation3::from_axis_angle(&Vec3::y_axis(), p);
        let rz = nalgebra::Rotation3::from_axis_angle(&Vec3::z_axis(), y);
        let b = (rz * ry * rx).into_inner();
        assert!((a - b).norm() < 1e-15);
    }

    #[test]
    fn quaternion_round_trip() {
        let a = Pose::from_xyz_rpy([0.1, 0.2, 0.3], [2.9, 0.1, -3.0]);
        let q = a.quaternion_xyzw();
        assert!(q[3] >= 0.0);
        let b = Pose::from_pos_quat([0.1, 0.2, 0.3], q);
        assert!((a.rot - b.rot).norm() < 1e-14);
    }
}
