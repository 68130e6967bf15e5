//! The robot's collision geometry (URDF `<collision>` elements) and distance queries on it.
//!
//! Pinocchio's split: the kinematic [`crate::robot::Model`] knows nothing of geometry. A
//! [`GeometryModel`] (the bodies and the allowed pairs, built once from the URDF and the model,
//! [`GeometryModel::from_urdf`]) is immutable and shared; [`GeometryData`] is the per-thread
//! scratch (world poses of the bodies), beside the kinematics' [`crate::robot::Data`]. Geometry
//! queries are
//! parry's (`parry3d-f64`): closed-form segment–segment closest points for spheres and capsules,
//! GJK/EPA for boxes, cylinders and mesh hulls. Which link pairs are checked is decided the way
//! MoveIt's setup assistant does ([`allowed`]).

pub mod allowed;
mod body;
pub mod check;
mod data;
pub mod distance;
pub mod mesh;
mod obstacle;
pub mod sweep;
pub mod voxels;

use std::collections::HashMap;
use std::path::Path;

use serde::Serialize;

pub use allowed::{AllowedPairs, DisabledPair, DisabledReason, SAMPLES as ALLOWED_SAMPLES};
pub use body::{Body, Geometry, HullTriangles};
pub use check::{
    Closest, CollisionSetup, FrameRule, HeldObject, PairDistance, Party, all_distances, any_below,
    body_frames, closest, place, place_after_fk,
};
pub use data::GeometryData;
pub use distance::Separation;
pub use mesh::MeshSearch;
pub use obstacle::Obstacle;

use super::model::Model;
use crate::math::Pose;
use crate::{Error, Result};

/// The robot's collision geometry: every collision body, in link order, and the link pairs
/// that are checked. Immutable once built.
#[derive(Clone, Debug, Default, Serialize)]
pub struct GeometryModel {
    /// The bodies.
    pub bodies: Vec<Body>,
    /// Links skipped because their mesh is missing (`--skip-missing-meshes`).
    pub skipped: Vec<String>,
    /// What was skipped and why (the CLI prints these; runs copy them into the trace).
    pub warnings: Vec<String>,
    /// The disabled and checked link pairs ([`allowed::compute`]), computed when the model is
    /// built.
    #[serde(skip)]
    pub allowed: AllowedPairs,
}

impl GeometryModel {
    /// The geometry of `model`'s links from the URDF's `<collision>` elements, with the allowed
    /// pairs. Mesh paths resolve against the URDF's folder (`model.origin`, when it is a file)
    /// and `search`; a missing mesh is an error naming the link, unless `search.skip_missing`.
    pub fn from_urdf(robot: &urdf_rs::Robot, model: &Model, search: &MeshSearch) -> Result<Self> {
        let mut out = build(robot, model, search)?;
        out.allowed = allowed::compute(model, &out);
        Ok(out)
    }

    /// [`Self::from_urdf`] from URDF text.
    pub fn from_urdf_str(text: &str, model: &Model, search: &MeshSearch) -> Result<Self> {
        let robot = urdf_rs::read_from_string(text).map_err(|e| Error::UrdfParse {
            origin: model.origin.clone(),
            message: e.to_string(),
        })?;
        Self::from_urdf(&robot, model, search)
    }

    /// The disabled and checked link pairs.
    pub fn allowed_collisions(&self) -> &AllowedPairs {
        &self.allowed
    }

    /// True when the robot has no collision geometry.
    pub fn is_empty(&self) -> bool {
        self.bodies.is_empty()
    }

    /// Labels of every body (`link`, or `link[k]` for links with several bodies).
    pub fn labels(&self) -> Vec<String> {
        let mut count: HashMap<&str, usize> = HashMap::new();
        for b in &self.bodies {
            *count.entry(b.link.as_str()).or_default() += 1;
        }
        self.bodies
            .iter()
            .map(|b| b.label(count[b.link.as_str()] > 1))
            .collect()
    }
}

fn paths(tried: &[std::path::PathBuf]) -> String {
    tried
        .iter()
        .map(|p| p.display().to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

fn geom_err(origin: &str, link: &str, k: usize, message: String) -> Error {
    Error::UrdfModel {
        origin: origin.to_owned(),
        element: format!("link \"{link}\" <collision> #{k}"),
        message,
    }
}

fn positive(origin: &str, link: &str, k: usize, field: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(geom_err(
            origin,
            link,
            k,
            format!("{field} {v} must be a finite number > 0"),
        ))
    }
}

/// Builds the collision bodies of `model.links` from the URDF. `model.origin` is the URDF's path
/// (mesh paths resolve against its folder) or a shipped name.
fn build(robot: &urdf_rs::Robot, model: &Model, search: &MeshSearch) -> Result<GeometryModel> {
    let origin = model.origin.as_str();
    let links = &model.links;
    let dof = model.dof();
    let urdf_dir = Path::new(origin)
        .is_file()
        .then(|| Path::new(origin).parent().map(Path::to_path_buf))
        .flatten();
    let by_name: HashMap<&str, &urdf_rs::Link> =
        robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
    let mut out = GeometryModel::default();
    for (li, cl) in links.iter().enumerate() {
        let Some(link) = by_name.get(cl.name.as_str()) else {
            continue;
        };
        'elements: for (k, c) in link.collision.iter().enumerate() {
            let name = &link.name;
            let xyz = c.origin.xyz.0;
            let rpy = c.origin.rpy.0;
            if !xyz.iter().chain(&rpy).all(|v| v.is_finite()) {
                return Err(geom_err(
                    origin,
                    name,
                    k,
                    format!("origin xyz {xyz:?} rpy {rpy:?} is not finite"),
                ));
            }
            let mut hull = None;
            let geometry = match &c.geometry {
                urdf_rs::Geometry::Sphere { radius } => Geometry::Sphere {
                    radius: positive(origin, name, k, "sphere radius", *radius)?,
                },
                urdf_rs::Geometry::Capsule { radius, length } => {
                    if !(length.is_finite() && *length >= 0.0) {
                        return Err(geom_err(
                            origin,
                            name,
                            k,
                            format!("capsule length {length} must be a finite number >= 0"),
                        ));
                    }
                    Geometry::Capsule {
                        radius: positive(origin, name, k, "capsule radius", *radius)?,
                        length: *length,
                    }
                }
                urdf_rs::Geometry::Cylinder { radius, length } => Geometry::Cylinder {
                    radius: positive(origin, name, k, "cylinder radius", *radius)?,
                    length: positive(origin, name, k, "cylinder length", *length)?,
                },
                urdf_rs::Geometry::Box { size } => {
                    let s = size.0;
                    for (axis, v) in ["x", "y", "z"].iter().zip(s) {
                        positive(origin, name, k, &format!("box size {axis}"), v)?;
                    }
                    Geometry::Box { size: s }
                }
                urdf_rs::Geometry::Mesh { filename, scale } => {
                    let scale = scale.map(|s| s.0).unwrap_or([1.0; 3]);
                    for (axis, v) in ["x", "y", "z"].iter().zip(scale) {
                        if !(v.is_finite() && v != 0.0) {
                            return Err(geom_err(
                                origin,
                                name,
                                k,
                                format!("mesh scale {axis} {v} must be finite and non-zero"),
                            ));
                        }
                    }
                    match mesh::load_hull(filename, urdf_dir.as_deref(), search, scale) {
                        Ok((path, h)) => {
                            let n = h.points().len();
                            hull = Some(h);
                            Geometry::Mesh {
                                filename: filename.clone(),
                                resolved: path.display().to_string(),
                                scale,
                                hull_vertices: n,
                            }
                        }
                        Err(mesh::MeshError::Missing(tried)) if search.skip_missing => {
                            out.warnings.push(format!(
                                "{origin}: link \"{name}\" skipped for collisions: mesh \"{filename}\" not found (tried {})",
                                paths(&tried)
                            ));
                            out.skipped.push(name.clone());
                            continue 'elements;
                        }
                        Err(mesh::MeshError::Missing(tried)) => {
                            return Err(geom_err(
                                origin,
                                name,
                                k,
                                format!(
                                    "mesh \"{filename}\" not found (tried {}); add its package folder with --package-path DIR, or pass --skip-missing-meshes to skip the link",
                                    paths(&tried)
                                ),
                            ));
                        }
                        Err(mesh::MeshError::Unreadable(p, e)) => {
                            return Err(geom_err(
                                origin,
                                name,
                                k,
                                format!("mesh \"{}\" could not be read: {e}", p.display()),
                            ));
                        }
                        Err(mesh::MeshError::Degenerate(p, e)) => {
                            return Err(geom_err(
                                origin,
                                name,
                                k,
                                format!("mesh \"{}\" has no convex hull: {e}", p.display()),
                            ));
                        }
                    }
                }
            };
            let body_origin = Pose::from_xyz_rpy(xyz, rpy);
            let (core, radius, core_offset, bound_center, bound_radius) =
                body::core_of(&geometry, hull);
            let local_box = obstacle::local_aabb(&core);
            out.bodies.push(Body {
                link: name.clone(),
                link_index: li,
                element: k,
                name: c.name.clone(),
                geometry,
                origin: body_origin,
                after_joint: cl.after_joint,
                tool: dof > 0 && cl.after_joint == Some(dof - 1),
                joint_from_core: cl.from_joint.mul(&body_origin).mul(&core_offset),
                body_from_core: core_offset,
                core,
                radius,
                bound_center,
                bound_radius,
                local_box,
            });
        }
    }
    Ok(out)
}
