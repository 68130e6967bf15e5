//! SE(3) exp / log for twists `ξ = [v, ω]` (translational part first, as in the Jacobian).
//! Used for the left-multiplied base-frame waypoint update `T̃ = exp(ξ^) T` (Eq. 14,
//! `eq:se3_base_update`).

use super::{Mat3, Pose, Vec3, Vec6, so3};

/// The left Jacobian `V(ω)` of SO(3): `exp([v, ω]^)` has translation `V(ω) v`.
fn left_jacobian(w: &Vec3) -> Mat3 {
    let th2 = w.norm_squared();
    let th = th2.sqrt();
    let (b, c) = if th < 1e-4 {
        (0.5 - th2 / 24.0, 1.0 / 6.0 - th2 / 120.0)
    } else {
        let (s, co) = super::sin_cos(th);
        ((1.0 - co) / th2, (th - s) / (th2 * th))
    };
    let k = so3::hat(w);
    Mat3::identity() + k * b + k * k * c
}

/// `exp(ξ^)` for `ξ = [v, ω]`.
pub fn exp(xi: &Vec6) -> Pose {
    let v = Vec3::new(xi[0], xi[1], xi[2]);
    let w = Vec3::new(xi[3], xi[4], xi[5]);
    Pose::new(so3::exp(&w), left_jacobian(&w) * v)
}

/// `log(T)` as `ξ = [v, ω]` with `|ω| ≤ π`.
pub fn log(t: &Pose) -> Vec6 {
    let w = so3::log(&t.rot);
    let vinv = left_jacobian(&w)
        .try_inverse()
        .unwrap_or_else(Mat3::identity);
    let v = vinv * t.pos;
    Vec6::new(v.x, v.y, v.z, w.x, w.y, w.z)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_log_round_trip() {
        for (v, w) in [
            ([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            ([0.1, -0.2, 0.3], [1e-9, 0.0, 0.0]),
            ([0.1, -0.2, 0.3], [0.3, 0.2, -0.1]),
            ([1.0, 2.0, -0.5], [0.0, 0.0, 3.0]),
        ] {
            let xi = Vec6::new(v[0], v[1], v[2], w[0], w[1], w[2]);
            let t = exp(&xi);
            let back = log(&t);
            assert!((back - xi).norm() < 1e-10, "{xi} vs {back}");
        }
    }

    #[test]
    fn pure_translation() {
        let t = exp(&Vec6::new(0.01, 0.0, -0.02, 0.0, 0.0, 0.0));
        assert!((t.pos - Vec3::new(0.01, 0.0, -0.02)).norm() < 1e-16);
        assert!((t.rot - Mat3::identity()).norm() < 1e-16);
    }
}
