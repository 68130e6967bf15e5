//! One collision body: a URDF `<collision>` element as a convex *core* plus a rounding radius.
//!
//! Spheres are a point core, capsules a segment core (both rounded by their radius), boxes,
//! cylinders and mesh hulls are their own core with radius 0. The signed distance of two rounded
//! bodies is the signed distance of their cores minus both radii, which is exact, so sphere and
//! capsule pairs are solved in closed form (segment–segment closest points) and never by an
//! iterative method.

use std::sync::Arc;

use parry3d_f64::shape::{ConvexPolyhedron, Cuboid, Cylinder, Shape};
use serde::Serialize;

use crate::math::{Mat3, Pose, Vec3};

/// The geometry of a collision body as the URDF gives it (sizes in metres).
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Geometry {
    /// `<sphere radius>`.
    Sphere {
        /// Radius.
        radius: f64,
    },
    /// `<capsule radius length>`: `length` is the cylindrical part along the body's z axis
    /// (urdfdom's convention), the caps add `radius` at both ends.
    Capsule {
        /// Radius.
        radius: f64,
        /// Length of the cylindrical part.
        length: f64,
    },
    /// `<cylinder radius length>` along the body's z axis.
    Cylinder {
        /// Radius.
        radius: f64,
        /// Length.
        length: f64,
    },
    /// `<box size>`: full extents along x, y, z.
    Box {
        /// Full extents.
        size: [f64; 3],
    },
    /// `<mesh filename scale>`, reduced to the convex hull of its (scaled) vertices.
    Mesh {
        /// The URDF's `filename`.
        filename: String,
        /// The file it resolved to.
        resolved: String,
        /// Scale applied to the vertices.
        scale: [f64; 3],
        /// Vertices of the convex hull.
        hull_vertices: usize,
    },
    /// A point cloud's occupied voxels (an obstacle, never a robot body;
    /// [`super::voxels`]).
    Voxels {
        /// Cell size (m).
        voxel_m: f64,
        /// Occupied cells.
        cells: usize,
        /// The cells merged into boxes (first and last cell along each axis, inclusive; cloud
        /// frame).
        boxes: Vec<super::voxels::CellBox>,
        /// Points the cells hold (after filtering).
        points: usize,
    },
}

impl Geometry {
    /// Short type name (`sphere`, `capsule`, …).
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Sphere { .. } => "sphere",
            Self::Capsule { .. } => "capsule",
            Self::Cylinder { .. } => "cylinder",
            Self::Box { .. } => "box",
            Self::Mesh { .. } => "mesh",
            Self::Voxels { .. } => "voxels",
        }
    }

    /// A one-line description with the sizes (for `robot info`).
    pub fn describe(&self) -> String {
        match self {
            Self::Sphere { radius } => format!("sphere r={radius}"),
            Self::Capsule { radius, length } => format!("capsule r={radius} l={length}"),
            Self::Cylinder { radius, length } => format!("cylinder r={radius} l={length}"),
            Self::Box { size } => format!("box {}×{}×{}", size[0], size[1], size[2]),
            Self::Mesh {
                filename,
                hull_vertices,
                ..
            } => format!("mesh {filename} (convex hull, {hull_vertices} vertices)"),
            Self::Voxels {
                voxel_m,
                cells,
                boxes,
                points,
            } => format!(
                "voxels {voxel_m} m ({cells} cells in {} boxes, from {points} points)",
                boxes.len()
            ),
        }
    }
}

/// The convex part of a body that queries run on (in the body's *core frame*).
#[derive(Clone, Debug)]
pub(crate) enum Core {
    /// A point at the core frame's origin.
    Point,
    /// The segment from `−half·z` to `+half·z`.
    Segment { half: f64 },
    /// A box (half extents).
    Cuboid(Cuboid),
    /// A cylinder along the core frame's **y** axis (parry's convention; the core frame is the
    /// URDF body frame rotated so that URDF z maps to y).
    Cylinder(Cylinder),
    /// A convex hull.
    Convex(Arc<ConvexPolyhedron>),
    /// An exact triangle mesh (an obstacle with `convex: false`): distances are to its
    /// surface, and a body inside a closed mesh but touching no triangle is not in contact.
    TriMesh(Arc<parry3d_f64::shape::TriMesh>),
    /// Boxes (a point cloud's merged voxels, [`super::voxels`]): distances are to their
    /// union, through the compound's bounding-volume hierarchy.
    Compound(Arc<parry3d_f64::shape::Compound>),
}

impl Core {
    /// A convex hull core as vertices and triangles (its own frame), for drawing.
    pub(crate) fn hull_triangles(&self) -> Option<HullTriangles> {
        match self {
            Self::Convex(h) => {
                let (v, f) = h.to_trimesh();
                Some((v.iter().map(|p| [p.x, p.y, p.z]).collect(), f))
            }
            Self::TriMesh(m) => Some((
                m.vertices().iter().map(|p| [p.x, p.y, p.z]).collect(),
                m.indices().to_vec(),
            )),
            _ => None,
        }
    }

    /// The parry shape for iterative queries (`None` for points and segments, which are solved
    /// in closed form).
    pub(crate) fn shape(&self) -> Option<&dyn Shape> {
        match self {
            Self::Point | Self::Segment { .. } => None,
            Self::Cuboid(c) => Some(c),
            Self::Cylinder(c) => Some(c),
            Self::Convex(c) => Some(c.as_ref()),
            Self::TriMesh(m) => Some(m.as_ref()),
            Self::Compound(c) => Some(c.as_ref()),
        }
    }
}

/// A hull as vertices and triangles (vertex indices).
pub type HullTriangles = (Vec<[f64; 3]>, Vec<[u32; 3]>);

/// One collision body of the model.
#[derive(Clone, Debug, Serialize)]
pub struct Body {
    /// URDF link name.
    pub link: String,
    /// Index into [`crate::robot::Model::links`].
    pub link_index: usize,
    /// Position among the link's `<collision>` elements (0-based).
    pub element: usize,
    /// The URDF `<collision name>`, if any.
    pub name: Option<String>,
    /// Geometry and sizes.
    pub geometry: Geometry,
    /// URDF `<origin>`: link frame → body frame.
    pub origin: Pose,
    /// The last chain joint before the link (`None`: fixed to the base).
    pub after_joint: Option<usize>,
    /// True when the body moves rigidly with the tool (after the last chain joint).
    pub tool: bool,
    /// Internal: internal frame of `after_joint` (or the base) → core frame.
    #[serde(skip)]
    pub(crate) joint_from_core: Pose,
    /// Internal: body frame → core frame (identity but for cylinders, whose core is y-axial).
    #[serde(skip)]
    pub(crate) body_from_core: Pose,
    /// Internal: the convex core.
    #[serde(skip)]
    pub(crate) core: Core,
    /// Internal: rounding radius added around the core.
    #[serde(skip)]
    pub(crate) radius: f64,
    /// Internal: a sphere around the whole body (core frame centre, radius incl. rounding).
    #[serde(skip)]
    pub(crate) bound_center: Vec3,
    #[serde(skip)]
    pub(crate) bound_radius: f64,
    /// Internal: the core's bounding box in the core frame (min, max corners).
    #[serde(skip)]
    pub(crate) local_box: (Vec3, Vec3),
}

impl Body {
    /// The convex hull of a mesh body as vertices and triangles (body frame), for drawing.
    pub fn hull_triangles(&self) -> Option<HullTriangles> {
        self.core.hull_triangles()
    }

    /// A label naming the body: `link`, or `link[k]` when the link has several bodies.
    pub fn label(&self, several: bool) -> String {
        if several {
            format!("{}[{}]", self.link, self.element)
        } else {
            self.link.clone()
        }
    }
}

/// URDF z → parry cylinder y: the core frame of a cylinder is the body frame rotated −90°
/// about x, so that the core's +y is the body's +z.
pub(crate) fn cylinder_core_rotation() -> Mat3 {
    // Columns: core x = body x, core y = body z, core z = −body y.
    Mat3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0)
}

/// Builds the core, rounding radius and bounding sphere of a geometry (sizes already checked).
/// `hull` holds the mesh hull for meshes.
pub(crate) fn core_of(
    geometry: &Geometry,
    hull: Option<Arc<ConvexPolyhedron>>,
) -> (Core, f64, Pose, Vec3, f64) {
    let ident = Pose::IDENTITY;
    match geometry {
        Geometry::Sphere { radius } => (Core::Point, *radius, ident, Vec3::zeros(), *radius),
        Geometry::Capsule { radius, length } => (
            Core::Segment { half: 0.5 * length },
            *radius,
            ident,
            Vec3::zeros(),
            0.5 * length + radius,
        ),
        Geometry::Cylinder { radius, length } => (
            Core::Cylinder(Cylinder::new(0.5 * length, *radius)),
            0.0,
            Pose::new(cylinder_core_rotation(), Vec3::zeros()),
            Vec3::zeros(),
            (0.25 * length * length + radius * radius).sqrt(),
        ),
        Geometry::Box { size } => {
            let h = Vec3::new(0.5 * size[0], 0.5 * size[1], 0.5 * size[2]);
            (
                Core::Cuboid(Cuboid::new(parry3d_f64::math::Vector::new(h.x, h.y, h.z))),
                0.0,
                ident,
                Vec3::zeros(),
                h.norm(),
            )
        }
        // Voxels are built by `Obstacle::voxels` (`Obstacle::new` refuses them): no core here.
        Geometry::Voxels { .. } => (Core::Point, 0.0, ident, Vec3::zeros(), 0.0),
        Geometry::Mesh { .. } => {
            let hull = hull.expect("a mesh body has its hull");
            let pts = hull.points();
            let (mut lo, mut hi) = (Vec3::repeat(f64::INFINITY), Vec3::repeat(f64::NEG_INFINITY));
            for p in pts {
                let v = Vec3::new(p.x, p.y, p.z);
                lo = lo.inf(&v);
                hi = hi.sup(&v);
            }
            let c = 0.5 * (lo + hi);
            let r = pts
                .iter()
                .map(|p| (Vec3::new(p.x, p.y, p.z) - c).norm())
                .fold(0.0, f64::max);
            (Core::Convex(hull), 0.0, ident, c, r)
        }
    }
}
