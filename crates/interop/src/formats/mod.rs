//! The reader of geometry files the core asks for ([`physv2a_core::files`]): meshes (STL, OBJ,
//! COLLADA through mesh-loader) and point clouds (PLY, ASCII and binary, through ply-rs-bw;
//! NumPy `.npy` N × 3 through npyz). A program calls [`install`] once at start.

mod cloud;

use std::path::Path;

use physv2a_core::files::{GeometryFiles, MeshPart};

pub use cloud::{read_npy_points, read_ply_points};

/// This crate's reader of geometry files.
#[derive(Clone, Copy, Debug, Default)]
pub struct Formats;

impl GeometryFiles for Formats {
    fn mesh(&self, path: &Path) -> Result<Vec<MeshPart>, String> {
        let scene = mesh_loader::Loader::default()
            .load(path)
            .map_err(|e| e.to_string())?;
        Ok(scene
            .meshes
            .into_iter()
            .map(|m| {
                let [colors, ..] = m.colors;
                MeshPart {
                    vertices: m.vertices,
                    normals: m.normals,
                    colors,
                    faces: m.faces,
                }
            })
            .collect())
    }

    fn cloud(&self, path: &Path) -> Result<Vec<[f64; 3]>, String> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("ply") => read_ply_points(path),
            Some("npy") => read_npy_points(path),
            _ => Err("is not a point cloud this build reads (.ply or .npy)".into()),
        }
    }
}

/// Installs [`Formats`] as the process's reader of geometry files (a second call does nothing).
pub fn install() {
    physv2a_core::files::install(Box::new(Formats));
}
