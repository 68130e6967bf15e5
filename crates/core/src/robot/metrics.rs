//! Conditioning and margin metrics over the Jacobian: the scaled Jacobian
//! `J_s = diag(l0⁻¹ I3, I3) J` (Eq. 7, `eq:scaled_jacobian`), its σ_min and κ, and the
//! normalised joint-limit margin (Eq. 10, `eq:joint_limit_margin`).

use serde::{Deserialize, Serialize};

use super::data::Data;
use super::model::Model;
use crate::math::Mat6;

/// The paper's characteristic length `l0` (m): the RM75 TCP offset, fixed for all methods.
pub const L0_DEFAULT: f64 = 0.13;

/// σ_min, σ_max and κ of the scaled Jacobian.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Conditioning {
    /// Smallest singular value of `J_s` (0 when n < 6).
    pub sigma_min: f64,
    /// Largest singular value of `J_s`.
    pub sigma_max: f64,
    /// Condition number `σ_max / σ_min` (`f64::INFINITY` at a singularity).
    pub kappa: f64,
}

/// `J_s J_sᵀ` (6 × 6) from the Jacobian held in `data` (after [`super::jacobian`]).
pub fn scaled_jacobian_gram(data: &Data, l0: f64) -> Mat6 {
    let w = [1.0 / l0, 1.0 / l0, 1.0 / l0, 1.0, 1.0, 1.0];
    let mut m = Mat6::zeros();
    for col in &data.jac {
        let c: [f64; 6] = std::array::from_fn(|i| col[i] * w[i]);
        for r in 0..6 {
            for k in r..6 {
                m[(r, k)] += c[r] * c[k];
            }
        }
    }
    for r in 0..6 {
        for k in 0..r {
            m[(r, k)] = m[(k, r)];
        }
    }
    m
}

/// Singular values of `J_s` via the eigenvalues of `J_s J_sᵀ` (after [`super::jacobian`]).
pub fn conditioning(data: &Data, l0: f64) -> Conditioning {
    let g = scaled_jacobian_gram(data, l0);
    let (lmin, lmax) = match crate::math::sym6::eigenvalues_of(&g) {
        Some(eig) => (eig[0], eig[5]),
        // Non-finite Jacobian entries: nalgebra's answer (NaN) rather than a made-up one.
        None => {
            let eig = g.symmetric_eigenvalues();
            (eig.min(), eig.max())
        }
    };
    let sigma_min = lmin.max(0.0).sqrt();
    let sigma_max = lmax.max(0.0).sqrt();
    let kappa = if sigma_min > 0.0 {
        sigma_max / sigma_min
    } else {
        f64::INFINITY
    };
    Conditioning {
        sigma_min,
        sigma_max,
        kappa,
    }
}

/// Normalised joint-limit margin (Eq. 10):
/// `min_r min(q_r − q_min,r, q_max,r − q_r) / (q_max,r − q_min,r + ε)`.
/// Continuous joints have no limits and are left out (a chain of only continuous joints has
/// margin 0.5, the largest possible value). Negative when a joint is outside its limits.
pub fn joint_limit_margin(model: &Model, q: &[f64], eps: f64) -> f64 {
    let mut m = 0.5_f64;
    for (qi, j) in q.iter().zip(&model.joints) {
        if j.wraps() {
            continue;
        }
        let d = (qi - j.lower).min(j.upper - qi) / (j.range() + eps);
        m = m.min(d);
    }
    m
}

/// Squared joint-space distance `‖b − a‖²` with revolute joints without limits wrapped to
/// `[-π, π)` (the continuity stage's norm, squared).
pub fn joint_step_sq(model: &Model, a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .zip(&model.joints)
        .map(|((x, y), j)| {
            let d = if j.wraps() {
                crate::math::wrap_angle(y - x)
            } else {
                y - x
            };
            d * d
        })
        .sum()
}
