//! QGMM benchmarks: training on 200,000 × 7 poses with 24 components (3 runs, median; the
//! iteration count is printed), and scoring per pose (single and batch), for RM75 and Panda.
//!
//! Run: `cargo bench --bench qgmm`

#![allow(clippy::print_stdout, clippy::unwrap_used, missing_docs)]

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use physv2a_core::reach::{self, EmOptions, Row, TrainOptions};
use physv2a_core::robot::{Robot, TipChoice};

fn bench_robot(c: &mut Criterion, name: &str) {
    let model = Robot::load(name, &TipChoice::Default).unwrap();
    let opts = TrainOptions {
        samples: 200_000,
        held_out: 20_000,
        seed: 0,
        table_z: 0.0,
        threshold_percentile: 1.0,
        em: EmOptions::default(),
    };
    let mut times = Vec::new();
    let mut iters = 0;
    let mut ll = 0.0;
    for _ in 0..3 {
        let t = std::time::Instant::now();
        let (file, _, _) = reach::train(&model, &opts, |_, _| {}).unwrap();
        times.push(t.elapsed().as_secs_f64());
        iters = file.meta.iterations;
        ll = file.meta.final_mean_log_likelihood;
    }
    times.sort_by(f64::total_cmp);
    println!(
        "{name}: training 200,000 poses × 24 component pairs (sampling, EM and threshold included): median {:.2} s over 3 runs ({:.2}–{:.2}), {iters} EM iterations, mean log-likelihood {ll:.4}",
        times[1], times[0], times[2]
    );

    let (_, gmm) = reach::shipped_model(name).unwrap().unwrap();
    let rows: Vec<Row> = reach::sample_tcp_poses(
        &model,
        &reach::SampleOptions {
            count: 10_000,
            seed: 5,
            table_z: 0.0,
            stream: 3,
        },
    );
    let mut g = c.benchmark_group(format!("{name}/qgmm"));
    let mut i = 0;
    g.bench_function("score single pose", |b| {
        b.iter(|| {
            i = (i + 1) % rows.len();
            black_box(gmm.log_likelihood_canonical(black_box(&rows[i])))
        });
    });
    g.throughput(criterion::Throughput::Elements(rows.len() as u64));
    g.bench_function("score batch of 10,000 (single thread)", |b| {
        b.iter(|| {
            let mut s = 0.0;
            for r in &rows {
                s += gmm.log_likelihood_canonical(r);
            }
            black_box(s)
        });
    });
    g.finish();
}

fn benches(c: &mut Criterion) {
    bench_robot(c, "rm75");
    bench_robot(c, "panda");
}

criterion_group! {
    name = qgmm;
    config = Criterion::default().warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = benches
}
criterion_main!(qgmm);
