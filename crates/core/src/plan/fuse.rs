//! Trajectory-conditioned grasps (Eq. 3–5): the grasp is rigidly attached to the object at
//! frame 0, `T_tcp,i[t] = T_obj[t] · T_obj[0]⁻¹ · G_i`.

use crate::math::Pose;

/// `object_from_tcp = T_obj[0]⁻¹ · G` (Eq. 3, `eq:object_to_tcp`).
pub fn object_from_tcp(object0: &Pose, grasp: &Pose) -> Pose {
    object0.inverse().mul(grasp)
}

/// The TCP trajectory induced by a grasp (Eq. 4, `eq:tcp_rigid_fusion`; Eq. 5 componentwise).
pub fn fuse(object: &[Pose], grasp: &Pose) -> Vec<Pose> {
    let Some(first) = object.first() else {
        return Vec::new();
    };
    let attach = object_from_tcp(first, grasp);
    object.iter().map(|t| t.mul(&attach)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Mat3, Vec3};

    #[test]
    fn hand_computed_example() {
        // Object starts at (1, 0, 0) unrotated, then moves to (1, 1, 0) rotated 90° about z.
        let o0 = Pose::from_translation(Vec3::new(1.0, 0.0, 0.0));
        let rz = Mat3::new(0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0);
        let o1 = Pose::new(rz, Vec3::new(1.0, 1.0, 0.0));
        // Grasp 0.1 m along +x of the object, pointing down.
        let down = Mat3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0);
        let g = Pose::new(down, Vec3::new(1.1, 0.0, 0.0));
        let tcp = fuse(&[o0, o1], &g);
        assert!((tcp[0].pos - g.pos).norm() < 1e-15);
        assert!((tcp[0].rot - g.rot).norm() < 1e-15);
        // Eq. 5: p = p_obj + R_obj R_obj0ᵀ (p_G − p_obj0) = (1, 1, 0) + Rz · (0.1, 0, 0).
        assert!((tcp[1].pos - Vec3::new(1.0, 1.1, 0.0)).norm() < 1e-15);
        assert!((tcp[1].rot - rz * down).norm() < 1e-15);
    }
}
