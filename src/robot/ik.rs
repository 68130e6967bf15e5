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
    /// An attempt is abandoned when its error has not halved in this many iterations.
    pub stall_iters: usize,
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

#[inline]
fn residual(target: &Pose, cur: &Pose, l0: f64) -> (Vec6, f64, f64) {
    let ep = target.pos - cur.pos;
    let er = so3::error_vector(&target.rot, &cur.rot);
    let e = Vec6::new(ep.x / l0, ep.y / l0, ep.z / l0, er.x, er.y, er.z);
    (e, ep.norm(), er.norm())
}

/// Solves `A x = b` in place for SPD `A` given by its lower triangle, by an LDLᵀ factorisation
/// (no square roots; one reciprocal per pivot). Returns false when `A` is not positive definite.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn ldlt_solve6(a: &mut [[f64; 6]; 6], b: &mut [f64; 6]) -> bool {
    let mut inv_d = [0.0; 6];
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
    // a now holds L (unit lower, below the diagonal) after the loop above for rows < 6; the
    // entries a[i][j] (i > j) written in the inner loop are (L D)[i][j] and were turned into
    // L[i][j] when row i was processed.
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
    true
}

/// One attempt from `data.q`; leaves the best configuration of this attempt in `data.q_best`
/// and returns (report of that best, iterations used).
fn attempt(
    model: &Model,
    data: &mut Data,
    target: &Pose,
    o: &IkOptions,
) -> (bool, f64, f64, f64, usize) {
    let n = model.dof();
    let l0 = o.l0_m;
    let inv_l0 = 1.0 / l0;
    let mut best = (false, f64::INFINITY, f64::INFINITY, f64::INFINITY);
    let mut checkpoint = f64::INFINITY;
    let mut iters = 0;
    loop {
        let q = std::mem::take(&mut data.q);
        fk(model, data, &q);
        data.q = q;
        let (e, pe, re) = residual(target, &data.tcp, l0);
        let cost = e.norm_squared();
        let conv = pe <= o.tol_pos_m && re <= o.tol_rot_rad;
        if cost < best.3 || conv {
            best = (conv, pe, re, cost);
            data.q_best.copy_from_slice(&data.q);
        }
        if conv || iters >= o.max_iters {
            break;
        }
        if o.stall_iters > 0 && iters % o.stall_iters == 0 {
            if iters > 0 && cost > 0.25 * checkpoint {
                break;
            }
            checkpoint = cost;
        }
        jacobian_columns(model, data);
        // A = J_s J_sᵀ + λ I (lower triangle), λ = damping + ½‖e‖²; solve A y = e.
        let lambda = o.damping + o.damping_gain * 0.5 * cost;
        let mut a = [[0.0_f64; 6]; 6];
        for col in &data.jac {
            let c = [
                col[0] * inv_l0,
                col[1] * inv_l0,
                col[2] * inv_l0,
                col[3],
                col[4],
                col[5],
            ];
            for r in 0..6 {
                for k in 0..=r {
                    a[r][k] += c[r] * c[k];
                }
            }
        }
        for (r, row) in a.iter_mut().enumerate() {
            row[r] += lambda;
        }
        let mut y = [e[0], e[1], e[2], e[3], e[4], e[5]];
        if !ldlt_solve6(&mut a, &mut y) {
            break;
        }
        let mut step2 = 0.0;
        for (d, col) in data.dq.iter_mut().zip(&data.jac) {
            *d = (col[0] * y[0] + col[1] * y[1] + col[2] * y[2]) * inv_l0
                + col[3] * y[3]
                + col[4] * y[4]
                + col[5] * y[5];
            step2 += *d * *d;
        }
        // Trust region on the joint step (rad or m).
        let scale = if step2 > 1.0 { 1.0 / step2.sqrt() } else { 1.0 };
        for i in 0..n {
            data.q[i] += scale * data.dq[i];
        }
        model.project_to_limits(&mut data.q);
        iters += 1;
    }
    (best.0, best.1, best.2, best.3, iters)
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
    data.q.copy_from_slice(seed_q);
    model.project_to_limits(&mut data.q);
    let mut rng: Option<rand_chacha::ChaCha8Rng> = None;
    let mut best_cost = f64::INFINITY;
    let mut report = IkReport {
        converged: false,
        pos_err: f64::INFINITY,
        rot_err: f64::INFINITY,
        iterations: 0,
        attempts: 0,
    };
    for a in 0..=opts.restarts {
        if a > 0 {
            let r = rng.get_or_insert_with(|| rand_chacha::ChaCha8Rng::seed_from_u64(opts.seed));
            let mut q = std::mem::take(&mut data.q);
            model.random_configuration(r, &mut q);
            data.q = q;
        }
        let (conv, pe, re, cost, it) = attempt(model, data, target, opts);
        report.iterations += it;
        report.attempts += 1;
        if conv || cost < best_cost {
            best_cost = cost;
            report.converged = conv;
            report.pos_err = pe;
            report.rot_err = re;
            q_out.copy_from_slice(&data.q_best);
        }
        if conv {
            break;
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
