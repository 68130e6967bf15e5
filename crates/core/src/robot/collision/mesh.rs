//! Collision meshes: `package://`, `file://` and relative paths resolved like ROS does, files
//! read by the installed reader of geometry files ([`crate::files`]), reduced to the convex hull of the scaled vertices
//! (parry's quickhull).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use parry3d_f64::shape::ConvexPolyhedron;

use crate::files::MeshPart;

/// Where meshes are looked for: an argument of building a robot's geometry
/// ([`super::GeometryModel::from_urdf`]). The CLI builds it from `--package-path`,
/// `--skip-missing-meshes` and `ROS_PACKAGE_PATH` ([`MeshSearch::from_env`]).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct MeshSearch {
    /// Directories holding ROS packages (`package://pkg/x` → `dir/pkg/x`), searched in order.
    pub package_paths: Vec<PathBuf>,
    /// Skip (with a warning) a link whose mesh is missing instead of failing.
    pub skip_missing: bool,
}

impl MeshSearch {
    /// The directories of `ROS_PACKAGE_PATH` (none when it is unset), failing on a missing mesh.
    pub fn from_env() -> Self {
        Self {
            package_paths: std::env::var_os("ROS_PACKAGE_PATH")
                .map(|v| std::env::split_paths(&v).collect())
                .unwrap_or_default(),
            skip_missing: false,
        }
    }
}

/// The files a URDF mesh `filename` may name, in the order they are tried. `urdf_dir` is the
/// folder of the URDF file (`None` for text with no file, e.g. a shipped robot).
pub fn candidates(filename: &str, urdf_dir: Option<&Path>, search: &MeshSearch) -> Vec<PathBuf> {
    let mut out = Vec::new();
    if let Some(rest) = filename.strip_prefix("package://") {
        let (pkg, rel) = rest.split_once('/').unwrap_or((rest, ""));
        for dir in &search.package_paths {
            out.push(dir.join(pkg).join(rel));
        }
        if let Some(d) = urdf_dir {
            // The URDF inside its own package (`pkg/urdf/robot.urdf`): an ancestor named `pkg`.
            for a in d.ancestors() {
                if a.file_name().is_some_and(|n| n == pkg) {
                    out.push(a.join(rel));
                }
            }
            // Packages beside the URDF, and the path relative to the URDF's folder.
            out.push(d.join(pkg).join(rel));
            out.push(d.join(rel));
        }
    } else if let Some(abs) = filename.strip_prefix("file://") {
        out.push(PathBuf::from(abs));
    } else {
        let p = Path::new(filename);
        if p.is_absolute() {
            out.push(p.to_path_buf());
        } else if let Some(d) = urdf_dir {
            out.push(d.join(p));
        } else {
            out.push(p.to_path_buf());
        }
    }
    out
}

/// Why a mesh could not be used.
#[derive(Debug)]
pub enum MeshError {
    /// No candidate file exists (the paths tried).
    Missing(Vec<PathBuf>),
    /// The file exists but could not be read or parsed.
    Unreadable(PathBuf, String),
    /// The file has no usable vertices or they span no volume.
    Degenerate(PathBuf, String),
}

/// Finds (the first existing of [`candidates`]) and reads a mesh file through the installed
/// reader ([`crate::files`]), at most [`crate::limits::MAX_FILE_BYTES`].
pub(crate) fn read_mesh(
    filename: &str,
    urdf_dir: Option<&Path>,
    search: &MeshSearch,
) -> Result<(PathBuf, Vec<MeshPart>), MeshError> {
    let tried = candidates(filename, urdf_dir, search);
    let Some(path) = tried.iter().find(|p| p.is_file()).cloned() else {
        return Err(MeshError::Missing(tried));
    };
    let parts = crate::files::mesh(&path).map_err(|e| MeshError::Unreadable(path.clone(), e))?;
    Ok((path, parts))
}

/// Appends `m`'s vertices, scaled, to `pts`; a non-finite one is an error.
fn push_scaled(
    pts: &mut Vec<parry3d_f64::math::Vector>,
    m: &MeshPart,
    scale: [f64; 3],
) -> Result<(), String> {
    for v in &m.vertices {
        let p = [
            f64::from(v[0]) * scale[0],
            f64::from(v[1]) * scale[1],
            f64::from(v[2]) * scale[2],
        ];
        if !p.iter().all(|x| x.is_finite()) {
            return Err("a vertex is not finite".into());
        }
        pts.push(parry3d_f64::math::Vector::new(p[0], p[1], p[2]));
    }
    Ok(())
}

/// A mesh's scaled vertices and its triangles (vertex indices).
pub type TriangleSoup = (Vec<parry3d_f64::math::Vector>, Vec<[u32; 3]>);

/// Loads a mesh file and scales its vertices: every triangle of every part, for a convex
/// decomposition.
pub fn load_triangles(
    filename: &str,
    urdf_dir: Option<&Path>,
    search: &MeshSearch,
    scale: [f64; 3],
) -> Result<(PathBuf, TriangleSoup), MeshError> {
    let (path, parts) = read_mesh(filename, urdf_dir, search)?;
    let mut pts = Vec::new();
    let mut tris = Vec::new();
    for m in &parts {
        let base = pts.len() as u32;
        if let Err(why) = push_scaled(&mut pts, m, scale) {
            return Err(MeshError::Degenerate(path, why));
        }
        for f in &m.faces {
            if f.iter().any(|&i| i as usize >= m.vertices.len()) {
                return Err(MeshError::Degenerate(
                    path,
                    "a face is past the vertices".into(),
                ));
            }
            tris.push([base + f[0], base + f[1], base + f[2]]);
        }
    }
    if tris.is_empty() {
        return Err(MeshError::Degenerate(path, "no triangles".into()));
    }
    Ok((path, (pts, tris)))
}

/// The convex parts of a (possibly concave) triangle mesh: parry's VHACD with its default
/// parameters (concavity 0.01, voxel resolution 64) and at most `max_parts` parts.
pub fn convex_parts(
    pts: &[parry3d_f64::math::Vector],
    tris: &[[u32; 3]],
    max_parts: u32,
) -> Vec<Arc<ConvexPolyhedron>> {
    use parry3d_f64::transformation::vhacd::{VHACD, VHACDParameters};
    let params = VHACDParameters {
        max_convex_hulls: max_parts,
        ..VHACDParameters::default()
    };
    VHACD::decompose(&params, pts, tris, false)
        .compute_convex_hulls(4)
        .iter()
        .filter_map(|(h, _)| ConvexPolyhedron::from_convex_hull(h).map(Arc::new))
        .collect()
}

/// Loads a mesh file, scales its vertices and takes their convex hull.
pub fn load_hull(
    filename: &str,
    urdf_dir: Option<&Path>,
    search: &MeshSearch,
    scale: [f64; 3],
) -> Result<(PathBuf, Arc<ConvexPolyhedron>), MeshError> {
    let (path, parts) = read_mesh(filename, urdf_dir, search)?;
    let mut pts = Vec::new();
    for m in &parts {
        if let Err(why) = push_scaled(&mut pts, m, scale) {
            return Err(MeshError::Degenerate(path, why));
        }
    }
    if pts.len() < 4 {
        return Err(MeshError::Degenerate(
            path,
            format!(
                "{} vertices (a convex hull needs 4 not in a plane)",
                pts.len()
            ),
        ));
    }
    match ConvexPolyhedron::from_convex_hull(&pts) {
        Some(h) => Ok((path, Arc::new(h))),
        None => Err(MeshError::Degenerate(
            path,
            "the vertices span no volume (flat or coincident)".into(),
        )),
    }
}

impl MeshError {
    /// The reason in words, for `filename` as the description gives it: the paths tried, or
    /// what was wrong with the file found.
    pub fn describe(&self, filename: &str) -> String {
        match self {
            Self::Missing(tried) => format!(
                "mesh \"{filename}\" not found (tried {})",
                tried
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            Self::Unreadable(p, e) => format!("mesh \"{}\" could not be read: {e}", p.display()),
            Self::Degenerate(p, e) => format!("mesh \"{}\" is unusable: {e}", p.display()),
        }
    }
}
