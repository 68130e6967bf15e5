//! Camera-to-base transform files: 16 whitespace-separated numbers (a row-major 4 × 4, as
//! `np.savetxt` writes), or JSON / YAML `{translation: [x, y, z], rotation_xyzw: [x, y, z, w],
//! parent: base, child: camera}` giving `base_from_camera`.

use super::{bad, pose_from_text};
use physv2a_core::Result;
use physv2a_core::math::{Pose, quat};

/// Reads `base_from_camera`.
pub fn load_extrinsics(path: &std::path::Path) -> Result<Pose> {
    let src = path.display().to_string();
    let text = physv2a_core::io::read_text(path)?;
    let trimmed = text.trim_start();
    if trimmed.starts_with('{') || trimmed.contains("translation") {
        let docs = super::yaml::load(&text, &src)?;
        let d = docs
            .first()
            .ok_or_else(|| bad(&src, "(document)", "is empty"))?;
        let num = |y: &yaml_rust2::Yaml| y.as_f64().or_else(|| y.as_i64().map(|i| i as f64));
        let list = |key: &str, n: usize| -> Result<Vec<f64>> {
            let v = d[key]
                .as_vec()
                .ok_or_else(|| bad(&src, key, "is missing or not a list"))?;
            let out: Option<Vec<f64>> = v.iter().map(num).collect();
            let out = out.ok_or_else(|| bad(&src, key, "holds a non-number"))?;
            if out.len() != n || out.iter().any(|x| !x.is_finite()) {
                return Err(bad(
                    &src,
                    key,
                    format!("needs {n} finite numbers, got {out:?}"),
                ));
            }
            Ok(out)
        };
        let t = list("translation", 3)?;
        let q = list("rotation_xyzw", 4)?;
        let q = [q[0], q[1], q[2], q[3]];
        let n = quat::norm(q);
        if (n - 1.0).abs() > 1e-3 {
            return Err(bad(
                &src,
                "rotation_xyzw",
                format!("{q:?} has norm {n:.6}, not 1"),
            ));
        }
        return Ok(Pose::from_pos_quat([t[0], t[1], t[2]], q));
    }
    pose_from_text(&text, &src)
}
