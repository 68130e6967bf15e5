//! Neutral CSV `t_s,<joint_1>,…,<joint_n>` (SI units) with a JSON sidecar: joint names, units,
//! sample period (when uniform), and provenance.

use super::JointTrajectory;
use physv2a_core::Result;

/// The CSV text and the sidecar JSON.
pub fn write_csv(
    traj: &JointTrajectory<'_>,
    provenance: &serde_json::Value,
) -> Result<(String, serde_json::Value)> {
    traj.check("csv")?;
    let mut s = String::from("t_s");
    for n in traj.joint_names {
        s.push(',');
        s.push_str(n);
    }
    s.push('\n');
    let t0 = traj.times[0];
    for (t, q) in traj.times.iter().zip(traj.positions) {
        s.push_str(&format!("{:?}", t - t0));
        for v in q {
            s.push_str(&format!(",{v:?}"));
        }
        s.push('\n');
    }
    let dts: Vec<f64> = traj.times.windows(2).map(|w| w[1] - w[0]).collect();
    let mean = dts.iter().sum::<f64>() / dts.len() as f64;
    let uniform = dts.iter().all(|d| (d - mean).abs() < 1e-9);
    let units: Vec<&str> = traj
        .prismatic
        .iter()
        .map(|p| if *p { "m" } else { "rad" })
        .collect();
    let sidecar = serde_json::json!({
        "format": "physv2a joint trajectory CSV",
        "columns": std::iter::once("t_s".to_owned()).chain(traj.joint_names.iter().cloned()).collect::<Vec<_>>(),
        "joint_names": traj.joint_names,
        "units": { "t_s": "s", "joints": units },
        "period_s": if uniform { serde_json::json!(mean) } else { serde_json::Value::Null },
        "waypoints": traj.positions.len(),
        "provenance": provenance,
    });
    Ok((s, sidecar))
}
