//! What the gate records per candidate: stage results, the verdict, the score's features and
//! terms, the collision witness, the manipulability ellipsoids, and pose rows
//! (docs/ARCHITECTURE.md#trace-contract). Plain data; the stages fill it in, the trace holds it.

use std::collections::BTreeMap;

use crate::math::series::FrameSeries;
use serde::{Deserialize, Serialize};

use super::stage::StageId;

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
    /// The culprit at `frame`: which joint, which limit, which direction, which pair
    /// ([`StageDetail`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub detail: Option<StageDetail>,
}

/// What a stage's value is about, at its frame (README "Why not"). Only the fields of the
/// stage's kind are present:
/// - `joint_limit`: `joint`, `limit` (`lower` | `upper`), `q`, `bound` (rad or m);
/// - `continuity`: `joint` (the one with the largest step) and its `step` (rad);
/// - `start_ik`, `end_ik`, `full_ik`: `position_m` and `rotation_rad` (base frame, from the
///   solution to the target) and `at_limits` (joints the IK held at a limit);
/// - `singularity`: `direction` (the left singular vector of σ_min(J_s), `[v/l0; ω]`), and for
///   arms with a spherical wrist `kind` (`wrist`, `elbow`, `shoulder`: the smallest of the
///   three measures `wrist`, `elbow`, `shoulder`, each 0 at its singularity);
/// - `workspace`: `pose` (TCP), `reach_m` (largest distance from the shoulder), `max_reach_m`
///   (the sampled reach), `axis_distance_m` (smallest distance from the base axis), `height_m`
///   (lowest TCP height);
/// - `qgmm`: `pose` (TCP at the least likely waypoint);
/// - `collision`: `a`, `b` (the pair) and `frame_at` (a contact between waypoints);
/// - `dynamics`: `measure` (the quantity), `joint`, `measured` (its value at the frame),
///   `unit` and `bound` (the robot's limit, before the `dynamics.*` factor).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StageDetail {
    /// The culprit joint (joint_limit, continuity).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joint: Option<String>,
    /// `lower` or `upper` (joint_limit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub limit: Option<String>,
    /// The joint's value (joint_limit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub q: Option<f64>,
    /// The limit it is nearest (joint_limit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bound: Option<f64>,
    /// The culprit joint's step (continuity, rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step: Option<f64>,
    /// IK residual, position (m, base frame).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position_m: Option<[f64; 3]>,
    /// IK residual, rotation vector (rad, base frame).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotation_rad: Option<[f64; 3]>,
    /// Joints the IK held at a limit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub at_limits: Option<Vec<String>>,
    /// σ_min's Cartesian direction `[v/l0; ω]` (singularity).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub direction: Option<[f64; 6]>,
    /// The nearest classic singularity (arms with a spherical wrist).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kind: Option<String>,
    /// Wrist measure `|z_a × z_c|`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wrist: Option<f64>,
    /// Elbow measure (sine of the elbow's angle).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub elbow: Option<f64>,
    /// Shoulder measure (wrist centre off axis 1, relative).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shoulder: Option<f64>,
    /// TCP pose `[x, y, z, qx, qy, qz, qw]` (workspace, qgmm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pose: Option<[f64; 7]>,
    /// Largest TCP distance from the shoulder (workspace, m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reach_m: Option<f64>,
    /// The robot's sampled maximum reach (workspace, m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_reach_m: Option<f64>,
    /// Smallest TCP distance from the base axis (workspace, m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axis_distance_m: Option<f64>,
    /// Lowest TCP height (workspace, m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height_m: Option<f64>,
    /// The frames of the lowest, the farthest and the nearest-the-axis TCP (workspace).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frames: Option<[usize; 3]>,
    /// First party (collision).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub a: Option<String>,
    /// Second party (collision).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub b: Option<String>,
    /// A contact between waypoints, as a fractional frame (collision).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frame_at: Option<f64>,
    /// Which quantity (dynamics: `velocity`, `acceleration`, `jerk`, `effort`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub measure: Option<super::stage::Quantity>,
    /// The quantity's value at the frame (dynamics, signed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub measured: Option<f64>,
    /// The quantity's unit (dynamics).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
}

impl StageDetail {
    /// One line for tables and the panel: `joint_4 at upper 3.1000 (limit 3.1059)`,
    /// `residual p=[...] m r=[...] rad`, `wrist (0.012)`, ...
    pub fn describe(&self) -> String {
        let mut out = Vec::new();
        if let (Some(j), Some(m), Some(v), Some(b)) =
            (&self.joint, self.measure, self.measured, self.bound)
        {
            let u = self.unit.as_deref().unwrap_or("");
            out.push(format!("{m} of {j}: {:.4} {u} (limit {b:.4})", v.abs()));
        } else if let (Some(j), Some(l), Some(q), Some(b)) =
            (&self.joint, &self.limit, self.q, self.bound)
        {
            out.push(format!("{j} at {q:.4} near its {l} limit {b:.4}"));
        } else if let (Some(j), Some(s)) = (&self.joint, self.step) {
            out.push(format!("{j} steps {s:.3} rad"));
        }
        if let (Some(p), Some(r)) = (self.position_m, self.rotation_rad) {
            out.push(format!(
                "residual p=[{:.4}, {:.4}, {:.4}] m, r=[{:.3}, {:.3}, {:.3}] rad",
                p[0], p[1], p[2], r[0], r[1], r[2]
            ));
        }
        if let Some(l) = &self.at_limits
            && !l.is_empty()
        {
            out.push(format!("held at limits: {}", l.join(", ")));
        }
        if let Some(k) = &self.kind {
            let m = match k.as_str() {
                "wrist" => self.wrist,
                "elbow" => self.elbow,
                _ => self.shoulder,
            };
            out.push(format!("{k} singularity ({:.3})", m.unwrap_or(f64::NAN)));
        }
        if let Some(d) = self.direction {
            out.push(format!(
                "stuck along v=[{:.2}, {:.2}, {:.2}] w=[{:.2}, {:.2}, {:.2}]",
                d[0], d[1], d[2], d[3], d[4], d[5]
            ));
        }
        if let (Some(a), Some(b)) = (&self.a, &self.b) {
            out.push(format!("{a} – {b}"));
        }
        out.join("; ")
    }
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

/// What would let a rejected candidate pass, and its parts (computed by [`super::why_not`]).
/// One stage's smallest changes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StageChanges {
    /// Stage id.
    pub stage: String,
    /// Settings key (dotted, as `physv2a settings` prints them) → the value that passes it.
    pub changes: BTreeMap<String, f64>,
}

/// A stage no threshold change can pass.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Blocked {
    /// Stage id.
    pub stage: String,
    /// Why.
    pub why: String,
}

/// What would let a rejected candidate pass.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WhyNot {
    /// The stage that rejected it.
    pub stage: String,
    /// That stage's own changes (the smallest edit that gets it past the rejecting stage).
    pub stage_changes: BTreeMap<String, f64>,
    /// Every change needed, over every failed stage.
    pub changes: BTreeMap<String, f64>,
    /// The changes pass every stage without re-running anything (all classify-only, nothing
    /// blocked, every stage measured).
    pub passes: bool,
    /// The stages it fails after the rejecting one, with their own changes.
    pub then_fails: Vec<StageChanges>,
    /// Keys among `changes` that change what is computed: a re-run decides.
    pub needs_rerun: Vec<String>,
    /// Stages no threshold can pass.
    #[serde(default)]
    pub blocked: Vec<Blocked>,
    /// One line: `passes everything at joint_limit_margin ≤ 0.0194`, `needs changes to 3
    /// thresholds`, ...
    pub summary: String,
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
    /// σ_min(J_s) per waypoint (when a full joint trajectory exists; under
    /// [`TraceDetail::Verdicts`] only when the singularity stage measured it).
    pub sigma_min: Vec<f64>,
    /// κ(J_s) per waypoint.
    pub kappa: Vec<f64>,
    /// Joint-limit margin per waypoint.
    pub limit_margin: Vec<f64>,
    /// The `collision` stage's per-waypoint closest pairs (when it ran).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub collision: Option<CollisionTrace>,
    /// The `dynamics` stage's per-frame velocities, accelerations, jerks and torques and each
    /// quantity's peak (when it ran).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dynamics: Option<DynamicsTrace>,
    /// Scalar features.
    pub features: Features,
    /// Score (survivors under M2).
    pub score: Option<f64>,
    /// Score terms.
    pub score_terms: Option<ScoreTerms>,
    /// What would let it pass, for a rejected candidate ([`super::why_not`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub why_not: Option<WhyNot>,
}

impl CandidateTrace {
    /// Appends a stage's result: a failure joins `failures`, and the first one is the verdict.
    pub fn record(&mut self, r: StageResult) {
        if !r.passed {
            if self.verdict.passed() {
                self.verdict = Verdict::Rejected {
                    stage: r.stage,
                    value: r.value,
                    threshold: r.threshold,
                    frame: r.frame,
                    quantity: r.quantity.clone(),
                };
            }
            self.failures.push(r.clone());
        }
        self.stages.push(r);
    }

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
            dynamics: None,
            features: Features::default(),
            score: None,
            score_terms: None,
            why_not: None,
        }
    }
}

/// One quantity's peak over every joint and frame, relative to each joint's limit: the
/// largest `|x| / limit` (independent of the `dynamics.*` factors, so a factor change
/// re-classifies without re-measuring).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DynamicsPeak {
    /// Which quantity.
    pub quantity: super::stage::Quantity,
    /// The joint's name.
    pub joint: String,
    /// The joint's index (URDF chain order).
    pub joint_index: usize,
    /// The frame.
    pub frame: usize,
    /// The value there (signed; rad/s, rad/s², rad/s³ or N·m, or the prismatic units).
    pub value: f64,
    /// The joint's limit for the quantity (before the factor).
    pub limit: f64,
}

impl DynamicsPeak {
    /// `|value| / limit`.
    pub fn ratio(&self) -> f64 {
        self.value.abs() / self.limit
    }
}

/// Per-frame joint derivatives and torques at the trajectory's timing (frames × joints, URDF
/// chain order), and the peak of each quantity the robot has limits for.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DynamicsTrace {
    /// Joint velocities (README "Dynamics and timing": central differences, at rest at both
    /// ends).
    pub velocity: FrameSeries,
    /// Joint accelerations.
    pub acceleration: FrameSeries,
    /// Joint jerks.
    pub jerk: FrameSeries,
    /// Joint torques (RNEA with the held object as payload; empty when the robot has no
    /// inertial data).
    #[serde(default, skip_serializing_if = "FrameSeries::is_empty")]
    pub torque: FrameSeries,
    /// The peak of every quantity checked.
    pub peaks: Vec<DynamicsPeak>,
    /// With `timing.mode: retime`, for a trajectory the video's timing violates: the fastest
    /// time law along the same path within the limits (TOPP-RA).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub retime: Option<super::retime::Retiming>,
    /// With `timing.mode: retime`, why no time law exists (gravity alone beyond an effort
    /// limit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub retime_error: Option<String>,
}

/// The closest pair at one waypoint, by clearance (signed distance minus the distance the pair
/// must keep).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CollisionWitness {
    /// Waypoint (for a contact between waypoints, the segment's first).
    pub frame: usize,
    /// A contact between waypoints found by the swept check: where, as a fractional frame
    /// (`frame + s / segment duration`, e.g. 41.37).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frame_at: Option<f64>,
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
    /// When `a` is a robot body: its frame (the URDF `<collision><origin>`, base frame) at the
    /// waypoint, `[x, y, z, qx, qy, qz, qw]` (what the recorder draws).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pose_a: Option<[f64; 7]>,
    /// When `b` is a robot body: its frame at the waypoint, as `pose_a`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pose_b: Option<[f64; 7]>,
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
    /// With `collision.swept`: configurations the swept check evaluated per segment (waypoint
    /// `t` to `t + 1`), up to the first contact.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub swept_evaluations: Vec<u32>,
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

/// A row `[x, y, z, qx, qy, qz, qw]` as a pose (the inverse of [`pose_row`]).
pub fn row_pose(r: &[f64; 7]) -> crate::math::Pose {
    crate::math::Pose::from_row(r)
}

/// Pose as a row `[x, y, z, qx, qy, qz, qw]` with `w ≥ 0`.
pub fn pose_row(p: &crate::math::Pose) -> [f64; 7] {
    p.to_row()
}

/// How much per-waypoint display data the gate fills in beyond what its stages measure.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TraceDetail {
    /// Everything the recorder and the panel draw: σ_min and κ at every waypoint of every
    /// complete joint trajectory (the singularity map), whichever stage rejected it.
    #[default]
    Full,
    /// What the verdicts, the score, the selection, the refinement and a screening row read:
    /// σ_min and κ only where the `singularity` stage measured them (a candidate rejected
    /// before it keeps empty `sigma_min` / `kappa`). `physv2a screen` plans this way; its rows
    /// are the same as with [`Self::Full`] (tested).
    Verdicts,
}
