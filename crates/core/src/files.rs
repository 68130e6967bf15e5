//! Geometry files, read by someone else: the core holds no file-format crate. A program installs
//! one reader at start ([`install`]; the interop crate's `formats::install()` reads STL, OBJ and
//! COLLADA meshes through mesh-loader, and PLY and `.npy` point clouds), and the core asks it for
//! a mesh's parts or a cloud's points whenever a URDF, a scene obstacle or a scene's point cloud
//! names a file. Without a reader, a referenced file is an error naming it (primitives, the
//! shipped robots and the synthetic scenes need none).
//!
//! The core still finds the file (ROS-style `package://` resolution, the robot collision geometry's
//! mesh search) and bounds its size ([`crate::limits::MAX_FILE_BYTES`]) before the reader opens
//! it; what comes back is checked here for finite numbers and indices in range.

use std::path::Path;
use std::sync::OnceLock;

/// One part of a mesh file (a mesh-loader `Mesh`): vertices in the file's units, per-vertex
/// normals and colours when the file has them (empty otherwise), and triangles.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshPart {
    /// Vertices.
    pub vertices: Vec<[f32; 3]>,
    /// Per-vertex normals (empty, or one per vertex).
    pub normals: Vec<[f32; 3]>,
    /// Per-vertex colours, RGBA in [0, 1] (empty, or one per vertex).
    pub colors: Vec<[f32; 4]>,
    /// Triangles (vertex indices).
    pub faces: Vec<[u32; 3]>,
}

/// What a reader of geometry files provides. Errors are the reason in words; the caller adds
/// the file and the field that named it.
pub trait GeometryFiles: Send + Sync {
    /// Every part of the mesh at `path` (STL, OBJ, COLLADA, ... as the reader supports).
    fn mesh(&self, path: &Path) -> Result<Vec<MeshPart>, String>;
    /// The points (x, y, z, in the file's frame and units) of the point cloud at `path`.
    fn cloud(&self, path: &Path) -> Result<Vec<[f64; 3]>, String>;
}

static READER: OnceLock<Box<dyn GeometryFiles>> = OnceLock::new();

/// Installs the process's reader of geometry files. The first call wins; returns whether this
/// one did.
pub fn install(reader: Box<dyn GeometryFiles>) -> bool {
    READER.set(reader).is_ok()
}

/// Whether a reader is installed.
pub fn installed() -> bool {
    READER.get().is_some()
}

const NONE: &str = "no reader of geometry files is installed in this program \
                    (the interop crate's formats::install)";

fn reader() -> Result<&'static dyn GeometryFiles, String> {
    READER
        .get()
        .map(|r| r.as_ref())
        .ok_or_else(|| NONE.to_owned())
}

/// A file's size, refused beyond [`crate::limits::MAX_FILE_BYTES`].
fn bounded(path: &Path) -> Result<(), String> {
    let len = std::fs::metadata(path).map_err(|e| e.to_string())?.len();
    if len > crate::limits::MAX_FILE_BYTES {
        return Err(format!(
            "{len} bytes, more than the {} accepted",
            crate::limits::MAX_FILE_BYTES
        ));
    }
    Ok(())
}

/// The mesh at `path` through the installed reader: parts whose vertices are finite and whose
/// faces index their own vertices.
pub(crate) fn mesh(path: &Path) -> Result<Vec<MeshPart>, String> {
    bounded(path)?;
    let parts = reader()?.mesh(path)?;
    for p in &parts {
        if p.vertices.iter().flatten().any(|x| !x.is_finite()) {
            return Err("a vertex is not finite".into());
        }
        if p.faces
            .iter()
            .flatten()
            .any(|&i| i as usize >= p.vertices.len())
        {
            return Err("a face is past the vertices".into());
        }
    }
    Ok(parts)
}

/// The point cloud at `path` through the installed reader, at most
/// [`crate::limits::MAX_CLOUD_POINTS`] points, every coordinate finite (the first bad point is
/// named by its index).
pub(crate) fn cloud(path: &Path) -> Result<Vec<[f64; 3]>, String> {
    bounded(path)?;
    let pts = reader()?.cloud(path)?;
    if pts.len() > crate::limits::MAX_CLOUD_POINTS {
        return Err(format!(
            "{} points, more than the {} accepted",
            pts.len(),
            crate::limits::MAX_CLOUD_POINTS
        ));
    }
    if let Some(i) = pts.iter().position(|p| !p.iter().all(|x| x.is_finite())) {
        return Err(format!("point {i} is not finite: {:?}", pts[i]));
    }
    Ok(pts)
}
