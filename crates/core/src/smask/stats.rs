//! Trajectory statistics for the S-Mask (Section IV.E): global and per phase, in the base frame.

use serde::{Deserialize, Serialize};

use super::phases::{Phase, PhaseSplit};
use crate::math::{Pose, Vec3, so3};

/// Statistics of a run of frames.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MotionStats {
    /// Frames in the run.
    pub frames: usize,
    /// Duration (s).
    pub duration_s: f64,
    /// End minus start position, base frame (m).
    pub displacement_m: [f64; 3],
    /// ‖displacement‖ (m).
    pub displacement_norm_m: f64,
    /// Max minus min per axis (m).
    pub range_m: [f64; 3],
    /// Variance of the positions per axis (m²).
    pub variance_m2: [f64; 3],
    /// Length of the polyline (m).
    pub path_length_m: f64,
    /// Sum of the geodesic angles between consecutive orientations (rad).
    pub cumulative_rotation_rad: f64,
    /// Per base axis, the sum of |ω| of the frame-to-frame rotations `log(R_{t+1} R_tᵀ)` (rad).
    pub rotation_per_axis_rad: [f64; 3],
    /// The base axis of the largest `rotation_per_axis_rad` (`Rx`, `Ry`, `Rz`; `none` below 1e-6).
    pub dominant_rotation_axis: String,
    /// Largest geodesic angle from the run's first orientation (rad).
    pub rotation_variation_rad: f64,
}

/// Global and per-phase statistics.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryStats {
    /// The whole trajectory.
    pub global: MotionStats,
    /// Departure, transport, target arrival.
    pub departure: MotionStats,
    /// Transport.
    pub transport: MotionStats,
    /// Target arrival.
    pub target_arrival: MotionStats,
}

impl TrajectoryStats {
    /// The statistics of phase `p`.
    pub fn phase(&self, p: Phase) -> &MotionStats {
        match p {
            Phase::Departure => &self.departure,
            Phase::Transport => &self.transport,
            Phase::TargetArrival => &self.target_arrival,
        }
    }
}

/// Statistics of `poses[range]` at `times[range]`.
pub fn motion_stats(poses: &[Pose], times: &[f64]) -> MotionStats {
    let n = poses.len();
    if n == 0 {
        return MotionStats {
            frames: 0,
            duration_s: 0.0,
            displacement_m: [0.0; 3],
            displacement_norm_m: 0.0,
            range_m: [0.0; 3],
            variance_m2: [0.0; 3],
            path_length_m: 0.0,
            cumulative_rotation_rad: 0.0,
            rotation_per_axis_rad: [0.0; 3],
            dominant_rotation_axis: "none".into(),
            rotation_variation_rad: 0.0,
        };
    }
    let d = poses[n - 1].pos - poses[0].pos;
    let mean: Vec3 = poses.iter().map(|p| p.pos).sum::<Vec3>() / n as f64;
    let mut range = [0.0; 3];
    let mut var = [0.0; 3];
    for k in 0..3 {
        let (lo, hi) = poses
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.pos[k]), b.max(p.pos[k]))
            });
        range[k] = hi - lo;
        var[k] = poses
            .iter()
            .map(|p| (p.pos[k] - mean[k]).powi(2))
            .sum::<f64>()
            / n as f64;
    }
    let mut path = 0.0;
    let mut cum = 0.0;
    let mut per_axis = [0.0; 3];
    for w in poses.windows(2) {
        path += (w[1].pos - w[0].pos).norm();
        let omega = so3::log(&(w[1].rot * w[0].rot.transpose()));
        cum += omega.norm();
        for k in 0..3 {
            per_axis[k] += omega[k].abs();
        }
    }
    let (k, m) = per_axis
        .iter()
        .enumerate()
        .fold((0, 0.0), |a, (i, &v)| if v > a.1 { (i, v) } else { a });
    let variation = poses
        .iter()
        .map(|p| so3::rotation_error(&poses[0].rot, &p.rot))
        .fold(0.0, f64::max);
    MotionStats {
        frames: n,
        duration_s: times[n - 1] - times[0],
        displacement_m: [d.x, d.y, d.z],
        displacement_norm_m: d.norm(),
        range_m: range,
        variance_m2: var,
        path_length_m: path,
        cumulative_rotation_rad: cum,
        rotation_per_axis_rad: per_axis,
        dominant_rotation_axis: if m < 1e-6 {
            "none".into()
        } else {
            ["Rx", "Ry", "Rz"][k].into()
        },
        rotation_variation_rad: variation,
    }
}

/// Global and per-phase statistics of the object trajectory under `split`. A phase includes
/// the first frame of the next one, so that its displacement is the motion made during it.
pub fn trajectory_stats(poses: &[Pose], times: &[f64], split: &PhaseSplit) -> TrajectoryStats {
    let run = |p: Phase| {
        let r = split.range(p);
        let end = (r.end + 1).min(poses.len());
        motion_stats(&poses[r.start..end], &times[r.start..end])
    };
    TrajectoryStats {
        global: motion_stats(poses, times),
        departure: run(Phase::Departure),
        transport: run(Phase::Transport),
        target_arrival: run(Phase::TargetArrival),
    }
}
