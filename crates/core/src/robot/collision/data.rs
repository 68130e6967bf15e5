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
    /// The exact queries made since the last [`super::place`] (for a swept check of the
    /// segment from this placement, which asks again about the pairs the waypoint check
    /// measured).
    pub(crate) memo: Vec<super::check::Measured>,
}

impl GeometryData {
    /// Drops the swept check's extra requirements (back to the plain clearances).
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
            memo: Vec::with_capacity(16),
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
