//! Every threshold and weight of the planner in one value, with the paper's defaults. A
//! settings file may give any subset of fields; an unknown key is an error.

use serde::{Deserialize, Serialize};

/// IK seeding protocol (verdicts depend on it, so it is part of the settings).
///
/// The start waypoint is solved from `home` (default: the middle of the joint limits) and then,
/// if that fails, from `start_restarts` seeded random configurations (seed = `seed` + candidate
/// id). The end waypoint is solved warm from the start solution, then with `end_restarts`
/// restarts. The full trajectory is solved sequentially from the start solution, each waypoint
/// seeded with the previous one (no restarts: a jump would break continuity anyway).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IkSettings {
    /// Home configuration (one value per joint), or `None` for the middle of the limits.
    pub home: Option<Vec<f64>>,
    /// Random restarts for the start waypoint.
    pub start_restarts: usize,
    /// Random restarts for the end waypoint.
    pub end_restarts: usize,
    /// Iteration cap per attempt.
    pub max_iters: usize,
    /// Iteration cap per warm-started sequential waypoint.
    pub sequential_max_iters: usize,
    /// Solver's tight tolerance: position (m).
    pub tight_pos_m: f64,
    /// Solver's tight tolerance: rotation (rad).
    pub tight_rot_rad: f64,
    /// Acceptance at the first and last waypoint: position (m) (paper: 0.020).
    pub endpoint_pos_m: f64,
    /// Acceptance at the first and last waypoint: rotation (rad) (paper: 0.25).
    pub endpoint_rot_rad: f64,
    /// Acceptance at intermediate waypoints: position (m) (paper: 0.050).
    pub intermediate_pos_m: f64,
    /// Acceptance at intermediate waypoints: rotation (rad) (paper: 0.50).
    pub intermediate_rot_rad: f64,
}

impl Default for IkSettings {
    fn default() -> Self {
        Self {
            home: None,
            start_restarts: 12,
            end_restarts: 6,
            max_iters: 60,
            sequential_max_iters: 30,
            tight_pos_m: 1e-5,
            tight_rot_rad: 1e-4,
            endpoint_pos_m: 0.020,
            endpoint_rot_rad: 0.25,
            intermediate_pos_m: 0.050,
            intermediate_rot_rad: 0.50,
        }
    }
}

/// Workspace-support shell: the TCP must lie within the robot's sampled maximum reach from the
/// shoulder plus a margin, outside a thin cylinder around the base axis, and above the table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WorkspaceSettings {
    /// Added to the sampled maximum reach (m).
    pub reach_margin_m: f64,
    /// Radius of the excluded cylinder around the base z axis (m).
    pub base_cylinder_radius_m: f64,
    /// FK samples used to estimate the maximum reach.
    pub reach_samples: usize,
}

impl Default for WorkspaceSettings {
    fn default() -> Self {
        Self {
            reach_margin_m: 0.02,
            base_cylinder_radius_m: 0.05,
            reach_samples: 20_000,
        }
    }
}

/// Fixed weights of the execution-suitability score (Eq. 20).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ScoreWeights {
    /// α: grasp confidence.
    pub grasp: f64,
    /// β: mean QGMM log-likelihood.
    pub reach: f64,
    /// γ: IK consistency.
    pub ik: f64,
    /// δ: minimum joint-limit margin.
    pub margin: f64,
    /// η: maximum joint jump (decreasing).
    pub continuity: f64,
    /// ρ: manipulability (σ_min up, κ down).
    pub manipulability: f64,
}

impl Default for ScoreWeights {
    fn default() -> Self {
        Self {
            grasp: 0.20,
            reach: 0.20,
            ik: 0.20,
            margin: 0.15,
            continuity: 0.10,
            manipulability: 0.15,
        }
    }
}

/// All planner settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Settings {
    /// Seed of every random choice (IK restarts).
    pub seed: u64,
    /// Table height override (m); `None` uses the scene's.
    pub table_z: Option<f64>,
    /// Workspace shell.
    pub workspace: WorkspaceSettings,
    /// QGMM threshold τ override; `None` uses the model's (Eq. 11).
    pub qgmm_threshold: Option<f64>,
    /// QGMM model file; `None` uses the shipped model of a shipped robot.
    pub qgmm_model: Option<String>,
    /// IK seeding and acceptance.
    pub ik: IkSettings,
    /// Minimum normalised joint-limit margin ε_limit (Eq. 10).
    pub joint_limit_margin: f64,
    /// Maximum ‖q_t − q_{t−1}‖₂ between consecutive frames, ε_Δq (rad, Eq. 8).
    pub continuity_max_step_rad: f64,
    /// Minimum σ_min(J_s), σ_safe (paper: 0.03).
    pub sigma_min_safe: f64,
    /// Maximum κ(J_s), κ_safe (paper: 200).
    pub kappa_safe: f64,
    /// Characteristic length l0 of the scaled Jacobian (m, Eq. 7; paper: 0.13).
    pub l0_m: f64,
    /// ε of Eq. 10, 16 and 19.
    pub eps: f64,
    /// Make the joint-speed check a hard stage (`joint_speed`).
    pub joint_speed_stage: bool,
    /// Allowed fraction of the URDF velocity limit for the joint-speed check.
    pub joint_speed_fraction: f64,
    /// Score weights (Eq. 20).
    pub weights: ScoreWeights,
    /// Evaluate every stage for every candidate (diagnostic mode).
    pub all_stages: bool,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            seed: 0,
            table_z: None,
            workspace: WorkspaceSettings::default(),
            qgmm_threshold: None,
            qgmm_model: None,
            ik: IkSettings::default(),
            joint_limit_margin: 0.02,
            continuity_max_step_rad: 0.35,
            sigma_min_safe: 0.03,
            kappa_safe: 200.0,
            l0_m: 0.13,
            eps: 1e-9,
            joint_speed_stage: false,
            joint_speed_fraction: 1.0,
            weights: ScoreWeights::default(),
            all_stages: false,
        }
    }
}

impl Settings {
    /// Parses a settings file (any subset of fields); unknown keys are errors naming the path.
    pub fn parse(text: &str, src: &str) -> crate::Result<Self> {
        let de = &mut serde_json::Deserializer::from_str(text);
        let s: Self = serde_path_to_error::deserialize(de).map_err(|e| {
            let path = e.path().to_string();
            crate::Error::invalid(src, path, e.into_inner().to_string())
        })?;
        s.validate(src)?;
        Ok(s)
    }

    /// Range checks.
    pub fn validate(&self, src: &str) -> crate::Result<()> {
        let pos = |name: &str, v: f64| -> crate::Result<()> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(crate::Error::invalid(
                    src,
                    name,
                    format!("{v} must be a positive finite number"),
                ))
            }
        };
        pos("continuity_max_step_rad", self.continuity_max_step_rad)?;
        pos("kappa_safe", self.kappa_safe)?;
        pos("l0_m", self.l0_m)?;
        pos("ik.endpoint_pos_m", self.ik.endpoint_pos_m)?;
        pos("ik.endpoint_rot_rad", self.ik.endpoint_rot_rad)?;
        pos("ik.intermediate_pos_m", self.ik.intermediate_pos_m)?;
        pos("ik.intermediate_rot_rad", self.ik.intermediate_rot_rad)?;
        pos("ik.tight_pos_m", self.ik.tight_pos_m)?;
        pos("ik.tight_rot_rad", self.ik.tight_rot_rad)?;
        pos("joint_speed_fraction", self.joint_speed_fraction)?;
        for (n, v) in [
            ("sigma_min_safe", self.sigma_min_safe),
            ("joint_limit_margin", self.joint_limit_margin),
            ("eps", self.eps),
        ] {
            if !v.is_finite() || v < 0.0 {
                return Err(crate::Error::invalid(
                    src,
                    n,
                    format!("{v} must be a non-negative finite number"),
                ));
            }
        }
        if let Some(t) = self.qgmm_threshold
            && !t.is_finite()
        {
            return Err(crate::Error::invalid(
                src,
                "qgmm_threshold",
                format!("{t} is not finite"),
            ));
        }
        Ok(())
    }
}
