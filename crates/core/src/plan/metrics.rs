//! Trajectory-level kinematic statistics (Table `tab:trajectory_statistics`; keys in
//! docs/ARCHITECTURE.md#json-contracts): mean SPD AIRM to the target profile, minimum
//! σ_min(J_s), maximum κ(J_s), maximum joint jump, and the mean Cartesian adjustment between
//! the refined and the gate's commanded TCP trajectory.

use serde::{Deserialize, Serialize};

use crate::math::{Pose, so3};

/// The statistics of one joint trajectory.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryMetrics {
    /// Mean over frames of AIRM(M_t, M_c,t) (Eq. 17) to the target profile.
    pub mean_airm: f64,
    /// Minimum over frames of σ_min(J_s).
    pub min_sigma_min: f64,
    /// Maximum over frames of κ(J_s).
    pub max_kappa: f64,
    /// Maximum over consecutive frames of ‖q_t − q_{t−1}‖₂ (rad; the continuity stage's norm).
    pub max_joint_jump: f64,
    /// Mean over frames of ‖Δp_t‖ between the refined and the gate's TCP waypoint (mm).
    pub pos_adj_mm: f64,
    /// Mean over frames of ‖Δφ_t‖, the rotation between them (degrees).
    pub rot_adj_deg: f64,
}

/// Mean ‖Δp‖ (mm) and mean rotation angle (degrees) between two TCP trajectories.
pub fn adjustment(gate: &[Pose], refined: &[Pose]) -> (f64, f64) {
    let n = gate.len().min(refined.len());
    if n == 0 {
        return (0.0, 0.0);
    }
    let (mut p, mut r) = (0.0, 0.0);
    for (a, b) in gate.iter().zip(refined) {
        p += (b.pos - a.pos).norm();
        r += so3::rotation_error(&a.rot, &b.rot);
    }
    (p / n as f64 * 1e3, (r / n as f64).to_degrees())
}
