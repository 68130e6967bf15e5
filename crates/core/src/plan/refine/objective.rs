//! The refinement objective (Eq. 18, `eq:q_refine_obj`) per frame: the SPD manipulability
//! matrix `M_t = J_s J_sᵀ + εI` (Eq. 16, `eq:spd_manip`), its AIRM distance to the target
//! profile `M_c,t` (Eq. 17, `eq:airm`), the singularity terms Γσ = (σ_min + ε)⁻¹ and
//! Γκ = log κ (Eq. 19, `eq:singularity_terms`), a joint-limit penalty Φ_limit and a smoothness
//! penalty Φ_smooth between consecutive frames.

use serde::{Deserialize, Serialize};

use crate::math::{Mat6, spd};
use crate::robot::{self, Data, Model};

/// Normalised joint-limit distance (Eq. 10's margin, per joint) below which Φ_limit grows:
/// five times the gate's ε_limit (0.02), so the penalty starts well before the hard stage.
pub const LIMIT_PENALTY_ZONE: f64 = 0.1;

pub use crate::plan::settings::ObjectiveWeights;

/// One configuration's manipulability and limit quantities.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameEval {
    /// σ_min(J_s).
    pub sigma_min: f64,
    /// κ(J_s).
    pub kappa: f64,
    /// `M = J_s J_sᵀ + εI` (Eq. 16).
    pub m: Mat6,
    /// Normalised joint-limit margin (Eq. 10).
    pub margin: f64,
    /// Φ_limit.
    pub limit_penalty: f64,
}

/// The target ellipsoid of one frame, with `M_c^{-1/2}` precomputed.
#[derive(Clone, Debug, PartialEq)]
pub struct Target {
    /// `M_c,t`.
    pub m: Mat6,
    /// `M_c,t^{-1/2}`.
    pub m_inv_sqrt: Mat6,
    /// σ_min of the target configuration.
    pub sigma_min: f64,
    /// κ of the target configuration.
    pub kappa: f64,
    /// The target configuration.
    pub q: Vec<f64>,
}

impl Target {
    /// The target of configuration `q` evaluated as `e`.
    pub fn of(e: &FrameEval, q: &[f64]) -> Self {
        Self {
            m: e.m,
            m_inv_sqrt: spd::inv_sqrt(&e.m),
            sigma_min: e.sigma_min,
            kappa: e.kappa,
            q: q.to_vec(),
        }
    }
}

/// Φ_limit(q) = Σ_r (max(0, ρ − m_r) / ρ)² over joints with limits, `m_r` the joint's
/// normalised distance to its nearer limit and ρ = [`LIMIT_PENALTY_ZONE`].
pub fn limit_penalty(model: &Model, q: &[f64], eps: f64) -> f64 {
    q.iter()
        .zip(&model.joints)
        .filter(|(_, j)| !j.wraps())
        .map(|(v, j)| {
            let m = (v - j.lower).min(j.upper - v) / (j.range() + eps);
            let d = (LIMIT_PENALTY_ZONE - m).max(0.0) / LIMIT_PENALTY_ZONE;
            d * d
        })
        .sum()
}

/// Evaluates `q` (FK and Jacobian into `data`).
pub fn eval_config(model: &Model, data: &mut Data, q: &[f64], l0: f64, eps: f64) -> FrameEval {
    robot::jacobian(model, data, q);
    eval_current(model, data, q, l0, eps)
}

/// [`eval_config`] from the Jacobian already in `data` (computed at `q`).
pub fn eval_current(model: &Model, data: &Data, q: &[f64], l0: f64, eps: f64) -> FrameEval {
    let g = robot::scaled_jacobian_gram(data, l0);
    let c = robot::conditioning(data, l0);
    FrameEval {
        sigma_min: c.sigma_min,
        kappa: c.kappa,
        m: g + Mat6::identity() * eps,
        margin: robot::joint_limit_margin(model, q, eps),
        limit_penalty: limit_penalty(model, q, eps),
    }
}

/// The per-frame terms of Eq. 18 (unweighted), and their weighted sum.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Terms {
    /// AIRM²(M_t, M_c,t).
    pub airm_sq: f64,
    /// Γσ.
    pub gamma_sigma: f64,
    /// Γκ.
    pub gamma_kappa: f64,
    /// Φ_limit.
    pub limit: f64,
    /// Φ_smooth (pairwise; summed for t ≥ 1).
    pub smooth: f64,
    /// The weighted sum.
    pub total: f64,
}

impl Terms {
    /// Adds `o` term by term.
    pub fn add(&mut self, o: &Self) {
        self.airm_sq += o.airm_sq;
        self.gamma_sigma += o.gamma_sigma;
        self.gamma_kappa += o.gamma_kappa;
        self.limit += o.limit;
        self.smooth += o.smooth;
        self.total += o.total;
    }
}

/// AIRM(M, M_c) (Eq. 17) with `M_c^{-1/2}` given: `‖log(M_c^{-1/2} M M_c^{-1/2})‖_F`.
pub fn airm_to(target: &Target, m: &Mat6) -> f64 {
    spd::airm_with_inv_sqrt(&target.m_inv_sqrt, m)
}

/// The unary terms of one frame.
pub fn unary(w: &ObjectiveWeights, e: &FrameEval, target: &Target, eps: f64) -> Terms {
    let d = airm_to(target, &e.m);
    let airm_sq = d * d;
    let gamma_sigma = 1.0 / (e.sigma_min + eps);
    let gamma_kappa = e.kappa.max(1.0).ln();
    let total =
        w.spd * airm_sq + w.sigma * gamma_sigma + w.kappa * gamma_kappa + w.limit * e.limit_penalty;
    Terms {
        airm_sq,
        gamma_sigma,
        gamma_kappa,
        limit: e.limit_penalty,
        smooth: 0.0,
        total,
    }
}

/// Φ_smooth between consecutive configurations (revolute joints without limits wrap).
pub fn step_sq(model: &Model, a: &[f64], b: &[f64]) -> f64 {
    robot::joint_step_sq(model, a, b)
}

/// The pairwise term, weighted.
pub fn pairwise(w: &ObjectiveWeights, model: &Model, a: &[f64], b: &[f64]) -> Terms {
    let s = step_sq(model, a, b);
    Terms {
        smooth: s,
        total: w.smooth * s,
        ..Terms::default()
    }
}

/// The whole-trajectory objective (Eq. 18) of `joints` against `targets`.
pub fn trajectory_objective(
    w: &ObjectiveWeights,
    model: &Model,
    evals: &[FrameEval],
    joints: &[Vec<f64>],
    targets: &[Target],
    eps: f64,
) -> Terms {
    let mut t = Terms::default();
    for (k, (e, tg)) in evals.iter().zip(targets).enumerate() {
        t.add(&unary(w, e, tg, eps));
        if k > 0 {
            t.add(&pairwise(w, model, &joints[k - 1], &joints[k]));
        }
    }
    t
}
