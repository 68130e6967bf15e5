//! Level 2, S-Mask-constrained Cartesian relaxation (Eq. 13–15), only when level 1 leaves some
//! frame below `sigma_target` or above `kappa_target`.
//!
//! The correction is a piecewise-linear profile over control points every `control_spacing`
//! frames, `Δξ^t = clamp(Σ_j w_j(t) d_j, ±b^t)`, so that it is smooth in time and bounded at every
//! frame exactly (a zero bound gives exactly zero; no bound is rounded). Each pass visits the
//! control points whose span holds a deficient frame; the direction is the objective's
//! gradient with respect to Δξ (finite differences through the minimum-norm joint motion
//! `Δq = J⁺ e_k`, which moves the TCP along base axis k), scaled to the bound box; step sizes
//! halve from the full bound. A trial reconnects only the frames the control point touches
//! (warm IK from their current joints, within 0.006 m / 0.08 rad of the perturbed waypoint),
//! checks each frame's gate stages (workspace, QGMM, joint-limit margin, singularity) and
//! continuity at the span's edges, and is kept only if the objective falls.

use super::objective::{self, FrameEval, Target};
use super::{RefineInput, perturb};
use crate::math::{Pose, Vec6};
use crate::plan::gate::{self, GateContext};
use crate::robot::{self, Data};

/// Level 2's counters.
#[derive(Clone, Copy, Debug, Default)]
pub struct Level2 {
    /// Trials.
    pub trials: usize,
    /// Trials kept.
    pub accepted: usize,
    /// IK reconnections.
    pub reconnections: usize,
}

/// Finite-difference step of the gradient (m or rad along one base axis).
const FD_STEP: f64 = 1e-3;

/// ∂f_t/∂Δξ_k at `q` (the unary objective of frame t), through `Δq = J⁺ e_k`.
fn gradient(
    ctx: &GateContext<'_>,
    data: &mut Data,
    q: &[f64],
    f0: f64,
    target: &Target,
    scratch: &mut [f64],
) -> [f64; 6] {
    let s = ctx.settings;
    let model = ctx.model;
    robot::jacobian(model, data, q);
    let Some(chol) = super::nullspace::jjt_cholesky(data, 1e-9) else {
        return [0.0; 6];
    };
    let cols: Vec<[f64; 6]> = data.jac.clone();
    let mut g = [0.0; 6];
    for (k, gk) in g.iter_mut().enumerate() {
        let mut e = Vec6::zeros();
        e[k] = 1.0;
        let y = chol.solve(&e);
        for (i, c) in cols.iter().enumerate() {
            let jt_y: f64 = (0..6).map(|r| c[r] * y[r]).sum();
            scratch[i] = q[i] + FD_STEP * jt_y;
        }
        let ev = objective::eval_config(model, data, scratch, s.l0_m, s.eps);
        let f1 = objective::unary(&s.refinement.weights, &ev, target, s.eps).total;
        *gk = (f1 - f0) / FD_STEP;
    }
    g
}

/// Control points: every `spacing` frames, and the last frame.
fn control_points(n: usize, spacing: usize) -> Vec<usize> {
    let mut v: Vec<usize> = (0..n).step_by(spacing.max(1)).collect();
    if v.last() != Some(&(n - 1)) {
        v.push(n - 1);
    }
    v
}

/// Weight of control point `j` at frame `t` (hat functions; they sum to 1).
fn hat(cps: &[usize], j: usize, t: usize) -> f64 {
    let c = cps[j];
    if t == c {
        return 1.0;
    }
    if t < c {
        match j.checked_sub(1).map(|i| cps[i]) {
            Some(a) if t > a => (t - a) as f64 / (c - a) as f64,
            _ => 0.0,
        }
    } else {
        match cps.get(j + 1) {
            Some(&b) if t < b => (b - t) as f64 / (b - c) as f64,
            _ => 0.0,
        }
    }
}

/// The frames control point `j` touches.
fn span(cps: &[usize], j: usize, n: usize) -> (usize, usize) {
    let lo = if j == 0 { 0 } else { cps[j - 1] + 1 };
    let hi = cps.get(j + 1).map_or(n - 1, |&b| b - 1);
    (lo, hi.max(lo))
}

/// Frame `t`'s joints: the trial's inside the span `lo..=hi`, the current ones outside.
fn pick<'a>(
    t: usize,
    lo: usize,
    hi: usize,
    trial: &'a [Vec<f64>],
    cur: &'a [Vec<f64>],
) -> &'a [f64] {
    if (lo..=hi).contains(&t) {
        &trial[t - lo]
    } else {
        &cur[t]
    }
}

fn clamp_to(v: f64, b: f64) -> f64 {
    if b <= 0.0 { 0.0 } else { v.clamp(-b, b) }
}

/// Whether the perturbed waypoint passes the gate's TCP-only stages.
fn pose_feasible(ctx: &GateContext<'_>, p: &Pose) -> bool {
    let one = std::slice::from_ref(p);
    gate::workspace_stage(ctx, one).passed && ctx.gmm.log_likelihood_pose(p) >= ctx.tau
}

/// Runs level 2, updating `joints`, `evals`, `xi` and the per-frame `level` in place.
#[allow(clippy::too_many_arguments)]
pub fn run(
    ctx: &GateContext<'_>,
    data: &mut Data,
    input: &RefineInput<'_>,
    targets: &[Target],
    joints: &mut [Vec<f64>],
    evals: &mut [FrameEval],
    xi: &mut [[f64; 6]],
    level: &mut [u8],
) -> Level2 {
    let s = ctx.settings;
    let rs = &s.refinement;
    let w = &rs.weights;
    let model = ctx.model;
    let n = joints.len();
    let mut out = Level2::default();
    let mut probe = input
        .tcp
        .first()
        .and_then(|g| super::collision_probe(ctx, g));
    if n == 0 {
        return out;
    }
    let dof = model.dof();
    let ik = super::ik_options(ctx, input.candidate);
    let cps = control_points(n, rs.control_spacing);
    let mut d = vec![[0.0_f64; 6]; cps.len()];
    let mut unary: Vec<f64> = evals
        .iter()
        .zip(targets)
        .map(|(e, tg)| objective::unary(w, e, tg, s.eps).total)
        .collect();
    let mut grad: Vec<Option<[f64; 6]>> = vec![None; n];
    let mut scratch = vec![0.0; dof];
    // Trial buffers (reused): joints, evals, corrections of the span.
    let mut tq: Vec<Vec<f64>> = Vec::new();
    let mut te: Vec<Option<FrameEval>> = Vec::new();
    let mut tx: Vec<[f64; 6]> = Vec::new();
    let xi_at = |d: &[[f64; 6]], t: usize| -> [f64; 6] {
        let mut v = [0.0; 6];
        for (j, dj) in d.iter().enumerate() {
            let h = hat(&cps, j, t);
            if h != 0.0 {
                for k in 0..6 {
                    v[k] += h * dj[k];
                }
            }
        }
        std::array::from_fn(|k| clamp_to(v[k], input.bounds[t][k]))
    };
    for _pass in 0..rs.level2_passes {
        let deficient: Vec<bool> = evals
            .iter()
            .map(|e| e.sigma_min < rs.sigma_target || e.kappa > rs.kappa_target)
            .collect();
        if !deficient.iter().any(|&x| x) {
            break;
        }
        for j in 0..cps.len() {
            let (lo, hi) = span(&cps, j, n);
            if !deficient[lo..=hi].iter().any(|&x| x) {
                continue;
            }
            // The box of this control point: the largest bound over its span per axis.
            let bx: [f64; 6] =
                std::array::from_fn(|k| (lo..=hi).map(|t| input.bounds[t][k]).fold(0.0, f64::max));
            if bx.iter().all(|&b| b <= 0.0) {
                continue;
            }
            let mut g = [0.0; 6];
            for t in lo..=hi {
                let h = hat(&cps, j, t);
                if h == 0.0 {
                    continue;
                }
                let gt = match grad[t] {
                    Some(v) => v,
                    None => {
                        let v =
                            gradient(ctx, data, &joints[t], unary[t], &targets[t], &mut scratch);
                        grad[t] = Some(v);
                        v
                    }
                };
                for k in 0..6 {
                    if input.bounds[t][k] > 0.0 {
                        g[k] += h * gt[k];
                    }
                }
            }
            let gmax = (0..6).map(|k| (g[k] * bx[k]).abs()).fold(0.0, f64::max);
            if gmax <= 0.0 || !gmax.is_finite() {
                continue;
            }
            let dir: [f64; 6] = std::array::from_fn(|k| -g[k] * bx[k] / gmax);
            let mut alpha = 1.0;
            for _ in 0..rs.line_search {
                out.trials += 1;
                let mut dj = d.clone();
                for k in 0..6 {
                    dj[j][k] = clamp_to(d[j][k] + alpha * dir[k] * bx[k], bx[k]);
                }
                alpha *= 0.5;
                // Reconnect the span.
                let len = hi - lo + 1;
                tq.resize(len, vec![0.0; dof]);
                te.clear();
                te.resize(len, None);
                tx.clear();
                let mut ok = true;
                let mut delta = 0.0;
                for t in lo..=hi {
                    let x = xi_at(&dj, t);
                    tx.push(x);
                    let i = t - lo;
                    if x == xi[t] {
                        tq[i].copy_from_slice(&joints[t]);
                        continue;
                    }
                    let pose = perturb(&input.tcp[t], &x);
                    if !pose_feasible(ctx, &pose) {
                        ok = false;
                        break;
                    }
                    out.reconnections += 1;
                    let r = robot::solve_into(model, data, &pose, &joints[t], &ik, &mut tq[i]);
                    if !(r.pos_err <= rs.fk_tol_pos_m && r.rot_err <= rs.fk_tol_rot_rad) {
                        ok = false;
                        break;
                    }
                    let e = objective::eval_config(model, data, &tq[i], s.l0_m, s.eps);
                    if !super::frame_feasible(ctx, &e)
                        || !super::collision_free(ctx, data, t, probe.as_mut())
                    {
                        ok = false;
                        break;
                    }
                    delta += objective::unary(w, &e, &targets[t], s.eps).total - unary[t];
                    te[i] = Some(e);
                }
                if !ok {
                    continue;
                }
                // Continuity and smoothness over the pairs that touch the span.
                let (p_lo, p_hi) = (lo.max(1), (hi + 1).min(n - 1));
                for t in p_lo..=p_hi {
                    let (a, b) = (
                        pick(t - 1, lo, hi, &tq, joints),
                        pick(t, lo, hi, &tq, joints),
                    );
                    if !super::pair_feasible(ctx, t, a, b) {
                        ok = false;
                        break;
                    }
                    delta += w.smooth
                        * (objective::step_sq(model, a, b)
                            - objective::step_sq(model, &joints[t - 1], &joints[t]));
                }
                if !ok || delta >= 0.0 {
                    continue;
                }
                // Keep it.
                out.accepted += 1;
                d = dj;
                for t in lo..=hi {
                    let i = t - lo;
                    if let Some(e) = te[i].take() {
                        joints[t].copy_from_slice(&tq[i]);
                        unary[t] = objective::unary(w, &e, &targets[t], s.eps).total;
                        evals[t] = e;
                        xi[t] = tx[i];
                        level[t] = 2;
                        grad[t] = None;
                    }
                }
                break;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hats_sum_to_one_and_spans_cover() {
        for n in [1usize, 2, 7, 10, 11, 100] {
            for sp in [1usize, 3, 10] {
                let cps = control_points(n, sp);
                for t in 0..n {
                    let s: f64 = (0..cps.len()).map(|j| hat(&cps, j, t)).sum();
                    assert!((s - 1.0).abs() < 1e-12, "n {n} spacing {sp} t {t}: {s}");
                    for j in 0..cps.len() {
                        let (lo, hi) = span(&cps, j, n);
                        if hat(&cps, j, t) > 0.0 {
                            assert!((lo..=hi).contains(&t));
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn clamp_never_rounds_a_small_bound() {
        assert_eq!(clamp_to(0.01, 1e-6), 1e-6);
        assert_eq!(clamp_to(-0.01, 1e-9), -1e-9);
        assert_eq!(clamp_to(0.01, 0.0), 0.0);
        assert_eq!(clamp_to(3e-7, 1e-6), 3e-7);
    }
}
