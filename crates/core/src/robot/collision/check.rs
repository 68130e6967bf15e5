//! Collision checks of one configuration: the robot's enabled pairs, every moving body against
//! the table half-space `z ≥ table_z`, and the held object against the arm and the table.
//!
//! [`closest`] returns the pair with the smallest *clearance* (signed distance minus the margin
//! that pair must keep), exactly: bounding spheres give a lower bound for every pair, and the
//! exact (parry) query runs only for pairs whose bound is below the best clearance found so far
//! (branch and bound), so a waypoint costs a handful of exact queries. No allocation.

use serde::Serialize;

use super::body::{Body, Core};
use super::distance::{Separation, above_table, separation, separation_within};
use super::{GeometryData, GeometryModel};
use crate::math::{Pose, Vec3};
use crate::robot::{Data, Model, fk};

/// One side of a checked pair.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Party {
    /// A robot body (index into [`super::GeometryModel::bodies`]).
    Body(usize),
    /// The held object.
    Object,
    /// The table plane.
    Table,
    /// A scene obstacle (index into [`CollisionSetup::obstacles`]).
    Obstacle(usize),
}

/// The object held by the gripper, attached rigidly to the TCP.
#[derive(Clone, Debug)]
pub struct HeldObject {
    pub(crate) core: Core,
    /// TCP frame → the object's core frame.
    pub(crate) tcp_from_core: Pose,
    pub(crate) bound_radius: f64,
}

impl HeldObject {
    /// A box of full extents `size` whose centre frame is `tcp_from_object` in the TCP frame.
    pub fn cuboid(size: [f64; 3], tcp_from_object: Pose) -> Self {
        let h = Vec3::new(0.5 * size[0], 0.5 * size[1], 0.5 * size[2]);
        Self {
            core: Core::Cuboid(parry3d_f64::shape::Cuboid::new(
                parry3d_f64::math::Vector::new(h.x, h.y, h.z),
            )),
            tcp_from_core: tcp_from_object,
            bound_radius: h.norm(),
        }
    }

    /// A cylinder of `diameter` and `height` along the object frame's z axis.
    pub fn cylinder(diameter: f64, height: f64, tcp_from_object: Pose) -> Self {
        let r = 0.5 * diameter;
        Self {
            core: Core::Cylinder(parry3d_f64::shape::Cylinder::new(0.5 * height, r)),
            tcp_from_core: tcp_from_object.mul(&Pose::new(
                super::body::cylinder_core_rotation(),
                Vec3::zeros(),
            )),
            bound_radius: (0.25 * height * height + r * r).sqrt(),
        }
    }
}

/// What is checked, for one robot and scene: the enabled body pairs and the margins.
#[derive(Clone, Debug)]
pub struct CollisionSetup {
    /// Body pairs checked (indices into the bodies, `a < b`).
    pub pairs: Vec<(usize, usize)>,
    /// Bodies checked against the table: every body that moves, except those within the table
    /// margin of it in the default configuration (the links the robot stands on).
    pub table_bodies: Vec<usize>,
    /// Bodies checked against the held object (those that do not move with the tool).
    pub object_bodies: Vec<usize>,
    /// Table plane height (m).
    pub table_z: f64,
    /// Required distance between robot bodies, and between the object and the arm (m).
    pub self_margin: f64,
    /// Required distance from the table (m).
    pub table_margin: f64,
    /// The scene's obstacles, checked against every moving body and the held object.
    pub obstacles: Vec<super::Obstacle>,
    /// Required distance from an obstacle (m).
    pub obstacle_margin: f64,
    /// Bodies checked against the obstacles: every body that moves.
    pub obstacle_bodies: Vec<usize>,
}

impl CollisionSetup {
    /// The setup for `model` and its `geometry`: the link pairs `checked` (link indices; the
    /// geometry's [`GeometryModel::allowed_collisions`] unless the settings replace them)
    /// expanded to body pairs.
    pub fn new(
        model: &Model,
        geometry: &GeometryModel,
        checked: &[(usize, usize)],
        table_z: f64,
        self_margin: f64,
        table_margin: f64,
    ) -> Self {
        let bodies = &geometry.bodies;
        let mut pairs = Vec::new();
        for (i, a) in bodies.iter().enumerate() {
            for (j, b) in bodies.iter().enumerate().skip(i + 1) {
                let key = (
                    a.link_index.min(b.link_index),
                    a.link_index.max(b.link_index),
                );
                if a.link_index != b.link_index && checked.contains(&key) {
                    pairs.push((i, j));
                }
            }
        }
        // Bodies touching the table in the default configuration are mounted on it (MoveIt's
        // "default" rule applied to the table): not checked against it.
        let mut data = Data::new(model);
        let mut gdata = GeometryData::new(geometry);
        let q = super::allowed::default_configuration(model);
        place(model, geometry, &mut data, &mut gdata, &q);
        let table_bodies = (0..bodies.len())
            .filter(|&i| {
                let b = &bodies[i];
                b.after_joint.is_some()
                    && above_table(&b.core, b.radius, &gdata.cores[i], table_z).distance
                        > table_margin.max(0.0)
            })
            .collect();
        Self {
            pairs,
            table_bodies,
            object_bodies: (0..bodies.len()).filter(|&i| !bodies[i].tool).collect(),
            table_z,
            self_margin,
            table_margin,
            obstacles: Vec::new(),
            obstacle_margin: 0.0,
            obstacle_bodies: (0..bodies.len())
                .filter(|&i| bodies[i].after_joint.is_some())
                .collect(),
        }
    }

    /// This setup with `obstacles`, each kept `margin` from.
    pub fn with_obstacles(mut self, obstacles: Vec<super::Obstacle>, margin: f64) -> Self {
        self.obstacles = obstacles;
        self.obstacle_margin = margin;
        self
    }
}

/// The margins one waypoint must keep against the table, by phase (the gate's `collision`
/// stage): contact the task implies is allowed by a lower requirement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameRule {
    /// Required distance of the tool bodies (gripper, fingers) from the table.
    pub tool_table: f64,
    /// Required distance of the held object from the table; `None`: not checked.
    pub object_table: Option<f64>,
    /// Required distance of the held object from its target region's own furniture
    /// ([`super::Obstacle::region`]); every other obstacle keeps the setup's obstacle margin.
    pub object_region: f64,
}

/// The pair with the smallest clearance at a waypoint.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Closest {
    /// First party.
    pub a: Party,
    /// Second party.
    pub b: Party,
    /// Signed distance and closest points.
    pub separation: Separation,
    /// The distance the pair must keep.
    pub required: f64,
}

impl Closest {
    /// Signed distance minus the required distance (< 0: a collision by the stage's rule).
    pub fn clearance(&self) -> f64 {
        self.separation.distance - self.required
    }
}

/// FK at `q` into `data`, then the world pose and bounding-sphere centre of every body into
/// `gdata`.
#[inline]
pub fn place(
    model: &Model,
    geometry: &GeometryModel,
    data: &mut Data,
    gdata: &mut GeometryData,
    q: &[f64],
) {
    fk(model, data, q);
    place_after_fk(geometry, data, gdata);
}

/// The body poses from the joint frames of the last FK in `data`.
#[inline]
pub fn place_after_fk(geometry: &GeometryModel, data: &Data, gdata: &mut GeometryData) {
    for ((b, pose), c) in geometry
        .bodies
        .iter()
        .zip(gdata.cores.iter_mut())
        .zip(gdata.centers.iter_mut())
    {
        *pose = match b.after_joint {
            Some(k) => data.frames[k].mul(&b.joint_from_core),
            None => b.joint_from_core,
        };
        *c = pose.transform_point(&b.bound_center);
    }
}

/// Signed distance of placed bodies `i` and `j`.
#[inline]
fn pair_separation(bodies: &[Body], data: &GeometryData, i: usize, j: usize) -> Separation {
    separation(
        &bodies[i].core,
        bodies[i].radius,
        &data.cores[i],
        &bodies[j].core,
        bodies[j].radius,
        &data.cores[j],
    )
}

#[inline]
fn lower_bound(bodies: &[Body], data: &GeometryData, i: usize, j: usize) -> f64 {
    (data.centers[i] - data.centers[j]).norm() - bodies[i].bound_radius - bodies[j].bound_radius
}

/// Signed distance of bodies `i` and `j` at the placed configuration, or `None` when their
/// bounding spheres are more than `cutoff` apart (the distance is then larger than `cutoff`).
pub(crate) fn bodies_separation(
    geometry: &GeometryModel,
    data: &GeometryData,
    i: usize,
    j: usize,
    cutoff: f64,
) -> Option<Separation> {
    let b = &geometry.bodies;
    if lower_bound(b, data, i, j) > cutoff {
        return None;
    }
    Some(pair_separation(b, data, i, j))
}

/// The pair with the smallest clearance at the configuration placed by [`place`] (`data` holds
/// its TCP, `gdata` its bodies), or `None` when nothing is checked (no geometry).
pub fn closest(
    geometry: &GeometryModel,
    setup: &CollisionSetup,
    object: Option<&HeldObject>,
    rule: &FrameRule,
    data: &Data,
    gdata: &mut GeometryData,
) -> Option<Closest> {
    closest_below(geometry, setup, object, rule, data, gdata, f64::INFINITY)
}

/// [`closest`] among the pairs whose clearance is below `below` (`None`: every pair keeps at
/// least `below`).
pub fn closest_below(
    geometry: &GeometryModel,
    setup: &CollisionSetup,
    object: Option<&HeldObject>,
    rule: &FrameRule,
    data: &Data,
    gdata: &mut GeometryData,
    below: f64,
) -> Option<Closest> {
    search(geometry, setup, object, rule, data, gdata, below, false)
}

/// A decision query: some pair whose clearance is below `below`, or `None` when every pair
/// keeps at least `below`. It stops at the first such pair (not necessarily the closest), so
/// the bounds skip every pair they certify and a violation ends the search at once.
pub fn any_below(
    geometry: &GeometryModel,
    setup: &CollisionSetup,
    object: Option<&HeldObject>,
    rule: &FrameRule,
    data: &Data,
    gdata: &mut GeometryData,
    below: f64,
) -> Option<Closest> {
    search(geometry, setup, object, rule, data, gdata, below, true)
}

/// One pair the branch and bound may measure exactly.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Check {
    /// Body against the table.
    Table(usize),
    /// The held object against the table.
    ObjectTable,
    /// An enabled robot pair (index into [`CollisionSetup::pairs`]).
    Pair(usize),
    /// Obstacle `k` against body `i`.
    Obstacle(usize, usize),
    /// Obstacle `k` against the held object.
    ObstacleObject(usize),
    /// Body `i` against the held object.
    ObjectBody(usize),
}

/// Branch and bound over every checked pair: a lower bound on each pair's clearance (bounding
/// spheres, an obstacle's box, the table's support), then the exact queries in ascending order
/// of bound until the next bound is not below the best clearance found (or, with `first`, until
/// the first clearance below `below`). Ties keep the pair enumerated first.
#[allow(clippy::too_many_arguments)]
fn search(
    geometry: &GeometryModel,
    setup: &CollisionSetup,
    object: Option<&HeldObject>,
    rule: &FrameRule,
    data: &Data,
    gdata: &mut GeometryData,
    below: f64,
    first: bool,
) -> Option<Closest> {
    let bodies = &geometry.bodies;
    // Per-body extra requirements (the swept check's motion bounds; 0 otherwise).
    let mut queue = std::mem::take(&mut gdata.queue);
    queue.clear();
    let inf = &gdata.inflate;
    let inf_o = gdata.inflate_object;
    for &i in &setup.table_bodies {
        let b = &bodies[i];
        let required = if b.tool {
            rule.tool_table
        } else {
            setup.table_margin
        } + inf[i];
        let lb = gdata.centers[i].z - b.bound_radius - setup.table_z - required;
        if lb < below {
            queue.push((lb, required, Check::Table(i)));
        }
    }
    let object_pose = object.map(|o| data.tcp.mul(&o.tcp_from_core));
    if let (Some(o), Some(op), Some(required)) =
        (object, &object_pose, rule.object_table.map(|r| r + inf_o))
    {
        let lb = op.pos.z - o.bound_radius - setup.table_z - required;
        if lb < below {
            queue.push((lb, required, Check::ObjectTable));
        }
    }
    let m = setup.self_margin;
    for (k, &(i, j)) in setup.pairs.iter().enumerate() {
        let required = m + inf[i] + inf[j];
        let lb = lower_bound(bodies, gdata, i, j) - required;
        if lb < below {
            queue.push((lb, required, Check::Pair(k)));
        }
    }
    let om = setup.obstacle_margin;
    for (k, ob) in setup.obstacles.iter().enumerate() {
        for &i in &setup.obstacle_bodies {
            let required = om + inf[i];
            let lb = ob.lower_bound(&gdata.centers[i], bodies[i].bound_radius) - required;
            if lb < below {
                queue.push((lb, required, Check::Obstacle(k, i)));
            }
        }
        if let (Some(o), Some(op)) = (object, &object_pose) {
            let required = if ob.region { rule.object_region } else { om } + inf_o;
            let lb = ob.lower_bound(&op.pos, o.bound_radius) - required;
            if lb < below {
                queue.push((lb, required, Check::ObstacleObject(k)));
            }
        }
    }
    if let (Some(o), Some(op)) = (object, &object_pose) {
        for &i in &setup.object_bodies {
            let b = &bodies[i];
            let required = m + inf[i] + inf_o;
            let lb =
                (gdata.centers[i] - op.pos).norm() - b.bound_radius - o.bound_radius - required;
            if lb < below {
                queue.push((lb, required, Check::ObjectBody(i)));
            }
        }
    }
    // The smallest bound first (usually the closest pair, which then prunes the rest), the
    // pairs still below its clearance in ascending order after it; a stable sort keeps equal
    // bounds in enumeration order.
    let Some(head) = (0..queue.len()).min_by(|&a, &b| queue[a].0.total_cmp(&queue[b].0)) else {
        gdata.queue = queue;
        return None;
    };
    queue.swap(0, head);
    let mut best: Option<Closest> = None;
    let mut best_c = below;
    let mut k = 0;
    while k < queue.len() {
        let (lb, required, check) = queue[k];
        k += 1;
        if lb >= best_c {
            if k == 1 {
                break;
            }
            continue;
        }
        // The largest signed distance that would still improve on the best clearance.
        let cap = best_c + required;
        let (a, b, separation) = match check {
            Check::Table(i) => {
                let b = &bodies[i];
                let s = above_table(&b.core, b.radius, &gdata.cores[i], setup.table_z);
                (Party::Body(i), Party::Table, Some(s))
            }
            Check::ObjectTable => {
                let (Some(o), Some(op)) = (object, &object_pose) else {
                    continue;
                };
                let s = above_table(&o.core, 0.0, op, setup.table_z);
                (Party::Object, Party::Table, Some(s))
            }
            Check::Pair(k) => {
                let (i, j) = setup.pairs[k];
                let (bi, bj) = (&bodies[i], &bodies[j]);
                let s = separation_within(
                    &bi.core,
                    bi.radius,
                    &gdata.cores[i],
                    &bj.core,
                    bj.radius,
                    &gdata.cores[j],
                    cap,
                );
                (Party::Body(i), Party::Body(j), s)
            }
            Check::Obstacle(k, i) => {
                let (b, ob) = (&bodies[i], &setup.obstacles[k]);
                let s = separation_within(
                    &b.core,
                    b.radius,
                    &gdata.cores[i],
                    &ob.core,
                    ob.radius,
                    &ob.core_pose,
                    cap,
                );
                (Party::Body(i), Party::Obstacle(k), s)
            }
            Check::ObstacleObject(k) => {
                let (Some(o), Some(op)) = (object, &object_pose) else {
                    continue;
                };
                let ob = &setup.obstacles[k];
                let s =
                    separation_within(&o.core, 0.0, op, &ob.core, ob.radius, &ob.core_pose, cap);
                (Party::Object, Party::Obstacle(k), s)
            }
            Check::ObjectBody(i) => {
                let (Some(o), Some(op)) = (object, &object_pose) else {
                    continue;
                };
                let b = &bodies[i];
                let s =
                    separation_within(&b.core, b.radius, &gdata.cores[i], &o.core, 0.0, op, cap);
                (Party::Body(i), Party::Object, s)
            }
        };
        // Farther than the best clearance allows (GJK stopped early): not a candidate.
        let Some(separation) = separation else {
            continue;
        };
        let c = Closest {
            a,
            b,
            separation,
            required,
        };
        if c.clearance() < best_c {
            best_c = c.clearance();
            best = Some(c);
            if first {
                break;
            }
        }
        if k == 1 {
            // After the head: keep the pairs its clearance does not settle, in bound order.
            let rest = &mut queue[1..];
            let kept = partition_below(rest, best_c);
            rest[..kept].sort_by(|a, b| a.0.total_cmp(&b.0));
            queue.truncate(1 + kept);
        }
    }
    gdata.queue = queue;
    best
}

/// Moves the entries whose bound is below `c` to the front, keeping their order; returns how
/// many there are.
fn partition_below(v: &mut [(f64, f64, Check)], c: f64) -> usize {
    let mut n = 0;
    for i in 0..v.len() {
        if v[i].0 < c {
            v.swap(n, i);
            n += 1;
        }
    }
    n
}

/// The frame of every body (its URDF `<collision><origin>`, base frame) at `q`, in body order.
/// Allocates; for drawing.
pub fn body_frames(model: &Model, geometry: &GeometryModel, q: &[f64]) -> Vec<Pose> {
    let mut data = Data::new(model);
    let mut gdata = GeometryData::new(geometry);
    place(model, geometry, &mut data, &mut gdata, q);
    gdata.body_frames(geometry).collect()
}

/// One pair's distance at a configuration (`robot collide`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PairDistance {
    /// First body (label) .
    pub a: String,
    /// Second body, or `table`.
    pub b: String,
    /// Signed distance and closest points.
    pub separation: Separation,
}

/// Every enabled pair's exact distance and every moving body's height above the table at `q`,
/// sorted closest first. Allocates; for the CLI and tests.
pub fn all_distances(
    model: &Model,
    geometry: &GeometryModel,
    setup: &CollisionSetup,
    q: &[f64],
) -> Vec<PairDistance> {
    let mut data = Data::new(model);
    let mut gdata = GeometryData::new(geometry);
    place(model, geometry, &mut data, &mut gdata, q);
    let labels = geometry.labels();
    let bodies = &geometry.bodies;
    let mut out: Vec<PairDistance> = setup
        .pairs
        .iter()
        .map(|&(i, j)| PairDistance {
            a: labels[i].clone(),
            b: labels[j].clone(),
            separation: pair_separation(bodies, &gdata, i, j),
        })
        .collect();
    for &i in &setup.table_bodies {
        out.push(PairDistance {
            a: labels[i].clone(),
            b: "table".into(),
            separation: above_table(
                &bodies[i].core,
                bodies[i].radius,
                &gdata.cores[i],
                setup.table_z,
            ),
        });
    }
    for ob in &setup.obstacles {
        for &i in &setup.obstacle_bodies {
            out.push(PairDistance {
                a: labels[i].clone(),
                b: ob.label(),
                separation: separation(
                    &bodies[i].core,
                    bodies[i].radius,
                    &gdata.cores[i],
                    &ob.core,
                    ob.radius,
                    &ob.core_pose,
                ),
            });
        }
    }
    out.sort_by(|x, y| x.separation.distance.total_cmp(&y.separation.distance));
    out
}
