//! Level 1, redundancy first: with the TCP trajectory fixed, choose at every waypoint one of the
//! feasible self-motion configurations seen ([`super::target::Profile::options`], each within
//! the FK tolerance of its waypoint, the joint-limit margin and the singularity bounds) so that
//! the whole trajectory's objective (Eq. 18: unary terms plus λ_s‖q_t − q_{t−1}‖²) is least
//! subject to continuity. A dynamic programme (Viterbi) over the frames finds the exact optimum
//! over those choices; the gate's trajectory is one of them, so the objective never rises.

use super::objective::{self, FrameEval};
use super::target::Profile;
use crate::plan::gate::GateContext;

/// Level 1's result.
#[derive(Clone, Debug)]
pub struct Level1 {
    /// Joint trajectory.
    pub joints: Vec<Vec<f64>>,
    /// Its per-frame evaluation.
    pub evals: Vec<FrameEval>,
    /// Frames whose joints changed.
    pub changed: Vec<bool>,
}

/// Runs level 1 over `profile`.
pub fn run(
    ctx: &GateContext<'_>,
    profile: &Profile,
    joints: &[Vec<f64>],
    evals: &[FrameEval],
) -> Level1 {
    let s = ctx.settings;
    let w = &s.refinement.weights;
    let model = ctx.model;
    let n = profile.options.len();
    let unchanged = || Level1 {
        joints: joints.to_vec(),
        evals: evals.to_vec(),
        changed: vec![false; n],
    };
    if n == 0 || profile.options.iter().all(|o| o.len() <= 1) {
        return unchanged();
    }
    let unary: Vec<Vec<f64>> = profile
        .options
        .iter()
        .zip(&profile.targets)
        .map(|(opts, tg)| {
            opts.iter()
                .map(|(_, e)| objective::unary(w, e, tg, s.eps).total)
                .collect()
        })
        .collect();
    // cost[t][i]: least cost of frames 0..=t ending in option i; back[t][i]: its predecessor.
    let mut cost: Vec<Vec<f64>> = vec![unary[0].clone()];
    let mut back: Vec<Vec<usize>> = vec![vec![0; unary[0].len()]];
    for t in 1..n {
        let (prev_opts, opts) = (&profile.options[t - 1], &profile.options[t]);
        let mut c = vec![f64::INFINITY; opts.len()];
        let mut b = vec![0usize; opts.len()];
        for (i, (qi, _)) in opts.iter().enumerate() {
            for (j, (qj, _)) in prev_opts.iter().enumerate() {
                let pc = cost[t - 1][j];
                if !pc.is_finite() || !super::pair_feasible(ctx, t, qj, qi) {
                    continue;
                }
                let v = pc + w.smooth * objective::step_sq(model, qj, qi) + unary[t][i];
                // Strict: ties keep the lower index (the gate's configuration first).
                if v < c[i] {
                    c[i] = v;
                    b[i] = j;
                }
            }
        }
        cost.push(c);
        back.push(b);
    }
    let last = &cost[n - 1];
    let mut best = 0usize;
    for (i, &v) in last.iter().enumerate() {
        if v < last[best] {
            best = i;
        }
    }
    if !last[best].is_finite() {
        return unchanged();
    }
    let gate_cost = {
        let mut v = unary[0][0];
        for t in 1..n {
            v += w.smooth * objective::step_sq(model, &joints[t - 1], &joints[t]) + unary[t][0];
        }
        v
    };
    if last[best] >= gate_cost {
        return unchanged();
    }
    let mut pick = vec![0usize; n];
    pick[n - 1] = best;
    for t in (1..n).rev() {
        pick[t - 1] = back[t][pick[t]];
    }
    let mut out = Level1 {
        joints: Vec::with_capacity(n),
        evals: Vec::with_capacity(n),
        changed: Vec::with_capacity(n),
    };
    for (t, &i) in pick.iter().enumerate() {
        let (q, e) = &profile.options[t][i];
        out.joints.push(q.clone());
        out.evals.push(e.clone());
        out.changed.push(i != 0);
    }
    out
}
