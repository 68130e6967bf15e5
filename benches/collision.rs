//! Collision-stage benchmark: the cost per waypoint (FK + body placement + the closest pair by
//! clearance, as the gate's `collision` stage runs it) on both shipped robots, over the joint
//! trajectories of the candidates that reach the stage on the shipped scenes (RM75: the gate's
//! own use, first-failure mode; and every complete trajectory of `--all-stages`, whose
//! best-effort configurations often interpenetrate and need EPA for the depth) and over seeded
//! random configurations (both robots).
//!
//! Run: `cargo bench --bench collision`

#![allow(clippy::print_stdout, clippy::unwrap_used, missing_docs)]

#[path = "support/shipped.rs"]
mod shipped;

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use physv2a_core::plan::collision::CollisionContext;
use physv2a_core::plan::{Method, Settings};
use physv2a_core::robot::collision::{GeometryData, MeshSearch, closest, place};
use physv2a_core::robot::{Data, Model, Robot, TipChoice};
use physv2a_core::scene::Scene;

fn per_waypoint(
    ctx: &CollisionContext,
    model: &Model,
    data: &mut Data,
    gdata: &mut GeometryData,
    qs: &[Vec<f64>],
) -> f64 {
    let mut acc = 0.0;
    let geometry = &ctx.geometry;
    for (t, q) in qs.iter().enumerate() {
        place(model, geometry, data, gdata, q);
        if let Some(c) = closest(
            geometry,
            &ctx.setup,
            None,
            &ctx.rule(t % ctx.split.frames),
            data,
            gdata,
        ) {
            acc += c.clearance();
        }
    }
    acc
}

fn bench(c: &mut Criterion) {
    let settings = Settings::default();
    let mut g = c.benchmark_group("collision stage per waypoint");
    // Gate trajectories on the shipped scenes (every candidate with complete joints).
    for (name, all_stages) in [
        ("demo", false),
        ("bowl", false),
        ("peg", false),
        ("demo", true),
    ] {
        let (scene, pc) = shipped::shipped(name, &settings);
        let model = &pc.model;
        let all = Settings {
            all_stages,
            ..settings.clone()
        };
        let t = pc.planner(&all).unwrap().run(&scene, Method::M2).unwrap();
        let qs: Vec<Vec<f64>> = t
            .candidates
            .iter()
            .filter(|c| c.collision.is_some())
            .filter_map(|c| c.joints.clone())
            .filter(|j| j.len() == scene.times.len())
            .flatten()
            .collect();
        let ctx = CollisionContext::new(
            model,
            &pc.geometry,
            &settings,
            &scene,
            t.table_z,
            &t.home,
            "bench",
        )
        .unwrap()
        .unwrap();
        let mut data = Data::new(model);
        let mut gdata = GeometryData::new(&pc.geometry);
        g.throughput(Throughput::Elements(qs.len() as u64));
        let mode = if all_stages { "all stages" } else { "gate" };
        g.bench_function(
            format!("rm75 {name} {mode} ({} waypoints)", qs.len()),
            |b| {
                b.iter(|| black_box(per_waypoint(&ctx, model, &mut data, &mut gdata, &qs)));
            },
        );
    }
    // Random configurations, both robots (a table at z = 0, the demo scene's phases).
    let path = format!(
        "{}/assets/scenes/demo.json",
        concat!(env!("CARGO_MANIFEST_DIR"), "/../..")
    );
    let scene = Scene::load(std::path::Path::new(&path)).unwrap();
    for robot in ["rm75", "panda"] {
        use rand::SeedableRng as _;
        let spec = Robot::resolve(robot).unwrap();
        let model = spec.build(&TipChoice::Default).unwrap();
        let geometry = std::sync::Arc::new(spec.geometry(&model, &MeshSearch::from_env()).unwrap());
        let home = vec![0.0; model.dof()];
        let ctx = CollisionContext::new(&model, &geometry, &settings, &scene, 0.0, &home, "bench")
            .unwrap()
            .unwrap();
        let mut gdata = GeometryData::new(&geometry);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let qs: Vec<Vec<f64>> = (0..1000)
            .map(|_| {
                let mut q = vec![0.0; model.dof()];
                model.random_configuration(&mut rng, &mut q);
                q
            })
            .collect();
        let mut data = Data::new(&model);
        g.throughput(Throughput::Elements(qs.len() as u64));
        g.bench_function(format!("{robot} random (1000 configurations)"), |b| {
            b.iter(|| black_box(per_waypoint(&ctx, &model, &mut data, &mut gdata, &qs)));
        });
    }
    g.finish();
}

/// A depth camera's 200,000 points over the demo scene: the table (150,000, ±4 mm), the object
/// at frame 0 (20,000), a 10 cm box (20,000) and the robot's base column (10,000).
fn camera_points(scene: &Scene) -> Vec<physv2a_core::math::Vec3> {
    use physv2a_core::math::Vec3;
    use rand::{RngExt as _, SeedableRng as _};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut pts = Vec::with_capacity(200_000);
    for _ in 0..150_000 {
        pts.push(Vec3::new(
            rng.random_range(-0.3..0.9),
            rng.random_range(-0.7..0.7),
            rng.random_range(-0.004..0.004),
        ));
    }
    let mut surface = |n: usize, c: Vec3, h: Vec3, rot: &physv2a_core::math::Mat3| {
        for k in 0..n {
            let mut u = Vec3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            );
            u[k % 3] = if k % 2 == 0 { 1.0 } else { -1.0 };
            pts.push(c + rot * u.component_mul(&h));
        }
    };
    let at = scene.object[0];
    let size = scene.file.object.as_ref().map_or([0.1; 3], |o| o.size_m);
    surface(20_000, at.pos, Vec3::from(size) * 0.5, &at.rot);
    let eye = physv2a_core::math::Mat3::identity();
    surface(
        20_000,
        Vec3::new(0.55, 0.12, 0.08),
        Vec3::repeat(0.05),
        &eye,
    );
    surface(
        10_000,
        Vec3::new(0.0, 0.0, 0.1),
        Vec3::new(0.06, 0.06, 0.1),
        &eye,
    );
    pts
}

fn bench_cloud(c: &mut Criterion) {
    use physv2a_core::plan::cloud::cloud_obstacles;
    use physv2a_core::plan::context::PlanContext;
    use physv2a_core::scene::cloud::Cloud;
    let settings = Settings::default();
    let path = format!(
        "{}/assets/scenes/demo.json",
        concat!(env!("CARGO_MANIFEST_DIR"), "/../..")
    );
    let mut scene = Scene::load(std::path::Path::new(&path)).unwrap();
    let pc = PlanContext::load(
        &scene,
        std::path::Path::new("."),
        "demo",
        &settings,
        "settings",
        &MeshSearch::default(),
    )
    .unwrap();
    let pts = camera_points(&scene);
    scene.clouds = vec![Cloud {
        id: "camera".into(),
        path: "camera.ply".into(),
        resolved: "camera.ply".into(),
        frame: physv2a_core::math::Pose::IDENTITY,
        voxel_m: 0.01,
        exclude_object: true,
        read: pts.len(),
        points: std::sync::Arc::new(pts),
    }];
    let mut g = c.benchmark_group("point cloud");
    g.throughput(Throughput::Elements(200_000));
    g.bench_function("filter and voxelise 200000 points (1 cm)", |b| {
        b.iter(|| {
            // A fresh cache: the whole filter and voxelisation every time.
            let mut s = scene.clone();
            s.cloud_cache = Default::default();
            black_box(cloud_obstacles(
                &s,
                &pc.model,
                &pc.geometry,
                &pc.home,
                0.0,
                &settings,
            ))
        });
    });
    g.finish();
}

criterion_group! {
    name = collision_bench;
    config = Criterion::default().warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(3));
    targets = bench, bench_cloud
}
criterion_main!(collision_bench);
