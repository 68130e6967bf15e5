//! Refinement (issue 12): level 1 keeps the TCP within its tolerance, level 2 never exceeds a
//! bound (bounds below 1 cm included), the objective never rises, an all-1.0 mask freezes the
//! Cartesian trajectory, the refined trajectory passes the gate, and M3 is deterministic.

use crate::planning::plan_mask;
use physv2a_core::math::{Pose, so3};
use physv2a_core::plan::{self, Method, Settings, Trace};
use physv2a_core::robot::{self, Data};
use physv2a_core::scene::Scene;
use physv2a_core::smask::PhaseMask;

fn shipped(name: &str) -> Scene {
    Scene::load(
        &std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
            .join(format!("assets/scenes/{name}.json")),
    )
    .unwrap()
}

fn row_pose(r: &[f64; 7]) -> Pose {
    Pose::from_pos_quat([r[0], r[1], r[2]], [r[3], r[4], r[5], r[6]])
}

/// Checks every invariant of a refinement; returns (frames moved by level 2, frames moved by
/// level 1).
fn check(scene: &Scene, t: &Trace, s: &Settings) -> (usize, usize) {
    let r = t.refinement.as_ref().expect("refinement");
    let c = t.selected_candidate().unwrap();
    let model = scene
        .robot_model(std::path::Path::new("."), "test")
        .unwrap();
    let mut data = Data::new(&model);
    let rs = &s.refinement;
    assert!(r.feasible, "{}: {:?}", t.scene_id, r.revalidation);
    assert!(r.revalidation.iter().all(|x| x.passed));
    assert!(r.fallback.is_none());
    assert!(
        r.objective_after.total <= r.objective_before.total + 1e-12,
        "objective rose: {} -> {}",
        r.objective_before.total,
        r.objective_after.total
    );
    assert!(r.objective_level1.total <= r.objective_before.total + 1e-12);
    let (mut l1, mut l2) = (0, 0);
    for f in &r.frames {
        let gate = row_pose(&c.tcp[f.frame]);
        let commanded = row_pose(&r.tcp[f.frame]);
        let fk = *robot::fk(&model, &mut data, &r.joints[f.frame]);
        let (pe, re) = (
            (fk.pos - commanded.pos).norm(),
            so3::rotation_error(&fk.rot, &commanded.rot),
        );
        // Every commanded correction within its bound, on every axis; zero where the bound is.
        for k in 0..6 {
            assert!(
                f.delta_xi[k].abs() <= f.bound[k],
                "frame {} axis {k}: |{}| > {}",
                f.frame,
                f.delta_xi[k],
                f.bound[k]
            );
        }
        // The commanded waypoint is the gate's moved by delta_xi about the TCP.
        let dp = commanded.pos - gate.pos;
        for k in 0..3 {
            assert!((dp[k] - f.delta_xi[k]).abs() < 1e-12);
        }
        let dphi = so3::log(&(commanded.rot * gate.rot.transpose()));
        for k in 0..3 {
            assert!(
                (dphi[k] - f.delta_xi[3 + k]).abs() < 1e-9,
                "{dphi:?} vs {:?}",
                f.delta_xi
            );
        }
        match f.level {
            0 => assert_eq!(r.joints[f.frame], c.joints.as_ref().unwrap()[f.frame]),
            1 => {
                l1 += 1;
                assert_eq!(f.delta_xi, [0.0; 6]);
                assert!(
                    pe <= rs.fk_tol_pos_m && re <= rs.fk_tol_rot_rad,
                    "level 1 moved the TCP: {pe} m {re} rad"
                );
            }
            _ => {
                l2 += 1;
                assert!(
                    pe <= rs.fk_tol_pos_m && re <= rs.fk_tol_rot_rad,
                    "level 2 missed its waypoint: {pe} m {re} rad"
                );
            }
        }
        assert!((f.pos_err - pe).abs() < 1e-12);
    }
    (l2, l1)
}

#[test]
fn m3_and_no_smask_keep_every_bound_and_never_worsen_the_objective() {
    let s = Settings::default();
    let (mut moved2, mut moved1) = (0, 0);
    for name in ["book", "bowl", "peg", "tray", "demo"] {
        let sc = shipped(name);
        for m in [Method::M3, Method::NoSmask] {
            let t = plan_mask(&sc, &s, m, None);
            if t.selected.is_none() {
                continue;
            }
            let (a, b) = check(&sc, &t, &s);
            moved2 += a;
            moved1 += b;
            let r = t.refinement.as_ref().unwrap();
            assert_eq!(t.metrics.as_ref(), Some(&r.after));
            if m == Method::NoSmask {
                assert!(r.frames.iter().all(|f| f.bound == s.refinement.b_max));
            }
        }
    }
    // Not vacuous: both levels changed something over the shipped scenes.
    assert!(moved1 > 0, "level 1 never moved");
    assert!(moved2 > 0, "level 2 never moved");
}

#[test]
fn bounds_below_a_centimetre_hold_exactly() {
    let mut s = Settings::default();
    s.refinement.b_max = [0.004, 0.0005, 1e-5, 0.002, 0.0, 1e-4];
    s.refinement.sigma_target = 10.0; // force level 2 everywhere
    let mut moved = 0;
    for name in ["tray", "bowl", "demo"] {
        let sc = shipped(name);
        let t = plan_mask(&sc, &s, Method::NoSmask, None);
        if t.selected.is_none() {
            continue;
        }
        let r = t.refinement.as_ref().unwrap();
        assert_eq!(r.levels_used, vec![1, 2]);
        check(&sc, &t, &s);
        for f in &r.frames {
            assert_eq!(f.delta_xi[4], 0.0, "a zero bound gives exactly zero");
            if f.delta_xi.iter().any(|&x| x != 0.0) {
                moved += 1;
            }
        }
    }
    assert!(moved > 0, "the small bounds were rounded to nothing");
}

#[test]
fn an_all_critical_mask_leaves_the_cartesian_trajectory_alone() {
    let s = Settings {
        refinement: plan::settings::RefinementSettings {
            sigma_target: 10.0,
            ..Default::default()
        },
        ..Settings::default()
    };
    let sc = shipped("tray");
    let mut mask = physv2a_core::smask::suggest_heuristic(&sc).unwrap();
    mask.phases = PhaseMask::uniform(1.0);
    let t = plan_mask(&sc, &s, Method::M3, Some(mask));
    let r = t.refinement.as_ref().unwrap();
    let c = t.selected_candidate().unwrap();
    assert_eq!(
        r.tcp, c.tcp,
        "no waypoint moved (the rows are the gate's, bit for bit)"
    );
    assert!(
        r.frames
            .iter()
            .all(|f| f.level <= 1 && f.delta_xi == [0.0; 6])
    );
    assert_eq!(r.after.pos_adj_mm, 0.0);
    assert_eq!(r.after.rot_adj_deg, 0.0);
    assert_eq!(r.effort.level2_accepted, 0);
}

#[test]
fn m3_is_identical_on_one_and_two_threads() {
    let sc = shipped("bowl");
    let s = Settings::default();
    let run = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
            .install(|| plan_mask(&sc, &s, Method::M3, None))
            .without_timings()
    };
    let (a, b) = (
        serde_json::to_string_pretty(&run(1)).unwrap(),
        serde_json::to_string_pretty(&run(2)).unwrap(),
    );
    if a != b {
        let dir = std::env::temp_dir();
        std::fs::write(dir.join("physv2a-m3-1thread.json"), &a).unwrap();
        std::fs::write(dir.join("physv2a-m3-2threads.json"), &b).unwrap();
        panic!(
            "the M3 trace differs between 1 and 2 threads (both written to {})",
            dir.display()
        );
    }
}

#[test]
fn unrefined_methods_report_metrics_with_no_adjustment() {
    let sc = shipped("tray");
    let s = Settings::default();
    let t = plan_mask(&sc, &s, Method::M2, None);
    let m = t.metrics.expect("metrics");
    assert_eq!((m.pos_adj_mm, m.rot_adj_deg), (0.0, 0.0));
    assert!(m.min_sigma_min >= s.sigma_min_safe && m.max_kappa <= s.kappa_safe);
    assert!(m.mean_airm >= 0.0 && m.max_joint_jump > 0.0);
    let m3 = plan_mask(&sc, &s, Method::M3, None);
    let r = m3.refinement.unwrap();
    assert_eq!(
        r.before.min_sigma_min, m.min_sigma_min,
        "M3 refines M2's selection"
    );
    // The unrefined statistics are M2's, exactly: the same trajectory and the same
    // target-profile rule (this used to be an assertion that could not fail).
    assert_eq!(r.before, m);
}

#[test]
fn a_candidate_does_not_depend_on_what_its_worker_evaluated_before() {
    // Rayon hands candidates to workers in a timing-dependent order; each worker reuses one
    // `Data`. A result must not depend on that scratch's history.
    use physv2a_core::plan::gate::{self, StageClock};
    for name in ["bowl", "tray"] {
        let sc = shipped(name);
        for all in [false, true] {
            let s = Settings {
                all_stages: all,
                ..Settings::default()
            };
            let pc = plan_context(&sc, &s);
            let model = &pc.model;
            let ctx = gate_context(&pc, &sc, &s, true);
            let fresh: Vec<_> = sc
                .grasps
                .iter()
                .enumerate()
                .map(|(i, g)| {
                    gate::evaluate(
                        &ctx,
                        &mut Data::new(model),
                        i,
                        g,
                        all,
                        plan::TraceDetail::Full,
                        &mut StageClock::default(),
                    )
                })
                .collect();
            let mut shared = Data::new(model);
            for (i, g) in sc.grasps.iter().enumerate().rev() {
                let c = gate::evaluate(
                    &ctx,
                    &mut shared,
                    i,
                    g,
                    all,
                    plan::TraceDetail::Full,
                    &mut StageClock::default(),
                );
                assert_eq!(
                    c, fresh[i],
                    "{name}: candidate #{i} depends on the scratch's history"
                );
            }
        }
    }
}

#[test]
fn the_qgmm_verdict_alone_is_the_stages() {
    // `gate::qgmm_passes` (the diagnosis' early exit) decides as `qgmm_stage` does, on every
    // candidate of the shipped scenes and on their grasps read as wxyz (which mostly fail).
    use physv2a_core::plan::gate;
    let s = Settings::default();
    let (mut pass, mut fail) = (0, 0);
    for name in ["demo", "book", "bowl", "peg"] {
        let sc = shipped(name);
        let pc = plan_context(&sc, &s);
        let ctx = gate_context(&pc, &sc, &s, false);
        for g in &sc.grasps {
            let r = g.pose.rot;
            // The same rotation with its quaternion read in the other order.
            let q = nalgebra::UnitQuaternion::from_matrix(&r);
            let swapped = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                q.i, q.j, q.k, q.w,
            ));
            for rot in [r, *swapped.to_rotation_matrix().matrix()] {
                let pose = Pose::new(rot, g.pose.pos);
                let tcp = plan::fuse::fuse(&sc.object, &pose);
                let stage = gate::qgmm_stage(&ctx, &tcp).0.passed;
                assert_eq!(gate::qgmm_passes(&ctx, &tcp), stage, "{name}");
                if stage {
                    pass += 1;
                } else {
                    fail += 1;
                }
            }
        }
    }
    assert!(pass > 20 && fail > 20, "{pass} pass, {fail} fail");
}

/// The robot's planning context for `sc` under `s`.
fn plan_context(sc: &Scene, s: &Settings) -> plan::PlanContext {
    let meshes = physv2a_core::robot::collision::MeshSearch::from_env();
    plan::PlanContext::load(sc, std::path::Path::new("."), "test", s, "test", &meshes).unwrap()
}

/// The gate's shared inputs for `sc` under `s`, as the planner builds them (the collision
/// stage's context only with `collision`).
fn gate_context<'a>(
    pc: &'a plan::PlanContext,
    sc: &'a Scene,
    s: &'a Settings,
    collision: bool,
) -> plan::GateContext<'a> {
    let model = &pc.model;
    plan::GateContext {
        model,
        gmm: &pc.gmm,
        tau: pc.qgmm.threshold,
        settings: s,
        shell: pc.shell,
        table_z: sc.file.table_z,
        times: &sc.times,
        object: &sc.object,
        home: pc.home.clone(),
        wrist: physv2a_core::robot::culprit::SphericalWrist::detect(model),
        dynamics: plan::dynamics::DynamicsContext::for_settings(model, s, sc, "test").unwrap(),
        collision: if collision {
            plan::collision::CollisionContext::new(
                model,
                &pc.geometry,
                s,
                sc,
                sc.file.table_z,
                &pc.home,
                "test",
            )
            .unwrap()
        } else {
            None
        },
    }
}
