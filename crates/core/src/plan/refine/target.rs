//! The target manipulability profile `M_c,t` (Section IV.F): at each waypoint, the
//! best-conditioned feasible configuration seen during full-trajectory IK validation (the
//! gate's solution) and the local redundancy search (the self-motion walk of
//! [`super::nullspace::walk`]); else the current one.
//!
//! "Best-conditioned" is Pareto dominance over the current configuration: among the
//! configurations seen whose σ_min(J_s) is no smaller **and** whose κ(J_s) is no larger than the
//! current one's, the one of largest σ_min (ties: smaller κ). When none dominates, the current
//! ellipsoid is the target.

use super::nullspace::{self, WalkOptions};
use super::objective::{self, FrameEval, Target};
use crate::math::Pose;
use crate::plan::gate::GateContext;
use crate::robot::Data;

/// The configurations seen at every waypoint and the target chosen from them.
#[derive(Clone, Debug)]
pub struct Profile {
    /// Per frame: the feasible configurations seen, the gate's first.
    pub options: Vec<Vec<(Vec<f64>, FrameEval)>>,
    /// Per frame: the target.
    pub targets: Vec<Target>,
}

/// Builds the profile of a joint trajectory along `tcp`. A waypoint whose residual already
/// exceeds the refinement's FK tolerance gets no walk (its joints stay).
pub fn build(
    ctx: &GateContext<'_>,
    data: &mut Data,
    candidate: usize,
    tcp: &[Pose],
    joints: &[Vec<f64>],
    evals: &[FrameEval],
    pos_err: &[f64],
    rot_err: &[f64],
) -> Profile {
    let s = ctx.settings;
    let rs = &s.refinement;
    let opts = WalkOptions {
        step_rad: rs.null_step_rad,
        steps: rs.null_steps,
        tol_pos_m: rs.fk_tol_pos_m,
        tol_rot_rad: rs.fk_tol_rot_rad,
        ik: super::ik_options(ctx, candidate),
    };
    let mut probe = tcp.first().and_then(|g| super::collision_probe(ctx, g));
    let mut options = Vec::with_capacity(joints.len());
    let mut targets = Vec::with_capacity(joints.len());
    for (t, (q, e)) in joints.iter().zip(evals).enumerate() {
        let mut seen = vec![(q.clone(), e.clone())];
        let within = pos_err.get(t).is_some_and(|&p| p <= rs.fk_tol_pos_m)
            && rot_err.get(t).is_some_and(|&r| r <= rs.fk_tol_rot_rad);
        if within {
            nullspace::walk(ctx.model, data, &tcp[t], q, &opts, |qn, d| {
                let en = objective::eval_current(ctx.model, d, qn, s.l0_m, s.eps);
                let ok = super::frame_feasible(ctx, &en)
                    && super::collision_free(ctx, d, t, probe.as_mut());
                if ok {
                    seen.push((qn.to_vec(), en));
                }
                ok
            });
        }
        let cur = &seen[0].1;
        let mut best = 0usize;
        for (k, (_, o)) in seen.iter().enumerate().skip(1) {
            let dominates = o.sigma_min >= cur.sigma_min && o.kappa <= cur.kappa;
            let b = &seen[best].1;
            let better =
                o.sigma_min > b.sigma_min || (o.sigma_min == b.sigma_min && o.kappa < b.kappa);
            if dominates && better {
                best = k;
            }
        }
        targets.push(Target::of(&seen[best].1, &seen[best].0));
        options.push(seen);
    }
    Profile { options, targets }
}
