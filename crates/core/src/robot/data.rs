//! Per-thread scratch for the kinematics and the IK (Pinocchio's `Data`): never shared,
//! allocated once. The collision queries' scratch is [`super::collision::GeometryData`].

use super::model::Model;
use crate::math::{Pose, Vec3};

/// Scratch buffers written by [`super::fk`] and [`super::jacobian`] (the kinematics), with the
/// IK solvers' own workspace beside them.
#[derive(Clone, Debug)]
pub struct Data {
    /// Internal joint frames in the base frame after the last FK (`base_from_joint_i`).
    pub(crate) frames: Vec<Pose>,
    /// `base_from_tcp` after the last FK.
    pub tcp: Pose,
    /// Geometric Jacobian columns `[v; ω]` (base axes, at the TCP origin) after the last
    /// [`super::jacobian`] call.
    pub(crate) jac: Vec<[f64; 6]>,
    /// The IK's scratch ([`IkWorkspace`]).
    pub(crate) ik: IkWorkspace,
    /// The configuration `frames` and `tcp` were computed for, when `frames_valid` (set by the
    /// IK at the end of an attempt, cleared by every [`super::fk`]), so the next warm solve
    /// from that configuration skips its first FK.
    pub(crate) frames_q: Vec<f64>,
    pub(crate) frames_valid: bool,
    /// The inverse dynamics' scratch ([`super::dynamics::rnea`]).
    pub(crate) dynamics: DynScratch,
}

/// Scratch of the IK solvers ([`super::ik`]), sized for a chain of `n` joints.
#[derive(Clone, Debug)]
pub(crate) struct IkWorkspace {
    /// Current, best and trial configurations, and the step.
    pub(crate) q: Vec<f64>,
    pub(crate) q_best: Vec<f64>,
    pub(crate) dq: Vec<f64>,
    /// The trial configuration of a step, the secondary (null-space) joint velocity, and the
    /// joints held at a limit for the current step.
    pub(crate) q_trial: Vec<f64>,
    pub(crate) z: Vec<f64>,
    pub(crate) locked: Vec<bool>,
    /// The last accepted step and an extrapolated trial (the slow-convergence acceleration).
    pub(crate) step_prev: Vec<f64>,
    pub(crate) q_ext: Vec<f64>,
    /// The joint frames and TCP of the kept iterate while a trial step is evaluated, so a
    /// rejected step is undone by a swap instead of another FK.
    pub(crate) frames_kept: Vec<Pose>,
    pub(crate) tcp_kept: Pose,
}

impl IkWorkspace {
    fn new(n: usize) -> Self {
        Self {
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
        }
    }
}

impl Data {
    /// Buffers sized for `model`.
    pub fn new(model: &Model) -> Self {
        let n = model.dof();
        Self {
            frames: vec![Pose::IDENTITY; n],
            tcp: Pose::IDENTITY,
            jac: vec![[0.0; 6]; n],
            ik: IkWorkspace::new(n),
            frames_q: vec![0.0; n],
            frames_valid: false,
            dynamics: DynScratch::new(n),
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

/// Per-joint scratch of [`super::dynamics::rnea`]: angular velocity, angular acceleration and the linear
/// acceleration of each joint frame's origin (gravity folded in), base frame.
#[derive(Clone, Debug, Default)]
pub(crate) struct DynScratch {
    pub(crate) w: Vec<Vec3>,
    pub(crate) dw: Vec<Vec3>,
    pub(crate) a: Vec<Vec3>,
}

impl DynScratch {
    pub(crate) fn new(n: usize) -> Self {
        Self {
            w: vec![Vec3::zeros(); n],
            dw: vec![Vec3::zeros(); n],
            a: vec![Vec3::zeros(); n],
        }
    }
}
