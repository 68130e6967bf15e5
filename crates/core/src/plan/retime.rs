//! Time-optimal retiming along the unchanged joint path (TOPP-RA: H. Pham and Q.-C. Pham, "A
//! New Approach to Time-Optimal Path Parameterization Based on Reachability Analysis", IEEE
//! T-RO 34(3), 2018), then a smooth, jerk-limited time law (README "Dynamics and timing").
//!
//! **Path.** The path model's clamped cubic spline through the joint waypoints
//! ([`crate::math::spline::JointSpline`]), parametrised by the video's time `s`, so `ṡ = 1` is
//! the video's pace and `ṡ < 1` a slowdown. On a uniform grid `s_0 … s_N` (`timing.grid_points`
//! points), TOPP-RA's variables are `x = ṡ²` at the grid points and `u = s̈` on each interval,
//! `x_{i+1} = x_i + 2 Δ u_i`. Interval `i` keeps the constraints of both its ends (`(u_i,
//! x_i)` at `s_i`, `(u_i, x_i + 2Δu_i)` at `s_{i+1}`: toppra's first-order interpolation
//! discretisation, which at a point with `q' = 0` still bounds `u`):
//! - velocity `|q'_j| ṡ ≤ v_j`: `x ≤ (v_j / q'_j)²`;
//! - acceleration `|q'_j u + q''_j x| ≤ a_j`;
//! - torque `|A_j u + B_j x + C_j| ≤ τ_j` with, by RNEA, `C = τ(q, 0, 0)` (gravity),
//!   `A = τ(q, 0, q') − C` (`M q'`), `B = τ(q, q', q'') − C` (`M q'' + C(q, q') q'`).
//!
//! A backward pass computes the controllable sets `K_i` (the `x_i` from which the end, at rest,
//! is reachable) by exact two-variable linear programs; the greedy forward pass from rest takes
//! the largest `u_i` that stays in `K_{i+1}`. The duration is `Σ 2Δ / (√x_i + √x_{i+1})`,
//! except over an interval where the profile comes (nearly) to rest at both ends, a kink of
//! the path (a tracker's jitter) that the grid cannot resolve, where `2Δ / (√x_i + √x_{i+1})`
//! tends to infinity: there the interval is timed rest to rest, `2 √(Δ / u₀)` with `u₀` the
//! interval's largest `s̈` at rest, when that is shorter ([`interval_times`]).
//!
//! **LP.** At a grid point every row with `u` bounds `u` from below or above by a line in `x`
//! (`u ≥ α + β x` or `u ≤ α + β x`), so `x` is feasible where `L(x)`, the upper envelope of the
//! lower lines, lies below `U(x)`, the lower envelope of the upper ones: an interval whose ends
//! are crossings of a line of each, the tightest crossing over all pairs. `L − U` is convex and
//! piecewise linear, and a lower line minus an upper line lies below it everywhere, so any pair
//! active at a point outside the interval crosses between that point and the interval's end
//! (or beyond it, never short of it): [`feasible_x`] walks to each end by Newton's method on
//! `L − U`, one evaluation of the lines per step and a handful of steps, from `x`'s own bounds
//! (from infinity, the lines that dominate there), and ends at the crossing of the pair active
//! at the end, the tightest one. What that cannot settle (no `x` on one side, parallel active
//! lines, rounding that stalls the walk) is decided over every pair. The result equals the
//! pairwise LP's bit for bit on the random LPs of the unit test.
//!
//! **Smooth law.** TOPP-RA's `s̈` is piecewise constant, so its jerk is unbounded. The law the
//! robot receives ([`QuinticLaw`]) is, per grid interval and joint, the quintic that matches
//! TOPP-RA's position, velocity `q' ṡ` and acceleration `q' s̈ + q'' ṡ²` at both grid points
//! (`s̈` at a grid point: the mean of its two intervals'), at TOPP-RA's times scaled by the
//! smallest uniform factor `k ≥ 1` that keeps it within every limit (velocity, acceleration,
//! torque, and jerk with `timing.limit_jerk`): accelerations and jerks at their exact extrema
//! over every interval, velocities and torques at seven points of it with [`LIMIT_RESERVE`] of
//! the limit kept for what lies between them: a uniform time
//! scale divides velocities by `k`, accelerations by `k²` and jerks by `k³`, and torques are `C +
//! (τ − C)/k²`, so `k` is exact at the checked points.

use serde::{Deserialize, Serialize};

use super::stage::Quantity;
use crate::math::spline::JointSpline;
use crate::robot::dynamics::{BodyInertia, Payload, last_body, rnea_after_fk};
use crate::robot::fk;
use crate::robot::{Data, Model};

/// Per-joint limits (already multiplied by their factors; `None`: not limited).
#[derive(Clone, Copy, Debug)]
pub struct Limits<'a> {
    /// rad/s.
    pub velocity: &'a [Option<f64>],
    /// rad/s².
    pub acceleration: &'a [Option<f64>],
    /// rad/s³.
    pub jerk: &'a [Option<f64>],
    /// N·m (checked only with a `model` whose bodies have mass).
    pub effort: &'a [Option<f64>],
}

/// Where the video's pace needs the largest slowdown (a uniform slowdown of the path).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bottleneck {
    /// The limiting quantity.
    pub quantity: Quantity,
    /// The joint.
    pub joint: String,
    /// The waypoint nearest the grid point.
    pub frame: usize,
    /// The uniform slowdown that quantity alone needs there (≥ 1 when the video's pace
    /// violates it).
    pub slowdown: f64,
}

/// A retimed trajectory: the grid's video times `s` and their new times `t` (what exporters
/// sample through [`TimedPath`]), and the durations.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Retiming {
    /// The video's duration (s).
    pub video_duration_s: f64,
    /// TOPP-RA's time-optimal duration (piecewise-constant s̈; s).
    pub topp_duration_s: f64,
    /// The smooth law's duration (s): `scale` × TOPP-RA's.
    pub duration_s: f64,
    /// The uniform factor the smooth law needed over TOPP-RA's times (≥ 1).
    pub scale: f64,
    /// `duration_s / video_duration_s`.
    pub slowdown: f64,
    /// The constraint that limits the video's pace most.
    pub bottleneck: Option<Bottleneck>,
    /// Grid intervals timed rest to rest: where the law stops, a kink of the path the grid
    /// cannot resolve (module docs).
    pub rests: Vec<usize>,
    /// Grid points: video time (the path parameter), s.
    pub s: Vec<f64>,
    /// Grid points: the smooth law's time, s.
    pub t: Vec<f64>,
    /// Grid points: TOPP-RA's `x = ṡ²` (before `scale`).
    pub x: Vec<f64>,
}

/// Why no time law exists.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RetimeError {
    /// A constraint no speed satisfies (gravity alone beyond an effort limit).
    #[error("{0}")]
    Infeasible(String),
}

/// One constraint `lo ≤ a u + b x ≤ hi`.
#[derive(Clone, Copy, Debug)]
struct Row {
    a: f64,
    b: f64,
    lo: f64,
    hi: f64,
}

/// The constraints of one grid interval (first-order interpolation, module docs): its first
/// point's rows as they are, its far end's rows at `x + 2Δu` (`a + 2Δ b`), and `x`'s own
/// bound at the first point.
#[derive(Clone, Copy, Debug)]
struct Point<'a> {
    here: &'a [Row],
    next: &'a [Row],
    delta: f64,
    x_max: f64,
}

impl Point<'_> {
    /// Every row of the interval.
    #[inline]
    fn rows(&self) -> impl Iterator<Item = Row> + '_ {
        let d = self.delta;
        self.here
            .iter()
            .copied()
            .chain(self.next.iter().map(move |r| Row {
                a: r.a + 2.0 * d * r.b,
                ..*r
            }))
    }
}

/// Scratch lines `u = α + β x`: lower bounds, upper bounds.
type Lines = (Vec<(f64, f64)>, Vec<(f64, f64)>);

/// The interval of `x ≥ 0` for which some `u` satisfies every row of `p` and `lo ≤ x + 2Δu ≤
/// hi` (the step into the next controllable set), or `None`.
fn feasible_x(p: Point<'_>, next: (f64, f64), scratch: &mut Lines) -> Option<(f64, f64)> {
    let (xl, xu) = lines(p, next, scratch)?;
    let (lower, upper) = scratch;
    // Each end by Newton's method on the convex gap between the envelopes (module docs,
    // **LP**); what it cannot settle, every pair of lines does.
    match (
        interval_end(lower, upper, xl, xu, true),
        interval_end(lower, upper, xl, xu, false),
    ) {
        (Some(hi), Some(lo)) => (lo <= hi * (1.0 + 1e-12) + 1e-15).then_some((lo, hi.max(lo))),
        _ => pairwise(lower, upper, xl, xu),
    }
}

/// The rows of `p` and the step into `next` as lines bounding `u` from below and above (into
/// `scratch`), and the bounds on `x` of the rows without `u`; `None` when one of those holds
/// for no `x`.
fn lines(p: Point<'_>, next: (f64, f64), scratch: &mut Lines) -> Option<(f64, f64)> {
    let (mut xl, mut xu) = (0.0_f64, p.x_max);
    // u ≥ α + β x (lower) and u ≤ α + β x (upper).
    let (lower, upper) = scratch;
    lower.clear();
    upper.clear();
    let step = Row {
        a: 2.0 * p.delta,
        b: 1.0,
        lo: next.0,
        hi: next.1,
    };
    for r in p.rows().chain(std::iter::once(step)) {
        if r.a.abs() <= 1e-12 * (1.0 + r.b.abs()) {
            // lo ≤ b x ≤ hi.
            if r.b.abs() <= 1e-300 {
                if r.lo > 0.0 || r.hi < 0.0 {
                    return None;
                }
            } else if r.b > 0.0 {
                xl = xl.max(r.lo / r.b);
                xu = xu.min(r.hi / r.b);
            } else {
                xl = xl.max(r.hi / r.b);
                xu = xu.min(r.lo / r.b);
            }
            continue;
        }
        let (l, h) = if r.a > 0.0 {
            (r.lo, r.hi)
        } else {
            (r.hi, r.lo)
        };
        if l.is_finite() {
            lower.push((l / r.a, -r.b / r.a));
        }
        if h.is_finite() {
            upper.push((h / r.a, -r.b / r.a));
        }
    }
    Some((xl, xu))
}

/// The line of `lines` largest (`top`) or smallest at `x`, and its value there; on an exact
/// tie, the one of smaller slope when `smaller_slope`.
#[inline]
fn extreme_line(lines: &[(f64, f64)], x: f64, top: bool, smaller_slope: bool) -> (f64, usize) {
    let mut best = (
        if top {
            f64::NEG_INFINITY
        } else {
            f64::INFINITY
        },
        usize::MAX,
    );
    for (k, &(a, b)) in lines.iter().enumerate() {
        let v = a + b * x;
        let better = if top { v > best.0 } else { v < best.0 };
        if better || (v == best.0 && best.1 != usize::MAX && (b < lines[best.1].1) == smaller_slope)
        {
            best = (v, k);
        }
    }
    best
}

/// One end of the interval where `L(x) = max lower(x)` lies below `U(x) = min upper(x)` within
/// `[xl, xu]`: the upper end (`upper_end`) from `xu` leftwards, the lower end from `xl`
/// rightwards. `L − U` is convex and piecewise linear, so Newton's method on it from outside the
/// interval never passes the end (the crossing of any lower line with any upper line that
/// meets it from that side lies outside the interval, module docs) and reaches it in finitely
/// many steps, at the crossing of the two lines active there — the pair whose crossing is the
/// tightest, as over every pair. `None` when that cannot be settled here: no `x` at all on this
/// side, parallel lines, an unbounded end, or rounding that stalls the iteration.
fn interval_end(
    lower: &[(f64, f64)],
    upper: &[(f64, f64)],
    xl: f64,
    xu: f64,
    upper_end: bool,
) -> Option<f64> {
    let mut x = if upper_end { xu } else { xl };
    if x.is_nan() || xl > xu {
        return None;
    }
    if lower.is_empty() || upper.is_empty() {
        return Some(x);
    }
    let mut last = (usize::MAX, usize::MAX);
    if x == f64::INFINITY && upper_end {
        // From infinity: the lines that dominate there, the steepest lower line and the
        // flattest upper one (on equal slopes, the one that is higher, resp. lower).
        let steep = |a: &(f64, f64), b: &(f64, f64)| a.1.total_cmp(&b.1).then(a.0.total_cmp(&b.0));
        let li = (0..lower.len()).max_by(|&a, &b| steep(&lower[a], &lower[b]))?;
        let ui = (0..upper.len()).min_by(|&a, &b| steep(&upper[a], &upper[b]))?;
        let ((al, bl), (au, bu)) = (lower[li], upper[ui]);
        let (d, r) = (bl - bu, au - al);
        if d.abs() <= 1e-15 * (bl.abs() + bu.abs()).max(1e-300) {
            return None;
        }
        if d < 0.0 {
            // Every lower line rises slower than every upper one: no crossing bounds x above.
            return Some(x);
        }
        x = r / d;
        if !(x.is_finite() && x >= xl) {
            return None;
        }
        last = (li, ui);
    } else if !x.is_finite() {
        return None;
    }
    // Every step makes another pair active: at most one per pair (a safety bound).
    for _ in 0..=lower.len() * upper.len() {
        // The one-sided slopes towards the interval: from the right, the lower envelope's
        // smallest active slope and the upper envelope's largest.
        let (lv, li) = extreme_line(lower, x, true, upper_end);
        let (uv, ui) = extreme_line(upper, x, false, !upper_end);
        if lv <= uv || (li, ui) == last {
            // Feasible here, or the crossing of the active pair itself (rounding).
            return Some(x);
        }
        let ((al, bl), (au, bu)) = (lower[li], upper[ui]);
        let (d, r) = (bl - bu, au - al);
        if d.abs() <= 1e-15 * (bl.abs() + bu.abs()).max(1e-300) || (d > 0.0) != upper_end {
            return None;
        }
        let xn = r / d;
        let progress = if upper_end {
            xn < x && xn >= xl
        } else {
            xn > x && xn <= xu
        };
        if !progress {
            return None;
        }
        x = xn;
        last = (li, ui);
    }
    None
}

/// [`feasible_x`]'s interval from every pair of a lower and an upper line, within `[xl, xu]`.
fn pairwise(
    lower: &[(f64, f64)],
    upper: &[(f64, f64)],
    mut xl: f64,
    mut xu: f64,
) -> Option<(f64, f64)> {
    for &(al, bl) in lower {
        for &(au, bu) in upper {
            // al + bl x ≤ au + bu x.
            let (d, r) = (bl - bu, au - al);
            if d.abs() <= 1e-15 * (bl.abs() + bu.abs()).max(1e-300) {
                if r < -1e-12 * (al.abs() + au.abs()).max(1.0) {
                    return None;
                }
            } else if d > 0.0 {
                xu = xu.min(r / d);
            } else {
                xl = xl.max(r / d);
            }
        }
    }
    (xl <= xu * (1.0 + 1e-12) + 1e-15).then_some((xl, xu.max(xl)))
}

/// The largest `u` at `x` satisfying `p`'s rows and `x + 2Δu ≤ hi`.
fn max_u(p: Point<'_>, x: f64, hi: f64) -> f64 {
    let mut u_hi = (hi - x) / (2.0 * p.delta);
    let mut u_lo = f64::NEG_INFINITY;
    for r in p.rows() {
        if r.a.abs() <= 1e-12 * (1.0 + r.b.abs()) {
            continue;
        }
        let (l, h) = if r.a > 0.0 {
            (r.lo, r.hi)
        } else {
            (r.hi, r.lo)
        };
        let (bl, bh) = ((l - r.b * x) / r.a, (h - r.b * x) / r.a);
        if h.is_finite() {
            u_hi = u_hi.min(bh);
        }
        if l.is_finite() {
            u_lo = u_lo.max(bl);
        }
    }
    // Rounding can leave the interval a hair empty: the upper bound decides.
    u_hi.max(u_lo.min(u_hi))
}

/// Per-thread scratch of the torque rows.
struct Torques {
    c: Vec<f64>,
    a: Vec<f64>,
    b: Vec<f64>,
    zero: Vec<f64>,
}

impl Torques {
    fn new(n: usize) -> Self {
        Self {
            c: vec![0.0; n],
            a: vec![0.0; n],
            b: vec![0.0; n],
            zero: vec![0.0; n],
        }
    }

    /// `C`, `A`, `B` at `(q, q', q'')`.
    #[allow(clippy::too_many_arguments)]
    fn at(
        &mut self,
        model: &Model,
        data: &mut Data,
        q: &[f64],
        dq: &[f64],
        ddq: &[f64],
        last: &BodyInertia,
    ) {
        // One FK for the three (the same configuration).
        fk(model, data, q);
        rnea_after_fk(model, data, &self.zero, &self.zero, last, &mut self.c);
        rnea_after_fk(model, data, &self.zero, dq, last, &mut self.a);
        rnea_after_fk(model, data, dq, ddq, last, &mut self.b);
        for j in 0..q.len() {
            self.a[j] -= self.c[j];
            self.b[j] -= self.c[j];
        }
    }
}

/// The uniform slowdown `k` one torque needs: `|C + D/k²| ≤ τ`, or `None` when gravity alone
/// (`|C| > τ`) exceeds it.
fn torque_scale(c: f64, d: f64, tau: f64) -> Option<f64> {
    if c.abs() > tau {
        return None;
    }
    // |C| ≤ τ, so the room towards d's side is ≥ 0.
    let room = if d > 0.0 { tau - c } else { tau + c };
    Some(if d == 0.0 {
        0.0
    } else if room <= 0.0 {
        f64::INFINITY
    } else {
        (d.abs() / room).sqrt()
    })
}

/// The waypoint of `path` nearest the path parameter `s`.
fn nearest_frame(path: &JointSpline, s: f64) -> usize {
    let (seg, into) = path.locate(s);
    if into > 0.5 * path.duration(seg.min(path.segments().saturating_sub(1))) {
        seg + 1
    } else {
        seg
    }
}

/// TOPP-RA's result along a path (module docs), before the smooth law.
#[derive(Clone, Debug, PartialEq)]
pub struct Topp {
    /// The video's duration (s).
    pub video_duration_s: f64,
    /// Grid points: video time (the path parameter), s.
    pub s: Vec<f64>,
    /// Grid points: `x = ṡ²`.
    pub x: Vec<f64>,
    /// Grid points: TOPP-RA's time (piecewise-constant `s̈`), s.
    pub t: Vec<f64>,
    /// Grid intervals timed rest to rest ([`interval_times`]).
    pub rests: Vec<usize>,
    /// The constraint that limits the video's pace most.
    pub bottleneck: Option<Bottleneck>,
}

/// TOPP-RA along `path` under `limits` (torques with `payload` at the TCP), then the smooth law
/// (module docs). `grid_points` ≥ 2.
#[allow(clippy::too_many_arguments)]
pub fn retime(
    model: &Model,
    data: &mut Data,
    path: &JointSpline,
    limits: &Limits<'_>,
    payload: Option<&Payload>,
    torque: bool,
    grid_points: usize,
    limit_jerk: bool,
    allow_faster: bool,
) -> Result<Retiming, RetimeError> {
    let tp = topp_ra(
        model,
        data,
        path,
        limits,
        payload,
        torque,
        grid_points,
        limit_jerk,
        allow_faster,
    )?;
    let n = tp.s.len();
    let topp = tp.t[n - 1];
    let law = QuinticLaw::from_topp(path, &tp.s, &tp.t, &tp.x, 1.0);
    let scale = smooth_scale(model, data, &law, limits, payload, torque, limit_jerk)?;
    let t: Vec<f64> = tp.t.iter().map(|v| v * scale).collect();
    let duration = t[n - 1];
    Ok(Retiming {
        video_duration_s: tp.video_duration_s,
        topp_duration_s: topp,
        duration_s: duration,
        scale,
        slowdown: duration / tp.video_duration_s,
        bottleneck: tp.bottleneck,
        rests: tp.rests,
        s: tp.s,
        t,
        x: tp.x,
    })
}

/// TOPP-RA alone (module docs): the constraints at every grid point, the backward pass over the
/// controllable sets and the greedy forward pass, then the grid's times. [`retime`] is this
/// followed by the smooth law.
#[allow(clippy::too_many_arguments)]
pub fn topp_ra(
    model: &Model,
    data: &mut Data,
    path: &JointSpline,
    limits: &Limits<'_>,
    payload: Option<&Payload>,
    torque: bool,
    grid_points: usize,
    limit_jerk: bool,
    allow_faster: bool,
) -> Result<Topp, RetimeError> {
    let dof = model.dof();
    let times = path.times();
    let (s0, s1) = (times[0], times[times.len() - 1]);
    let video = s1 - s0;
    let n = grid_points.max(2);
    let delta = video / (n - 1) as f64;
    let grid: Vec<f64> = (0..n)
        .map(|i| {
            if i + 1 == n {
                s1
            } else {
                s0 + delta * i as f64
            }
        })
        .collect();
    let (mut q, mut dq, mut ddq) = (vec![0.0; dof], vec![0.0; dof], vec![0.0; dof]);
    let mut jk = vec![0.0; dof];
    let mut tq = Torques::new(dof);
    let last = last_body(model, payload);
    // Every grid point's rows, flat (the same number at every point), and `x`'s bound there.
    let mut rows: Vec<Row> = Vec::new();
    let mut x_max = vec![0.0; n];
    let mut bottleneck: Option<Bottleneck> = None;
    let mut note = |quantity: Quantity, j: usize, s: f64, k: f64| {
        if bottleneck.as_ref().is_none_or(|b| k > b.slowdown) {
            bottleneck = Some(Bottleneck {
                quantity,
                joint: model.joints[j].name.clone(),
                frame: nearest_frame(path, s),
                slowdown: k,
            });
        }
    };
    for (i, &s) in grid.iter().enumerate() {
        let (seg, into) = path.locate(s);
        path.position(seg, into, &mut q);
        path.velocity(seg, into, &mut dq);
        path.acceleration(seg, into, &mut ddq);
        // ṡ ≤ 1: never faster than the video (unless `timing.allow_faster`).
        let xm = &mut x_max[i];
        *xm = if allow_faster { f64::INFINITY } else { 1.0 };
        for j in 0..dof {
            if let Some(v) = limits.velocity[j]
                && dq[j].abs() > 0.0
            {
                *xm = xm.min((v / dq[j]).powi(2));
                note(Quantity::Velocity, j, s, dq[j].abs() / v);
            }
            if let Some(a) = limits.acceleration[j] {
                rows.push(Row {
                    a: dq[j],
                    b: ddq[j],
                    lo: -a,
                    hi: a,
                });
                note(Quantity::Acceleration, j, s, (ddq[j].abs() / a).sqrt());
            }
        }
        if torque {
            tq.at(model, data, &q, &dq, &ddq, &last);
            for j in 0..dof {
                let Some(t) = limits.effort[j] else { continue };
                if tq.c[j].abs() > t {
                    return Err(RetimeError::Infeasible(format!(
                        "gravity alone needs {:.2} N·m at {} near frame {}, beyond its limit {t:.2}: no timing passes",
                        tq.c[j].abs(),
                        model.joints[j].name,
                        nearest_frame(path, s)
                    )));
                }
                rows.push(Row {
                    a: tq.a[j],
                    b: tq.b[j],
                    lo: -t - tq.c[j],
                    hi: t - tq.c[j],
                });
                if let Some(k) = torque_scale(tq.c[j], tq.b[j], t) {
                    note(Quantity::Effort, j, s, k);
                }
            }
        }
        if limit_jerk {
            path.jerk(seg, &mut jk);
            for (j, (x, l)) in jk.iter().zip(limits.jerk).enumerate() {
                if let Some(l) = l {
                    note(Quantity::Jerk, j, s, (x.abs() / l).cbrt());
                }
            }
        }
    }
    // First-order interpolation (toppra's default discretisation): interval i also keeps point
    // i + 1's constraints at x_{i+1} = x_i + 2Δu_i, so a point where q' = 0 (the path's ends)
    // cannot leave u unbounded over the interval.
    let m = rows.len() / n;
    let interval = |i: usize| Point {
        here: &rows[i * m..(i + 1) * m],
        next: &rows[(i + 1) * m..(i + 2) * m],
        delta,
        x_max: x_max[i],
    };
    // Backward: controllable sets, the end at rest.
    let mut k_sets = vec![(0.0, 0.0); n];
    let mut scratch = (Vec::with_capacity(2 * m + 1), Vec::with_capacity(2 * m + 1));
    for i in (0..n - 1).rev() {
        k_sets[i] = feasible_x(interval(i), k_sets[i + 1], &mut scratch).ok_or_else(|| {
            RetimeError::Infeasible(format!(
                "no speed near frame {} reaches the end within the limits",
                nearest_frame(path, grid[i])
            ))
        })?;
    }
    if k_sets[0].0 > 1e-12 * (1.0 + k_sets[0].1) {
        return Err(RetimeError::Infeasible(
            "the path cannot start from rest within the limits".into(),
        ));
    }
    // Forward: greedy from rest.
    let mut x = vec![0.0; n];
    for i in 0..n - 1 {
        let u = max_u(interval(i), x[i], k_sets[i + 1].1);
        x[i + 1] = (x[i] + 2.0 * delta * u).clamp(k_sets[i + 1].0.max(0.0), k_sets[i + 1].1);
    }
    let (t, rests) = interval_times(path, &grid, interval, &x)?;
    Ok(Topp {
        video_duration_s: video,
        s: grid,
        x,
        t,
        rests,
        bottleneck,
    })
}

/// The law's time at every grid point from the profile `x` (module docs): per interval `2Δ /
/// (√x_i + √x_{i+1})` (constant s̈), or, where the law comes to rest at both ends (both `x`
/// at most [`REST_FRACTION`] of `u₀ Δ`, the speed² a rest-to-rest move over the interval
/// reaches) — a kink of the path, such as a tracker's jitter, that the grid cannot resolve —
/// the rest-to-rest time `2 √(Δ / u₀)` under the interval's largest `s̈` at rest. Also returns
/// those intervals.
fn interval_times<'a>(
    path: &JointSpline,
    grid: &[f64],
    interval: impl Fn(usize) -> Point<'a>,
    x: &[f64],
) -> Result<(Vec<f64>, Vec<usize>), RetimeError> {
    let n = x.len();
    let mut t = vec![0.0; n];
    let mut rests = Vec::new();
    for i in 0..n - 1 {
        let p = interval(i);
        let delta = p.delta;
        let den = x[i].sqrt() + x[i + 1].sqrt();
        let cruise = if den > 0.0 {
            2.0 * delta / den
        } else {
            f64::INFINITY
        };
        let u0 = max_u(p, 0.0, f64::INFINITY);
        let rest = if u0 > 0.0 && u0.is_finite() && x[i].max(x[i + 1]) <= REST_FRACTION * u0 * delta
        {
            2.0 * (delta / u0).sqrt()
        } else {
            f64::INFINITY
        };
        if rest < cruise {
            rests.push(i);
        }
        let dt = cruise.min(rest);
        if !dt.is_finite() {
            return Err(RetimeError::Infeasible(format!(
                "the path stops near frame {}: a limit allows no motion there",
                nearest_frame(path, grid[i])
            )));
        }
        t[i + 1] = t[i] + dt;
    }
    Ok((t, rests))
}

/// Below this fraction of a rest-to-rest move's speed² (`u₀ Δ`) at both ends, an interval is a
/// stop ([`interval_times`]): its constant-s̈ time would be over 15× the rest-to-rest time.
pub const REST_FRACTION: f64 = 1e-3;

/// A C² time law: per segment and joint a quintic matching position, velocity and acceleration
/// at both knots (jerk bounded and continuous within a segment).
#[derive(Clone, Debug, PartialEq)]
pub struct QuinticLaw {
    times: Vec<f64>,
    dof: usize,
    /// `[c0 … c5]` per segment and joint (segment-major).
    coef: Vec<[f64; 6]>,
}

impl QuinticLaw {
    /// Through the path at the grid `s` at times `t`, with TOPP-RA's `x = ṡ²` (the law's
    /// times scaled by `scale`: velocities / scale, accelerations / scale²). At a knot the
    /// acceleration uses the mean of the two intervals' `s̈`.
    pub fn from_topp(path: &JointSpline, s: &[f64], t: &[f64], x: &[f64], scale: f64) -> Self {
        let (n, dof) = (s.len(), path.dof());
        let u = |i: usize| (x[i + 1] - x[i]) / (2.0 * (s[i + 1] - s[i]));
        let (mut q, mut d1, mut d2) = (vec![0.0; dof], vec![0.0; dof], vec![0.0; dof]);
        let mut knots = Vec::with_capacity(n);
        for i in 0..n {
            let (seg, into) = path.locate(s[i]);
            path.position(seg, into, &mut q);
            path.velocity(seg, into, &mut d1);
            path.acceleration(seg, into, &mut d2);
            let ui = match i {
                0 => u(0),
                i if i + 1 == n => u(n - 2),
                i => 0.5 * (u(i - 1) + u(i)),
            };
            let sd = x[i].max(0.0).sqrt();
            let row: Vec<[f64; 3]> = (0..dof)
                .map(|j| {
                    [
                        q[j],
                        d1[j] * sd / scale,
                        (d1[j] * ui + d2[j] * x[i]) / (scale * scale),
                    ]
                })
                .collect();
            knots.push(row);
        }
        let times: Vec<f64> = t.iter().map(|v| v * scale).collect();
        let mut coef = Vec::with_capacity((n - 1) * dof);
        for i in 0..n - 1 {
            let h = times[i + 1] - times[i];
            for (&[p0, v0, a0], &[p1, v1, a1]) in knots[i].iter().zip(&knots[i + 1]) {
                let (h2, h3) = (h * h, h * h * h);
                coef.push([
                    p0,
                    v0,
                    0.5 * a0,
                    (20.0 * (p1 - p0) - (8.0 * v1 + 12.0 * v0) * h - (3.0 * a0 - a1) * h2)
                        / (2.0 * h3),
                    (30.0 * (p0 - p1) + (14.0 * v1 + 16.0 * v0) * h + (3.0 * a0 - 2.0 * a1) * h2)
                        / (2.0 * h3 * h),
                    (12.0 * (p1 - p0) - 6.0 * (v1 + v0) * h - (a0 - a1) * h2) / (2.0 * h3 * h2),
                ]);
            }
        }
        Self { times, dof, coef }
    }

    /// Segments.
    pub fn segments(&self) -> usize {
        self.times.len() - 1
    }

    /// Duration of segment `seg`.
    pub fn duration(&self, seg: usize) -> f64 {
        self.times[seg + 1] - self.times[seg]
    }

    /// Knot times.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// The segment holding `t` (clamped) and the time into it.
    pub fn locate(&self, t: f64) -> (usize, f64) {
        let segs = self.segments();
        let t = t.clamp(self.times[0], self.times[segs]);
        let seg = match self.times.partition_point(|&x| x <= t) {
            0 => 0,
            k => (k - 1).min(segs - 1),
        };
        (seg, t - self.times[seg])
    }

    /// The largest `|acceleration|` and `|jerk|` of joint `k` over segment `seg`: exact (the
    /// acceleration is a cubic, extreme at its ends or where the quadratic jerk vanishes; the
    /// jerk at its ends or its vertex).
    pub fn extremes(&self, seg: usize, k: usize) -> (f64, f64) {
        let h = self.duration(seg);
        let [_, _, c2, c3, c4, c5] = self.coef[seg * self.dof + k];
        let acc = |s: f64| 2.0 * c2 + s * (6.0 * c3 + s * (12.0 * c4 + s * 20.0 * c5));
        let jerk = |s: f64| 6.0 * c3 + s * (24.0 * c4 + s * 60.0 * c5);
        let (mut am, mut jm) = (
            acc(0.0).abs().max(acc(h).abs()),
            jerk(0.0).abs().max(jerk(h).abs()),
        );
        // Jerk roots: 60 c5 s² + 24 c4 s + 6 c3 = 0.
        let (qa, qb, qc) = (60.0 * c5, 24.0 * c4, 6.0 * c3);
        let mut roots = [f64::NAN; 2];
        if qa.abs() * h > 1e-12 * (qb.abs() + qc.abs() / h.max(1e-300)) {
            let disc = qb * qb - 4.0 * qa * qc;
            if disc >= 0.0 {
                // The cancellation-free form: q = −(b + sign(b)√disc)/2, roots q/a and c/q.
                let q = -0.5 * (qb + qb.signum() * disc.sqrt());
                roots = [q / qa, if q != 0.0 { qc / q } else { f64::NAN }];
            }
            let v = -qb / (2.0 * qa);
            if v > 0.0 && v < h {
                jm = jm.max(jerk(v).abs());
            }
        } else if qb.abs() > 1e-300 {
            roots[0] = -qc / qb;
        }
        for r in roots {
            if r > 0.0 && r < h {
                am = am.max(acc(r).abs());
            }
        }
        (am, jm)
    }

    /// Position, velocity, acceleration and jerk at `s` into `seg`.
    pub fn eval(
        &self,
        seg: usize,
        s: f64,
        q: &mut [f64],
        v: &mut [f64],
        a: &mut [f64],
        j: &mut [f64],
    ) {
        for k in 0..self.dof {
            let [c0, c1, c2, c3, c4, c5] = self.coef[seg * self.dof + k];
            q[k] = c0 + s * (c1 + s * (c2 + s * (c3 + s * (c4 + s * c5))));
            v[k] = c1 + s * (2.0 * c2 + s * (3.0 * c3 + s * (4.0 * c4 + s * 5.0 * c5)));
            a[k] = 2.0 * c2 + s * (6.0 * c3 + s * (12.0 * c4 + s * 20.0 * c5));
            j[k] = 6.0 * c3 + s * (24.0 * c4 + s * 60.0 * c5);
        }
    }
}

/// Samples per law segment at which [`smooth_scale`] checks the limits.
const CHECKS_PER_SEGMENT: usize = 6;

/// The smooth law keeps this fraction of every limit in reserve at its checked points, for
/// what lies between them (a quintic's extrema between samples).
pub const LIMIT_RESERVE: f64 = 2e-3;

/// The smallest uniform time scale `k ≥ 1` that keeps `law` within `limits` at
/// [`CHECKS_PER_SEGMENT`] + 1 points of every segment (ends included).
fn smooth_scale(
    model: &Model,
    data: &mut Data,
    law: &QuinticLaw,
    limits: &Limits<'_>,
    payload: Option<&Payload>,
    torque: bool,
    limit_jerk: bool,
) -> Result<f64, RetimeError> {
    let dof = model.dof();
    let (mut q, mut v, mut a, mut jk) = (
        vec![0.0; dof],
        vec![0.0; dof],
        vec![0.0; dof],
        vec![0.0; dof],
    );
    let mut tau = vec![0.0; dof];
    let mut g = vec![0.0; dof];
    let last = last_body(model, payload);
    let zero = vec![0.0; dof];
    let mut k: f64 = 1.0;
    let keep = 1.0 - LIMIT_RESERVE;
    // `f64::max` ignores a NaN: any non-finite sample of the law makes it no law.
    let mut nan = false;
    for seg in 0..law.segments() {
        let h = law.duration(seg);
        for j in 0..dof {
            let (am, jm) = law.extremes(seg, j);
            if let Some(l) = limits.acceleration[j] {
                k = k.max((am / l).sqrt());
            }
            if limit_jerk && let Some(l) = limits.jerk[j] {
                k = k.max((jm / l).cbrt());
            }
        }
        for c in 0..=CHECKS_PER_SEGMENT {
            let s = h * c as f64 / CHECKS_PER_SEGMENT as f64;
            law.eval(seg, s, &mut q, &mut v, &mut a, &mut jk);
            nan |= v.iter().chain(&a).any(|x| !x.is_finite());
            for (vj, l) in v.iter().zip(limits.velocity) {
                if let Some(l) = l {
                    k = k.max(vj.abs() / (l * keep));
                }
            }
            if torque {
                fk(model, data, &q);
                rnea_after_fk(model, data, &zero, &zero, &last, &mut g);
                rnea_after_fk(model, data, &v, &a, &last, &mut tau);
                for j in 0..dof {
                    let Some(l) = limits.effort[j] else { continue };
                    // The reserve applies to what the time scale can change; gravity alone was
                    // checked against the full limit by TOPP-RA's rows.
                    let ks = torque_scale(g[j], tau[j] - g[j], (l * keep).max(g[j].abs()))
                        .ok_or_else(|| {
                            RetimeError::Infeasible(format!(
                                "gravity alone exceeds the effort limit of {}",
                                model.joints[j].name
                            ))
                        })?;
                    k = k.max(ks);
                }
            }
        }
    }
    if !k.is_finite() || nan {
        return Err(RetimeError::Infeasible(
            "no uniform slowdown keeps the time law within the limits".into(),
        ));
    }
    // A hair above, so that rounding never leaves a sample a ulp past a limit.
    Ok(k * (1.0 + 1e-9))
}

/// A timed trajectory to sample (what exporters and the execution model read): the video's
/// timing (the path spline itself) or a retimed law rebuilt from the trace's joints, times and
/// [`Retiming`].
#[derive(Clone, Debug)]
pub enum TimedPath {
    /// The path at the video's time stamps.
    Video(JointSpline),
    /// The retimed law.
    Retimed(QuinticLaw),
}

impl TimedPath {
    /// The retimed law of `r` along the path through `joints` at the video's `times`
    /// (continuous joints, `continuous[j]`, unwrapped: [`crate::math::spline::unwrap_continuous`]);
    /// `None` when `r` is not a law (grids of different lengths, fewer than two points, a
    /// scale that is not finite and ≥ 1).
    pub fn new(
        times: &[f64],
        joints: &[Vec<f64>],
        continuous: &[bool],
        r: &Retiming,
    ) -> Option<Self> {
        let n = r.s.len();
        if n < 2 || r.t.len() != n || r.x.len() != n || !(r.scale.is_finite() && r.scale >= 1.0) {
            return None;
        }
        let joints = crate::math::spline::unwrap_continuous(joints, continuous);
        let path = JointSpline::new(times, &joints).ok()?;
        let t0: Vec<f64> = r.t.iter().map(|t| t / r.scale).collect();
        Some(Self::Retimed(QuinticLaw::from_topp(
            &path, &r.s, &t0, &r.x, r.scale,
        )))
    }

    /// The video's own timing (continuous joints unwrapped, as [`Self::new`]).
    pub fn video(times: &[f64], joints: &[Vec<f64>], continuous: &[bool]) -> Option<Self> {
        let joints = crate::math::spline::unwrap_continuous(joints, continuous);
        JointSpline::new(times, &joints).ok().map(Self::Video)
    }

    fn span(&self) -> (f64, f64) {
        let t = match self {
            Self::Video(s) => s.times(),
            Self::Retimed(l) => l.times(),
        };
        (t[0], t[t.len() - 1])
    }

    /// Whether this is a retimed law (not the video's timing).
    pub fn is_retimed(&self) -> bool {
        matches!(self, Self::Retimed(_))
    }

    /// The knots' times from the start (s): the waypoints' for the video's timing, the grid
    /// points' for a retimed law. Between two knots the video's timing is one cubic and a
    /// retimed law one quintic per joint, so the positions, velocities and accelerations at the
    /// knots determine the law exactly (what a quintic-interpolating controller rebuilds).
    pub fn knot_times(&self) -> Vec<f64> {
        let t = match self {
            Self::Video(s) => s.times(),
            Self::Retimed(l) => l.times(),
        };
        t.iter().map(|x| x - t[0]).collect()
    }

    /// Duration (s).
    pub fn duration(&self) -> f64 {
        let (a, b) = self.span();
        b - a
    }

    /// Position, velocity and acceleration at `t` seconds from the start (clamped).
    pub fn sample(&self, t: f64, q: &mut [f64], v: &mut [f64], a: &mut [f64]) {
        let t = t + self.span().0;
        match self {
            Self::Video(sp) => {
                let (seg, s) = sp.locate(t);
                sp.position(seg, s, q);
                sp.velocity(seg, s, v);
                sp.acceleration(seg, s, a);
            }
            Self::Retimed(l) => {
                let (seg, s) = l.locate(t);
                let mut stack = [0.0; 16];
                let mut heap = Vec::new();
                let j: &mut [f64] = if q.len() <= stack.len() {
                    &mut stack[..q.len()]
                } else {
                    heap.resize(q.len(), 0.0);
                    &mut heap
                };
                l.eval(seg, s, q, v, a, j);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::{Robot, TipChoice};

    /// [`feasible_x`] over every pair of lines (the LP as it was).
    fn feasible_x_pairwise(p: Point<'_>, next: (f64, f64)) -> Option<(f64, f64)> {
        let mut scratch = (Vec::new(), Vec::new());
        let (xl, xu) = lines(p, next, &mut scratch)?;
        pairwise(&scratch.0, &scratch.1, xl, xu)
    }

    /// Newton's method (with its pairwise fallback) gives the same interval, bit for bit, as
    /// every pair, and settles nearly every feasible LP without the fallback: random two-sided rows shaped like TOPP-RA's (acceleration
    /// and torque rows of a 7-joint arm at a grid point and the next one), near-parallel and
    /// exactly parallel lines, rows without `u`, and steps into next sets of every size, the
    /// infeasible ones included.
    #[test]
    fn newtons_lp_equals_the_pairwise_lp() {
        let mut s = 7_u64;
        let mut rnd = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let (mut some, mut none, mut newton) = (0, 0, 0);
        let mut scratch = (Vec::new(), Vec::new());
        for case in 0..20_000 {
            let rows: Vec<Row> = (0..28)
                .map(|k| {
                    let mut a = rnd() * 3.0;
                    let b = rnd() * 10.0;
                    if case % 7 == 0 && k % 5 == 0 {
                        a = 0.0;
                    }
                    if case % 11 == 0 && k > 0 && k % 3 == 0 {
                        // Nearly the slope of the row before.
                        a = 1.0 + 1e-13 * rnd();
                    }
                    let w = 1.0 + 20.0 * rnd().abs();
                    let c = rnd() * 5.0;
                    Row {
                        a,
                        b,
                        lo: c - w,
                        hi: c + w,
                    }
                })
                .collect();
            let lo = rnd().abs() * 2.0;
            let next = (lo, lo + rnd().abs() * 3.0);
            let p = Point {
                here: &rows[..14],
                next: &rows[14..],
                delta: 0.001 + rnd().abs() * 0.05,
                x_max: if case % 3 == 0 { f64::INFINITY } else { 1.0 },
            };
            let ours = feasible_x(p, next, &mut scratch);
            let reference = feasible_x_pairwise(p, next);
            if let Some((xl, xu)) = lines(p, next, &mut scratch) {
                let (lower, upper) = &scratch;
                let ends = [true, false].map(|e| interval_end(lower, upper, xl, xu, e));
                if ends.iter().all(Option::is_some) {
                    newton += 1;
                }
            }
            assert_eq!(
                ours.map(|(a, b)| (a.to_bits(), b.to_bits())),
                reference.map(|(a, b)| (a.to_bits(), b.to_bits())),
                "case {case}: {ours:?} vs {reference:?}"
            );
            if ours.is_some() {
                some += 1;
            } else {
                none += 1;
            }
        }
        // Newton settles every feasible LP but a few (and no infeasible one: pairs decide those).
        assert!(
            some > 1000 && none > 1000 && newton > some * 9 / 10,
            "{some} feasible, {none} infeasible, {newton} settled by Newton's method"
        );
        println!("{some} feasible, {none} infeasible, {newton} settled by Newton's method");
    }

    /// One joint moving 1 rad rest to rest under velocity and acceleration limits: at least the
    /// bang-coast-bang time of 1 rad, within a few per cent of it (the path is a smooth step, so
    /// the law cannot coast at the limit everywhere), and the smooth law within the limits at
    /// dense samples; a path whose clamped ends bend sharply (linear waypoints) still gets a law
    /// within the limits.
    #[test]
    fn a_rest_to_rest_move_is_near_the_trapezoid_and_within_the_limits() {
        let m = Robot::load("panda", &TipChoice::Default).unwrap();
        let mut data = Data::new(&m);
        let n = 41;
        let times: Vec<f64> = (0..n).map(|k| k as f64 * 0.05).collect();
        let ramp = |t: f64| {
            // Accelerate over the first 10 %, coast, decelerate over the last 10 % (of 2 s).
            let (ta, v) = (0.2, 1.0 / 1.8);
            if t < ta {
                0.5 * v / ta * t * t
            } else if t < 2.0 - ta {
                0.5 * v * ta + v * (t - ta)
            } else {
                1.0 - 0.5 * v / ta * (2.0 - t) * (2.0 - t)
            }
        };
        let joints: Vec<Vec<f64>> = times
            .iter()
            .map(|&t| {
                let mut q = vec![0.0; 7];
                q[0] = ramp(t);
                q[3] = -1.5;
                q
            })
            .collect();
        let path = JointSpline::new(&times, &joints).unwrap();
        let v = vec![Some(0.5); 7];
        let a = vec![Some(2.0); 7];
        let none = vec![None; 7];
        let lim = Limits {
            velocity: &v,
            acceleration: &a,
            jerk: &none,
            effort: &none,
        };
        let r = retime(&m, &mut data, &path, &lim, None, false, 400, false, false).unwrap();
        let ideal = 1.0 / 0.5 + 0.5 / 2.0;
        assert!(
            r.topp_duration_s >= ideal * (1.0 - 1e-3) && r.topp_duration_s < ideal * 1.03,
            "{} vs {ideal}",
            r.topp_duration_s
        );
        assert!(r.scale >= 1.0 && r.scale < 1.05, "{}", r.scale);
        // At the video's pace the ramp accelerates at 2.78 rad/s² (> 2: 1.18× slower; the
        // spline through its samples a little more, where the ramp's acceleration jumps) and
        // coasts at 0.556 rad/s (> 0.5: 1.11×).
        let b = r.bottleneck.as_ref().unwrap();
        assert_eq!(b.quantity, Quantity::Acceleration);
        let ramp_alone = (1.0 / 1.8 / 0.2 / 2.0_f64).sqrt();
        assert!(
            b.slowdown >= ramp_alone && b.slowdown < 1.1 * ramp_alone,
            "{b:?}"
        );
        let within = |times: &[f64], joints: &[Vec<f64>], r: &Retiming| {
            let tp = TimedPath::new(times, joints, &[false; 7], r).unwrap();
            let (mut q, mut vv, mut aa) = (vec![0.0; 7], vec![0.0; 7], vec![0.0; 7]);
            let mut t = 0.0;
            while t <= tp.duration() {
                tp.sample(t, &mut q, &mut vv, &mut aa);
                assert!(vv[0].abs() <= 0.5 * (1.0 + 1e-6), "{t}: {}", vv[0]);
                assert!(
                    aa[0].abs() <= 2.0 * (1.0 + 1e-6),
                    "{t}: {} (scale {}, duration {})",
                    aa[0],
                    r.scale,
                    r.duration_s
                );
                t += 0.0005;
            }
        };
        within(&times, &joints, &r);
        let linear: Vec<Vec<f64>> = joints
            .iter()
            .zip(&times)
            .map(|(q, t)| {
                let mut q = q.clone();
                q[0] = t / 2.0;
                q
            })
            .collect();
        let path = JointSpline::new(&times, &linear).unwrap();
        let r = retime(&m, &mut data, &path, &lim, None, false, 400, false, false).unwrap();
        within(&times, &linear, &r);
    }

    /// With a velocity limit alone the fastest law moves at the limit everywhere: the duration
    /// tends to the path's length over the limit (a rest-to-rest cubic, which the spline
    /// reproduces exactly).
    #[test]
    fn velocity_alone_moves_at_the_limit() {
        let m = Robot::load("panda", &TipChoice::Default).unwrap();
        let mut data = Data::new(&m);
        let times: Vec<f64> = (0..21).map(|k| k as f64 * 0.05).collect();
        let joints: Vec<Vec<f64>> = times
            .iter()
            .map(|&t| {
                let mut q = vec![0.0; 7];
                q[1] = 0.8 * (3.0 * t * t - 2.0 * t * t * t);
                q[3] = -1.5;
                q
            })
            .collect();
        let path = JointSpline::new(&times, &joints).unwrap();
        let v = vec![Some(0.4); 7];
        let none = vec![None; 7];
        let lim = Limits {
            velocity: &v,
            acceleration: &none,
            jerk: &none,
            effort: &none,
        };
        let r = retime(&m, &mut data, &path, &lim, None, false, 2000, false, true).unwrap();
        let ideal = 0.8 / 0.4;
        assert!(
            (r.topp_duration_s - ideal).abs() / ideal < 0.005,
            "{} vs {ideal}",
            r.topp_duration_s
        );
        assert!((r.slowdown - r.duration_s / 1.0).abs() < 1e-12);
        // Without `allow_faster` the law never outpaces the video (which starts and ends slower
        // than the limit), so it takes longer than the unconstrained optimum.
        let slow = retime(&m, &mut data, &path, &lim, None, false, 2000, false, false).unwrap();
        assert!(slow.x.iter().all(|&x| x <= 1.0), "{:?}", slow.x);
        assert!(slow.topp_duration_s > r.topp_duration_s * 1.01);
        assert!(slow.slowdown >= 1.0);
    }

    #[test]
    fn gravity_beyond_the_effort_limit_is_infeasible() {
        let m = Robot::load("panda", &TipChoice::Default).unwrap();
        let mut data = Data::new(&m);
        let times = [0.0, 0.5, 1.0];
        let joints = vec![vec![0.0, 1.0, 0.0, -1.0, 0.0, 1.0, 0.0]; 3];
        let path = JointSpline::new(&times, &joints).unwrap();
        let e = vec![Some(0.01); 7];
        let none = vec![None; 7];
        let lim = Limits {
            velocity: &none,
            acceleration: &none,
            jerk: &none,
            effort: &e,
        };
        let r = retime(&m, &mut data, &path, &lim, None, true, 20, false, false);
        assert!(matches!(r, Err(RetimeError::Infeasible(_))), "{r:?}");
    }

    /// A continuous joint that passes ±π (reported wrapped, 3.1 then −3.1) is one smooth
    /// motion of 0.083 rad, not a 6.2 rad jump: the law is built on the unwrapped path.
    #[test]
    fn a_continuous_joint_through_pi_is_unwrapped() {
        let times = [0.0, 0.5, 1.0, 1.5];
        let wrapped = vec![vec![3.0], vec![3.1], vec![-3.1], vec![-3.0]];
        let law = TimedPath::video(&times, &wrapped, &[true]).unwrap();
        let (mut q, mut v, mut a) = ([0.0], [0.0], [0.0]);
        let mut t = 0.0;
        while t <= 1.5 {
            law.sample(t, &mut q, &mut v, &mut a);
            assert!(v[0].abs() < 1.0, "{t}: {}", v[0]);
            t += 0.01;
        }
        law.sample(1.5, &mut q, &mut v, &mut a);
        assert!(
            (q[0] - (2.0 * std::f64::consts::PI - 3.0)).abs() < 1e-12,
            "{}",
            q[0]
        );
        // Without the flag the same values are a 6.2 rad jump.
        let raw = TimedPath::video(&times, &wrapped, &[false]).unwrap();
        raw.sample(0.75, &mut q, &mut v, &mut a);
        assert!(v[0].abs() > 5.0);
    }
}
