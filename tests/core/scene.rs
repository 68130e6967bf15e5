//! Scene validation: every error names the file, the JSON path and the value.

use physv2a_core::scene::{Scene, synth};

fn base() -> serde_json::Value {
    serde_json::to_value(synth::generate("bowl", 1).unwrap()).unwrap()
}

fn err_of(v: &serde_json::Value) -> String {
    Scene::parse(&v.to_string(), "s.json")
        .unwrap_err()
        .to_string()
}

#[test]
fn synthetic_scenes_are_valid_and_deterministic() {
    for t in synth::TASKS {
        let a = synth::generate(t, 7).unwrap();
        let b = synth::generate(t, 7).unwrap();
        assert_eq!(a, b);
        let s = Scene::from_file(a, "x", "x").unwrap();
        assert_eq!(s.frames(), synth::FRAMES);
        assert_eq!(s.grasps.len(), synth::GRASPS);
        assert!(s.object.iter().all(|p| p.pos.z > 0.0));
    }
    assert!(synth::generate("nope", 1).is_none());
}

#[test]
fn validation_errors_name_path_and_value() {
    let cases: Vec<(Box<dyn Fn(&mut serde_json::Value)>, &str)> = vec![
        (
            Box::new(|v| {
                v["grasps"][17]["pose"]["quaternion_xyzw"] = serde_json::json!([0.0, 0.0, 0.0, 2.0])
            }),
            "grasps[17].pose.quaternion_xyzw",
        ),
        (
            Box::new(|v| {
                v["grasps"][3]["pose"]["quaternion_xyzw"] = serde_json::json!([0.0, 0.0, 0.0, 0.0])
            }),
            "grasps[3].pose.quaternion_xyzw",
        ),
        (
            Box::new(|v| v["trajectory"][4]["t"] = serde_json::json!(0.0)),
            "trajectory[4].t",
        ),
        (
            Box::new(|v| v["trajectory"] = serde_json::json!([v["trajectory"][0].clone()])),
            "trajectory",
        ),
        (
            Box::new(|v| v["grasps"][0]["confidence2"] = serde_json::json!(1.0)),
            "grasps[0]",
        ),
        (
            Box::new(|v| {
                v["grasps"][2]["pose"] =
                    serde_json::json!({"matrix": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,1,1]]})
            }),
            "grasps[2].pose.matrix[3]",
        ),
        (
            Box::new(|v| {
                v["grasps"][2]["pose"] =
                    serde_json::json!({"matrix": [[1,0,0,0],[0,1,0,0],[0,0,-1,0],[0,0,0,1]]})
            }),
            "grasps[2].pose.matrix",
        ),
        (
            Box::new(|v| {
                v["grasps"][2]["pose"] =
                    serde_json::json!({"matrix": [[1,0.5,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]})
            }),
            "grasps[2].pose.matrix",
        ),
        (
            Box::new(|v| {
                v["grasps"][5]["pose"]["matrix"] =
                    serde_json::json!([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
            }),
            "grasps[5].pose",
        ),
        (
            Box::new(|v| v["schema_version"] = serde_json::json!(9)),
            "schema_version",
        ),
        (
            Box::new(|v| v["robot"] = serde_json::json!({"nmae": "rm75"})),
            "robot",
        ),
    ];
    for (mutate, path) in cases {
        let mut v = base();
        mutate(&mut v);
        let e = err_of(&v);
        assert!(e.contains("s.json") && e.contains(path), "{path}: {e}");
    }
    // Overflowing literals cannot be written through serde_json::Value; splice the text.
    let text = base()
        .to_string()
        .replacen("\"confidence\":", "\"confidence\":1e999,\"x\":", 1);
    let e = Scene::parse(&text, "s.json").unwrap_err().to_string();
    assert!(e.contains("s.json") && e.contains("grasps[0]"), "{e}");
    // Quaternions a little off unit length are normalised with a warning.
    let mut v = base();
    let q = v["grasps"][1]["pose"]["quaternion_xyzw"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap() * 1.0005)
        .collect::<Vec<_>>();
    v["grasps"][1]["pose"]["quaternion_xyzw"] = serde_json::json!(q);
    let s = Scene::parse(&v.to_string(), "s.json").unwrap();
    assert!(
        s.warnings
            .iter()
            .any(|w| w.contains("grasps[1].pose.quaternion_xyzw"))
    );
}

#[test]
fn empty_grasp_list_is_valid() {
    let mut v = base();
    v["grasps"] = serde_json::json!([]);
    let s = Scene::parse(&v.to_string(), "s.json").unwrap();
    assert!(s.grasps.is_empty());
}
