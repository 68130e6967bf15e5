//! Panel benchmark (feature `gui`): one UI frame of the debugger panel on the demo scene (M3),
//! laid out and tessellated by egui in the kittest harness at 1500 × 950 (no GPU upload), and
//! the latency from an edited S-Mask cell to its refined result on screen.
//!
//! Run: `cargo bench --bench panel`

#![allow(clippy::print_stdout, clippy::unwrap_used, missing_docs)]

use std::sync::Arc;
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use eframe::egui;
use egui_kittest::Harness;
use physv2a_core::plan::{Method, Settings};
use physv2a_core::scene::Scene;
use physv2a_panel::{EditState, PanelApp};

fn harness() -> Harness<'static, PanelApp> {
    let path = format!("{}/assets/scenes/demo.json", env!("CARGO_MANIFEST_DIR"));
    let scene = Scene::load(std::path::Path::new(&path)).unwrap();
    let mask = physv2a_core::smask::suggest_heuristic(&scene).unwrap();
    let settings = Settings::default();
    let ws = physv2a_panel::workspace(
        scene,
        std::path::Path::new("."),
        &path,
        &settings,
        &physv2a_core::robot::collision::MeshSearch::from_env(),
    )
    .unwrap();
    let edit = EditState {
        settings,
        method: Method::M3,
        mask: Some(mask),
        changed_cells: Vec::new(),
    };
    let app = PanelApp::new(Arc::new(ws), edit, "bench".into());
    Harness::builder()
        .with_size(egui::vec2(1500.0, 950.0))
        .with_pixels_per_point(1.0)
        .build_ui_state(|ui, app: &mut PanelApp| app.show(ui), app)
}

fn settle(h: &mut Harness<'_, PanelApp>) {
    while h.state().busy() || h.state().trace.is_none() {
        h.step();
    }
}

fn bench(c: &mut Criterion) {
    let mut h = harness();
    settle(&mut h);
    let mut g = c.benchmark_group("panel (demo, M3, 1500 × 950)");
    g.bench_function("one UI frame (layout + tessellation)", |b| {
        b.iter(|| h.step());
    });
    g.finish();
    // Edit → result: toggle one transport cell between two levels; count the time until the
    // new trace is shown, against the refinement time the trace reports.
    let mut lat = Vec::new();
    let mut refine_ms = Vec::new();
    let mut job_ms = Vec::new();
    for k in 0..10 {
        let before = h.state().edit.clone();
        let level = if k % 2 == 0 { 0.1 } else { 0.3 };
        h.state_mut().edit.set_cell(1, 0, level);
        let t = Instant::now();
        h.state_mut().apply(before);
        settle(&mut h);
        lat.push(t.elapsed().as_secs_f64() * 1e3);
        job_ms.push(h.state().last_run_millis().unwrap_or(0.0));
        let tr = h.state().trace.as_ref().unwrap();
        refine_ms.push(
            tr.timings_ms
                .get(&physv2a_core::plan::Timing::Refinement)
                .copied()
                .unwrap_or(0.0),
        );
    }
    let med = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    println!(
        "edited mask cell → refined result shown: median {:.1} ms (the worker's job {:.1} ms, of which the refinement {:.1} ms; the gate's trace is reused)",
        med(&mut lat),
        med(&mut job_ms),
        med(&mut refine_ms)
    );
}

criterion_group! {
    name = panel_bench;
    config = Criterion::default().warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(3));
    targets = bench
}
criterion_main!(panel_bench);
