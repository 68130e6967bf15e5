//! Seeded synthetic tabletop tasks (the paper's four): book shelving, block-in-bowl placement,
//! peg-in-hole insertion and carton-to-tray placement, for the RM75 on a table at z = 0.
//!
//! Each scene has the object's geometry, a randomised start on the table and a randomised
//! target, a phased object motion (departure lift, transport, target arrival with the task's
//! final approach) with temporally correlated video-tracking jitter (AR(1), millimetres and
//! about a degree), and 50 parallel-jaw grasp candidates around the object whose confidence
//! reflects local grasp geometry (jaw-width margin, alignment with the face normal,
//! centring) but not reachability, as a grasp generator's would.

use rand::{Rng, RngExt as _, SeedableRng as _};

use super::file::{
    GraspFile, ObjectFile, PoseFile, RegionFile, RegionKind, RobotFile, SCHEMA_VERSION, SceneFile,
    Shape, TargetFile, TaskFile, ToleranceFile, TrajectoryFrameFile,
};
use crate::math::{Mat3, Pose, Vec3, so3};

/// The synthetic task ids.
pub const TASKS: [&str; 4] = ["book", "bowl", "peg", "tray"];

/// Frames per scene.
pub const FRAMES: usize = 100;
/// Grasp candidates per scene.
pub const GRASPS: usize = 50;
/// Jaw opening of the parallel gripper (m).
pub const MAX_JAW_M: f64 = 0.085;

#[derive(Clone, Copy, Debug)]
enum Approach {
    /// Horizontal insertion into a shelf slot, along the slot direction (away from the robot).
    Horizontal,
    /// Straight down by `depth` m, over `frames` frames.
    Vertical(f64),
}

#[derive(Clone, Copy, Debug)]
struct TaskSpec {
    /// Object half-sizes (m) in its frame (a cylinder uses x = y = radius).
    half: Vec3,
    cylinder: bool,
    instruction: &'static str,
    lift_m: f64,
    /// Frames of departure, transport (the rest is arrival).
    departure: usize,
    transport: usize,
    approach: Approach,
    tol_pos: [f64; 3],
    tol_rot: [f64; 3],
}

fn spec(task: &str) -> Option<TaskSpec> {
    Some(match task {
        "book" => TaskSpec {
            half: Vec3::new(0.12, 0.085, 0.015),
            cylinder: false,
            instruction: "Pick up the book and insert it upright into the empty slot of the shelf.",
            lift_m: 0.12,
            departure: 25,
            transport: 45,
            approach: Approach::Horizontal,
            tol_pos: [0.02, 0.01, 0.02],
            tol_rot: [0.15, 0.15, 0.15],
        },
        "bowl" => TaskSpec {
            half: Vec3::new(0.025, 0.025, 0.025),
            cylinder: false,
            instruction: "Pick up the block and place it in the bowl.",
            lift_m: 0.10,
            departure: 25,
            transport: 45,
            approach: Approach::Vertical(0.12),
            tol_pos: [0.04, 0.04, 0.03],
            tol_rot: [0.6, 0.6, 3.2],
        },
        "peg" => TaskSpec {
            half: Vec3::new(0.015, 0.015, 0.05),
            cylinder: true,
            instruction: "Pick up the peg and insert it vertically into the hole.",
            lift_m: 0.10,
            departure: 20,
            transport: 40,
            approach: Approach::Vertical(0.08),
            tol_pos: [0.004, 0.004, 0.01],
            tol_rot: [0.05, 0.05, 3.2],
        },
        "tray" => TaskSpec {
            half: Vec3::new(0.06, 0.035, 0.05),
            cylinder: false,
            instruction: "Pick up the carton and put it down on the tray.",
            lift_m: 0.12,
            departure: 25,
            transport: 45,
            approach: Approach::Vertical(0.10),
            tol_pos: [0.03, 0.03, 0.02],
            tol_rot: [0.3, 0.3, 0.5],
        },
        _ => return None,
    })
}

fn rz(a: f64) -> Mat3 {
    so3::exp(&Vec3::new(0.0, 0.0, a))
}

fn normal(rng: &mut impl Rng) -> f64 {
    let u: f64 = rng.random_range(f64::EPSILON..1.0);
    let v: f64 = rng.random_range(0.0..1.0);
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

/// Smooth 0 → 1 (cubic ease in/out).
fn ease(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * (3.0 - 2.0 * s)
}

/// Geodesic interpolation between rotations.
fn slerp(a: &Mat3, b: &Mat3, s: f64) -> Mat3 {
    a * so3::exp(&(so3::log(&(a.transpose() * b)) * s))
}

/// A canonical grasp frame from the approach direction `z` and the closing axis `y`.
fn frame(z: Vec3, y: Vec3) -> Mat3 {
    let z = z / z.norm();
    let y = (y - z * y.dot(&z)) / (y - z * y.dot(&z)).norm();
    let x = y.cross(&z);
    Mat3::from_columns(&[x, y, z])
}

/// Generates a synthetic scene for `task` with `seed`. `None` for an unknown task id.
/// The robot a synthetic scene is generated for: the scene's robot entry and the scale of its
/// placements.
#[derive(Clone, Debug, PartialEq)]
pub struct SynthRobot {
    /// The scene's `robot` entry.
    pub file: RobotFile,
    /// Placement scale: the robot's sampled reach from its shoulder divided by the RM75's
    /// (`eval::placement_scale`). Every radial distance from the base (start, target, the
    /// book's slot) and the book slot's height are multiplied by it; object sizes, lifts,
    /// approach depths and the table are not.
    pub scale: f64,
}

impl SynthRobot {
    /// The shipped RM75 at scale 1 (the paper's setup).
    pub fn rm75() -> Self {
        Self {
            file: RobotFile {
                name: Some("rm75".into()),
                ..RobotFile::default()
            },
            scale: 1.0,
        }
    }
}

/// [`generate_for`] the shipped RM75.
pub fn generate(task: &str, seed: u64) -> Option<SceneFile> {
    generate_for(task, seed, &SynthRobot::rm75())
}

/// The scene of `task` with `seed` for `robot` (`None` for an unknown task). The same task and
/// seed draw the same random numbers for every robot: only the scale differs.
pub fn generate_for(task: &str, seed: u64, robot: &SynthRobot) -> Option<SceneFile> {
    let sp = spec(task)?;
    let k = robot.scale;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(
        seed ^ (task.len() as u64) << 40 ^ u64::from(task.as_bytes()[0]) << 48,
    );
    // Start on the table; target placed per task. Both within the arm's region, some near the
    // edge of its reach.
    let r0: f64 = k * rng.random_range(0.22..0.56);
    let a0: f64 = rng.random_range(-0.9..0.9);
    let yaw0: f64 = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
    let start = Pose::new(rz(yaw0), Vec3::new(r0 * a0.cos(), r0 * a0.sin(), sp.half.z));
    let r1: f64 = k * rng.random_range(0.22..0.70);
    let a1: f64 = a0 + rng.random_range(0.5..1.3_f64) * if a0 > 0.0 { -1.0 } else { 1.0 };
    let (target, target_rot) = match task {
        "book" => {
            // Upright in a slot: the spine end faces the robot, the length (x) points along the
            // insertion direction (radially away from the robot), the thickness (z) is
            // horizontal and tangential.
            let dir = Vec3::new(a1.cos(), a1.sin(), 0.0);
            let tangent = Vec3::new(-a1.sin(), a1.cos(), 0.0);
            let rot = Mat3::from_columns(&[dir, tangent.cross(&dir), tangent]);
            let r = k * rng.random_range(0.55..0.72);
            let z = k * rng.random_range(0.20..0.38);
            (Vec3::new(r * a1.cos(), r * a1.sin(), z), rot)
        }
        _ => {
            let z = match task {
                "bowl" => 0.02 + sp.half.z,
                "peg" => 0.06 + sp.half.z - 0.05,
                _ => 0.015 + sp.half.z,
            };
            let yaw1 = yaw0 + rng.random_range(-1.2..1.2);
            (Vec3::new(r1 * a1.cos(), r1 * a1.sin(), z), rz(yaw1))
        }
    };
    let target_pose = Pose::new(target_rot, target);
    // Arrival start ("pre-arrival") pose.
    let pre = match sp.approach {
        Approach::Horizontal => {
            let dir = Vec3::new(a1.cos(), a1.sin(), 0.0);
            Pose::new(target_rot, target - dir * 0.12)
        }
        Approach::Vertical(d) => Pose::new(target_rot, target + Vec3::new(0.0, 0.0, d)),
    };
    let lifted = Pose::new(start.rot, start.pos + Vec3::new(0.0, 0.0, sp.lift_m));
    let n = FRAMES;
    let dt = 0.08;
    let arrival = n - sp.departure - sp.transport;
    // AR(1) tracking noise: position ~1.5 mm, rotation ~0.5 degree, correlation 0.9.
    let (rho, sp_pos, sp_rot) = (0.9_f64, 0.0015, 0.5_f64.to_radians());
    let k = (1.0 - rho * rho).sqrt();
    let mut np = Vec3::zeros();
    let mut nr = Vec3::zeros();
    let mut trajectory = Vec::with_capacity(n);
    for t in 0..n {
        let clean = if t < sp.departure {
            let s = ease(t as f64 / sp.departure as f64);
            Pose::new(start.rot, start.pos.lerp(&lifted.pos, s))
        } else if t < sp.departure + sp.transport {
            let s = ease((t - sp.departure) as f64 / sp.transport as f64);
            let mid_h = 0.05 * (std::f64::consts::PI * s).sin();
            let p = lifted.pos.lerp(&pre.pos, s) + Vec3::new(0.0, 0.0, mid_h);
            Pose::new(slerp(&lifted.rot, &pre.rot, s), p)
        } else {
            let s = ease((t - sp.departure - sp.transport) as f64 / (arrival - 1).max(1) as f64);
            Pose::new(pre.rot, pre.pos.lerp(&target_pose.pos, s))
        };
        for i in 0..3 {
            np[i] = rho * np[i] + k * sp_pos * normal(&mut rng);
            nr[i] = rho * nr[i] + k * sp_rot * normal(&mut rng);
        }
        let noisy = Pose::new(so3::exp(&nr) * clean.rot, clean.pos + np);
        trajectory.push(TrajectoryFrameFile {
            t: t as f64 * dt,
            pose: PoseFile::from_pose(&noisy),
        });
    }
    let obj0 = {
        let p = &trajectory[0].pose;
        Pose::from_pos_quat(
            p.position.unwrap_or_default(),
            p.quaternion_xyzw.unwrap_or([0.0, 0.0, 0.0, 1.0]),
        )
    };
    let grasps = (0..GRASPS)
        .map(|i| grasp(&sp, &obj0, &mut rng, i))
        .collect();
    // Object geometry and the target region (schema 2).
    let size = [2.0 * sp.half.x, 2.0 * sp.half.y, 2.0 * sp.half.z];
    let object = ObjectFile {
        shape: if sp.cylinder {
            Shape::Cylinder
        } else {
            Shape::Box
        },
        size_m: size,
    };
    let region = match task {
        // The slot: the book's frame at the target, 1 cm clearance per side on every axis.
        "book" => RegionFile {
            kind: RegionKind::Slot,
            pose: PoseFile::from_pose(&target_pose),
            size_m: [size[0] + 0.02, size[1] + 0.02, size[2] + 0.02],
        },
        // The bowl: inner diameter 14 cm, 6 cm deep, standing on the table.
        "bowl" => RegionFile {
            kind: RegionKind::Bowl,
            pose: PoseFile::from_pose(&Pose::new(
                Mat3::identity(),
                Vec3::new(target.x, target.y, 0.03),
            )),
            size_m: [0.14, 0.14, 0.06],
        },
        // The hole: 3.8 cm for the 3 cm peg (4 mm radial clearance with its chamfer), 6 cm deep.
        "peg" => RegionFile {
            kind: RegionKind::Hole,
            pose: PoseFile::from_pose(&Pose::new(
                Mat3::identity(),
                Vec3::new(target.x, target.y, 0.03),
            )),
            size_m: [0.038, 0.038, 0.06],
        },
        // The tray: 30 × 22 cm inside, 3 cm rim, its floor at 1.5 cm, aligned with the target.
        _ => RegionFile {
            kind: RegionKind::Tray,
            pose: PoseFile::from_pose(&Pose::new(
                target_rot,
                Vec3::new(target.x, target.y, 0.015 + 0.015),
            )),
            size_m: [0.30, 0.22, 0.03],
        },
    };
    Some(SceneFile {
        schema_version: SCHEMA_VERSION,
        id: Some(format!("{task}-seed{seed}")),
        robot: robot.file.clone(),
        table_z: 0.0,
        object: Some(object),
        obstacles: Vec::new(),
        trajectory,
        grasps,
        task: TaskFile {
            id: Some(task.into()),
            instruction: sp.instruction.into(),
            key_frames: Vec::new(),
            phase_frames: Some([sp.departure, sp.departure + sp.transport]),
            target: Some(TargetFile {
                pose: PoseFile::from_pose(&target_pose),
                tolerance: ToleranceFile {
                    position_m: sp.tol_pos,
                    rotation_rad: sp.tol_rot,
                },
                region: Some(region),
            }),
        },
    })
}

/// One grasp candidate around the object (object frame → base frame at frame 0).
fn grasp(sp: &TaskSpec, obj0: &Pose, rng: &mut impl Rng, i: usize) -> GraspFile {
    let h = sp.half;
    // Faces: 0 top (approach −z), 1..4 sides (approach ∓x, ∓y).
    let candidates: Vec<(Vec3, f64, f64)> = if sp.cylinder {
        vec![
            (Vec3::new(0.0, 0.0, -1.0), h.z, 2.0 * h.x),
            (Vec3::new(-1.0, 0.0, 0.0), h.x, 2.0 * h.x),
        ]
    } else {
        vec![
            (Vec3::new(0.0, 0.0, -1.0), h.z, 2.0 * h.x.min(h.y)),
            (Vec3::new(-1.0, 0.0, 0.0), h.x, 2.0 * h.y.min(h.z)),
            (Vec3::new(1.0, 0.0, 0.0), h.x, 2.0 * h.y.min(h.z)),
            (Vec3::new(0.0, -1.0, 0.0), h.y, 2.0 * h.x.min(h.z)),
            (Vec3::new(0.0, 1.0, 0.0), h.y, 2.0 * h.x.min(h.z)),
        ]
    };
    let (approach, extent, width) = loop {
        let c = candidates[rng.random_range(0..candidates.len())];
        if c.2 < MAX_JAW_M || i % 7 == 6 {
            break c;
        }
    };
    let mut z = approach;
    if sp.cylinder && approach.z == 0.0 {
        let az = rng.random_range(0.0..std::f64::consts::TAU);
        z = Vec3::new(az.cos(), az.sin(), 0.0) * -1.0;
    }
    // Closing axis: the narrowest object axis perpendicular to the approach.
    let axes = [Vec3::x(), Vec3::y(), Vec3::z()];
    let sizes = [h.x, h.y, h.z];
    let mut close = Vec3::y();
    let mut best = f64::INFINITY;
    for (a, s) in axes.iter().zip(sizes) {
        if a.dot(&z).abs() < 0.5 && s < best {
            best = s;
            close = *a;
        }
    }
    // Tilt and roll perturbations (what makes confidence and reachability vary).
    let tilt_deg = rng.random_range(0.0..35.0_f64);
    let tilt_axis = {
        let v = Vec3::new(normal(rng), normal(rng), normal(rng));
        let v = v - z * v.dot(&z);
        v / v.norm().max(1e-9)
    };
    let roll = if rng.random_range(0.0..1.0) < 0.5 {
        0.0
    } else {
        std::f64::consts::PI
    };
    let r_tilt = so3::exp(&(tilt_axis * tilt_deg.to_radians()));
    let base = frame(z, close);
    let rot = r_tilt * base * rz(roll);
    // TCP between the fingertips, 1.5–3 cm inside the surface, off-centre along the face.
    let depth_in = rng.random_range(0.015..0.03_f64).min(extent);
    let off = Vec3::new(
        rng.random_range(-0.6..0.6) * h.x,
        rng.random_range(-0.6..0.6) * h.y,
        rng.random_range(-0.6..0.6) * h.z,
    );
    let off = off - z * off.dot(&z);
    // The surface point along the approach is at −z · extent; the TCP sits depth_in inside.
    let p_obj = z * -(extent - depth_in) + off;
    let local = Pose::new(rot, p_obj);
    let g = obj0.mul(&local);
    // Confidence: jaw margin, alignment with the face normal, centring, noise.
    let jaw = ((MAX_JAW_M - width) / MAX_JAW_M).clamp(0.0, 1.0);
    let align = (1.0 - tilt_deg / 35.0).clamp(0.0, 1.0);
    let centred = 1.0 - (off.norm() / h.norm()).min(1.0);
    let conf = (0.35 * jaw + 0.35 * align + 0.2 * centred + 0.1 * rng.random_range(0.0..1.0))
        .clamp(0.01, 0.99);
    GraspFile {
        pose: PoseFile::from_pose(&g),
        confidence: (conf * 1e4).round() / 1e4,
        width_m: Some(width.min(MAX_JAW_M)),
        source_id: Some(format!("synth:{i}")),
    }
}
