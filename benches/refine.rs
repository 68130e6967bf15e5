//! Refinement benchmark: levels 1 and 2 of the selected trajectory (100 frames, default
//! settings, the heuristic S-Mask) on the shipped RM75 scenes, the gate run once outside the
//! timed loop. Prints the trial counts and which levels ran.
//!
//! Run: `cargo bench --bench refine`

#![allow(clippy::print_stdout, clippy::unwrap_used, missing_docs)]

#[path = "support/shipped.rs"]
mod shipped;

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use physv2a_core::plan::{Method, Settings};

fn bench(c: &mut Criterion) {
    let settings = Settings::default();
    let mut g = c.benchmark_group("refinement (M3, levels 1+2, 100 frames, RM75)");
    g.sample_size(20);
    for name in ["demo", "book", "bowl", "peg", "tray"] {
        let (scene, ctx) = shipped::shipped(name, &settings);
        let planner = ctx.planner(&settings).unwrap();
        let trace = planner.run_with_mask(&scene, Method::M3, None).unwrap();
        let Some(r) = &trace.refinement else {
            println!("{name}: no selection, nothing to refine");
            continue;
        };
        println!(
            "{name}: levels {:?}, level-1 configurations {}, level-2 trials {} (kept {}), reconnections {}; min sigma {:.4} -> {:.4}, max kappa {:.2} -> {:.2}",
            r.levels_used,
            r.effort.level1_configs,
            r.effort.level2_trials,
            r.effort.level2_accepted,
            r.effort.level2_reconnections,
            r.before.min_sigma_min,
            r.after.min_sigma_min,
            r.before.max_kappa,
            r.after.max_kappa
        );
        g.bench_function(name, |b| {
            b.iter(|| black_box(planner.refine_selected(&scene, &trace, Method::M3).unwrap()));
        });
    }
    g.finish();
}

criterion_group! {
    name = refine_bench;
    config = Criterion::default().warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(refine_bench);
