//! Robots nobody here wrote: the whole pipeline on unedited descriptions from PyPI's
//! `example-robot-data` (installed by `scripts/test` into a venv under the cache; the path comes
//! in `PHYSV2A_ERD_ROBOTS`). Each arm: a small `qgmm train` with its tool, `scene synth
//! --robot`, `run m3 --record --export ros2`, `smask suggest`; exit 0, and a recording holding
//! every link, placed per frame, with the visual meshes. No test here is skipped: without the
//! package they fail and say how to get it.

use std::path::{Path, PathBuf};

use crate::common::run;

fn robots_dir() -> PathBuf {
    // The library calls below read the robots' meshes.
    physv2a_interop::formats::install();
    let d = std::env::var_os("PHYSV2A_ERD_ROBOTS")
        .map(PathBuf::from)
        .filter(|p| !p.as_os_str().is_empty());
    match d {
        Some(p) if p.is_dir() => p,
        _ => panic!(
            "example-robot-data is not installed: run the tests with scripts/test (it installs example-robot-data==6.0.0 from PyPI into $HOME/.cache/physv2a-erd-venv and sets PHYSV2A_ERD_ROBOTS), or set PHYSV2A_ERD_ROBOTS to its share/example-robot-data/robots folder"
        ),
    }
}

/// (name, URDF under the robots folder, tool arguments, joints).
const ARMS: [(&str, &str, &[&str], usize); 5] = [
    ("xarm7", "xarm_description/urdf/xarm7.urdf", &[], 7),
    (
        "ur5",
        "ur_description/urdf/ur5_robot.urdf",
        &["--tip", "tool0"],
        6,
    ),
    (
        "panda",
        "panda_description/urdf/panda.urdf",
        &["--tip", "panda_hand", "--tcp-offset", "0,0,0.1034,0,0,0,1"],
        7,
    ),
    (
        "kinova",
        "kinova_description/robots/kinova.urdf",
        &["--tip", "j2s6s200_end_effector"],
        6,
    ),
    (
        "z1",
        "z1_description/urdf/z1.urdf",
        &[
            "--tip",
            "gripperStator",
            "--tcp-offset",
            "0.12,0,0,0,0.7071068,0,0.7071068",
        ],
        6,
    ),
];

fn ok(args: &[&str]) -> String {
    let (code, out, err) = run(args);
    assert_eq!(code, 0, "{args:?}: {err}");
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    out
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn third_party_arms_run_end_to_end_with_their_meshes_drawn() {
    let robots = robots_dir();
    let pkg = s(&robots).to_owned();
    let dir = tempfile::tempdir().unwrap();
    for (name, rel, tool, dof) in ARMS {
        let urdf = robots.join(rel);
        let urdf = s(&urdf);
        let d = dir.path();
        let q = d.join(format!("{name}_q.json"));
        let mut train = vec!["qgmm", "train", "--robot", urdf, "--samples", "20000"];
        train.extend_from_slice(&["--components", "8", "--out", s(&q)]);
        train.extend_from_slice(tool);
        ok(&train);
        let settings = d.join(format!("{name}_settings.json"));
        std::fs::write(
            &settings,
            serde_json::json!({ "qgmm_model": s(&q) }).to_string(),
        )
        .unwrap();
        let info = ok(&[
            &["robot", "info", urdf, "--json", "--package-path", &pkg],
            tool,
        ]
        .concat());
        let info: serde_json::Value = serde_json::from_str(&info).unwrap();
        assert_eq!(info["dof"], dof, "{name}");
        for task in ["tray", "bowl"] {
            let scene = d.join(format!("{name}_{task}.json"));
            let mut synth = vec!["scene", "synth", "--task", task, "--robot", urdf];
            synth.extend_from_slice(&["--seed", "3", "--out", s(&scene)]);
            synth.extend_from_slice(tool);
            ok(&synth);
            let rrd = d.join(format!("{name}_{task}.rrd"));
            let traj = d.join(format!("{name}_{task}.ros2.json"));
            let out = ok(&[
                "run",
                s(&scene),
                "--settings",
                s(&settings),
                "--method",
                "m3",
                "--package-path",
                &pkg,
                "--record",
                s(&rrd),
                "--export",
                "ros2",
                "--out",
                s(&traj),
                "--json",
            ]);
            let v: serde_json::Value = serde_json::from_str(&out).unwrap();
            // Six-axis arms have no null space: level 1 says so.
            if let Some(r) = v["refinement"].as_object() {
                let want = if dof > 6 {
                    format!(
                        "used: n = {dof} joints, null space of dimension {}",
                        dof - 6
                    )
                } else {
                    format!("no redundancy (n = {dof}): skipped")
                };
                assert_eq!(r["level1_reason"], want.as_str(), "{name} {task}");
            }
            let stats = crate::record::decode(&rrd);
            let links: Vec<&String> = stats
                .keys()
                .filter(|k| k.starts_with("/world/robot/links/") && k.matches('/').count() == 4)
                .collect();
            assert!(links.len() > dof, "{name}: links {links:?}");
            let meshes = stats
                .iter()
                .filter(|(k, e)| {
                    k.starts_with("/world/robot/links/") && e.archetypes.contains("Mesh3D")
                })
                .count();
            assert!(meshes > 0, "{name}: no visual mesh in the recording");
            if v["selected"].is_null() {
                // No survivor is a valid answer: nothing exported, and the diagnosis says why.
                assert!(!v["diagnosis"].is_null(), "{name} {task}: no diagnosis");
            } else {
                assert!(traj.is_file(), "{name} {task}: no export");
            }
        }
        if name == "ur5" {
            // The panel on a six-axis arm nobody here wrote: it plans, shows the level-1 line,
            // and renders (reviewed snapshot).
            let search = physv2a_core::robot::collision::MeshSearch {
                package_paths: vec![robots.clone()],
                skip_missing: false,
            };
            let settings = physv2a_core::plan::Settings {
                qgmm_model: Some(s(&q).to_owned()),
                ..Default::default()
            };
            let scene = d.join("ur5_tray.json");
            let a =
                crate::gui::app_for(s(&scene), settings, &search, physv2a_core::plan::Method::M3);
            let mut h = crate::gui::harness(a);
            crate::gui::settle(&mut h);
            let t = h.state().trace.clone().unwrap();
            if let Some(r) = &t.refinement {
                assert_eq!(r.level1_reason, "no redundancy (n = 6): skipped");
            }
            crate::gui::snapshot(&mut h, "panel_ur5");
        }
        if name == "ur5" {
            // The benchmark on a six-axis arm: its tasks generated for it, every method run.
            let out = d.join("ur5_eval");
            let mut args = vec!["eval", "--robot", urdf, "--tasks", "tray", "--trials", "2"];
            args.extend_from_slice(&["--methods", "m2,m3", "--settings", s(&settings)]);
            args.extend_from_slice(&["--package-path", &pkg, "--out", s(&out), "--json"]);
            args.extend_from_slice(tool);
            let (code, stdout, err) = run(&args);
            assert_eq!(code, 0, "{err}");
            let r: serde_json::Value = serde_json::from_str(&stdout).unwrap();
            assert!(r.to_string().contains("tray"), "{r}");
            assert!(out.join("report.md").is_file());
        }
        let mask = d.join(format!("{name}_mask.json"));
        ok(&[
            "smask",
            "suggest",
            s(&d.join(format!("{name}_tray.json"))),
            "--out",
            s(&mask),
        ]);
        assert!(mask.is_file());
    }
}
