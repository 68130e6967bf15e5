//! Why not? (issue 23): culprits in every reason, measurements that thresholds do not move, and
//! threshold changes that, written into a settings file, make a rejected candidate pass.

use std::path::Path;

use physv2a_core::plan::{Method, Settings};
use physv2a_core::scene::Scene;

use crate::common::{asset, run};

const SCENES: [&str; 5] = ["demo", "book", "bowl", "peg", "tray"];

/// `{"a.b": v}` as nested settings JSON.
fn nested(changes: &serde_json::Map<String, serde_json::Value>) -> serde_json::Value {
    let mut out = serde_json::json!({});
    for (k, v) in changes {
        let mut slot = &mut out;
        let parts: Vec<&str> = k.split('.').collect();
        for p in &parts[..parts.len() - 1] {
            slot = slot
                .as_object_mut()
                .unwrap()
                .entry(p.to_string())
                .or_insert(serde_json::json!({}));
        }
        slot[parts[parts.len() - 1]] = v.clone();
    }
    out
}

#[test]
fn every_passes_true_passes_when_its_changes_are_written_into_settings() {
    let dir = tempfile::tempdir().unwrap();
    for name in SCENES {
        let scene = asset(&format!("scenes/{name}.json"));
        let (code, out, err) = run(&["run", &scene, "--why-not", "--json"]);
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        let mut passing = 0;
        for c in v["candidates"].as_array().unwrap() {
            if c["verdict"] != "rejected" {
                assert!(c.get("why_not").is_none(), "{c}");
                continue;
            }
            let w = &c["why_not"];
            // Every number finite, every key a settings key (the settings file parses).
            for (k, x) in w["changes"].as_object().unwrap() {
                assert!(
                    x.as_f64().is_some_and(f64::is_finite),
                    "{name} #{}: {k} = {x}",
                    c["id"]
                );
            }
            assert!(w["summary"].as_str().is_some_and(|s| !s.is_empty()));
            if w["passes"] != true {
                assert!(
                    !w["needs_rerun"].as_array().unwrap().is_empty()
                        || !w["blocked"].as_array().unwrap().is_empty(),
                    "{name} #{}: {w}",
                    c["id"]
                );
                continue;
            }
            passing += 1;
            let settings = dir.path().join(format!("{name}-{}.json", c["id"]));
            std::fs::write(
                &settings,
                nested(w["changes"].as_object().unwrap()).to_string(),
            )
            .unwrap();
            let (code, out, err) = run(&[
                "run",
                &scene,
                "--settings",
                settings.to_str().unwrap(),
                "--json",
            ]);
            assert_eq!(code, 0, "{err}");
            let again: serde_json::Value = serde_json::from_str(&out).unwrap();
            let id = c["id"].as_u64().unwrap() as usize;
            assert_eq!(
                again["candidates"][id]["verdict"], "passed",
                "{name} #{id} with {}: {}",
                w["changes"], again["candidates"][id]
            );
        }
        assert!(
            passing > 0,
            "{name}: no rejected candidate reports passes: true"
        );
    }
}

/// A shipped scene, all-stages settings and its planning context.
fn all_stages(name: &str) -> (Scene, Settings, physv2a_core::plan::context::PlanContext) {
    let path = asset(&format!("scenes/{name}.json"));
    let scene = Scene::load(Path::new(&path)).unwrap();
    let base = Settings {
        all_stages: true,
        ..Settings::default()
    };
    let ctx = physv2a_core::plan::context::PlanContext::load(
        &scene,
        Path::new("."),
        &path,
        &base,
        "settings",
        &Default::default(),
    )
    .unwrap();
    (scene, base, ctx)
}

#[test]
fn classify_only_thresholds_do_not_move_any_measurement() {
    let (scene, base, ctx) = all_stages("demo");
    let a = ctx.run(&scene, &base, Method::M2, None).unwrap();
    let mut edited = base.clone();
    edited.joint_limit_margin = 0.0;
    edited.sigma_min_safe = 0.0;
    edited.kappa_safe = 1e12;
    edited.continuity_max_step_rad = 3.0;
    edited.qgmm_threshold = Some(-1e3);
    edited.workspace.reach_margin_m = 0.2;
    edited.workspace.base_cylinder_radius_m = 0.0;
    let b = ctx.run(&scene, &edited, Method::M2, None).unwrap();
    let mut verdicts_changed = 0;
    for (x, y) in a.candidates.iter().zip(&b.candidates) {
        let id = x.id;
        assert_eq!(x.log_likelihood, y.log_likelihood, "#{id}");
        assert_eq!(x.joints, y.joints, "#{id}");
        assert_eq!(x.ik_pos_err, y.ik_pos_err, "#{id}");
        assert_eq!(x.ik_rot_err, y.ik_rot_err, "#{id}");
        assert_eq!(x.sigma_min, y.sigma_min, "#{id}");
        assert_eq!(x.kappa, y.kappa, "#{id}");
        assert_eq!(x.limit_margin, y.limit_margin, "#{id}");
        assert_eq!(x.collision, y.collision, "#{id}");
        assert_eq!(x.features, y.features, "#{id}");
        // Per stage: the same value at the same frame (the thresholds differ).
        for (s, t) in x.stages.iter().zip(&y.stages) {
            assert_eq!(s.stage, t.stage);
            if s.stage.as_str() != "singularity" {
                assert_eq!(
                    (s.value, s.frame),
                    (t.value, t.frame),
                    "#{id} {:?}",
                    s.stage
                );
            }
        }
        verdicts_changed += usize::from(x.verdict.passed() != y.verdict.passed());
    }
    // The edit is not vacuous: it changes verdicts.
    assert!(verdicts_changed > 0);
}

#[test]
fn reasons_name_their_culprits_in_run_json() {
    let (code, out, err) = run(&["run", &asset("scenes/demo.json"), "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let model = physv2a_core::robot::Robot::resolve("rm75")
        .unwrap()
        .build(&physv2a_core::robot::TipChoice::Default)
        .unwrap();
    let mut seen = std::collections::BTreeSet::new();
    for c in v["candidates"].as_array().unwrap() {
        let Some(stage) = c["stage"].as_str() else {
            continue;
        };
        let d = &c["detail"];
        seen.insert(stage.to_owned());
        match stage {
            "joint_limit" => {
                let j = d["joint"].as_str().unwrap();
                let joint = model.joints.iter().find(|x| x.name == j).unwrap();
                let bound = d["bound"].as_f64().unwrap();
                match d["limit"].as_str().unwrap() {
                    "upper" => assert_eq!(bound, joint.upper),
                    "lower" => assert_eq!(bound, joint.lower),
                    other => panic!("{other}"),
                }
                // The margin reported is that joint's.
                let q = d["q"].as_f64().unwrap();
                let m = (q - joint.lower).min(joint.upper - q) / joint.range();
                assert!((m - c["value"].as_f64().unwrap()).abs() < 1e-9, "{c}");
            }
            "start_ik" | "end_ik" | "full_ik" => {
                let p: Vec<f64> = serde_json::from_value(d["position_m"].clone()).unwrap();
                let r: Vec<f64> = serde_json::from_value(d["rotation_rad"].clone()).unwrap();
                let (pn, rn) = (
                    p.iter().map(|x| x * x).sum::<f64>().sqrt(),
                    r.iter().map(|x| x * x).sum::<f64>().sqrt(),
                );
                let value = c["value"].as_f64().unwrap();
                let q = c["quantity"].as_str().unwrap();
                let n = if q.contains("rotation") { rn } else { pn };
                assert!((n - value).abs() < 1e-6, "{c}: |residual| {n}");
                assert!(d["at_limits"].is_array());
            }
            "singularity" => {
                let dir: Vec<f64> = serde_json::from_value(d["direction"].clone()).unwrap();
                assert!((dir.iter().map(|x| x * x).sum::<f64>() - 1.0).abs() < 1e-9);
                assert!(["wrist", "elbow", "shoulder"].contains(&d["kind"].as_str().unwrap()));
            }
            "collision" => {
                assert!(d["a"].is_string() && d["b"].is_string(), "{c}");
            }
            "qgmm" | "workspace" => assert!(d["pose"].is_array(), "{c}"),
            _ => {}
        }
    }
    for s in ["joint_limit", "full_ik", "singularity", "qgmm"] {
        assert!(
            seen.contains(s),
            "the demo has no {s} rejection to check: {seen:?}"
        );
    }
}

#[test]
fn a_classify_only_edit_reclassifies_to_exactly_what_a_full_run_gives() {
    for name in ["demo", "bowl", "book"] {
        let (scene, base, ctx) = all_stages(name);
        let measured = ctx.planner(&base).unwrap().run(&scene, Method::M2).unwrap();
        let mut edits = Vec::new();
        for (k, f) in [(0.0, 0.0), (0.005, 0.5), (0.03, 0.2)] {
            let mut s = base.clone();
            s.joint_limit_margin = k;
            s.continuity_max_step_rad = f + 0.3;
            s.sigma_min_safe = 0.01 + f * 0.05;
            s.kappa_safe = 100.0 + 1e4 * f;
            s.qgmm_threshold = Some(-4.0 - 10.0 * f);
            s.workspace.reach_margin_m = 0.02 + f * 0.1;
            s.workspace.base_cylinder_radius_m = 0.05 * (1.0 - f);
            edits.push(s);
        }
        for s in &edits {
            assert!(physv2a_core::plan::Planner::only_classify_differs(&base, s));
            let planner = ctx.planner(s).unwrap();
            let re = planner.reclassify(&scene, &measured).unwrap();
            let full = planner.run(&scene, Method::M2).unwrap();
            assert_eq!(
                serde_json::to_value(re.without_timings()).unwrap(),
                serde_json::to_value(full.without_timings()).unwrap(),
                "{name}: reclassified under {:?}",
                (s.joint_limit_margin, s.sigma_min_safe, s.kappa_safe)
            );
        }
        // A key that changes what is computed is not a classify-only edit.
        let mut ik = base.clone();
        ik.ik.endpoint_pos_m = 0.03;
        assert!(!physv2a_core::plan::Planner::only_classify_differs(
            &base, &ik
        ));
    }
}
