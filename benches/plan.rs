//! Gate + score benchmark: M2, first-failure mode, default settings, on the shipped 50-candidate,
//! 100-frame RM75 scenes (the workspace shell is a robot property computed once, outside the
//! timed run). Prints the per-stage breakdown (CPU ms summed over candidates, median of 30 runs).
//!
//! Run: `cargo bench --bench plan`

#![allow(clippy::print_stdout, clippy::unwrap_used, missing_docs)]

#[path = "support/shipped.rs"]
mod shipped;

use std::collections::BTreeMap;
use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use physv2a_core::plan::{Method, Settings};

fn bench(c: &mut Criterion) {
    let settings = Settings::default();
    let mut g = c.benchmark_group("gate+score (M2, 50 candidates × 100 frames, RM75)");
    g.sample_size(30);
    for name in ["demo", "book", "bowl", "peg", "tray"] {
        let (scene, ctx) = shipped::shipped(name, &settings);
        let planner = ctx.planner(&settings).unwrap();
        let mut per_stage: BTreeMap<String, Vec<f64>> = BTreeMap::new();
        for _ in 0..30 {
            let t = planner.run(&scene, Method::M2).unwrap();
            for (k, v) in t.timings_ms {
                per_stage.entry(k.to_string()).or_default().push(v);
            }
        }
        let med = |v: &mut Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        let parts: Vec<String> = per_stage
            .iter_mut()
            .map(|(k, v)| format!("{k} {:.2}", med(v)))
            .collect();
        println!("{name}: median per-stage ms: {}", parts.join(", "));
        g.bench_function(name, |b| {
            b.iter(|| black_box(planner.run(&scene, Method::M2).unwrap()));
        });
    }
    g.finish();
}

/// The panel's classify-only edit (README "Why not"): on the demo in all-stages mode, the
/// stored measurements classified again under another ε_limit, up to the verdicts, the score,
/// the selection and the funnel; beside it, the full all-stages run that an edit of any other
/// key needs.
fn bench_reclassify(c: &mut Criterion) {
    let base = Settings {
        all_stages: true,
        ..Settings::default()
    };
    let (scene, ctx) = shipped::shipped("demo", &base);
    let measured = ctx.planner(&base).unwrap().run(&scene, Method::M2).unwrap();
    let edited = Settings {
        joint_limit_margin: 0.018,
        ..base.clone()
    };
    let planner = ctx.planner(&edited).unwrap();
    let mut g = c.benchmark_group("classify-only edit (demo, all stages, M2)");
    g.sample_size(30);
    g.bench_function("reclassify the stored measurements", |b| {
        b.iter(|| black_box(planner.reclassify(&scene, &measured).unwrap()));
    });
    g.bench_function("full all-stages run", |b| {
        b.iter(|| black_box(planner.run(&scene, Method::M2).unwrap()));
    });
    g.finish();
}

/// The `dynamics` stage and retiming (README "Dynamics and timing"): the Panda on the tray task
/// (seed 3) at 30 fps, M2, under `timing.mode: video` (the stage rejects most candidates at the
/// video's pace) and `retime` (TOPP-RA on 400 grid points and the smooth law for every
/// candidate that reaches the stage). Prints the stage's median CPU ms (summed over candidates).
fn bench_dynamics(c: &mut Criterion) {
    use physv2a_core::plan::settings::{TimingMode, TimingSettings};
    use physv2a_core::scene::synth::{SynthOptions, generate_with};
    let robot = physv2a_core::eval::shipped_synth_robot("panda").unwrap();
    let opts = SynthOptions {
        frame_dt_s: 1.0 / 30.0,
        ..SynthOptions::default()
    };
    let file = generate_with("tray", 3, &robot, &opts).unwrap();
    let scene = physv2a_core::scene::Scene::from_file(file, "synth", "tray").unwrap();
    let mut g = c.benchmark_group("dynamics (Panda, tray seed 3 at 30 fps, M2)");
    g.sample_size(20);
    for mode in [TimingMode::Video, TimingMode::Retime] {
        let settings = Settings {
            timing: TimingSettings {
                mode,
                ..TimingSettings::default()
            },
            ..Settings::default()
        };
        let ctx = physv2a_core::plan::PlanContext::load(
            &scene,
            std::path::Path::new("."),
            "synth",
            &settings,
            "settings",
            &physv2a_core::robot::collision::MeshSearch::from_env(),
        )
        .unwrap();
        let planner = ctx.planner(&settings).unwrap();
        let mut ms: Vec<f64> = (0..20)
            .map(|_| {
                let t = planner.run(&scene, Method::M2).unwrap();
                t.timings_ms
                    .get(&physv2a_core::plan::timing::Timing::Stage(
                        physv2a_core::plan::StageId::Dynamics,
                    ))
                    .copied()
                    .unwrap_or(0.0)
            })
            .collect();
        ms.sort_by(f64::total_cmp);
        println!(
            "{mode:?}: dynamics stage median {:.2} ms (CPU, summed)",
            ms[ms.len() / 2]
        );
        g.bench_function(format!("{mode:?}"), |b| {
            b.iter(|| black_box(planner.run(&scene, Method::M2).unwrap()));
        });
        if mode == TimingMode::Retime {
            bench_topp(&mut g, &scene, &ctx, &settings);
        }
    }
    g.finish();
}

/// TOPP-RA alone (the target: ≤ 1 ms for 100 waypoints) and the whole retiming (TOPP-RA
/// and the smooth law's check) on one 100-waypoint joint trajectory of the scene: the first
/// candidate with a complete one, under its grasp's payload and the default 400 grid points.
fn bench_topp(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    scene: &physv2a_core::scene::Scene,
    ctx: &physv2a_core::plan::PlanContext,
    settings: &Settings,
) {
    use physv2a_core::robot::Data;
    let planner = ctx.planner(settings).unwrap();
    let t = planner.run(scene, Method::M2).unwrap();
    let (c, joints) = t
        .candidates
        .iter()
        .find_map(|c| c.joints.as_ref().map(|j| (c, j)))
        .unwrap();
    let model = &ctx.model;
    let dynamics = physv2a_core::plan::dynamics::DynamicsContext::for_settings(
        model, settings, scene, "bench",
    )
    .unwrap()
    .unwrap();
    let grasp = &scene.grasps[c.id].pose;
    let tcp_from_object =
        physv2a_core::plan::fuse::object_from_tcp(&scene.object[0], grasp).inverse();
    let mut data = Data::new(model);
    let timing = &settings.timing;
    let topp = |data: &mut Data| {
        dynamics
            .topp(model, data, &scene.times, joints, &tcp_from_object, timing)
            .unwrap()
    };
    println!(
        "TOPP-RA on candidate #{}: {} waypoints, {} grid points, {:.3} s for the video's {:.3} s",
        c.id,
        joints.len(),
        timing.grid_points,
        topp(&mut data).t.last().unwrap(),
        scene.times.last().unwrap() - scene.times[0],
    );
    g.bench_function("TOPP-RA, 100 waypoints", |b| {
        b.iter(|| black_box(topp(&mut data)));
    });
    // The grid's density sets the cost: one grid point per waypoint.
    let coarse = physv2a_core::plan::settings::TimingSettings {
        grid_points: 100,
        ..timing.clone()
    };
    g.bench_function("TOPP-RA, 100 waypoints, 100 grid points", |b| {
        b.iter(|| {
            black_box(
                dynamics
                    .topp(
                        model,
                        &mut data,
                        &scene.times,
                        joints,
                        &tcp_from_object,
                        &coarse,
                    )
                    .unwrap(),
            )
        });
    });
    g.bench_function("retime (TOPP-RA + smooth law), 100 waypoints", |b| {
        b.iter(|| {
            black_box(
                dynamics
                    .retime(
                        model,
                        &mut data,
                        &scene.times,
                        joints,
                        &tcp_from_object,
                        timing,
                    )
                    .unwrap(),
            )
        });
    });
}

criterion_group! {
    name = plan_bench;
    config = Criterion::default().warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(3));
    targets = bench, bench_reclassify, bench_dynamics
}
criterion_main!(plan_bench);
