//! `plan::Trace`: everything the planner decided, as plain data. The recorder, the panel and
//! the evaluator read it; none of them recompute planning logic.

use serde::{Deserialize, Serialize};

pub use super::candidate::{
    CandidateTrace, CollisionTrace, CollisionWitness, Ellipsoid, Features, ScoreTerms, StageResult,
    Verdict, pose_row,
};
use super::settings::Settings;
pub use super::stage::StageId;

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
    /// After `collision` when the collision stage is on (the default), else after
    /// `singularity`.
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
    /// The IK home the run seeded its start IK with (`settings.ik.home`, resolved); the
    /// recorder draws the robot there when nothing is executed.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub home: Vec<f64>,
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
    /// Time per stage (ms, summed over candidates; `total` is the wall clock of the gate part,
    /// `refinement` or `metrics` the step after it). Excluded from
    /// determinism comparisons.
    #[serde(deserialize_with = "super::timing::deserialize_lenient")]
    pub timings_ms: super::timing::Timings,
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
    /// The robot's collision bodies along the executed trajectory, when the `collision` stage
    /// is on and the robot has geometry (what the recorder draws; nothing recomputes them).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bodies: Option<BodyTrack>,
    /// What the `dynamics` stage checked: the limits per quantity and joint, the skipped
    /// quantities, the payload (when the stage is on).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dynamics: Option<super::dynamics::DynamicsInfo>,
    /// The scene's obstacles as the `collision` stage saw them (what the recorder draws).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub obstacles: Vec<ObstacleTrace>,
}

/// One obstacle of the scene, for drawing: its shape in its own frame and its pose.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObstacleTrace {
    /// The scene's id.
    pub id: String,
    /// `box`, `cylinder`, `sphere`, `capsule` or `mesh`.
    pub shape: String,
    /// `base_from_obstacle` as `[x, y, z, qx, qy, qz, qw]`.
    pub pose: [f64; 7],
    /// Box extents (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub size_m: Option<[f64; 3]>,
    /// Radius (m) of a cylinder, capsule or sphere.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius_m: Option<f64>,
    /// Length (m) of a cylinder or a capsule's cylindrical part, along z.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub length_m: Option<f64>,
    /// A mesh's convex hull (the shape checked): vertices and triangles, obstacle frame.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hull: Option<crate::robot::collision::HullTriangles>,
    /// A point cloud's occupied voxels, merged into boxes (obstacle frame = the cloud's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub voxels: Option<VoxelsTrace>,
    /// The target region's own furniture (scene `obstacles[i].region`).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub region: bool,
    /// Whether the gate checked it (`collision.obstacles`, `collision.disabled_obstacles`).
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub checked: bool,
}

/// A point cloud obstacle's voxels as checked.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VoxelsTrace {
    /// Cell size (m).
    pub voxel_m: f64,
    /// Occupied cells.
    pub cells: usize,
    /// Points kept by the filter (object, robot, table removed).
    pub points: usize,
    /// Where the cloud's points went.
    pub counts: crate::robot::collision::voxels::CloudCounts,
    /// The merged boxes, `[min x, y, z, max x, y, z]` in the cloud frame (m).
    pub boxes: Vec<[f64; 6]>,
}

fn yes() -> bool {
    true
}

fn is_true(b: &bool) -> bool {
    *b
}

impl ObstacleTrace {
    /// The trace's view of a placed obstacle, which the gate `checked` or not.
    pub fn of(o: &crate::robot::collision::Obstacle, checked: bool) -> Self {
        use crate::robot::collision::Geometry as G;
        let (size_m, radius_m, length_m) = match &o.geometry {
            G::Box { size } => (Some(*size), None, None),
            G::Sphere { radius } => (None, Some(*radius), None),
            G::Cylinder { radius, length } | G::Capsule { radius, length } => {
                (None, Some(*radius), Some(*length))
            }
            G::Mesh { .. } | G::Voxels { .. } => (None, None, None),
        };
        let voxels = match &o.geometry {
            G::Voxels {
                voxel_m,
                cells,
                boxes,
                points,
            } => Some(VoxelsTrace {
                voxel_m: *voxel_m,
                cells: *cells,
                points: *points,
                counts: o.cloud.unwrap_or_default(),
                boxes: boxes
                    .iter()
                    .map(|b| {
                        let (lo, hi) = crate::robot::collision::voxels::box_corners(b, *voxel_m);
                        [lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]]
                    })
                    .collect(),
            }),
            _ => None,
        };
        Self {
            id: o.id.clone(),
            shape: o.geometry.kind().into(),
            pose: o.pose.to_row(),
            size_m,
            radius_m,
            length_m,
            hull: o.hull_triangles(),
            voxels,
            region: o.region,
            checked,
        }
    }
}

/// The collision bodies' frames along a joint trajectory.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BodyTrack {
    /// Body labels (`link` or `link[k]`), in the geometry model's body order.
    pub labels: Vec<String>,
    /// Per waypoint, every body's frame (its URDF `<collision><origin>`, base frame) as
    /// `[x, y, z, qx, qy, qz, qw]`.
    pub frames: Vec<Vec<[f64; 7]>>,
}

/// Current trace schema version.
pub const TRACE_SCHEMA_VERSION: u32 = 3;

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

    /// The retimed law of the executed trajectory (README "Dynamics and timing"): under
    /// `timing.mode: retime`, when the video's pace broke a limit and the slowdown was within
    /// `timing.max_slowdown`. `None`: the trajectory keeps the video's timing.
    pub fn executed_retiming(&self) -> Option<&super::retime::Retiming> {
        if let Some(r) = &self.refinement
            && r.fallback.is_none()
        {
            return r.dynamics.as_ref()?.retime.as_ref();
        }
        let c = self.selected_candidate()?;
        if !c.verdict.passed() {
            return None;
        }
        c.dynamics.as_ref()?.retime.as_ref()
    }

    /// The executed trajectory's time law, which exporters sample: its retimed law
    /// ([`Self::executed_retiming`]) or the path model's spline at the video's time stamps.
    ///
    /// `continuous[j]` marks the continuous joints, unwrapped along the path.
    pub fn executed_timing(&self, continuous: &[bool]) -> Option<super::retime::TimedPath> {
        let joints = self.executed_joints()?;
        let times = self.times.get(..joints.len())?;
        match self.executed_retiming() {
            Some(r) => super::retime::TimedPath::new(times, joints, continuous, r),
            None => super::retime::TimedPath::video(times, joints, continuous),
        }
    }

    /// The commanded TCP trajectory the method executes (rows `[x, y, z, qx, qy, qz, qw]`).
    pub fn executed_tcp(&self) -> Option<&[[f64; 7]]> {
        if let Some(r) = &self.refinement {
            return Some(r.tcp.as_slice());
        }
        self.selected_candidate().map(|c| c.tcp.as_slice())
    }
}
