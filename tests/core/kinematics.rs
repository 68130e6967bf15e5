//! FK against values computed from the manufacturers' descriptions (RealManRobot/rm_models
//! `RM75-B.urdf`; frankaemika/franka_description `robots/fer/kinematics.yaml` and
//! `franka_hand.xacro`; the `ready` pose of moveit/panda_moveit_config `config/arm.xacro`)
//! and an independent reference, Jacobian against finite differences, IK success rates,
//! sequential IK, property tests.

use std::collections::HashMap;

use physv2a_core::math::{Pose, Vec3};
use physv2a_core::robot::{
    self, Data, IkOptions, Model, Robot, SeqOptions, TipChoice, WaypointStatus,
};
use proptest::prelude::*;
use rand::SeedableRng as _;

use crate::reference;

const UR5: &str = include_str!("../it/fixtures/ur5.urdf");

fn model(name: &str) -> Model {
    Robot::load(name, &TipChoice::Default).unwrap()
}

fn close(a: &Vec3, b: [f64; 3], tol: f64) -> bool {
    (a - Vec3::from(b)).norm() < tol
}

#[test]
fn rm75_fk_at_zero_matches_manufacturer_tables() {
    let tcp = model("rm75");
    let mut d = Data::new(&tcp);
    let t = *robot::fk(&tcp, &mut d, &[0.0; 7]);
    assert!(close(&t.pos, [0.0, 0.0, 0.9805], 1e-12), "{}", t.pos);
    assert!((t.rot - physv2a_core::math::Mat3::identity()).norm() < 1e-12);
    let flange = Robot::load("rm75", &TipChoice::DefaultNoTcp).unwrap();
    let t = *robot::fk(&flange, &mut Data::new(&flange), &[0.0; 7]);
    assert!(close(&t.pos, [0.0, 0.0, 0.8505], 1e-12));
    // Joint frame origins along the base z axis.
    let frames = robot::fk_all_links(&tcp, &mut d, &[0.0; 7]);
    let z_of = |name: &str| {
        let i = tcp.links.iter().position(|l| l.name == name).unwrap();
        frames[i].pos
    };
    for (name, z) in [
        ("link_1", 0.2405),
        ("link_2", 0.2405),
        ("link_3", 0.4965),
        ("link_4", 0.4965),
        ("link_5", 0.7065),
        ("link_6", 0.7065),
        ("link_7", 0.8505),
        ("tcp", 0.9805),
    ] {
        assert!(
            close(&z_of(name), [0.0, 0.0, z], 1e-12),
            "{name}: {}",
            z_of(name)
        );
    }
}

#[test]
fn panda_fk_matches_manufacturer_tables() {
    let m = model("panda");
    let mut d = Data::new(&m);
    let t = *robot::fk(&m, &mut d, &[0.0; 7]);
    assert!(close(&t.pos, [0.088, 0.0, 0.8226], 1e-12), "{}", t.pos);
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let r = physv2a_core::math::Mat3::new(s, s, 0.0, s, -s, 0.0, 0.0, 0.0, -1.0);
    assert!((t.rot - r).norm() < 1e-12);
    let flange = Robot::load("panda", &TipChoice::Link("panda_link8".into())).unwrap();
    let t = *robot::fk(&flange, &mut Data::new(&flange), &[0.0; 7]);
    assert!(close(&t.pos, [0.088, 0.0, 0.926], 1e-12));
    assert!(
        (t.rot - physv2a_core::math::Mat3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0))
            .norm()
            < 1e-12
    );
    let pi = std::f64::consts::PI;
    let ready = [
        0.0,
        -pi / 4.0,
        0.0,
        -3.0 * pi / 4.0,
        0.0,
        pi / 2.0,
        pi / 4.0,
    ];
    let t = *robot::fk(&m, &mut d, &ready);
    assert!(close(&t.pos, [0.30689, 0.0, 0.48688], 1e-5), "{}", t.pos);
    let t = *robot::fk(&flange, &mut Data::new(&flange), &ready);
    assert!(close(&t.pos, [0.30689, 0.0, 0.59028], 1e-5));
}

fn random_q(m: &Model, rng: &mut rand_chacha::ChaCha8Rng) -> Vec<f64> {
    let mut q = vec![0.0; m.dof()];
    m.random_configuration(rng, &mut q);
    q
}

fn check_against_reference(urdf: &str, m: &Model, seed: u64) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut d = Data::new(m);
    let parsed = urdf_rs::read_from_string(urdf).unwrap();
    for _ in 0..200 {
        let q = random_q(m, &mut rng);
        let t = *robot::fk(m, &mut d, &q);
        let map: HashMap<String, f64> =
            m.joint_names().into_iter().zip(q.iter().copied()).collect();
        let mut r = reference::link_pose_in(&parsed, &m.tip_link, &map);
        if m.has_tcp {
            let o = m.tcp_offset;
            r *= nalgebra::Isometry3::from_parts(
                nalgebra::Translation3::from(o.pos),
                nalgebra::UnitQuaternion::from_matrix(&o.rot),
            );
        }
        let rr = r.rotation.to_rotation_matrix().into_inner();
        assert!(
            (t.pos - r.translation.vector).norm() < 1e-12,
            "{} pos at {q:?}",
            m.tip_link
        );
        assert!((t.rot - rr).norm() < 1e-12, "{} rot at {q:?}", m.tip_link);
        // Every link frame, chain and off-chain.
        let frames = robot::fk_all_links(m, &mut d, &q);
        for (l, f) in m.links.iter().zip(&frames) {
            let r = reference::link_pose_in(&parsed, &l.name, &map);
            assert!(
                (f.pos - r.translation.vector).norm() < 1e-12,
                "link {}",
                l.name
            );
        }
    }
}

#[test]
fn fk_agrees_with_independent_reference() {
    let rm75 = include_str!("../../assets/robots/rm75.urdf");
    let panda = include_str!("../../assets/robots/panda.urdf");
    check_against_reference(rm75, &model("rm75"), 1);
    check_against_reference(panda, &model("panda"), 2);
    let dir = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .join("tests/it/fixtures/ur5.urdf");
    let ur5 = Robot::load(dir.to_str().unwrap(), &TipChoice::Link("tool0".into())).unwrap();
    assert_eq!(ur5.dof(), 6);
    check_against_reference(UR5, &ur5, 3);
    // A finger as tip: the chain then includes the prismatic finger joint.
    let finger = Robot::load("panda", &TipChoice::Link("panda_leftfinger".into())).unwrap();
    assert_eq!(finger.dof(), 8);
    check_against_reference(panda, &finger, 4);
}

fn fd_jacobian_error(m: &Model, q: &[f64]) -> f64 {
    let mut d = Data::new(m);
    robot::jacobian(m, &mut d, q);
    let j = d.jacobian_rows();
    let h = 1e-6;
    let mut worst: f64 = 0.0;
    for i in 0..m.dof() {
        let mut qp = q.to_vec();
        let mut qm = q.to_vec();
        qp[i] += h;
        qm[i] -= h;
        let tp = *robot::fk(m, &mut d, &qp);
        let tm = *robot::fk(m, &mut d, &qm);
        let v = (tp.pos - tm.pos) / (2.0 * h);
        let w = physv2a_core::math::so3::log(&(tp.rot * tm.rot.transpose())) / (2.0 * h);
        for r in 0..3 {
            worst = worst
                .max((j[r][i] - v[r]).abs())
                .max((j[r + 3][i] - w[r]).abs());
        }
    }
    worst
}

#[test]
fn jacobian_matches_central_differences() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    for name in ["rm75", "panda"] {
        let m = model(name);
        for _ in 0..100 {
            let q = random_q(&m, &mut rng);
            let e = fd_jacobian_error(&m, &q);
            assert!(e <= 1e-6, "{name}: {e:e}");
        }
    }
    let finger = Robot::load("panda", &TipChoice::Link("panda_leftfinger".into())).unwrap();
    let q = random_q(&finger, &mut rng);
    assert!(fd_jacobian_error(&finger, &q) <= 1e-6);
}

#[test]
fn cold_ik_success_on_random_reachable_targets() {
    for (name, seed) in [("rm75", 11), ("panda", 12)] {
        let m = model(name);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut d = Data::new(&m);
        let n = 400;
        let mut ok = 0;
        for _ in 0..n {
            let target = *robot::fk(&m, &mut d, &random_q(&m, &mut rng));
            let seed_q = random_q(&m, &mut rng);
            let sol = robot::solve(&m, &mut d, &target, &seed_q, &IkOptions::default());
            assert!(sol.q.iter().all(|x| x.is_finite()));
            assert!(m.within_limits(&sol.q));
            if sol.report.converged {
                // The reported residuals are the real ones.
                let t = *robot::fk(&m, &mut d, &sol.q);
                assert!((t.pos - target.pos).norm() <= 1e-5);
                assert!(physv2a_core::math::so3::rotation_error(&t.rot, &target.rot) <= 1e-4);
                ok += 1;
            }
        }
        // The benchmark measures the real rate on 10,000 targets; this is a safe floor.
        assert!(ok as f64 / n as f64 >= 0.995, "{name}: {ok}/{n}");
    }
}

#[test]
fn unreachable_target_is_a_normal_result() {
    let m = model("rm75");
    let mut d = Data::new(&m);
    let far = Pose::from_translation(Vec3::new(3.0, 0.0, 0.5));
    let o = IkOptions {
        restarts: 3,
        ..IkOptions::default()
    };
    let sol = robot::solve(&m, &mut d, &far, &m.mid_configuration(), &o);
    assert!(!sol.report.converged);
    assert!(sol.report.pos_err > 1.0 && sol.report.pos_err.is_finite());
    assert!(sol.q.iter().all(|x| x.is_finite()));
}

#[test]
fn ik_is_deterministic() {
    let m = model("panda");
    let mut d = Data::new(&m);
    let target = *robot::fk(&m, &mut d, &[0.3, -0.2, 0.1, -2.0, 0.2, 1.8, 0.4]);
    let a = robot::solve(&m, &mut d, &target, &[0.0; 7], &IkOptions::default());
    let b = robot::solve(
        &m,
        &mut Data::new(&m),
        &target,
        &[0.0; 7],
        &IkOptions::default(),
    );
    assert_eq!(a, b);
}

#[test]
fn sequential_ik_on_smooth_trajectories_is_complete() {
    for name in ["rm75", "panda"] {
        let m = model(name);
        let mid = m.mid_configuration();
        let mut d = Data::new(&m);
        for k in 0..10 {
            // A smooth joint-space sine path, ~1 cm per step.
            let q_at = |t: f64| -> Vec<f64> {
                (0..m.dof())
                    .map(|i| mid[i] + 0.3 * (t * 0.6 + i as f64 + k as f64).sin())
                    .collect()
            };
            let poses: Vec<Pose> = (0..100)
                .map(|s| *robot::fk(&m, &mut d, &q_at(s as f64 * 0.05)))
                .collect();
            let r = robot::solve_sequence(
                &m,
                &mut d,
                &poses,
                &q_at(0.0),
                &SeqOptions::default(),
                false,
            );
            assert!(
                r.all_accepted(),
                "{name} k={k}: first failure {:?}",
                r.first_failure
            );
            assert_eq!(r.q.len(), 100);
            let conv = r
                .status
                .iter()
                .filter(|s| **s == WaypointStatus::Converged)
                .count();
            assert_eq!(conv, 100, "{name} k={k}");
        }
    }
}

#[test]
fn sequential_ik_reports_the_failing_waypoint() {
    let m = model("rm75");
    let mut d = Data::new(&m);
    let start = *robot::fk(&m, &mut d, &[0.0, 0.5, 0.0, 1.0, 0.0, 0.5, 0.0]);
    let mut poses: Vec<Pose> = (0..10)
        .map(|i| Pose::new(start.rot, start.pos + Vec3::new(0.005 * i as f64, 0.0, 0.0)))
        .collect();
    poses[6].pos += Vec3::new(2.0, 0.0, 0.0);
    let r = robot::solve_sequence(
        &m,
        &mut d,
        &poses,
        &[0.0, 0.5, 0.0, 1.0, 0.0, 0.5, 0.0],
        &SeqOptions::default(),
        true,
    );
    assert_eq!(r.first_failure, Some(6));
    assert_eq!(r.q.len(), 7);
}

#[test]
fn joint_limit_margin_and_conditioning() {
    let m = model("rm75");
    assert!((robot::joint_limit_margin(&m, &m.mid_configuration(), 1e-9) - 0.5).abs() < 1e-9);
    let mut q = m.mid_configuration();
    q[3] = m.joints[3].upper - 0.01 * m.joints[3].range();
    assert!((robot::joint_limit_margin(&m, &q, 1e-9) - 0.01).abs() < 1e-9);
    // q = 0 is the fully stretched, singular RM75 pose.
    let mut d = Data::new(&m);
    robot::jacobian(&m, &mut d, &[0.0; 7]);
    let c = robot::conditioning(&d, robot::L0_DEFAULT);
    assert!(c.sigma_min < 1e-9);
    robot::jacobian(&m, &mut d, &[0.2, 0.6, 0.1, 1.2, 0.3, 0.8, 0.1]);
    let c = robot::conditioning(&d, robot::L0_DEFAULT);
    assert!(c.sigma_min > 0.03 && c.kappa < 200.0, "{c:?}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn fk_rotation_is_orthonormal(q in proptest::collection::vec(-3.0f64..3.0, 7)) {
        let m = model("panda");
        let t = *robot::fk(&m, &mut Data::new(&m), &q);
        prop_assert!((t.rot.transpose() * t.rot - physv2a_core::math::Mat3::identity()).norm() < 1e-13);
        prop_assert!((t.rot.determinant() - 1.0).abs() < 1e-13);
    }

    #[test]
    fn jacobian_fd_property(q in proptest::collection::vec(-2.0f64..2.0, 7)) {
        prop_assert!(fd_jacobian_error(&model("rm75"), &q) <= 1e-6);
    }

    #[test]
    fn ik_recovers_fk_from_a_nearby_seed(q in proptest::collection::vec(-1.5f64..1.5, 7), dq in proptest::collection::vec(-0.05f64..0.05, 7)) {
        let m = model("rm75");
        let mut d = Data::new(&m);
        let target = *robot::fk(&m, &mut d, &q);
        let seed: Vec<f64> = q.iter().zip(&dq).map(|(a, b)| a + b).collect();
        let o = IkOptions { restarts: 0, ..IkOptions::default() };
        let sol = robot::solve(&m, &mut d, &target, &seed, &o);
        prop_assert!(sol.report.converged, "{:?}", sol.report);
    }
}
