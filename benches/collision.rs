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
        let ctx = CollisionContext::new(model, &pc.geometry, &settings, &scene, t.table_z, "bench")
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
        let ctx = CollisionContext::new(&model, &geometry, &settings, &scene, 0.0, "bench")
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

criterion_group! {
    name = collision_bench;
    config = Criterion::default().warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(collision_bench);
