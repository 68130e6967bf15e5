//! GraspGen `isaac_grasp` YAML: `grasps.<name> {confidence, position [x,y,z], orientation {w,
//! xyz [x,y,z]}}`, the gripper **base** pose (+z approach, +x closing); the TCP is `depth`
//! further along z (from the gripper config; franka_panda 0.10527314). Optional keys
//! (`cspace_position`, …) are accepted and ignored.

use super::{SourceGrasp, bad, canonical_from_base_x_closing};
use physv2a_core::Result;
use physv2a_core::math::{Pose, quat};

/// Reads the grasps in file order, converted to canonical TCP poses in the file's frame.
pub fn load_graspgen_yaml(path: &std::path::Path, depth_m: f64) -> Result<Vec<SourceGrasp>> {
    let src = path.display().to_string();
    let text = physv2a_core::io::read_text(path)?;
    let docs = super::yaml::load(&text, &src)?;
    let d = docs
        .first()
        .ok_or_else(|| bad(&src, "(document)", "is empty"))?;
    if let Some(f) = d["format"].as_str()
        && f != "isaac_grasp"
    {
        return Err(bad(&src, "format", format!("\"{f}\" is not isaac_grasp")));
    }
    let grasps = d["grasps"]
        .as_hash()
        .ok_or_else(|| bad(&src, "grasps", "is missing or not a mapping"))?;
    let num = |y: &yaml_rust2::Yaml| y.as_f64().or_else(|| y.as_i64().map(|i| i as f64));
    let mut out = Vec::with_capacity(grasps.len());
    for (k, g) in grasps {
        let name = k
            .as_str()
            .map(str::to_owned)
            .unwrap_or_else(|| format!("{k:?}"));
        let entry = |f: &str| format!("grasps.{name}.{f}");
        let conf = num(&g["confidence"])
            .filter(|c| c.is_finite())
            .ok_or_else(|| {
                bad(
                    &src,
                    entry("confidence"),
                    "is missing or not a finite number",
                )
            })?;
        let list = |y: &yaml_rust2::Yaml, f: &str| -> Result<[f64; 3]> {
            let v: Option<Vec<f64>> = y.as_vec().map(|v| v.iter().filter_map(num).collect());
            match v {
                Some(v) if v.len() == 3 && v.iter().all(|x| x.is_finite()) => {
                    Ok([v[0], v[1], v[2]])
                }
                _ => Err(bad(&src, entry(f), "needs 3 finite numbers")),
            }
        };
        let p = list(&g["position"], "position")?;
        let xyz = list(&g["orientation"]["xyz"], "orientation.xyz")?;
        let w = num(&g["orientation"]["w"])
            .filter(|w| w.is_finite())
            .ok_or_else(|| bad(&src, entry("orientation.w"), "is missing or not finite"))?;
        let q = [xyz[0], xyz[1], xyz[2], w];
        let n = quat::norm(q);
        if (n - 1.0).abs() > 1e-3 {
            return Err(bad(
                &src,
                entry("orientation"),
                format!("quaternion (w {w}, xyz {xyz:?}) has norm {n:.6}, not 1"),
            ));
        }
        let base = Pose::from_pos_quat(p, q);
        out.push(SourceGrasp {
            pose: canonical_from_base_x_closing(&base, depth_m),
            confidence: conf,
            width_m: None,
            source_id: format!("graspgen:{name}"),
        });
    }
    Ok(out)
}
