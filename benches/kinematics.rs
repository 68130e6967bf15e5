//! Kinematics benchmarks: FK, Jacobian, one IK iteration, cold IK with restarts on 10,000
//! random reachable targets (success rate with a 95 % Wilson interval), and warm sequential IK
//! per waypoint on smooth joint-space sine trajectories — for RM75 and Panda.
//!
//! Run: `cargo bench --bench kinematics`

#![allow(clippy::print_stdout, clippy::unwrap_used, missing_docs)]

use std::hint::black_box;
use std::time::Instant;

use criterion::{Criterion, criterion_group, criterion_main};
use physv2a_core::math::Pose;
use physv2a_core::robot::{self, Data, IkOptions, Model, Robot, SeqOptions, TipChoice};
use rand::SeedableRng as _;

fn random_qs(model: &Model, n: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let mut q = vec![0.0; model.dof()];
            model.random_configuration(&mut rng, &mut q);
            q
        })
        .collect()
}

fn targets(model: &Model, qs: &[Vec<f64>]) -> Vec<Pose> {
    let mut data = Data::new(model);
    qs.iter().map(|q| *robot::fk(model, &mut data, q)).collect()
}

/// Smooth joint-space sine trajectory: 100 waypoints, about 1.5 cm of TCP motion per step.
fn sine_trajectory(model: &Model, k: u64) -> (Vec<f64>, Vec<Pose>) {
    let n = model.dof();
    let mid = model.mid_configuration();
    let mut data = Data::new(model);
    let phase: Vec<f64> = (0..n)
        .map(|i| (i as f64 * 0.7 + k as f64 * 1.3) % std::f64::consts::TAU)
        .collect();
    let q_at = |t: f64| -> Vec<f64> {
        (0..n)
            .map(|i| {
                let j = &model.joints[i];
                let amp = 0.25 * j.range().min(2.0 * std::f64::consts::PI);
                mid[i] + amp * (std::f64::consts::TAU * t + phase[i]).sin()
            })
            .collect()
    };
    // Scale the time so that the mean TCP step is ≈ 1.5 cm.
    let mut prev = *robot::fk(model, &mut data, &q_at(0.0));
    let mut len = 0.0;
    for s in 1..=1000 {
        let p = *robot::fk(model, &mut data, &q_at(s as f64 / 1000.0));
        len += (p.pos - prev.pos).norm();
        prev = p;
    }
    let span = (0.015 * 99.0 / len).min(1.0);
    let q0 = q_at(0.0);
    let poses = (0..100)
        .map(|s| *robot::fk(model, &mut data, &q_at(span * s as f64 / 99.0)))
        .collect();
    (q0, poses)
}

fn wilson(successes: usize, n: usize) -> (f64, f64) {
    let z = 1.96;
    let n = n as f64;
    let p = successes as f64 / n;
    let denom = 1.0 + z * z / n;
    let centre = (p + z * z / (2.0 * n)) / denom;
    let half = z * ((p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt()) / denom;
    (centre - half, centre + half)
}

fn bench_robot(c: &mut Criterion, name: &str) {
    let model = Robot::load(name, &TipChoice::Default).unwrap();
    let qs = random_qs(&model, 10_000, 7);
    let tg = targets(&model, &qs);
    let seeds = random_qs(&model, 10_000, 99);
    let mut data = Data::new(&model);

    let mut g = c.benchmark_group(name);
    // Configurations in one flat buffer (1,024 of them, cycled with a mask), so the harness adds
    // a pointer bump rather than a division and a heap indirection per call.
    let n = model.dof();
    let flat: Vec<f64> = qs.iter().take(1024).flatten().copied().collect();
    let mut i = 0usize;
    g.bench_function("fk", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            black_box(
                robot::fk(&model, &mut data, black_box(&flat[i * n..i * n + n]))
                    .pos
                    .x,
            );
        });
    });
    g.bench_function("jacobian (incl. fk)", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            robot::jacobian(&model, &mut data, black_box(&flat[i * n..i * n + n]));
            black_box(data.jacobian_column(0)[0]);
        });
    });
    // Inverse dynamics (RNEA, FK included) at random (q, dq, ddq).
    let dq: Vec<f64> = flat.iter().map(|v| 0.5 * v.sin()).collect();
    let ddq: Vec<f64> = flat.iter().map(|v| 2.0 * v.cos()).collect();
    let mut tau = vec![0.0; n];
    g.bench_function("rnea (incl. fk)", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            let r = i * n..i * n + n;
            robot::dynamics::rnea(
                &model,
                &mut data,
                black_box(&flat[r.clone()]),
                &dq[r.clone()],
                &ddq[r],
                None,
                &mut tau,
            );
            black_box(tau[0]);
        });
    });
    // σ_min / κ of the scaled Jacobian (the singularity stage's per-waypoint cost) and the
    // eigenvalue call inside it, ours against nalgebra's on the same Gram matrices.
    g.bench_function("conditioning (incl. jacobian)", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            robot::jacobian(&model, &mut data, black_box(&flat[i * n..i * n + n]));
            black_box(robot::conditioning(&data, robot::L0_DEFAULT).sigma_min);
        });
    });
    let grams: Vec<_> = (0..1024)
        .map(|k| {
            robot::jacobian(&model, &mut data, &flat[k * n..k * n + n]);
            robot::scaled_jacobian_gram(&data, robot::L0_DEFAULT)
        })
        .collect();
    g.bench_function("sym6 eigenvalues of J_s J_s^T", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            black_box(physv2a_core::math::sym6::eigenvalues_of(black_box(
                &grams[i],
            )));
        });
    });
    g.bench_function("nalgebra symmetric_eigenvalues of J_s J_s^T", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            black_box(black_box(&grams[i]).symmetric_eigenvalues());
        });
    });
    // IK iterations: 10 damped steps (each FK + Jacobian + residual + 6×6 solve + limit
    // projection, plus the final check); the per-iteration figure is the time divided by 10.
    let one_iter = IkOptions {
        max_iters: 10,
        restarts: 0,
        tol_pos_m: 0.0,
        tol_rot_rad: 0.0,
        stall_iters: 0,
        ..IkOptions::default()
    };
    let mut qout = vec![0.0; model.dof()];
    g.bench_function("ik 10 iterations", |b| {
        b.iter(|| {
            i = (i + 1) % qs.len();
            black_box(robot::solve_into(
                &model, &mut data, &tg[i], &seeds[i], &one_iter, &mut qout,
            ));
        });
    });

    // Cold IK with restarts: one pass over all 10,000 targets for the success rate and mean.
    let cold = IkOptions::default();
    let start = Instant::now();
    let mut ok = 0;
    let mut iters = 0;
    for (t, s) in tg.iter().zip(&seeds) {
        let r = robot::solve_into(&model, &mut data, t, s, &cold, &mut qout);
        ok += usize::from(r.converged);
        iters += r.iterations;
    }
    let mean_us = start.elapsed().as_secs_f64() * 1e6 / tg.len() as f64;
    let (lo, hi) = wilson(ok, tg.len());
    println!(
        "{name}: cold IK on {} random reachable targets (random seeds, {} restarts): success {:.2} % (95 % CI {:.2}–{:.2} %), mean {:.1} µs per solve incl. failures, {:.1} iterations",
        tg.len(),
        cold.restarts,
        100.0 * ok as f64 / tg.len() as f64,
        100.0 * lo,
        100.0 * hi,
        mean_us,
        iters as f64 / tg.len() as f64
    );
    g.sample_size(20);
    g.bench_function("cold ik with restarts (per solve)", |b| {
        b.iter(|| {
            i = (i + 1) % qs.len();
            black_box(robot::solve_into(
                &model, &mut data, &tg[i], &seeds[i], &cold, &mut qout,
            ));
        });
    });

    // Warm sequential IK on smooth 100-waypoint sine trajectories.
    let trajs: Vec<_> = (0..20).map(|k| sine_trajectory(&model, k)).collect();
    let seq = SeqOptions::default();
    let mut ok_wp = 0;
    let mut total_wp = 0;
    for (q0, poses) in &trajs {
        let r = robot::solve_sequence(&model, &mut data, poses, q0, &seq, false);
        ok_wp += r
            .status
            .iter()
            .filter(|s| **s == robot::WaypointStatus::Converged)
            .count();
        total_wp += poses.len();
    }
    let mut it_wp = 0;
    for (q0, poses) in &trajs {
        let r = robot::solve_sequence(&model, &mut data, poses, q0, &seq, false);
        it_wp += r.iterations.iter().sum::<usize>();
    }
    println!(
        "{name}: warm sequential IK: {ok_wp}/{total_wp} waypoints converged to 1e-5 m / 1e-4 rad, {:.2} iterations per waypoint",
        it_wp as f64 / total_wp as f64
    );
    let mut k = 0;
    g.bench_function("sequential ik (100 waypoints)", |b| {
        b.iter(|| {
            k = (k + 1) % trajs.len();
            let (q0, poses) = &trajs[k];
            black_box(robot::solve_sequence(
                &model, &mut data, poses, q0, &seq, false,
            ));
        });
    });
    g.finish();
}

fn benches(c: &mut Criterion) {
    bench_robot(c, "rm75");
    bench_robot(c, "panda");
}

criterion_group! {
    name = kinematics;
    config = Criterion::default().warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = benches
}
criterion_main!(kinematics);
