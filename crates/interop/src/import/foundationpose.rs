//! FoundationPose / BundleSDF `ob_in_cam/<id>.txt`: one 4 × 4 `T_cam_obj` per frame (16
//! whitespace-separated numbers), frames ordered by file name; times from the frame rate.

use super::{bad, pose_from_text};
use physv2a_core::Result;
use physv2a_core::math::Pose;

/// Reads every `*.txt` in `dir` (sorted by name) as `camera_from_object`; returns
/// `(names, poses)`.
pub fn load_ob_in_cam(dir: &std::path::Path) -> Result<(Vec<String>, Vec<Pose>)> {
    let src = dir.display().to_string();
    let rd = std::fs::read_dir(dir).map_err(|source| physv2a_core::Error::Io {
        action: "reading",
        path: dir.to_path_buf(),
        source,
    })?;
    let mut files: Vec<std::path::PathBuf> = rd
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "txt"))
        .collect();
    files.sort();
    if files.len() < 2 {
        return Err(bad(
            &src,
            "ob_in_cam",
            format!(
                "has {} pose files; at least 2 frames are needed",
                files.len()
            ),
        ));
    }
    let mut names = Vec::with_capacity(files.len());
    let mut poses = Vec::with_capacity(files.len());
    for f in &files {
        let fs = f.display().to_string();
        let text = physv2a_core::io::read_text(f)?;
        poses.push(pose_from_text(&text, &fs)?);
        names.push(
            f.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default(),
        );
    }
    Ok((names, poses))
}
