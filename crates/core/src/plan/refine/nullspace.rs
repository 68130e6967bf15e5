//! Self-motion of a redundant arm: null-space directions of the Jacobian and a walk along the
//! self-motion manifold with the TCP held on its waypoint (the local redundancy search of
//! level 1 and of the target profile).

use crate::math::{Mat6, Pose, Vec6};
use crate::robot::{self, Data, IkOptions, Model};

/// The Cholesky factor of `J Jᵀ + λI` (unscaled Jacobian in `data`), for `J⁺ = Jᵀ (J Jᵀ)⁻¹`.
pub(crate) fn jjt_cholesky(
    data: &Data,
    lambda: f64,
) -> Option<nalgebra::Cholesky<f64, nalgebra::Const<6>>> {
    let mut a = Mat6::zeros();
    for c in &data.jac {
        for r in 0..6 {
            for k in 0..6 {
                a[(r, k)] += c[r] * c[k];
            }
        }
    }
    a += Mat6::identity() * lambda;
    a.cholesky()
}

/// A unit joint-space direction in the null space of the Jacobian at the configuration whose
/// Jacobian `data` holds: `v − J⁺ J v` for `v = prev` (keeping the walk's orientation), or for
/// the joint axis whose projection is largest. `None` when the arm has no redundancy there
/// (n ≤ 6, or a projection below 1e-6).
pub fn null_direction(data: &Data, prev: Option<&[f64]>, out: &mut [f64]) -> Option<()> {
    let n = out.len();
    if n <= 6 {
        return None;
    }
    let chol = jjt_cholesky(data, 1e-12)?;
    let project = |v: &dyn Fn(usize) -> f64, out: &mut [f64]| {
        let mut jv = Vec6::zeros();
        for (i, c) in data.jac.iter().enumerate() {
            let vi = v(i);
            for r in 0..6 {
                jv[r] += c[r] * vi;
            }
        }
        let y = chol.solve(&jv);
        for (i, c) in data.jac.iter().enumerate() {
            let jt_y: f64 = (0..6).map(|r| c[r] * y[r]).sum();
            out[i] = v(i) - jt_y;
        }
    };
    match prev {
        Some(p) => project(&|i| p[i], &mut *out),
        None => {
            let mut best = (0usize, -1.0);
            for k in 0..n {
                project(&|i| if i == k { 1.0 } else { 0.0 }, &mut *out);
                let nn: f64 = out.iter().map(|x| x * x).sum();
                if nn > best.1 {
                    best = (k, nn);
                }
            }
            project(&|i| if i == best.0 { 1.0 } else { 0.0 }, &mut *out);
        }
    }
    let norm = out.iter().map(|x| x * x).sum::<f64>().sqrt();
    if norm < 1e-6 {
        return None;
    }
    out.iter_mut().for_each(|x| *x /= norm);
    Some(())
}

/// How far the self-motion walk goes and what it accepts.
#[derive(Clone, Copy, Debug)]
pub struct WalkOptions {
    /// Joint-space step along the null direction (rad).
    pub step_rad: f64,
    /// Steps per direction.
    pub steps: usize,
    /// FK tolerance to the fixed waypoint (m).
    pub tol_pos_m: f64,
    /// FK tolerance to the fixed waypoint (rad).
    pub tol_rot_rad: f64,
    /// IK options of the projection back onto the waypoint.
    pub ik: IkOptions,
}

/// Walks from `q` along both orientations of the self-motion (the null direction recomputed
/// at every step), projecting each step back onto `target` with the IK. Calls `visit` with
/// every configuration whose TCP stays within the tolerance; `visit` returns false to end the
/// walk in that direction (e.g. a limit or the singularity bound was crossed).
pub fn walk(
    model: &Model,
    data: &mut Data,
    target: &Pose,
    q: &[f64],
    opts: &WalkOptions,
    mut visit: impl FnMut(&[f64], &mut Data) -> bool,
) {
    let n = model.dof();
    if n <= 6 || opts.steps == 0 {
        return;
    }
    let mut dir0 = vec![0.0; n];
    robot::jacobian(model, data, q);
    if null_direction(data, None, &mut dir0).is_none() {
        return;
    }
    let mut cur = vec![0.0; n];
    let mut trial = vec![0.0; n];
    let mut dir = vec![0.0; n];
    let mut next = vec![0.0; n];
    let mut prev = vec![0.0; n];
    for sign in [1.0, -1.0] {
        cur.copy_from_slice(q);
        dir.iter_mut().zip(&dir0).for_each(|(d, d0)| *d = sign * d0);
        for _ in 0..opts.steps {
            for i in 0..n {
                trial[i] = cur[i] + opts.step_rad * dir[i];
            }
            let r = robot::solve_into(model, data, target, &trial, &opts.ik, &mut next);
            if !(r.pos_err <= opts.tol_pos_m && r.rot_err <= opts.tol_rot_rad) {
                break;
            }
            robot::jacobian(model, data, &next);
            if !visit(&next, data) {
                break;
            }
            // `visit` may have used `data`: the Jacobian at `next` again for the next direction.
            robot::jacobian(model, data, &next);
            prev.copy_from_slice(&dir);
            if null_direction(data, Some(&prev), &mut dir).is_none() {
                break;
            }
            cur.copy_from_slice(&next);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn null_direction_keeps_the_tcp_to_first_order() {
        let model =
            crate::robot::Robot::load("rm75", &crate::robot::TipChoice::Default).expect("rm75");
        let mut data = Data::new(&model);
        let q = [0.3, 0.6, -0.2, 1.1, 0.4, 0.7, -0.3];
        robot::jacobian(&model, &mut data, &q);
        let mut v = vec![0.0; 7];
        null_direction(&data, None, &mut v).expect("redundant");
        let mut jv = [0.0; 6];
        for (i, c) in data.jac.iter().enumerate() {
            for r in 0..6 {
                jv[r] += c[r] * v[i];
            }
        }
        assert!(jv.iter().all(|x| x.abs() < 1e-9), "{jv:?}");
        assert!((v.iter().map(|x| x * x).sum::<f64>() - 1.0).abs() < 1e-12);
    }
}
