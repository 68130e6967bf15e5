//! The gate's IK (issue 10): a well-conditioned home seed, redundancy that keeps joints off
//! their limits, and least-squares tracking at least as good as a plain DLS iteration.

use nalgebra::{DMatrix, DVector};
use physv2a_core::math::{Pose, so3};
use physv2a_core::robot::{self, Data, IkOptions, Model, Robot, SeqOptions, TipChoice};
use rand::{RngExt as _, SeedableRng as _};

fn model(name: &str) -> Model {
    Robot::load(name, &TipChoice::Default).unwrap()
}

fn home(m: &Model) -> Vec<f64> {
    let spec = Robot::resolve(&m.origin).unwrap();
    let g = spec
        .geometry(m, &robot::collision::MeshSearch::default())
        .unwrap();
    robot::auto_home(m, &g, 0.0)
}

fn sigma_min(m: &Model, q: &[f64]) -> f64 {
    let mut d = Data::new(m);
    robot::jacobian(m, &mut d, q);
    robot::conditioning(&d, 0.13).sigma_min
}

#[test]
fn auto_home_is_well_conditioned_and_inside_the_limits() {
    for name in ["rm75", "panda"] {
        let m = model(name);
        let h = &home(&m);
        let s = sigma_min(&m, h);
        assert!(s >= robot::AUTO_HOME_SIGMA, "{name}: sigma_min {s}");
        let margin = robot::joint_limit_margin(&m, h, 1e-9);
        assert!(margin >= 0.25 - 1e-9, "{name}: margin {margin}");
        // The middle of the RM75's limits is the straight-up singularity the auto home avoids.
        if name == "rm75" {
            assert!(sigma_min(&m, &m.mid_configuration()) < 1e-9);
        }
        // Deterministic: the same for a freshly built model.
        assert_eq!(&home(&model(name)), h);
        // Collision-free, and the TCP above the table.
        let spec = Robot::resolve(name).unwrap();
        let g = spec
            .geometry(&m, &robot::collision::MeshSearch::default())
            .unwrap();
        let setup = robot::collision::CollisionSetup::new(
            &m,
            &g,
            g.allowed_collisions().checked_links(),
            0.0,
            0.0,
            0.0,
        );
        let d = robot::collision::all_distances(&m, &g, &setup, h);
        assert!(
            d.iter().all(|p| p.separation.distance >= 0.0),
            "{name}: {:?}",
            d.first()
        );
        let mut data = Data::new(&m);
        assert!(robot::fk(&m, &mut data, h).pos.z > 0.0);
    }
}

/// A unit null-space direction of the (scaled) Jacobian at `q` (7-DoF: one dimension).
fn null_direction(m: &Model, q: &[f64]) -> Vec<f64> {
    let mut d = Data::new(m);
    robot::jacobian(m, &mut d, q);
    let rows = d.jacobian_rows();
    let j = DMatrix::from_fn(6, m.dof(), |r, c| rows[r][c]);
    let svd = (j.transpose() * &j).symmetric_eigen();
    let (k, _) = svd
        .eigenvalues
        .iter()
        .enumerate()
        .fold(
            (0, f64::INFINITY),
            |a, (i, &v)| if v < a.1 { (i, v) } else { a },
        );
    svd.eigenvectors.column(k).iter().copied().collect()
}

#[test]
fn a_seed_pushed_onto_a_limit_comes_back_inside_when_an_interior_solution_exists() {
    let m = model("rm75");
    let mut data = Data::new(&m);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(10);
    let eps_limit = 0.02;
    let mut tested = 0;
    for _ in 0..1000 {
        // An interior solution well inside the limits.
        let mut q_in = vec![0.0; 7];
        m.random_configuration(&mut rng, &mut q_in);
        if robot::joint_limit_margin(&m, &q_in, 1e-9) < 0.15 || sigma_min(&m, &q_in) < 0.05 {
            continue;
        }
        let target = *robot::fk(&m, &mut data, &q_in);
        // Slide along the self-motion until a joint reaches its limit, and clamp there.
        let n = null_direction(&m, &q_in);
        let sign = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        let mut seed = q_in.clone();
        for _ in 0..400 {
            for (s, d) in seed.iter_mut().zip(&n) {
                *s += sign * 0.01 * d;
            }
            if !m.within_limits(&seed) {
                break;
            }
        }
        m.project_to_limits(&mut seed);
        if robot::joint_limit_margin(&m, &seed, 1e-9) > 1e-12 {
            continue;
        }
        let opts = IkOptions {
            restarts: 0,
            ..IkOptions::default()
        };
        let sol = robot::solve(&m, &mut data, &target, &seed, &opts);
        if !sol.report.converged {
            continue;
        }
        tested += 1;
        let margin = robot::joint_limit_margin(&m, &sol.q, 1e-9);
        assert!(
            margin > eps_limit,
            "seed at a limit, interior solution with margin {:.3}: came back with margin {margin:.4}",
            robot::joint_limit_margin(&m, &q_in, 1e-9)
        );
    }
    assert!(tested >= 20, "only {tested} cases");
}

/// Scaled residual ‖(Δp / l0, Δφ)‖ of `q` against `target`.
fn scaled_residual(m: &Model, data: &mut Data, q: &[f64], target: &Pose) -> f64 {
    let cur = *robot::fk(m, data, q);
    let dp = (target.pos - cur.pos) / 0.13;
    let dr = so3::error_vector(&target.rot, &cur.rot);
    (dp.norm_squared() + dr.norm_squared()).sqrt()
}

/// A plain damped least-squares loop (fixed λ, clamping), iterated until the residual no
/// longer changes.
fn reference_dls(m: &Model, data: &mut Data, target: &Pose, seed: &[f64]) -> f64 {
    let mut q = seed.to_vec();
    let mut prev = f64::INFINITY;
    for _ in 0..20_000 {
        let r = scaled_residual(m, data, &q, target);
        if (prev - r).abs() <= 1e-15 {
            break;
        }
        prev = r;
        robot::jacobian(m, data, &q);
        let rows = data.jacobian_rows();
        let js = DMatrix::from_fn(6, m.dof(), |i, c| {
            rows[i][c] * if i < 3 { 1.0 / 0.13 } else { 1.0 }
        });
        let cur = data.tcp;
        let dp = (target.pos - cur.pos) / 0.13;
        let dr = so3::error_vector(&target.rot, &cur.rot);
        let e = DVector::from_vec(vec![dp.x, dp.y, dp.z, dr.x, dr.y, dr.z]);
        let a = &js * js.transpose() + DMatrix::identity(6, 6) * 1e-6;
        let y = a.cholesky().unwrap().solve(&e);
        let dq = js.transpose() * y;
        for (qi, d) in q.iter_mut().zip(dq.iter()) {
            *qi += 0.5 * d;
        }
        m.project_to_limits(&mut q);
    }
    scaled_residual(m, data, &q, target).min(prev)
}

#[test]
fn sequential_residual_on_an_unreachable_path_is_no_worse_than_a_reference_dls() {
    for name in ["rm75", "panda"] {
        let m = model(name);
        let mut data = Data::new(&m);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut q = vec![0.0; m.dof()];
        m.random_configuration(&mut rng, &mut q);
        let q0 = q.clone();
        // A path that leaves the workspace: a reachable pose pushed steadily outwards.
        let start = *robot::fk(&m, &mut data, &q);
        let dir = nalgebra::Vector3::new(start.pos.x, start.pos.y, 0.0)
            .try_normalize(1e-9)
            .unwrap();
        let targets: Vec<Pose> = (0..40)
            .map(|t| Pose {
                pos: start.pos + dir * (0.02 * f64::from(t)),
                rot: start.rot,
            })
            .collect();
        let opts = SeqOptions::default();
        let seq = robot::solve_sequence(&m, &mut data, &targets, &q0, &opts, false);
        let mut unreachable = 0;
        for t in 1..targets.len() {
            let ours = scaled_residual(&m, &mut data, &seq.q[t], &targets[t]);
            if seq.status[t] == robot::WaypointStatus::Converged {
                continue; // exactly reachable: the tight tolerance applies
            }
            unreachable += 1;
            let reference = reference_dls(&m, &mut data, &targets[t], &seq.q[t - 1]);
            assert!(
                ours <= reference + 1e-9,
                "{name} waypoint {t}: ours {ours:.12} > reference DLS {reference:.12}"
            );
        }
        assert!(
            unreachable >= 5,
            "{name}: the path should leave the workspace"
        );
        assert!(
            seq.capped.iter().all(|c| !c),
            "{name}: a waypoint hit the cap"
        );
    }
}

/// A path whose end lies past a slowly converging valley (the demo's candidate #37: joint 4
/// held at its limit, the reduced arm nearly singular, steps shrinking by ≈ 6 % per iteration):
/// the sequential IK must follow the valley to the exactly reachable end instead of stopping on
/// a residual that only creeps down (it stopped at 0.0249 m, over the 0.02 m endpoint tolerance,
/// before the IK extrapolated such steps).
#[test]
fn a_slowly_converging_valley_is_followed_to_its_reachable_end() {
    use physv2a_core::plan::{Method, Settings, StageId};
    let path = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .join("assets/scenes/demo.json");
    let scene = physv2a_core::scene::Scene::load(&path).unwrap();
    let t = crate::planning::plan_with(&scene, &Settings::default(), Method::M2);
    let c = &t.candidates[37];
    let full = c
        .stages
        .iter()
        .find(|r| r.stage == StageId::FullIk)
        .unwrap();
    assert!(full.passed, "{full:?}");
    let last = *c.ik_pos_err.last().unwrap();
    assert!(last < 1e-5, "end residual {last} m");
    // The end pose is reachable on its own (cold IK with restarts from the home seed).
    let m = scene
        .robot_model(std::path::Path::new("."), "test")
        .unwrap();
    let mut data = Data::new(&m);
    let row = c.tcp.last().unwrap();
    let target = Pose::from_pos_quat([row[0], row[1], row[2]], [row[3], row[4], row[5], row[6]]);
    let cold = robot::solve(&m, &mut data, &target, &home(&m), &IkOptions::default());
    assert!(cold.report.converged, "{:?}", cold.report);
}
