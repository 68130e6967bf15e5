//! `physv2a run`, `demo`, `settings`, `scene validate|synth`.

use std::path::{Path, PathBuf};

use anyhow::{Context as _, Result};
use clap::{Args, Subcommand, ValueEnum};
use serde_json::json;

use super::bad;
use physv2a::plan::{self, Method, Planner, Settings, Trace};
use physv2a::scene::{Scene, synth};

#[derive(Clone, Copy, Debug, ValueEnum)]
pub(crate) enum MethodArg {
    M0,
    M1,
    M2,
}

impl From<MethodArg> for Method {
    fn from(m: MethodArg) -> Self {
        match m {
            MethodArg::M0 => Self::M0,
            MethodArg::M1 => Self::M1,
            MethodArg::M2 => Self::M2,
        }
    }
}

#[derive(Args, Debug)]
pub(crate) struct RunArgs {
    /// Scene file (JSON).
    pub(crate) scene: PathBuf,
    /// Planner method.
    #[arg(long, value_enum, default_value_t = MethodArg::M2)]
    pub(crate) method: MethodArg,
    /// Evaluate every stage for every candidate (all reasons at once).
    #[arg(long)]
    pub(crate) all_stages: bool,
    /// Settings file (JSON, any subset of fields).
    #[arg(long)]
    pub(crate) settings: Option<PathBuf>,
    /// Show one candidate in full.
    #[arg(long)]
    pub(crate) candidate: Option<usize>,
    /// Write the complete trace (JSON) to this file.
    #[arg(long)]
    pub(crate) trace: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    pub(crate) json: bool,
    /// Save a Rerun recording (.rrd) of the run.
    #[arg(long)]
    pub(crate) record: Option<PathBuf>,
    /// Live viewer options.
    #[command(flatten)]
    pub(crate) viewer: super::record_cmd::ViewerArgs,
    /// Export the selected joint trajectory (needs --out): ROS 2 JointTrajectory (JSON, or YAML
    /// when FILE ends in .yaml/.yml), CSV + JSON sidecar, or RealMan movej_canfd JSON lines.
    #[arg(long, value_enum, requires = "out")]
    pub(crate) export: Option<ExportArg>,
    /// Output file of --export.
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    /// RealMan export: send period in ms (high-follow needs ≤ 10).
    #[arg(long, default_value_t = 10.0)]
    pub(crate) period_ms: f64,
    /// Put an S-Mask into the trace and the recording: `heuristic`, `vlm`, or a mask FILE.
    #[arg(long)]
    pub(crate) smask: Option<String>,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub(crate) enum ExportArg {
    Ros2,
    Csv,
    Realman,
}

fn export(
    trace: &Trace,
    model: &physv2a::robot::Model,
    kind: ExportArg,
    out: &Path,
    period_ms: f64,
) -> Result<()> {
    let Some(c) = trace.selected_candidate() else {
        anyhow::bail!(
            "--export: nothing to export: no candidate was selected ({})",
            trace.selection_rule
        );
    };
    let Some(joints) = &c.joints else {
        anyhow::bail!(
            "--export: the selected candidate #{} has no joint trajectory",
            c.id
        );
    };
    let n = joints.len();
    let traj = physv2a::export::JointTrajectory {
        joint_names: &trace.robot.joint_names,
        times: &trace.times[..n],
        positions: joints,
        limits: model.joints.iter().map(|j| (j.lower, j.upper)).collect(),
        prismatic: model
            .joints
            .iter()
            .map(|j| j.kind == physv2a::robot::JointKind::Prismatic)
            .collect(),
    };
    let name = out.display().to_string();
    match kind {
        ExportArg::Ros2 => {
            let msg = physv2a::export::write_ros2(&traj)?;
            let yaml = name.ends_with(".yaml") || name.ends_with(".yml");
            let text = if yaml {
                msg.to_yaml()
            } else {
                serde_json::to_string_pretty(&msg)?
            };
            physv2a::io::write_atomic(out, text.as_bytes())?;
        }
        ExportArg::Csv => {
            let prov = serde_json::json!({"scene": trace.scene_id, "candidate": c.id, "source_id": c.source_id, "robot": trace.robot.origin, "tip": trace.robot.tip, "base_frame": model.root_link, "method": trace.method.as_str()});
            let side = out.with_extension("json");
            if side == out {
                return Err(bad(format!(
                    "--out {name}: the CSV's JSON sidecar is written to the same name with a .json extension, which is the CSV file itself; name the CSV file e.g. {}",
                    out.with_extension("csv").display()
                )));
            }
            let (csv, sidecar) = physv2a::export::write_csv(&traj, &prov)?;
            physv2a::io::write_atomic(out, csv.as_bytes())?;
            physv2a::io::write_atomic(&side, serde_json::to_string_pretty(&sidecar)?.as_bytes())?;
        }
        ExportArg::Realman => {
            let o = physv2a::export::RealmanOptions {
                period_s: period_ms * 1e-3,
                ..Default::default()
            };
            let lines = physv2a::export::write_realman(&traj, &o)?;
            physv2a::io::write_atomic(out, lines.as_bytes())?;
        }
    }
    eprintln!("exported candidate #{} ({} waypoints) to {name}", c.id, n);
    Ok(())
}

#[derive(Subcommand, Debug)]
pub(crate) enum SceneCmd {
    /// Validate a scene file and report what it holds.
    Validate {
        /// Scene file.
        file: PathBuf,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Build a scene from upstream perception files: a FoundationPose/BundleSDF `ob_in_cam`
    /// folder + camera-to-base transform + fps, and GraspGen YAML or graspnet/AnyGrasp .npy grasps.
    Import(ImportArgs),
    /// Generate a synthetic tabletop scene (book, bowl, peg, tray).
    Synth {
        /// Task id.
        #[arg(long)]
        task: String,
        /// Seed.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Output file.
        #[arg(long)]
        out: PathBuf,
    },
}

#[derive(Args, Debug)]
pub(crate) struct ImportArgs {
    /// Folder of `T_cam_obj` 4×4 text files (FoundationPose/BundleSDF `ob_in_cam/`).
    #[arg(long)]
    object_poses: PathBuf,
    /// Frame rate of the pose files (frames are ordered by file name).
    #[arg(long)]
    fps: f64,
    /// `base_from_camera`: 4×4 text, or JSON/YAML {translation, rotation_xyzw, parent, child}.
    #[arg(long)]
    cam_to_base: PathBuf,
    /// GraspGen `isaac_grasp` YAML (gripper base poses, +z approach, +x closing).
    #[arg(long, conflicts_with = "graspnet")]
    graspgen: Option<PathBuf>,
    /// GraspGen gripper depth base → TCP (m; franka_panda 0.10527314).
    #[arg(long, default_value_t = 0.10527314)]
    gripper_depth: f64,
    /// graspnetAPI/AnyGrasp `.npy` (N×17; +x approach, +y closing, centre origin; camera frame).
    #[arg(long, conflicts_with = "contact_graspnet")]
    graspnet: Option<PathBuf>,
    /// Contact-GraspNet `predictions_*.npz`, unsegmented (key -1; panda_hand base, +z approach,
    /// +x closing, TCP 0.1034 m along z; camera frame).
    #[arg(long, conflicts_with = "graspgen")]
    contact_graspnet: Option<PathBuf>,
    /// Frame of the grasps: `object` (GraspGen mesh demo default) or `camera`.
    #[arg(long)]
    grasp_frame: Option<String>,
    /// With camera-frame grasps: the frame index whose camera image they were predicted on.
    #[arg(long, default_value_t = 0)]
    grasp_camera_frame: usize,
    /// Robot of the scene.
    #[arg(long, default_value = "rm75")]
    robot: String,
    /// Task instruction text.
    #[arg(long, default_value = "")]
    instruction: String,
    /// Output scene file.
    #[arg(long)]
    out: PathBuf,
}

fn import(a: &ImportArgs) -> Result<()> {
    use physv2a::scene::import;
    if !(a.fps.is_finite() && a.fps > 0.0) {
        return Err(bad(format!(
            "--fps: {} is not a positive frame rate",
            a.fps
        )));
    }
    let base_from_cam = import::load_extrinsics(&a.cam_to_base)?;
    let (_names, cam_from_obj) = import::load_ob_in_cam(&a.object_poses)?;
    let object: Vec<physv2a::math::Pose> =
        cam_from_obj.iter().map(|p| base_from_cam.mul(p)).collect();
    let (grasps, default_frame) = match (&a.graspgen, &a.graspnet, &a.contact_graspnet) {
        (Some(p), None, None) => (import::load_graspgen_yaml(p, a.gripper_depth)?, "object"),
        (None, Some(p), None) => (import::load_graspnet_npy(p)?, "camera"),
        (None, None, Some(p)) => (import::load_contact_graspnet_npz(p)?, "camera"),
        (None, None, None) => (Vec::new(), "object"),
        _ => {
            return Err(bad(
                "give one of --graspgen, --graspnet or --contact-graspnet",
            ));
        }
    };
    let frame = a.grasp_frame.as_deref().unwrap_or(default_frame);
    let k = a.grasp_camera_frame;
    if k >= object.len() {
        return Err(bad(format!(
            "--grasp-camera-frame: {k} is past the last frame ({})",
            object.len() - 1
        )));
    }
    // Canonical grasps at frame 0 in the base frame.
    let to_base = |g: &physv2a::math::Pose| -> Result<physv2a::math::Pose> {
        Ok(match frame {
            "object" => object[0].mul(g),
            "camera" => object[0].mul(&cam_from_obj[k].inverse()).mul(g),
            other => {
                return Err(bad(format!(
                    "--grasp-frame: \"{other}\" is not object or camera"
                )));
            }
        })
    };
    let mut gfiles = Vec::with_capacity(grasps.len());
    for g in &grasps {
        gfiles.push(physv2a::scene::GraspFile {
            pose: physv2a::scene::PoseFile::from_pose(&to_base(&g.pose)?),
            confidence: g.confidence,
            width_m: g.width_m,
            source_id: Some(g.source_id.clone()),
        });
    }
    // The robot: a shipped name, or a URDF file (stored as an absolute path, since the scene
    // may be read from another directory).
    let robot_file = if physv2a::robot::SHIPPED_NAMES.contains(&a.robot.as_str()) {
        physv2a::scene::RobotFile {
            name: Some(a.robot.clone()),
            ..Default::default()
        }
    } else if Path::new(&a.robot).is_file() {
        let abs = std::fs::canonicalize(&a.robot)
            .map_err(|e| bad(format!("--robot: {}: {e}", a.robot)))?;
        physv2a::scene::RobotFile {
            urdf: Some(abs.display().to_string()),
            ..Default::default()
        }
    } else {
        return Err(bad(format!(
            "--robot: \"{}\" is neither a shipped robot ({}) nor a URDF file",
            a.robot,
            physv2a::robot::SHIPPED_NAMES.join(", ")
        )));
    };
    let file = physv2a::scene::SceneFile {
        schema_version: physv2a::scene::SCHEMA_VERSION,
        id: a.out.file_stem().map(|s| s.to_string_lossy().into_owned()),
        robot: robot_file,
        table_z: 0.0,
        trajectory: object
            .iter()
            .enumerate()
            .map(|(i, p)| physv2a::scene::TrajectoryFrameFile {
                t: i as f64 / a.fps,
                pose: physv2a::scene::PoseFile::from_pose(p),
            })
            .collect(),
        grasps: gfiles,
        task: physv2a::scene::TaskFile {
            instruction: a.instruction.clone(),
            ..Default::default()
        },
    };
    // Validate through the same path as every scene (and `scene validate`) before writing.
    let out_src = a.out.display().to_string();
    let scene = Scene::from_file(file.clone(), &out_src, "imported")?;
    scene.robot_model(Path::new("."), &out_src)?;
    physv2a::io::write_atomic(&a.out, serde_json::to_string_pretty(&file)?.as_bytes())?;
    println!(
        "wrote {} ({} frames, {} grasps in the {frame} frame)",
        a.out.display(),
        file.trajectory.len(),
        file.grasps.len()
    );
    Ok(())
}

/// Loads settings from a file (or the defaults).
pub(crate) fn load_settings(path: Option<&Path>) -> Result<Settings> {
    match path {
        Some(p) => Ok(Settings::parse(
            &physv2a::io::read_text(p)?,
            &p.display().to_string(),
        )?),
        None => Ok(Settings::default()),
    }
}

/// Loads a scene and plans it.
pub(crate) fn plan_scene(
    scene: &Scene,
    scene_src: &str,
    base_dir: &Path,
    settings: &Settings,
    settings_src: &str,
    method: Method,
) -> Result<Trace> {
    let model = scene.robot_model(base_dir, scene_src)?;
    // Checks an explicit home against the robot, and computes (once per model) the automatic
    // one outside the gate's time, as the shell below.
    settings.ik.home.resolve(&model, settings_src)?;
    let (file, gmm) = plan::load_qgmm_named(&model, settings, settings_src)?;
    let shell = plan::Shell::sample(&model, settings.workspace.reach_samples, settings.seed);
    let planner = Planner {
        model: &model,
        gmm: &gmm,
        model_threshold: file.threshold,
        settings,
        shell,
    };
    Ok(planner.run(scene, method)?)
}

fn fmt_num(v: f64) -> String {
    if !v.is_finite() {
        format!("{v}")
    } else if v.abs() >= 1000.0 || (v != 0.0 && v.abs() < 1e-3) {
        format!("{v:.3e}")
    } else {
        format!("{v:.4}")
    }
}

pub(crate) fn summary_json(t: &Trace) -> serde_json::Value {
    let cands: Vec<_> = t
        .candidates
        .iter()
        .map(|c| {
            let (verdict, stage, value, threshold, frame, quantity) = match &c.verdict {
                plan::Verdict::Passed => ("passed", None, None, None, None, None),
                plan::Verdict::Rejected { stage, value, threshold, frame, quantity } => {
                    ("rejected", Some(stage.as_str()), Some(*value), Some(*threshold), *frame, Some(quantity.clone()))
                }
            };
            json!({
                "id": c.id,
                "confidence": c.confidence,
                "verdict": verdict,
                "stage": stage,
                "value": value,
                "threshold": threshold,
                "frame": frame,
                "quantity": quantity,
                "score": c.score,
                "failures": c.failures.iter().map(|f| json!({"stage": f.stage.as_str(), "value": f.value, "threshold": f.threshold, "frame": f.frame})).collect::<Vec<_>>(),
                "peak_speed_ratio": c.features.peak_speed_ratio,
            })
        })
        .collect();
    json!({
        "scene": t.scene_id,
        "method": t.method.as_str(),
        "funnel": t.funnel,
        "paper_funnel": t.paper_funnel,
        "candidates": cands,
        "selected": t.selected,
        "selection_rule": t.selection_rule,
        "diagnosis": t.diagnosis,
        "warnings": t.warnings,
        "timings_ms": t.timings_ms,
        "smask": t.smask.as_ref().map(|s| &s.mask),
    })
}

pub(crate) fn print_human(t: &Trace) {
    println!(
        "scene {} · method {} · robot {} (tip {}) · {} frames · {} candidates",
        t.scene_id,
        t.method.as_str(),
        t.robot.origin,
        t.robot.tip,
        t.times.len(),
        t.candidates.len()
    );
    let funnel: Vec<String> = t
        .funnel
        .iter()
        .map(|f| format!("{} {}", f.stage, f.remaining))
        .collect();
    println!("funnel: {}", funnel.join(" → "));
    let p = &t.paper_funnel;
    println!(
        "paper funnel: Raw {} · S-IK {} · E-IK {} · Full {} · Safe {} · Sel. {}",
        p.raw,
        p.s_ik,
        p.e_ik,
        p.full,
        p.safe,
        p.selected.map_or("-".into(), |i| format!("#{i}"))
    );
    if t.candidates.is_empty() {
        println!("no candidates: the scene has no grasps");
    } else {
        println!(
            "{:>4} {:>6}  {:<12} {:>12} {:>12} {:>6} {:>7}  quantity",
            "id", "conf", "verdict", "value", "threshold", "frame", "score"
        );
        for c in &t.candidates {
            let sel = if Some(c.id) == t.selected { "*" } else { " " };
            match &c.verdict {
                plan::Verdict::Passed => println!(
                    "{sel}{:>3} {:>6.3}  {:<12} {:>12} {:>12} {:>6} {:>7}",
                    c.id,
                    c.confidence,
                    "passed",
                    "",
                    "",
                    "",
                    c.score.map_or("-".into(), |s| format!("{s:.4}"))
                ),
                plan::Verdict::Rejected {
                    stage,
                    value,
                    threshold,
                    frame,
                    quantity,
                } => println!(
                    "{sel}{:>3} {:>6.3}  {:<12} {:>12} {:>12} {:>6} {:>7}  {quantity}",
                    c.id,
                    c.confidence,
                    stage.as_str(),
                    fmt_num(*value),
                    fmt_num(*threshold),
                    frame.map_or("-".into(), |f| f.to_string()),
                    "-"
                ),
            }
        }
    }
    match t.selected_candidate() {
        Some(c) => println!(
            "selected: #{} (confidence {:.3}{}) — {}",
            c.id,
            c.confidence,
            c.score.map_or(String::new(), |s| format!(", score {s:.4}")),
            t.selection_rule
        ),
        None => println!("selected: none — {}", t.selection_rule),
    }
    if let Some(d) = &t.diagnosis {
        println!("diagnosis: {}", d.summary);
        for f in &d.findings {
            println!(
                "  - {}: {}{}",
                f.id,
                f.description,
                f.passing_early_stages
                    .map_or(" (suspicion, untested)".into(), |n| format!(
                        " → {n} pass the early stages"
                    ))
            );
        }
    }
    for w in &t.warnings {
        println!("warning: {w}");
    }
    let tm: Vec<String> = t
        .timings_ms
        .iter()
        .map(|(k, v)| format!("{k} {v:.2}"))
        .collect();
    println!("timings (ms): {}", tm.join(", "));
}

pub(crate) fn run(a: &RunArgs) -> Result<()> {
    let mut settings = load_settings(a.settings.as_deref())?;
    if a.all_stages {
        settings.all_stages = true;
    }
    let src = a.scene.display().to_string();
    let scene = Scene::load(&a.scene)?;
    let base = a.scene.parent().unwrap_or(Path::new(".")).to_path_buf();
    let settings_src = a
        .settings
        .as_ref()
        .map_or("default settings".to_owned(), |p| p.display().to_string());
    let mut trace = plan_scene(
        &scene,
        &src,
        &base,
        &settings,
        &settings_src,
        a.method.into(),
    )?;
    let mask = a
        .smask
        .as_deref()
        .map(|spec| super::smask_cmd::resolve_mask(spec, &scene, &a.scene, &settings))
        .transpose()?;
    if let Some(m) = &mask {
        trace.smask = Some(physv2a::smask::SmaskTrace::new(
            &scene,
            m.clone(),
            settings.refinement.b_max,
        ));
    }
    if let Some(p) = &a.trace {
        physv2a::io::write_atomic(p, serde_json::to_string(&trace)?.as_bytes())?;
    }
    if let (Some(kind), Some(out)) = (a.export, &a.out) {
        let model = scene.robot_model(&base, &src)?;
        export(&trace, &model, kind, out, a.period_ms)?;
    }
    #[cfg(feature = "rerun")]
    if a.record.is_some() || a.viewer.serve || a.viewer.connect.is_some() || a.viewer.spawn {
        let mut session = physv2a::session::Session::new(
            &scene,
            &settings,
            a.method.into(),
            trace.timings_ms.clone(),
        );
        session.mask = mask.clone();
        super::record_cmd::emit(
            &trace,
            a.record.as_deref(),
            &session.recording_id(),
            &a.viewer,
        )?;
    }
    #[cfg(not(feature = "rerun"))]
    if a.record.is_some() {
        return Err(bad(
            "--record: this build has no Rerun support (built without the `rerun` feature)",
        ));
    }
    if let Some(id) = a.candidate {
        let c = trace.candidates.get(id).ok_or_else(|| {
            bad(format!(
                "--candidate: {id} is not a candidate id (the scene has {})",
                trace.candidates.len()
            ))
        })?;
        if a.json {
            println!("{}", serde_json::to_string(c)?);
        } else {
            println!(
                "candidate #{} (confidence {:.3}, source {:?}): {:?}",
                c.id, c.confidence, c.source_id, c.verdict
            );
            for s in &c.stages {
                println!(
                    "  {:<12} {:<6} value {:>12} threshold {:>12} frame {:>4}  {}",
                    s.stage.as_str(),
                    if s.passed { "pass" } else { "FAIL" },
                    fmt_num(s.value),
                    fmt_num(s.threshold),
                    s.frame.map_or("-".into(), |f| f.to_string()),
                    s.quantity
                );
            }
            println!("  features: {}", serde_json::to_string(&c.features)?);
        }
        return Ok(());
    }
    if a.json {
        println!("{}", serde_json::to_string(&summary_json(&trace))?);
    } else {
        print_human(&trace);
    }
    Ok(())
}

pub(crate) fn scene(cmd: SceneCmd) -> Result<()> {
    match cmd {
        SceneCmd::Validate { file, json } => {
            let s = Scene::load(&file)?;
            let src = file.display().to_string();
            let base = file.parent().unwrap_or(Path::new(".")).to_path_buf();
            let model = s.robot_model(&base, &src)?;
            if json {
                println!(
                    "{}",
                    serde_json::to_string(&json!({
                        "valid": true, "id": s.id, "frames": s.frames(), "grasps": s.grasps.len(),
                        "duration_s": s.times[s.times.len() - 1] - s.times[0], "robot": model.origin, "tip": model.tip_link,
                        "task": s.file.task.id, "warnings": s.warnings,
                    }))?
                );
            } else {
                println!(
                    "{src}: valid scene {} — {} frames over {:.2} s, {} grasp candidates, robot {} (tip {})",
                    s.id,
                    s.frames(),
                    s.times[s.times.len() - 1] - s.times[0],
                    s.grasps.len(),
                    model.origin,
                    model.tip_link
                );
                for w in &s.warnings {
                    println!("warning: {w}");
                }
            }
            Ok(())
        }
        SceneCmd::Import(a) => import(&a),
        SceneCmd::Synth { task, seed, out } => {
            let f = synth::generate(&task, seed).ok_or_else(|| {
                bad(format!(
                    "--task: \"{task}\" is not one of {}",
                    synth::TASKS.join(", ")
                ))
            })?;
            physv2a::io::write_atomic(&out, serde_json::to_string_pretty(&f)?.as_bytes())?;
            println!(
                "wrote {} ({} frames, {} grasps)",
                out.display(),
                f.trajectory.len(),
                f.grasps.len()
            );
            Ok(())
        }
    }
}

/// The shipped demo scene.
pub(crate) const DEMO_SCENE: &str = include_str!("../../assets/scenes/demo.json");

/// Runs the shipped demo scene; writes `sessions/demo.rrd` and `sessions/demo.session.json`.
pub(crate) fn demo(viewer: &super::record_cmd::ViewerArgs) -> Result<()> {
    let scene =
        Scene::parse(DEMO_SCENE, "assets/scenes/demo.json").context("the shipped demo scene")?;
    let settings = Settings::default();
    let mut trace = plan_scene(
        &scene,
        "assets/scenes/demo.json",
        Path::new("."),
        &settings,
        "default settings",
        Method::M2,
    )?;
    // The demo shows the heuristic S-Mask (offline, deterministic) and its bounds.
    let mask = physv2a::smask::suggest_heuristic(&scene)?;
    trace.smask = Some(physv2a::smask::SmaskTrace::new(
        &scene,
        mask.clone(),
        settings.refinement.b_max,
    ));
    print_human(&trace);
    let mut session =
        physv2a::session::Session::new(&scene, &settings, Method::M2, trace.timings_ms.clone());
    session.mask = Some(mask);
    let dir = Path::new("sessions");
    super::record_cmd::save_session_pair(
        &dir.join("demo.session.json"),
        &mut session,
        Some(&trace),
    )?;
    #[cfg(feature = "rerun")]
    super::record_cmd::emit(&trace, None, &session.recording_id(), viewer)?;
    #[cfg(not(feature = "rerun"))]
    let _ = viewer;
    println!("session: {}", dir.join("demo.session.json").display());
    Ok(())
}

/// Re-runs a saved session; the trace (without timings) is identical.
pub(crate) fn replay(
    path: &Path,
    record: Option<&Path>,
    trace_out: Option<&Path>,
    json: bool,
    viewer: &super::record_cmd::ViewerArgs,
) -> Result<()> {
    let session = super::record_cmd::load_session(path)?;
    let src = path.display().to_string();
    let scene = Scene::from_file(session.scene.clone(), &src, &session.scene_id)?;
    let base = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    let mut trace = plan_scene(&scene, &src, &base, &session.settings, &src, session.method)?;
    // The stored mask, as it was: no provider is called.
    if let Some(m) = &session.mask {
        trace.smask = Some(physv2a::smask::SmaskTrace::new(
            &scene,
            m.clone(),
            session.settings.refinement.b_max,
        ));
    }
    if let Some(p) = trace_out {
        physv2a::io::write_atomic(p, serde_json::to_string(&trace)?.as_bytes())?;
    }
    #[cfg(feature = "rerun")]
    {
        // Record the original run's timings so the replayed .rrd equals the original.
        let mut recorded = trace.clone();
        if !session.timings_ms.is_empty() {
            recorded.timings_ms = session.timings_ms.clone();
        }
        super::record_cmd::emit(&recorded, record, &session.recording_id(), viewer)?;
    }
    #[cfg(not(feature = "rerun"))]
    {
        let _ = viewer;
        if record.is_some() {
            return Err(bad("--record: this build has no Rerun support"));
        }
    }
    if json {
        println!("{}", serde_json::to_string(&summary_json(&trace))?);
    } else {
        print_human(&trace);
    }
    Ok(())
}

pub(crate) fn settings_cmd() -> Result<()> {
    println!("{}", serde_json::to_string_pretty(&Settings::default())?);
    Ok(())
}
