//! The scene's depth point clouds (schema 3): read through the installed reader of geometry
//! files ([`crate::files`]), placed by their `frame`, cropped, and checked against the voxel
//! grid's limits. Filtering (the object's, the robot's and the table's points) and voxelising
//! need the robot and the settings, and happen per run (README "Point clouds").

use std::sync::Arc;

use super::file::{CropFile, ObstacleFile, PointCloudFile, PoseFile, SceneFile};
use crate::math::{Pose, Vec3};
use crate::{Error, Result};

/// A cloud's voxel size when the file gives none (m).
pub const DEFAULT_VOXEL_M: f64 = 0.01;

/// One point cloud of the scene, read and cropped.
#[derive(Clone, Debug)]
pub struct Cloud {
    /// Obstacle id.
    pub id: String,
    /// The file's path as the scene gives it.
    pub path: String,
    /// The file it resolved to.
    pub resolved: String,
    /// `base_from_cloud`.
    pub frame: Pose,
    /// Voxel size (m).
    pub voxel_m: f64,
    /// Remove the object's points.
    pub exclude_object: bool,
    /// Points in the file.
    pub read: usize,
    /// The points kept by the crop, in the cloud's frame.
    pub points: Arc<Vec<Vec3>>,
}

/// The obstacles a run last built from a scene's clouds (the planner fills it), with what they
/// were built for (an opaque key of bits), shared by the scene's clones.
#[derive(Clone, Debug, Default)]
pub struct CloudCache(pub(crate) Arc<std::sync::Mutex<Option<CachedClouds>>>);

/// A key and the obstacles built for it.
pub(crate) type CachedClouds = (Vec<u64>, Arc<Vec<crate::robot::collision::Obstacle>>);

/// The fields of one cloud, from either place a scene gives them.
struct Fields<'a> {
    id: &'a str,
    path: Option<&'a str>,
    frame: &'a PoseFile,
    voxel_m: Option<f64>,
    crop: Option<&'a CropFile>,
    exclude_object: Option<bool>,
}

fn err(src: &str, path: &str, msg: impl Into<String>) -> Error {
    Error::invalid(src, path, msg)
}

/// Reads and checks one cloud; `at` is its JSON path (`obstacles[3]`, `point_cloud`).
fn read(
    c: &Fields<'_>,
    at: &str,
    base: Option<&std::path::Path>,
    src: &str,
    warnings: &mut Vec<String>,
) -> Result<Cloud> {
    let f = |field: &str| format!("{at}.{field}");
    let frame = super::pose_from_file(c.frame, src, &f("frame"), warnings)?;
    let voxel_m = c.voxel_m.unwrap_or(DEFAULT_VOXEL_M);
    if !(voxel_m.is_finite() && voxel_m > 0.0 && voxel_m <= 1.0) {
        return Err(err(
            src,
            &f("voxel_m"),
            format!("{voxel_m} is not a voxel size in (0, 1] m"),
        ));
    }
    let crop = match c.crop {
        Some(b) => {
            for k in 0..3 {
                let (lo, hi) = (b.min_m[k], b.max_m[k]);
                if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                    return Err(err(
                        src,
                        &f(&format!("crop.min_m[{k}]")),
                        format!("[{lo}, {hi}] is not a finite interval with min < max"),
                    ));
                }
            }
            Some(*b)
        }
        None => None,
    };
    let path = c
        .path
        .ok_or_else(|| err(src, &f("path"), "is required for a point cloud"))?;
    let resolved = match base {
        Some(d) if !std::path::Path::new(path).is_absolute() => d.join(path),
        _ => std::path::PathBuf::from(path),
    };
    let id = c.id;
    if !resolved.is_file() {
        return Err(err(
            src,
            &f("path"),
            format!(
                "point cloud \"{id}\": file {} not found",
                resolved.display()
            ),
        ));
    }
    let raw = crate::files::cloud(&resolved).map_err(|e| {
        err(
            src,
            &f("path"),
            format!(
                "point cloud \"{id}\": {} could not be read: {e}",
                resolved.display()
            ),
        )
    })?;
    let read = raw.len();
    let inside =
        |p: &Vec3| crop.is_none_or(|b| (0..3).all(|k| p[k] >= b.min_m[k] && p[k] <= b.max_m[k]));
    let points: Vec<Vec3> = raw
        .into_iter()
        .map(|p| Vec3::new(p[0], p[1], p[2]))
        .filter(|p| inside(&frame.transform_point(p)))
        .collect();
    if points.is_empty() {
        warnings.push(format!(
            "{src}: {at}: point cloud \"{id}\" has no point{} (it is no obstacle)",
            if crop.is_some() && read > 0 {
                " inside its crop"
            } else {
                ""
            }
        ));
    }
    // The grid's extent along each axis of the cloud frame, in voxels.
    let (mut lo, mut hi) = (Vec3::repeat(f64::INFINITY), Vec3::repeat(f64::NEG_INFINITY));
    for p in &points {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    for k in 0..3 {
        let cells = ((hi[k] - lo[k]) / voxel_m).ceil();
        if !points.is_empty() && cells > crate::limits::MAX_VOXELS_PER_AXIS {
            return Err(err(
                src,
                &f("voxel_m"),
                format!(
                    "point cloud \"{id}\": {voxel_m} m is too small for its extent of {:.3} m \
                     ({cells} voxels along axis {k}, more than the {} accepted)",
                    hi[k] - lo[k],
                    crate::limits::MAX_VOXELS_PER_AXIS
                ),
            ));
        }
    }
    let cells = crate::robot::collision::voxels::occupied(points.iter().copied(), voxel_m).len();
    if cells > crate::limits::MAX_CLOUD_VOXELS {
        return Err(err(
            src,
            &f("voxel_m"),
            format!(
                "point cloud \"{id}\": {cells} occupied voxels of {voxel_m} m, more than the {} \
                 accepted (a larger voxel or a crop)",
                crate::limits::MAX_CLOUD_VOXELS
            ),
        ));
    }
    Ok(Cloud {
        id: id.to_owned(),
        path: path.to_owned(),
        resolved: std::fs::canonicalize(&resolved)
            .unwrap_or(resolved)
            .display()
            .to_string(),
        frame,
        voxel_m,
        exclude_object: c.exclude_object.unwrap_or(true),
        read,
        points: Arc::new(points),
    })
}

/// The scene's clouds: its `point_cloud` (id `point_cloud` unless given) and every obstacle of
/// shape `point_cloud`, in that order. Paths resolve against the scene file's folder (`src`
/// when it is a file, else the working directory).
pub(crate) fn clouds(
    file: &SceneFile,
    src: &str,
    warnings: &mut Vec<String>,
) -> Result<Vec<Cloud>> {
    let base = {
        let p = std::path::Path::new(src);
        p.is_file()
            .then(|| p.parent().map(std::path::Path::to_path_buf))
            .flatten()
    };
    let mut out = Vec::new();
    if let Some(c) = &file.point_cloud {
        if file.schema_version < 3 {
            return Err(err(
                src,
                "point_cloud",
                format!(
                    "needs schema_version 3 (the file says {})",
                    file.schema_version
                ),
            ));
        }
        let id = c.id.as_deref().unwrap_or("point_cloud");
        if id.trim().is_empty() {
            return Err(err(src, "point_cloud.id", "is empty"));
        }
        if file.obstacles.iter().any(|o| o.id == id) {
            return Err(err(
                src,
                "point_cloud.id",
                format!("\"{id}\" is also an obstacle's id"),
            ));
        }
        out.push(read(
            &fields(c, id),
            "point_cloud",
            base.as_deref(),
            src,
            warnings,
        )?);
    }
    for (i, o) in file.obstacles.iter().enumerate() {
        if o.shape == "point_cloud" {
            let at = format!("obstacles[{i}]");
            out.push(read(
                &obstacle_fields(o),
                &at,
                base.as_deref(),
                src,
                warnings,
            )?);
        }
    }
    Ok(out)
}

fn fields<'a>(c: &'a PointCloudFile, id: &'a str) -> Fields<'a> {
    Fields {
        id,
        path: Some(&c.path),
        frame: &c.frame,
        voxel_m: c.voxel_m,
        crop: c.crop.as_ref(),
        exclude_object: c.exclude_object,
    }
}

fn obstacle_fields(o: &ObstacleFile) -> Fields<'_> {
    Fields {
        id: &o.id,
        path: o.path.as_deref(),
        frame: &o.pose,
        voxel_m: o.voxel_m,
        crop: o.crop.as_ref(),
        exclude_object: o.exclude_object,
    }
}
