//! Forward kinematics and the geometric Jacobian.
//!
//! Every joint is stored in an internal frame whose axis is +z, so one joint update is a
//! composition with a constant transform followed by mixing two rotation columns (revolute) or
//! a shift along the third column (prismatic). No allocation.

use super::data::Data;
use super::model::{JointKind, Model};
use crate::math::{Mat3, Pose, Vec3};

/// Chains up to this many joints take the batched (vectorised) sin/cos path.
const MAX_FAST_DOF: usize = 8;

/// Forward kinematics of the TCP (or tip): fills the joint frames and returns `base_from_tcp`.
/// `q` has one value per chain joint (limits are not checked).
///
/// # Panics
/// When `q.len() != model.dof()` (callers validate user input first).
#[inline]
pub fn fk<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> &'d Pose {
    assert_eq!(q.len(), model.dof(), "q has the wrong length");
    fk_chain(model, data, q);
    &data.tcp
}

/// The body of [`fk`], compiled for the baseline and for AVX (the batched sines and cosines
/// four lanes at a time) and chosen at run time: the same IEEE operations, so the same bits.
#[multiversion::multiversion(targets("x86_64+avx"))]
fn fk_chain(model: &Model, data: &mut Data, q: &[f64]) {
    data.frames_valid = false;
    // Raw column-major arrays in the loop: the compiler keeps them in registers.
    let mut r = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    let mut t = [0.0; 3];
    // All sines and cosines first (independent of the chain, so they pipeline).
    let fast = q.len() <= MAX_FAST_DOF;
    let (sin, cos) = if fast {
        let mut x = [0.0; MAX_FAST_DOF];
        x[..q.len()].copy_from_slice(q);
        crate::math::sin_cos_lanes(&x)
    } else {
        ([0.0; MAX_FAST_DOF], [1.0; MAX_FAST_DOF])
    };
    for (i, ((joint, frame), &qi)) in model
        .joints
        .iter()
        .zip(data.frames.iter_mut())
        .zip(q)
        .enumerate()
    {
        let pt = &joint.prev_from_joint.pos;
        let nt = [
            r[0] * pt.x + r[3] * pt.y + r[6] * pt.z + t[0],
            r[1] * pt.x + r[4] * pt.y + r[7] * pt.z + t[1],
            r[2] * pt.x + r[5] * pt.y + r[8] * pt.z + t[2],
        ];
        let mut nr = [0.0; 9];
        match &joint.perm {
            Some(p) => {
                for c in 0..3 {
                    let src = 3 * p.rows[c];
                    let s = p.signs[c];
                    nr[3 * c] = s * r[src];
                    nr[3 * c + 1] = s * r[src + 1];
                    nr[3 * c + 2] = s * r[src + 2];
                }
            }
            None => {
                let b = joint.prev_from_joint.rot.as_slice();
                for c in 0..3 {
                    let (b0, b1, b2) = (b[3 * c], b[3 * c + 1], b[3 * c + 2]);
                    nr[3 * c] = r[0] * b0 + r[3] * b1 + r[6] * b2;
                    nr[3 * c + 1] = r[1] * b0 + r[4] * b1 + r[7] * b2;
                    nr[3 * c + 2] = r[2] * b0 + r[5] * b1 + r[8] * b2;
                }
            }
        }
        t = nt;
        match joint.kind {
            JointKind::Revolute | JointKind::Continuous => {
                let (s, c) = if fast {
                    (sin[i], cos[i])
                } else {
                    crate::math::sin_cos(qi)
                };
                for row in 0..3 {
                    let a = nr[row];
                    let b = nr[3 + row];
                    nr[row] = c * a + s * b;
                    nr[3 + row] = c * b - s * a;
                }
            }
            JointKind::Prismatic => {
                t[0] += nr[6] * qi;
                t[1] += nr[7] * qi;
                t[2] += nr[8] * qi;
            }
        }
        r = nr;
        *frame = Pose::new(Mat3::from_column_slice(&r), Vec3::new(t[0], t[1], t[2]));
    }
    let last = Pose::new(Mat3::from_column_slice(&r), Vec3::new(t[0], t[1], t[2]));
    data.tcp = last.mul(&model.last_to_tcp);
}

/// FK plus the geometric Jacobian at the TCP origin in base axes (translational rows first).
/// Read it with [`Data::jacobian_rows`] / [`Data::jacobian_column`].
#[inline]
pub fn jacobian(model: &Model, data: &mut Data, q: &[f64]) {
    fk(model, data, q);
    jacobian_columns(model, data);
}

/// The Jacobian columns from the frames of the last [`fk`] call (no FK).
#[inline]
pub(crate) fn jacobian_columns(model: &Model, data: &mut Data) {
    let p = data.tcp.pos;
    for ((col, frame), joint) in data.jac.iter_mut().zip(&data.frames).zip(&model.joints) {
        let z = Vec3::new(frame.rot[(0, 2)], frame.rot[(1, 2)], frame.rot[(2, 2)]);
        match joint.kind {
            JointKind::Revolute | JointKind::Continuous => {
                let v = z.cross(&(p - frame.pos));
                *col = [v.x, v.y, v.z, z.x, z.y, z.z];
            }
            JointKind::Prismatic => *col = [z.x, z.y, z.z, 0.0, 0.0, 0.0],
        }
    }
}

/// The frames of every URDF link (base frame) at `q`, in [`Model::links`] order. Allocates the
/// output; meant for drawing, not for hot loops.
pub fn fk_all_links(model: &Model, data: &mut Data, q: &[f64]) -> Vec<Pose> {
    fk(model, data, q);
    model
        .links
        .iter()
        .map(|l| match l.after_joint {
            Some(k) => data.frames[k].mul(&l.from_joint),
            None => l.from_joint,
        })
        .collect()
}
