//! The furniture around each synthetic task's target region, as scene obstacles marked
//! `region: true` ([`super::ObstacleFile::region`]): the shelf around the book's slot, the
//! bowl's wall and floor, the block around the peg's hole, the tray's floor and rim.
//!
//! Every dimension comes from a physical rule stated here (a shelf board is 18 mm particle
//! board, a bowl's wall 5 mm ceramic, ...), fixed before any planning result was looked at;
//! the region's own clearance (the slot's 1 cm per side, the hole's 4 mm) is kept exactly: the
//! furniture's inner faces are the region box's faces. Only the parts around the region are
//! modelled (a bookcase's sides and lower shelves, a table's other contents are not).

use super::file::{ObstacleFile, RegionFile, RegionKind};
use crate::math::{Mat3, Pose, Vec3, so3};

/// A shelf board: 18 mm particle board.
pub const BOARD_M: f64 = 0.018;
/// A bookcase's back panel: 6 mm hardboard.
pub const BACK_PANEL_M: f64 = 0.006;
/// Shelf depth, front edge to back panel: 13 cm. The 17 cm deep book sticks out of it by 5 cm
/// when it is in, which is where fingers hold it (a person pushes it home after).
pub const SHELF_DEPTH_M: f64 = 0.13;
/// The neighbouring books on each side of the slot: four 3 cm books.
pub const NEIGHBOURS_M: f64 = 0.12;
/// The neighbouring books are as tall as the shelved one: the slot's height less its clearance
/// above and below.
pub const SLOT_CLEARANCE_M: f64 = 0.01;
/// A ceramic bowl's wall.
pub const BOWL_WALL_M: f64 = 0.005;
/// Flat faces approximating the bowl's round wall (each is a box; the inner faces are tangent
/// to the bowl's inner circle).
pub const BOWL_SEGMENTS: usize = 16;
/// Wood around a hole in a peg block, on each side (a hole must not be nearer a block's edge
/// than its own diameter).
pub const BLOCK_WALL_M: f64 = 0.04;
/// A plastic tray's rim.
pub const TRAY_RIM_M: f64 = 0.008;
/// How deep a held object may press into its region's furniture during arrival by default
/// (`collision.region_contact_m`): the book slot's clearance per side.
pub const REGION_CONTACT_M: f64 = SLOT_CLEARANCE_M;

/// One box of furniture: `centre` and `size` in the region's frame (`region`).
fn part(id: String, region: &Pose, centre: Vec3, rot: Mat3, size: [f64; 3]) -> ObstacleFile {
    let pose = region.mul(&Pose::new(rot, centre));
    ObstacleFile {
        size_m: Some(size),
        region: true,
        ..ObstacleFile::new(id, "box", &pose)
    }
}

/// A box spanning `lo..hi` (region frame, axis-aligned).
fn span(id: &str, region: &Pose, lo: [f64; 3], hi: [f64; 3]) -> ObstacleFile {
    let c = Vec3::new(
        0.5 * (lo[0] + hi[0]),
        0.5 * (lo[1] + hi[1]),
        0.5 * (lo[2] + hi[2]),
    );
    part(
        id.into(),
        region,
        c,
        Mat3::identity(),
        [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]],
    )
}

/// The furniture of `region` (its pose, a box of the region's inner size), with `table_z` the
/// table's height.
pub fn furniture(region: &RegionFile, pose: &Pose, table_z: f64) -> Vec<ObstacleFile> {
    let [sx, sy, sz] = region.size_m;
    let (hx, hy, hz) = (0.5 * sx, 0.5 * sy, 0.5 * sz);
    match region.kind {
        // The slot's frame is the shelved book's: x up, y the insertion direction (into the
        // shelf), z along the shelf. The back panel is the slot's far face; the boards are its
        // lower and upper faces; the neighbouring books its sides.
        RegionKind::Slot => {
            let front = hy - SHELF_DEPTH_M;
            let w = hz + NEIGHBOURS_M;
            let tall = sx - 2.0 * SLOT_CLEARANCE_M;
            vec![
                span(
                    "shelf_board_below",
                    pose,
                    [-hx - BOARD_M, front, -w],
                    [-hx, hy, w],
                ),
                span(
                    "shelf_board_above",
                    pose,
                    [hx, front, -w],
                    [hx + BOARD_M, hy, w],
                ),
                span(
                    "shelf_back",
                    pose,
                    [-hx - BOARD_M, hy, -w],
                    [hx + BOARD_M, hy + BACK_PANEL_M, w],
                ),
                span("books_left", pose, [-hx, front, hz], [-hx + tall, hy, w]),
                span("books_right", pose, [-hx, front, -w], [-hx + tall, hy, -hz]),
            ]
        }
        // The region is the bowl's inside, standing on the table; the object rests on its
        // floor (the region's floor is the table, the bowl's own floor fills up to where the
        // task puts the object: see `floor_m`).
        RegionKind::Bowl => {
            let bottom = pose.pos.z - hz;
            let height = sz;
            let r = hx.min(hy);
            let t = BOWL_WALL_M;
            let n = BOWL_SEGMENTS;
            let chord = 2.0 * (r + t) * (std::f64::consts::PI / n as f64).tan();
            let mut out: Vec<ObstacleFile> = (0..n)
                .map(|k| {
                    let a = std::f64::consts::TAU * k as f64 / n as f64;
                    let rot = so3::exp(&Vec3::new(0.0, 0.0, a));
                    let c = rot * Vec3::new(r + 0.5 * t, 0.0, 0.0);
                    part(format!("bowl_wall_{k}"), pose, c, rot, [t, chord, height])
                })
                .collect();
            let floor = floor_m(region).max(BOWL_WALL_M);
            let at = Pose::new(
                pose.rot,
                Vec3::new(pose.pos.x, pose.pos.y, bottom.max(table_z) + 0.5 * floor),
            );
            out.push(ObstacleFile {
                radius_m: Some(r + t),
                length_m: Some(floor),
                region: true,
                ..ObstacleFile::new("bowl_floor", "cylinder", &at)
            });
            out
        }
        // A blind square hole: walls of BLOCK_WALL_M on four sides, its floor under the hole
        // up to where the peg's end rests.
        RegionKind::Hole => {
            let (lo, hi) = (-hz, hz);
            let o = hx.max(hy) + BLOCK_WALL_M;
            let floor = floor_m(region);
            let mut out = vec![
                span("block_east", pose, [hx, -o, lo], [o, o, hi]),
                span("block_west", pose, [-o, -o, lo], [-hx, o, hi]),
                span("block_north", pose, [-hx, hy, lo], [hx, o, hi]),
                span("block_south", pose, [-hx, -o, lo], [hx, -hy, hi]),
            ];
            if floor > 0.0 {
                out.push(span(
                    "block_floor",
                    pose,
                    [-hx, -hy, lo],
                    [hx, hy, lo + floor],
                ));
            }
            out
        }
        // The region is the space above the tray's floor inside its rim; the floor below it
        // down to the table, the rim around it.
        RegionKind::Tray => {
            let bottom = table_z - pose.pos.z;
            let t = TRAY_RIM_M;
            let (ox, oy) = (hx + t, hy + t);
            vec![
                span("tray_floor", pose, [-ox, -oy, bottom], [ox, oy, -hz]),
                span("tray_rim_east", pose, [hx, -oy, bottom], [ox, oy, hz]),
                span("tray_rim_west", pose, [-ox, -oy, bottom], [-hx, oy, hz]),
                span("tray_rim_north", pose, [-hx, hy, bottom], [hx, oy, hz]),
                span("tray_rim_south", pose, [-hx, -oy, bottom], [hx, -hy, hz]),
            ]
        }
    }
}

/// How high the floor of a bowl or a hole stands above the region's bottom (m): where the
/// synthetic task puts the object's lowest point (the bowl's 2 cm base, the hole's 1 cm).
fn floor_m(region: &RegionFile) -> f64 {
    match region.kind {
        RegionKind::Bowl => 0.02,
        RegionKind::Hole => 0.01,
        _ => 0.0,
    }
}

/// The circle around `parts` in the table plane (centre xy, radius), for keeping the object's
/// start clear of them.
pub fn footprint(parts: &[ObstacleFile]) -> ([f64; 2], f64) {
    let mut pts = Vec::new();
    for o in parts {
        let (Some(p), Some(q)) = (o.pose.position, o.pose.quaternion_xyzw) else {
            continue;
        };
        let pose = Pose::from_pos_quat(p, q);
        let h = match (o.size_m, o.radius_m) {
            (Some(s), _) => Vec3::new(0.5 * s[0], 0.5 * s[1], 0.5 * s[2]),
            (None, Some(r)) => Vec3::new(r, r, 0.0),
            _ => Vec3::zeros(),
        };
        for sx in [-1.0, 1.0] {
            for sy in [-1.0, 1.0] {
                for sz in [-1.0, 1.0] {
                    let c = pose.transform_point(&Vec3::new(sx * h.x, sy * h.y, sz * h.z));
                    pts.push([c.x, c.y]);
                }
            }
        }
    }
    if pts.is_empty() {
        return ([0.0, 0.0], 0.0);
    }
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in &pts {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let c = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])];
    let r = pts
        .iter()
        .map(|p| ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2)).sqrt())
        .fold(0.0, f64::max);
    (c, r)
}

#[cfg(test)]
mod tests {
    use super::super::phases::{Phase, split};
    use super::super::synth::{TASKS, generate};
    use super::super::{Scene, Shape};
    use crate::robot::collision::HeldObject;
    use crate::robot::collision::distance::separation;

    /// The object's own motion (the demonstration, no robot) respects its furniture: clear of it
    /// by 2 cm at the start (the generator's rule), never touching it before arrival, and at
    /// arrival pressing into its region's furniture no deeper than the default
    /// `collision.region_contact_m` (1 cm) allows.
    #[test]
    fn the_demonstration_respects_the_furniture() {
        let allow = super::REGION_CONTACT_M;
        for task in TASKS {
            for seed in 0..30 {
                let file = generate(task, seed).unwrap();
                let src = format!("synth:{task}:{seed}");
                let scene = Scene::from_file(file, &src, &src).unwrap();
                assert!(!scene.obstacles.is_empty(), "{src}: no furniture");
                assert!(scene.obstacles.iter().all(|o| o.region), "{src}");
                let o = scene.file.object.as_ref().unwrap();
                let held = match o.shape {
                    Shape::Box => HeldObject::cuboid(o.size_m, crate::math::Pose::IDENTITY),
                    Shape::Cylinder => {
                        HeldObject::cylinder(o.size_m[0], o.size_m[2], crate::math::Pose::IDENTITY)
                    }
                };
                let pos: Vec<_> = scene.object.iter().map(|p| p.pos).collect();
                let phases = split(&pos, &scene.times, scene.file.task.phase_frames);
                for (t, pose) in scene.object.iter().enumerate() {
                    let core = pose.mul(&held.tcp_from_core);
                    let d = scene
                        .obstacles
                        .iter()
                        .map(|ob| {
                            separation(&held.core, 0.0, &core, &ob.core, ob.radius, &ob.core_pose)
                                .distance
                        })
                        .fold(f64::INFINITY, f64::min);
                    let need = match (t, phases.phase_of(t)) {
                        (0, _) => 0.02 - 1e-3,
                        (_, Phase::TargetArrival) => -allow,
                        _ => 0.0,
                    };
                    assert!(d >= need, "{src} frame {t}: {d:.4} m < {need} m");
                }
            }
        }
    }
}
