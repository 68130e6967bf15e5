//! `plan::Trace`: everything the planner decided, as plain data. The recorder, the panel and
//! the evaluator read it; none of them recompute planning logic.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::settings::Settings;

/// Stage ids, in gate order (ARCHITECTURE.md's trace vocabulary; scripts key on them).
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

/// One stage's outcome for one candidate. `value`/`threshold` are the quantity that decided
/// (for a two-limit stage, the limit that failed; for a pass, the worst value over frames).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StageResult {
    /// Stage id.
    pub stage: StageId,
    /// Whether the stage passed.
    pub passed: bool,
    /// Measured value.
    pub value: f64,
    /// Threshold it was compared with.
    pub threshold: f64,
    /// First failing waypoint (0-based), or the worst waypoint for a pass.
    pub frame: Option<usize>,
    /// Which quantity (e.g. `distance from shoulder (m) <= max`, `kappa <= max`).
    pub quantity: String,
}

/// A candidate's verdict: the first failed stage in gate order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "verdict", rename_all = "snake_case")]
pub enum Verdict {
    /// Passed every hard stage.
    Passed,
    /// Rejected at `stage`.
    Rejected {
        /// Stage id.
        stage: StageId,
        /// Measured value.
        value: f64,
        /// Threshold.
        threshold: f64,
        /// First failing waypoint.
        frame: Option<usize>,
        /// Which quantity.
        quantity: String,
    },
}

impl Verdict {
    /// True for [`Verdict::Passed`].
    pub fn passed(&self) -> bool {
        matches!(self, Self::Passed)
    }

    /// The rejecting stage.
    pub fn stage(&self) -> Option<StageId> {
        match self {
            Self::Passed => None,
            Self::Rejected { stage, .. } => Some(*stage),
        }
    }
}

/// The six normalised terms of Eq. 20 and their weighted sum.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ScoreTerms {
    /// S_grasp.
    pub grasp: f64,
    /// S_reach.
    pub reach: f64,
    /// S_ik.
    pub ik: f64,
    /// S_margin.
    pub margin: f64,
    /// S_cont.
    pub continuity: f64,
    /// S_manip.
    pub manipulability: f64,
    /// S_i (Eq. 20).
    pub total: f64,
}

/// Per-candidate scalar features (the raw values the score normalises).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Features {
    /// Mean QGMM log-likelihood over waypoints.
    pub mean_log_likelihood: Option<f64>,
    /// Mean over waypoints of the IK residual relative to its acceptance tolerance
    /// (`max(pos/tol_p, rot/tol_r)`).
    pub ik_residual_ratio: Option<f64>,
    /// Accumulated scaled IK residual `Σ_t (pos_err / l0 + rot_err)` (M1's selection rule).
    pub ik_residual_sum: Option<f64>,
    /// Minimum joint-limit margin over waypoints.
    pub min_limit_margin: Option<f64>,
    /// Maximum ‖q_t − q_{t−1}‖ (rad).
    pub max_joint_step: Option<f64>,
    /// Worst (smallest) σ_min(J_s) over waypoints.
    pub worst_sigma_min: Option<f64>,
    /// Worst (largest) κ(J_s) over waypoints.
    pub worst_kappa: Option<f64>,
    /// Peak joint speed as a fraction of the URDF velocity limit (diagnostic column).
    pub peak_speed_ratio: Option<f64>,
    /// The joint with the peak speed.
    pub peak_speed_joint: Option<String>,
    /// Waypoints of the sequential IK that stopped at the iteration cap (neither converged nor
    /// stationary).
    #[serde(default)]
    pub ik_capped_waypoints: Option<usize>,
}

/// Everything about one grasp candidate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CandidateTrace {
    /// 0-based id in scene order.
    pub id: usize,
    /// Grasp confidence.
    pub confidence: f64,
    /// Upstream id.
    pub source_id: Option<String>,
    /// Fused TCP trajectory, rows `[x, y, z, qx, qy, qz, qw]` (w ≥ 0).
    pub tcp: Vec<[f64; 7]>,
    /// Verdict.
    #[serde(flatten)]
    pub verdict: Verdict,
    /// Every stage evaluated, in order.
    pub stages: Vec<StageResult>,
    /// Every failed stage (all of them under `--all-stages`).
    pub failures: Vec<StageResult>,
    /// QGMM log-likelihood per waypoint.
    pub log_likelihood: Vec<f64>,
    /// Joint trajectory, where IK ran (best effort where it failed).
    pub joints: Option<Vec<Vec<f64>>>,
    /// IK position residual per solved waypoint (m).
    pub ik_pos_err: Vec<f64>,
    /// IK rotation residual per solved waypoint (rad).
    pub ik_rot_err: Vec<f64>,
    /// σ_min(J_s) per waypoint (when a full joint trajectory exists).
    pub sigma_min: Vec<f64>,
    /// κ(J_s) per waypoint.
    pub kappa: Vec<f64>,
    /// Joint-limit margin per waypoint.
    pub limit_margin: Vec<f64>,
    /// The `collision` stage's per-waypoint closest pairs (when it ran).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub collision: Option<CollisionTrace>,
    /// Scalar features.
    pub features: Features,
    /// Score (survivors under M2).
    pub score: Option<f64>,
    /// Score terms.
    pub score_terms: Option<ScoreTerms>,
}

impl CandidateTrace {
    /// A candidate before any stage ran.
    pub fn new(id: usize, confidence: f64, source_id: Option<String>, tcp: Vec<[f64; 7]>) -> Self {
        Self {
            id,
            confidence,
            source_id,
            tcp,
            verdict: Verdict::Passed,
            stages: Vec::new(),
            failures: Vec::new(),
            log_likelihood: Vec::new(),
            joints: None,
            ik_pos_err: Vec::new(),
            ik_rot_err: Vec::new(),
            sigma_min: Vec::new(),
            kappa: Vec::new(),
            limit_margin: Vec::new(),
            collision: None,
            features: Features::default(),
            score: None,
            score_terms: None,
        }
    }
}

/// The closest pair at one waypoint, by clearance (signed distance minus the distance the pair
/// must keep).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CollisionWitness {
    /// Waypoint.
    pub frame: usize,
    /// First party: a body label (`link` or `link[k]`) or `object`.
    pub a: String,
    /// Second party: a body label, `object` or `table`.
    pub b: String,
    /// Signed distance (m; < 0: penetration depth).
    pub distance: f64,
    /// The distance this pair must keep at this waypoint (m).
    pub required: f64,
    /// Closest point on `a` (base frame).
    pub point_a: [f64; 3],
    /// Closest point on `b` (base frame).
    pub point_b: [f64; 3],
}

/// Per-waypoint results of the `collision` stage.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CollisionTrace {
    /// Signed distance of the closest pair per waypoint (m).
    pub distance: Vec<f64>,
    /// Clearance (distance − required) per waypoint (m).
    pub clearance: Vec<f64>,
    /// Index into `pairs` of the closest pair per waypoint.
    pub pair: Vec<usize>,
    /// The pairs that were closest at some waypoint, `[a, b]`.
    pub pairs: Vec<[String; 2]>,
    /// The waypoint of least clearance (the first failing one for a rejection).
    pub worst: Option<CollisionWitness>,
    /// Whether a held object was attached (the scene gives its geometry).
    pub object_attached: bool,
}

/// Candidates remaining after a stage.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FunnelEntry {
    /// Stage id (`raw` for the input count).
    pub stage: String,
    /// Candidates that passed every stage up to and including this one.
    pub remaining: usize,
}

/// The paper's screening-table columns.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PaperFunnel {
    /// Raw candidates.
    pub raw: usize,
    /// After `start_ik`.
    pub s_ik: usize,
    /// After `end_ik`.
    pub e_ik: usize,
    /// After `full_ik`.
    pub full: usize,
    /// After `singularity`.
    pub safe: usize,
    /// Selected candidate id.
    pub selected: Option<usize>,
    /// Its score.
    pub score: Option<f64>,
}

/// Alternative interpretations of the scene tested by the whole-scene diagnosis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DiagnosisFinding {
    /// Short id (`approach_x`, `millimetres`, `wxyz`, `transposed_rotation`, `depth_offset`,
    /// `object_frame`, `camera_frame`).
    pub id: String,
    /// What the alternative assumes.
    pub description: String,
    /// Candidates passing workspace, QGMM and start IK under the alternative (`None` for a
    /// suspicion that cannot be tested on the scene alone).
    pub passing_early_stages: Option<usize>,
    /// True when tested and it turns a failing scene into a feasible one.
    pub would_fix: bool,
}

/// The whole-scene diagnosis (when nearly all candidates fail early).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Diagnosis {
    /// Why it ran.
    pub trigger: String,
    /// Candidates passing the early stages as given.
    pub passing_as_given: usize,
    /// Findings, best first.
    pub findings: Vec<DiagnosisFinding>,
    /// A readable summary.
    pub summary: String,
}

/// Planner method.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// The highest-confidence grasp's trajectory executed directly.
    M0,
    /// Full-trajectory IK: the IK-valid candidate with the lowest accumulated residual.
    M1,
    /// Reachability gate + execution-suitability score (Eq. 20–21).
    M2,
    /// Full PhysV2A: M2's selection, the S-Mask, redundancy-first refinement and S-Mask-bounded
    /// Cartesian relaxation (Section IV.F).
    M3,
    /// Ablation "reachability + SPD, no S-Mask": M3 with every mask cell 0 (each axis may move
    /// by its full `b^max`).
    #[serde(rename = "no-smask")]
    NoSmask,
}

impl Method {
    /// Every method, in the paper's order.
    pub const ALL: [Self; 5] = [Self::M0, Self::M1, Self::M2, Self::M3, Self::NoSmask];

    /// Name as written in traces (`m0`, `m1`, `m2`, `m3`, `no-smask`).
    pub fn as_str(self) -> &'static str {
        match self {
            Self::M0 => "m0",
            Self::M1 => "m1",
            Self::M2 => "m2",
            Self::M3 => "m3",
            Self::NoSmask => "no-smask",
        }
    }

    /// The method of a name written by [`Self::as_str`].
    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.as_str() == s)
    }

    /// The paper's row label.
    pub fn label(self) -> &'static str {
        match self {
            Self::M0 => "M0 Visual-motion-only",
            Self::M1 => "M1 IK-filtered selection (Full-Traj. IK)",
            Self::M2 => "M2 Reachability-gated selection",
            Self::M3 => "M3 Full PhysV2A",
            Self::NoSmask => "Reachability + SPD, no S-Mask",
        }
    }

    /// True for the methods that refine the selected trajectory.
    pub fn refines(self) -> bool {
        matches!(self, Self::M3 | Self::NoSmask)
    }
}

/// The robot as the trace saw it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotSummary {
    /// Shipped name or URDF path.
    pub origin: String,
    /// Tip link.
    pub tip: String,
    /// Joint names.
    pub joint_names: Vec<String>,
    /// Shoulder point of the workspace shell (base frame).
    pub shoulder: [f64; 3],
    /// Sampled maximum TCP reach from the shoulder (m).
    pub max_reach_m: f64,
}

/// The complete planning trace.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Trace {
    /// Trace schema version.
    pub schema_version: u32,
    /// Program version.
    pub program_version: String,
    /// Scene id.
    pub scene_id: String,
    /// Method.
    pub method: Method,
    /// Settings used.
    pub settings: Settings,
    /// Robot.
    pub robot: RobotSummary,
    /// QGMM threshold τ used.
    pub qgmm_threshold: f64,
    /// Table height used (m).
    pub table_z: f64,
    /// Frame times (s).
    pub times: Vec<f64>,
    /// Object trajectory rows `[x, y, z, qx, qy, qz, qw]`.
    pub object: Vec<[f64; 7]>,
    /// Target pose row, when the task gives one.
    pub target: Option<[f64; 7]>,
    /// Every candidate.
    pub candidates: Vec<CandidateTrace>,
    /// Remaining after each stage.
    pub funnel: Vec<FunnelEntry>,
    /// The paper's screening-table form.
    pub paper_funnel: PaperFunnel,
    /// Selected candidate id (`None`: no selection).
    pub selected: Option<usize>,
    /// How the selection was made.
    pub selection_rule: String,
    /// Whole-scene diagnosis, when it fired.
    pub diagnosis: Option<Diagnosis>,
    /// Translational manipulability ellipsoid of the selected trajectory per waypoint.
    pub selected_ellipsoids: Vec<Ellipsoid>,
    /// Warnings from loading and planning.
    pub warnings: Vec<String>,
    /// Time per stage (ms, summed over candidates; `total` is wall clock). Excluded from
    /// determinism comparisons.
    pub timings_ms: BTreeMap<String, f64>,
    /// The S-Mask used with this run (validated, with its provenance, phase split, statistics
    /// and per-frame bounds), when one was requested.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub smask: Option<crate::smask::SmaskTrace>,
    /// The refinement of the selected trajectory (methods `m3`, `no-smask`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub refinement: Option<super::refine::Refinement>,
    /// Trajectory statistics of the executed trajectory (the refined one when the method
    /// refines), when the selected candidate has a complete joint trajectory.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub metrics: Option<super::metrics::TrajectoryMetrics>,
}

/// The translational velocity-manipulability ellipsoid at one waypoint: from the SVD of the
/// unscaled translational Jacobian block `J_v = U Σ Vᵀ` (3 × n, m per rad).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Ellipsoid {
    /// Centre: the TCP position (base frame, m).
    pub center: [f64; 3],
    /// Half-axes = singular values of `J_v` (m per rad), in the order of `quaternion_xyzw`'s
    /// x, y, z axes.
    pub half_axes: [f64; 3],
    /// Orientation of the singular vectors `U` (det +1) in base axes.
    pub quaternion_xyzw: [f64; 4],
}

/// Current trace schema version.
pub const TRACE_SCHEMA_VERSION: u32 = 2;

/// Pose as a row `[x, y, z, qx, qy, qz, qw]` with `w ≥ 0`.
pub fn pose_row(p: &crate::math::Pose) -> [f64; 7] {
    let q = p.quaternion_xyzw();
    [p.pos.x, p.pos.y, p.pos.z, q[0], q[1], q[2], q[3]]
}

impl Trace {
    /// A copy without timings (what determinism compares).
    pub fn without_timings(&self) -> Self {
        let mut t = self.clone();
        t.timings_ms.clear();
        t
    }

    /// The selected candidate.
    pub fn selected_candidate(&self) -> Option<&CandidateTrace> {
        self.selected.and_then(|i| self.candidates.get(i))
    }

    /// The joint trajectory the method executes: the refined one when it refined, else the
    /// selected candidate's (when complete).
    pub fn executed_joints(&self) -> Option<&[Vec<f64>]> {
        if let Some(r) = &self.refinement {
            return Some(r.joints.as_slice());
        }
        let c = self.selected_candidate()?;
        c.joints.as_deref().filter(|j| j.len() == c.tcp.len())
    }

    /// The commanded TCP trajectory the method executes (rows `[x, y, z, qx, qy, qz, qw]`).
    pub fn executed_tcp(&self) -> Option<&[[f64; 7]]> {
        if let Some(r) = &self.refinement {
            return Some(r.tcp.as_slice());
        }
        self.selected_candidate().map(|c| c.tcp.as_slice())
    }
}
