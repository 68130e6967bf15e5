//! Collision checks of one configuration: the robot's enabled pairs, every moving body against
//! the table half-space `z ≥ table_z`, and the held object against the arm and the table.
//!
//! [`closest`] returns the pair with the smallest *clearance* (signed distance minus the margin
//! that pair must keep), exactly: bounding spheres give a lower bound for every pair, and the
//! exact (parry) query runs only for pairs whose bound is below the best clearance found so far
//! (branch and bound), so a waypoint costs a handful of exact queries. No allocation.

use serde::Serialize;

use super::body::{Body, Core};
use super::data::known;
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
    /// The core's bounding box in the core frame (min, max corners).
    pub(crate) local_box: (Vec3, Vec3),
    /// Names this object's shape for [`GeometryData`]'s findings at a placement (fresh per
    /// constructor call; a clone is the same shape).
    pub(crate) id: u64,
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
            local_box: (-h, h),
            id: fresh_id(),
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
            local_box: (
                Vec3::new(-r, -0.5 * height, -r),
                Vec3::new(r, 0.5 * height, r),
            ),
            id: fresh_id(),
        }
    }
}

/// What is checked, for one robot and scene: the enabled body pairs and the margins.
#[derive(Clone, Debug)]
pub struct CollisionSetup {
    /// Body pairs checked (indices into the bodies, `a < b`).
    pub(crate) pairs: Vec<(usize, usize)>,
    /// Per pair: the two bodies' bounding radii (the branch and bound's sphere bound reads
    /// them beside the pair).
    pub(crate) pair_radii: Vec<(f64, f64)>,
    /// Bodies checked against the table: every body that moves, except those within the table
    /// margin of it in the default configuration (the links the robot stands on).
    pub(crate) table_bodies: Vec<usize>,
    /// Bodies checked against the held object (those that do not move with the tool).
    pub(crate) object_bodies: Vec<usize>,
    /// Table plane height (m).
    pub(crate) table_z: f64,
    /// Required distance between robot bodies, and between the object and the arm (m).
    pub self_margin: f64,
    /// Required distance from the table (m).
    pub table_margin: f64,
    /// The scene's obstacles, checked against every moving body and the held object.
    pub(crate) obstacles: Vec<super::Obstacle>,
    /// Required distance from an obstacle (m).
    pub obstacle_margin: f64,
    /// Bodies checked against the obstacles: every body that moves.
    pub(crate) obstacle_bodies: Vec<usize>,
    /// A box around every obstacle (each core's box in the base frame grown by its rounding
    /// radius): a body farther from it than a query cares about skips every obstacle.
    pub(crate) obstacle_box: Option<(Vec3, Vec3)>,
    /// Names this setup's geometry (pairs, bodies, obstacles) for [`GeometryData`]'s findings
    /// at a placement: fresh from [`Self::new`] and [`Self::with_obstacles`].
    pub(crate) geometry_id: u64,
}

/// A fresh [`CollisionSetup::geometry_id`] or [`HeldObject::id`].
fn fresh_id() -> u64 {
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);
    NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
}

impl CollisionSetup {
    /// The largest sum of the two parties' extra requirements (`inflate` per body,
    /// `inflate_object` for the held object, 0 for the table and the obstacles) over every
    /// checked pair: when the smallest clearance exceeds it, no inflated pair can violate.
    pub(crate) fn largest_inflation(
        &self,
        inflate: &[f64],
        inflate_object: Option<f64>,
        object_table: bool,
    ) -> f64 {
        let mut t = 0.0_f64;
        for &(i, j) in &self.pairs {
            t = t.max(inflate[i] + inflate[j]);
        }
        for &i in &self.table_bodies {
            t = t.max(inflate[i]);
        }
        if !self.obstacles.is_empty() {
            for &i in &self.obstacle_bodies {
                t = t.max(inflate[i]);
            }
        }
        if let Some(o) = inflate_object {
            if object_table || !self.obstacles.is_empty() {
                t = t.max(o);
            }
            for &i in &self.object_bodies {
                t = t.max(inflate[i] + o);
            }
        }
        t
    }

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
            pair_radii: pairs
                .iter()
                .map(|&(i, j)| (bodies[i].bound_radius, bodies[j].bound_radius))
                .collect(),
            pairs,
            table_bodies,
            object_bodies: (0..bodies.len()).filter(|&i| !bodies[i].tool).collect(),
            table_z,
            self_margin,
            table_margin,
            obstacles: Vec::new(),
            obstacle_box: None,
            geometry_id: fresh_id(),
            obstacle_margin: 0.0,
            obstacle_bodies: (0..bodies.len())
                .filter(|&i| bodies[i].after_joint.is_some())
                .collect(),
        }
    }

    /// This setup with `obstacles`, each kept `margin` from.
    pub fn with_obstacles(mut self, obstacles: Vec<super::Obstacle>, margin: f64) -> Self {
        self.obstacle_box = obstacles
            .iter()
            .map(|o| o.world_box())
            .reduce(|a, b| (a.0.inf(&b.0), a.1.sup(&b.1)));
        self.obstacles = obstacles;
        self.obstacle_margin = margin;
        self.geometry_id = fresh_id();
        self
    }

    /// The key of [`GeometryData`]'s findings for this setup with the held object (its
    /// shape and core pose), sized for it.
    fn prepare(
        &self,
        found: &mut super::data::Found,
        bodies: usize,
        held: Option<(&HeldObject, &Pose)>,
    ) {
        found.prepare(
            (self.geometry_id, held.map(|(o, p)| (o.id, *p))),
            self.pairs.len(),
            bodies,
            self.obstacles.len(),
        );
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
    gdata.found.key = None;
    place_bodies(geometry, data, gdata);
}

/// The body of [`place_after_fk`], compiled for the baseline and for AVX and chosen at run
/// time (the same IEEE operations, so the same bits).
#[multiversion::multiversion(targets("x86_64+avx"))]
fn place_bodies(geometry: &GeometryModel, data: &Data, gdata: &mut GeometryData) {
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

#[inline(always)]
fn lower_bound(bodies: &[Body], centers: &[Vec3], i: usize, j: usize) -> f64 {
    sphere_gap(
        centers,
        i,
        j,
        bodies[i].bound_radius,
        bodies[j].bound_radius,
    )
}

/// The distance between the bounding spheres of radii `ri`, `rj` around bodies `i` and `j`
/// (negative when they overlap): a lower bound on the pair's signed distance.
#[inline(always)]
fn sphere_gap(centers: &[Vec3], i: usize, j: usize, ri: f64, rj: f64) -> f64 {
    (centers[i] - centers[j]).norm() - ri - rj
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
    if lower_bound(b, &data.centers, i, j) > cutoff {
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
    search(
        geometry,
        setup,
        object,
        rule,
        data,
        gdata,
        f64::INFINITY,
        false,
    )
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

/// How far each moving party can travel over an interval: the swept check's per-body extra
/// requirement ([`GeometryData`]'s inflation), asked for lazily by [`any_below_moving`].
pub(crate) trait Motion {
    /// A cheap bound never below [`Motion::tight`], for body `b` (`None`: the held object).
    fn loose(&self, b: Option<usize>) -> f64;
    /// The bound the decision uses, for body `b` (`None`: the held object), from the
    /// configuration placed in `data` and `centers` (the bodies' bounding-sphere centres).
    fn tight(&mut self, b: Option<usize>, data: &Data, centers: &[Vec3]) -> f64;
}

/// `a < b`, as a predicate (a NaN bound is never below).
#[inline]
fn lt(a: f64, b: f64) -> bool {
    a < b
}

/// Whether some pair's clearance is below `below` once each moving party's requirement grows
/// by how far it can travel (`motion`): the same decision as [`any_below`] with every body's
/// inflation set to `motion`'s tight bound, pair for pair the same bounds and exact queries,
/// without computing a tight bound where the loose one already certifies the pair, and
/// without measuring again a pair the placement's memo holds (the exact queries since the last
/// [`place`], with the same setup and held object: the waypoint check's [`closest`]). The
/// inflation in `gdata` is not used.
#[allow(clippy::too_many_arguments)]
pub(crate) fn any_below_moving(
    geometry: &GeometryModel,
    setup: &CollisionSetup,
    object: Option<&HeldObject>,
    rule: &FrameRule,
    data: &Data,
    gdata: &mut GeometryData,
    below: f64,
    motion: &mut impl Motion,
) -> bool {
    let bodies = &geometry.bodies;
    let GeometryData {
        cores,
        centers,
        found,
        ..
    } = gdata;
    let (cores, centers): (&[Pose], &[Vec3]) = (cores, centers);
    let object_pose = object.map(|o| data.tcp.mul(&o.tcp_from_core));
    let held = object.zip(object_pose.as_ref());
    setup.prepare(found, bodies.len(), held);
    let memo = &mut found.memo;
    let nb = bodies.len();
    // Whether the pair keeps less than `required` + `below`, by the memo or an exact query
    // capped as `any_below` caps it.
    let mut violated = |check: Check, required: f64| -> bool {
        let cap = below + required;
        let s = match memo.iter().find(|m| m.0 == check) {
            Some(&(_, _, Some(s))) => Some(s),
            Some(&(_, c0, None)) if c0 >= cap => None,
            _ => {
                let s = measure(geometry, setup, held, cores, check, cap).map(|m| m.2);
                note(memo, check, cap, s);
                s
            }
        };
        s.is_some_and(|s| s.distance - required < below)
    };
    'search: {
        for &i in &setup.table_bodies {
            let b = &bodies[i];
            let base = if b.tool {
                rule.tool_table
            } else {
                setup.table_margin
            };
            let lb = centers[i].z - b.bound_radius - setup.table_z;
            if !lt(lb - (base + motion.loose(Some(i))), below) {
                continue;
            }
            let required = base + motion.tight(Some(i), data, centers);
            if lt(lb - required, below) && violated(Check::Table(i), required) {
                break 'search true;
            }
        }
        if let (Some((o, op)), Some(base)) = (held, rule.object_table) {
            let lb = op.pos.z - o.bound_radius - setup.table_z;
            if lt(lb - (base + motion.loose(None)), below) {
                let required = base + motion.tight(None, data, centers);
                if lt(lb - required, below) && violated(Check::ObjectTable, required) {
                    break 'search true;
                }
            }
        }
        let m = setup.self_margin;
        for (k, (&(i, j), &(ri, rj))) in setup.pairs.iter().zip(&setup.pair_radii).enumerate() {
            let lb = if found.bounded {
                found.pair[k]
            } else {
                sphere_gap(centers, i, j, ri, rj)
            };
            if !lt(
                lb - (m + motion.loose(Some(i)) + motion.loose(Some(j))),
                below,
            ) {
                continue;
            }
            let required =
                m + motion.tight(Some(i), data, centers) + motion.tight(Some(j), data, centers);
            if lt(lb - required, below) && violated(Check::Pair(k), required) {
                break 'search true;
            }
        }
        if let Some((o, op)) = held {
            for &i in &setup.object_bodies {
                let b = &bodies[i];
                let lb = if found.bounded {
                    found.object_body[i]
                } else {
                    (centers[i] - op.pos).norm() - b.bound_radius - o.bound_radius
                };
                if !lt(lb - (m + motion.loose(Some(i)) + motion.loose(None)), below) {
                    continue;
                }
                let required =
                    m + motion.tight(Some(i), data, centers) + motion.tight(None, data, centers);
                if lt(lb - required, below) && violated(Check::ObjectBody(i), required) {
                    break 'search true;
                }
            }
        }
        if setup.obstacles.is_empty() {
            break 'search false;
        }
        let om = setup.obstacle_margin;
        for &i in &setup.obstacle_bodies {
            let r = bodies[i].bound_radius;
            // Near enough to the obstacles' box (any_below's filter).
            if let Some(bx) = &setup.obstacle_box {
                let lb = if found.near_known {
                    found.near[i]
                } else {
                    super::obstacle::signed_box_distance(bx, &centers[i]) - r
                } - om;
                if !lt(lb - motion.loose(Some(i)), below)
                    || !lt(lb - motion.tight(Some(i), data, centers), below)
                {
                    continue;
                }
            }
            for (k, ob) in setup.obstacles.iter().enumerate() {
                let lb = if found
                    .sphere_rows
                    .checked_shr(i as u32)
                    .is_some_and(|m| m & 1 == 1)
                {
                    found.sphere[k * nb + i]
                } else {
                    ob.lower_bound(&centers[i], r)
                };
                if !lt(lb - (om + motion.loose(Some(i))), below) {
                    continue;
                }
                let b = &bodies[i];
                let lb = lb.max(ob.box_lower_bound(&b.local_box, &cores[i], b.radius));
                if !lt(lb - (om + motion.loose(Some(i))), below) {
                    continue;
                }
                let required = om + motion.tight(Some(i), data, centers);
                if lt(lb - required, below) && violated(Check::Obstacle(k, i), required) {
                    break 'search true;
                }
            }
        }
        if let Some((o, op)) = held {
            if let Some(bx) = &setup.obstacle_box {
                let least = if setup.obstacles.iter().any(|ob| ob.region) {
                    om.min(rule.object_region)
                } else {
                    om
                };
                let lb = if found.near_known {
                    found.object_near
                } else {
                    super::obstacle::signed_box_distance(bx, &op.pos) - o.bound_radius
                } - least;
                if !lt(lb - motion.loose(None), below)
                    || !lt(lb - motion.tight(None, data, centers), below)
                {
                    break 'search false;
                }
            }
            for (k, ob) in setup.obstacles.iter().enumerate() {
                let base = if ob.region { rule.object_region } else { om };
                let lb = known!(found.object_sphere[k], {
                    ob.lower_bound(&op.pos, o.bound_radius)
                });
                if !lt(lb - (base + motion.loose(None)), below) {
                    continue;
                }
                let lb = lb.max(known!(found.object_boxed[k], {
                    ob.box_lower_bound(&o.local_box, op, 0.0)
                }));
                if !lt(lb - (base + motion.loose(None)), below) {
                    continue;
                }
                let required = base + motion.tight(None, data, centers);
                if lt(lb - required, below) && violated(Check::ObstacleObject(k), required) {
                    break 'search true;
                }
            }
        }
        false
    }
}

/// One pair the branch and bound may measure exactly. The derived order (the variants as
/// listed, then their indices) breaks ties between exactly equal clearances.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Check {
    /// Body against the table.
    Table(usize),
    /// The held object against the table.
    ObjectTable,
    /// An enabled robot pair (index into [`CollisionSetup::pairs`]).
    Pair(usize),
    /// Body `i` against the held object.
    ObjectBody(usize),
    /// Obstacle `k` against body `i`.
    Obstacle(usize, usize),
    /// Obstacle `k` against the held object.
    ObstacleObject(usize),
}

/// How far (m) a pair's lower bound may exceed the best clearance and the pair still be
/// measured: a bound that is exact but for rounding (a box against a box apart along an axis)
/// can exceed the pair's measured clearance by a few ulps, and a pair that ties the best must
/// be measured for the tie to go by [`Check`]'s order. Far above rounding (≈ 1e-15 m at a
/// metre), far below anything a margin resolves.
const TIE_SLACK: f64 = 1e-9;

/// What the branch and bound's pairs must keep at one placement: the rule's margins and the
/// parties' extra requirements (the swept check's motion bounds; 0 otherwise).
struct Requirement<'a> {
    bodies: &'a [Body],
    setup: &'a CollisionSetup,
    rule: &'a FrameRule,
    inflate: &'a [f64],
    inflate_object: f64,
    /// Whether an object is held.
    held: bool,
}

impl Requirement<'_> {
    /// Body `i` from the table.
    #[inline(always)]
    fn table(&self, i: usize) -> f64 {
        let margin = if self.bodies[i].tool {
            self.rule.tool_table
        } else {
            self.setup.table_margin
        };
        margin + self.inflate[i]
    }

    /// The held object from the table (`None`: no rule for them).
    #[inline(always)]
    fn object_table(&self) -> Option<f64> {
        self.rule.object_table.map(|r| r + self.inflate_object)
    }

    /// Bodies `i` and `j` from each other.
    #[inline(always)]
    fn pair(&self, i: usize, j: usize) -> f64 {
        self.setup.self_margin + self.inflate[i] + self.inflate[j]
    }

    /// Body `i` from the held object.
    #[inline(always)]
    fn object_body(&self, i: usize) -> f64 {
        self.setup.self_margin + self.inflate[i] + self.inflate_object
    }

    /// Body `i` from an obstacle.
    #[inline(always)]
    fn obstacle(&self, i: usize) -> f64 {
        self.setup.obstacle_margin + self.inflate[i]
    }

    /// The held object from obstacle `k` (its target region's own furniture asks less).
    #[inline(always)]
    fn obstacle_object(&self, k: usize) -> f64 {
        let margin = if self.setup.obstacles[k].region {
            self.rule.object_region
        } else {
            self.setup.obstacle_margin
        };
        margin + self.inflate_object
    }

    /// The distance `check`'s pair must keep (`None`: a pair of the held object without one,
    /// or the object and the table without a rule for them).
    fn of(&self, check: Check) -> Option<f64> {
        let held = self.held.then_some(());
        Some(match check {
            Check::Table(i) => self.table(i),
            Check::ObjectTable => held.and_then(|_| self.object_table())?,
            Check::Pair(k) => {
                let (i, j) = self.setup.pairs[k];
                self.pair(i, j)
            }
            Check::ObjectBody(i) => held.map(|_| self.object_body(i))?,
            Check::Obstacle(_, i) => self.obstacle(i),
            Check::ObstacleObject(k) => held.map(|_| self.obstacle_object(k))?,
        })
    }
}

/// Branch and bound over every checked pair: a lower bound on each pair's clearance (bounding
/// spheres, an obstacle's box, the table's support), then the exact queries in ascending order
/// of bound until the next bound exceeds the best clearance found (or, with `first`, until
/// the first clearance below `below`). Without a finite `below` the pair closest at the
/// previous such query with this setup ([`GeometryData`]'s hint; successive waypoints usually
/// share it) is measured before any bound, so that only the pairs whose bound does not exceed
/// its clearance are queued. Without a hint, the robot's own pairs, the table and the held
/// object are bounded first and the one of smallest bound is measured, so that the obstacles
/// are bounded against a finite clearance: a body far from every obstacle then costs one box
/// test. The result is the smallest clearance (of the pairs below `below`); among exactly
/// equal clearances, the first in [`Check`]'s order, so the result does not depend on the
/// order of the queries (nor on the hint). Compiled for the baseline and for AVX and chosen at
/// run time (the same IEEE operations, so the same bits).
#[allow(clippy::too_many_arguments)]
#[multiversion::multiversion(targets("x86_64+avx"))]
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
    let GeometryData {
        cores,
        centers,
        queue,
        near,
        inflate,
        inflate_object,
        found,
        hint,
    } = gdata;
    queue.clear();
    // Per-body extra requirements (the swept check's motion bounds; 0 otherwise).
    let (cores, centers, inf, inf_o): (&[Pose], &[Vec3], &[f64], f64) =
        (cores, centers, inflate, *inflate_object);
    let object_pose = object.map(|o| data.tcp.mul(&o.tcp_from_core));
    let held = object.zip(object_pose.as_ref());
    setup.prepare(found, bodies.len(), held);
    let memo = &mut found.memo;
    let mut best: Option<(Closest, Check)> = None;
    let mut best_c = below;
    // Measures `check` (noted in the placement's memo) and keeps it when it improves on the
    // best clearance: a smaller clearance, or an equal one of a check earlier in `Check`'s
    // order.
    let mut offer =
        |check: Check, required: f64, best: &mut Option<(Closest, Check)>, best_c: &mut f64| {
            // The largest signed distance that could still improve on (or tie) the best
            // clearance, with the slack for rounding.
            let cap = *best_c + required + TIE_SLACK;
            let measured = measure(geometry, setup, held, cores, check, cap);
            note(memo, check, cap, measured.map(|m| m.2));
            if let Some((a, b, separation)) = measured {
                let c = Closest {
                    a,
                    b,
                    separation,
                    required,
                };
                let x = c.clearance();
                if x < *best_c || (x == *best_c && best.is_some_and(|(_, k)| check < k)) {
                    *best_c = x;
                    *best = Some((c, check));
                }
            }
        };
    let om = setup.obstacle_margin;
    let requirement = Requirement {
        bodies,
        setup,
        rule,
        inflate: inf,
        inflate_object: inf_o,
        held: held.is_some(),
    };
    // The hint, measured first.
    let hinted = match *hint {
        Some((id, h)) if id == setup.geometry_id && !below.is_finite() => {
            requirement.of(h).map(|required| {
                offer(h, required, &mut best, &mut best_c);
                h
            })
        }
        _ => None,
    };
    // Whether a pair of bound `lb` is queued: one that may improve on (or tie) the best.
    let queued = |lb: f64, best_c: f64, check: Check| {
        lb < below && lb <= best_c + TIE_SLACK && hinted != Some(check)
    };
    for &i in &setup.table_bodies {
        let required = requirement.table(i);
        let lb = centers[i].z - bodies[i].bound_radius - setup.table_z - required;
        if queued(lb, best_c, Check::Table(i)) {
            queue.push((lb, required, Check::Table(i)));
        }
    }
    if let (Some((o, op)), Some(required)) = (held, requirement.object_table()) {
        let lb = op.pos.z - o.bound_radius - setup.table_z - required;
        if queued(lb, best_c, Check::ObjectTable) {
            queue.push((lb, required, Check::ObjectTable));
        }
    }
    for (k, (&(i, j), &(ri, rj))) in setup.pairs.iter().zip(&setup.pair_radii).enumerate() {
        let required = requirement.pair(i, j);
        let base = sphere_gap(centers, i, j, ri, rj);
        found.pair[k] = base;
        let lb = base - required;
        if queued(lb, best_c, Check::Pair(k)) {
            queue.push((lb, required, Check::Pair(k)));
        }
    }
    if let Some((o, op)) = held {
        for &i in &setup.object_bodies {
            let required = requirement.object_body(i);
            let base = (centers[i] - op.pos).norm() - bodies[i].bound_radius - o.bound_radius;
            found.object_body[i] = base;
            let lb = base - required;
            if queued(lb, best_c, Check::ObjectBody(i)) {
                queue.push((lb, required, Check::ObjectBody(i)));
            }
        }
    }
    found.bounded = true;
    // No finite bound yet: measure the most promising of these pairs first.
    if !best_c.is_finite()
        && !setup.obstacles.is_empty()
        && let Some(h) = argmin_bound(queue)
    {
        let (_, required, check) = queue.swap_remove(h);
        offer(check, required, &mut best, &mut best_c);
    }
    let cut = best_c;
    if first && best.is_some() {
        return best.map(|b| b.0);
    }
    // Which parties are near enough to the obstacles' box to need a bound per obstacle.
    near.clear();
    near.resize(bodies.len(), true);
    let mut object_near = true;
    if let Some(bx) = &setup.obstacle_box {
        for &i in &setup.obstacle_bodies {
            let base =
                super::obstacle::signed_box_distance(bx, &centers[i]) - bodies[i].bound_radius;
            found.near[i] = base;
            let lb = base - om - inf[i];
            near[i] = lb <= cut + TIE_SLACK;
        }
        if let Some((o, op)) = held {
            // The least requirement any obstacle asks of the object.
            let least = if setup.obstacles.iter().any(|ob| ob.region) {
                om.min(rule.object_region)
            } else {
                om
            };
            let base = super::obstacle::signed_box_distance(bx, &op.pos) - o.bound_radius;
            found.object_near = base;
            object_near = base - least - inf_o <= cut + TIE_SLACK;
        }
        found.near_known = true;
    }
    let nb = bodies.len();
    for (k, ob) in setup.obstacles.iter().enumerate() {
        for &i in &setup.obstacle_bodies {
            if !near[i] {
                continue;
            }
            let required = requirement.obstacle(i);
            let b = &bodies[i];
            let sphere = ob.lower_bound(&centers[i], b.bound_radius);
            if let Some(s) = found.sphere.get_mut(k * nb + i) {
                *s = sphere;
            }
            let lb = sphere - required;
            if lb <= cut + TIE_SLACK {
                // The boxes' bound where the sphere's does not prune.
                let boxed = ob.box_lower_bound(&b.local_box, &cores[i], b.radius);
                let lb = lb.max(boxed - required);
                if queued(lb, cut, Check::Obstacle(k, i)) {
                    queue.push((lb, required, Check::Obstacle(k, i)));
                }
            }
        }
        if let (Some((o, op)), true) = (held, object_near) {
            let required = requirement.obstacle_object(k);
            let lb = known!(found.object_sphere[k], {
                ob.lower_bound(&op.pos, o.bound_radius)
            }) - required;
            if lb <= cut + TIE_SLACK {
                let boxed = known!(found.object_boxed[k], {
                    ob.box_lower_bound(&o.local_box, op, 0.0)
                });
                let lb = lb.max(boxed - required);
                if queued(lb, cut, Check::ObstacleObject(k)) {
                    queue.push((lb, required, Check::ObstacleObject(k)));
                }
            }
        }
    }
    if nb <= 64 {
        for &i in &setup.obstacle_bodies {
            if near[i] {
                found.sphere_rows |= 1 << i;
            }
        }
    }
    // The smallest bound first (usually the closest pair, which then prunes the rest), the
    // pairs whose bound does not exceed its clearance (by more than `TIE_SLACK`: such a pair
    // may tie it) in ascending order after it; a stable sort keeps equal bounds in
    // enumeration order.
    if let Some(h) = argmin_bound(queue) {
        queue.swap(0, h);
        let (lb, required, check) = queue[0];
        if lb <= best_c + TIE_SLACK {
            offer(check, required, &mut best, &mut best_c);
            if !(first && best.is_some()) {
                let rest = &mut queue[1..];
                let kept = partition_within(rest, best_c + TIE_SLACK);
                rest[..kept].sort_by(|a, b| a.0.total_cmp(&b.0));
                for &(lb, required, check) in &rest[..kept] {
                    if lb > best_c + TIE_SLACK {
                        break;
                    }
                    offer(check, required, &mut best, &mut best_c);
                    if first && best.is_some() {
                        break;
                    }
                }
            }
        }
    }
    if !below.is_finite() {
        *hint = best.map(|b| (setup.geometry_id, b.1));
    }
    best.map(|b| b.0)
}

/// The entry of the smallest bound (the first of equal ones), in [`f64::total_cmp`]'s order.
fn argmin_bound(queue: &[(f64, f64, Check)]) -> Option<usize> {
    // `total_cmp`'s key: the bits as a signed integer, the magnitude's flipped when negative.
    let key = |x: f64| {
        let b = x.to_bits() as i64;
        b ^ ((((b >> 63) as u64) >> 1) as i64)
    };
    let mut best = (usize::MAX, i64::MAX);
    for (i, e) in queue.iter().enumerate() {
        let k = key(e.0);
        if k < best.1 || best.0 == usize::MAX {
            best = (i, k);
        }
    }
    (best.0 != usize::MAX).then_some(best.0)
}

/// One exact query at the placed configuration: the pair, the cap it was asked with, and the
/// separation (`None`: certainly larger than the cap).
pub(crate) type Measured = (Check, f64, Option<Separation>);

/// Notes a query in the placement's memo (a later query of the same pair with a larger cap
/// replaces an uncertain one).
fn note(memo: &mut Vec<Measured>, check: Check, cap: f64, s: Option<Separation>) {
    match memo.iter_mut().find(|m| m.0 == check) {
        Some(m) => {
            if m.2.is_none() && (s.is_some() || cap > m.1) {
                *m = (check, cap, s);
            }
        }
        None => memo.push((check, cap, s)),
    }
}

/// The exact query of one pair at the placed configuration, `None` when its signed distance
/// certainly exceeds `cap` (or the pair needs a held object there is not).
fn measure(
    geometry: &GeometryModel,
    setup: &CollisionSetup,
    held: Option<(&HeldObject, &Pose)>,
    cores: &[Pose],
    check: Check,
    cap: f64,
) -> Option<(Party, Party, Separation)> {
    let bodies = &geometry.bodies;
    Some(match check {
        Check::Table(i) => {
            let b = &bodies[i];
            let s = above_table(&b.core, b.radius, &cores[i], setup.table_z);
            (Party::Body(i), Party::Table, s)
        }
        Check::ObjectTable => {
            let (o, op) = held?;
            (
                Party::Object,
                Party::Table,
                above_table(&o.core, 0.0, op, setup.table_z),
            )
        }
        Check::Pair(k) => {
            let (i, j) = setup.pairs[k];
            let (bi, bj) = (&bodies[i], &bodies[j]);
            let s = separation_within(
                &bi.core, bi.radius, &cores[i], &bj.core, bj.radius, &cores[j], cap,
            )?;
            (Party::Body(i), Party::Body(j), s)
        }
        Check::Obstacle(k, i) => {
            let (b, ob) = (&bodies[i], &setup.obstacles[k]);
            let s = separation_within(
                &b.core,
                b.radius,
                &cores[i],
                &ob.core,
                ob.radius,
                &ob.core_pose,
                cap,
            )?;
            (Party::Body(i), Party::Obstacle(k), s)
        }
        Check::ObstacleObject(k) => {
            let (o, op) = held?;
            let ob = &setup.obstacles[k];
            let s = separation_within(&o.core, 0.0, op, &ob.core, ob.radius, &ob.core_pose, cap)?;
            (Party::Object, Party::Obstacle(k), s)
        }
        Check::ObjectBody(i) => {
            let (o, op) = held?;
            let b = &bodies[i];
            let s = separation_within(&b.core, b.radius, &cores[i], &o.core, 0.0, op, cap)?;
            (Party::Body(i), Party::Object, s)
        }
    })
}

/// Moves the entries whose bound is at most `c` to the front, keeping their order; returns how
/// many there are.
fn partition_within(v: &mut [(f64, f64, Check)], c: f64) -> usize {
    let mut n = 0;
    for i in 0..v.len() {
        if v[i].0 <= c {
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

#[cfg(test)]
mod tests {
    use rand::{RngExt as _, SeedableRng as _};

    use super::*;
    use crate::robot::collision::{Geometry, MeshSearch, Obstacle};

    /// Body `i`'s signed distance to `ob`, within `cap`.
    fn to_obstacle(
        b: &[Body],
        gdata: &GeometryData,
        i: usize,
        ob: &Obstacle,
        cap: f64,
    ) -> Option<Separation> {
        separation_within(
            &b[i].core,
            b[i].radius,
            &gdata.cores[i],
            &ob.core,
            ob.radius,
            &ob.core_pose,
            cap,
        )
    }

    /// Every checked pair's clearance, measured without bounds or caps (the specification the
    /// branch and bound must reproduce).
    fn brute_force(
        geometry: &GeometryModel,
        setup: &CollisionSetup,
        object: Option<&HeldObject>,
        rule: &FrameRule,
        data: &Data,
        gdata: &GeometryData,
    ) -> Vec<f64> {
        let b = &geometry.bodies;
        let (inf, inf_o) = (&gdata.inflate, gdata.inflate_object);
        let mut out = Vec::new();
        for &i in &setup.table_bodies {
            let req = if b[i].tool {
                rule.tool_table
            } else {
                setup.table_margin
            } + inf[i];
            let s = above_table(&b[i].core, b[i].radius, &gdata.cores[i], setup.table_z);
            out.push(s.distance - req);
        }
        let op = object.map(|o| data.tcp.mul(&o.tcp_from_core));
        if let (Some(o), Some(op), Some(r)) = (object, &op, rule.object_table) {
            out.push(above_table(&o.core, 0.0, op, setup.table_z).distance - r - inf_o);
        }
        for &(i, j) in &setup.pairs {
            let s = pair_separation(b, gdata, i, j);
            out.push(s.distance - setup.self_margin - inf[i] - inf[j]);
        }
        for ob in &setup.obstacles {
            for &i in &setup.obstacle_bodies {
                let s = to_obstacle(b, gdata, i, ob, f64::INFINITY).unwrap();
                out.push(s.distance - setup.obstacle_margin - inf[i]);
            }
            if let (Some(o), Some(op)) = (object, &op) {
                let req = if ob.region {
                    rule.object_region
                } else {
                    setup.obstacle_margin
                };
                let s = separation(&o.core, 0.0, op, &ob.core, ob.radius, &ob.core_pose);
                out.push(s.distance - req - inf_o);
            }
        }
        if let (Some(o), Some(op)) = (object, &op) {
            for &i in &setup.object_bodies {
                let s = separation(&b[i].core, b[i].radius, &gdata.cores[i], &o.core, 0.0, op);
                out.push(s.distance - setup.self_margin - inf[i] - inf_o);
            }
        }
        out
    }

    /// Case `case` of a random test: a configuration within `spread` of `mid` placed, the held
    /// object in even cases, and in half the cases per-body inflation as the swept check sets
    /// it.
    fn random_case<'a>(
        rng: &mut rand_chacha::ChaCha8Rng,
        (model, geometry, held): (&Model, &GeometryModel, &'a HeldObject),
        mid: &[f64],
        spread: f64,
        case: usize,
        data: &mut Data,
        gdata: &mut GeometryData,
    ) -> Option<&'a HeldObject> {
        let q: Vec<f64> = mid
            .iter()
            .map(|m| m + rng.random_range(-spread..spread))
            .collect();
        place(model, geometry, data, gdata, &q);
        for v in &mut gdata.inflate {
            *v = if case % 4 < 2 {
                rng.random_range(0.0..0.03)
            } else {
                0.0
            };
        }
        gdata.inflate_object = if case % 4 < 2 { 0.02 } else { 0.0 };
        case.is_multiple_of(2).then_some(held)
    }

    /// `closest` is the exact minimum over every pair, the search below a threshold and `any_below` agree
    /// with it at any threshold, with and without the swept check's inflation, on random
    /// configurations of the RM75 among a board, a block, a post (one of the target region's
    /// own) and a held cylinder; the capped GJK returns either the uncapped distance bit for bit
    /// or a distance it certifies beyond the cap.
    /// The RM75 among a board, a block, a post (one of the target region's own), a held
    /// cylinder and the rule for them.
    fn fixture() -> (Model, GeometryModel, CollisionSetup, HeldObject, FrameRule) {
        let urdf = include_str!("../../../../../assets/robots/rm75.urdf");
        let opts = crate::robot::ModelOptions {
            tip: Some("link_7".into()),
            ..Default::default()
        };
        let model = crate::robot::model_from_urdf_str(urdf, "rm75", &opts).unwrap();
        let geometry = GeometryModel::from_urdf_str(urdf, &model, &MeshSearch::default()).unwrap();
        let at =
            |x: f64, y: f64, z: f64| Pose::new(crate::math::Mat3::identity(), Vec3::new(x, y, z));
        let tilted = Pose::new(
            *nalgebra::Rotation3::from_euler_angles(0.3, -0.2, 0.9).matrix(),
            Vec3::new(0.25, -0.3, 0.25),
        );
        let obstacles = vec![
            Obstacle::new(
                "board",
                Geometry::Box {
                    size: [0.3, 0.01, 0.3],
                },
                at(0.4, 0.0, 0.3),
                None,
            )
            .unwrap(),
            Obstacle::new(
                "block",
                Geometry::Box {
                    size: [0.1, 0.2, 0.15],
                },
                tilted,
                None,
            )
            .unwrap(),
            Obstacle::new(
                "post",
                Geometry::Cylinder {
                    radius: 0.03,
                    length: 0.4,
                },
                at(0.3, 0.3, 0.2),
                None,
            )
            .unwrap()
            .in_region(true),
        ];
        let checked = geometry.allowed_collisions().checked_links().to_vec();
        let setup = CollisionSetup::new(&model, &geometry, &checked, 0.0, 0.005, 0.01)
            .with_obstacles(obstacles, 0.01);
        let held = HeldObject::cylinder(0.04, 0.1, at(0.0, 0.0, 0.05));
        let rule = FrameRule {
            tool_table: 0.01,
            object_table: Some(0.01),
            object_region: -0.002,
        };
        (model, geometry, setup, held, rule)
    }

    /// `closest` is the exact minimum over every pair, the search below a threshold and `any_below` agree
    /// with it at any threshold, with and without the swept check's inflation, on random
    /// configurations of the RM75 among a board, a block, a post (one of the target region's
    /// own) and a held cylinder; the capped GJK returns either the uncapped distance bit for bit
    /// or a distance it certifies beyond the cap.
    #[test]
    fn the_branch_and_bound_finds_the_brute_force_minimum() {
        let (model, geometry, setup, held, rule) = fixture();
        let mut data = Data::new(&model);
        let mut gdata = GeometryData::new(&geometry);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mid = [0.0, 0.6, 0.0, 1.2, 0.0, 0.8, 0.0];
        let mut capped = 0;
        for case in 0..400 {
            let scene = (&model, &geometry, &held);
            let object = random_case(&mut rng, scene, &mid, 1.2, case, &mut data, &mut gdata);
            let all = brute_force(&geometry, &setup, object, &rule, &data, &gdata);
            let min = all.iter().copied().fold(f64::INFINITY, f64::min);
            let c = closest(&geometry, &setup, object, &rule, &data, &mut gdata).unwrap();
            // The brute force adds the requirements in another order: equal up to rounding.
            let same = |a: f64, b: f64| (a - b).abs() <= 1e-12;
            assert!(
                same(c.clearance(), min),
                "case {case}: {} vs {min}",
                c.clearance()
            );
            for below in [-0.02, 0.0, 1e-9, 0.01, 0.05, 0.2] {
                if same(min, below) {
                    continue;
                }
                let cb = search(
                    &geometry, &setup, object, &rule, &data, &mut gdata, below, false,
                );
                let ab = any_below(&geometry, &setup, object, &rule, &data, &mut gdata, below);
                assert_eq!(cb.is_some(), min < below, "case {case} below {below}");
                assert_eq!(ab.is_some(), min < below, "case {case} below {below}");
                if let Some(cb) = cb {
                    assert!(same(cb.clearance(), min));
                }
                if let Some(ab) = ab {
                    assert!(ab.clearance() < below);
                    assert!(
                        all.iter().any(|&v| same(v, ab.clearance())),
                        "a real pair's clearance"
                    );
                }
            }
            // The capped query itself, on the obstacles.
            let b = &geometry.bodies;
            for ob in &setup.obstacles {
                for &i in &setup.obstacle_bodies {
                    let full = to_obstacle(b, &gdata, i, ob, f64::INFINITY).unwrap();
                    let cap = rng.random_range(-0.05..0.3);
                    match to_obstacle(b, &gdata, i, ob, cap) {
                        Some(s) => assert_eq!(s, full),
                        None => {
                            capped += 1;
                            assert!(full.distance > cap, "{} <= cap {cap}", full.distance);
                        }
                    }
                }
            }
        }
        assert!(capped > 100, "the cap stopped only {capped} queries");
    }

    /// The closest pair is the same, bit for bit, whichever pair the hint names (the first
    /// query), with and without the swept check's inflation; exactly equal clearances (here:
    /// two obstacles given twice) go to the first pair in `Check`'s order.
    #[test]
    fn the_closest_pair_does_not_depend_on_the_hint() {
        let (model, geometry, setup, held, rule) = fixture();
        let mut obstacles = setup.obstacles.clone();
        obstacles.push(obstacles[0].clone());
        obstacles.push(obstacles[1].clone());
        let setup = setup
            .clone()
            .with_obstacles(obstacles, setup.obstacle_margin);
        let mut checks: Vec<Check> = setup
            .table_bodies
            .iter()
            .map(|&i| Check::Table(i))
            .collect();
        checks.push(Check::ObjectTable);
        checks.extend((0..setup.pairs.len()).map(Check::Pair));
        checks.extend(setup.object_bodies.iter().map(|&i| Check::ObjectBody(i)));
        for k in 0..setup.obstacles.len() {
            checks.extend(setup.obstacle_bodies.iter().map(|&i| Check::Obstacle(k, i)));
            checks.push(Check::ObstacleObject(k));
        }
        let mut data = Data::new(&model);
        let mut gdata = GeometryData::new(&geometry);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        // Configurations reaching towards the board and the block.
        let mid = [0.0, 0.9, 0.0, 1.0, 0.0, 0.6, 0.0];
        let mut ties = 0;
        for case in 0..120 {
            let scene = (&model, &geometry, &held);
            let object = random_case(&mut rng, scene, &mid, 0.9, case, &mut data, &mut gdata);
            gdata.hint = None;
            let reference = closest(&geometry, &setup, object, &rule, &data, &mut gdata);
            let won = gdata.hint.map(|h| h.1);
            if let Some(Check::Obstacle(k, _) | Check::ObstacleObject(k)) = won {
                // Obstacles 3 and 4 are copies of 0 and 1.
                assert!(k != 3 && k != 4, "case {case}: the copy won");
                ties += usize::from(k < 2);
            }
            for &h in &checks {
                // Forget the placement's findings, so every bound and query is made afresh.
                gdata.found.key = None;
                gdata.hint = Some((setup.geometry_id, h));
                let c = closest(&geometry, &setup, object, &rule, &data, &mut gdata);
                assert_eq!(c, reference, "case {case}, hint {h:?}");
                assert_eq!(gdata.hint.map(|h| h.1), won, "case {case}, hint {h:?}");
            }
        }
        assert!(
            ties >= 10,
            "only {ties} closest pairs were a duplicated obstacle's"
        );
    }

    /// Given bounds per party: `tight` as the decision uses them, `loose` any larger ones.
    struct Given {
        loose: Vec<f64>,
        tight: Vec<f64>,
        asked: usize,
    }

    impl Motion for Given {
        fn loose(&self, b: Option<usize>) -> f64 {
            self.loose[b.unwrap_or(self.loose.len() - 1)]
        }

        fn tight(&mut self, b: Option<usize>, _: &Data, _: &[Vec3]) -> f64 {
            self.asked += 1;
            self.tight[b.unwrap_or(self.tight.len() - 1)]
        }
    }

    /// `any_below_moving` decides as `any_below` with the tight bounds as the inflation, at
    /// every threshold, straight after a placement and after a `closest` there (whose exact
    /// queries it reuses), whatever the loose bounds above them; and it asks for tight bounds
    /// only where the loose ones leave a pair undecided.
    #[test]
    fn the_moving_decision_is_the_inflated_search() {
        let (model, geometry, setup, held, rule) = fixture();
        // A wider cylinder held at the same pose: the same core pose, another shape.
        let wider = HeldObject::cylinder(
            0.16,
            0.3,
            Pose::new(crate::math::Mat3::identity(), Vec3::new(0.0, 0.0, 0.05)),
        );
        assert_eq!(wider.tcp_from_core, held.tcp_from_core);
        let mut data = Data::new(&model);
        let mut gdata = GeometryData::new(&geometry);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let mid = [0.0, 0.6, 0.0, 1.2, 0.0, 0.8, 0.0];
        let n = geometry.bodies.len();
        let (mut violated, mut certified, mut spared) = (0, 0, 0);
        for case in 0..300 {
            let q: Vec<f64> = mid
                .iter()
                .map(|m| m + rng.random_range(-1.2..1.2))
                .collect();
            let object = (case % 2 == 0).then_some(&held);
            let scale = [0.0, 0.003, 0.03][case % 3];
            let tight: Vec<f64> = (0..=n).map(|_| rng.random_range(0.0..=scale)).collect();
            let loose: Vec<f64> = tight
                .iter()
                .map(|t| t + [0.0, rng.random_range(0.0..0.05)][case % 2])
                .collect();
            // The reference: `any_below` with the tight bounds as the inflation.
            let reference = |object, below, data: &mut Data, gdata: &mut GeometryData| {
                gdata.inflate.copy_from_slice(&tight[..n]);
                gdata.inflate_object = tight[n];
                place(&model, &geometry, data, gdata, &q);
                let want = any_below(&geometry, &setup, object, &rule, data, gdata, below);
                gdata.clear_inflation();
                want.is_some()
            };
            // The decision from a fresh placement, after `closest` there for `first` (the
            // held object it was asked with) when given; and how many tight bounds it asked.
            let moving = |object,
                          first: Option<Option<&HeldObject>>,
                          below,
                          data: &mut Data,
                          gdata: &mut GeometryData| {
                place(&model, &geometry, data, gdata, &q);
                if let Some(first) = first {
                    closest(&geometry, &setup, first, &rule, data, gdata);
                }
                let mut given = Given {
                    loose: loose.clone(),
                    tight: tight.clone(),
                    asked: 0,
                };
                let got = any_below_moving(
                    &geometry, &setup, object, &rule, data, gdata, below, &mut given,
                );
                (got, given.asked)
            };
            for below in [-0.01, 0.0, 1e-12, 0.005, 0.03] {
                let want = reference(object, below, &mut data, &mut gdata);
                for first in [None, Some(object)] {
                    let (got, asked) = moving(object, first, below, &mut data, &mut gdata);
                    assert_eq!(got, want, "case {case} below {below}");
                    if got {
                        violated += 1;
                    } else {
                        certified += 1;
                    }
                    if asked < n {
                        spared += 1;
                    }
                }
                // The findings at a placement are the held object's: another object (or none)
                // at the same placement is bounded and measured afresh.
                let other = if object.is_some() { None } else { Some(&held) };
                let want = reference(other, below, &mut data, &mut gdata);
                let (got, _) = moving(other, Some(object), below, &mut data, &mut gdata);
                assert_eq!(got, want, "case {case} below {below}, other object");
                // And so is another object's shape at the same pose.
                if object.is_some() {
                    let want = reference(Some(&wider), below, &mut data, &mut gdata);
                    let (got, _) = moving(Some(&wider), Some(object), below, &mut data, &mut gdata);
                    assert_eq!(got, want, "case {case} below {below}, a wider object");
                }
            }
        }
        assert!(
            violated > 200 && certified > 200,
            "{violated} violated, {certified} certified"
        );
        assert!(
            spared > 100,
            "the loose bounds settled only {spared} decisions"
        );
    }

    /// The boxes' bound on an obstacle never exceeds the exact signed distance: every body and
    /// the held object (a box and a cylinder) against every obstacle, at random configurations,
    /// inside the obstacles too; and it prunes where the sphere's bound does not.
    #[test]
    fn the_box_bound_is_a_lower_bound() {
        let (model, geometry, setup, cylinder, _) = fixture();
        let cuboid = HeldObject::cuboid(
            [0.08, 0.05, 0.12],
            Pose::new(
                *nalgebra::Rotation3::from_euler_angles(0.2, 0.4, -0.3).matrix(),
                Vec3::new(0.0, 0.01, 0.07),
            ),
        );
        let mut data = Data::new(&model);
        let mut gdata = GeometryData::new(&geometry);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(13);
        let mid = [0.0, 0.6, 0.0, 1.2, 0.0, 0.8, 0.0];
        let (mut tighter, mut inside) = (0, 0);
        for _ in 0..400 {
            let q: Vec<f64> = mid
                .iter()
                .map(|m| m + rng.random_range(-1.3..1.3))
                .collect();
            place(&model, &geometry, &mut data, &mut gdata, &q);
            for ob in &setup.obstacles {
                for (i, b) in geometry.bodies.iter().enumerate() {
                    let exact = to_obstacle(&geometry.bodies, &gdata, i, ob, f64::INFINITY)
                        .unwrap()
                        .distance;
                    let lb = ob.box_lower_bound(&b.local_box, &gdata.cores[i], b.radius);
                    assert!(lb <= exact + 1e-12, "body {i}: bound {lb} > {exact}");
                    if lb > ob.lower_bound(&gdata.centers[i], b.bound_radius) + 1e-3 {
                        tighter += 1;
                    }
                    if exact < 0.0 {
                        inside += 1;
                    }
                }
                for o in [&cylinder, &cuboid] {
                    let op = data.tcp.mul(&o.tcp_from_core);
                    let exact =
                        separation(&o.core, 0.0, &op, &ob.core, ob.radius, &ob.core_pose).distance;
                    let lb = ob.box_lower_bound(&o.local_box, &op, 0.0);
                    assert!(lb <= exact + 1e-12, "object: bound {lb} > {exact}");
                }
            }
        }
        assert!(
            tighter > 1000 && inside > 50,
            "{tighter} tighter, {inside} inside"
        );
    }

    /// The smallest bound is found as `min_by(total_cmp)` finds it, the first of equal ones,
    /// with signed zeros, infinities and NaN among the bounds.
    #[test]
    fn argmin_is_total_cmps_first_minimum() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let special = [
            0.0,
            -0.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            -f64::NAN,
            1.0,
        ];
        assert_eq!(argmin_bound(&[]), None);
        for len in 1..40 {
            let queue: Vec<(f64, f64, Check)> = (0..len)
                .map(|k| {
                    let lb = match rng.random_range(0..4) {
                        0 => special[rng.random_range(0..special.len())],
                        _ => f64::from(rng.random_range(-3..3_i32)) * 0.5,
                    };
                    (lb, 0.0, Check::Table(k))
                })
                .collect();
            let want = (0..queue.len()).min_by(|&a, &b| queue[a].0.total_cmp(&queue[b].0));
            assert_eq!(argmin_bound(&queue), want, "{queue:?}");
        }
    }
}
