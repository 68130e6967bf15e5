//! Dataset-scale screening (`physv2a screen`, docs/screen.md): many scenes planned with one
//! settings file and method, one [`ScreenRow`] per scene (and optionally one [`CandidateRow`]
//! per candidate), the same rows on any thread count and any shard split.
//!
//! Pure computation: the rows are plain data. Writing them (Parquet) is the interop crate's,
//! the progress bar and the part files the command line's.
//!
//! - Scenes run in parallel (rayon over scenes; candidates inside a scene as a single run
//!   does). The robot's planning context (model, geometry, QGMM prior, workspace shell) is
//!   built once per distinct robot entry, directory and table height, and shared.
//! - A scene that cannot be read, parsed or planned is a row with `error` set; the batch goes
//!   on. A scene with no survivor is a valid row (`selected` null, `first_failure_*` set).

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::plan::{self, Method, PlanContext, Settings, StageId, Trace, Verdict};
use crate::robot::collision::MeshSearch;
use crate::scene::{RobotFile, Scene};
use crate::{Error, Result};

/// The schema id written in every output's metadata (docs/screen.md#schema).
pub const SCHEMA: &str = "physv2a.screen/1";

/// Which scenes of an ordered list one worker screens: scene `i` belongs to shard `i mod n`
/// (`k` counts from 0, as Slurm's `SLURM_ARRAY_TASK_ID` and Kubernetes'
/// `JOB_COMPLETION_INDEX` do).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This shard, `0..n`.
    pub k: u64,
    /// The number of shards, `1..=`[`MAX_SHARDS`].
    pub n: u64,
}

/// The largest shard count accepted.
pub const MAX_SHARDS: u64 = 1_000_000;

impl Shard {
    /// Every scene (`0/1`).
    pub const ALL: Self = Self { k: 0, n: 1 };

    /// Parses `K/N` (`0 <= K < N <= MAX_SHARDS`); errors name `src` (the option).
    pub fn parse(spec: &str, src: &str) -> Result<Self> {
        let bad = |why: String| Error::invalid("command line", src, format!("\"{spec}\": {why}"));
        let Some((k, n)) = spec.trim().split_once('/') else {
            return Err(bad("expected K/N, e.g. 0/4".into()));
        };
        let num = |s: &str, what: &str| {
            s.trim()
                .parse::<u64>()
                .map_err(|_| bad(format!("{what} \"{s}\" is not a non-negative integer")))
        };
        let (k, n) = (num(k, "K")?, num(n, "N")?);
        if n == 0 || n > MAX_SHARDS {
            return Err(bad(format!("N must be within 1..={MAX_SHARDS}")));
        }
        if k >= n {
            return Err(bad(format!(
                "K must be below N (shards count from 0: 0/{n} .. {}/{n})",
                n - 1
            )));
        }
        Ok(Self { k, n })
    }

    /// True when the scene at position `index` of the full list belongs to this shard.
    pub fn holds(self, index: u64) -> bool {
        index % self.n == self.k
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

/// One screened scene (docs/screen.md#results): identity, the funnel, the selection, the
/// decisive rejection of a scene without one, diagnosis codes, warnings and timing. Field
/// order is column order; every column but `elapsed_ms` is deterministic.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ScreenRow {
    /// Position of the scene in the full, ordered input list (before sharding).
    pub index: u64,
    /// The scene file as listed.
    pub scene_path: String,
    /// The scene's id (null when it could not be parsed).
    pub scene_id: Option<String>,
    /// SHA-256 of the scene file's bytes (null when it could not be read).
    pub content_sha256: Option<String>,
    /// The robot planned for (the trace's robot origin; the `--robot` override when given).
    pub robot: Option<String>,
    /// Planner method id (`m0` … `m3`, `no-smask`).
    pub method: String,
    /// SHA-256 of the settings as used (their canonical JSON).
    pub settings_sha256: String,
    /// The program's version.
    pub program_version: String,
    /// Why the scene could not be screened (null for a planned scene).
    pub error: Option<String>,
    /// Frames of the object trajectory.
    pub frames: Option<u32>,
    /// Grasp candidates (the funnel's `raw`).
    pub candidates: Option<u32>,
    /// Candidates passing every stage up to and including workspace (null: stage off).
    pub remaining_workspace: Option<u32>,
    /// … up to QGMM.
    pub remaining_qgmm: Option<u32>,
    /// … up to start IK.
    pub remaining_start_ik: Option<u32>,
    /// … up to end IK.
    pub remaining_end_ik: Option<u32>,
    /// … up to full IK.
    pub remaining_full_ik: Option<u32>,
    /// … up to the joint-limit margin.
    pub remaining_joint_limit: Option<u32>,
    /// … up to continuity.
    pub remaining_continuity: Option<u32>,
    /// … up to dynamics.
    pub remaining_dynamics: Option<u32>,
    /// … up to singularity.
    pub remaining_singularity: Option<u32>,
    /// … up to collision.
    pub remaining_collision: Option<u32>,
    /// Candidates whose verdict names workspace (null: stage off).
    pub rejected_workspace: Option<u32>,
    /// … QGMM.
    pub rejected_qgmm: Option<u32>,
    /// … start IK.
    pub rejected_start_ik: Option<u32>,
    /// … end IK.
    pub rejected_end_ik: Option<u32>,
    /// … full IK.
    pub rejected_full_ik: Option<u32>,
    /// … the joint-limit margin.
    pub rejected_joint_limit: Option<u32>,
    /// … continuity.
    pub rejected_continuity: Option<u32>,
    /// … dynamics.
    pub rejected_dynamics: Option<u32>,
    /// … singularity.
    pub rejected_singularity: Option<u32>,
    /// … collision.
    pub rejected_collision: Option<u32>,
    /// Candidates passing every hard stage.
    pub passed: Option<u32>,
    /// The selected candidate's id (null: none).
    pub selected: Option<u32>,
    /// Its execution-suitability score (Eq. 20).
    pub score: Option<f64>,
    /// Its grasp confidence.
    pub confidence: Option<f64>,
    /// The selection rule as the trace states it.
    pub selection_rule: Option<String>,
    /// The executed trajectory's mean AIRM to the target profile (Eq. 17).
    pub mean_airm: Option<f64>,
    /// Its minimum σ_min(J_s).
    pub min_sigma_min: Option<f64>,
    /// Its maximum κ(J_s).
    pub max_kappa: Option<f64>,
    /// Its largest joint step between frames (rad).
    pub max_joint_jump: Option<f64>,
    /// Mean TCP position change by the refinement (mm).
    pub pos_adj_mm: Option<f64>,
    /// Mean TCP rotation change by the refinement (degrees).
    pub rot_adj_deg: Option<f64>,
    /// The executed time law: `video` or `retimed`.
    pub timing_law: Option<String>,
    /// Its duration (s).
    pub duration_s: Option<f64>,
    /// Its duration over the video's.
    pub slowdown: Option<f64>,
    /// A scene without a selection: the stage of its decisive rejection, the verdict of the
    /// candidate that got furthest through the gate (ties: highest confidence, then lowest id).
    pub first_failure_stage: Option<String>,
    /// That candidate's id.
    pub first_failure_candidate: Option<u32>,
    /// The measured value.
    pub first_failure_value: Option<f64>,
    /// The threshold it failed.
    pub first_failure_threshold: Option<f64>,
    /// The first failing frame.
    pub first_failure_frame: Option<u32>,
    /// What was measured.
    pub first_failure_quantity: Option<String>,
    /// The whole-scene diagnosis' finding ids, best first (empty: none ran).
    pub diagnosis: Vec<String>,
    /// The finding ids that would turn the scene feasible.
    pub diagnosis_fixes: Vec<String>,
    /// The scene's and the run's warnings.
    pub warnings: Vec<String>,
    /// Wall clock of loading and planning the scene (ms; the one non-deterministic column).
    pub elapsed_ms: f64,
}

/// One candidate of a screened scene (`--candidates`, docs/screen.md#candidates).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CandidateRow {
    /// The scene's [`ScreenRow::index`].
    pub index: u64,
    /// The scene file as listed.
    pub scene_path: String,
    /// The scene's id.
    pub scene_id: String,
    /// Candidate id (its position in the scene's grasps).
    pub candidate: u32,
    /// The grasp file's own id, when it gave one.
    pub source_id: Option<String>,
    /// Grasp confidence.
    pub confidence: f64,
    /// `passed` or `rejected`.
    pub verdict: String,
    /// The rejecting stage.
    pub stage: Option<String>,
    /// Its measured value.
    pub value: Option<f64>,
    /// Its threshold.
    pub threshold: Option<f64>,
    /// The first failing frame.
    pub frame: Option<u32>,
    /// What was measured.
    pub quantity: Option<String>,
    /// Execution-suitability score (survivors).
    pub score: Option<f64>,
    /// True for the selected candidate.
    pub selected: bool,
    /// Peak joint speed over the velocity limit at the video's timing.
    pub peak_speed_ratio: Option<f64>,
    /// Retimed duration over the video's (`timing.mode: retime`).
    pub slowdown: Option<f64>,
}

/// What every scene of a batch is planned with.
#[derive(Debug)]
pub struct ScreenConfig<'a> {
    /// Settings.
    pub settings: &'a Settings,
    /// Where the settings came from (error messages).
    pub settings_src: &'a str,
    /// Planner method (m3's mask: the heuristic provider).
    pub method: Method,
    /// A robot that replaces every scene's (`--robot`): a shipped name or a URDF path.
    pub robot: Option<RobotFile>,
    /// Where robot meshes are found.
    pub mesh_search: &'a MeshSearch,
}

/// A scene to screen: its position in the full list and its file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ScreenInput {
    /// Position in the full, ordered input list.
    pub index: u64,
    /// The scene file.
    pub path: PathBuf,
}

/// The ordered scene list of `inputs` (docs/screen.md): a directory gives every `.{ext}` file
/// below it (sorted by path), a glob pattern (`*`, `?`, `[`) its matching files (sorted), a
/// file itself; a file listed twice keeps its first position. An input naming nothing is bad
/// input (named `INPUT`).
pub fn expand_inputs(inputs: &[String], ext: &str) -> Result<Vec<PathBuf>> {
    let bad =
        |input: &str, why: &str| Error::invalid("command line", "INPUT", format!("{input}: {why}"));
    let mut out = Vec::new();
    let mut seen = std::collections::BTreeSet::new();
    let mut push = |p: PathBuf, out: &mut Vec<PathBuf>| {
        if seen.insert(p.clone()) {
            out.push(p);
        }
    };
    for input in inputs {
        let p = Path::new(input);
        let mut found = Vec::new();
        if p.is_dir() {
            walk(p, ext, &mut found).map_err(|source| Error::Io {
                action: "reading",
                path: p.to_path_buf(),
                source,
            })?;
            if found.is_empty() {
                return Err(bad(input, &format!("a directory with no .{ext} file")));
            }
        } else if p.exists() {
            found.push(p.to_path_buf());
        } else if input.contains(['*', '?', '[']) {
            glob_files(input, &mut found).map_err(|why| bad(input, &why))?;
            if found.is_empty() {
                return Err(bad(input, "the pattern matches no file"));
            }
        } else {
            return Err(bad(input, "no such file or directory"));
        }
        found.sort();
        for f in found {
            push(f, &mut out);
        }
    }
    Ok(out)
}

fn walk(dir: &Path, ext: &str, out: &mut Vec<PathBuf>) -> std::io::Result<()> {
    for e in std::fs::read_dir(dir)? {
        let p = e?.path();
        if p.is_dir() {
            walk(&p, ext, out)?;
        } else if p.extension().is_some_and(|x| x == ext) {
            out.push(p);
        }
    }
    Ok(())
}

/// The files matching a glob pattern (the `glob` crate's syntax: `*`, `?`, `[…]`, `**`).
fn glob_files(pattern: &str, out: &mut Vec<PathBuf>) -> std::result::Result<(), String> {
    let paths = glob::glob(pattern).map_err(|e| format!("not a glob pattern: {e}"))?;
    out.extend(
        paths
            .filter_map(std::result::Result::ok)
            .filter(|p| p.is_file()),
    );
    Ok(())
}

/// The SHA-256 of `settings`' canonical JSON (the `settings_sha256` column).
pub fn settings_sha256(settings: &Settings) -> String {
    crate::io::sha256_hex(
        serde_json::to_string(settings)
            .unwrap_or_default()
            .as_bytes(),
    )
}

/// Metadata keys of every screening table (docs/screen.md#metadata).
pub mod keys {
    /// The schema id ([`super::SCHEMA`]).
    pub const SCHEMA: &str = "physv2a.schema";
    /// `results` or `candidates`.
    pub const TABLE: &str = "physv2a.table";
    /// The run key ([`super::run_key`]).
    pub const RUN: &str = "physv2a.run_key";
    /// The shard, `K/N`.
    pub const SHARD: &str = "physv2a.shard";
    /// The method id.
    pub const METHOD: &str = "physv2a.method";
    /// The settings' JSON.
    pub const SETTINGS: &str = "physv2a.settings";
    /// The robot override's JSON (empty: none).
    pub const ROBOT: &str = "physv2a.robot_override";
    /// The program's version.
    pub const VERSION: &str = "physv2a.program_version";
}

/// What makes two screenings' rows interchangeable: the settings' hash, the method and the
/// robot override (SHA-256 of the three).
pub fn run_key(settings: &Settings, method: Method, robot: Option<&RobotFile>) -> String {
    let robot = robot.map(|r| serde_json::to_string(r).unwrap_or_default());
    crate::io::sha256_hex(
        format!(
            "{}\u{0}{}\u{0}{}",
            settings_sha256(settings),
            method.as_str(),
            robot.as_deref().unwrap_or("")
        )
        .as_bytes(),
    )
}

/// The key-value metadata of a table of `kind` (`results` or `candidates`).
pub fn table_metadata(
    kind: &str,
    settings: &Settings,
    method: Method,
    robot: Option<&RobotFile>,
    shard: Shard,
) -> std::collections::BTreeMap<String, String> {
    std::collections::BTreeMap::from([
        (keys::SCHEMA.to_owned(), SCHEMA.to_owned()),
        (keys::TABLE.to_owned(), kind.to_owned()),
        (keys::RUN.to_owned(), run_key(settings, method, robot)),
        (keys::SHARD.to_owned(), shard.to_string()),
        (keys::METHOD.to_owned(), method.as_str().to_owned()),
        (
            keys::SETTINGS.to_owned(),
            serde_json::to_string(settings).unwrap_or_default(),
        ),
        (
            keys::ROBOT.to_owned(),
            robot
                .map(|r| serde_json::to_string(r).unwrap_or_default())
                .unwrap_or_default(),
        ),
        (
            keys::VERSION.to_owned(),
            env!("CARGO_PKG_VERSION").to_owned(),
        ),
    ])
}

/// A shared planning context per robot entry, URDF directory and table height.
type Slot = Arc<Mutex<Option<Arc<PlanContext>>>>;

/// The contexts of one batch, built on first use and shared by the scenes that need them.
#[derive(Debug, Default)]
pub struct Contexts {
    slots: Mutex<Vec<(String, Slot)>>,
}

impl Contexts {
    /// The context for `scene` (read from `dir`, named `src` in errors) under `settings`,
    /// whose robots' meshes are found through `search`. One `Contexts` serves one settings
    /// value and one search path (a context holds what the settings sampled: the shell, the
    /// QGMM prior, the home). A failed build is not cached: the next scene with the same robot
    /// tries again and names its own file. A URDF file's modification time is part of the key,
    /// so an edited URDF is read again.
    pub fn get(
        &self,
        scene: &Scene,
        dir: &Path,
        src: &str,
        settings: &Settings,
        settings_src: &str,
        search: &MeshSearch,
    ) -> Result<Arc<PlanContext>> {
        let r = &scene.file.robot;
        // A relative URDF resolves against the scene's directory: part of the key.
        let (dir_key, stamp) = match r.urdf.as_deref() {
            Some(u) => {
                let path = if Path::new(u).is_relative() {
                    dir.join(u)
                } else {
                    PathBuf::from(u)
                };
                let stamp = std::fs::metadata(&path)
                    .and_then(|m| m.modified())
                    .ok()
                    .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
                    .map_or(0, |d| d.as_nanos());
                (path.display().to_string(), stamp)
            }
            None => (String::new(), 0),
        };
        let key = format!(
            "{}\u{0}{dir_key}\u{0}{stamp}\u{0}{}",
            serde_json::to_string(r).unwrap_or_default(),
            settings.table_z.unwrap_or(scene.file.table_z).to_bits()
        );
        let slot = {
            let mut slots = self
                .slots
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner);
            match slots.iter().find(|(k, _)| *k == key) {
                Some((_, s)) => Arc::clone(s),
                None => {
                    let s = Slot::default();
                    slots.push((key, Arc::clone(&s)));
                    s
                }
            }
        };
        let mut guard = slot
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        if let Some(ctx) = &*guard {
            // Obstacle ids the settings turn off must be this scene's too.
            plan::collision::checked_obstacles(scene, settings, settings_src)?;
            return Ok(Arc::clone(ctx));
        }
        let ctx = Arc::new(PlanContext::load(
            scene,
            dir,
            src,
            settings,
            settings_src,
            search,
        )?);
        *guard = Some(Arc::clone(&ctx));
        Ok(ctx)
    }
}

/// A row for a scene that could not be screened.
fn error_row(
    input: &ScreenInput,
    cfg: &ScreenConfig<'_>,
    settings_hash: &str,
    content: Option<String>,
    scene: Option<&Scene>,
    error: String,
    elapsed_ms: f64,
) -> ScreenRow {
    let mut row = empty_row(input, cfg, settings_hash, content, elapsed_ms);
    row.scene_id = scene.map(|s| s.id.clone());
    row.frames = scene.map(|s| count(s.times.len()));
    row.candidates = scene.map(|s| count(s.grasps.len()));
    row.warnings = scene.map(|s| s.warnings.clone()).unwrap_or_default();
    row.error = Some(error);
    row
}

fn count(n: usize) -> u32 {
    u32::try_from(n).unwrap_or(u32::MAX)
}

fn empty_row(
    input: &ScreenInput,
    cfg: &ScreenConfig<'_>,
    settings_hash: &str,
    content: Option<String>,
    elapsed_ms: f64,
) -> ScreenRow {
    ScreenRow {
        index: input.index,
        scene_path: input.path.display().to_string(),
        content_sha256: content,
        robot: cfg
            .robot
            .as_ref()
            .and_then(|r| r.name.clone().or(r.urdf.clone())),
        method: cfg.method.as_str().to_owned(),
        settings_sha256: settings_hash.to_owned(),
        program_version: env!("CARGO_PKG_VERSION").to_owned(),
        elapsed_ms,
        ..ScreenRow::default()
    }
}

impl ScreenRow {
    /// The `remaining_<stage>` and `rejected_<stage>` columns of `stage`.
    fn stage_columns(&mut self, stage: StageId) -> (&mut Option<u32>, &mut Option<u32>) {
        match stage {
            StageId::Workspace => (&mut self.remaining_workspace, &mut self.rejected_workspace),
            StageId::Qgmm => (&mut self.remaining_qgmm, &mut self.rejected_qgmm),
            StageId::StartIk => (&mut self.remaining_start_ik, &mut self.rejected_start_ik),
            StageId::EndIk => (&mut self.remaining_end_ik, &mut self.rejected_end_ik),
            StageId::FullIk => (&mut self.remaining_full_ik, &mut self.rejected_full_ik),
            StageId::JointLimit => (
                &mut self.remaining_joint_limit,
                &mut self.rejected_joint_limit,
            ),
            StageId::Continuity => (
                &mut self.remaining_continuity,
                &mut self.rejected_continuity,
            ),
            StageId::Dynamics => (&mut self.remaining_dynamics, &mut self.rejected_dynamics),
            StageId::Singularity => (
                &mut self.remaining_singularity,
                &mut self.rejected_singularity,
            ),
            StageId::Collision => (&mut self.remaining_collision, &mut self.rejected_collision),
        }
    }

    /// The row of a planned scene.
    pub fn of_trace(
        input: &ScreenInput,
        cfg: &ScreenConfig<'_>,
        settings_hash: &str,
        content: Option<String>,
        trace: &Trace,
        elapsed_ms: f64,
    ) -> Self {
        let mut row = empty_row(input, cfg, settings_hash, content, elapsed_ms);
        row.scene_id = Some(trace.scene_id.clone());
        row.robot = Some(trace.robot.origin.clone());
        row.frames = Some(count(trace.times.len()));
        row.candidates = Some(count(trace.candidates.len()));
        for f in &trace.funnel {
            if let Some(st) = StageId::ALL.iter().find(|s| s.as_str() == f.stage) {
                *row.stage_columns(*st).0 = Some(count(f.remaining));
                *row.stage_columns(*st).1 = Some(0);
            }
        }
        let mut passed = 0;
        for c in &trace.candidates {
            match c.verdict.stage() {
                Some(st) => {
                    let r = row.stage_columns(st).1;
                    *r = Some(r.unwrap_or(0) + 1);
                }
                None => passed += 1,
            }
        }
        row.passed = Some(passed);
        if let Some(c) = trace.selected_candidate() {
            row.selected = Some(count(c.id));
            row.score = c.score;
            row.confidence = Some(c.confidence);
        }
        row.selection_rule = Some(trace.selection_rule.clone());
        if let Some(m) = &trace.metrics {
            row.mean_airm = Some(m.mean_airm);
            row.min_sigma_min = Some(m.min_sigma_min);
            row.max_kappa = Some(m.max_kappa);
            row.max_joint_jump = Some(m.max_joint_jump);
            row.pos_adj_mm = Some(m.pos_adj_mm);
            row.rot_adj_deg = Some(m.rot_adj_deg);
        }
        if let Some(n) = trace.executed_joints().map(<[_]>::len).filter(|n| *n >= 2) {
            match trace.executed_retiming() {
                Some(r) => {
                    row.timing_law = Some("retimed".into());
                    row.duration_s = Some(r.duration_s);
                    row.slowdown = Some(r.slowdown);
                }
                None => {
                    row.timing_law = Some("video".into());
                    row.duration_s = trace
                        .times
                        .get(n - 1)
                        .zip(trace.times.first())
                        .map(|(b, a)| b - a);
                    row.slowdown = Some(1.0);
                }
            }
        }
        if trace.selected.is_none()
            && let Some((
                c,
                Verdict::Rejected {
                    stage,
                    value,
                    threshold,
                    frame,
                    quantity,
                },
            )) = decisive_rejection(trace).map(|c| (c.id, &c.verdict))
        {
            row.first_failure_stage = Some(stage.as_str().to_owned());
            row.first_failure_candidate = Some(count(c));
            row.first_failure_value = Some(*value);
            row.first_failure_threshold = Some(*threshold);
            row.first_failure_frame = frame.map(count);
            row.first_failure_quantity = Some(quantity.clone());
        }
        if let Some(d) = &trace.diagnosis {
            row.diagnosis = d.findings.iter().map(|f| f.id.clone()).collect();
            row.diagnosis_fixes = d
                .findings
                .iter()
                .filter(|f| f.would_fix)
                .map(|f| f.id.clone())
                .collect();
        }
        row.warnings = trace.warnings.clone();
        row
    }
}

/// The candidate that got furthest through the gate among the rejected: its verdict's stage
/// is the latest in gate order; ties go to the highest confidence, then the lowest id.
fn decisive_rejection(trace: &Trace) -> Option<&crate::plan::CandidateTrace> {
    let rank = |s: StageId| StageId::ALL.iter().position(|x| *x == s).unwrap_or(0);
    trace
        .candidates
        .iter()
        .filter_map(|c| c.verdict.stage().map(|st| (c, rank(st))))
        .max_by(|a, b| {
            a.1.cmp(&b.1)
                .then(a.0.confidence.total_cmp(&b.0.confidence))
                .then(b.0.id.cmp(&a.0.id))
        })
        .map(|(c, _)| c)
}

/// The candidate rows of a planned scene.
pub fn candidate_rows(input: &ScreenInput, trace: &Trace) -> Vec<CandidateRow> {
    trace
        .candidates
        .iter()
        .map(|c| {
            let (verdict, stage, value, threshold, frame, quantity) = match &c.verdict {
                Verdict::Passed => ("passed", None, None, None, None, None),
                Verdict::Rejected {
                    stage,
                    value,
                    threshold,
                    frame,
                    quantity,
                } => (
                    "rejected",
                    Some(stage.as_str().to_owned()),
                    Some(*value),
                    Some(*threshold),
                    frame.map(count),
                    Some(quantity.clone()),
                ),
            };
            CandidateRow {
                index: input.index,
                scene_path: input.path.display().to_string(),
                scene_id: trace.scene_id.clone(),
                candidate: count(c.id),
                source_id: c.source_id.clone(),
                confidence: c.confidence,
                verdict: verdict.to_owned(),
                stage,
                value,
                threshold,
                frame,
                quantity,
                score: c.score,
                selected: trace.selected == Some(c.id),
                peak_speed_ratio: c.features.peak_speed_ratio,
                slowdown: c
                    .dynamics
                    .as_ref()
                    .and_then(|d| d.retime.as_ref())
                    .map(|r| r.slowdown),
            }
        })
        .collect()
}

/// Screens one scene: its row, and its candidates' rows when `with_candidates`.
pub fn screen_one(
    input: &ScreenInput,
    cfg: &ScreenConfig<'_>,
    contexts: &Contexts,
    settings_hash: &str,
    with_candidates: bool,
) -> (ScreenRow, Vec<CandidateRow>) {
    let start = std::time::Instant::now();
    let ms = |s: std::time::Instant| s.elapsed().as_secs_f64() * 1e3;
    let src = input.path.display().to_string();
    let bytes = match crate::io::read_bytes(&input.path) {
        Ok(b) => b,
        Err(e) => {
            let msg = e.to_string();
            return (
                error_row(input, cfg, settings_hash, None, None, msg, ms(start)),
                Vec::new(),
            );
        }
    };
    let content = Some(crate::io::sha256_hex(&bytes));
    let parsed = std::str::from_utf8(&bytes)
        .map_err(|e| Error::invalid(&src, "", format!("not UTF-8 text: {e}")))
        .and_then(|text| Scene::parse(text, &src));
    let mut scene = match parsed {
        Ok(s) => s,
        Err(e) => {
            let row = error_row(
                input,
                cfg,
                settings_hash,
                content,
                None,
                e.to_string(),
                ms(start),
            );
            return (row, Vec::new());
        }
    };
    if let Some(r) = &cfg.robot {
        scene.file.robot = r.clone();
    }
    let dir = input.path.parent().unwrap_or(Path::new(".")).to_path_buf();
    let planned = contexts
        .get(
            &scene,
            &dir,
            &src,
            cfg.settings,
            cfg.settings_src,
            cfg.mesh_search,
        )
        .and_then(|ctx| {
            // A row reads no display data: σ_min and κ are measured where the singularity
            // stage needs them only.
            let mut planner = ctx.planner(cfg.settings)?;
            planner.detail = crate::plan::TraceDetail::Verdicts;
            planner.run_with_mask(&scene, cfg.method, None)
        });
    match planned {
        Ok(trace) => {
            let cands = if with_candidates {
                candidate_rows(input, &trace)
            } else {
                Vec::new()
            };
            let row = ScreenRow::of_trace(input, cfg, settings_hash, content, &trace, ms(start));
            (row, cands)
        }
        Err(e) => {
            let row = error_row(
                input,
                cfg,
                settings_hash,
                content,
                Some(&scene),
                e.to_string(),
                ms(start),
            );
            (row, Vec::new())
        }
    }
}

/// Screens `inputs` in parallel (rayon), returning their rows in input order. `tick` is
/// called once per finished scene (progress).
pub fn screen(
    inputs: &[ScreenInput],
    cfg: &ScreenConfig<'_>,
    contexts: &Contexts,
    with_candidates: bool,
    tick: &(dyn Fn(&ScreenRow) + Sync),
) -> Vec<(ScreenRow, Vec<CandidateRow>)> {
    let hash = settings_sha256(cfg.settings);
    inputs
        .par_iter()
        .map(|i| {
            let out = screen_one(i, cfg, contexts, &hash, with_candidates);
            tick(&out.0);
            out
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_specs() {
        assert_eq!(Shard::parse("0/1", "--shard").ok(), Some(Shard::ALL));
        assert_eq!(
            Shard::parse(" 2/3 ", "--shard").ok(),
            Some(Shard { k: 2, n: 3 })
        );
        for bad in [
            "3/2",
            "2/2",
            "0/0",
            "a/b",
            "1",
            "-1/3",
            "1/-3",
            "",
            "1/2/3",
            "0/1000001",
        ] {
            let e = Shard::parse(bad, "--shard").err().map(|e| e.to_string());
            assert!(
                e.as_deref()
                    .is_some_and(|m| m.contains("--shard") && m.contains(bad.trim())),
                "{bad}: {e:?}"
            );
        }
    }

    #[test]
    fn shards_partition_the_list() {
        let n = 7;
        for i in 0..100u64 {
            let owners: Vec<u64> = (0..n).filter(|k| Shard { k: *k, n }.holds(i)).collect();
            assert_eq!(owners, vec![i % n]);
        }
    }
}
