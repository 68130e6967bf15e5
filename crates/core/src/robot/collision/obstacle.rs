//! Obstacles of the cell (a scene's `obstacles`, schema 3): static primitives and mesh hulls in
//! the base frame, checked by the `collision` stage against every moving robot body and the
//! held object (clearance `collision.obstacle_margin_m`). Each is a convex core plus a rounding
//! radius, like a robot body ([`super::body`]), placed once: obstacles do not move.

use std::sync::Arc;

use parry3d_f64::shape::ConvexPolyhedron;

use super::body::{Core, Geometry, HullTriangles, core_of};
use crate::math::{Pose, Vec3};

/// One placed obstacle.
#[derive(Clone, Debug)]
pub struct Obstacle {
    /// The scene's id.
    pub id: String,
    /// Its shape (a mesh as its convex hull).
    pub geometry: Geometry,
    /// `base_from_obstacle`.
    pub pose: Pose,
    /// The task's target region's own furniture (scene `obstacles[i].region`).
    pub region: bool,
    pub(crate) core: Core,
    pub(crate) radius: f64,
    /// World pose of the core.
    pub(crate) core_pose: Pose,
    /// World centre and radius of the bounding sphere.
    pub(crate) bound_center: Vec3,
    pub(crate) bound_radius: f64,
}

impl Obstacle {
    /// An obstacle of `geometry` at `pose`; a mesh gives its convex `hull` (obstacle frame).
    /// Returns `None` for a mesh without a hull.
    pub fn new(
        id: impl Into<String>,
        geometry: Geometry,
        pose: Pose,
        hull: Option<Arc<ConvexPolyhedron>>,
    ) -> Option<Self> {
        if matches!(geometry, Geometry::Mesh { .. }) && hull.is_none() {
            return None;
        }
        let (core, radius, core_offset, centre, bound_radius) = core_of(&geometry, hull);
        let core_pose = pose.mul(&core_offset);
        Some(Self {
            id: id.into(),
            geometry,
            pose,
            region: false,
            core,
            radius,
            bound_center: core_pose.transform_point(&centre),
            core_pose,
            bound_radius,
        })
    }

    /// This obstacle marked as the target region's furniture (or not).
    pub fn in_region(mut self, region: bool) -> Self {
        self.region = region;
        self
    }

    /// The label reasons use: `obstacle:<id>`.
    pub fn label(&self) -> String {
        format!("obstacle:{}", self.id)
    }

    /// A mesh obstacle's hull as vertices and triangles (obstacle frame), for drawing.
    pub fn hull_triangles(&self) -> Option<HullTriangles> {
        self.core.hull_triangles()
    }
}
