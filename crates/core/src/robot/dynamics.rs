//! Inverse dynamics: the recursive Newton–Euler algorithm (RNEA; Luh, Walker and Paul 1980;
//! Featherstone, *Rigid Body Dynamics Algorithms*, 2008, §5.3) over the serial chain, with the
//! URDF's `<inertial>` elements and gravity −9.81 m/s² along the base frame's z (Pinocchio's
//! default, and REP 103's).
//!
//! Every link that moves rigidly with chain joint `i` (the links whose last chain joint is `i`:
//! the link itself, fixed children, and off-chain links such as fingers at their held values)
//! is lumped once into one rigid body in joint `i`'s internal frame ([`BodyInertia`], built with
//! the [`super::Model`] and kept in `Model::inertias`); a payload held at the TCP (the grasped
//! object) joins the last body at call time. The recursion runs in base-frame coordinates on
//! the joint frames of one FK; its scratch lives in [`super::Data`], so a call allocates
//! nothing.

pub use super::chain::BodyInertia;
use super::{Data, JointKind, Model, fk};
use crate::math::{Pose, Vec3};

/// Standard gravity (m/s²), along −z of the base frame.
pub const GRAVITY: f64 = 9.81;

/// A payload held at the TCP (the grasped object): its mass properties in the TCP frame.
pub type Payload = BodyInertia;

#[inline]
fn axis(f: &Pose) -> Vec3 {
    Vec3::new(f.rot[(0, 2)], f.rot[(1, 2)], f.rot[(2, 2)])
}

/// The joint torques (N·m; N for a prismatic joint) that produce `ddq` at `(q, dq)` under
/// gravity, with `payload` (TCP frame) held, into `tau` (chain order). Runs one FK.
///
/// # Panics
/// When a slice's length is not `model.dof()` (callers validate user input first).
pub fn rnea(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    dq: &[f64],
    ddq: &[f64],
    payload: Option<&Payload>,
    tau: &mut [f64],
) {
    let last = last_body(model, payload);
    rnea_with_last(model, data, q, dq, ddq, &last, tau);
}

/// The last chain body with `payload` (TCP frame) joined to it, in the last joint's frame: what
/// [`rnea_with_last`] takes, computed once for a trajectory that holds the same payload.
pub fn last_body(model: &Model, payload: Option<&Payload>) -> BodyInertia {
    let own = model.inertias.last().copied().unwrap_or_default();
    match payload {
        Some(p) => own.add(&p.moved(&model.last_to_tcp)),
        None => own,
    }
}

/// [`rnea`] with the last body given ([`last_body`]): the per-call cost without the payload's
/// change of frame and the lumping of the two bodies.
///
/// # Panics
/// When a slice's length is not `model.dof()` (callers validate user input first).
pub fn rnea_with_last(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    dq: &[f64],
    ddq: &[f64],
    last: &BodyInertia,
    tau: &mut [f64],
) {
    fk(model, data, q);
    rnea_after_fk(model, data, dq, ddq, last, tau);
}

/// [`rnea_with_last`] at the configuration of the last [`fk`] in `data` (no FK): several
/// torques at one configuration (gravity alone, then with velocities) share one FK.
///
/// # Panics
/// When a slice's length is not `model.dof()` (callers validate user input first).
pub fn rnea_after_fk(
    model: &Model,
    data: &mut Data,
    dq: &[f64],
    ddq: &[f64],
    last: &BodyInertia,
    tau: &mut [f64],
) {
    let n = model.dof();
    assert!(
        dq.len() == n && ddq.len() == n && tau.len() == n,
        "wrong lengths"
    );
    rnea_passes(model, data, dq, ddq, last, tau);
}

/// The two passes of [`rnea_after_fk`], compiled for the baseline and for AVX and chosen at
/// run time (the same IEEE operations in the same order, so the same bits).
#[multiversion::multiversion(targets("x86_64+avx"))]
fn rnea_passes(
    model: &Model,
    data: &mut Data,
    dq: &[f64],
    ddq: &[f64],
    last: &BodyInertia,
    tau: &mut [f64],
) {
    let n = model.dof();
    let frames = &data.frames;
    let s = &mut data.dynamics;
    // Forward: velocities and accelerations, the base accelerating upwards at g.
    let (mut w, mut dw) = (Vec3::zeros(), Vec3::zeros());
    let mut a = Vec3::new(0.0, 0.0, GRAVITY);
    let mut p_prev = Vec3::zeros();
    for i in 0..n {
        let f = &frames[i];
        let z = axis(f);
        let r = f.pos - p_prev;
        // The origin of joint i moves with the body before it.
        a += dw.cross(&r) + w.cross(&w.cross(&r));
        match model.joints[i].kind {
            JointKind::Prismatic => {
                a += z * ddq[i] + w.cross(&z) * (2.0 * dq[i]);
            }
            _ => {
                dw += z * ddq[i] + w.cross(&z) * dq[i];
                w += z * dq[i];
            }
        }
        s.w[i] = w;
        s.dw[i] = dw;
        s.a[i] = a;
        p_prev = f.pos;
    }
    // Backward: forces and moments about each joint origin.
    let (mut fo, mut no) = (Vec3::zeros(), Vec3::zeros());
    let mut p_next = Vec3::zeros();
    for i in (0..n).rev() {
        let f = &frames[i];
        let body = if i + 1 == n { last } else { &model.inertias[i] };
        let (w, dw, a) = (s.w[i], s.dw[i], s.a[i]);
        let rc = f.rot * body.com;
        let ac = a + dw.cross(&rc) + w.cross(&w.cross(&rc));
        let force = ac * body.mass;
        // Euler's equation in the joint frame (three matrix-vector products instead of
        // rotating the inertia).
        let (wl, dwl) = (f.rot.tr_mul(&w), f.rot.tr_mul(&dw));
        let iwl = body.inertia * wl;
        let moment = f.rot * (body.inertia * dwl + wl.cross(&iwl));
        // Moments about this joint's origin: the body's, and what the outer joints pass on.
        let d = if i + 1 < n {
            p_next - f.pos
        } else {
            Vec3::zeros()
        };
        no = moment + rc.cross(&force) + no + d.cross(&fo);
        fo += force;
        let z = axis(f);
        tau[i] = match model.joints[i].kind {
            JointKind::Prismatic => fo.dot(&z),
            _ => no.dot(&z),
        };
        p_next = f.pos;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Mat3;
    use crate::robot::{Robot, TipChoice};

    fn model(name: &str) -> Model {
        Robot::load(name, &TipChoice::Default).unwrap()
    }

    /// At rest the torques hold the arm against gravity: τ = Jᵀ-weighted gravity, which a
    /// finite difference of the potential energy gives independently.
    #[test]
    fn static_torques_are_the_gradient_of_the_potential_energy() {
        for name in ["rm75", "panda"] {
            let m = model(name);
            let mut data = Data::new(&m);
            let n = m.dof();
            let q: Vec<f64> = (0..n).map(|k| 0.3 * (k as f64 + 1.0).sin()).collect();
            let energy = |q: &[f64], data: &mut Data| -> f64 {
                let frames = crate::robot::fk_all_links(&m, data, q);
                m.links
                    .iter()
                    .zip(&frames)
                    .filter(|(l, _)| l.after_joint.is_some())
                    .map(|(l, f)| {
                        let c = f.transform_point(&l.inertial.origin.pos);
                        l.inertial.mass * GRAVITY * c.z
                    })
                    .sum()
            };
            let mut tau = vec![0.0; n];
            rnea(
                &m,
                &mut data,
                &q,
                &vec![0.0; n],
                &vec![0.0; n],
                None,
                &mut tau,
            );
            for k in 0..n {
                let h = 1e-6;
                let (mut a, mut b) = (q.clone(), q.clone());
                a[k] += h;
                b[k] -= h;
                let g = (energy(&a, &mut data) - energy(&b, &mut data)) / (2.0 * h);
                assert!(
                    (tau[k] - g).abs() < 1e-6,
                    "{name} joint {k}: {} vs {g}",
                    tau[k]
                );
            }
        }
    }

    /// Work–energy: the power τ·q̇ equals the rate of change of kinetic plus potential energy
    /// (finite differences along a smooth motion), which checks the velocity and acceleration
    /// terms.
    #[test]
    fn power_balances_the_energy_rate() {
        let m = model("rm75");
        let n = m.dof();
        let mut data = Data::new(&m);
        let qt = |t: f64| -> Vec<f64> {
            (0..n)
                .map(|k| 0.4 * (1.3 * t + k as f64).sin() + 0.1 * k as f64)
                .collect()
        };
        let dqt =
            |t: f64| -> Vec<f64> { (0..n).map(|k| 0.52 * (1.3 * t + k as f64).cos()).collect() };
        let ddqt = |t: f64| -> Vec<f64> {
            (0..n)
                .map(|k| -0.676 * (1.3 * t + k as f64).sin())
                .collect()
        };
        // Total energy by the links' spatial velocities from finite differences of FK.
        let energy = |t: f64, data: &mut Data| -> f64 {
            let h = 1e-6;
            let fa = crate::robot::fk_all_links(&m, data, &qt(t - h));
            let fb = crate::robot::fk_all_links(&m, data, &qt(t + h));
            let f0 = crate::robot::fk_all_links(&m, data, &qt(t));
            let mut e = 0.0;
            for (k, l) in m.links.iter().enumerate() {
                if l.after_joint.is_none() || l.inertial.mass == 0.0 {
                    continue;
                }
                let b =
                    BodyInertia::from_urdf(l.inertial.mass, l.inertial.inertia, &Pose::IDENTITY);
                let c = |f: &Pose| f.transform_point(&l.inertial.origin.pos);
                let v = (c(&fb[k]) - c(&fa[k])) / (2.0 * h);
                let ra = fa[k].rot * l.inertial.origin.rot;
                let rb = fb[k].rot * l.inertial.origin.rot;
                let r0 = f0[k].rot * l.inertial.origin.rot;
                let w = crate::math::so3::log(&(rb * ra.transpose())) / (2.0 * h);
                let iw = r0 * b.inertia * r0.transpose();
                e += 0.5 * b.mass * v.norm_squared() + 0.5 * w.dot(&(iw * w));
                e += b.mass * GRAVITY * c(&f0[k]).z;
            }
            e
        };
        let mut tau = vec![0.0; n];
        for t in [0.2, 0.9, 1.7] {
            rnea(&m, &mut data, &qt(t), &dqt(t), &ddqt(t), None, &mut tau);
            let power: f64 = tau.iter().zip(dqt(t)).map(|(a, b)| a * b).sum();
            let h = 1e-4;
            let rate = (energy(t + h, &mut data) - energy(t - h, &mut data)) / (2.0 * h);
            assert!(
                (power - rate).abs() < 1e-4 * (1.0 + power.abs()),
                "{power} vs {rate}"
            );
        }
    }

    #[test]
    fn a_payload_at_the_tcp_adds_its_weight() {
        let m = model("panda");
        let n = m.dof();
        let mut data = Data::new(&m);
        let q = vec![0.1, -0.3, 0.2, -2.0, 0.1, 1.8, 0.3];
        let z = vec![0.0; n];
        let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
        rnea(&m, &mut data, &q, &z, &z, None, &mut a);
        let p = Payload {
            mass: 1.5,
            com: Vec3::zeros(),
            inertia: Mat3::zeros(),
        };
        rnea(&m, &mut data, &q, &z, &z, Some(&p), &mut b);
        // The extra torque of joint 1 (about the vertical axis) is zero; of a pitch joint it is
        // the weight times the horizontal lever from its axis to the TCP.
        let tcp = crate::robot::fk(&m, &mut data, &q).pos;
        let f = data.frames[1];
        let lever = (tcp - f.pos).cross(&Vec3::new(0.0, 0.0, 1.5 * GRAVITY));
        assert!((b[0] - a[0]).abs() < 1e-9);
        assert!((b[1] - a[1] - lever.dot(&axis(&f))).abs() < 1e-9);
    }
}
