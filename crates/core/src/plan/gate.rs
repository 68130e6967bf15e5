//! The hierarchical reachability gate (Eq. 8–11): ordered hard stages, each a small unit with
//! its id, threshold and measured value. A rejection is data, not an error.

use std::time::Instant;

use super::candidate::{
    CandidateTrace, DynamicsTrace, StageDetail, StageResult, TraceDetail, Verdict, pose_row,
};
use super::settings::Settings;
use super::stage::StageId;
use crate::math::{Pose, Vec3};
use crate::reach::Gmm;
use crate::robot::{self, Data, IkOptions, Model, SeqOptions};

/// The workspace-support shell.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shell {
    /// Shoulder point (base frame): the origin of the second joint at q = 0 (the first for
    /// single-joint chains).
    pub shoulder: Vec3,
    /// Sampled maximum TCP distance from the shoulder (m).
    pub max_reach: f64,
}

impl Shell {
    /// Samples `samples` configurations (seeded) and takes the largest TCP distance from the
    /// shoulder.
    pub fn sample(model: &Model, samples: usize, seed: u64) -> Self {
        use rand::SeedableRng as _;
        let mut data = Data::new(model);
        let zero = vec![0.0; model.dof()];
        robot::fk(model, &mut data, &zero);
        let frames = robot::fk_all_links(model, &mut data, &zero);
        let j = usize::from(model.dof() > 1);
        let shoulder_link = &model.joints[j].child_link;
        let shoulder = model
            .links
            .iter()
            .zip(&frames)
            .find(|(l, _)| &l.name == shoulder_link)
            .map(|(_, f)| f.pos)
            .unwrap_or_else(Vec3::zeros);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_5e11);
        let mut q = vec![0.0; model.dof()];
        let mut max_reach: f64 = 0.0;
        for _ in 0..samples.max(1) {
            model.random_configuration(&mut rng, &mut q);
            let t = robot::fk(model, &mut data, &q);
            max_reach = max_reach.max((t.pos - shoulder).norm());
        }
        Self {
            shoulder,
            max_reach,
        }
    }
}

/// Everything a candidate evaluation reads (shared, immutable).
#[derive(Debug)]
pub struct GateContext<'a> {
    /// Robot.
    pub model: &'a Model,
    /// Reachability prior.
    pub gmm: &'a Gmm,
    /// τ.
    pub tau: f64,
    /// Settings.
    pub settings: &'a Settings,
    /// Workspace shell.
    pub shell: Shell,
    /// Table height (m).
    pub table_z: f64,
    /// Frame times (s).
    pub times: &'a [f64],
    /// Object trajectory.
    pub object: &'a [Pose],
    /// Home configuration for the start IK.
    pub home: Vec<f64>,
    /// The `collision` stage's context ([`super::collision::CollisionContext::new`]); `Some`
    /// whenever `settings.collision_stage` is on.
    pub collision: Option<super::collision::CollisionContext>,
    /// The robot's spherical wrist, if it has one (the singularity stage's classification).
    pub wrist: Option<crate::robot::culprit::SphericalWrist>,
    /// The `dynamics` stage's limits and payload; `Some` whenever `settings.dynamics.enabled`.
    pub dynamics: Option<super::dynamics::DynamicsContext>,
}

/// Time spent per stage (s) for one candidate.
#[derive(Clone, Debug, Default)]
pub struct StageClock {
    /// Seconds per stage (and `fuse`).
    pub secs: std::collections::BTreeMap<super::timing::Timing, f64>,
}

impl StageClock {
    fn time<T>(&mut self, name: super::timing::Timing, f: impl FnOnce() -> T) -> T {
        let t = Instant::now();
        let r = f();
        *self.secs.entry(name).or_default() += t.elapsed().as_secs_f64();
        r
    }
}

fn stage_result(
    stage: StageId,
    passed: bool,
    value: f64,
    threshold: f64,
    frame: Option<usize>,
    quantity: &str,
) -> StageResult {
    StageResult {
        stage,
        passed,
        value,
        threshold,
        frame,
        quantity: quantity.into(),
        detail: None,
    }
}

fn pass(
    stage: StageId,
    value: f64,
    threshold: f64,
    frame: Option<usize>,
    quantity: &str,
) -> StageResult {
    stage_result(stage, true, value, threshold, frame, quantity)
}

fn fail(
    stage: StageId,
    value: f64,
    threshold: f64,
    frame: Option<usize>,
    quantity: &str,
) -> StageResult {
    stage_result(stage, false, value, threshold, frame, quantity)
}

/// A stage whose extreme must be at least its threshold (QGMM log-likelihood, joint-limit
/// margin): one comparison, shared by the gate and [`reclassify`].
fn at_least(stage: StageId, v: f64, th: f64, frame: Option<usize>, q: &str) -> StageResult {
    if v < th {
        fail(stage, v, th, frame, q)
    } else {
        pass(stage, v, th, frame, q)
    }
}

/// A stage whose extreme must be at most its threshold (joint step).
fn at_most(stage: StageId, v: f64, th: f64, frame: Option<usize>, q: &str) -> StageResult {
    if v > th {
        fail(stage, v, th, frame, q)
    } else {
        pass(stage, v, th, frame, q)
    }
}

/// The workspace verdict from its three extremes (value, frame): the lowest TCP, the farthest
/// from the shoulder, the nearest the base axis.
fn classify_workspace(
    low: (f64, usize),
    far: (f64, usize),
    near: (f64, usize),
    max_reach: f64,
    table_z: f64,
    ws: &super::settings::WorkspaceSettings,
) -> StageResult {
    let max = max_reach + ws.reach_margin_m;
    if low.0 < table_z {
        fail(
            StageId::Workspace,
            low.0,
            table_z,
            Some(low.1),
            "TCP height z (m) >= table",
        )
    } else if far.0 > max {
        fail(
            StageId::Workspace,
            far.0,
            max,
            Some(far.1),
            "distance from shoulder (m) <= max reach + margin",
        )
    } else if near.0 < ws.base_cylinder_radius_m {
        fail(
            StageId::Workspace,
            near.0,
            ws.base_cylinder_radius_m,
            Some(near.1),
            "distance from base axis (m) >= cylinder radius",
        )
    } else {
        pass(
            StageId::Workspace,
            far.0,
            max,
            Some(far.1),
            "distance from shoulder (m) <= max reach + margin",
        )
    }
}

/// The singularity verdict from the per-waypoint σ_min and κ: the worst σ_min first (the
/// paper's primary test), then the worst κ.
fn classify_singularity(sig: &[f64], kap: &[f64], s: &Settings) -> StageResult {
    let (smt, smv) = argmin(sig);
    let (kmt, kmv) = argmax(kap);
    if smv < s.sigma_min_safe {
        fail(
            StageId::Singularity,
            smv,
            s.sigma_min_safe,
            Some(smt),
            "sigma_min(J_s) >= sigma_safe",
        )
    } else if kmv > s.kappa_safe {
        fail(
            StageId::Singularity,
            kmv,
            s.kappa_safe,
            Some(kmt),
            "kappa(J_s) <= kappa_safe",
        )
    } else {
        pass(
            StageId::Singularity,
            smv,
            s.sigma_min_safe,
            Some(smt),
            "sigma_min(J_s) >= sigma_safe",
        )
    }
}

/// Workspace stage over the TCP trajectory: every waypoint above the table, within the
/// sampled reach plus `workspace.reach_margin_m` of the shoulder, and outside the base
/// cylinder. Each check's extreme over all waypoints is the value (the lowest TCP, the farthest
/// from the shoulder, the nearest the base axis), in that order of precedence.
pub fn workspace_stage(ctx: &GateContext<'_>, tcp: &[Pose]) -> StageResult {
    let ws = &ctx.settings.workspace;
    let (mut low, mut far, mut near) = (
        (f64::INFINITY, 0),
        (f64::NEG_INFINITY, 0),
        (f64::INFINITY, 0),
    );
    for (t, p) in tcp.iter().enumerate() {
        if p.pos.z < low.0 {
            low = (p.pos.z, t);
        }
        let d = (p.pos - ctx.shell.shoulder).norm();
        if d > far.0 {
            far = (d, t);
        }
        let r = p.pos.x.hypot(p.pos.y);
        if r < near.0 {
            near = (r, t);
        }
    }
    let mut r = classify_workspace(low, far, near, ctx.shell.max_reach, ctx.table_z, ws);
    let at = r.frame.unwrap_or(0).min(tcp.len().saturating_sub(1));
    r.detail = Some(StageDetail {
        pose: tcp.get(at).map(pose_row),
        reach_m: Some(far.0),
        max_reach_m: Some(ctx.shell.max_reach),
        axis_distance_m: Some(near.0),
        height_m: Some(low.0),
        frames: Some([low.1, far.1, near.1]),
        ..StageDetail::default()
    });
    r
}

/// QGMM stage; also returns the per-waypoint log-likelihoods.
pub fn qgmm_stage(ctx: &GateContext<'_>, tcp: &[Pose]) -> (StageResult, Vec<f64>) {
    let ll: Vec<f64> = tcp.iter().map(|p| ctx.gmm.log_likelihood_pose(p)).collect();
    let (worst_t, worst) =
        ll.iter().copied().enumerate().fold(
            (0, f64::INFINITY),
            |a, (t, v)| if v < a.1 { (t, v) } else { a },
        );
    let q = "QGMM log-likelihood >= tau";
    let mut r = at_least(StageId::Qgmm, worst, ctx.tau, Some(worst_t), q);
    r.detail = Some(StageDetail {
        pose: tcp.get(worst_t).map(pose_row),
        ..StageDetail::default()
    });
    (r, ll)
}

/// [`qgmm_stage`]'s verdict alone: whether no waypoint's log-likelihood is below τ, stopping at
/// the first that is.
pub fn qgmm_passes(ctx: &GateContext<'_>, tcp: &[Pose]) -> bool {
    !tcp.iter().any(|p| ctx.gmm.log_likelihood_pose(p) < ctx.tau)
}

fn ik_stage(
    stage: StageId,
    pos: f64,
    rot: f64,
    tol_p: f64,
    tol_r: f64,
    frame: usize,
) -> StageResult {
    if pos > tol_p {
        fail(
            stage,
            pos,
            tol_p,
            Some(frame),
            "IK position residual (m) <= tolerance",
        )
    } else if rot > tol_r {
        fail(
            stage,
            rot,
            tol_r,
            Some(frame),
            "IK rotation residual (rad) <= tolerance",
        )
    } else {
        pass(
            stage,
            pos,
            tol_p,
            Some(frame),
            "IK position residual (m) <= tolerance",
        )
    }
}

fn candidate_seed(settings: &Settings, id: usize) -> u64 {
    settings.seed
        ^ (id as u64)
            .wrapping_add(1)
            .wrapping_mul(0x9E37_79B9_7F4A_7C15)
}

fn wrapped_step(model: &Model, a: &[f64], b: &[f64]) -> f64 {
    robot::joint_step_sq(model, a, b).sqrt()
}

fn argmin(v: &[f64]) -> (usize, f64) {
    v.iter().copied().enumerate().fold(
        (0, f64::INFINITY),
        |a, (t, x)| if x < a.1 { (t, x) } else { a },
    )
}

fn argmax(v: &[f64]) -> (usize, f64) {
    v.iter().copied().enumerate().fold(
        (0, f64::NEG_INFINITY),
        |a, (t, x)| if x > a.1 { (t, x) } else { a },
    )
}

/// A candidate on its way through the gate: what the stages so far have found, and its trace.
#[derive(Debug)]
pub struct CandidateState<'a> {
    /// The shared inputs.
    pub ctx: &'a GateContext<'a>,
    /// Candidate id (scene order).
    pub id: usize,
    /// Fused TCP trajectory (Eq. 3–5).
    pub tcp: Vec<Pose>,
    /// Every stage runs even after a failure (`--all-stages`).
    pub all_stages: bool,
    /// The grasp's TCP → object frame (the held object is attached there).
    pub tcp_from_object: Pose,
    /// Start-IK solution (best effort when `start_ik` failed).
    pub q0: Option<Vec<f64>>,
    /// End-IK solution (best effort when `end_ik` failed).
    pub qe: Option<Vec<f64>>,
    /// Joint steps between consecutive waypoints, once computed.
    pub steps: Option<Vec<f64>>,
    /// The trace being built.
    pub trace: CandidateTrace,
}

impl CandidateState<'_> {
    /// The complete joint trajectory, if IK produced one.
    pub fn joints(&self) -> Option<&[Vec<f64>]> {
        self.trace
            .joints
            .as_deref()
            .filter(|j| j.len() == self.tcp.len())
    }

    fn ik_options(&self) -> IkOptions {
        let s = self.ctx.settings;
        let ik = &s.ik;
        IkOptions {
            tol_pos_m: ik.tight_pos_m,
            tol_rot_rad: ik.tight_rot_rad,
            max_iters: ik.max_iters,
            restarts: ik.start_restarts,
            seed: candidate_seed(s, self.id),
            l0_m: s.l0_m,
            limit_zone: ik.limit_zone,
            limit_gain: ik.limit_gain,
            limit_iters: ik.limit_iters,
            restart_margin: ik.limit_clearance,
            ..IkOptions::default()
        }
    }

    fn seq_options(&self) -> SeqOptions {
        let ik = &self.ctx.settings.ik;
        SeqOptions {
            ik: IkOptions {
                max_iters: ik.sequential_max_iters,
                restarts: 0,
                stall_iters: 0,
                restart_margin: 0.0,
                ..self.ik_options()
            },
            endpoint_pos_m: ik.endpoint_pos_m,
            endpoint_rot_rad: ik.endpoint_rot_rad,
            intermediate_pos_m: ik.intermediate_pos_m,
            intermediate_rot_rad: ik.intermediate_rot_rad,
        }
    }

    /// Per-waypoint normalised joint-limit margins (Eq. 10), computed once.
    fn ensure_margins(&mut self) -> bool {
        if !self.trace.limit_margin.is_empty() {
            return true;
        }
        let (model, eps) = (self.ctx.model, self.ctx.settings.eps);
        let Some(j) = self.joints() else {
            return false;
        };
        let m: Vec<f64> = j
            .iter()
            .map(|q| robot::joint_limit_margin(model, q, eps))
            .collect();
        self.trace.features.min_limit_margin = Some(argmin(&m).1);
        self.trace.limit_margin = m;
        true
    }

    /// Joint steps and the peak joint speed against the URDF velocity limits, computed once.
    fn ensure_steps(&mut self) -> bool {
        if self.steps.is_some() {
            return true;
        }
        let (model, times) = (self.ctx.model, self.ctx.times);
        let Some(joints) = self.joints() else {
            return false;
        };
        let steps: Vec<f64> = joints
            .windows(2)
            .map(|w| wrapped_step(model, &w[0], &w[1]))
            .collect();
        let mut peak = (0.0_f64, 0usize);
        for (t, w) in joints.windows(2).enumerate() {
            let dt = times[t + 1] - times[t];
            for (j, joint) in model.joints.iter().enumerate() {
                let d = if joint.wraps() {
                    crate::math::wrap_angle(w[1][j] - w[0][j])
                } else {
                    w[1][j] - w[0][j]
                };
                let ratio = d.abs() / dt / joint.velocity;
                if ratio > peak.0 {
                    peak = (ratio, j);
                }
            }
        }
        let f = &mut self.trace.features;
        f.max_joint_step = Some(steps.iter().copied().fold(0.0, f64::max));
        f.peak_speed_ratio = Some(peak.0);
        f.peak_speed_joint = Some(model.joints[peak.1].name.clone());
        self.steps = Some(steps);
        true
    }

    /// σ_min(J_s) and κ(J_s) per waypoint, computed once (the singularity map shows every
    /// candidate with a complete joint trajectory).
    fn ensure_conditioning(&mut self, data: &mut Data) -> bool {
        if !self.trace.sigma_min.is_empty() {
            return true;
        }
        let (model, l0) = (self.ctx.model, self.ctx.settings.l0_m);
        let Some(joints) = self.joints() else {
            return false;
        };
        let (mut sig, mut kap) = (Vec::with_capacity(joints.len()), Vec::new());
        for q in joints {
            robot::jacobian(model, data, q);
            let k = robot::conditioning(data, l0);
            sig.push(k.sigma_min);
            kap.push(k.kappa);
        }
        let f = &mut self.trace.features;
        f.worst_sigma_min = Some(argmin(&sig).1);
        f.worst_kappa = Some(kap.iter().copied().fold(0.0, f64::max));
        self.trace.sigma_min = sig;
        self.trace.kappa = kap;
        true
    }
}

/// A gate stage: measures one property of the candidate (writing its per-waypoint data into
/// the trace) and returns the result, or `None` when its inputs do not exist (no start
/// solution, no complete joint trajectory), which ends the evaluation.
pub type StageFn = fn(&mut CandidateState<'_>, &mut Data) -> Option<StageResult>;

/// The hard stages in gate order (ids: docs/ARCHITECTURE.md#stage-ids). A new stage is one
/// function and one entry here.
pub const STAGE_ORDER: [(StageId, StageFn); 10] = [
    (StageId::Workspace, stage_workspace),
    (StageId::Qgmm, stage_qgmm),
    (StageId::StartIk, stage_start_ik),
    (StageId::EndIk, stage_end_ik),
    (StageId::FullIk, stage_full_ik),
    (StageId::JointLimit, stage_joint_limit),
    (StageId::Continuity, stage_continuity),
    (StageId::Dynamics, stage_dynamics),
    (StageId::Singularity, stage_singularity),
    (StageId::Collision, stage_collision),
];

/// The stages `settings` turns on, in order (`dynamics` after `continuity` unless
/// `dynamics.enabled` is off, `collision` after `singularity` unless `collision_stage` is off).
pub fn stage_order(settings: &Settings) -> Vec<(StageId, StageFn)> {
    STAGE_ORDER
        .iter()
        .copied()
        .filter(|(id, _)| match id {
            StageId::Dynamics => settings.dynamics.enabled,
            StageId::Collision => settings.collision_stage,
            _ => true,
        })
        .collect()
}

fn stage_workspace(c: &mut CandidateState<'_>, _: &mut Data) -> Option<StageResult> {
    Some(workspace_stage(c.ctx, &c.tcp))
}

fn stage_qgmm(c: &mut CandidateState<'_>, _: &mut Data) -> Option<StageResult> {
    let (r, ll) = qgmm_stage(c.ctx, &c.tcp);
    c.trace.features.mean_log_likelihood = Some(ll.iter().sum::<f64>() / ll.len() as f64);
    c.trace.log_likelihood = ll;
    Some(r)
}

/// Start IK from the home seed, then seeded restarts; a converged branch that sits within
/// `ik.limit_clearance` of a limit does not end the restarts while some remain.
fn stage_start_ik(c: &mut CandidateState<'_>, data: &mut Data) -> Option<StageResult> {
    let ik = &c.ctx.settings.ik;
    let mut q0 = vec![0.0; c.ctx.model.dof()];
    let r = robot::solve_into(
        c.ctx.model,
        data,
        &c.tcp[0],
        &c.ctx.home,
        &c.ik_options(),
        &mut q0,
    );
    c.q0 = Some(q0);
    Some(ik_stage(
        StageId::StartIk,
        r.pos_err,
        r.rot_err,
        ik.endpoint_pos_m,
        ik.endpoint_rot_rad,
        0,
    ))
}

/// End IK, warm from the start solution, then seeded restarts.
fn stage_end_ik(c: &mut CandidateState<'_>, data: &mut Data) -> Option<StageResult> {
    let ik = &c.ctx.settings.ik;
    let n = c.tcp.len();
    let q0 = c.q0.as_deref()?;
    let base = c.ik_options();
    let opts = IkOptions {
        restarts: ik.end_restarts,
        seed: base.seed ^ 0xE,
        ..base
    };
    let mut qe = vec![0.0; c.ctx.model.dof()];
    let r = robot::solve_into(c.ctx.model, data, &c.tcp[n - 1], q0, &opts, &mut qe);
    c.qe = Some(qe);
    Some(ik_stage(
        StageId::EndIk,
        r.pos_err,
        r.rot_err,
        ik.endpoint_pos_m,
        ik.endpoint_rot_rad,
        n - 1,
    ))
}

/// Sequential IK from the start solution, each waypoint warm from the previous accepted one.
fn stage_full_ik(c: &mut CandidateState<'_>, data: &mut Data) -> Option<StageResult> {
    let n = c.tcp.len();
    let seq_opts = c.seq_options();
    let q0 = c.q0.as_deref()?;
    let seq = robot::solve_sequence(c.ctx.model, data, &c.tcp, q0, &seq_opts, !c.all_stages);
    let tol = |t: usize| robot::sequential::acceptance(&seq_opts, t, n);
    let r = match seq.first_failure {
        Some(_) => {
            // The worst waypoint solved, by its residual relative to its tolerance.
            let ratio = |t: usize| {
                let (tp, tr) = tol(t);
                (seq.pos_err[t] / tp).max(seq.rot_err[t] / tr)
            };
            let t = (0..seq.pos_err.len().min(seq.rot_err.len()))
                .max_by(|&a, &b| ratio(a).total_cmp(&ratio(b)))
                .unwrap_or(0);
            let (tp, tr) = tol(t);
            ik_stage(StageId::FullIk, seq.pos_err[t], seq.rot_err[t], tp, tr, t)
        }
        None => {
            let (t, _) = argmax(&seq.pos_err);
            pass(
                StageId::FullIk,
                seq.pos_err[t],
                tol(t).0,
                Some(t),
                "IK position residual (m) <= tolerance",
            )
        }
    };
    let solved = seq.q.len().max(1) as f64;
    let f = &mut c.trace.features;
    f.ik_residual_ratio = Some(
        (0..seq.q.len())
            .map(|t| {
                let (tp, tr) = tol(t);
                (seq.pos_err[t] / tp).max(seq.rot_err[t] / tr)
            })
            .sum::<f64>()
            / solved,
    );
    f.ik_residual_sum = Some(
        seq.pos_err
            .iter()
            .zip(&seq.rot_err)
            .map(|(p, r)| p / c.ctx.settings.l0_m + r)
            .sum(),
    );
    f.ik_capped_waypoints = Some(seq.capped.iter().filter(|&&x| x).count());
    c.trace.ik_pos_err = seq.pos_err;
    c.trace.ik_rot_err = seq.rot_err;
    c.trace.joints = Some(seq.q);
    Some(r)
}

fn stage_joint_limit(c: &mut CandidateState<'_>, _: &mut Data) -> Option<StageResult> {
    if !c.ensure_margins() {
        return None;
    }
    let eps_limit = c.ctx.settings.joint_limit_margin;
    let m = &c.trace.limit_margin;
    let (mt, mv) = argmin(m);
    let q = "normalised joint-limit margin >= epsilon_limit";
    Some(at_least(StageId::JointLimit, mv, eps_limit, Some(mt), q))
}

fn stage_continuity(c: &mut CandidateState<'_>, _: &mut Data) -> Option<StageResult> {
    if !c.ensure_steps() {
        return None;
    }
    let max = c.ctx.settings.continuity_max_step_rad;
    let steps = c.steps.as_deref().unwrap_or_default();
    let (st, sv) = argmax(steps);
    let q = "joint step norm (rad) <= epsilon_dq";
    Some(at_most(StageId::Continuity, sv, max, Some(st + 1), q))
}

fn stage_singularity(c: &mut CandidateState<'_>, data: &mut Data) -> Option<StageResult> {
    if !c.ensure_conditioning(data) {
        return None;
    }
    Some(classify_singularity(
        &c.trace.sigma_min,
        &c.trace.kappa,
        c.ctx.settings,
    ))
}

/// Self, table and held-object clearance on every waypoint ([`super::collision`]).
fn stage_collision(c: &mut CandidateState<'_>, data: &mut Data) -> Option<StageResult> {
    let cc = c.ctx.collision.as_ref()?;
    let joints = c.joints()?;
    let (tr, fail_at) = cc.evaluate(c.ctx.model, data, joints, &c.tcp_from_object);
    let r = match &tr.worst {
        None => pass(
            StageId::Collision,
            0.0,
            0.0,
            None,
            "no collision geometry in the robot model: nothing checked",
        ),
        Some(w) => {
            let q = match w.frame_at {
                Some(at) => format!(
                    "signed distance (m) {} to {} >= required, between waypoints {} and {} (at frame {at:.2})",
                    w.a,
                    w.b,
                    w.frame,
                    w.frame + 1
                ),
                None => format!("signed distance (m) {} to {} >= required", w.a, w.b),
            };
            if fail_at.is_some() {
                fail(
                    StageId::Collision,
                    w.distance,
                    w.required,
                    Some(w.frame),
                    &q,
                )
            } else {
                pass(
                    StageId::Collision,
                    w.distance,
                    w.required,
                    Some(w.frame),
                    &q,
                )
            }
        }
    };
    c.trace.collision = Some(tr);
    Some(r)
}

/// Velocity, acceleration, jerk and torque at the scene's times ([`super::dynamics`]).
fn stage_dynamics(c: &mut CandidateState<'_>, data: &mut Data) -> Option<StageResult> {
    let dc = c.ctx.dynamics.as_ref()?;
    let joints = c.joints()?;
    let model = c.ctx.model;
    let s = c.ctx.settings;
    let mut tr = dc.evaluate(model, data, c.ctx.times, joints, &c.tcp_from_object);
    let mut r = super::dynamics::classify(model, &tr.peaks, &s.dynamics);
    if s.timing.mode == super::settings::TimingMode::Retime && !r.passed {
        match dc.retime(
            model,
            data,
            c.ctx.times,
            joints,
            &c.tcp_from_object,
            &s.timing,
        ) {
            Ok(rt) => tr.retime = Some(rt),
            Err(e) => tr.retime_error = Some(e),
        }
        r = super::dynamics::classify_timing(r, &tr, &s.timing);
    }
    c.trace.dynamics = Some(tr);
    Some(r)
}

/// `r` with its culprit ([`StageDetail`]) at its frame, where the stage left none.
fn with_detail(st: &CandidateState<'_>, mut r: StageResult, data: &mut Data) -> StageResult {
    if r.detail.is_none() {
        r.detail = detail(st, &r, data);
    }
    r
}

/// σ_min's direction at `q`, and the kind of singularity for an arm with a spherical wrist.
fn singularity_detail(ctx: &GateContext<'_>, data: &mut Data, q: &[f64]) -> StageDetail {
    use crate::robot::culprit;
    let model = ctx.model;
    let mut d = StageDetail {
        direction: Some(culprit::singular_direction(
            model,
            data,
            q,
            ctx.settings.l0_m,
        )),
        ..StageDetail::default()
    };
    if let Some(w) = ctx.wrist
        && let Some(k) = w.kinds(model, data, q)
    {
        d.kind = Some(k.nearest().0.into());
        (d.wrist, d.elbow, d.shoulder) = (Some(k.wrist), Some(k.elbow), Some(k.shoulder));
    }
    d
}

/// A candidate measured in every stage (all-stages mode) classified again under `ctx`'s
/// settings, which differ from the measuring run's in classify-only keys alone
/// ([`super::why_not`]'s list): each stage's stored extreme against its new threshold, by the
/// gate's own comparisons. No IK runs; only a singularity verdict that moves from σ_min to κ
/// (or back) computes its new frame's direction.
pub fn reclassify(ctx: &GateContext<'_>, data: &mut Data, c: &CandidateTrace) -> CandidateTrace {
    let s = ctx.settings;
    let mut out = c.clone();
    out.stages.clear();
    out.failures.clear();
    out.verdict = Verdict::Passed;
    out.score = None;
    out.score_terms = None;
    for r in &c.stages {
        let mut n = match r.stage {
            StageId::Workspace => match r.detail.as_ref().and_then(|d| {
                let f = d.frames?;
                Some((d.height_m?, d.reach_m?, d.axis_distance_m?, f))
            }) {
                Some((h, reach, axis, f)) => classify_workspace(
                    (h, f[0]),
                    (reach, f[1]),
                    (axis, f[2]),
                    ctx.shell.max_reach,
                    ctx.table_z,
                    &s.workspace,
                ),
                None => r.clone(),
            },
            StageId::Qgmm => at_least(r.stage, r.value, ctx.tau, r.frame, &r.quantity),
            StageId::JointLimit => {
                at_least(r.stage, r.value, s.joint_limit_margin, r.frame, &r.quantity)
            }
            StageId::Continuity => at_most(
                r.stage,
                r.value,
                s.continuity_max_step_rad,
                r.frame,
                &r.quantity,
            ),
            StageId::Dynamics => match &c.dynamics {
                Some(d) => {
                    let v = super::dynamics::classify(ctx.model, &d.peaks, &s.dynamics);
                    if s.timing.mode == super::settings::TimingMode::Retime {
                        super::dynamics::classify_timing(v, d, &s.timing)
                    } else {
                        v
                    }
                }
                None => r.clone(),
            },
            StageId::Singularity => classify_singularity(&c.sigma_min, &c.kappa, s),
            // Their thresholds change what is computed: never edited here.
            StageId::StartIk | StageId::EndIk | StageId::FullIk | StageId::Collision => r.clone(),
        };
        n.detail = match r.stage {
            StageId::Singularity if n.frame != r.frame => c
                .joints
                .as_ref()
                .and_then(|j| j.get(n.frame?))
                .map(|q| singularity_detail(ctx, data, q)),
            StageId::Dynamics => n.detail.clone(),
            StageId::Workspace => r.detail.clone().map(|mut d| {
                d.pose = n.frame.and_then(|f| c.tcp.get(f).copied());
                d
            }),
            _ => r.detail.clone(),
        };
        out.record(n);
    }
    out
}

/// The culprit of a joint-space, IK or collision stage's result at its frame.
fn detail(st: &CandidateState<'_>, r: &StageResult, data: &mut Data) -> Option<StageDetail> {
    use crate::robot::culprit;
    let model = st.ctx.model;
    let name = |k: usize| model.joints[k].name.clone();
    let t = r.frame?;
    let ik = |q: &[f64], target: &Pose, data: &mut Data| {
        let (p, w) = culprit::residual(model, data, q, target);
        StageDetail {
            position_m: Some([p.x, p.y, p.z]),
            rotation_rad: Some([w.x, w.y, w.z]),
            at_limits: Some(
                culprit::at_limits(model, q, 1e-9)
                    .into_iter()
                    .map(name)
                    .collect(),
            ),
            ..StageDetail::default()
        }
    };
    match r.stage {
        StageId::StartIk => Some(ik(st.q0.as_deref()?, st.tcp.first()?, data)),
        StageId::EndIk => Some(ik(st.qe.as_deref()?, st.tcp.last()?, data)),
        StageId::FullIk => {
            let q = st.trace.joints.as_ref()?.get(t)?;
            Some(ik(q, st.tcp.get(t)?, data))
        }
        StageId::JointLimit => {
            let q = st.joints()?.get(t)?;
            let c = culprit::limit_culprit(model, q, st.ctx.settings.eps)?;
            Some(StageDetail {
                joint: Some(name(c.joint)),
                limit: Some(if c.upper { "upper" } else { "lower" }.into()),
                q: Some(c.q),
                bound: Some(c.bound),
                ..StageDetail::default()
            })
        }
        StageId::Continuity => {
            let j = st.joints()?;
            let (a, b) = (j.get(t.checked_sub(1)?)?, j.get(t)?);
            let (k, step) = culprit::step_culprit(model, a, b);
            Some(StageDetail {
                joint: Some(name(k)),
                step: Some(step),
                ..StageDetail::default()
            })
        }
        StageId::Singularity => Some(singularity_detail(st.ctx, data, st.joints()?.get(t)?)),
        StageId::Collision => {
            let w = st.trace.collision.as_ref()?.worst.as_ref()?;
            Some(StageDetail {
                a: Some(w.a.clone()),
                b: Some(w.b.clone()),
                frame_at: w.frame_at,
                ..StageDetail::default()
            })
        }
        StageId::Workspace | StageId::Qgmm | StageId::Dynamics => None,
    }
}

/// The grasp's TCP → object frame at the grasp frame (inverse of Eq. 3).
pub(crate) fn tcp_from_object(ctx: &GateContext<'_>, grasp: &Pose) -> Pose {
    ctx.object.first().map_or(Pose::IDENTITY, |o0| {
        super::fuse::object_from_tcp(o0, grasp).inverse()
    })
}

/// Evaluates one candidate through the gate ([`stage_order`]). With `all_stages`, every stage
/// runs even after a failure (IK then continues with best-effort solutions); otherwise the
/// candidate stops at its first failed stage (the paper's hierarchy). The per-waypoint
/// metrics (margins, steps, and with [`TraceDetail::Full`] conditioning) are filled in for
/// every complete joint trajectory.
#[allow(clippy::too_many_arguments)]
pub fn evaluate(
    ctx: &GateContext<'_>,
    data: &mut Data,
    id: usize,
    grasp: &crate::scene::Grasp,
    all_stages: bool,
    detail: TraceDetail,
    clock: &mut StageClock,
) -> CandidateTrace {
    let tcp = clock.time(super::timing::Timing::Fuse, || {
        super::fuse::fuse(ctx.object, &grasp.pose)
    });
    let trace = CandidateTrace::new(
        id,
        grasp.confidence,
        grasp.source_id.clone(),
        tcp.iter().map(pose_row).collect(),
    );
    let tcp_from_object = tcp_from_object(ctx, &grasp.pose);
    let mut st = CandidateState {
        ctx,
        id,
        tcp,
        tcp_from_object,
        all_stages,
        q0: None,
        qe: None,
        steps: None,
        trace,
    };
    for (stage, f) in stage_order(ctx.settings) {
        let Some(r) = clock.time(super::timing::Timing::Stage(stage), || {
            f(&mut st, data).map(|r| with_detail(&st, r, data))
        }) else {
            break;
        };
        let ok = r.passed;
        st.trace.record(r);
        if !ok && !all_stages {
            break;
        }
    }
    clock.time(super::timing::Timing::Stage(StageId::JointLimit), || {
        st.ensure_margins()
    });
    clock.time(super::timing::Timing::Stage(StageId::Continuity), || {
        st.ensure_steps()
    });
    if detail == TraceDetail::Full {
        clock.time(super::timing::Timing::Stage(StageId::Singularity), || {
            st.ensure_conditioning(data)
        });
    }
    st.trace
}

/// Revalidates a joint trajectory `joints` commanded along `tcp` (a refined trajectory) through
/// every stage of [`stage_order`]: the TCP-only and joint-space stages run as in the gate; the
/// IK stages, which would solve IK again, compare the given FK residuals `pos_err`/`rot_err`
/// with their acceptance tolerances instead. Every stage is evaluated (as `--all-stages`).
/// `grasp` is the candidate's grasp (its TCP at the grasp frame before refinement), where the
/// held object stays attached. Returns the stages and the `dynamics` stage's measurements
/// (with the retimed law under `timing.mode: retime`), which exporters of the refined
/// trajectory read.
#[allow(clippy::too_many_arguments)]
pub fn revalidate(
    ctx: &GateContext<'_>,
    data: &mut Data,
    id: usize,
    grasp: &Pose,
    tcp: &[Pose],
    joints: &[Vec<f64>],
    pos_err: &[f64],
    rot_err: &[f64],
) -> (Vec<StageResult>, Option<DynamicsTrace>) {
    let n = tcp.len();
    let mut st = CandidateState {
        ctx,
        id,
        tcp: tcp.to_vec(),
        tcp_from_object: tcp_from_object(ctx, grasp),
        all_stages: true,
        q0: joints.first().cloned(),
        qe: joints.last().cloned(),
        steps: None,
        trace: CandidateTrace {
            joints: Some(joints.to_vec()),
            ik_pos_err: pos_err.to_vec(),
            ik_rot_err: rot_err.to_vec(),
            ..CandidateTrace::new(id, 0.0, None, Vec::new())
        },
    };
    let ik = &ctx.settings.ik;
    let seq = SeqOptions {
        ik: IkOptions::default(),
        endpoint_pos_m: ik.endpoint_pos_m,
        endpoint_rot_rad: ik.endpoint_rot_rad,
        intermediate_pos_m: ik.intermediate_pos_m,
        intermediate_rot_rad: ik.intermediate_rot_rad,
    };
    let mut out = Vec::new();
    for (stage, f) in stage_order(ctx.settings) {
        let r = match stage {
            StageId::StartIk | StageId::EndIk | StageId::FullIk => {
                let frames: Vec<usize> = match stage {
                    StageId::StartIk => vec![0],
                    StageId::EndIk => vec![n.saturating_sub(1)],
                    _ => (0..n).collect(),
                };
                let mut worst: Option<StageResult> = None;
                for t in frames {
                    let (tp, tr) = robot::sequential::acceptance(&seq, t, n);
                    let r = ik_stage(stage, pos_err[t], rot_err[t], tp, tr, t);
                    let replace = match &worst {
                        None => true,
                        Some(w) => {
                            (w.passed && !r.passed)
                                || (w.passed == r.passed && r.passed && r.value > w.value)
                        }
                    };
                    if replace {
                        worst = Some(r.clone());
                    }
                    if !r.passed {
                        break;
                    }
                }
                worst
            }
            _ => f(&mut st, data),
        };
        let Some(r) = r.map(|r| with_detail(&st, r, data)) else {
            break;
        };
        out.push(r);
    }
    (out, st.trace.dynamics.take())
}
