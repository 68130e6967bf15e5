//! The robot's visual geometry (URDF `<visual>` elements): what a person recognises the arm by,
//! for drawing only. Pinocchio's third model beside the kinematics and the collision geometry:
//! built once from the URDF, the model and a [`MeshSearch`] (the same search as the collision
//! meshes), never read by planning.
//!
//! Meshes (read through [`crate::files`]) keep their triangles, scaled; primitives keep
//! their sizes. Colours come from the element's `<material>` (inline `rgba`, or a robot-level
//! material named by it), else from the mesh's vertex colours, else none (the viewer's default).
//! A visual whose mesh is missing or unreadable is [`VisualShape::Missing`] with a warning: the
//! recorder draws the link's collision bodies in its place. Nothing here fails on a visual.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::collision::MeshSearch;
use super::collision::mesh::read_mesh;
use super::model::Model;
use crate::math::Pose;

/// A triangle mesh as read (scaled), for drawing.
#[derive(Debug, Default)]
pub struct TriMesh {
    /// The file it was read from.
    pub path: PathBuf,
    /// Vertices in the visual's frame (m).
    pub vertices: Vec<[f32; 3]>,
    /// Per-vertex normals (empty when the file has none).
    pub normals: Vec<[f32; 3]>,
    /// Per-vertex RGBA colours in [0, 1] (empty when the file has none).
    pub colors: Vec<[f32; 4]>,
    /// Triangles (vertex indices).
    pub triangles: Vec<[u32; 3]>,
}

/// The shape of one visual element.
#[derive(Clone, Debug)]
pub enum VisualShape {
    /// A box of full extents `size` (m), centred.
    Box {
        /// Extents along x, y, z.
        size: [f64; 3],
    },
    /// A cylinder along z, centred.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Length (m).
        length: f64,
    },
    /// A sphere.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
    /// A capsule along z (urdfdom: `length` of the cylindrical part), centred.
    Capsule {
        /// Radius (m).
        radius: f64,
        /// Length of the cylindrical part (m).
        length: f64,
    },
    /// A triangle mesh.
    Mesh(Arc<TriMesh>),
    /// A mesh that could not be used (`filename` as the URDF gives it): drawn as the link's
    /// collision bodies.
    Missing {
        /// The URDF's file name.
        filename: String,
    },
}

/// One `<visual>` element of a link.
#[derive(Clone, Debug)]
pub struct VisualBody {
    /// Link name.
    pub link: String,
    /// Index into [`Model::links`].
    pub link_index: usize,
    /// The element's `<origin>`: link frame → visual frame.
    pub origin: Pose,
    /// Shape.
    pub shape: VisualShape,
    /// RGBA in [0, 1], when the URDF gives a colour.
    pub color: Option<[f32; 4]>,
}

/// Every visual element of the model's links, in link order.
#[derive(Clone, Debug, Default)]
pub struct VisualModel {
    /// The elements.
    pub bodies: Vec<VisualBody>,
    /// What could not be drawn as described, and why (the CLI prints these).
    pub warnings: Vec<String>,
}

fn finite_pos(v: f64) -> bool {
    v.is_finite() && v > 0.0
}

impl VisualModel {
    /// The visuals of `model`'s links from the URDF text (meshes found through `search`, relative
    /// paths against the URDF's folder when `model.origin` is a file). Never fails: an element
    /// that cannot be used is skipped or marked [`VisualShape::Missing`], with a warning.
    pub fn from_urdf_str(text: &str, model: &Model, search: &MeshSearch) -> Self {
        match urdf_rs::read_from_string(text) {
            Ok(robot) => Self::from_urdf(&robot, model, search),
            Err(e) => Self {
                bodies: Vec::new(),
                warnings: vec![format!("{}: visuals not read: {e}", model.origin)],
            },
        }
    }

    /// [`Self::from_urdf_str`] from a parsed URDF.
    pub fn from_urdf(robot: &urdf_rs::Robot, model: &Model, search: &MeshSearch) -> Self {
        let origin = model.origin.as_str();
        let urdf_dir = Path::new(origin)
            .is_file()
            .then(|| Path::new(origin).parent().map(Path::to_path_buf))
            .flatten();
        let named: HashMap<&str, [f32; 4]> = robot
            .materials
            .iter()
            .filter_map(|m| Some((m.name.as_str(), rgba(m.color.as_ref()?)?)))
            .collect();
        let by_name: HashMap<&str, &urdf_rs::Link> =
            robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
        let mut out = Self::default();
        // A mesh file used by several links is read once.
        let mut cache: HashMap<(String, [u64; 3]), Result<Arc<TriMesh>, String>> = HashMap::new();
        for (li, cl) in model.links.iter().enumerate() {
            let Some(link) = by_name.get(cl.name.as_str()) else {
                continue;
            };
            for (k, v) in link.visual.iter().enumerate() {
                let xyz = v.origin.xyz.0;
                let rpy = v.origin.rpy.0;
                let what = format!("{origin}: link \"{}\" <visual> #{k}", link.name);
                if !xyz.iter().chain(&rpy).all(|x| x.is_finite()) {
                    out.warnings
                        .push(format!("{what}: origin is not finite; not drawn"));
                    continue;
                }
                let shape = match &v.geometry {
                    urdf_rs::Geometry::Box { size } if size.0.iter().all(|&x| finite_pos(x)) => {
                        VisualShape::Box { size: size.0 }
                    }
                    urdf_rs::Geometry::Cylinder { radius, length }
                        if finite_pos(*radius) && finite_pos(*length) =>
                    {
                        VisualShape::Cylinder {
                            radius: *radius,
                            length: *length,
                        }
                    }
                    urdf_rs::Geometry::Sphere { radius } if finite_pos(*radius) => {
                        VisualShape::Sphere { radius: *radius }
                    }
                    urdf_rs::Geometry::Capsule { radius, length }
                        if finite_pos(*radius) && length.is_finite() && *length >= 0.0 =>
                    {
                        VisualShape::Capsule {
                            radius: *radius,
                            length: *length,
                        }
                    }
                    urdf_rs::Geometry::Mesh { filename, scale } => {
                        let scale = scale.map(|s| s.0).unwrap_or([1.0; 3]);
                        let key = (filename.clone(), scale.map(f64::to_bits));
                        let got = cache
                            .entry(key)
                            .or_insert_with(|| {
                                load(filename, urdf_dir.as_deref(), search, scale).map(Arc::new)
                            })
                            .clone();
                        match got {
                            Ok(m) => VisualShape::Mesh(m),
                            Err(why) => {
                                out.warnings.push(format!(
                                    "{what}: {why}; its collision geometry is drawn instead"
                                ));
                                VisualShape::Missing {
                                    filename: filename.clone(),
                                }
                            }
                        }
                    }
                    other => {
                        out.warnings.push(format!(
                            "{what}: {other:?} has a non-positive size; not drawn"
                        ));
                        continue;
                    }
                };
                let color = v.material.as_ref().and_then(|m| {
                    m.color
                        .as_ref()
                        .and_then(rgba)
                        .or_else(|| named.get(m.name.as_str()).copied())
                });
                out.bodies.push(VisualBody {
                    link: link.name.clone(),
                    link_index: li,
                    origin: Pose::from_xyz_rpy(xyz, rpy),
                    shape,
                    color,
                });
            }
        }
        out
    }

    /// The number of triangles of all meshes (each distinct mesh once).
    pub fn triangles(&self) -> usize {
        let mut seen = std::collections::HashSet::new();
        self.bodies
            .iter()
            .filter_map(|b| match &b.shape {
                VisualShape::Mesh(m) if seen.insert(Arc::as_ptr(m)) => Some(m.triangles.len()),
                _ => None,
            })
            .sum()
    }
}

fn rgba(c: &urdf_rs::Color) -> Option<[f32; 4]> {
    let v = c.rgba.0;
    v.iter()
        .all(|x| x.is_finite())
        .then(|| v.map(|x| x.clamp(0.0, 1.0) as f32))
}

fn load(
    filename: &str,
    urdf_dir: Option<&Path>,
    search: &MeshSearch,
    scale: [f64; 3],
) -> Result<TriMesh, String> {
    let (path, parts) = read_mesh(filename, urdf_dir, search).map_err(|e| e.describe(filename))?;
    if !scale.iter().all(|s| s.is_finite() && *s != 0.0) {
        return Err(format!("mesh \"{filename}\" has scale {scale:?}"));
    }
    let mut out = TriMesh {
        path,
        ..TriMesh::default()
    };
    let s = scale.map(|x| x as f32);
    // A negative scale mirrors the mesh: flip the winding so the faces still point outwards.
    let mirrored = s.iter().filter(|x| **x < 0.0).count() % 2 == 1;
    for m in &parts {
        let base = out.vertices.len() as u32;
        let n = m.vertices.len();
        if m.vertices.iter().flatten().any(|x| !x.is_finite()) {
            return Err(format!("mesh \"{filename}\" has a non-finite vertex"));
        }
        out.vertices.extend(
            m.vertices
                .iter()
                .map(|v| [v[0] * s[0], v[1] * s[1], v[2] * s[2]]),
        );
        if m.normals.len() == n {
            out.normals.extend(m.normals.iter().map(|v| {
                let w = [v[0] / s[0], v[1] / s[1], v[2] / s[2]];
                let l = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt().max(1e-12);
                [w[0] / l, w[1] / l, w[2] / l]
            }));
        }
        if m.colors.len() == n {
            out.colors.extend(m.colors.iter().copied());
        }
        for f in &m.faces {
            if f.iter().any(|&i| i as usize >= n) {
                return Err(format!("mesh \"{filename}\" has a face past its vertices"));
            }
            let t = [base + f[0], base + f[1], base + f[2]];
            out.triangles
                .push(if mirrored { [t[0], t[2], t[1]] } else { t });
        }
    }
    // Normals and colours only when every part had them.
    if out.normals.len() != out.vertices.len() {
        out.normals.clear();
    }
    if out.colors.len() != out.vertices.len() {
        out.colors.clear();
    }
    if out.triangles.is_empty() {
        return Err(format!("mesh \"{filename}\" has no triangles"));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::{Robot, TipChoice};

    #[test]
    fn shipped_robots_have_primitive_visuals_and_missing_meshes_fall_back() {
        let spec = Robot::resolve("panda").unwrap();
        let m = spec.build(&TipChoice::Default).unwrap();
        let v = VisualModel::from_urdf_str(&spec.urdf, &m, &MeshSearch::default());
        assert!(v.warnings.is_empty(), "{:?}", v.warnings);
        for b in &v.bodies {
            assert!(!matches!(
                b.shape,
                VisualShape::Mesh(_) | VisualShape::Missing { .. }
            ));
            assert_eq!(m.links[b.link_index].name, b.link);
        }
        let text = r#"<robot name="r"><link name="a"/>
          <link name="b"><visual><geometry><mesh filename="package://nope/m.stl"/></geometry>
            <material name="red"/></visual>
            <visual><geometry><box size="0.1 0.2 0.3"/></geometry>
            <material name="x"><color rgba="0 1 0 1"/></material></visual></link>
          <material name="red"><color rgba="1 0 0 1"/></material>
          <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
            <limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#;
        let m = crate::robot::model_from_urdf_str(text, "inline", &Default::default()).unwrap();
        let v = VisualModel::from_urdf_str(text, &m, &MeshSearch::default());
        assert_eq!(v.bodies.len(), 2);
        assert!(
            matches!(&v.bodies[0].shape, VisualShape::Missing { filename } if filename == "package://nope/m.stl")
        );
        assert_eq!(v.bodies[0].color, Some([1.0, 0.0, 0.0, 1.0]));
        assert_eq!(v.bodies[1].color, Some([0.0, 1.0, 0.0, 1.0]));
        assert_eq!(v.warnings.len(), 1);
        assert!(v.warnings[0].contains("link \"b\"") && v.warnings[0].contains("collision"));
    }
}
