//! SO(3): hat, exp, log and the geodesic rotation error (Eq. 9, `eq:rotation_error`).

use super::{Mat3, Vec3};

/// Skew-symmetric matrix `[w]×` with `[w]× v = w × v`.
#[inline]
pub fn hat(w: &Vec3) -> Mat3 {
    Mat3::new(0.0, -w.z, w.y, w.z, 0.0, -w.x, -w.y, w.x, 0.0)
}

/// Rodrigues' formula: rotation of angle `|w|` about `w / |w|`. Series near 0.
pub fn exp(w: &Vec3) -> Mat3 {
    let th2 = w.norm_squared();
    let th = th2.sqrt();
    let (a, b) = if th < 1e-4 {
        // sin θ / θ and (1 − cos θ) / θ² to fourth order.
        (
            1.0 - th2 / 6.0 + th2 * th2 / 120.0,
            0.5 - th2 / 24.0 + th2 * th2 / 720.0,
        )
    } else {
        let (s, c) = super::sin_cos(th);
        (s / th, (1.0 - c) / th2)
    };
    let k = hat(w);
    Mat3::identity() + k * a + k * k * b
}

/// Rotation vector `w` with `exp(w) = r` and `|w| ∈ [0, π]`. Robust at 0 and at π: it goes
/// through the quaternion (Shepperd), `θ = 2·atan2(|v|, w)` with `w ≥ 0`.
pub fn log(r: &Mat3) -> Vec3 {
    let q = super::quat::canonical_w_positive(super::quat::from_rotation(r));
    log_quat(q)
}

/// Rotation vector of a unit quaternion `[x, y, z, w]` with `w ≥ 0`.
#[inline]
pub fn log_quat(q: [f64; 4]) -> Vec3 {
    let v = Vec3::new(q[0], q[1], q[2]);
    let s = v.norm();
    let w = q[3];
    if s < 1e-8 {
        // θ ≈ 2 s / w; w ≈ 1 here.
        v * (2.0 / w)
    } else {
        let th = 2.0 * s.atan2(w);
        v * (th / s)
    }
}

/// Geodesic rotation error `d_R(R1, R2) = ‖log(R1ᵀ R2)‖` in radians (Eq. 9).
pub fn rotation_error(r1: &Mat3, r2: &Mat3) -> f64 {
    log(&(r1.transpose() * r2)).norm()
}

/// Fast rotation-error vector `log(r_target · r_currentᵀ)` in base axes, used by IK: it reads the
/// skew part and the trace directly, falling back to [`log`] near π.
#[inline]
pub fn error_vector(r_target: &Mat3, r_current: &Mat3) -> Vec3 {
    let e = r_target * r_current.transpose();
    let v = Vec3::new(
        e[(2, 1)] - e[(1, 2)],
        e[(0, 2)] - e[(2, 0)],
        e[(1, 0)] - e[(0, 1)],
    );
    let tr = e[(0, 0)] + e[(1, 1)] + e[(2, 2)];
    // |v| = 2 sin θ, tr = 1 + 2 cos θ.
    let c = 0.5 * (tr - 1.0);
    if c > 0.999 {
        // θ < 0.045 rad: θ / (2 sin θ) by the asin series in s = sin θ (error < 1e-15).
        let s2 = 0.25 * v.norm_squared();
        v * (0.5
            * (1.0
                + s2 * (1.0 / 6.0 + s2 * (3.0 / 40.0 + s2 * (5.0 / 112.0 + s2 * 35.0 / 1152.0)))))
    } else if c > -0.9 {
        let s = 0.5 * v.norm();
        let th = s.atan2(c);
        v * (0.5 * th / s)
    } else {
        log(&e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn rot(axis: [f64; 3], angle: f64) -> Mat3 {
        nalgebra::Rotation3::from_axis_angle(
            &nalgebra::Unit::new_normalize(Vec3::from(axis)),
            angle,
        )
        .into_inner()
    }

    #[test]
    fn exp_log_round_trip_near_zero_and_pi() {
        for axis in [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.2, -0.9, 0.4]] {
            let a = Vec3::from(axis) / Vec3::from(axis).norm();
            for th in [0.0, 1e-12, 1e-7, 1e-3, 0.5, 2.0, PI - 1e-3, PI - 1e-8, PI] {
                let w = a * th;
                let r = exp(&w);
                assert!((r - rot(axis, th)).norm() < 1e-14);
                let back = log(&r);
                if th < PI - 1e-6 {
                    assert!((back - w).norm() < 1e-10, "th {th}: {back} vs {w}");
                } else {
                    // At π, ±axis are the same rotation.
                    assert!((back.norm() - th).abs() < 1e-7);
                    assert!((exp(&back) - r).norm() < 1e-7);
                }
            }
        }
    }

    #[test]
    fn rotation_error_is_angle_between() {
        let a = rot([0.3, 0.4, 0.5], 0.7);
        let b = a * rot([1.0, -2.0, 0.5], 0.25);
        assert!((rotation_error(&a, &b) - 0.25).abs() < 1e-13);
        assert!((rotation_error(&a, &a)).abs() < 1e-15);
        assert!((rotation_error(&a, &(a * rot([0.0, 1.0, 0.0], PI))) - PI).abs() < 1e-7);
    }

    #[test]
    fn error_vector_matches_log() {
        for th in [1e-9, 0.01, 0.1, 0.15, 1.0, 2.5, 2.9, 3.1] {
            let a = rot([0.1, 0.2, 0.3], 1.0);
            let delta = rot([0.5, -0.3, 0.8], th);
            let b = delta * a;
            let e = error_vector(&b, &a);
            let l = log(&delta);
            assert!((e - l).norm() < 1e-12, "th {th}: {e} vs {l}");
        }
    }
}
