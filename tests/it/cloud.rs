//! Depth point clouds as obstacles (issue 22): read from PLY (ASCII, binary) and `.npy`,
//! filtered (the table's, the object's and the robot's own points), voxelised, checked, pinned
//! by sessions, and refused with the file and the field when bad.

use std::path::Path;

use physv2a_core::math::{Pose, Vec3};
use physv2a_core::plan::{Method, Settings};
use physv2a_core::scene::Scene;

use crate::common::{asset, run};

fn demo() -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(asset("scenes/demo.json")).unwrap()).unwrap()
}

fn write_ply_binary(path: &Path, pts: &[[f64; 3]]) {
    let mut b = format!(
        "ply\nformat binary_little_endian 1.0\ncomment test cloud\nelement vertex {}\n\
         property float x\nproperty float y\nproperty float z\nproperty uchar red\nend_header\n",
        pts.len()
    )
    .into_bytes();
    for p in pts {
        for v in p {
            b.extend((*v as f32).to_le_bytes());
        }
        b.push(7);
    }
    std::fs::write(path, b).unwrap();
}

fn write_ply_ascii(path: &Path, pts: &[[f64; 3]]) {
    let mut t = format!(
        "ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\nproperty float y\n\
         property float z\nend_header\n",
        pts.len()
    );
    for p in pts {
        // As float32, like the binary file: the same points.
        t += &format!("{} {} {}\n", p[0] as f32, p[1] as f32, p[2] as f32);
    }
    std::fs::write(path, t).unwrap();
}

fn write_npy(path: &Path, pts: &[[f64; 3]]) {
    let mut h = format!(
        "{{'descr': '<f4', 'fortran_order': False, 'shape': ({}, 3), }}",
        pts.len()
    );
    while (10 + h.len() + 1) % 64 != 0 {
        h.push(' ');
    }
    h.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend((h.len() as u16).to_le_bytes());
    out.extend(h.as_bytes());
    for p in pts {
        for v in p {
            out.extend((*v as f32).to_le_bytes());
        }
    }
    std::fs::write(path, out).unwrap();
}

/// A deterministic scatter of `n` points on the surface of a box (centre `c`, half extents
/// `h`, rotated by `rot`).
fn box_surface(n: usize, c: Vec3, h: [f64; 3], rot: &Pose, seed: u64) -> Vec<[f64; 3]> {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|k| {
            let mut u = [
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            ];
            u[k % 3] = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            let local = Vec3::new(u[0] * h[0], u[1] * h[1], u[2] * h[2]);
            let p = rot.transform_point(&local) + c;
            [p.x, p.y, p.z]
        })
        .collect()
}

/// The demo scene's table (a noisy plane), its object at frame 0 and the robot's own bodies at
/// the IK home: everything a depth camera sees that is not an obstacle.
fn own_points(scene: &Scene) -> Vec<[f64; 3]> {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let mut pts: Vec<[f64; 3]> = (0..40_000)
        .map(|_| {
            [
                rng.random_range(-0.3..0.9),
                rng.random_range(-0.7..0.7),
                rng.random_range(-0.004..0.004),
            ]
        })
        .collect();
    let o = scene.file.object.as_ref().unwrap();
    let h = o.size_m.map(|s| 0.5 * s + 0.005);
    let at = scene.object[0];
    pts.extend(box_surface(
        8_000,
        at.pos,
        h,
        &Pose::new(at.rot, Vec3::zeros()),
        2,
    ));
    pts
}

fn scene_with_cloud(dir: &Path, cloud: serde_json::Value) -> std::path::PathBuf {
    let mut s = demo();
    s["point_cloud"] = cloud;
    let p = dir.join("scene.json");
    std::fs::write(&p, s.to_string()).unwrap();
    p
}

fn run_json(scene: &Path) -> serde_json::Value {
    let (code, out, err) = run(&["run", scene.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    serde_json::from_str(&out).unwrap()
}

#[test]
fn the_cameras_view_of_table_and_object_changes_nothing_and_a_box_in_the_way_rejects() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let base = run_json(Path::new(&asset("scenes/demo.json")));
    let demo_scene = Scene::load(Path::new(&asset("scenes/demo.json"))).unwrap();
    // The camera 1 m behind the table, looking down at it: the cloud in the camera's frame.
    let cam = Pose::new(
        physv2a_core::math::so3::exp(&Vec3::new(0.3, -2.0, 0.4)),
        Vec3::new(1.2, 0.1, 0.9),
    );
    let to_cam = |p: &[f64; 3]| {
        let c = cam.inverse().transform_point(&Vec3::new(p[0], p[1], p[2]));
        [c.x, c.y, c.z]
    };
    let frame = serde_json::json!({
        "position": [cam.pos.x, cam.pos.y, cam.pos.z],
        "quaternion_xyzw": physv2a_core::math::quat::from_rotation(&cam.rot),
    });
    let own: Vec<[f64; 3]> = own_points(&demo_scene).iter().map(to_cam).collect();
    write_ply_binary(&d.join("own.ply"), &own);
    let sp = scene_with_cloud(
        d,
        serde_json::json!({"id": "camera", "path": "own.ply", "frame": frame}),
    );
    let own_run = run_json(&sp);
    assert_eq!(own_run["funnel"], base["funnel"]);
    assert_eq!(own_run["selected"], base["selected"]);
    // Without removing the object's points, the gripper meets them at the grasp.
    let sp = scene_with_cloud(
        d,
        serde_json::json!({"id": "camera", "path": "own.ply", "frame": frame,
                           "exclude_object": false}),
    );
    let seen = run_json(&sp);
    let collided = seen["candidates"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| c["quantity"].to_string().contains("obstacle:camera"))
        .count();
    assert!(collided > 0, "{}", seen["funnel"]);
    // A box the object passes through half-way (frame 50 is neither frame 0 nor the table):
    // every trajectory carrying the object meets it.
    let mid = demo_scene.object[50];
    let mut pts = own_points(&demo_scene);
    pts.extend(box_surface(
        6_000,
        mid.pos,
        [0.04, 0.04, 0.04],
        &Pose::IDENTITY,
        3,
    ));
    let pts: Vec<[f64; 3]> = pts.iter().map(to_cam).collect();
    write_ply_binary(&d.join("box.ply"), &pts);
    let sp = scene_with_cloud(
        d,
        serde_json::json!({"id": "camera", "path": "box.ply", "frame": frame}),
    );
    let blocked = run_json(&sp);
    assert!(blocked["selected"].is_null(), "{}", blocked["selected"]);
    let sel = base["selected"].as_u64().unwrap() as usize;
    let failure = blocked["candidates"][sel]["quantity"].to_string();
    assert!(failure.contains("obstacle:camera"), "{failure}");
}

#[test]
fn ply_ascii_ply_binary_and_npy_give_the_same_voxels() {
    physv2a_interop::formats::install();
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let demo_scene = Scene::load(Path::new(&asset("scenes/demo.json"))).unwrap();
    let mut pts = own_points(&demo_scene);
    pts.extend(box_surface(
        3_000,
        Vec3::new(0.5, -0.3, 0.165),
        [0.05, 0.08, 0.1],
        &Pose::IDENTITY,
        4,
    ));
    write_ply_binary(&d.join("c.ply"), &pts);
    write_ply_ascii(&d.join("a.ply"), &pts);
    write_npy(&d.join("c.npy"), &pts);
    let mut seen = Vec::new();
    for f in ["c.ply", "a.ply", "c.npy"] {
        let sp = scene_with_cloud(
            d,
            serde_json::json!({"path": f, "voxel_m": 0.02,
                "frame": {"position": [0, 0, 0], "quaternion_xyzw": [0, 0, 0, 1]},
                "crop": {"min_m": [-1, -1, -0.5], "max_m": [1, 1, 1]}}),
        );
        let sc = Scene::load(&sp).unwrap();
        let ctx = physv2a_core::plan::context::PlanContext::load(
            &sc,
            d,
            "scene",
            &Settings::default(),
            "settings",
            &Default::default(),
        )
        .unwrap();
        let t = ctx
            .run(&sc, &Settings::default(), Method::M2, None)
            .unwrap();
        let o = t
            .obstacles
            .iter()
            .find(|o| o.id == "point_cloud")
            .unwrap()
            .clone();
        let v = o.voxels.as_ref().unwrap();
        assert_eq!(v.counts.read, pts.len());
        assert!(
            v.counts.table > 30_000 && v.counts.object > 5_000,
            "{:?}",
            v.counts
        );
        // The box's 3000 points remain (its bottom face rests 5 cm above the table).
        assert!(v.counts.kept >= 2_900, "{:?}", v.counts);
        seen.push(o);
    }
    assert_eq!(seen[0], seen[1]);
    assert_eq!(seen[0], seen[2]);
}

#[test]
fn bad_clouds_are_refused_naming_the_file_and_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let frame = serde_json::json!({"position": [0, 0, 0], "quaternion_xyzw": [0, 0, 0, 1]});
    let refuse = |cloud: serde_json::Value, names: &[&str]| {
        let sp = scene_with_cloud(d, cloud);
        let (code, _, err) = run(&["run", sp.to_str().unwrap()]);
        assert_eq!(code, 2, "{err}");
        for n in names {
            assert!(err.contains(n), "should name {n:?}: {err}");
        }
    };
    refuse(
        serde_json::json!({"id": "cam", "path": "missing.ply", "frame": frame}),
        &["scene.json", "point_cloud.path", "missing.ply", "cam"],
    );
    std::fs::write(
        d.join("nan_ascii.ply"),
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
         property float z\nend_header\n0 0 0\n1 1 1\nnan 0 1\n",
    )
    .unwrap();
    refuse(
        serde_json::json!({"path": "nan_ascii.ply", "frame": frame}),
        &["point_cloud.path", "nan_ascii.ply", "Line 2"],
    );
    write_ply_binary(
        &d.join("nan.ply"),
        &[[0.0; 3], [1.0; 3], [f64::NAN, 0.0, 1.0]],
    );
    refuse(
        serde_json::json!({"path": "nan.ply", "frame": frame}),
        &["point_cloud.path", "nan.ply", "point 2"],
    );
    std::fs::write(d.join("junk.ply"), "not a ply at all").unwrap();
    refuse(
        serde_json::json!({"path": "junk.ply", "frame": frame}),
        &["point_cloud.path", "junk.ply", "PLY"],
    );
    write_ply_binary(&d.join("ok.ply"), &[[0.0, 0.0, 0.5], [1.0, 1.0, 0.5]]);
    refuse(
        serde_json::json!({"path": "ok.ply", "frame": frame, "voxel_m": 0}),
        &["point_cloud.voxel_m", "(0, 1]"],
    );
    refuse(
        serde_json::json!({"path": "ok.ply", "frame": frame, "voxel_m": 1e-6}),
        &["point_cloud.voxel_m", "too small"],
    );
    refuse(
        serde_json::json!({"path": "ok.ply", "frame": frame, "voxels": 0.1}),
        &["scene.json", "voxels"],
    );
    refuse(
        serde_json::json!({"path": "ok.ply", "frame": frame,
                           "crop": {"min_m": [0, 0, 1], "max_m": [1, 1, 0]}}),
        &["point_cloud.crop"],
    );
    refuse(
        serde_json::json!({"path": "ok.ply",
            "frame": {"position": [0, 0, 0], "quaternion_xyzw": [0, 0, 0, 2]}}),
        &["point_cloud.frame"],
    );
    std::fs::write(d.join("cloud.xyz"), "0 0 0\n").unwrap();
    refuse(
        serde_json::json!({"path": "cloud.xyz", "frame": frame}),
        &["cloud.xyz", ".ply or .npy"],
    );
    // Through the importer: the result is validated before anything is written.
    let (code, _, err) = run(&[
        "scene",
        "add-obstacle",
        &asset("scenes/demo.json"),
        "--out",
        d.join("out.json").to_str().unwrap(),
        "--point-cloud",
        d.join("nan.ply").to_str().unwrap(),
        "--cloud-frame",
        "0,0,0,0,0,0,1",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("point 2"), "{err}");
    assert!(!d.join("out.json").exists());
}

#[test]
fn add_obstacle_writes_a_cloud_that_a_session_pins() {
    physv2a_interop::formats::install();
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cloud = d.join("wall.npy");
    let pts = box_surface(
        2_000,
        Vec3::new(0.6, 0.0, 0.3),
        [0.01, 0.3, 0.2],
        &Pose::IDENTITY,
        5,
    );
    write_npy(&cloud, &pts);
    let out = d.join("with_wall.json");
    let (code, stdout, err) = run(&[
        "scene",
        "add-obstacle",
        &asset("scenes/demo.json"),
        "--out",
        out.to_str().unwrap(),
        "--point-cloud",
        cloud.to_str().unwrap(),
        "--cloud-frame",
        "0,0,0,0,0,0,1",
        "--voxel-m",
        "0.015",
        "--id",
        "wall",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("with_wall.json"), "{stdout}");
    let sc = Scene::load(&out).unwrap();
    assert_eq!(sc.clouds.len(), 1);
    assert_eq!(sc.clouds[0].id, "wall");
    assert_eq!(sc.clouds[0].voxel_m, 0.015);
    // `robot collide --scene` reports the wall as a pair.
    let (code, json, err) = run(&[
        "robot",
        "collide",
        "rm75",
        "--q",
        "0,0,0,0,0,0,0",
        "--scene",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(json.contains("obstacle:wall"), "{json}");
    // A session pins the cloud's file; a changed file is refused.
    let s = physv2a_core::session::Session::new(
        &sc,
        &Settings::default(),
        Method::M2,
        Default::default(),
    );
    let abs = std::fs::canonicalize(&cloud).unwrap().display().to_string();
    assert!(s.files_sha256.contains_key(&abs), "{:?}", s.files_sha256);
    let text = serde_json::to_string(&s).unwrap();
    physv2a_core::session::Session::parse(&text, "s.session.json").unwrap();
    write_npy(&cloud, &pts[..1000]);
    let e = physv2a_core::session::Session::parse(&text, "s.session.json")
        .unwrap_err()
        .to_string();
    assert!(e.contains("files_sha256") && e.contains("changed"), "{e}");
}
