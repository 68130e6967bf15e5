//! QGMM: EM recovers known mixtures, the curve is monotone, scoring equals the density formula,
//! files round-trip exactly and corrupted ones are refused, the double cover is handled.

use physv2a_core::math::{Mat3, Pose, Vec3};
use physv2a_core::reach::{self, EmOptions, Gmm, QgmmFile, Row, TrainOptions};
use physv2a_core::robot::{Robot, TipChoice};
use rand::{RngExt as _, SeedableRng as _};

fn normal(rng: &mut rand_chacha::ChaCha8Rng) -> f64 {
    // Box–Muller.
    let u: f64 = rng.random_range(f64::EPSILON..1.0);
    let v: f64 = rng.random_range(0.0..1.0);
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

fn known_mixture() -> (Vec<f64>, Vec<Row>, Vec<[[f64; 7]; 7]>) {
    let weights = vec![0.5, 0.3, 0.2];
    let means = vec![
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [3.0, -2.0, 1.0, 0.5, 0.0, 2.0, -1.0],
        [-3.0, 2.0, 2.0, -1.0, 1.5, 0.0, 1.0],
    ];
    let mut covs = Vec::new();
    for k in 0..3 {
        let mut a = [[0.0; 7]; 7];
        for (i, row) in a.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = if i == j {
                    0.2 + 0.1 * k as f64 + 0.02 * i as f64
                } else if i.abs_diff(j) == 1 {
                    0.05
                } else {
                    0.0
                };
            }
        }
        covs.push(a);
    }
    (weights, means, covs)
}

fn sample_mixture(n: usize, seed: u64) -> Vec<Row> {
    let (w, mu, cov) = known_mixture();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let chols: Vec<_> = cov
        .iter()
        .map(|c| {
            nalgebra::SMatrix::<f64, 7, 7>::from_fn(|i, j| c[i][j])
                .cholesky()
                .unwrap()
                .l()
        })
        .collect();
    (0..n)
        .map(|_| {
            let u: f64 = rng.random_range(0.0..1.0);
            let k = if u < w[0] {
                0
            } else if u < w[0] + w[1] {
                1
            } else {
                2
            };
            let z = nalgebra::SVector::<f64, 7>::from_fn(|_, _| normal(&mut rng));
            let x = chols[k] * z;
            std::array::from_fn(|i| mu[k][i] + x[i])
        })
        .collect()
}

#[test]
fn em_recovers_a_known_mixture() {
    let data = sample_mixture(30_000, 1);
    let o = EmOptions {
        components: 3,
        seed: 4,
        ..EmOptions::default()
    };
    assert!(!o.symmetric_quaternion);
    let (g, rep) = reach::fit(&data, &o, |_, _| {}).unwrap();
    let (w, mu, cov) = known_mixture();
    for k in 0..3 {
        // Match by nearest mean.
        let j = (0..3)
            .min_by(|&a, &b| {
                let da: f64 = (0..7).map(|i| (g.means[a][i] - mu[k][i]).powi(2)).sum();
                let db: f64 = (0..7).map(|i| (g.means[b][i] - mu[k][i]).powi(2)).sum();
                da.total_cmp(&db)
            })
            .unwrap();
        assert!(
            (g.weights[j] - w[k]).abs() < 0.02,
            "weight {k}: {} vs {}",
            g.weights[j],
            w[k]
        );
        for i in 0..7 {
            assert!((g.means[j][i] - mu[k][i]).abs() < 0.03, "mean {k}[{i}]");
            for l in 0..7 {
                assert!(
                    (g.covariances[j][i][l] - cov[k][i][l]).abs() < 0.03,
                    "cov {k}[{i}][{l}]"
                );
            }
        }
    }
    // The curve never decreases beyond rounding.
    for p in rep.curve.windows(2) {
        assert!(p[1] >= p[0] - 1e-9, "{:?}", rep.curve);
    }
    assert!(rep.converged);
}

fn direct_log_density(g: &Gmm, x: &Row) -> f64 {
    let mut p = 0.0;
    for k in 0..g.components() {
        let c = nalgebra::SMatrix::<f64, 7, 7>::from_fn(|i, j| g.covariances[k][i][j]);
        let d = nalgebra::SVector::<f64, 7>::from_fn(|i, _| x[i] - g.means[k][i]);
        let maha = (d.transpose() * c.try_inverse().unwrap() * d)[0];
        p += g.weights[k] * (-0.5 * maha).exp()
            / ((std::f64::consts::TAU).powi(7) * c.determinant()).sqrt();
    }
    p.ln()
}

#[test]
fn score_equals_the_mixture_density_formula() {
    let (_, g) = reach::shipped_model("rm75").unwrap().unwrap();
    let m = Robot::load("rm75", &TipChoice::Default).unwrap();
    let rows = reach::sample_tcp_poses(
        &m,
        &reach::SampleOptions {
            count: 300,
            seed: 9,
            table_z: 0.0,
            stream: 7,
        },
    );
    for r in &rows {
        let ours = g.log_likelihood_row(r);
        let direct = direct_log_density(&g, r);
        assert!(
            (ours - direct).abs() <= 1e-9 * direct.abs().max(1.0),
            "{ours} vs {direct}"
        );
    }
}

#[test]
fn negated_quaternion_scores_identically() {
    let (_, g) = reach::shipped_model("panda").unwrap().unwrap();
    for r in [
        [0.4, 0.1, 0.3, 0.9, 0.1, 0.0, 0.424],
        [0.3, -0.2, 0.5, 1.0, 0.0, 0.0, 0.0],
        [0.5, 0.0, 0.2, 0.0, -1.0, 0.0, 0.0],
    ] {
        let n = physv2a_core::math::quat::norm([r[3], r[4], r[5], r[6]]);
        let r: Row = std::array::from_fn(|i| if i >= 3 { r[i] / n } else { r[i] });
        let neg: Row = std::array::from_fn(|i| if i >= 3 { -r[i] } else { r[i] });
        assert_eq!(
            g.log_likelihood_canonical(&r).to_bits(),
            g.log_likelihood_canonical(&neg).to_bits()
        );
    }
}

#[test]
fn jittered_top_down_poses_keep_their_score() {
    // Top-down grasps (approach −z) at every yaw sit on w = 0; a degree of jitter flips the sign
    // of w. Training on both signs keeps the two sides' scores close.
    for robot in ["rm75", "panda"] {
        let (file, g) = reach::shipped_model(robot).unwrap().unwrap();
        let mut worst: f64 = 0.0;
        for yaw_deg in (0..360).step_by(15) {
            let yaw = (yaw_deg as f64).to_radians();
            let base = nalgebra::Rotation3::from_axis_angle(&Vec3::z_axis(), yaw)
                * nalgebra::Rotation3::from_axis_angle(&Vec3::x_axis(), std::f64::consts::PI);
            let tilt = |deg: f64| {
                let r =
                    base * nalgebra::Rotation3::from_axis_angle(&Vec3::y_axis(), deg.to_radians());
                Pose::new(r.into_inner(), Vec3::new(0.45, 0.1, 0.15))
            };
            // One degree apart, on opposite sides of w = 0 under the plain w ≥ 0 rule.
            let (a, b) = (tilt(0.5), tilt(-0.5));
            let qa = physv2a_core::math::quat::from_rotation(&a.rot);
            let qb = physv2a_core::math::quat::from_rotation(&b.rot);
            assert!(qa[3].abs() < 0.01 && qb[3].abs() < 0.01);
            let la = g.log_likelihood_pose(&a);
            let lb = g.log_likelihood_pose(&b);
            assert!(
                la.is_finite() && lb.is_finite() && la > file.threshold - 5.0,
                "{robot} yaw {yaw_deg}: {la} {lb}"
            );
            worst = worst.max((la - lb).abs());
        }
        assert!(worst < 0.2, "{robot}: worst jump {worst} nats across w = 0");
    }
}

#[test]
fn save_load_round_trip_is_exact() {
    let (file, g) = reach::shipped_model("rm75").unwrap().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("m.json");
    file.save(&p).unwrap();
    let (f2, g2) = QgmmFile::load(&p).unwrap();
    assert_eq!(file.weights, f2.weights);
    assert_eq!(file.means, f2.means);
    assert_eq!(file.covariances, f2.covariances);
    assert_eq!(file.threshold.to_bits(), f2.threshold.to_bits());
    assert_eq!(file.meta, f2.meta);
    let x = [0.3, 0.2, 0.4, 0.0, 1.0, 0.0, 0.0];
    assert_eq!(
        g.log_likelihood_canonical(&x).to_bits(),
        g2.log_likelihood_canonical(&x).to_bits()
    );
}

#[test]
fn corrupted_model_files_are_refused_naming_the_field() {
    let (file, _) = reach::shipped_model("rm75").unwrap().unwrap();
    let base = serde_json::to_value(&file).unwrap();
    let cases: Vec<(Box<dyn Fn(&mut serde_json::Value)>, &str)> = vec![
        (
            Box::new(|v| {
                v["means"][2] = serde_json::json!([1.0, 2.0]);
            }),
            "means[2]",
        ),
        (
            Box::new(|v| {
                v["weights"].as_array_mut().unwrap().pop();
            }),
            "means",
        ),
        (
            Box::new(|v| {
                v["covariances"][1][0][0] = serde_json::json!(-1.0);
            }),
            "covariances[1]",
        ),
        (
            Box::new(|v| {
                v["covariances"][3][0][1] = serde_json::json!(0.5);
            }),
            "covariances[3]",
        ),
        (
            Box::new(|v| {
                v["weights"][0] = serde_json::json!(5.0);
            }),
            "weights",
        ),
        (
            Box::new(|v| {
                v["covariances"][0] = serde_json::json!([[1.0]]);
            }),
            "covariances[0]",
        ),
        (
            Box::new(|v| {
                v["surprise"] = serde_json::json!(1);
            }),
            "surprise",
        ),
    ];
    for (mutate, needle) in cases {
        let mut v = base.clone();
        mutate(&mut v);
        let e = QgmmFile::parse(&v.to_string(), "bad.json")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("bad.json") && e.contains(needle),
            "{needle}: {e}"
        );
    }
    // Overflowing numbers (JSON has no NaN) and nulls.
    let text = base
        .to_string()
        .replacen("\"threshold\":", "\"threshold\":1e999,\"x\":", 1);
    assert!(
        QgmmFile::parse(&text, "bad.json")
            .unwrap_err()
            .to_string()
            .contains("bad.json")
    );
    let text = base
        .to_string()
        .replacen("\"threshold\":", "\"threshold\":null,\"x\":", 1);
    assert!(QgmmFile::parse(&text, "bad.json").is_err());
}

#[test]
fn model_for_another_robot_is_refused_naming_both() {
    let (file, _) = reach::shipped_model("rm75").unwrap().unwrap();
    let panda = Robot::load("panda", &TipChoice::Default).unwrap();
    let e = file
        .check_robot(&panda, "rm75.json")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("rm75")
            && e.contains("panda")
            && e.contains("link_7")
            && e.contains("panda_hand_tcp"),
        "{e}"
    );
    let rm75 = Robot::load("rm75", &TipChoice::Default).unwrap();
    file.check_robot(&rm75, "rm75.json").unwrap();
    let flange = Robot::load("rm75", &TipChoice::DefaultNoTcp).unwrap();
    assert!(file.check_robot(&flange, "rm75.json").is_err());
}

#[test]
fn training_is_identical_on_one_and_two_threads() {
    let m = Robot::load("panda", &TipChoice::Default).unwrap();
    let opts = TrainOptions {
        samples: 6000,
        held_out: 1000,
        seed: 3,
        table_z: 0.0,
        threshold_percentile: 1.0,
        em: EmOptions {
            components: 4,
            ..EmOptions::default()
        },
    };
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| reach::train(&m, &opts, |_, _| {}).unwrap())
    };
    let (a, _, sa) = run(1);
    let (b, _, sb) = run(2);
    assert_eq!(sa, sb);
    assert_eq!(a.weights, b.weights);
    assert_eq!(a.means, b.means);
    assert_eq!(a.covariances, b.covariances);
    assert_eq!(a.threshold.to_bits(), b.threshold.to_bits());
    assert!(sa.iter().all(|r| r[2] >= 0.0), "table filter");
    for p in a.meta.log_likelihood_curve.windows(2) {
        assert!(p[1] >= p[0] - 1e-9);
    }
}

#[test]
fn shipped_models_match_their_robots_and_threshold_is_a_low_percentile() {
    for robot in ["rm75", "panda"] {
        let (file, g) = reach::shipped_model(robot).unwrap().unwrap();
        let m = Robot::load(robot, &TipChoice::Default).unwrap();
        file.check_robot(&m, robot).unwrap();
        assert_eq!(g.components(), 48);
        assert_eq!(file.meta.component_pairs, 24);
        assert_eq!(file.meta.samples, 200_000);
        // About 1 % of fresh reachable samples fall below τ.
        let rows = reach::sample_tcp_poses(
            &m,
            &reach::SampleOptions {
                count: 5000,
                seed: 77,
                table_z: 0.0,
                stream: 9,
            },
        );
        let below = rows
            .iter()
            .filter(|r| g.log_likelihood_canonical(r) < file.threshold)
            .count();
        assert!(
            (10..=150).contains(&below),
            "{robot}: {below}/5000 below tau"
        );
        // A pose far outside the workspace is far below τ.
        let far: Row = [2.0, 2.0, 2.0, 0.0, 0.0, 0.0, 1.0];
        assert!(g.log_likelihood_canonical(&far) < file.threshold - 10.0);
    }
    let _ = Mat3::identity();
}
