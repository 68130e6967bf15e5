//! S-Mask-constrained manipulability refinement (Section IV.F; Eq. 13–19).
//!
//! Conservative and two-level, as the paper's method:
//! 1. **Redundancy first** ([`level1`]): the TCP trajectory stays fixed; at every waypoint the
//!    arm walks its self-motion manifold (null space of the Jacobian, projected back onto the
//!    waypoint), and a dynamic programme over the configurations seen picks the joint
//!    trajectory of least objective (Eq. 18) subject to the FK tolerance (0.006 m / 0.08 rad),
//!    the joint-limit margin, the singularity bounds and continuity. If every frame then meets
//!    `sigma_target` and `kappa_target`, refinement stops.
//! 2. **Bounded Cartesian relaxation** ([`level2`]), only when level 1 is insufficient: each
//!    waypoint moves by a base-frame `Δξ = (Δp, Δφ)` applied about the TCP
//!    (`p̃ = p + Δp`, `R̃ = Exp(Δφ) R`), with `|Δξ_k^t| ≤ b_k^max (1 − s_k^t)` (Eq. 13) from the
//!    validated S-Mask; the joints reconnect through IK and an update is kept only if the
//!    trajectory stays in the feasible set (Eq. 8), every bound holds and the objective improves.
//!
//! The target profile `M_c,t` ([`target`]) is the best-conditioned feasible configuration
//! seen at each waypoint during full-trajectory IK validation and the level-1 redundancy
//! search, else the current one. A final revalidation through the gate's stages
//! ([`super::gate::revalidate`]) guards the result; should it fail, the gate's trajectory is
//! kept and the trace says so.

pub mod level1;
pub mod level2;
pub mod nullspace;
pub mod objective;
pub mod target;

use serde::{Deserialize, Serialize};

pub use objective::{FrameEval, ObjectiveWeights, Target, Terms};

use super::candidate::{DynamicsTrace, Ellipsoid, StageResult, pose_row};
use super::gate::GateContext;
use super::metrics::{TrajectoryMetrics, adjustment};
use crate::math::{Pose, so3};
use crate::robot::{Data, IkOptions, Model};

/// One frame of the refinement trace.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RefinedFrame {
    /// Frame index.
    pub frame: usize,
    /// Which level produced the final joints: 0 = the gate's, 1 = null-space, 2 = relaxation.
    pub level: u8,
    /// Applied base-frame correction `[Tx, Ty, Tz]` (m) then `[Rx, Ry, Rz]` (rad).
    pub delta_xi: [f64; 6],
    /// Its bound `b^max (1 − s)` (Eq. 13).
    pub bound: [f64; 6],
    /// AIRM(M_t, M_c,t) before refinement.
    pub airm_before: f64,
    /// ... after.
    pub airm_after: f64,
    /// σ_min(J_s) before.
    pub sigma_before: f64,
    /// ... after.
    pub sigma_after: f64,
    /// κ(J_s) before.
    pub kappa_before: f64,
    /// ... after.
    pub kappa_after: f64,
    /// σ_min of the target configuration `M_c,t`.
    pub target_sigma: f64,
    /// κ of the target configuration.
    pub target_kappa: f64,
    /// FK position residual of the final joints to the commanded (perturbed) waypoint (m).
    pub pos_err: f64,
    /// FK rotation residual (rad).
    pub rot_err: f64,
}

/// Search effort.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Effort {
    /// Configurations seen by the level-1 self-motion walk (feasible ones).
    pub level1_configs: usize,
    /// Level-2 trials (one per tried control-point update).
    pub level2_trials: usize,
    /// Level-2 trials kept.
    pub level2_accepted: usize,
    /// Waypoint reconnections (IK solves) made by level 2.
    pub level2_reconnections: usize,
}

/// The refinement of the selected trajectory.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Refinement {
    /// The refined candidate.
    pub candidate: usize,
    /// Where the bounds came from (`smask` or `none: every s = 0`).
    pub bounds_from: String,
    /// Levels that ran (`[1]`, `[1, 2]`, or `[]` / `[2]` on an arm without redundancy).
    pub levels_used: Vec<u8>,
    /// Whether level 1 (the redundancy, Eq. 24-25) ran: `used: n = 7 joints, null space of
    /// dimension 1`, or `no redundancy (n = 6): skipped` on an arm without a null space.
    #[serde(default)]
    pub level1_reason: String,
    /// Why level 2 ran or did not.
    pub level2_reason: String,
    /// Per frame.
    pub frames: Vec<RefinedFrame>,
    /// Metrics of the gate's trajectory.
    pub before: TrajectoryMetrics,
    /// Metrics after refinement.
    pub after: TrajectoryMetrics,
    /// Objective (Eq. 18) of the gate's trajectory.
    pub objective_before: Terms,
    /// ... after level 1.
    pub objective_level1: Terms,
    /// ... after refinement.
    pub objective_after: Terms,
    /// Refined joint trajectory.
    pub joints: Vec<Vec<f64>>,
    /// Refined commanded TCP trajectory, rows `[x, y, z, qx, qy, qz, qw]`.
    pub tcp: Vec<[f64; 7]>,
    /// Search effort.
    pub effort: Effort,
    /// The refined trajectory's gate stages (every stage must pass; Eq. 8).
    pub revalidation: Vec<StageResult>,
    /// True when the refined trajectory passed the revalidation.
    pub feasible: bool,
    /// The `dynamics` stage's measurements of the refined trajectory (its retimed law under
    /// `timing.mode: retime`); `None` with the stage off or when the gate's trajectory is
    /// kept (`fallback`), whose measurements are its candidate's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dynamics: Option<DynamicsTrace>,
    /// Why the gate's trajectory was kept instead of the refined one, if it was.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fallback: Option<String>,
    /// Translational manipulability ellipsoids along the refined trajectory.
    pub ellipsoids_after: Vec<Ellipsoid>,
}

/// What a refinement reads besides the gate context.
#[derive(Clone, Copy, Debug)]
pub struct RefineInput<'a> {
    /// Candidate id.
    pub candidate: usize,
    /// The gate's commanded TCP trajectory.
    pub tcp: &'a [Pose],
    /// The same as the trace's rows (kept exactly where a waypoint does not move).
    pub tcp_rows: &'a [[f64; 7]],
    /// The gate's joint trajectory.
    pub joints: &'a [Vec<f64>],
    /// The gate's IK residuals (m).
    pub pos_err: &'a [f64],
    /// ... (rad).
    pub rot_err: &'a [f64],
    /// Per-frame bounds `b^max (1 − s)`.
    pub bounds: &'a [[f64; 6]],
    /// Where the bounds came from.
    pub bounds_from: &'a str,
}

/// The perturbed waypoint `p̃ = p + Δp`, `R̃ = Exp(Δφ) R`: Eq. 14's base-frame update applied
/// about the TCP (a literal exp about the base origin would turn a rotation into a translation
/// proportional to the distance from the base).
pub fn perturb(p: &Pose, xi: &[f64; 6]) -> Pose {
    let dphi = crate::math::Vec3::new(xi[3], xi[4], xi[5]);
    Pose::new(
        so3::exp(&dphi) * p.rot,
        p.pos + crate::math::Vec3::new(xi[0], xi[1], xi[2]),
    )
}

/// The per-frame feasibility of one configuration (the gate's per-waypoint stages).
pub(crate) fn frame_feasible(ctx: &GateContext<'_>, e: &FrameEval) -> bool {
    let s = ctx.settings;
    e.margin >= s.joint_limit_margin && e.sigma_min >= s.sigma_min_safe && e.kappa <= s.kappa_safe
}

/// The `collision` stage's probe (held object and geometry scratch) for the grasp whose TCP is
/// `grasp` (the gate's TCP at frame 0), when the stage is on.
pub(crate) fn collision_probe(
    ctx: &GateContext<'_>,
    grasp: &crate::math::Pose,
) -> Option<super::collision::CollisionProbe> {
    let cc = ctx.collision.as_ref()?;
    Some(cc.probe(&super::gate::tcp_from_object(ctx, grasp)))
}

/// The `collision` stage at one waypoint, for the configuration of the last FK in `data`: true
/// when every pair keeps its clearance (always true with the stage off). Both levels keep only
/// updates that pass it.
pub(crate) fn collision_free(
    ctx: &GateContext<'_>,
    data: &Data,
    t: usize,
    probe: Option<&mut super::collision::CollisionProbe>,
) -> bool {
    let (Some(cc), Some(probe)) = (&ctx.collision, probe) else {
        return true;
    };
    cc.free_after_fk(data, probe, t)
}

/// Continuity, and with the `dynamics` stage on (under `timing.mode: video`) the
/// finite-difference speed of each joint against its velocity limit times `dynamics.velocity`,
/// between frames `t − 1` and `t` (a
/// local proxy: the refined trajectory is re-checked by the whole stage, accelerations and
/// torques included, by [`super::gate::revalidate`]).
pub(crate) fn pair_feasible(ctx: &GateContext<'_>, t: usize, a: &[f64], b: &[f64]) -> bool {
    let s = ctx.settings;
    let model = ctx.model;
    if objective::step_sq(model, a, b).sqrt() > s.continuity_max_step_rad {
        return false;
    }
    // Under `timing.mode: retime` the video's pace may exceed the limits (the retimed law
    // repairs it): no speed proxy then.
    let retime = s.timing.mode == super::settings::TimingMode::Retime;
    if let Some(l) = ctx
        .dynamics
        .as_ref()
        .filter(|_| !retime)
        .and_then(|d| d.info.limits(super::stage::Quantity::Velocity))
    {
        let dt = ctx.times[t] - ctx.times[t - 1];
        for (((x, y), j), lim) in a.iter().zip(b).zip(&model.joints).zip(&l.limits) {
            let Some(lim) = lim else { continue };
            let d = if j.wraps() {
                crate::math::wrap_angle(y - x)
            } else {
                y - x
            };
            if d.abs() / dt > lim * l.factor {
                return false;
            }
        }
    }
    true
}

/// The IK options of refinement's projections and reconnections: the gate's solver, warm,
/// without restarts (a restart would jump branches and break continuity).
pub(crate) fn ik_options(ctx: &GateContext<'_>, candidate: usize) -> IkOptions {
    let s = ctx.settings;
    IkOptions {
        tol_pos_m: s.ik.tight_pos_m,
        tol_rot_rad: s.ik.tight_rot_rad,
        max_iters: 40,
        restarts: 0,
        seed: s.seed ^ candidate as u64,
        l0_m: s.l0_m,
        stall_iters: 0,
        limit_zone: 0.0,
        restart_margin: 0.0,
        ..IkOptions::default()
    }
}

fn metrics(
    evals: &[FrameEval],
    joints: &[Vec<f64>],
    targets: &[Target],
    model: &Model,
    gate_tcp: &[Pose],
    tcp: &[Pose],
) -> TrajectoryMetrics {
    let n = evals.len().max(1) as f64;
    let (pos_adj_mm, rot_adj_deg) = adjustment(gate_tcp, tcp);
    TrajectoryMetrics {
        mean_airm: evals
            .iter()
            .zip(targets)
            .map(|(e, t)| objective::airm_to(t, &e.m))
            .sum::<f64>()
            / n,
        min_sigma_min: evals
            .iter()
            .map(|e| e.sigma_min)
            .fold(f64::INFINITY, f64::min),
        max_kappa: evals.iter().map(|e| e.kappa).fold(0.0, f64::max),
        max_joint_jump: joints
            .windows(2)
            .map(|w| objective::step_sq(model, &w[0], &w[1]).sqrt())
            .fold(0.0, f64::max),
        pos_adj_mm,
        rot_adj_deg,
    }
}

/// The statistics of an unrefined trajectory (methods M0–M2) against its target profile
/// (built by the same rule as refinement's, so that methods compare).
pub fn assess(
    ctx: &GateContext<'_>,
    data: &mut Data,
    candidate: usize,
    tcp: &[Pose],
    joints: &[Vec<f64>],
    pos_err: &[f64],
    rot_err: &[f64],
) -> TrajectoryMetrics {
    let s = ctx.settings;
    let evals: Vec<FrameEval> = joints
        .iter()
        .map(|q| objective::eval_config(ctx.model, data, q, s.l0_m, s.eps))
        .collect();
    let profile = target::build(ctx, data, candidate, tcp, joints, &evals, pos_err, rot_err);
    metrics(&evals, joints, &profile.targets, ctx.model, tcp, tcp)
}

/// Refines the selected trajectory. Deterministic; the result never has a larger objective
/// (Eq. 18, same target profile) than the gate's trajectory.
pub fn refine(ctx: &GateContext<'_>, data: &mut Data, input: &RefineInput<'_>) -> Refinement {
    let s = ctx.settings;
    let rs = &s.refinement;
    let model = ctx.model;
    let n = input.tcp.len();
    let w = &rs.weights;
    let evals0: Vec<FrameEval> = input
        .joints
        .iter()
        .map(|q| objective::eval_config(model, data, q, s.l0_m, s.eps))
        .collect();
    // Target profile and level 1 share the self-motion walk.
    let profile = target::build(
        ctx,
        data,
        input.candidate,
        input.tcp,
        input.joints,
        &evals0,
        input.pos_err,
        input.rot_err,
    );
    let targets = &profile.targets;
    let objective_before =
        objective::trajectory_objective(w, model, &evals0, input.joints, targets, s.eps);
    let mut effort = Effort {
        level1_configs: profile.options.iter().map(|o| o.len() - 1).sum(),
        ..Effort::default()
    };
    // Level 1 moves in the Jacobian's null space: an arm with six joints or fewer has none.
    let dof = model.dof();
    let (mut joints, mut evals, mut level, level1_reason, mut levels_used) = if dof > 6 {
        let l1 = level1::run(ctx, &profile, input.joints, &evals0);
        let level: Vec<u8> = l1.changed.iter().map(|&c| u8::from(c)).collect();
        let why = format!(
            "used: n = {dof} joints, null space of dimension {}",
            dof - 6
        );
        (l1.joints, l1.evals, level, why, vec![1u8])
    } else {
        effort.level1_configs = 0;
        (
            input.joints.to_vec(),
            evals0.clone(),
            vec![0u8; n],
            format!("no redundancy (n = {dof}): skipped"),
            Vec::new(),
        )
    };
    let objective_level1 =
        objective::trajectory_objective(w, model, &evals, &joints, targets, s.eps);
    let deficient = evals
        .iter()
        .filter(|e| e.sigma_min < rs.sigma_target || e.kappa > rs.kappa_target)
        .count();
    let mut xi = vec![[0.0; 6]; n];
    let level2_reason = if deficient == 0 {
        format!(
            "not needed: after level 1 every frame has sigma_min >= {} and kappa <= {}",
            rs.sigma_target, rs.kappa_target
        )
    } else if rs.level2_passes == 0 {
        "disabled (refinement.level2_passes = 0)".to_owned()
    } else {
        levels_used.push(2);
        let r = level2::run(
            ctx,
            data,
            input,
            targets,
            &mut joints,
            &mut evals,
            &mut xi,
            &mut level,
        );
        effort.level2_trials = r.trials;
        effort.level2_accepted = r.accepted;
        effort.level2_reconnections = r.reconnections;
        format!(
            "{deficient} frame(s) below sigma_min {} or above kappa {} after level 1",
            rs.sigma_target, rs.kappa_target
        )
    };
    let mut tcp: Vec<Pose> = input
        .tcp
        .iter()
        .zip(&xi)
        .map(|(p, x)| perturb(p, x))
        .collect();
    let mut objective_after =
        objective::trajectory_objective(w, model, &evals, &joints, targets, s.eps);
    // Residuals of the final joints to the commanded waypoints.
    let mut pos_err = Vec::with_capacity(n);
    let mut rot_err = Vec::with_capacity(n);
    for (q, p) in joints.iter().zip(&tcp) {
        let f = crate::robot::fk(model, data, q);
        pos_err.push((f.pos - p.pos).norm());
        rot_err.push(so3::rotation_error(&f.rot, &p.rot));
    }
    let (revalidation, revalidated_dynamics) = super::gate::revalidate(
        ctx,
        data,
        input.candidate,
        &input.tcp[0],
        &tcp,
        &joints,
        &pos_err,
        &rot_err,
    );
    let feasible = revalidation.iter().all(|r| r.passed);
    let fallback = if !feasible {
        let f = revalidation.iter().find(|r| !r.passed);
        Some(format!(
            "the refined trajectory failed its revalidation ({}); the gate's trajectory is kept",
            f.map_or("?".into(), |r| format!(
                "{} {} vs {} at frame {:?}",
                r.stage, r.value, r.threshold, r.frame
            ))
        ))
    } else if objective_after.total > objective_before.total {
        Some("the refined objective is not lower; the gate's trajectory is kept".into())
    } else {
        None
    };
    if fallback.is_some() {
        // Never hand back something the gate would reject, or a worse trajectory.
        joints = input.joints.to_vec();
        evals = evals0.clone();
        xi = vec![[0.0; 6]; n];
        level = vec![0; n];
        tcp = input.tcp.to_vec();
        pos_err = input.pos_err.to_vec();
        rot_err = input.rot_err.to_vec();
        objective_after = objective_before;
    }
    let frames = (0..n)
        .map(|t| RefinedFrame {
            frame: t,
            level: level[t],
            delta_xi: xi[t],
            bound: input.bounds[t],
            airm_before: objective::airm_to(&targets[t], &evals0[t].m),
            airm_after: objective::airm_to(&targets[t], &evals[t].m),
            sigma_before: evals0[t].sigma_min,
            sigma_after: evals[t].sigma_min,
            kappa_before: evals0[t].kappa,
            kappa_after: evals[t].kappa,
            target_sigma: targets[t].sigma_min,
            target_kappa: targets[t].kappa,
            pos_err: pos_err[t],
            rot_err: rot_err[t],
        })
        .collect();
    let before = metrics(&evals0, input.joints, targets, model, input.tcp, input.tcp);
    let after = metrics(&evals, &joints, targets, model, input.tcp, &tcp);
    Refinement {
        candidate: input.candidate,
        bounds_from: input.bounds_from.to_owned(),
        levels_used,
        level1_reason,
        level2_reason,
        frames,
        before,
        after,
        objective_before,
        objective_level1,
        objective_after,
        ellipsoids_after: super::ellipsoids(model, &joints),
        joints,
        tcp: tcp
            .iter()
            .zip(&xi)
            .enumerate()
            .map(|(t, (p, x))| match input.tcp_rows.get(t) {
                Some(r) if *x == [0.0; 6] => *r,
                _ => pose_row(p),
            })
            .collect(),
        effort,
        revalidation,
        feasible,
        dynamics: if fallback.is_none() {
            revalidated_dynamics
        } else {
            None
        },
        fallback,
    }
}
