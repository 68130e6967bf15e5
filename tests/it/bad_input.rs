//! Bad input (issue 9): every class is refused with exit code 2, quickly, naming the file and
//! field, and nothing is half-written.

use crate::common::asset;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_physv2a")
}

/// Runs the CLI in `dir`, killing it after 30 s (a hang fails the test instead of stalling it).
fn run_in(dir: &Path, args: &[&str]) -> (i32, String, String) {
    let mut child = Command::new(bin())
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        if start.elapsed() > Duration::from_secs(30) {
            let _ = child.kill();
            panic!("{args:?} ran for more than 30 s");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let out = child.wait_with_output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Asserts exit code 2 and that stderr names every one of `names`.
fn refused(dir: &Path, args: &[&str], names: &[&str]) -> String {
    let (code, _, err) = run_in(dir, args);
    assert_eq!(code, 2, "{args:?} should exit 2: {err}");
    for n in names {
        assert!(
            err.contains(n),
            "{args:?}: the error should name {n:?}: {err}"
        );
    }
    err
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn demo_scene() -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(asset("scenes/demo.json")).unwrap()).unwrap()
}

/// Writes the demo scene as `name` in `dir` with the value at `pointer` (a JSON pointer)
/// replaced, and returns `name`.
fn edited_scene<'a>(dir: &Path, name: &'a str, pointer: &str, value: serde_json::Value) -> &'a str {
    let mut s = demo_scene();
    *s.pointer_mut(pointer).unwrap() = value;
    write(dir, name, &s.to_string());
    name
}

fn no_temp_files(dir: &Path) {
    for e in std::fs::read_dir(dir).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.contains(".tmp"), "temp file left behind: {name}");
        assert!(!name.ends_with(".lock"), "lock file left behind: {name}");
    }
}

#[test]
fn deeply_nested_urdf_is_refused_not_a_stack_overflow() {
    let dir = tempfile::tempdir().unwrap();
    let deep = format!(
        "<robot name=\"r\"><link name=\"a\">{}{}</link></robot>",
        "<visual>".repeat(15_000),
        "</visual>".repeat(15_000)
    );
    write(dir.path(), "deep.urdf", &deep);
    refused(
        dir.path(),
        &["robot", "info", "deep.urdf"],
        &["deep.urdf", "nested"],
    );
    let s = edited_scene(
        dir.path(),
        "s.json",
        "/robot",
        serde_json::json!({"urdf": "deep.urdf"}),
    );
    refused(dir.path(), &["run", s], &["s.json", "robot.urdf", "nested"]);
}

#[test]
fn urdf_attribute_errors_name_the_joint_and_mimic_targets_must_exist() {
    let dir = tempfile::tempdir().unwrap();
    let joint = |body: &str, ty: &str| {
        format!(
            r#"<robot name="r"><link name="a"/><link name="b"/><joint name="j7" type="{ty}"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>{body}</joint></robot>"#
        )
    };
    for (i, (body, ty)) in [
        (r#"<origin xyz="0 0 nope"/>"#, "revolute"),
        (r#"<origin xyz="0 0"/>"#, "revolute"),
        ("", "hinge"),
        (r#"<mimic joint="ghost"/>"#, "revolute"),
    ]
    .iter()
    .enumerate()
    {
        let name = format!("u{i}.urdf");
        write(dir.path(), &name, &joint(body, ty));
        refused(
            dir.path(),
            &["robot", "info", &name],
            &[&name, "joint \"j7\""],
        );
    }
}

#[test]
fn huge_frame_times_are_refused_before_resampling() {
    let dir = tempfile::tempdir().unwrap();
    for (k, scale) in [(0, 1e6), (1, 1e300)] {
        let mut scene = demo_scene();
        for f in scene["trajectory"].as_array_mut().unwrap() {
            let t = f["t"].as_f64().unwrap();
            f["t"] = serde_json::json!(t * scale);
        }
        let name = format!("slow{k}.json");
        write(dir.path(), &name, &scene.to_string());
        let out = format!("out{k}.jsonl");
        let start = Instant::now();
        refused(
            dir.path(),
            &["run", &name, "--export", "realman", "--out", &out],
            &["realman", "times", "frames"],
        );
        assert!(start.elapsed() < Duration::from_secs(10));
        assert!(!dir.path().join(&out).exists(), "{out} was written");
    }
    no_temp_files(dir.path());
}

#[test]
fn settings_out_of_range_are_refused_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let scene = asset("scenes/demo.json");
    for (i, (text, key)) in [
        (r#"{"ik": {"start_restarts": 1000000000}}"#, "ik.start_restarts"),
        (r#"{"workspace": {"reach_samples": 1000000000000}}"#, "workspace.reach_samples"),
        (r#"{"workspace": {"reach_margin_m": -0.1}}"#, "workspace.reach_margin_m"),
        (r#"{"weights": {"grasp": -1}}"#, "weights.grasp"),
        (
            r#"{"weights": {"grasp": 0, "reach": 0, "ik": 0, "margin": 0, "continuity": 0, "manipulability": 0}}"#,
            "weights",
        ),
        ("[0, null]", "(document)"),
        (r#"{"kappa_safe": 0.5}"#, "kappa_safe"),
        (r#"{"ik": {"endpoint_pos_m": 1e-9}}"#, "ik.endpoint_pos_m"),
        (r#"{"ik": {"home": "upright"}}"#, "ik.home"),
        (r#"{"ik": {"home": [0, 0, 0]}}"#, "ik.home"),
        (r#"{"unknown_key": 1}"#, "unknown_key"),
        (r#"{"joint_limit_margin": 0.7}"#, "joint_limit_margin"),
        (r#"{"collision": {"region_contact_m": 0.06}}"#, "collision.region_contact_m"),
        (r#"{"collision": {"region_contact_m": -0.001}}"#, "collision.region_contact_m"),
        (r#"{"collision": {"disabled_obstacles": [""]}}"#, "collision.disabled_obstacles[0]"),
        // An id the scene does not have, naming the ones it has.
        (r#"{"collision": {"disabled_obstacles": ["tray_rim_east", "shelf"]}}"#, "collision.disabled_obstacles[1]"),
        (r#"{"collision": {"swept": 1}}"#, "swept"),
    ]
    .iter()
    .enumerate()
    {
        let name = format!("s{i}.json");
        write(dir.path(), &name, text);
        refused(dir.path(), &["run", &scene, "--settings", &name], &[&name, key]);
    }
    // A missing model file is named together with the settings file that named it.
    write(dir.path(), "m.json", r#"{"qgmm_model": "nowhere.json"}"#);
    refused(
        dir.path(),
        &["run", &scene, "--settings", "m.json"],
        &["m.json", "qgmm_model", "nowhere.json"],
    );
}

#[test]
fn runaway_counts_are_refused_quickly() {
    let dir = tempfile::tempdir().unwrap();
    let start = Instant::now();
    refused(
        dir.path(),
        &["--threads", "10000", "settings"],
        &["--threads"],
    );
    refused(
        dir.path(),
        &[
            "qgmm",
            "train",
            "--robot",
            "rm75",
            "--samples",
            "2000",
            "--components",
            "2",
            "--table-z",
            "10",
            "--out",
            "q.json",
        ],
        &["table_z", "10"],
    );
    assert!(
        start.elapsed() < Duration::from_secs(10),
        "{:?}",
        start.elapsed()
    );
    assert!(!dir.path().join("q.json").exists());
    refused(
        dir.path(),
        &[
            "qgmm",
            "train",
            "--robot",
            "rm75",
            "--samples",
            "100000000000",
            "--out",
            "q.json",
        ],
        &["--samples"],
    );
}

fn import_inputs(dir: &Path) {
    std::fs::create_dir_all(dir.join("ob_in_cam")).unwrap();
    for i in 0..3 {
        write(
            &dir.join("ob_in_cam"),
            &format!("{i:06}.txt"),
            &format!(
                "1 0 0 0.4\n0 1 0 0\n0 0 1 {}\n0 0 0 1\n",
                0.05 + 0.01 * f64::from(i)
            ),
        );
    }
    write(dir, "cam.txt", "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
}

#[test]
fn a_yaml_alias_bomb_is_refused_and_import_checks_the_robot() {
    let dir = tempfile::tempdir().unwrap();
    import_inputs(dir.path());
    let mut bomb = String::from("format: isaac_grasp\na0: &a0 [x, x, x, x, x, x, x, x, x, x]\n");
    for i in 1..30 {
        let p = format!("*a{}", i - 1);
        bomb.push_str(&format!("a{i}: &a{i} [{}]\n", vec![p; 10].join(", ")));
    }
    bomb.push_str("grasps: *a29\n");
    write(dir.path(), "bomb.yaml", &bomb);
    let base = [
        "scene",
        "import",
        "--object-poses",
        "ob_in_cam",
        "--fps",
        "10",
        "--cam-to-base",
        "cam.txt",
    ];
    let start = Instant::now();
    let mut args = base.to_vec();
    args.extend(["--graspgen", "bomb.yaml", "--out", "s.json"]);
    refused(dir.path(), &args, &["bomb.yaml", "alias"]);
    assert!(start.elapsed() < Duration::from_secs(5));
    let mut args = base.to_vec();
    args.extend(["--robot", "ur10", "--out", "s2.json"]);
    refused(dir.path(), &args, &["--robot", "ur10"]);
    assert!(!dir.path().join("s.json").exists() && !dir.path().join("s2.json").exists());
}

#[test]
fn scene_values_and_shapes_are_checked_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let conf = edited_scene(
        d,
        "conf.json",
        "/grasps/0/confidence",
        serde_json::json!(-5),
    );
    refused(
        d,
        &["scene", "validate", conf],
        &[conf, "grasps[0].confidence"],
    );
    let robot = edited_scene(
        d,
        "robot.json",
        "/robot",
        serde_json::json!({"name": "ur10"}),
    );
    refused(d, &["run", robot], &[robot, "robot.name", "ur10"]);
    let tip = serde_json::json!({"name": "rm75", "tip": "link_99"});
    let tip = edited_scene(d, "tip.json", "/robot", tip);
    refused(d, &["run", tip], &[tip, "robot.tip", "link_99"]);
    // A scene written positionally.
    let s = demo_scene();
    let arr: Vec<serde_json::Value> = [
        "schema_version",
        "id",
        "robot",
        "table_z",
        "trajectory",
        "grasps",
        "task",
    ]
    .iter()
    .map(|k| s[*k].clone())
    .collect();
    write(
        dir.path(),
        "pos.json",
        &serde_json::Value::Array(arr).to_string(),
    );
    refused(
        dir.path(),
        &["scene", "validate", "pos.json"],
        &["pos.json", "named keys"],
    );
    // A QGMM model file with a bad value names the key.
    let mut m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(asset("qgmm/rm75.json")).unwrap()).unwrap();
    m["threshold"] = serde_json::json!("low");
    write(dir.path(), "q.json", &m.to_string());
    write(dir.path(), "set.json", r#"{"qgmm_model": "q.json"}"#);
    refused(
        dir.path(),
        &["run", &asset("scenes/demo.json"), "--settings", "set.json"],
        &["q.json", "threshold", "set.json"],
    );
}

#[test]
fn csv_sidecar_may_not_overwrite_the_data() {
    let dir = tempfile::tempdir().unwrap();
    refused(
        dir.path(),
        &[
            "run",
            &asset("scenes/demo.json"),
            "--export",
            "csv",
            "--out",
            "X.json",
        ],
        &["X.json", "sidecar"],
    );
    assert!(!dir.path().join("X.json").exists());
}

#[test]
fn sessions_are_pairs_and_replay_refuses_what_it_cannot_trust() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // Two demos at once: the surviving recording and session come from the same process.
    let spawn = || {
        Command::new(bin())
            .arg("demo")
            .current_dir(d)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap()
    };
    let (mut a, mut b) = (spawn(), spawn());
    assert!(a.wait().unwrap().success() && b.wait().unwrap().success());
    let sp = d.join("sessions/demo.session.json");
    let (session, _) = physv2a_core::session::Session::load(&sp).unwrap();
    assert_eq!(session.verify_rrd(&d.join("sessions/demo.rrd")), None);
    no_temp_files(&d.join("sessions"));
    let (code, _, err) = run_in(d, &["replay", "sessions/demo.session.json"]);
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("warning"), "{err}");
    let text = std::fs::read_to_string(&sp).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    // A newer schema.
    let mut f = v.clone();
    f["schema_version"] = serde_json::json!(99);
    write(d, "future.session.json", &f.to_string());
    refused(
        d,
        &["replay", "future.session.json"],
        &["future.session.json", "schema_version", "99"],
    );
    // Another scene under the old id.
    let mut e = v.clone();
    e["scene"]["table_z"] = serde_json::json!(0.05);
    write(d, "edited.session.json", &e.to_string());
    refused(
        d,
        &["replay", "edited.session.json"],
        &["edited.session.json", "scene", "edited"],
    );
    // Another program version: replays with a warning.
    let mut o = v.clone();
    o["program_version"] = serde_json::json!("0.0.1");
    write(d, "old.session.json", &o.to_string());
    let (code, _, err) = run_in(d, &["replay", "old.session.json"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("0.0.1"), "{err}");
    // A recording that is not the session's (only builds with Rerun write one).
    {
        std::fs::write(d.join("sessions/demo.rrd"), b"not a recording").unwrap();
        let (code, _, err) = run_in(d, &["replay", "sessions/demo.session.json"]);
        assert_eq!(code, 0, "{err}");
        assert!(err.contains("does not belong to this session"), "{err}");
    }
}

#[test]
fn sigterm_leaves_no_temporary_files() {
    let dir = tempfile::tempdir().unwrap();
    let mut child = Command::new(bin())
        .args([
            "qgmm",
            "train",
            "--robot",
            "rm75",
            "--samples",
            "400000",
            "--components",
            "8",
            "--save-samples",
            "samples.json",
            "--out",
            "q.json",
        ])
        .current_dir(dir.path())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    let _ = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status();
    let status = child.wait().unwrap();
    if status.code() == Some(0) {
        return; // finished before the signal: nothing in flight
    }
    no_temp_files(dir.path());
}

#[test]
fn temp_and_lock_files_are_removed_on_request() {
    let dir = tempfile::tempdir().unwrap();
    let t = physv2a_core::io::TempGuard::beside(&dir.path().join("a.json"));
    std::fs::write(t.path(), b"partial").unwrap();
    let lock =
        physv2a_core::io::FileLock::acquire(&dir.path().join("x.lock"), Duration::from_secs(1))
            .unwrap();
    physv2a_core::io::remove_in_flight();
    no_temp_files(dir.path());
    drop((t, lock));
    // A lock whose owner is gone is taken over.
    write(dir.path(), "y.lock", "4294967");
    let l = physv2a_core::io::FileLock::acquire(&dir.path().join("y.lock"), Duration::from_secs(1));
    assert!(l.is_ok());
}
