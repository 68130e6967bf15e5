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
    /// A point cloud's: where its points went ([`super::voxels`]).
    pub cloud: Option<super::voxels::CloudCounts>,
    pub(crate) core: Core,
    pub(crate) radius: f64,
    /// World pose of the core.
    pub(crate) core_pose: Pose,
    /// The core's bounding box in the core frame (min, max corners): the broad phase's
    /// bound, tight for boxes and boards where a sphere is not.
    pub(crate) aabb: (Vec3, Vec3),
}

/// The signed distance from `p` to the box `(lo, hi)`: the distance outside, minus the depth
/// to the nearest face inside. Any set within the box is at least this far from `p`, and a
/// ball around `p` inside it leaves it by moving this far plus its radius.
#[inline(always)]
pub(crate) fn signed_box_distance(b: &(Vec3, Vec3), p: &Vec3) -> f64 {
    let (lo, hi) = b;
    // `max` then `min` rather than `clamp`, which asserts `lo ≤ hi` (a box's corners are).
    let q = Vec3::new(
        p.x.max(lo.x).min(hi.x),
        p.y.max(lo.y).min(hi.y),
        p.z.max(lo.z).min(hi.z),
    );
    if q != *p {
        return (p - q).norm();
    }
    let depth = (p.x - lo.x)
        .min(hi.x - p.x)
        .min(p.y - lo.y)
        .min(hi.y - p.y)
        .min(p.z - lo.z)
        .min(hi.z - p.z);
    -depth
}

/// The smallest box around `points` (min, max corners).
fn corners<'a>(points: impl Iterator<Item = &'a parry3d_f64::math::Vector>) -> (Vec3, Vec3) {
    let mut lo = Vec3::repeat(f64::INFINITY);
    let mut hi = Vec3::repeat(f64::NEG_INFINITY);
    for p in points {
        let v = Vec3::new(p.x, p.y, p.z);
        lo = lo.inf(&v);
        hi = hi.sup(&v);
    }
    (lo, hi)
}

/// The bounding box of a core in its own frame.
pub(crate) fn local_aabb(core: &Core) -> (Vec3, Vec3) {
    match core {
        Core::Point => (Vec3::zeros(), Vec3::zeros()),
        Core::Segment { half } => (Vec3::new(0.0, 0.0, -half), Vec3::new(0.0, 0.0, *half)),
        Core::Cuboid(c) => {
            let h = Vec3::new(c.half_extents.x, c.half_extents.y, c.half_extents.z);
            (-h, h)
        }
        Core::Cylinder(c) => {
            let h = Vec3::new(c.radius, c.half_height, c.radius);
            (-h, h)
        }
        Core::TriMesh(m) => corners(m.vertices().iter()),
        Core::Compound(c) => {
            let b = c.local_aabb();
            (
                Vec3::new(b.mins.x, b.mins.y, b.mins.z),
                Vec3::new(b.maxs.x, b.maxs.y, b.maxs.z),
            )
        }
        Core::Convex(h) => corners(h.points().iter()),
    }
}

impl Obstacle {
    /// An obstacle of `geometry` at `pose`; a mesh gives its convex `hull` (obstacle frame).
    /// Returns `None` for a mesh without a hull, and for voxels ([`Self::voxels`] builds them).
    pub fn new(
        id: impl Into<String>,
        geometry: Geometry,
        pose: Pose,
        hull: Option<Arc<ConvexPolyhedron>>,
    ) -> Option<Self> {
        if matches!(geometry, Geometry::Mesh { .. }) && hull.is_none()
            || matches!(geometry, Geometry::Voxels { .. })
        {
            return None;
        }
        let (core, radius, core_offset, _, _) = core_of(&geometry, hull);
        Some(Self::placed(
            id.into(),
            geometry,
            pose,
            core,
            radius,
            core_offset,
        ))
    }

    /// The obstacle of `core` (rounded by `radius`, at `core_offset` in the obstacle frame).
    pub(crate) fn placed(
        id: String,
        geometry: Geometry,
        pose: Pose,
        core: Core,
        radius: f64,
        core_offset: Pose,
    ) -> Self {
        let aabb = local_aabb(&core);
        Self {
            id,
            geometry,
            pose,
            region: false,
            cloud: None,
            core,
            radius,
            core_pose: pose.mul(&core_offset),
            aabb,
        }
    }

    /// The core's box in the base frame, grown by the rounding radius: it holds the whole
    /// obstacle.
    pub(crate) fn world_box(&self) -> (Vec3, Vec3) {
        let (lo, hi) = &self.aabb;
        let c = self.core_pose.transform_point(&(0.5 * (lo + hi)));
        let h = 0.5 * (hi - lo);
        let r = &self.core_pose.rot;
        let ext = Vec3::from_fn(|i, _| {
            r[(i, 0)].abs() * h.x + r[(i, 1)].abs() * h.y + r[(i, 2)].abs() * h.z + self.radius
        });
        (c - ext, c + ext)
    }

    /// A lower bound on the signed distance from a sphere (world centre `c`, radius `r`) to
    /// this obstacle: the signed distance from `c` to the core's bounding box, less both radii.
    /// Signed, so that it bounds a penetration too: a centre inside the box at depth δ is
    /// freed by moving it δ + r + the rounding radius.
    #[inline(always)]
    pub(crate) fn lower_bound(&self, c: &Vec3, r: f64) -> f64 {
        let p = self.core_pose.rot.tr_mul(&(c - self.core_pose.pos));
        signed_box_distance(&self.aabb, &p) - r - self.radius
    }

    /// A lower bound on the signed distance from a party (its core's box `local` in its core
    /// frame at world pose `pose`, rounded by `r`) to this obstacle: the party's box put into
    /// the obstacle's core frame (the box around it there) against the core's box, on the
    /// obstacle's three axes. Apart on some axis: the distance between the two boxes; overlapping
    /// on all three: minus the least translation along one axis that separates them (a
    /// penetration is never deeper). Less both rounding radii. Tight for boxes lying on a
    /// board, where [`Self::lower_bound`]'s sphere is not.
    #[inline]
    pub(crate) fn box_lower_bound(&self, local: &(Vec3, Vec3), pose: &Pose, r: f64) -> f64 {
        let (lo, hi) = local;
        let half = 0.5 * (hi - lo);
        let o = &self.core_pose;
        let c = o
            .rot
            .tr_mul(&(pose.transform_point(&(0.5 * (lo + hi))) - o.pos));
        let rot = o.rot.tr_mul(&pose.rot);
        let (olo, ohi) = &self.aabb;
        let (mut outside, mut least) = (0.0, f64::NEG_INFINITY);
        for i in 0..3 {
            let e = rot[(i, 0)].abs() * half.x
                + rot[(i, 1)].abs() * half.y
                + rot[(i, 2)].abs() * half.z;
            let gap = (olo[i] - (c[i] + e)).max((c[i] - e) - ohi[i]);
            if gap > 0.0 {
                outside += gap * gap;
            }
            least = least.max(gap);
        }
        let d = if least > 0.0 { outside.sqrt() } else { least };
        d - r - self.radius
    }

    /// An exact triangle-mesh obstacle (`convex: false`) of `triangles` (obstacle frame).
    /// Returns `None` for a mesh parry cannot index (no triangle).
    pub fn trimesh(
        id: impl Into<String>,
        geometry: Geometry,
        pose: Pose,
        triangles: super::mesh::TriangleSoup,
    ) -> Option<Self> {
        let (v, t) = triangles;
        let mesh = parry3d_f64::shape::TriMesh::new(v, t).ok()?;
        let core = Core::TriMesh(Arc::new(mesh));
        Some(Self::placed(
            id.into(),
            geometry,
            pose,
            core,
            0.0,
            Pose::IDENTITY,
        ))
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::collision::distance::separation;

    /// A box as an exact triangle mesh measures what the box primitive measures from outside.
    #[test]
    fn an_exact_mesh_box_agrees_with_the_primitive() {
        let h = [0.2, 0.1, 0.05];
        let v: Vec<parry3d_f64::math::Vector> = (0..8)
            .map(|k| {
                let s = |b: usize| if k >> b & 1 == 1 { 1.0 } else { -1.0 };
                parry3d_f64::math::Vector::new(s(0) * h[0], s(1) * h[1], s(2) * h[2])
            })
            .collect();
        // Two triangles per face, outward.
        let t: Vec<[u32; 3]> = vec![
            [0, 2, 1],
            [1, 2, 3],
            [4, 5, 6],
            [5, 7, 6],
            [0, 1, 4],
            [1, 5, 4],
            [2, 6, 3],
            [3, 6, 7],
            [0, 4, 2],
            [2, 4, 6],
            [1, 3, 5],
            [3, 7, 5],
        ];
        let pose = Pose::new(
            crate::math::so3::exp(&Vec3::new(0.1, 0.2, 0.3)),
            Vec3::new(0.4, -0.1, 0.2),
        );
        let g = Geometry::Box {
            size: [2.0 * h[0], 2.0 * h[1], 2.0 * h[2]],
        };
        let prim = Obstacle::new("b", g.clone(), pose, None).unwrap();
        let mesh = Obstacle::trimesh("m", g, pose, (v, t)).unwrap();
        let ball = Core::Point;
        for k in 0..50 {
            let a = k as f64 * 0.7;
            let c = Vec3::new(
                0.4 + 0.5 * a.cos(),
                -0.1 + 0.5 * a.sin(),
                0.2 + 0.3 * (1.3 * a).sin(),
            );
            let at = Pose::new(crate::math::Mat3::identity(), c);
            let dp = separation(&ball, 0.02, &at, &prim.core, prim.radius, &prim.core_pose);
            let dm = separation(&ball, 0.02, &at, &mesh.core, mesh.radius, &mesh.core_pose);
            assert!(dp.distance > 0.0);
            assert!(
                (dp.distance - dm.distance).abs() < 1e-9,
                "{k}: {dp:?} vs {dm:?}"
            );
            assert!(mesh.lower_bound(&c, 0.02) <= dm.distance + 1e-12);
        }
    }
}
