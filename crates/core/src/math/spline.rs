//! The joint path between waypoints (docs/ARCHITECTURE.md, "Path model"): a C² cubic spline
//! through the waypoints in joint space over their time stamps, *clamped* (zero velocity at the
//! first and the last waypoint: a demonstration starts and ends at rest).
//!
//! At the video's timing it is the trajectory the gate's swept collision check follows;
//! retiming re-parametrises the same geometric path; exporters sample it. Per joint and segment
//! `i` (from `t_i` to `t_{i+1}`, `h = t_{i+1} − t_i`, `s = t − t_i`):
//! `q(s) = y_i + b s + c s² + d s³` with the second derivatives `M` of the standard clamped
//! spline system (tridiagonal, solved by the Thomas algorithm): `c = M_i / 2`,
//! `d = (M_{i+1} − M_i) / (6h)`, `b = (y_{i+1} − y_i)/h − h (2 M_i + M_{i+1}) / 6`.
//! Construction allocates once; evaluation does not.

/// A clamped cubic spline through `n` waypoints of `dof` joints.
#[derive(Clone, Debug, PartialEq)]
pub struct JointSpline {
    times: Vec<f64>,
    dof: usize,
    /// `[y, b, c, d]` per segment and joint (segment-major).
    coef: Vec<[f64; 4]>,
}

/// Why a spline cannot be built.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum SplineError {
    /// Times and waypoints differ in number, or a waypoint has another length.
    #[error("{0}")]
    Shape(String),
    /// Times are not strictly increasing and finite.
    #[error("times are not strictly increasing at index {0}")]
    Times(usize),
}

impl JointSpline {
    /// The spline through `waypoints[i]` at `times[i]`.
    pub fn new(times: &[f64], waypoints: &[Vec<f64>]) -> Result<Self, SplineError> {
        let n = times.len();
        if waypoints.len() != n || n == 0 {
            return Err(SplineError::Shape(format!(
                "{} times for {} waypoints",
                n,
                waypoints.len()
            )));
        }
        let dof = waypoints[0].len();
        if let Some(i) = waypoints.iter().position(|w| w.len() != dof) {
            return Err(SplineError::Shape(format!(
                "waypoint {i} has {} joints, waypoint 0 has {dof}",
                waypoints[i].len()
            )));
        }
        for i in 0..n {
            let bad = !times[i].is_finite() || (i > 0 && times[i] <= times[i - 1]);
            if bad {
                return Err(SplineError::Times(i));
            }
        }
        let segs = n.saturating_sub(1);
        let mut coef = vec![[0.0; 4]; segs.max(1) * dof];
        if segs == 0 {
            for (j, c) in coef.iter_mut().enumerate() {
                *c = [waypoints[0][j], 0.0, 0.0, 0.0];
            }
            return Ok(Self {
                times: times.to_vec(),
                dof,
                coef,
            });
        }
        let h: Vec<f64> = (0..segs).map(|i| times[i + 1] - times[i]).collect();
        // Row i: a_i M_{i-1} + b_i M_i + c_i M_{i+1} = r_i; the sub, main and super diagonals
        // are the same for every joint, and so are the Thomas algorithm's `c'` and pivots.
        let diagonals = |i: usize| -> (f64, f64, f64) {
            if i == 0 {
                (0.0, 2.0 * h[0], h[0])
            } else if i == segs {
                (h[segs - 1], 2.0 * h[segs - 1], 0.0)
            } else {
                (h[i - 1], 2.0 * (h[i - 1] + h[i]), h[i])
            }
        };
        let (mut cp, mut den) = (vec![0.0; n], vec![0.0; n]);
        let (_, b0, c0) = diagonals(0);
        cp[0] = c0 / b0;
        den[0] = b0;
        for i in 1..n {
            let (a, b, c) = diagonals(i);
            den[i] = b - a * cp[i - 1];
            cp[i] = c / den[i];
        }
        let (mut slope, mut dp, mut m) = (vec![0.0; segs], vec![0.0; n], vec![0.0; n]);
        // Joint j's waypoints, contiguous.
        let mut y = vec![0.0; n];
        for j in 0..dof {
            for (y, w) in y.iter_mut().zip(waypoints) {
                *y = w[j];
            }
            for ((s, w), hi) in slope.iter_mut().zip(y.windows(2)).zip(&h) {
                *s = (w[1] - w[0]) / hi;
            }
            // Forward sweep: r_0 = 6 s_0, r_i = 6 (s_i − s_{i−1}), r_segs = −6 s_{segs−1}, and
            // the sub-diagonal a_i = h_{i−1}.
            dp[0] = 6.0 * slope[0] / den[0];
            for i in 1..segs {
                dp[i] = (6.0 * (slope[i] - slope[i - 1]) - h[i - 1] * dp[i - 1]) / den[i];
            }
            dp[segs] = (-6.0 * slope[segs - 1] - h[segs - 1] * dp[segs - 1]) / den[segs];
            m[n - 1] = dp[n - 1];
            for i in (0..n - 1).rev() {
                m[i] = dp[i] - cp[i] * m[i + 1];
            }
            for (i, ((&hi, &si), w)) in h.iter().zip(&slope).zip(m.windows(2)).enumerate() {
                coef[i * dof + j] = [
                    y[i],
                    si - hi * (2.0 * w[0] + w[1]) / 6.0,
                    0.5 * w[0],
                    (w[1] - w[0]) / (6.0 * hi),
                ];
            }
        }
        Ok(Self {
            times: times.to_vec(),
            dof,
            coef,
        })
    }

    /// Joints.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Segments (waypoints − 1; 0 for a single waypoint).
    pub fn segments(&self) -> usize {
        self.times.len() - 1
    }

    /// Waypoint times.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// Duration of segment `seg`.
    pub fn duration(&self, seg: usize) -> f64 {
        self.times[seg + 1] - self.times[seg]
    }

    #[inline]
    fn c(&self, seg: usize, j: usize) -> &[f64; 4] {
        &self.coef[seg.min(self.segments().saturating_sub(1)) * self.dof + j]
    }

    /// The configuration at `s` seconds into segment `seg` (`0 ≤ s ≤ duration`), into `out`.
    #[inline]
    pub fn position(&self, seg: usize, s: f64, out: &mut [f64]) {
        for (j, o) in out.iter_mut().enumerate().take(self.dof) {
            let [y, b, c, d] = *self.c(seg, j);
            *o = y + s * (b + s * (c + s * d));
        }
    }

    /// Joint velocities at `s` into segment `seg`.
    #[inline]
    pub fn velocity(&self, seg: usize, s: f64, out: &mut [f64]) {
        for (j, o) in out.iter_mut().enumerate().take(self.dof) {
            let [_, b, c, d] = *self.c(seg, j);
            *o = b + s * (2.0 * c + 3.0 * s * d);
        }
    }

    /// Joint accelerations at `s` into segment `seg`.
    #[inline]
    pub fn acceleration(&self, seg: usize, s: f64, out: &mut [f64]) {
        for (j, o) in out.iter_mut().enumerate().take(self.dof) {
            let [_, _, c, d] = *self.c(seg, j);
            *o = 2.0 * c + 6.0 * s * d;
        }
    }

    /// Joint jerks in segment `seg` (constant over a cubic segment).
    #[inline]
    pub fn jerk(&self, seg: usize, out: &mut [f64]) {
        for (j, o) in out.iter_mut().enumerate().take(self.dof) {
            *o = 6.0 * self.c(seg, j)[3];
        }
    }

    /// The segment holding time `t` (clamped to the path's span) and the time into it.
    pub fn locate(&self, t: f64) -> (usize, f64) {
        let segs = self.segments();
        if segs == 0 {
            return (0, 0.0);
        }
        let t = t.clamp(self.times[0], self.times[segs]);
        let seg = match self.times.partition_point(|&x| x <= t) {
            0 => 0,
            k => (k - 1).min(segs - 1),
        };
        (seg, t - self.times[seg])
    }

    /// The configuration at time `t` (clamped to the path's span).
    pub fn at_time(&self, t: f64, out: &mut [f64]) {
        let (seg, s) = self.locate(t);
        self.position(seg, s, out);
    }

    /// The largest excursion `max |q_j(s) − q_j(s0)|` of joint `j` over `s ∈ [s0, s1]` in
    /// segment `seg`: exact (the cubic's values at `s1` and at its stationary points inside).
    #[inline]
    pub fn excursion(&self, seg: usize, j: usize, s0: f64, s1: f64) -> f64 {
        let [y, b, c, d] = *self.c(seg, j);
        let q = |s: f64| y + s * (b + s * (c + s * d));
        let q0 = q(s0);
        let mut best = (q(s1) - q0).abs();
        // q'(s) = b + 2c s + 3d s² = 0.
        let (qa, qb, qc) = (3.0 * d, 2.0 * c, b);
        let mut check = |s: f64| {
            if s > s0 && s < s1 {
                best = best.max((q(s) - q0).abs());
            }
        };
        if qa.abs() < 1e-300 {
            if qb.abs() > 1e-300 {
                check(-qc / qb);
            }
        } else {
            let disc = qb * qb - 4.0 * qa * qc;
            if disc >= 0.0 {
                let r = disc.sqrt();
                // Numerically stable roots.
                let sign = if qb >= 0.0 { 1.0 } else { -1.0 };
                let k = -0.5 * (qb + sign * r);
                if k != 0.0 {
                    check(k / qa);
                    check(qc / k);
                } else {
                    check(0.0);
                }
            }
        }
        best
    }
}

/// `joints` with each continuous joint (`continuous[j]`) unwrapped: every step taken as its
/// wrapped value in (−π, π], so a path through ±π stays continuous for the spline (IK reports
/// continuous joints wrapped into (−π, π]). Borrows `joints` when no joint is continuous.
pub fn unwrap_continuous<'a>(
    joints: &'a [Vec<f64>],
    continuous: &[bool],
) -> std::borrow::Cow<'a, [Vec<f64>]> {
    if !continuous.contains(&true) {
        return std::borrow::Cow::Borrowed(joints);
    }
    let mut out = joints.to_vec();
    for (j, _) in continuous.iter().enumerate().filter(|(_, c)| **c) {
        for k in 1..out.len() {
            let (Some(&a), Some(&b), Some(&prev)) =
                (joints[k - 1].get(j), joints[k].get(j), out[k - 1].get(j))
            else {
                continue;
            };
            out[k][j] = prev + crate::math::wrap_angle(b - a);
        }
    }
    std::borrow::Cow::Owned(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn path(times: &[f64], ys: &[f64]) -> JointSpline {
        let w: Vec<Vec<f64>> = ys.iter().map(|&y| vec![y, -2.0 * y]).collect();
        JointSpline::new(times, &w).unwrap()
    }

    #[test]
    fn interpolates_with_c2_continuity_and_rest_at_the_ends() {
        let times = [0.0, 0.1, 0.25, 0.3, 0.6, 0.61];
        let ys = [0.0, 0.4, -0.2, 0.1, 1.0, 0.9];
        let p = path(&times, &ys);
        let mut q = [0.0; 2];
        let (mut v, mut a) = ([0.0; 2], [0.0; 2]);
        for i in 0..ys.len() - 1 {
            p.position(i, 0.0, &mut q);
            assert!((q[0] - ys[i]).abs() < 1e-12 && (q[1] + 2.0 * ys[i]).abs() < 1e-12);
            p.position(i, p.duration(i), &mut q);
            assert!((q[0] - ys[i + 1]).abs() < 1e-12, "segment {i} end");
            if i + 1 < ys.len() - 1 {
                let (mut v1, mut a1) = ([0.0; 2], [0.0; 2]);
                p.velocity(i, p.duration(i), &mut v);
                p.velocity(i + 1, 0.0, &mut v1);
                p.acceleration(i, p.duration(i), &mut a);
                p.acceleration(i + 1, 0.0, &mut a1);
                assert!((v[0] - v1[0]).abs() < 1e-9, "C1 at knot {}", i + 1);
                assert!((a[0] - a1[0]).abs() < 1e-7, "C2 at knot {}", i + 1);
            }
        }
        p.velocity(0, 0.0, &mut v);
        assert!(v[0].abs() < 1e-12);
        p.velocity(4, p.duration(4), &mut v);
        assert!(v[0].abs() < 1e-9);
    }

    /// A cubic with zero end velocities is its own clamped spline, whatever the knots.
    #[test]
    fn reproduces_a_rest_to_rest_cubic() {
        let f = |t: f64| 0.7 * t * t * (3.0 - 2.0 * t);
        let times = [0.0, 0.13, 0.4, 0.41, 0.77, 1.0];
        let ys: Vec<f64> = times.iter().map(|&t| f(t)).collect();
        let p = path(&times, &ys);
        let mut q = [0.0; 2];
        for k in 0..=100 {
            let t = k as f64 / 100.0;
            p.at_time(t, &mut q);
            assert!((q[0] - f(t)).abs() < 1e-12, "t = {t}: {} vs {}", q[0], f(t));
        }
    }

    #[test]
    fn excursion_is_the_exact_maximum() {
        let p = path(&[0.0, 1.0, 2.0, 3.0], &[0.0, 1.0, -1.0, 0.5]);
        let mut q = [0.0; 2];
        for seg in 0..3 {
            for (s0, s1) in [(0.0, 1.0), (0.2, 0.7), (0.5, 0.51), (0.0, 0.3)] {
                p.position(seg, s0, &mut q);
                let q0 = q[0];
                let mut brute: f64 = 0.0;
                for k in 0..=20000 {
                    let s = s0 + (s1 - s0) * k as f64 / 20000.0;
                    p.position(seg, s, &mut q);
                    brute = brute.max((q[0] - q0).abs());
                }
                let e = p.excursion(seg, 0, s0, s1);
                assert!(
                    e >= brute - 1e-12 && e <= brute + 1e-6,
                    "{seg} {s0} {s1}: {e} vs {brute}"
                );
            }
        }
    }

    #[test]
    fn bad_shapes_and_times_are_errors() {
        assert!(JointSpline::new(&[0.0, 0.0], &[vec![0.0], vec![1.0]]).is_err());
        assert!(JointSpline::new(&[0.0], &[vec![0.0], vec![1.0]]).is_err());
        assert!(JointSpline::new(&[0.0, 1.0], &[vec![0.0], vec![1.0, 2.0]]).is_err());
        let one = JointSpline::new(&[0.0], &[vec![0.3]]).unwrap();
        let mut q = [0.0];
        one.at_time(5.0, &mut q);
        assert_eq!(q[0], 0.3);
    }
}
