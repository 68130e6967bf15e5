//! Point clouds as obstacles: the occupied cells of a voxel grid, merged into boxes.
//!
//! The grid is aligned with the cloud's frame: cell `k` along an axis spans
//! `[k·v, (k+1)·v)` of that axis, as octomap (and coal's `OcTree`, built from it) keys its
//! leaves, so the same cloud at the same resolution occupies the same cells in both. A cell is
//! occupied when a point lies in it. The occupied cells are merged into axis-aligned boxes
//! (runs along x, then equal runs stacked along y and z): their union is exactly the union of
//! the cells, so every positive distance is the distance to the occupied cells. The boxes form
//! one parry `Compound`, whose bounding-volume hierarchy is the broad phase among them.
//!
//! A real depth cloud also sees the object, the robot and the table: [`Near`] answers "is this
//! point within `margin` of a body" for the filter that removes them
//! (the planner's, README "Point clouds").

use std::sync::Arc;

use parry3d_f64::shape::{Compound, SharedShape};

use super::body::{Core, Geometry};
use super::distance::{separation, to_parry};
use super::obstacle::Obstacle;
use crate::math::{Pose, Vec3};

/// Where a cloud's points went: read from the file, outside the crop, removed as the table's,
/// the object's or the robot's own, kept (voxelised).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CloudCounts {
    /// Points in the file.
    pub read: usize,
    /// Outside the crop box.
    pub cropped: usize,
    /// At or below the table plane plus its margin.
    pub table: usize,
    /// Within the object's margin (frame 0).
    pub object: usize,
    /// Within the robot's margin (its bodies at the IK home).
    pub robot: usize,
    /// Kept.
    pub kept: usize,
}

/// A cell of the grid (integer coordinates along the frame's axes).
pub type Cell = [i32; 3];

/// A merged box of cells: the first and last cell (inclusive) along each axis.
pub type CellBox = (Cell, Cell);

/// The cell holding `p` (cloud frame) at voxel size `v`, or `None` beyond the grid's `i32`
/// range.
#[inline]
pub fn cell_of(p: &Vec3, v: f64) -> Option<Cell> {
    let k = |x: f64| {
        let c = (x / v).floor();
        (c >= f64::from(i32::MIN) && c <= f64::from(i32::MAX)).then_some(c as i32)
    };
    Some([k(p.x)?, k(p.y)?, k(p.z)?])
}

/// The occupied cells of `points` (cloud frame), sorted and distinct.
pub fn occupied(points: impl Iterator<Item = Vec3>, voxel_m: f64) -> Vec<Cell> {
    let mut cells: Vec<Cell> = points.filter_map(|p| cell_of(&p, voxel_m)).collect();
    // Sorted by (z, y, x) so that runs along x are contiguous.
    cells.sort_unstable_by_key(|c| (c[2], c[1], c[0]));
    cells.dedup();
    cells
}

/// The occupied `cells` (as [`occupied`] returns them) merged into boxes covering exactly the
/// same cells: maximal runs along x in each row, then runs with the same x extent stacked
/// along y in consecutive rows, then boxes with the same x and y extents stacked along z.
pub fn merge(cells: &[Cell]) -> Vec<CellBox> {
    // Runs along x: (y, z, x0, x1).
    let mut runs: Vec<(i32, i32, i32, i32)> = Vec::new();
    for c in cells {
        match runs.last_mut() {
            Some(r) if r.0 == c[1] && r.1 == c[2] && r.3.checked_add(1) == Some(c[0]) => {
                r.3 = c[0];
            }
            _ => runs.push((c[1], c[2], c[0], c[0])),
        }
    }
    // Stack along y: runs are sorted by (z, y, x0); key (z, x0, x1) then y.
    runs.sort_unstable_by_key(|r| (r.1, r.2, r.3, r.0));
    let mut slabs: Vec<(i32, i32, i32, i32, i32)> = Vec::new(); // (z, x0, x1, y0, y1)
    for r in runs {
        match slabs.last_mut() {
            Some(s)
                if s.0 == r.1 && s.1 == r.2 && s.2 == r.3 && s.4.checked_add(1) == Some(r.0) =>
            {
                s.4 = r.0;
            }
            _ => slabs.push((r.1, r.2, r.3, r.0, r.0)),
        }
    }
    // Stack along z: key (x0, x1, y0, y1) then z.
    slabs.sort_unstable_by_key(|s| (s.1, s.2, s.3, s.4, s.0));
    let mut out: Vec<CellBox> = Vec::new();
    for s in slabs {
        match out.last_mut() {
            Some((lo, hi))
                if lo[0] == s.1
                    && hi[0] == s.2
                    && lo[1] == s.3
                    && hi[1] == s.4
                    && hi[2].checked_add(1) == Some(s.0) =>
            {
                hi[2] = s.0;
            }
            _ => out.push(([s.1, s.3, s.0], [s.2, s.4, s.0])),
        }
    }
    out
}

/// A box's corners (cloud frame, m).
pub fn box_corners(b: &CellBox, voxel_m: f64) -> ([f64; 3], [f64; 3]) {
    let (lo, hi) = b;
    let c = |k: i32| f64::from(k) * voxel_m;
    (
        [c(lo[0]), c(lo[1]), c(lo[2])],
        [c(hi[0] + 1), c(hi[1] + 1), c(hi[2] + 1)],
    )
}

impl Obstacle {
    /// The obstacle of the occupied `cells` of a grid of `voxel_m` aligned with `frame`
    /// (`base_from_cloud`), built from `points` points. `None` without a cell.
    pub fn voxels(
        id: impl Into<String>,
        frame: Pose,
        voxel_m: f64,
        cells: &[Cell],
        points: usize,
    ) -> Option<Self> {
        if !(voxel_m.is_finite() && voxel_m > 0.0) {
            return None;
        }
        let boxes = merge(cells);
        if boxes.is_empty() {
            return None;
        }
        let parts: Vec<_> = boxes
            .iter()
            .map(|b| {
                let (lo, hi) = box_corners(b, voxel_m);
                let c = Vec3::new(
                    0.5 * (lo[0] + hi[0]),
                    0.5 * (lo[1] + hi[1]),
                    0.5 * (lo[2] + hi[2]),
                );
                (
                    to_parry(&Pose::from_translation(c)),
                    SharedShape::cuboid(
                        0.5 * (hi[0] - lo[0]),
                        0.5 * (hi[1] - lo[1]),
                        0.5 * (hi[2] - lo[2]),
                    ),
                )
            })
            .collect();
        let geometry = Geometry::Voxels {
            voxel_m,
            cells: cells.len(),
            boxes: boxes.clone(),
            points,
        };
        Some(Self::placed(
            id.into(),
            geometry,
            frame,
            Core::Compound(Arc::new(Compound::new(parts))),
            0.0,
            Pose::IDENTITY,
        ))
    }
}

/// Placed convex bodies (robot bodies, the object), asked whether a point is within a margin
/// of any of them.
#[derive(Clone, Debug, Default)]
pub struct Near {
    /// Core, rounding radius, world pose of the core, bounding-sphere centre and radius.
    items: Vec<(Core, f64, Pose, Vec3, f64)>,
}

impl Near {
    /// The robot's bodies as placed in `gdata` (after [`super::place`]).
    pub fn robot(geometry: &super::GeometryModel, gdata: &super::GeometryData) -> Self {
        Self {
            items: geometry
                .bodies
                .iter()
                .zip(&gdata.cores)
                .zip(&gdata.centers)
                .map(|((b, pose), c)| (b.core.clone(), b.radius, *pose, *c, b.bound_radius))
                .collect(),
        }
    }

    /// Adds an object's shape at `base_from_object`: `object` built with the TCP at its own
    /// frame (`tcp_from_object` = identity, e.g. [`super::HeldObject::cuboid`]).
    pub fn with_object(mut self, object: &super::HeldObject, base_from_object: &Pose) -> Self {
        let pose = base_from_object.mul(&object.tcp_from_core);
        self.items.push((
            object.core.clone(),
            0.0,
            pose,
            pose.pos,
            object.bound_radius,
        ));
        self
    }

    /// Whether `p` (base frame) is within `margin` of any body (inside counts).
    pub fn within(&self, p: &Vec3, margin: f64) -> bool {
        let at = Pose::from_translation(*p);
        self.items.iter().any(|(core, r, pose, c, bound)| {
            (p - c).norm() <= bound + margin
                && separation(&Core::Point, 0.0, &at, core, *r, pose).distance <= margin
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute_distance(p: &Vec3, cells: &[Cell], v: f64) -> f64 {
        cells
            .iter()
            .map(|c| {
                let lo = Vec3::new(f64::from(c[0]), f64::from(c[1]), f64::from(c[2])) * v;
                let hi = lo + Vec3::repeat(v);
                let q = p.sup(&lo).inf(&hi);
                (p - q).norm()
            })
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn merged_boxes_cover_exactly_the_occupied_cells() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        // A noisy plane and a blob: many runs, some holes.
        let pts: Vec<Vec3> = (0..4000)
            .map(|k| {
                if k % 2 == 0 {
                    Vec3::new(
                        rng.random_range(-0.3..0.3),
                        rng.random_range(-0.2..0.2),
                        rng.random_range(0.0..0.01),
                    )
                } else {
                    Vec3::new(
                        rng.random_range(0.1..0.2),
                        rng.random_range(0.0..0.1),
                        rng.random_range(0.0..0.15),
                    )
                }
            })
            .collect();
        let v = 0.02;
        let cells = occupied(pts.iter().copied(), v);
        let boxes = merge(&cells);
        assert!(boxes.len() < cells.len() / 4, "{} boxes", boxes.len());
        let mut covered: Vec<Cell> = Vec::new();
        for (lo, hi) in &boxes {
            for z in lo[2]..=hi[2] {
                for y in lo[1]..=hi[1] {
                    for x in lo[0]..=hi[0] {
                        covered.push([x, y, z]);
                    }
                }
            }
        }
        let n = covered.len();
        covered.sort_unstable_by_key(|c| (c[2], c[1], c[0]));
        covered.dedup();
        assert_eq!(covered.len(), n, "boxes overlap");
        assert_eq!(covered, cells);
        // Distances from outside equal the distance to the nearest occupied cell.
        let o = Obstacle::voxels("cloud", Pose::IDENTITY, v, &cells, pts.len()).unwrap();
        for _ in 0..200 {
            let p = Vec3::new(
                rng.random_range(-0.5..0.5),
                rng.random_range(-0.5..0.5),
                rng.random_range(0.2..0.5),
            );
            let s = separation(
                &Core::Point,
                0.0,
                &Pose::from_translation(p),
                &o.core,
                o.radius,
                &o.core_pose,
            );
            let b = brute_distance(&p, &cells, v);
            assert!((s.distance - b).abs() < 1e-9, "{} vs {b}", s.distance);
            assert!(o.lower_bound(&p, 0.0) <= b + 1e-12);
        }
    }

    #[test]
    fn cells_follow_the_octomap_convention() {
        assert_eq!(
            cell_of(&Vec3::new(0.0, 0.0099, -0.0001), 0.01),
            Some([0, 0, -1])
        );
        assert_eq!(cell_of(&Vec3::new(0.01, 0.0, 0.0), 0.01), Some([1, 0, 0]));
        assert_eq!(cell_of(&Vec3::new(1e30, 0.0, 0.0), 0.01), None);
    }
}
