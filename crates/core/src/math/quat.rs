//! Unit quaternions `[x, y, z, w]` and their canonicalisation to one hemisphere.
//!
//! `q` and `−q` are the same rotation (the double cover). Printing uses `w ≥ 0` with a
//! deterministic tie rule at `w = 0` ([`canonical_w_positive`]). Reachability models must not
//! be fragile at that boundary (top-down grasps sit on it), so they canonicalise towards a
//! reference orientation instead ([`canonical_towards`]).

use super::Mat3;

/// Quaternion `[x, y, z, w]` of a rotation matrix (Shepperd's method: numerically stable for
/// every rotation, including angles near π).
pub fn from_rotation(r: &Mat3) -> [f64; 4] {
    let (m00, m11, m22) = (r[(0, 0)], r[(1, 1)], r[(2, 2)]);
    let trace = m00 + m11 + m22;
    let q = if trace > 0.0 {
        let s = (trace + 1.0).sqrt() * 2.0;
        [
            (r[(2, 1)] - r[(1, 2)]) / s,
            (r[(0, 2)] - r[(2, 0)]) / s,
            (r[(1, 0)] - r[(0, 1)]) / s,
            0.25 * s,
        ]
    } else if m00 > m11 && m00 > m22 {
        let s = (1.0 + m00 - m11 - m22).sqrt() * 2.0;
        [
            0.25 * s,
            (r[(0, 1)] + r[(1, 0)]) / s,
            (r[(0, 2)] + r[(2, 0)]) / s,
            (r[(2, 1)] - r[(1, 2)]) / s,
        ]
    } else if m11 > m22 {
        let s = (1.0 + m11 - m00 - m22).sqrt() * 2.0;
        [
            (r[(0, 1)] + r[(1, 0)]) / s,
            0.25 * s,
            (r[(1, 2)] + r[(2, 1)]) / s,
            (r[(0, 2)] - r[(2, 0)]) / s,
        ]
    } else {
        let s = (1.0 + m22 - m00 - m11).sqrt() * 2.0;
        [
            (r[(0, 2)] + r[(2, 0)]) / s,
            (r[(1, 2)] + r[(2, 1)]) / s,
            0.25 * s,
            (r[(1, 0)] - r[(0, 1)]) / s,
        ]
    };
    normalize(q).unwrap_or([0.0, 0.0, 0.0, 1.0])
}

/// Rotation matrix of a unit quaternion `[x, y, z, w]` (normalised first).
pub fn to_rotation(q: [f64; 4]) -> Mat3 {
    let [x, y, z, w] = normalize(q).unwrap_or([0.0, 0.0, 0.0, 1.0]);
    Mat3::new(
        1.0 - 2.0 * (y * y + z * z),
        2.0 * (x * y - z * w),
        2.0 * (x * z + y * w),
        2.0 * (x * y + z * w),
        1.0 - 2.0 * (x * x + z * z),
        2.0 * (y * z - x * w),
        2.0 * (x * z - y * w),
        2.0 * (y * z + x * w),
        1.0 - 2.0 * (x * x + y * y),
    )
}

/// Norm of a quaternion.
#[inline]
pub fn norm(q: [f64; 4]) -> f64 {
    (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt()
}

/// Normalised copy, or `None` for a zero-length or non-finite quaternion.
pub fn normalize(q: [f64; 4]) -> Option<[f64; 4]> {
    let n = norm(q);
    (n.is_finite() && n > 0.0).then(|| [q[0] / n, q[1] / n, q[2] / n, q[3] / n])
}

/// The sign of `q` (±1) that puts it on the `w ≥ 0` hemisphere. Ties (`w = 0`) are broken by the
/// first non-zero component of `(x, y, z)`, which is made positive, so the rule is deterministic
/// for every quaternion.
fn hemisphere_sign(q: [f64; 4]) -> f64 {
    for c in [q[3], q[0], q[1], q[2]] {
        if c > 0.0 {
            return 1.0;
        }
        if c < 0.0 {
            return -1.0;
        }
    }
    1.0
}

/// Canonical form with `w ≥ 0`; at `w = 0` the first non-zero of `x, y, z` is made positive.
/// This is the printed form and the paper's rule.
pub fn canonical_w_positive(q: [f64; 4]) -> [f64; 4] {
    let s = hemisphere_sign(q);
    [s * q[0], s * q[1], s * q[2], s * q[3]]
}

/// Canonical form on the hemisphere centred on `reference` (`⟨q, ref⟩ ≥ 0`). Ties (`⟨q, ref⟩ =
/// 0`, a rotation exactly π away from the reference) fall back to [`canonical_w_positive`].
///
/// With a reference chosen away from the poses of interest (e.g. the model's mean orientation),
/// the hemisphere boundary lies at rotations π from the reference, so small jitter never flips
/// the sign of nearby orientations, unlike the plain `w ≥ 0` rule at top-down grasps.
pub fn canonical_towards(q: [f64; 4], reference: [f64; 4]) -> [f64; 4] {
    let d = q[0] * reference[0] + q[1] * reference[1] + q[2] * reference[2] + q[3] * reference[3];
    if d > 0.0 {
        q
    } else if d < 0.0 {
        [-q[0], -q[1], -q[2], -q[3]]
    } else {
        canonical_w_positive(q)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn canonical_tie_rule_is_deterministic() {
        assert_eq!(
            canonical_w_positive([0.0, -1.0, 0.0, 0.0]),
            [0.0, 1.0, 0.0, 0.0]
        );
        assert_eq!(
            canonical_w_positive([-0.6, 0.8, 0.0, 0.0]),
            [0.6, -0.8, 0.0, 0.0]
        );
        let q = [0.1, 0.2, -0.3, -0.9];
        assert_eq!(canonical_w_positive(q), canonical_w_positive(q.map(|c| -c)));
    }

    #[test]
    fn matrix_quaternion_round_trip_near_pi() {
        for axis in [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.3, -0.5, 0.8]] {
            for angle in [
                0.0,
                1e-9,
                1.0,
                std::f64::consts::PI - 1e-9,
                std::f64::consts::PI,
            ] {
                let a = nalgebra::Unit::new_normalize(super::super::Vec3::from(axis));
                let r = nalgebra::Rotation3::from_axis_angle(&a, angle).into_inner();
                let q = from_rotation(&r);
                assert!((norm(q) - 1.0).abs() < 1e-15);
                assert!(
                    (to_rotation(q) - r).norm() < 1e-14,
                    "axis {axis:?} angle {angle}"
                );
            }
        }
    }

    #[test]
    fn towards_reference_is_stable_at_w_zero() {
        // Top-down grasp: 180° about x, w = 0. Jitter flips the sign under w ≥ 0 but not towards
        // a reference.
        let a = [1.0, 0.0, 0.0, 1e-3];
        let b = [1.0, 0.0, 0.0, -1e-3];
        let (ca, cb) = (canonical_w_positive(a), canonical_w_positive(b));
        assert!(ca[0] * cb[0] < 0.0, "w≥0 rule flips");
        let r = [0.7, 0.0, 0.0, 0.7];
        let (ra, rb) = (canonical_towards(a, r), canonical_towards(b, r));
        assert!(ra[0] > 0.0 && rb[0] > 0.0);
    }

    #[test]
    fn zero_quaternion_is_rejected() {
        assert!(normalize([0.0; 4]).is_none());
        assert!(normalize([f64::NAN, 0.0, 0.0, 1.0]).is_none());
    }
}
