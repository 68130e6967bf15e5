//! Gate stage ids: the stable names scripts key on (docs/ARCHITECTURE.md#stage-ids).

use serde::{Deserialize, Serialize};

/// Stage ids, in gate order (docs/ARCHITECTURE.md#stage-ids; scripts key on them).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StageId {
    /// TCP inside the workspace shell on every waypoint.
    Workspace,
    /// QGMM log-likelihood ≥ τ on every waypoint (Eq. 11).
    Qgmm,
    /// IK of the first waypoint within the endpoint tolerance.
    StartIk,
    /// IK of the last waypoint within the endpoint tolerance.
    EndIk,
    /// Sequential IK of every waypoint within its tolerance.
    FullIk,
    /// Normalised joint-limit margin ≥ ε_limit on every waypoint (Eq. 10).
    JointLimit,
    /// ‖q_t − q_{t−1}‖ ≤ ε_Δq between consecutive waypoints (Eq. 8).
    Continuity,
    /// σ_min(J_s) ≥ σ_safe and κ(J_s) ≤ κ_safe on every waypoint (Eq. 7–8).
    Singularity,
    /// Self-collision, arm–table and held-object contact along the trajectory (on by default;
    /// `collision_stage`).
    Collision,
    /// Optional: peak joint speed within the URDF velocity limits (from the scene's times).
    JointSpeed,
}

impl StageId {
    /// Every stage id in gate order (the opt-in ones included).
    pub const ALL: [Self; 10] = [
        Self::Workspace,
        Self::Qgmm,
        Self::StartIk,
        Self::EndIk,
        Self::FullIk,
        Self::JointLimit,
        Self::Continuity,
        Self::Singularity,
        Self::Collision,
        Self::JointSpeed,
    ];

    /// The id as written in traces.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Workspace => "workspace",
            Self::Qgmm => "qgmm",
            Self::StartIk => "start_ik",
            Self::EndIk => "end_ik",
            Self::FullIk => "full_ik",
            Self::JointLimit => "joint_limit",
            Self::Continuity => "continuity",
            Self::Singularity => "singularity",
            Self::Collision => "collision",
            Self::JointSpeed => "joint_speed",
        }
    }
}

impl std::fmt::Display for StageId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}
