//! Inverse kinematics: damped least squares with error-dependent (Levenberg–Marquardt style)
//! damping on the scaled Jacobian, joint limits by projection, a warm start, and seeded
//! deterministic random restarts.
//!
//! The solver always aims at the tight tolerance (default 1e-5 m / 1e-4 rad) within an
//! iteration cap and reports its residuals; `converged` means the tight tolerance was reached.
//! Accepting a looser tolerance is the caller's decision. An unreachable target is a normal
//! result (`converged = false`), never an error and never NaN.

use rand::SeedableRng as _;
use serde::{Deserialize, Serialize};

use super::data::Data;
use super::kinematics::{fk, jacobian_columns};
use super::model::Model;
use crate::math::{Pose, Vec6, so3};

/// Default normalised limit distance below which the null-space term acts: 2.5 times the
/// gate's ε_limit (0.02), so that it acts before the gate's threshold is reached (for the
/// RM75's joint 2, 0.23 rad from the limit) and costs nothing farther away.
pub const LIMIT_ZONE: f64 = 0.05;

/// IK settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IkOptions {
    /// Position tolerance for `converged` (m).
    pub tol_pos_m: f64,
    /// Rotation tolerance for `converged` (rad, geodesic).
    pub tol_rot_rad: f64,
    /// Iteration cap per attempt (the seeded attempt and each restart).
    pub max_iters: usize,
    /// Random restarts after the seeded attempt fails.
    pub restarts: usize,
    /// Seed of the restart generator (restarts are deterministic).
    pub seed: u64,
    /// Length (m) that scales position errors against rotation errors (the paper's `l0`).
    pub l0_m: f64,
    /// Constant part of the damping λ.
    pub damping: f64,
    /// Error-dependent part: λ = `damping + damping_gain · ½‖e‖²` (scaled errors).
    pub damping_gain: f64,
    /// An attempt is abandoned when its error has not halved in this many iterations; 0 never
    /// abandons it (it then iterates to stationarity or the cap).
    pub stall_iters: usize,
    /// Normalised distance to a joint limit (Eq. 10's margin) below which the null-space
    /// secondary task pushes the joint back towards the interior; 0 disables it.
    pub limit_zone: f64,
    /// Gain of that secondary task (fraction of the zone depth corrected per iteration).
    pub limit_gain: f64,
    /// Iterations after convergence spent on the secondary task at most.
    pub limit_iters: usize,
    /// A converged attempt whose margin is below this (capped at `limit_zone`) does not end
    /// the restarts while restarts remain.
    pub restart_margin: f64,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self {
            tol_pos_m: 1e-5,
            tol_rot_rad: 1e-4,
            max_iters: 60,
            restarts: 200,
            seed: 0,
            l0_m: super::L0_DEFAULT,
            damping: 1e-6,
            damping_gain: 1.0,
            stall_iters: 12,
            limit_zone: LIMIT_ZONE,
            limit_gain: 0.5,
            limit_iters: 12,
            restart_margin: 0.0,
        }
    }
}

/// What one solve reached.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct IkReport {
    /// The tight tolerance was reached.
    pub converged: bool,
    /// Position residual ‖p(q) − p*‖ (m).
    pub pos_err: f64,
    /// Geodesic rotation residual (rad).
    pub rot_err: f64,
    /// Iterations over all attempts.
    pub iterations: usize,
    /// Attempts made (1 = the seeded attempt only).
    pub attempts: usize,
    /// The reported iterate's attempt stopped at the iteration cap (neither converged nor
    /// stationary).
    #[serde(default)]
    pub capped: bool,
}

/// Full result of [`solve`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IkSolution {
    /// Best configuration found (within limits).
    pub q: Vec<f64>,
    /// Residuals and status.
    #[serde(flatten)]
    pub report: IkReport,
}

impl IkSolution {
    /// The solution as `robot ik --json` and the Python module's `Robot.ik` report it: `q`,
    /// `converged`, `pos_err`, `rot_err`, `iterations`, `attempts`.
    pub fn report_json(&self) -> serde_json::Map<String, serde_json::Value> {
        let r = &self.report;
        let mut m = serde_json::Map::new();
        m.insert("q".into(), self.q.clone().into());
        m.insert("converged".into(), r.converged.into());
        m.insert("pos_err".into(), r.pos_err.into());
        m.insert("rot_err".into(), r.rot_err.into());
        m.insert("iterations".into(), r.iterations.into());
        m.insert("attempts".into(), r.attempts.into());
        m
    }
}

#[inline(always)]
fn residual(target: &Pose, cur: &Pose, l0: f64) -> (Vec6, f64, f64) {
    let ep = target.pos - cur.pos;
    let er = so3::error_vector(&target.rot, &cur.rot);
    let e = Vec6::new(ep.x / l0, ep.y / l0, ep.z / l0, er.x, er.y, er.z);
    (e, ep.norm(), er.norm())
}

/// Factorises SPD `A` (lower triangle) in place as LDLᵀ (no square roots; one reciprocal per
/// pivot), leaving unit-lower `L` below the diagonal and `D⁻¹` in `inv_d`. Returns false when
/// `A` is not positive definite.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn ldlt_factor6(a: &mut [[f64; 6]; 6], inv_d: &mut [f64; 6]) -> bool {
    for j in 0..6 {
        // a[j][k] for k < j holds L[j][k] · D[k] until row j is finished.
        let mut d = a[j][j];
        for k in 0..j {
            let l = a[j][k] * inv_d[k];
            d -= l * a[j][k];
            a[j][k] = l;
        }
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        inv_d[j] = 1.0 / d;
        for i in j + 1..6 {
            let mut s = a[i][j];
            for k in 0..j {
                s -= a[i][k] * a[j][k];
            }
            a[i][j] = s;
        }
    }
    true
}

/// Solves `A x = b` in place with the factors of [`ldlt_factor6`].
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn ldlt_solve_factored6(a: &[[f64; 6]; 6], inv_d: &[f64; 6], b: &mut [f64; 6]) {
    for i in 0..6 {
        let mut s = b[i];
        for k in 0..i {
            s -= a[i][k] * b[k];
        }
        b[i] = s;
    }
    for i in 0..6 {
        b[i] *= inv_d[i];
    }
    for i in (0..6).rev() {
        let mut s = b[i];
        for k in i + 1..6 {
            s -= a[k][i] * b[k];
        }
        b[i] = s;
    }
}

/// Solves `A x = b` in place for SPD `A` given by its lower triangle. Returns false when `A`
/// is not positive definite.
#[cfg(test)]
fn ldlt_solve6(a: &mut [[f64; 6]; 6], b: &mut [f64; 6]) -> bool {
    let mut inv_d = [0.0; 6];
    if !ldlt_factor6(a, &mut inv_d) {
        return false;
    }
    ldlt_solve_factored6(a, &inv_d, b);
    true
}

/// The secondary task of the redundancy resolution: a joint velocity `z` that pushes every
/// bounded joint whose normalised distance to a limit is below `zone` back towards the
/// interior, in proportion to how deep it sits in the zone. Returns the smallest normalised
/// distance to a limit capped at `zone` (so iterates outside the zone compare equal) and
/// whether any joint is inside the zone.
#[inline(always)]
fn limit_push(model: &Model, q: &[f64], zone: f64, gain: f64, z: &mut [f64]) -> (f64, bool) {
    let mut m = zone;
    let mut any = false;
    for ((zi, &qi), j) in z.iter_mut().zip(q).zip(&model.joints) {
        *zi = 0.0;
        let range = j.upper - j.lower;
        if j.wraps() || range <= 0.0 {
            continue;
        }
        // The zone test without divisions (this runs on every iteration).
        let (lo, hi) = (qi - j.lower, j.upper - qi);
        let edge = zone * range;
        if lo < edge {
            any = true;
            let d = lo / range;
            *zi = gain * (zone - d) * range;
            m = m.min(d);
        } else if hi < edge {
            any = true;
            let d = hi / range;
            *zi = -gain * (zone - d) * range;
            m = m.min(d);
        }
    }
    (m.max(0.0), any)
}

/// The damped normal equations of one step at the Jacobian held in `data`: the lower triangle
/// of `J_s J_sᵀ + λI` and, for the secondary task, `J_s z`.
#[derive(Clone, Copy)]
struct Normal {
    a: [[f64; 6]; 6],
    v: [f64; 6],
}

/// The scaled Jacobian column `c = diag(l0⁻¹ I3, I3) J_i`.
#[inline(always)]
fn scaled_column(col: &[f64; 6], inv_l0: f64) -> [f64; 6] {
    [
        col[0] * inv_l0,
        col[1] * inv_l0,
        col[2] * inv_l0,
        col[3],
        col[4],
        col[5],
    ]
}

/// [`Normal`] over every joint's column (`v` only when `null`).
#[inline(always)]
fn normal_equations(data: &Data, lambda: f64, inv_l0: f64, null: bool) -> Normal {
    let (mut a, v) = scaled_gram(&data.jac, &data.ik.z, inv_l0, null);
    for (r, row) in a.iter_mut().enumerate() {
        row[r] += lambda;
    }
    Normal { a, v }
}

/// `J_s J_sᵀ` (both triangles) and, when `null`, `J_s z`: every entry summed over the joints
/// in their order, one product `c_r c_k` at a time, so the result does not depend on the
/// instruction set (the rows vectorise: with AVX, four entries at once).
#[inline(always)]
fn scaled_gram(jac: &[[f64; 6]], z: &[f64], inv_l0: f64, null: bool) -> ([[f64; 6]; 6], [f64; 6]) {
    let mut a = [[0.0_f64; 6]; 6];
    let mut v = [0.0_f64; 6];
    for (col, &zi) in jac.iter().zip(z) {
        let c = scaled_column(col, inv_l0);
        for (row, &ck) in a.iter_mut().zip(&c) {
            for (x, &cr) in row.iter_mut().zip(&c) {
                *x += cr * ck;
            }
        }
        if null {
            for (x, &cr) in v.iter_mut().zip(&c) {
                *x += cr * zi;
            }
        }
    }
    (a, v)
}

/// Removes joint `i`'s column (and its secondary velocity `zi`) from `n`: the normal equations
/// with the joint held.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn remove_column(n: &mut Normal, col: &[f64; 6], zi: f64, inv_l0: f64, null: bool) {
    let c = scaled_column(col, inv_l0);
    for r in 0..6 {
        for k in 0..=r {
            n.a[r][k] -= c[r] * c[k];
        }
    }
    if null {
        for r in 0..6 {
            n.v[r] -= c[r] * zi;
        }
    }
}

/// One damped least-squares step into `data.ik.dq` from the normal equations `n`:
/// `dq = J_sᵀ (J_s J_sᵀ + λI)⁻¹ e + (I − J_sᵀ (J_s J_sᵀ + λI)⁻¹ J_s) z`, with the columns of the
/// joints in `data.ik.locked` left out of `n` and given no motion when `use_locked` (they are held
/// at a limit) and `z` (the secondary task in `data.ik.z`) used only when `null`. Returns false
/// when the system cannot be solved.
#[inline(always)]
fn dls_step(
    data: &mut Data,
    n: &Normal,
    e: &Vec6,
    inv_l0: f64,
    null: bool,
    use_locked: bool,
) -> bool {
    let mut a = n.a;
    let mut v = n.v;
    let mut inv_d = [0.0; 6];
    if !ldlt_factor6(&mut a, &mut inv_d) {
        return false;
    }
    let mut y = [e[0], e[1], e[2], e[3], e[4], e[5]];
    ldlt_solve_factored6(&a, &inv_d, &mut y);
    if null {
        ldlt_solve_factored6(&a, &inv_d, &mut v);
    }
    for (i, ((d, col), &zi)) in data
        .ik
        .dq
        .iter_mut()
        .zip(&data.jac)
        .zip(&data.ik.z)
        .enumerate()
    {
        if use_locked && data.ik.locked[i] {
            *d = 0.0;
            continue;
        }
        let jt = |w: &[f64; 6]| {
            (col[0] * w[0] + col[1] * w[1] + col[2] * w[2]) * inv_l0
                + col[3] * w[3]
                + col[4] * w[4]
                + col[5] * w[5]
        };
        *d = jt(&y);
        if null {
            *d += zi - jt(&v);
        }
    }
    true
}

/// FK of a trial configuration, keeping the current frames and TCP so that a rejected trial
/// is undone by [`undo_trial`] (a swap) instead of another FK.
#[inline(always)]
fn fk_trial(model: &Model, data: &mut Data, q: &[f64]) {
    std::mem::swap(&mut data.frames, &mut data.ik.frames_kept);
    data.ik.tcp_kept = data.tcp;
    fk(model, data, q);
}

/// Restores the frames and TCP kept by [`fk_trial`].
#[inline(always)]
fn undo_trial(data: &mut Data) {
    std::mem::swap(&mut data.frames, &mut data.ik.frames_kept);
    data.tcp = data.ik.tcp_kept;
}

/// The best iterate of an attempt.
#[derive(Clone, Copy, Debug)]
struct Best {
    conv: bool,
    pe: f64,
    re: f64,
    cost: f64,
    /// Smallest normalised limit distance, capped at the avoidance zone.
    margin: f64,
}

impl Best {
    const NONE: Self = Self {
        conv: false,
        pe: f64::INFINITY,
        re: f64::INFINITY,
        cost: f64::INFINITY,
        margin: f64::NEG_INFINITY,
    };

    /// Converged beats not converged; among converged iterates the larger limit margin wins
    /// (the first one on a tie); otherwise the smaller residual.
    fn improves_on(&self, b: &Self) -> bool {
        match (self.conv, b.conv) {
            (true, false) => true,
            (false, true) => false,
            (true, true) => self.margin > b.margin,
            (false, false) => self.cost < b.cost,
        }
    }
}

/// What one attempt reached.
#[derive(Clone, Copy, Debug)]
struct Attempt {
    best: Best,
    iters: usize,
    /// The attempt stopped at the iteration cap without converging or becoming stationary.
    capped: bool,
}

/// Largest extrapolation factor (in steps) of the slow-convergence acceleration.
const EXTRAPOLATE_MAX: f64 = 16.0;
/// Relative cost decrease below which an accepted step counts as stationary.
const STATIONARY_REL: f64 = 1e-8;
/// Damping multipliers of the Levenberg–Marquardt acceptance loop.
const MULT_MIN: f64 = 1e-6;
const MULT_MAX: f64 = 1e12;
/// Primary-only iterations allowed after the secondary phase to return to the tolerance.
const REFINISH_ITERS: usize = 8;
/// Largest squared scaled residual a secondary step may leave behind (0.005: 0.65 mm at
/// l0 = 0.13 m, or 5 mrad); the primary task removes it in the next iterations.
const SECONDARY_SLACK_COST: f64 = 2.5e-5;
/// A secondary step that gains less normalised limit margin than this ends the phase.
const SECONDARY_MIN_GAIN: f64 = 1e-3;

/// One attempt from `data.ik.q`; leaves the best configuration of this attempt in `data.ik.q_best`.
///
/// Levenberg–Marquardt: a step is kept only if it lowers the scaled residual `‖e‖²`, otherwise
/// the damping grows and the step is retried, so the residual never increases and the attempt
/// iterates to stationarity when the target is not exactly reachable. While a bounded joint
/// sits within `limit_zone` of a limit, a null-space term pushes it back (the secondary task of
/// the DLS step); a joint at its limit whose step points outwards is held there and its column
/// removed from the step (clamping stays as the last resort). After convergence up to
/// `limit_iters` further iterations may trade residual up to a small slack for limit margin
/// (then re-converge); the best converged iterate, by margin, is returned.
///
/// Before convergence, an accepted step that keeps the previous step's direction (a cosine
/// above 0.99) while shrinking by a ratio r > ½ marks slow linear convergence — a nearly singular
/// valley, typical with a joint held at its limit — and one extra trial goes further along it,
/// by min(r / (1 − r), f) steps (the rest of the geometric series), where f starts at 1 and
/// doubles (up to 16) while such trials lower the residual; a trial that does not is dropped.
/// It cuts the demo's sequential-IK iterations by a fifth and reaches residuals the plain
/// iteration stops short of.
///
/// Compiled for the baseline and for AVX and chosen at run time (`multiversion`): the same
/// IEEE operations in the same order, so the same bits either way.
#[multiversion::multiversion(targets("x86_64+avx"))]
fn attempt(model: &Model, data: &mut Data, target: &Pose, o: &IkOptions) -> Attempt {
    let l0 = o.l0_m;
    let inv_l0 = 1.0 / l0;
    let avoid = o.limit_zone > 0.0 && o.limit_gain > 0.0;
    let mut best = Best::NONE;
    let mut checkpoint = f64::INFINITY;
    let mut iters = 0;
    let mut extra = 0;
    let mut ever_conv = false;
    let mut mult = 1.0_f64;
    let mut null_ok = true;
    let mut null_scale = 1.0_f64;
    let mut still = 0;
    let mut capped = false;
    let mut have_prev = false;
    let mut ext_f = 1.0_f64;
    // The frames are often those of this very configuration already (a warm waypoint seeded
    // with the previous waypoint's final iterate).
    if !(data.frames_valid && data.frames_q == data.ik.q) {
        let q = std::mem::take(&mut data.ik.q);
        fk(model, data, &q);
        data.ik.q = q;
    }
    let (mut e, mut pe, mut re) = residual(target, &data.tcp, l0);
    let mut cost = e.norm_squared();
    loop {
        let conv = pe <= o.tol_pos_m && re <= o.tol_rot_rad;
        let (margin, in_zone) = if avoid {
            limit_push(
                model,
                &data.ik.q,
                o.limit_zone,
                o.limit_gain * null_scale,
                &mut data.ik.z,
            )
        } else {
            (0.0, false)
        };
        let here = Best {
            conv,
            pe,
            re,
            cost,
            margin,
        };
        if here.improves_on(&best) {
            best = here;
            data.ik.q_best.copy_from_slice(&data.ik.q);
        }
        ever_conv |= conv;
        if conv && (!in_zone || extra >= o.limit_iters) {
            break;
        }
        // After the secondary budget, a few primary-only iterations to re-converge.
        if ever_conv && extra >= o.limit_iters + REFINISH_ITERS {
            break;
        }
        if iters >= o.max_iters {
            capped = !ever_conv;
            break;
        }
        if !ever_conv {
            if still >= 1 || mult >= MULT_MAX {
                break;
            }
            if o.stall_iters > 0 && iters % o.stall_iters == 0 {
                if iters > 0 && cost > 0.25 * checkpoint {
                    break;
                }
                checkpoint = cost;
            }
        } else {
            extra += 1;
        }
        jacobian_columns(model, data);
        let lambda = (o.damping + o.damping_gain * 0.5 * cost) * mult;
        let null = in_zone && null_ok && (!ever_conv || extra <= o.limit_iters);
        // A secondary step after convergence may leave the tight tolerance by a little (it is
        // second order in the step); the primary task pulls the iterate back.
        let secondary = ever_conv && null;
        let mut normal = normal_equations(data, lambda, inv_l0, null);
        if !dls_step(data, &normal, &e, inv_l0, null, false) {
            break;
        }
        // Joints at a limit whose step points outwards are held there (active set): their
        // columns and secondary velocities are removed and the step solved again.
        let mut any_locked = false;
        for (i, ((&qi, &d), j)) in data
            .ik
            .q
            .iter()
            .zip(&data.ik.dq)
            .zip(&model.joints)
            .enumerate()
        {
            let lk = !j.wraps() && ((qi <= j.lower && d < 0.0) || (qi >= j.upper && d > 0.0));
            data.ik.locked[i] = lk;
            if lk {
                remove_column(&mut normal, &data.jac[i], data.ik.z[i], inv_l0, null);
                data.ik.z[i] = 0.0;
                any_locked = true;
            }
        }
        if any_locked && !dls_step(data, &normal, &e, inv_l0, null, true) {
            break;
        }
        let step2: f64 = data.ik.dq.iter().map(|d| d * d).sum();
        // Trust region on the joint step (rad or m).
        let scale = if step2 > 1.0 { 1.0 / step2.sqrt() } else { 1.0 };
        for ((t, &qi), &d) in data.ik.q_trial.iter_mut().zip(&data.ik.q).zip(&data.ik.dq) {
            *t = qi + scale * d;
        }
        let mut qt = std::mem::take(&mut data.ik.q_trial);
        model.project_to_limits(&mut qt);
        fk_trial(model, data, &qt);
        data.ik.q_trial = qt;
        iters += 1;
        let (et, pet, ret) = residual(target, &data.tcp, l0);
        let cost_t = et.norm_squared();
        let conv_t = pet <= o.tol_pos_m && ret <= o.tol_rot_rad;
        // Before convergence only a lower residual is kept; after it, a secondary step may
        // trade residual up to the slack, and the primary-only steps must lower it again.
        let accept = if secondary {
            cost_t <= SECONDARY_SLACK_COST.max(cost)
        } else {
            cost_t < cost || (ever_conv && conv_t)
        };
        if accept {
            if !ever_conv {
                still = if cost - cost_t <= STATIONARY_REL * cost {
                    still + 1
                } else {
                    0
                };
            }
            if secondary {
                // End the secondary phase when it no longer gains margin.
                let (m_t, _) =
                    limit_push(model, &data.ik.q_trial, o.limit_zone, 0.0, &mut data.ik.z);
                if m_t < margin + SECONDARY_MIN_GAIN {
                    extra = extra.max(o.limit_iters);
                }
            }
            std::mem::swap(&mut data.ik.q, &mut data.ik.q_trial);
            (e, pe, re, cost) = (et, pet, ret, cost_t);
            if !ever_conv && !conv_t && still == 0 {
                // Slow linear convergence (a stationary point of a residual that is not zero,
                // or a nearly singular valley): when the step keeps its direction and shrinks
                // by a ratio r > 1/2, try going further along it (up to the limit of the
                // geometric series, q + s·r/(1 − r)), doubling the reach while that pays.
                // This step (new q − old q, the old one now in q_trial) goes into q_ext and
                // then becomes step_prev by a swap; dot and norms compare it with the last one.
                let (mut dot, mut n1, mut n0) = (0.0, 0.0, 0.0);
                for ((&p, (&a, &b)), s) in data
                    .ik
                    .step_prev
                    .iter()
                    .zip(data.ik.q.iter().zip(&data.ik.q_trial))
                    .zip(data.ik.q_ext.iter_mut())
                {
                    let d = a - b;
                    dot += d * p;
                    n1 += d * d;
                    n0 += p * p;
                    *s = d;
                }
                let consistent = have_prev && n1 < n0 && dot > 0.0 && dot * dot > 0.98 * n1 * n0;
                std::mem::swap(&mut data.ik.step_prev, &mut data.ik.q_ext);
                have_prev = true;
                let r = (n1 / n0).sqrt();
                if consistent && r > 0.5 {
                    let f = (r / (1.0 - r)).min(ext_f);
                    for ((x, &qi), &d) in data
                        .ik
                        .q_ext
                        .iter_mut()
                        .zip(&data.ik.q)
                        .zip(&data.ik.step_prev)
                    {
                        *x = qi + f * d;
                    }
                    let mut qx = std::mem::take(&mut data.ik.q_ext);
                    model.project_to_limits(&mut qx);
                    fk_trial(model, data, &qx);
                    iters += 1;
                    let (ex, pex, rex) = residual(target, &data.tcp, l0);
                    let cost_x = ex.norm_squared();
                    if cost_x < cost {
                        for ((p, &a), &b) in data.ik.step_prev.iter_mut().zip(&qx).zip(&data.ik.q) {
                            *p = a - b;
                        }
                        std::mem::swap(&mut data.ik.q, &mut qx);
                        (e, pe, re, cost) = (ex, pex, rex, cost_x);
                        ext_f = (2.0 * ext_f).min(EXTRAPOLATE_MAX);
                    } else {
                        ext_f = 1.0;
                        undo_trial(data);
                    }
                    data.ik.q_ext = qx;
                }
            }
            mult = (mult * 0.5).max(MULT_MIN);
            null_ok = true;
            null_scale = (null_scale * 2.0).min(1.0);
        } else {
            if secondary {
                // The secondary step went beyond the slack: retry it shorter, and end the
                // secondary phase when it cannot move without doing so.
                null_scale *= 0.25;
                if null_scale < 1e-3 {
                    extra = extra.max(o.limit_iters);
                }
            } else if ever_conv {
                mult *= 10.0;
                if mult >= MULT_MAX {
                    undo_trial(data);
                    break;
                }
            } else {
                // A step that cannot lower the residual by more than the stationarity
                // tolerance means the iterate is stationary (up to rounding).
                if cost_t - cost <= STATIONARY_REL * cost && !null {
                    still += 1;
                }
                mult *= 10.0;
                null_ok = false;
            }
            // The kept configuration's frames serve the next Jacobian.
            undo_trial(data);
        }
    }
    // Every exit leaves the frames and TCP of `data.ik.q` in `data` (a rejected trial is undone
    // before leaving).
    data.frames_q.copy_from_slice(&data.ik.q);
    data.frames_valid = true;
    Attempt {
        best,
        iters,
        capped,
    }
}

/// Solves IK for `target` (`base_from_tcp`) from `seed_q`, writing the best configuration into
/// `q_out`. Restarts draw configurations uniformly within the limits from a generator seeded by
/// `opts.seed`, so the result is deterministic. No allocation.
pub fn solve_into(
    model: &Model,
    data: &mut Data,
    target: &Pose,
    seed_q: &[f64],
    opts: &IkOptions,
    q_out: &mut [f64],
) -> IkReport {
    let n = model.dof();
    debug_assert_eq!(seed_q.len(), n);
    data.ik.q.copy_from_slice(seed_q);
    model.project_to_limits(&mut data.ik.q);
    let mut rng: Option<rand_chacha::ChaCha8Rng> = None;
    let mut best = Best::NONE;
    let mut report = IkReport {
        converged: false,
        pos_err: f64::INFINITY,
        rot_err: f64::INFINITY,
        iterations: 0,
        attempts: 0,
        capped: false,
    };
    for a in 0..=opts.restarts {
        if a > 0 {
            let r = rng.get_or_insert_with(|| rand_chacha::ChaCha8Rng::seed_from_u64(opts.seed));
            let mut q = std::mem::take(&mut data.ik.q);
            model.random_configuration(r, &mut q);
            data.ik.q = q;
        }
        let at = attempt(model, data, target, opts);
        report.iterations += at.iters;
        report.attempts += 1;
        if at.best.improves_on(&best) {
            best = at.best;
            report.converged = at.best.conv;
            report.pos_err = at.best.pe;
            report.rot_err = at.best.re;
            report.capped = at.capped;
            q_out.copy_from_slice(&data.ik.q_best);
        }
        // A converged branch ends the search unless it sits closer to a limit than
        // `restart_margin` and restarts remain (another branch may keep the joints inside).
        if best.conv && best.margin >= opts.restart_margin.min(opts.limit_zone) {
            break;
        }
    }
    if !best.conv && opts.stall_iters > 0 {
        // No attempt converged: polish the best one to stationarity (attempts with restarts
        // are abandoned when they stall, which is right for finding a branch but not for the
        // least-squares residual of an unreachable target).
        data.ik.q.copy_from_slice(q_out);
        let o = IkOptions {
            stall_iters: 0,
            ..*opts
        };
        let at = attempt(model, data, target, &o);
        report.iterations += at.iters;
        if at.best.improves_on(&best) {
            report.converged = at.best.conv;
            report.pos_err = at.best.pe;
            report.rot_err = at.best.re;
            report.capped = at.capped;
            q_out.copy_from_slice(&data.ik.q_best);
        }
    }
    // The reported rotation error is the geodesic one (error_vector's norm equals it).
    report
}

/// Allocating convenience wrapper around [`solve_into`].
pub fn solve(
    model: &Model,
    data: &mut Data,
    target: &Pose,
    seed_q: &[f64],
    opts: &IkOptions,
) -> IkSolution {
    let mut q = vec![0.0; model.dof()];
    let report = solve_into(model, data, target, seed_q, opts, &mut q);
    IkSolution { q, report }
}

#[cfg(test)]
mod tests {
    use super::ldlt_solve6;

    #[test]
    fn ldlt_solves_spd_systems() {
        let mut s = 7u64;
        let mut rnd = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        for _ in 0..50 {
            let g = nalgebra::SMatrix::<f64, 6, 7>::from_fn(|_, _| rnd());
            let m = g * g.transpose() + nalgebra::Matrix6::identity() * 1e-3;
            let x = nalgebra::Vector6::from_fn(|_, _| rnd());
            let rhs = m * x;
            let mut a = [[0.0; 6]; 6];
            for r in 0..6 {
                for c in 0..=r {
                    a[r][c] = m[(r, c)];
                }
            }
            let mut b = [rhs[0], rhs[1], rhs[2], rhs[3], rhs[4], rhs[5]];
            assert!(ldlt_solve6(&mut a, &mut b));
            for i in 0..6 {
                assert!((b[i] - x[i]).abs() < 1e-9, "{b:?} vs {x}");
            }
        }
        let mut a = [[0.0; 6]; 6];
        let mut b = [1.0; 6];
        assert!(!ldlt_solve6(&mut a, &mut b));
    }
}
