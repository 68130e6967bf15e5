//! Scenes: the object trajectory recovered from video (poses in the robot base frame), the
//! grasp candidates, the task, and the robot — as a versioned JSON file, validated into a
//! [`Scene`] whose every number is finite and every rotation proper. Errors name the file, the
//! JSON path (e.g. `grasps[17].pose.quaternion_xyzw`) and the value.

pub mod cloud;
mod file;
pub mod furniture;
pub mod phases;
pub mod synth;

pub use file::{
    CropFile, GraspFile, ObjectFile, ObstacleFile, PointCloudFile, PoseFile, READS_SCHEMA_VERSIONS,
    RegionFile, RegionKind, RobotFile, SCHEMA_VERSION, SceneFile, Shape, TargetFile, TaskFile,
    ToleranceFile, TrajectoryFrameFile,
};

use crate::math::{Pose, quat};
use crate::robot::collision::{GeometryModel, MeshSearch, Obstacle};
use crate::robot::{Model, Robot, RobotSpec, TipChoice};
use crate::{Error, Result};

/// One grasp candidate: the canonical grasp (TCP pose in the base frame at frame 0, +z
/// approach, +y jaw closing, origin between the fingertips).
#[derive(Clone, Debug, PartialEq)]
pub struct Grasp {
    /// `base_from_tcp` at the first object frame.
    pub pose: Pose,
    /// Local grasp confidence (the generator's score).
    pub confidence: f64,
    /// Jaw width (m), when known.
    pub width_m: Option<f64>,
    /// Upstream id, when known.
    pub source_id: Option<String>,
}

/// A validated scene.
#[derive(Clone, Debug)]
pub struct Scene {
    /// Scene id (file stem when the file gives none).
    pub id: String,
    /// The file as read (kept for diagnosis: which pose forms it used).
    pub file: SceneFile,
    /// Frame times (s), strictly increasing.
    pub times: Vec<f64>,
    /// `base_from_object` per frame.
    pub object: Vec<Pose>,
    /// Grasp candidates in file order (candidate ids are their indices).
    pub grasps: Vec<Grasp>,
    /// Target pose of the task (base frame), when given.
    pub target: Option<Pose>,
    /// The cell's obstacles (schema 3), placed.
    pub obstacles: Vec<Obstacle>,
    /// The cell's point clouds (schema 3), read and cropped: obstacles once filtered and
    /// voxelised for a run (README "Point clouds").
    pub clouds: Vec<cloud::Cloud>,
    /// The clouds' last obstacles for a run (README "Point clouds").
    pub cloud_cache: cloud::CloudCache,
    /// Warnings (e.g. quaternions normalised).
    pub warnings: Vec<String>,
}

/// Convex parts of one decomposed mesh obstacle, at most.
const MAX_PARTS: u32 = 64;

/// A mesh obstacle that could not be read, naming the obstacle and the paths tried.
fn mesh_err(
    src: &str,
    field: &str,
    id: &str,
    path: &str,
    e: &crate::robot::collision::mesh::MeshError,
) -> Error {
    let why = e.describe(path);
    err(src, field, format!("obstacle \"{id}\": {why}"))
}

/// The scene's obstacles, validated and placed: ids unique and non-empty, the fields each shape
/// needs (sizes finite, in (0, 10] m), meshes found relative to the scene file (or the working
/// directory for a scene given as text) and reduced to their convex hulls. Errors name
/// `obstacles[i]` and the field.
fn obstacles(file: &SceneFile, src: &str, warnings: &mut Vec<String>) -> Result<Vec<Obstacle>> {
    use crate::robot::collision::Geometry;
    if file.obstacles.is_empty() {
        return Ok(Vec::new());
    }
    if file.schema_version < 3 {
        return Err(err(
            src,
            "obstacles",
            format!(
                "needs schema_version 3 (the file says {})",
                file.schema_version
            ),
        ));
    }
    if file.obstacles.len() > crate::limits::MAX_OBSTACLES {
        return Err(err(
            src,
            "obstacles",
            format!(
                "has {} obstacles, more than the limit of {}",
                file.obstacles.len(),
                crate::limits::MAX_OBSTACLES
            ),
        ));
    }
    let base = {
        let p = std::path::Path::new(src);
        p.is_file()
            .then(|| p.parent().map(std::path::Path::to_path_buf))
            .flatten()
    };
    let mut out = Vec::with_capacity(file.obstacles.len());
    let mut seen = std::collections::HashSet::new();
    for (i, o) in file.obstacles.iter().enumerate() {
        let f = |field: &str| format!("obstacles[{i}].{field}");
        if o.id.trim().is_empty() {
            return Err(err(src, &f("id"), "is empty"));
        }
        if !seen.insert(o.id.as_str()) {
            return Err(err(src, &f("id"), format!("\"{}\" is used twice", o.id)));
        }
        let len = |field: &str, v: Option<f64>| -> Result<f64> {
            match v {
                Some(x) if x.is_finite() && x > 0.0 && x <= 10.0 => Ok(x),
                Some(x) => Err(err(
                    src,
                    &f(field),
                    format!("{x} is not a size in (0, 10] m"),
                )),
                None => Err(err(
                    src,
                    &f(field),
                    format!("is required for a {}", o.shape),
                )),
            }
        };
        let pose = pose_from_file(&o.pose, src, &f("pose"), warnings)?;
        let mut hull = None;
        let geometry = match o.shape.as_str() {
            "box" => {
                let s = o
                    .size_m
                    .ok_or_else(|| err(src, &f("size_m"), "is required for a box"))?;
                for (k, v) in s.iter().enumerate() {
                    len(&format!("size_m[{k}]"), Some(*v))?;
                }
                Geometry::Box { size: s }
            }
            "sphere" => Geometry::Sphere {
                radius: len("radius_m", o.radius_m)?,
            },
            "cylinder" => Geometry::Cylinder {
                radius: len("radius_m", o.radius_m)?,
                length: len("length_m", o.length_m)?,
            },
            "capsule" => Geometry::Capsule {
                radius: len("radius_m", o.radius_m)?,
                length: len("length_m", o.length_m)?,
            },
            "mesh" => {
                let path = o
                    .path
                    .as_deref()
                    .ok_or_else(|| err(src, &f("path"), "is required for a mesh"))?;
                let scale = o.scale.unwrap_or([1.0; 3]);
                if let Some(k) = scale.iter().position(|s| !(s.is_finite() && *s > 0.0)) {
                    return Err(err(
                        src,
                        &f(&format!("scale[{k}]")),
                        format!("{} is not a scale > 0", scale[k]),
                    ));
                }
                let search = crate::robot::collision::MeshSearch::default();
                if o.convex == Some(false) {
                    if o.decompose == Some(true) {
                        return Err(err(
                            src,
                            &f("convex"),
                            "false (the exact mesh) contradicts decompose: true (convex parts)",
                        ));
                    }
                    let (resolved, soup) = crate::robot::collision::mesh::load_triangles(
                        path,
                        base.as_deref(),
                        &search,
                        scale,
                    )
                    .map_err(|e| mesh_err(src, &f("path"), &o.id, path, &e))?;
                    let g = Geometry::Mesh {
                        filename: path.to_owned(),
                        resolved: resolved.display().to_string(),
                        scale,
                        hull_vertices: soup.0.len(),
                    };
                    out.push(
                        Obstacle::trimesh(o.id.clone(), g, pose, soup)
                            .ok_or_else(|| {
                                err(
                                    src,
                                    &f("path"),
                                    format!("obstacle \"{}\": the mesh has no triangle", o.id),
                                )
                            })?
                            .in_region(o.region),
                    );
                    continue;
                }
                if o.decompose == Some(true) {
                    use crate::robot::collision::mesh;
                    let (resolved, (pts, tris)) =
                        mesh::load_triangles(path, base.as_deref(), &search, scale)
                            .map_err(|e| mesh_err(src, &f("path"), &o.id, path, &e))?;
                    let parts = mesh::convex_parts(&pts, &tris, MAX_PARTS);
                    if parts.is_empty() {
                        return Err(err(
                            src,
                            &f("path"),
                            format!("obstacle \"{}\": the mesh has no convex part", o.id),
                        ));
                    }
                    for (k, h) in parts.into_iter().enumerate() {
                        let g = Geometry::Mesh {
                            filename: path.to_owned(),
                            resolved: resolved.display().to_string(),
                            scale,
                            hull_vertices: h.points().len(),
                        };
                        out.push(
                            Obstacle::new(format!("{}#{k}", o.id), g, pose, Some(h))
                                .ok_or_else(|| err(src, &f("path"), "a part has no hull"))?
                                .in_region(o.region),
                        );
                    }
                    continue;
                }
                let (resolved, h) =
                    crate::robot::collision::mesh::load_hull(path, base.as_deref(), &search, scale)
                        .map_err(|e| mesh_err(src, &f("path"), &o.id, path, &e))?;
                let n = h.points().len();
                hull = Some(h);
                Geometry::Mesh {
                    filename: path.to_owned(),
                    resolved: resolved.display().to_string(),
                    scale,
                    hull_vertices: n,
                }
            }
            // Read with the scene's other clouds (`cloud::clouds`).
            "point_cloud" => continue,
            other => {
                return Err(err(
                    src,
                    &f("shape"),
                    format!(
                        "\"{other}\" is not one of box, cylinder, sphere, capsule, mesh, point_cloud"
                    ),
                ));
            }
        };
        out.push(
            Obstacle::new(o.id.clone(), geometry, pose, hull)
                .ok_or_else(|| err(src, &f("path"), "the mesh has no convex hull"))?
                .in_region(o.region),
        );
    }
    Ok(out)
}

/// Quaternions within this distance of unit length are normalised with a warning; beyond, the
/// scene is refused.
pub const QUAT_NORM_TOL: f64 = 1e-3;

fn err(src: &str, path: &str, msg: impl Into<String>) -> Error {
    Error::invalid(src, path, msg)
}

/// Converts and validates one pose (`position` + `quaternion_xyzw`, or a row-major `matrix`).
pub fn pose_from_file(
    p: &PoseFile,
    src: &str,
    path: &str,
    warnings: &mut Vec<String>,
) -> Result<Pose> {
    match (&p.position, &p.quaternion_xyzw, &p.matrix) {
        (Some(pos), Some(q), None) => {
            if let Some(i) = pos.iter().position(|v| !v.is_finite()) {
                return Err(err(
                    src,
                    &format!("{path}.position[{i}]"),
                    format!("{} is not finite", pos[i]),
                ));
            }
            if let Some(i) = q.iter().position(|v| !v.is_finite()) {
                return Err(err(
                    src,
                    &format!("{path}.quaternion_xyzw[{i}]"),
                    format!("{} is not finite", q[i]),
                ));
            }
            let n = quat::norm(*q);
            if (n - 1.0).abs() > QUAT_NORM_TOL {
                return Err(err(
                    src,
                    &format!("{path}.quaternion_xyzw"),
                    format!(
                        "{q:?} has norm {n:.6}; a unit quaternion [x, y, z, w] is required (tolerance {QUAT_NORM_TOL})"
                    ),
                ));
            }
            if (n - 1.0).abs() > 1e-9 {
                warnings.push(format!(
                    "{src}: {path}.quaternion_xyzw: norm {n:.6} normalised to 1"
                ));
            }
            Ok(Pose::from_pos_quat(*pos, *q))
        }
        (None, None, Some(m)) => {
            for (r, row) in m.iter().enumerate() {
                if let Some(c) = row.iter().position(|v| !v.is_finite()) {
                    return Err(err(
                        src,
                        &format!("{path}.matrix[{r}][{c}]"),
                        format!("{} is not finite", row[c]),
                    ));
                }
            }
            if m[3] != [0.0, 0.0, 0.0, 1.0] {
                return Err(err(
                    src,
                    &format!("{path}.matrix[3]"),
                    format!("{:?}: the bottom row must be [0, 0, 0, 1]", m[3]),
                ));
            }
            let rot = crate::math::Mat3::new(
                m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2], m[2][0], m[2][1], m[2][2],
            );
            let ortho = (rot.transpose() * rot - crate::math::Mat3::identity()).norm();
            if ortho > 1e-6 {
                return Err(err(
                    src,
                    &format!("{path}.matrix"),
                    format!("rotation block is not orthonormal (‖RᵀR − I‖ = {ortho:.3e})"),
                ));
            }
            let det = rot.determinant();
            if (det - 1.0).abs() > 1e-6 {
                return Err(err(
                    src,
                    &format!("{path}.matrix"),
                    format!("rotation block has determinant {det:.6}, not +1 (a reflection?)"),
                ));
            }
            // Re-orthonormalise to machine precision through the quaternion.
            let q = quat::from_rotation(&rot);
            Ok(Pose::new(
                quat::to_rotation(q),
                crate::math::Vec3::new(m[0][3], m[1][3], m[2][3]),
            ))
        }
        (None, None, None) => Err(err(
            src,
            path,
            "needs either position + quaternion_xyzw or matrix",
        )),
        _ => Err(err(
            src,
            path,
            "give either position + quaternion_xyzw or matrix, not both or half",
        )),
    }
}

impl Scene {
    /// Parses and validates scene text; `src` names the file in errors.
    pub fn parse(text: &str, src: &str) -> Result<Self> {
        // Nothing in a scene file is flattened, untagged or internally tagged.
        let file: SceneFile = crate::io::parse_json_named(text, src)?;
        let stem = std::path::Path::new(src)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scene".into());
        Self::from_file(file, src, &stem)
    }

    /// Reads and validates a scene file.
    pub fn load(path: &std::path::Path) -> Result<Self> {
        Self::parse(&crate::io::read_text(path)?, &path.display().to_string())
    }

    /// Validates a parsed file.
    pub fn from_file(file: SceneFile, src: &str, default_id: &str) -> Result<Self> {
        if !file::READS_SCHEMA_VERSIONS.contains(&file.schema_version) {
            return Err(err(
                src,
                "schema_version",
                format!(
                    "{} is not supported (this program reads {:?})",
                    file.schema_version,
                    file::READS_SCHEMA_VERSIONS
                ),
            ));
        }
        let size_ok = |v: &[f64; 3]| {
            v.iter()
                .position(|x| !(x.is_finite() && *x > 0.0 && *x <= 10.0))
        };
        if let Some(o) = &file.object
            && let Some(i) = size_ok(&o.size_m)
        {
            return Err(err(
                src,
                &format!("object.size_m[{i}]"),
                format!("{} is not a size in (0, 10] m", o.size_m[i]),
            ));
        }
        if let Some(m) = file.object.as_ref().and_then(|o| o.mass_kg)
            && !(m.is_finite() && m > 0.0 && m <= 1000.0)
        {
            return Err(err(
                src,
                "object.mass_kg",
                format!("{m} is not a mass in (0, 1000] kg"),
            ));
        }
        let mut warnings = Vec::new();
        for (field, what, n, max) in [
            (
                "trajectory",
                "frames",
                file.trajectory.len(),
                crate::limits::MAX_FRAMES,
            ),
            (
                "grasps",
                "grasps",
                file.grasps.len(),
                crate::limits::MAX_GRASPS,
            ),
        ] {
            if n > max {
                return Err(err(
                    src,
                    field,
                    format!("has {n} {what}, more than the limit of {max}"),
                ));
            }
        }
        if file.trajectory.len().saturating_mul(file.grasps.len())
            > crate::limits::MAX_CANDIDATE_WAYPOINTS
        {
            return Err(err(
                src,
                "grasps",
                format!(
                    "{} grasps × {} frames is more than the limit of {} candidate waypoints",
                    file.grasps.len(),
                    file.trajectory.len(),
                    crate::limits::MAX_CANDIDATE_WAYPOINTS
                ),
            ));
        }
        if file.trajectory.len() < 2 {
            return Err(err(
                src,
                "trajectory",
                format!(
                    "has {} frames; at least 2 are needed",
                    file.trajectory.len()
                ),
            ));
        }
        let mut times = Vec::with_capacity(file.trajectory.len());
        let mut object = Vec::with_capacity(file.trajectory.len());
        for (i, f) in file.trajectory.iter().enumerate() {
            let path = format!("trajectory[{i}]");
            if !f.t.is_finite() {
                return Err(err(
                    src,
                    &format!("{path}.t"),
                    format!("{} is not finite", f.t),
                ));
            }
            if let Some(&prev) = times.last()
                && f.t <= prev
            {
                return Err(err(
                    src,
                    &format!("{path}.t"),
                    format!("{} does not increase (previous frame {prev})", f.t),
                ));
            }
            times.push(f.t);
            object.push(pose_from_file(
                &f.pose,
                src,
                &format!("{path}.pose"),
                &mut warnings,
            )?);
        }
        let mut grasps = Vec::with_capacity(file.grasps.len());
        for (i, g) in file.grasps.iter().enumerate() {
            let path = format!("grasps[{i}]");
            if !(0.0..=1.0).contains(&g.confidence) {
                return Err(err(
                    src,
                    &format!("{path}.confidence"),
                    format!("{} is not a confidence in [0, 1]", g.confidence),
                ));
            }
            if let Some(w) = g.width_m
                && (!w.is_finite() || w < 0.0)
            {
                return Err(err(
                    src,
                    &format!("{path}.width_m"),
                    format!("{w} is not a non-negative finite width"),
                ));
            }
            grasps.push(Grasp {
                pose: pose_from_file(&g.pose, src, &format!("{path}.pose"), &mut warnings)?,
                confidence: g.confidence,
                width_m: g.width_m,
                source_id: g.source_id.clone(),
            });
        }
        if !file.table_z.is_finite() {
            return Err(err(
                src,
                "table_z",
                format!("{} is not finite", file.table_z),
            ));
        }
        let target = match &file.task.target {
            Some(t) => {
                for (name, v) in [
                    ("position_m", &t.tolerance.position_m),
                    ("rotation_rad", &t.tolerance.rotation_rad),
                ] {
                    if let Some(i) = v.iter().position(|x| !x.is_finite() || *x < 0.0) {
                        return Err(err(
                            src,
                            &format!("task.target.tolerance.{name}[{i}]"),
                            format!("{} is not a non-negative finite tolerance", v[i]),
                        ));
                    }
                }
                if let Some(r) = &t.region {
                    if let Some(i) = size_ok(&r.size_m) {
                        return Err(err(
                            src,
                            &format!("task.target.region.size_m[{i}]"),
                            format!("{} is not a size in (0, 10] m", r.size_m[i]),
                        ));
                    }
                    pose_from_file(&r.pose, src, "task.target.region.pose", &mut warnings)?;
                }
                Some(pose_from_file(
                    &t.pose,
                    src,
                    "task.target.pose",
                    &mut warnings,
                )?)
            }
            None => None,
        };
        if let Some(o) = &file.robot.tcp_offset {
            pose_from_file(o, src, "robot.tcp_offset", &mut warnings)?;
        }
        let obstacles = obstacles(&file, src, &mut warnings)?;
        let clouds = cloud::clouds(&file, src, &mut warnings)?;
        let id = file.id.clone().unwrap_or_else(|| default_id.to_owned());
        Ok(Self {
            id,
            file,
            times,
            object,
            grasps,
            target,
            obstacles,
            clouds,
            cloud_cache: Default::default(),
            warnings,
        })
    }

    /// Number of frames.
    pub fn frames(&self) -> usize {
        self.object.len()
    }

    /// The scene's robot description: a shipped name or a URDF path (relative paths are taken
    /// relative to `base_dir`), with the scene's tip and TCP offset when given.
    pub fn robot_spec(&self, base_dir: &std::path::Path, src: &str) -> Result<RobotSpec> {
        let r = &self.file.robot;
        let spec: RobotSpec = match (&r.name, &r.urdf) {
            (Some(n), None) => {
                Robot::resolve(n).map_err(|e| err(src, "robot.name", e.to_string()))?
            }
            (None, Some(u)) => {
                let p = base_dir.join(u);
                Robot::resolve(&p.display().to_string())
                    .map_err(|e| err(src, "robot.urdf", e.to_string()))?
            }
            _ => {
                return Err(err(
                    src,
                    "robot",
                    "give exactly one of name (rm75, panda) or urdf (a path)",
                ));
            }
        };
        let tcp = r
            .tcp_offset
            .as_ref()
            .map(|o| pose_from_file(o, src, "robot.tcp_offset", &mut Vec::new()))
            .transpose()?;
        let mut spec = spec.with_tool(r.tip.as_deref(), tcp);
        spec.fixed_joints = r.fixed_joints.clone();
        Ok(spec)
    }

    /// The scene's robot model ([`Self::robot_spec`] with its default tip).
    pub fn robot_model(&self, base_dir: &std::path::Path, src: &str) -> Result<Model> {
        let spec = self.robot_spec(base_dir, src)?;
        spec.build(&TipChoice::Default)
            .map_err(|e| self.robot_err(src, &e))
    }

    /// The scene's robot description, model and collision geometry (meshes found through
    /// `search`).
    pub fn robot(
        &self,
        base_dir: &std::path::Path,
        src: &str,
        search: &MeshSearch,
    ) -> Result<(RobotSpec, Model, GeometryModel)> {
        let spec = self.robot_spec(base_dir, src)?;
        let model = spec
            .build(&TipChoice::Default)
            .map_err(|e| self.robot_err(src, &e))?;
        let geometry = spec
            .geometry(&model, search)
            .map_err(|e| self.robot_err(src, &e))?;
        Ok((spec, model, geometry))
    }

    /// A robot-building error, named after the scene field that chose the robot.
    fn robot_err(&self, src: &str, e: &Error) -> Error {
        let r = &self.file.robot;
        let msg = e.to_string();
        let field = if msg.contains("fixed_joints.") {
            "robot.fixed_joints"
        } else if r.tip.is_some() && msg.contains("tip") {
            "robot.tip"
        } else if r.urdf.is_some() {
            "robot.urdf"
        } else {
            "robot.name"
        };
        err(src, field, msg)
    }
}
