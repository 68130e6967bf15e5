//! Which part of the robot a measurement is about: the joint nearest a limit (Eq. 10), the
//! joint that moves most between two waypoints, the Cartesian direction of σ_min(J_s)
//! (Eq. 8), an IK residual as vectors, and, for arms with a spherical wrist, which kind of
//! singularity a configuration is near (README "Why not").

use super::{Data, JointKind, Model, fk, jacobian, scaled_jacobian_gram};
use crate::math::{Pose, Vec3, so3};

/// The joint whose normalised limit margin is the smallest at a configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LimitCulprit {
    /// Joint index.
    pub joint: usize,
    /// Nearer its upper limit than its lower one.
    pub upper: bool,
    /// Its value (rad or m).
    pub q: f64,
    /// The nearer limit (rad or m).
    pub bound: f64,
}

/// The joint at the smallest normalised margin of `q` (as [`super::joint_limit_margin`]
/// measures it; `None` when every joint is continuous).
pub fn limit_culprit(model: &Model, q: &[f64], eps: f64) -> Option<LimitCulprit> {
    let mut best: Option<(f64, LimitCulprit)> = None;
    for (k, (qi, j)) in q.iter().zip(&model.joints).enumerate() {
        if j.wraps() {
            continue;
        }
        let (lo, hi) = (qi - j.lower, j.upper - qi);
        let d = lo.min(hi) / (j.range() + eps);
        if best.is_none_or(|(b, _)| d < b) {
            best = Some((
                d,
                LimitCulprit {
                    joint: k,
                    upper: hi < lo,
                    q: *qi,
                    bound: if hi < lo { j.upper } else { j.lower },
                },
            ));
        }
    }
    best.map(|(_, c)| c)
}

/// The joint with the largest step from `a` to `b` (wrapped for continuous joints) and that
/// step's magnitude.
pub fn step_culprit(model: &Model, a: &[f64], b: &[f64]) -> (usize, f64) {
    let mut best = (0, 0.0_f64);
    for (k, ((x, y), j)) in a.iter().zip(b).zip(&model.joints).enumerate() {
        let d = if j.wraps() {
            crate::math::wrap_angle(y - x)
        } else {
            y - x
        };
        if d.abs() > best.1 {
            best = (k, d.abs());
        }
    }
    best
}

/// Joints within `tol` of a limit at `q` (the ones the IK held there), by index.
pub fn at_limits(model: &Model, q: &[f64], tol: f64) -> Vec<usize> {
    q.iter()
        .zip(&model.joints)
        .enumerate()
        .filter(|(_, (qi, j))| !j.wraps() && (*qi - j.lower <= tol || j.upper - *qi <= tol))
        .map(|(k, _)| k)
        .collect()
}

/// The residual of `q` for `target` (base frame): `target.pos − p(q)` (m) and the rotation
/// vector `log(R_target R(q)ᵀ)` (rad), the rotation from where the TCP is to where it should
/// be.
pub fn residual(model: &Model, data: &mut Data, q: &[f64], target: &Pose) -> (Vec3, Vec3) {
    let p = fk(model, data, q);
    (
        target.pos - p.pos,
        so3::log(&(target.rot * p.rot.transpose())),
    )
}

/// The left singular vector of `J_s` for σ_min (Eq. 8) at `q`, unit, as a twist
/// `[v/l0; ω]` in the base frame (`J_s`'s scaled coordinates: the linear part in units of
/// l0): the Cartesian direction in which the TCP can hardly move. Its sign is chosen so that
/// its largest component is positive.
pub fn singular_direction(model: &Model, data: &mut Data, q: &[f64], l0: f64) -> [f64; 6] {
    jacobian(model, data, q);
    let g = scaled_jacobian_gram(data, l0);
    let e = g.symmetric_eigen();
    let k = e.eigenvalues.imin();
    let v = e.eigenvectors.column(k);
    let big = (0..6)
        .max_by(|&a, &b| v[a].abs().total_cmp(&v[b].abs()))
        .unwrap_or(0);
    let s = if v[big] < 0.0 { -1.0 } else { 1.0 };
    std::array::from_fn(|i| s * v[i])
}

/// The joints of a spherical wrist: the last three axes meet in one point (within 1 mm at
/// q = 0), and an elbow and a shoulder before them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SphericalWrist {
    /// The wrist's three joints (indices n−3, n−2, n−1).
    pub wrist: [usize; 3],
    /// The elbow joint (index n−4).
    pub elbow: usize,
    /// The shoulder joint whose origin is the shoulder point (index 1).
    pub shoulder: usize,
}

/// How near a configuration is to each classic singularity of an arm with a spherical wrist,
/// each measure in [0, 1] and 0 at the singularity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SingularKinds {
    /// Wrist: `|z_a × z_c|`, the sine of the angle between the wrist's first and last axes
    /// (axes 5 and 7 of a 7-joint arm, 4 and 6 of a 6-joint one): 0 when they are aligned.
    pub wrist: f64,
    /// Elbow: the sine of the angle at the elbow joint between the shoulder point and the
    /// wrist centre: 0 when the arm is stretched (or folded).
    pub elbow: f64,
    /// Shoulder: the wrist centre's distance from the first joint's axis over its distance
    /// from the shoulder point: 0 when the wrist centre is on axis 1.
    pub shoulder: f64,
}

impl SingularKinds {
    /// The kind with the smallest measure (`wrist`, `elbow` or `shoulder`) and the measure.
    pub fn nearest(&self) -> (&'static str, f64) {
        [
            ("wrist", self.wrist),
            ("elbow", self.elbow),
            ("shoulder", self.shoulder),
        ]
        .into_iter()
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or(("wrist", self.wrist))
    }
}

#[inline]
fn axis(f: &Pose) -> Vec3 {
    Vec3::new(f.rot[(0, 2)], f.rot[(1, 2)], f.rot[(2, 2)])
}

/// The midpoint of the closest points of two lines (`None` when they are parallel).
fn meet(p: &Vec3, u: &Vec3, q: &Vec3, v: &Vec3) -> Option<(Vec3, f64)> {
    let w = p - q;
    let (a, b, c, d, e) = (u.dot(u), u.dot(v), v.dot(v), u.dot(&w), v.dot(&w));
    let den = a * c - b * b;
    if den.abs() < 1e-12 {
        return None;
    }
    let s = (b * e - c * d) / den;
    let t = (a * e - b * d) / den;
    let (x, y) = (p + u * s, q + v * t);
    Some((0.5 * (x + y), (x - y).norm()))
}

impl SphericalWrist {
    /// The wrist of `model`, if its last three joints are revolute and their axes meet (at
    /// q = 0, within 1 mm) and it has at least six joints.
    pub fn detect(model: &Model) -> Option<Self> {
        let n = model.dof();
        if n < 6
            || model.joints[n - 3..]
                .iter()
                .any(|j| j.kind == JointKind::Prismatic)
        {
            return None;
        }
        let mut data = Data::new(model);
        fk(model, &mut data, &vec![0.0; n]);
        let w = Self {
            wrist: [n - 3, n - 2, n - 1],
            elbow: n - 4,
            shoulder: 1,
        };
        let f = &data.frames;
        let (c, _) = w.centre(f)?;
        for &k in &w.wrist {
            let (p, u) = (f[k].pos, axis(&f[k]));
            let off = (c - p) - u * u.dot(&(c - p));
            if off.norm() > 1e-3 {
                return None;
            }
        }
        Some(w)
    }

    /// The wrist centre: where two of the wrist's axes meet.
    fn centre(&self, f: &[Pose]) -> Option<(Vec3, f64)> {
        let [a, b, c] = self.wrist;
        let line = |k: usize| (f[k].pos, axis(&f[k]));
        let ((pa, ua), (pb, ub), (pc, uc)) = (line(a), line(b), line(c));
        meet(&pa, &ua, &pb, &ub).or_else(|| meet(&pb, &ub, &pc, &uc))
    }

    /// The three measures at `q`.
    pub fn kinds(&self, model: &Model, data: &mut Data, q: &[f64]) -> Option<SingularKinds> {
        fk(model, data, q);
        let f = &data.frames;
        let (w, _) = self.centre(f)?;
        let za = axis(&f[self.wrist[0]]);
        let zc = axis(&f[self.wrist[2]]);
        let s = f[self.shoulder].pos;
        let e = f[self.elbow].pos;
        let (es, ew) = (s - e, w - e);
        let elbow = if es.norm() > 1e-9 && ew.norm() > 1e-9 {
            es.cross(&ew).norm() / (es.norm() * ew.norm())
        } else {
            0.0
        };
        let (p1, z1) = (f[0].pos, axis(&f[0]));
        let off = (w - p1) - z1 * z1.dot(&(w - p1));
        let sw = (w - s).norm();
        let shoulder = if sw > 1e-9 {
            (off.norm() / sw).min(1.0)
        } else {
            0.0
        };
        Some(SingularKinds {
            wrist: za.cross(&zc).norm(),
            elbow,
            shoulder,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::{Robot, TipChoice};

    fn model(name: &str) -> Model {
        Robot::load(name, &TipChoice::Default).unwrap()
    }

    #[test]
    fn the_rm75_has_a_spherical_wrist_and_the_panda_has_not() {
        let rm = model("rm75");
        let w = SphericalWrist::detect(&rm).unwrap();
        assert_eq!(w.wrist, [4, 5, 6]);
        assert!(SphericalWrist::detect(&model("panda")).is_none());
        let mut data = Data::new(&rm);
        // Joint 6 at 0 aligns axes 5 and 7: a wrist singularity.
        let mut q = vec![0.3, 0.5, -0.2, 1.0, 0.4, 0.0, 0.1];
        let k = w.kinds(&rm, &mut data, &q).unwrap();
        assert!(k.wrist < 1e-9, "{k:?}");
        assert_eq!(k.nearest().0, "wrist");
        q[5] = 1.0;
        let k = w.kinds(&rm, &mut data, &q).unwrap();
        assert!((k.wrist - 1.0_f64.sin()).abs() < 1e-9, "{k:?}");
        // Joint 4 at 0 stretches the arm: an elbow singularity.
        let q = vec![0.3, 0.5, 0.0, 0.0, 0.4, 1.0, 0.1];
        let k = w.kinds(&rm, &mut data, &q).unwrap();
        assert!(k.elbow < 1e-6, "{k:?}");
        assert_eq!(k.nearest().0, "elbow");
    }

    #[test]
    fn the_singular_direction_is_the_one_the_tcp_cannot_move_in() {
        let rm = model("rm75");
        let mut data = Data::new(&rm);
        let q = vec![0.3, 0.5, -0.2, 1.0, 0.4, 0.7, 0.1];
        let d = singular_direction(&rm, &mut data, &q, 0.3);
        let n: f64 = d.iter().map(|x| x * x).sum();
        assert!((n - 1.0).abs() < 1e-9);
        // ‖J_sᵀ d‖ = σ_min.
        jacobian(&rm, &mut data, &q);
        let sigma = crate::robot::conditioning(&data, 0.3).sigma_min;
        let w = [1.0 / 0.3, 1.0 / 0.3, 1.0 / 0.3, 1.0, 1.0, 1.0];
        let jt_d: f64 = data
            .jac
            .iter()
            .map(|c| (0..6).map(|i| c[i] * w[i] * d[i]).sum::<f64>().powi(2))
            .sum::<f64>()
            .sqrt();
        assert!((jt_d - sigma).abs() < 1e-9, "{jt_d} vs {sigma}");
    }

    #[test]
    fn limit_and_step_culprits() {
        let rm = model("rm75");
        let mut q = vec![0.0; 7];
        q[3] = rm.joints[3].upper - 0.01;
        let c = limit_culprit(&rm, &q, 0.0).unwrap();
        assert_eq!((c.joint, c.upper, c.bound), (3, true, rm.joints[3].upper));
        let mut b = q.clone();
        b[1] += 0.4;
        b[2] -= 0.2;
        assert_eq!(step_culprit(&rm, &q, &b), (1, 0.4));
        q[3] = rm.joints[3].upper;
        assert_eq!(at_limits(&rm, &q, 1e-9), vec![3]);
    }
}
