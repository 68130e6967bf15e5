//! Per-thread scratch for the kinematics (Pinocchio's `Data`): never shared, allocated once.

use super::model::Model;
use crate::math::Pose;

/// Scratch buffers written by [`super::fk`], [`super::jacobian`] and the IK solvers.
#[derive(Clone, Debug)]
pub struct Data {
    /// Internal joint frames in the base frame after the last FK (`base_from_joint_i`).
    pub(crate) frames: Vec<Pose>,
    /// `base_from_tcp` after the last FK.
    pub tcp: Pose,
    /// Geometric Jacobian columns `[v; ω]` (base axes, at the TCP origin) after the last
    /// [`super::jacobian`] call.
    pub(crate) jac: Vec<[f64; 6]>,
    /// IK scratch: current, best and trial configurations.
    pub(crate) q: Vec<f64>,
    pub(crate) q_best: Vec<f64>,
    pub(crate) dq: Vec<f64>,
    /// IK scratch: the trial configuration of a step, the secondary (null-space) joint velocity,
    /// and the joints held at a limit for the current step.
    pub(crate) q_trial: Vec<f64>,
    pub(crate) z: Vec<f64>,
    pub(crate) locked: Vec<bool>,
    /// IK scratch: the last accepted step and an extrapolated trial (the slow-convergence
    /// acceleration).
    pub(crate) step_prev: Vec<f64>,
    pub(crate) q_ext: Vec<f64>,
    /// IK scratch: the joint frames and TCP of the kept iterate while a trial step is
    /// evaluated, so a rejected step is undone by a swap instead of another FK.
    pub(crate) frames_kept: Vec<Pose>,
    pub(crate) tcp_kept: Pose,
    /// The configuration `frames` and `tcp` were computed for, when `frames_valid` (set by the
    /// IK at the end of an attempt, cleared by every [`super::fk`]), so the next warm solve
    /// from that configuration skips its first FK.
    pub(crate) frames_q: Vec<f64>,
    pub(crate) frames_valid: bool,
    /// Collision scratch: world pose of every body's core and of its bounding-sphere centre
    /// after the last [`super::collision::place`], and the per-pair lower bounds.
    pub(crate) bodies: Vec<Pose>,
    pub(crate) centers: Vec<crate::math::Vec3>,
    pub(crate) lbs: Vec<f64>,
}

impl Data {
    /// Buffers sized for `model`.
    pub fn new(model: &Model) -> Self {
        let n = model.dof();
        Self {
            frames: vec![Pose::IDENTITY; n],
            tcp: Pose::IDENTITY,
            jac: vec![[0.0; 6]; n],
            q: vec![0.0; n],
            q_best: vec![0.0; n],
            dq: vec![0.0; n],
            q_trial: vec![0.0; n],
            z: vec![0.0; n],
            locked: vec![false; n],
            step_prev: vec![0.0; n],
            q_ext: vec![0.0; n],
            frames_kept: vec![Pose::IDENTITY; n],
            tcp_kept: Pose::IDENTITY,
            frames_q: vec![0.0; n],
            frames_valid: false,
            bodies: vec![Pose::IDENTITY; model.collision.bodies.len()],
            centers: vec![crate::math::Vec3::zeros(); model.collision.bodies.len()],
            lbs: Vec::with_capacity(model.collision.bodies.len().pow(2) / 2 + 1),
        }
    }

    /// The Jacobian of the last [`super::jacobian`] call as a 6 × n row-major array
    /// (translational rows first).
    pub fn jacobian_rows(&self) -> Vec<Vec<f64>> {
        (0..6)
            .map(|r| self.jac.iter().map(|c| c[r]).collect())
            .collect()
    }

    /// The Jacobian column of joint `i` as `[v; ω]`.
    #[inline]
    pub fn jacobian_column(&self, i: usize) -> &[f64; 6] {
        &self.jac[i]
    }
}
