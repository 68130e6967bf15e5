//! The gate, score and methods on crafted and shipped scenes.

use crate::planning::plan_with;
use physv2a_core::math::{Mat3, Pose, Vec3};
use physv2a_core::plan::{self, Method, Settings, StageId, Trace, Verdict};
use physv2a_core::scene::{
    GraspFile, PoseFile, RobotFile, SCHEMA_VERSION, Scene, SceneFile, TaskFile, TrajectoryFrameFile,
};

fn scene_dir() -> std::path::PathBuf {
    std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../..")).join("assets/scenes")
}

fn down() -> Mat3 {
    Mat3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0)
}

/// An object moving 10 cm along +y over 20 frames at (0.35, y, 0.2), with the given grasps.
fn crafted(grasps: Vec<Pose>, waypoint_override: Option<(usize, Pose)>) -> Scene {
    let mut trajectory: Vec<TrajectoryFrameFile> = (0..20)
        .map(|i| TrajectoryFrameFile {
            t: i as f64 * 0.1,
            pose: PoseFile::from_pose(&Pose::from_translation(Vec3::new(
                0.35,
                -0.05 + 0.005 * i as f64,
                0.2,
            ))),
        })
        .collect();
    if let Some((i, p)) = waypoint_override {
        trajectory[i].pose = PoseFile::from_pose(&p);
    }
    let file = SceneFile {
        schema_version: SCHEMA_VERSION,
        id: Some("crafted".into()),
        robot: RobotFile {
            name: Some("rm75".into()),
            ..RobotFile::default()
        },
        table_z: 0.0,
        object: None,
        obstacles: Vec::new(),
        point_cloud: None,
        trajectory,
        grasps: grasps
            .iter()
            .map(|g| GraspFile {
                pose: PoseFile::from_pose(g),
                confidence: 0.5,
                width_m: None,
                source_id: None,
            })
            .collect(),
        task: TaskFile::default(),
    };
    Scene::from_file(file, "crafted.json", "crafted").unwrap()
}

fn top_down_grasp() -> Pose {
    Pose::new(down(), Vec3::new(0.35, -0.05, 0.2))
}

fn rejected_at(t: &Trace, id: usize) -> (StageId, f64, f64, Option<usize>) {
    match &t.candidates[id].verdict {
        Verdict::Rejected {
            stage,
            value,
            threshold,
            frame,
            ..
        } => (*stage, *value, *threshold, *frame),
        Verdict::Passed => panic!("candidate {id} passed: {:?}", t.candidates[id].stages),
    }
}

#[test]
fn a_reachable_crafted_candidate_passes_every_stage() {
    let t = plan_with(
        &crafted(vec![top_down_grasp()], None),
        &Settings::default(),
        Method::M2,
    );
    assert!(
        t.candidates[0].verdict.passed(),
        "{:?}",
        t.candidates[0].stages
    );
    assert_eq!(t.candidates[0].stages.len(), 10);
    assert_eq!(
        t.candidates[0].stages.last().unwrap().stage,
        physv2a_core::plan::StageId::Collision
    );
    assert_eq!(t.selected, Some(0));
    assert_eq!(t.candidates[0].joints.as_ref().unwrap().len(), 20);
}

#[test]
fn workspace_rejects_beyond_reach() {
    let far = Pose::new(down(), Vec3::new(1.2, 0.0, 0.2));
    let t = plan_with(&crafted(vec![far], None), &Settings::default(), Method::M2);
    let (s, v, th, f) = rejected_at(&t, 0);
    assert_eq!(s, StageId::Workspace);
    assert!(v > th && (th - t.robot.max_reach_m - 0.02).abs() < 1e-12);
    // The value is the extreme over every waypoint, at its frame.
    let d = t.candidates[0].stages[0].detail.as_ref().unwrap();
    assert_eq!(d.reach_m, Some(v));
    assert!(f.is_some_and(|f| f < t.candidates[0].tcp.len()));
}

#[test]
fn qgmm_rejects_a_rare_pose_inside_the_shell() {
    // Near the edge of the reach, the tool pointing back at the robot: inside the shell, far in
    // the QGMM's tail.
    let back = Mat3::new(0.0, 0.0, -1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0);
    let g = Pose::new(back, Vec3::new(0.70, 0.0, 0.25));
    let t = plan_with(&crafted(vec![g], None), &Settings::default(), Method::M2);
    let (s, v, th, f) = rejected_at(&t, 0);
    assert_eq!(s, StageId::Qgmm);
    assert!(v < th && th == t.qgmm_threshold);
    // The least likely waypoint.
    let ll = &t.candidates[0].log_likelihood;
    assert_eq!(Some(v), ll.iter().copied().reduce(f64::min));
    assert_eq!(ll[f.unwrap()], v);
    // With τ lowered, the same pose fails the start IK instead.
    let st = Settings {
        qgmm_threshold: Some(-1e9),
        ..Settings::default()
    };
    let t = plan_with(&crafted(vec![g], None), &st, Method::M2);
    let (s, v, th, f) = rejected_at(&t, 0);
    assert_eq!((s, f), (StageId::StartIk, Some(0)));
    assert!(v > th);
}

#[test]
fn end_and_full_ik_reject_unreachable_later_waypoints() {
    let st = Settings {
        qgmm_threshold: Some(-1e9),
        ..Settings::default()
    };
    let back = Mat3::new(0.0, 0.0, -1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0);
    // The object (and with it the TCP) turns to the unreachable pose at the last frame only.
    let g = top_down_grasp();
    let bad_obj = Pose::new(
        back * down().transpose(),
        Vec3::new(0.70, 0.0, 0.25) - back * down().transpose() * g.pos + Vec3::new(0.0, 0.0, 0.0),
    );
    // object_from_tcp = T_obj0⁻¹ G with T_obj0 = translation (0.35, −0.05, 0.2): TCP offset 0.
    let o = Pose::new(back * down().transpose(), Vec3::new(0.70, 0.0, 0.25));
    let _ = bad_obj;
    let t = plan_with(&crafted(vec![g], Some((19, o))), &st, Method::M2);
    let (s, _, _, f) = rejected_at(&t, 0);
    assert_eq!((s, f), (StageId::EndIk, Some(19)));
    let t = plan_with(&crafted(vec![g], Some((10, o))), &st, Method::M2);
    let (s, v, th, f) = rejected_at(&t, 0);
    assert_eq!((s, f), (StageId::FullIk, Some(10)));
    assert!(v > th);
}

#[test]
fn later_stages_reject_with_their_thresholds() {
    let sc = crafted(vec![top_down_grasp()], None);
    let cases = [
        (
            Settings {
                joint_limit_margin: 0.49,
                ..Settings::default()
            },
            StageId::JointLimit,
            0.49,
        ),
        (
            Settings {
                continuity_max_step_rad: 1e-6,
                ..Settings::default()
            },
            StageId::Continuity,
            1e-6,
        ),
        (
            Settings {
                kappa_safe: 1.0001,
                ..Settings::default()
            },
            StageId::Singularity,
            1.0001,
        ),
        (
            Settings {
                dynamics: physv2a_core::plan::settings::DynamicsSettings {
                    velocity: 1e-6,
                    ..Default::default()
                },
                ..Settings::default()
            },
            StageId::Dynamics,
            1e-6,
        ),
    ];
    for (st, stage, th) in cases {
        let t = plan_with(&sc, &st, Method::M2);
        let (s, v, thr, _) = rejected_at(&t, 0);
        assert_eq!(s, stage);
        let th = if stage == StageId::Dynamics {
            // The factor of the culprit joint's URDF velocity limit.
            let f = t.candidates[0].failures[0].detail.as_ref().unwrap();
            assert_eq!(
                f.measure,
                Some(physv2a_core::plan::stage::Quantity::Velocity)
            );
            f.bound.unwrap() * th
        } else {
            th
        };
        assert_eq!(thr, th);
        assert!(
            if stage == StageId::JointLimit {
                v < th
            } else {
                v > th
            },
            "{stage}: {v} vs {th}"
        );
        // Every earlier stage passed.
        let c = &t.candidates[0];
        assert!(
            c.stages
                .iter()
                .filter(|r| r.stage != stage)
                .all(|r| r.passed)
        );
        assert_eq!(t.selected, None);
    }
}

fn shipped(name: &str) -> Scene {
    Scene::load(&scene_dir().join(format!("{name}.json"))).unwrap()
}

#[test]
fn funnel_is_monotone_and_selection_is_the_best_survivor() {
    for name in ["book", "bowl", "peg", "tray", "demo"] {
        let t = plan_with(&shipped(name), &Settings::default(), Method::M2);
        for w in t.funnel.windows(2) {
            assert!(w[1].remaining <= w[0].remaining, "{name}: {:?}", t.funnel);
        }
        assert_eq!(t.funnel[0].remaining, 50);
        let survivors: Vec<_> = t.candidates.iter().filter(|c| c.verdict.passed()).collect();
        assert_eq!(survivors.len(), t.funnel.last().unwrap().remaining);
        if let Some(sel) = t.selected {
            let best = survivors
                .iter()
                .map(|c| c.score.unwrap())
                .fold(f64::NEG_INFINITY, f64::max);
            assert_eq!(t.candidates[sel].score.unwrap(), best);
            assert!(
                survivors
                    .iter()
                    .all(|c| c.score.unwrap() < best || c.id >= sel),
                "ties go to the lower id"
            );
            let terms = t.candidates[sel].score_terms.as_ref().unwrap();
            let w = Settings::default().weights;
            let sum = w.grasp * terms.grasp
                + w.reach * terms.reach
                + w.ik * terms.ik
                + w.margin * terms.margin
                + w.continuity * terms.continuity
                + w.manipulability * terms.manipulability;
            assert!((sum - terms.total).abs() < 1e-12);
        } else {
            assert!(survivors.is_empty());
        }
        let p = &t.paper_funnel;
        assert!(p.raw >= p.s_ik && p.s_ik >= p.e_ik && p.e_ik >= p.full && p.full >= p.safe);
    }
}

#[test]
fn every_stage_rejects_something_across_the_four_tasks() {
    let mut seen = std::collections::BTreeSet::new();
    for name in ["book", "bowl", "peg", "tray"] {
        let t = plan_with(&shipped(name), &Settings::default(), Method::M2);
        let mut stages = std::collections::BTreeSet::new();
        for c in &t.candidates {
            if let Some(s) = c.verdict.stage() {
                stages.insert(s);
                seen.insert(s);
            }
        }
        assert!(
            stages.len() >= 3,
            "{name}: rejections concentrated at {stages:?}"
        );
    }
    // Since the gate's IK resolves redundancy (null-space limit avoidance, least-squares
    // tracking), no candidate of the shipped scenes steps more than 0.35 rad between frames:
    // `continuity` rejects nothing there (it is exercised by
    // `later_stages_reject_with_their_thresholds`). Since the generator keeps each task's
    // furniture and start within the arm's reach, no shipped candidate fails `workspace` either
    // (exercised by `workspace_rejects_beyond_reach`). At the generator's pace (0.08 s a frame)
    // no shipped candidate exceeds the RM75's speed or torque limits: `dynamics` rejects at a
    // human demonstration's pace (`tests/core/dynamics.rs`). Every other stage rejects
    // something.
    for s in plan::gate::STAGE_ORDER.iter().map(|(id, _)| *id) {
        if ![StageId::Continuity, StageId::Workspace, StageId::Dynamics].contains(&s) {
            assert!(seen.contains(&s), "no rejection at {s}: {seen:?}");
        }
    }
}

#[test]
fn trace_is_identical_on_one_and_two_threads_and_all_stages_reports_more() {
    let sc = shipped("tray");
    let st = Settings::default();
    let run = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
            .install(|| plan_with(&sc, &st, Method::M2))
    };
    let a = run(1).without_timings();
    let b = run(2).without_timings();
    assert_eq!(
        serde_json::to_string(&a).unwrap(),
        serde_json::to_string(&b).unwrap()
    );
    let all = plan_with(
        &sc,
        &Settings {
            all_stages: true,
            ..Settings::default()
        },
        Method::M2,
    );
    for (x, y) in all.candidates.iter().zip(&a.candidates) {
        // The rejecting stage is the first failure in both modes (its value is the extreme
        // over what each mode measured: all-stages solves past a failing waypoint).
        assert_eq!(
            x.failures.first().map(|f| f.stage),
            y.failures.first().map(|f| f.stage),
            "the verdict is the first failure in both modes"
        );
        assert!(x.failures.len() >= y.failures.len());
    }
    assert!(all.candidates.iter().any(|c| c.failures.len() > 1));
}

#[test]
fn methods_follow_their_rules() {
    let sc = shipped("demo");
    let m0 = plan_with(&sc, &Settings::default(), Method::M0);
    let best_conf = sc
        .grasps
        .iter()
        .map(|g| g.confidence)
        .fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(sc.grasps[m0.selected.unwrap()].confidence, best_conf);
    let m1 = plan_with(&sc, &Settings::default(), Method::M1);
    let sel = &m1.candidates[m1.selected.unwrap()];
    let ik_ok = |c: &plan::CandidateTrace| {
        [StageId::StartIk, StageId::EndIk, StageId::FullIk]
            .iter()
            .all(|s| c.stages.iter().any(|r| r.stage == *s && r.passed))
    };
    assert!(ik_ok(sel));
    for c in m1.candidates.iter().filter(|c| ik_ok(c)) {
        assert!(c.features.ik_residual_sum.unwrap() >= sel.features.ik_residual_sum.unwrap());
    }
    // Every candidate got IK under M1 (it needs all of them).
    assert!(
        m1.candidates
            .iter()
            .all(|c| c.stages.iter().any(|r| r.stage == StageId::StartIk))
    );
    let m2 = plan_with(&sc, &Settings::default(), Method::M2);
    assert!(m2.candidates[m2.selected.unwrap()].verdict.passed());
}

#[test]
fn diagnosis_finds_millimetres_and_the_x_approach() {
    let sc = shipped("demo");
    // Millimetres.
    let mut f = sc.file.clone();
    for t in &mut f.trajectory {
        t.pose.position = t.pose.position.map(|p| p.map(|v| v * 1000.0));
    }
    for g in &mut f.grasps {
        g.pose.position = g.pose.position.map(|p| p.map(|v| v * 1000.0));
    }
    let mm = Scene::from_file(f, "mm.json", "mm").unwrap();
    let t = plan_with(&mm, &Settings::default(), Method::M2);
    let d = t.diagnosis.expect("diagnosis fires");
    assert_eq!(d.findings[0].id, "millimetres", "{d:?}");
    assert!(d.findings[0].would_fix && d.summary.contains("millimetres"));
    // Approach along x: reachable top-down grasps, written with x as the approach
    // (the source frame is the canonical one times Ry(−90°)), so as given the tool points back
    // at the robot and nothing is reachable.
    let ry = Mat3::new(0.0, 0.0, -1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0);
    let canonical: Vec<Pose> = (0..10)
        .map(|i| {
            let yaw = -0.4 + 0.08 * i as f64;
            let rz = physv2a_core::math::so3::exp(&Vec3::new(0.0, 0.0, yaw));
            Pose::new(rz * down(), Vec3::new(0.35, -0.05, 0.2))
        })
        .collect();
    let mut sc_far = crafted(canonical.clone(), None);
    for (k, t) in sc_far.file.trajectory.iter_mut().enumerate() {
        t.pose = PoseFile::from_pose(&Pose::from_translation(Vec3::new(
            0.35,
            -0.05 + 0.005 * k as f64,
            0.2,
        )));
    }
    let ok = Scene::from_file(sc_far.file.clone(), "far.json", "far").unwrap();
    let t = plan_with(&ok, &Settings::default(), Method::M2);
    assert!(
        t.candidates.iter().filter(|c| c.verdict.passed()).count() >= 5,
        "the canonical grasps are reachable"
    );
    for (g, c) in sc_far.file.grasps.iter_mut().zip(&canonical) {
        g.pose = PoseFile::from_pose(&Pose::new(c.rot * ry, c.pos));
    }
    let ax = Scene::from_file(sc_far.file, "ax.json", "ax").unwrap();
    let t = plan_with(&ax, &Settings::default(), Method::M2);
    let d = t.diagnosis.expect("diagnosis fires");
    assert_eq!(d.findings[0].id, "approach_x", "{d:?}");
    assert!(d.findings[0].would_fix);
    // A healthy scene does not trigger it.
    assert!(
        plan_with(&sc, &Settings::default(), Method::M2)
            .diagnosis
            .is_none()
    );
}

#[test]
fn a_scene_without_grasps_is_a_valid_run_with_no_selection() {
    let sc = crafted(vec![], None);
    let t = plan_with(&sc, &Settings::default(), Method::M2);
    assert!(t.candidates.is_empty() && t.selected.is_none());
    assert!(t.warnings.iter().any(|w| w.contains("no candidates")));
}

/// `TraceDetail::Verdicts` (what `physv2a screen` plans with) leaves out only the conditioning
/// of candidates the singularity stage never measured (their per-waypoint σ_min and κ and
/// the two features from them, which only the score of survivors reads): every verdict, score,
/// selection and metric, the refinement included, is the same as with the full trace.
#[test]
fn verdict_detail_drops_only_unmeasured_conditioning() {
    use physv2a_core::robot::collision::MeshSearch;
    let st = Settings::default();
    let mut dropped = 0;
    for (task, seed) in [("book", 3), ("bowl", 1), ("peg", 2), ("tray", 4)] {
        let sc = Scene::from_file(
            physv2a_core::scene::synth::generate(task, seed).unwrap(),
            "synth",
            task,
        )
        .unwrap();
        let ctx = plan::PlanContext::load(
            &sc,
            std::path::Path::new("."),
            "test",
            &st,
            "settings",
            &MeshSearch::from_env(),
        )
        .unwrap();
        for method in [Method::M2, Method::M3] {
            let full = ctx.run(&sc, &st, method, None).unwrap().without_timings();
            let mut p = ctx.planner(&st).unwrap();
            p.detail = plan::TraceDetail::Verdicts;
            let lean = p
                .run_with_mask(&sc, method, None)
                .unwrap()
                .without_timings();
            let mut expected = full.clone();
            for c in &mut expected.candidates {
                let measured = c.stages.iter().any(|r| r.stage == StageId::Singularity);
                if !measured && !c.sigma_min.is_empty() {
                    c.sigma_min.clear();
                    c.kappa.clear();
                    c.features.worst_sigma_min = None;
                    c.features.worst_kappa = None;
                    dropped += 1;
                }
            }
            assert_eq!(
                serde_json::to_value(&lean).unwrap(),
                serde_json::to_value(&expected).unwrap(),
                "{task} {seed} {method:?}"
            );
        }
    }
    assert!(
        dropped > 0,
        "no candidate stopped between full IK and singularity"
    );
}
