//! Per-thread scratch of the collision queries (Pinocchio's `GeometryData`): never shared,
//! allocated once per thread or per trajectory, beside the kinematics' [`crate::robot::Data`].

use super::GeometryModel;
use crate::math::{Pose, Vec3};

/// World poses of the bodies after the last [`super::place`], and the per-pair lower bounds of
/// the last [`super::closest`].
#[derive(Clone, Debug)]
pub struct GeometryData {
    /// World pose of every body's core (`base_from_core`), in body order.
    pub(crate) cores: Vec<Pose>,
    /// World position of every body's bounding-sphere centre.
    pub(crate) centers: Vec<Vec3>,
    /// The branch and bound's queue: (lower bound on the clearance, required distance, pair).
    pub(crate) queue: Vec<(f64, f64, super::check::Check)>,
    /// Per body: near enough to the obstacles' box to be bounded against each obstacle.
    pub(crate) near: Vec<bool>,
    /// Extra distance each body must keep, added to every pair's requirement (0 but while the
    /// swept check certifies an interval: how far the body can move on it).
    pub(crate) inflate: Vec<f64>,
    /// The same for the held object.
    pub(crate) inflate_object: f64,
    /// What the queries at the placed configuration found, for the later queries there (a
    /// swept check of the segment from a waypoint asks again about the pairs the waypoint
    /// check bounded and measured).
    pub(crate) found: Found,
    /// The closest pair of the last [`super::closest`] and its setup's geometry id: measured
    /// first by the next one (successive waypoints usually share their closest pair).
    pub(crate) hint: Option<(u64, super::check::Check)>,
}

/// The bounds and exact queries at one placement, for one setup's geometry and one held
/// object's pose ([`Found::key`]); margin-free, so any rule and requirement reuse them. A
/// bound not computed yet is NaN.
#[derive(Clone, Debug, Default)]
pub(crate) struct Found {
    /// The setup ([`super::CollisionSetup`]'s geometry id) and the held object (its id and
    /// core pose) these are for; `None` after a placement.
    pub(crate) key: Option<(u64, Option<(u64, Pose)>)>,
    /// The exact queries.
    pub(crate) memo: Vec<super::check::Measured>,
    /// Whether `pair` and `object_body` hold every pair's bound.
    pub(crate) bounded: bool,
    /// Per enabled pair: the bounding spheres' distance.
    pub(crate) pair: Vec<f64>,
    /// Per body checked against the held object: its bounding sphere's distance to the
    /// object's.
    pub(crate) object_body: Vec<f64>,
    /// Whether `near` and `object_near` hold every party's bound.
    pub(crate) near_known: bool,
    /// Per body checked against the obstacles: the signed distance from its sphere to the
    /// obstacles' box.
    pub(crate) near: Vec<f64>,
    /// The same for the held object.
    pub(crate) object_near: f64,
    /// Per obstacle and body (obstacle-major): the sphere's bound, known for the bodies in
    /// `sphere_rows` (a bit per body; none with more than 64 bodies).
    pub(crate) sphere: Vec<f64>,
    pub(crate) sphere_rows: u64,
    /// Per obstacle: the held object's sphere bound and boxes' bound.
    pub(crate) object_sphere: Vec<f64>,
    pub(crate) object_boxed: Vec<f64>,
}

impl Found {
    /// Makes these the findings for `key` (forgetting others): `pairs` enabled pairs,
    /// `bodies` bodies and `obstacles` obstacles.
    pub(crate) fn prepare(
        &mut self,
        key: (u64, Option<(u64, Pose)>),
        pairs: usize,
        bodies: usize,
        obstacles: usize,
    ) {
        if self.key == Some(key) {
            return;
        }
        self.key = Some(key);
        self.memo.clear();
        self.bounded = false;
        self.near_known = false;
        self.pair.resize(pairs, 0.0);
        self.object_body.resize(bodies, 0.0);
        self.near.resize(bodies, 0.0);
        let unknown = |v: &mut Vec<f64>, n: usize| {
            v.resize(n, f64::NAN);
            v.fill(f64::NAN);
        };
        self.sphere.resize(obstacles * bodies, 0.0);
        self.sphere_rows = 0;
        unknown(&mut self.object_sphere, obstacles);
        unknown(&mut self.object_boxed, obstacles);
    }
}

/// The place `$slot`, computed as `$value` when not known yet (NaN), written in place (no
/// closure, so the bound's arithmetic stays inline in the search loops).
macro_rules! known {
    ($slot:expr, $value:expr) => {{
        let slot: &mut f64 = &mut $slot;
        if slot.is_nan() {
            *slot = $value;
        }
        *slot
    }};
}
pub(crate) use known;

impl GeometryData {
    /// Drops the swept check's extra requirements (back to the plain clearances). The tests'
    /// reference for the swept decision (`any_below` inflated) needs it.
    #[cfg(test)]
    pub(crate) fn clear_inflation(&mut self) {
        self.inflate.iter_mut().for_each(|x| *x = 0.0);
        self.inflate_object = 0.0;
    }

    /// Buffers sized for `geometry`.
    pub fn new(geometry: &GeometryModel) -> Self {
        let n = geometry.bodies.len();
        Self {
            cores: vec![Pose::IDENTITY; n],
            centers: vec![Vec3::zeros(); n],
            queue: Vec::with_capacity(n * n / 2 + 4 * n + 4),
            near: vec![true; n],
            inflate: vec![0.0; n],
            inflate_object: 0.0,
            found: Found::default(),
            hint: None,
        }
    }

    /// The frame of body `i` (its URDF `<collision><origin>`, base frame) after the last
    /// [`super::place`].
    pub fn body_frame(&self, geometry: &GeometryModel, i: usize) -> Pose {
        self.cores[i].mul(&geometry.bodies[i].body_from_core.inverse())
    }

    /// The frame of every body (its URDF `<collision><origin>`, base frame) after the last
    /// [`super::place`], in body order.
    pub fn body_frames<'a>(
        &'a self,
        geometry: &'a GeometryModel,
    ) -> impl Iterator<Item = Pose> + 'a {
        geometry
            .bodies
            .iter()
            .zip(&self.cores)
            .map(|(b, core)| core.mul(&b.body_from_core.inverse()))
    }
}
