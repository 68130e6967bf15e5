//! Sequential IK along a TCP trajectory, each waypoint seeded with the previous solution (the
//! paper's setup). Start and end waypoints are accepted at 0.020 m / 0.25 rad, intermediate ones
//! at 0.050 m / 0.50 rad by default; the solver still aims at the tight tolerance.

use serde::{Deserialize, Serialize};

use super::data::Data;
use super::ik::{IkOptions, solve_into};
use super::model::Model;
use crate::math::Pose;

/// Damping gain of warm-started waypoints: the seed is close, so the step can be nearer
/// Gauss–Newton than a cold solve's (fewer iterations per waypoint).
const GAIN: f64 = 0.1;

/// Iteration cap of a warm waypoint. Reachable waypoints converge in 2–3 iterations; the cap
/// only binds on waypoints that are not exactly reachable, which iterate to stationarity of
/// the least-squares residual (the trace counts the ones that hit the cap).
pub const SEQUENTIAL_MAX_ITERS: usize = 400;

/// Sequential-IK settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SeqOptions {
    /// Per-waypoint solver settings (warm-started; `restarts` applies to waypoint 0 only).
    pub ik: IkOptions,
    /// Acceptance at the first and last waypoint: position (m).
    pub endpoint_pos_m: f64,
    /// Acceptance at the first and last waypoint: rotation (rad).
    pub endpoint_rot_rad: f64,
    /// Acceptance at intermediate waypoints: position (m).
    pub intermediate_pos_m: f64,
    /// Acceptance at intermediate waypoints: rotation (rad).
    pub intermediate_rot_rad: f64,
}

impl Default for SeqOptions {
    fn default() -> Self {
        Self {
            ik: IkOptions {
                max_iters: SEQUENTIAL_MAX_ITERS,
                restarts: 0,
                damping_gain: GAIN,
                stall_iters: 0,
                ..IkOptions::default()
            },
            endpoint_pos_m: 0.020,
            endpoint_rot_rad: 0.25,
            intermediate_pos_m: 0.050,
            intermediate_rot_rad: 0.50,
        }
    }
}

/// Outcome of one waypoint.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WaypointStatus {
    /// Tight tolerance reached.
    Converged,
    /// Within the acceptance tolerance for its position in the trajectory, not the tight one.
    Accepted,
    /// Outside the acceptance tolerance.
    Failed,
}

/// Per-waypoint joint vectors, residuals and status.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SeqResult {
    /// Joint configuration per waypoint (the best found, even where it failed).
    pub q: Vec<Vec<f64>>,
    /// Position residual per waypoint (m).
    pub pos_err: Vec<f64>,
    /// Rotation residual per waypoint (rad).
    pub rot_err: Vec<f64>,
    /// Status per waypoint.
    pub status: Vec<WaypointStatus>,
    /// Solver iterations per waypoint.
    pub iterations: Vec<usize>,
    /// Waypoints whose solve stopped at the iteration cap (neither converged nor stationary).
    pub capped: Vec<bool>,
    /// First waypoint outside its acceptance tolerance.
    pub first_failure: Option<usize>,
}

impl SeqResult {
    /// True when every waypoint is accepted.
    pub fn all_accepted(&self) -> bool {
        self.first_failure.is_none()
    }
}

/// Acceptance tolerance `(pos, rot)` for waypoint `t` of `len`.
pub fn acceptance(opts: &SeqOptions, t: usize, len: usize) -> (f64, f64) {
    if t == 0 || t + 1 == len {
        (opts.endpoint_pos_m, opts.endpoint_rot_rad)
    } else {
        (opts.intermediate_pos_m, opts.intermediate_rot_rad)
    }
}

/// Solves every waypoint of `targets` (`base_from_tcp`), seeding waypoint 0 with `seed_q` and
/// each later one with the previous solution. With `stop_at_failure`, stops after the first
/// failed waypoint (the result then holds only the waypoints solved). Without it, the
/// waypoints after a failure are seeded with the last accepted solution (the best iterate of a
/// failed waypoint is recorded for it but is not carried on: an unreachable target draws the
/// arm to a stretched, singular configuration that says nothing about the waypoints after it).
pub fn solve_sequence(
    model: &Model,
    data: &mut Data,
    targets: &[Pose],
    seed_q: &[f64],
    opts: &SeqOptions,
    stop_at_failure: bool,
) -> SeqResult {
    let n = model.dof();
    let len = targets.len();
    let mut out = SeqResult {
        q: Vec::with_capacity(len),
        pos_err: Vec::with_capacity(len),
        rot_err: Vec::with_capacity(len),
        status: Vec::with_capacity(len),
        iterations: Vec::with_capacity(len),
        capped: Vec::with_capacity(len),
        first_failure: None,
    };
    let mut seed = seed_q.to_vec();
    let warm = IkOptions {
        restarts: 0,
        ..opts.ik
    };
    for (t, target) in targets.iter().enumerate() {
        let o = if t == 0 { &opts.ik } else { &warm };
        let mut q = vec![0.0; n];
        let r = solve_into(model, data, target, &seed, o, &mut q);
        let (tp, tr) = acceptance(opts, t, len);
        let status = if r.converged {
            WaypointStatus::Converged
        } else if r.pos_err <= tp && r.rot_err <= tr {
            WaypointStatus::Accepted
        } else {
            WaypointStatus::Failed
        };
        if status != WaypointStatus::Failed {
            seed.copy_from_slice(&q);
        }
        out.q.push(q);
        out.pos_err.push(r.pos_err);
        out.rot_err.push(r.rot_err);
        out.status.push(status);
        out.iterations.push(r.iterations);
        out.capped.push(r.capped);
        if status == WaypointStatus::Failed && out.first_failure.is_none() {
            out.first_failure = Some(t);
            if stop_at_failure {
                break;
            }
        }
    }
    out
}
