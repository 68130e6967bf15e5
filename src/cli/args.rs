//! Parsing helpers for command-line values (comma-separated numbers, poses).

use super::common::bad;
use physv2a_core::math::{Pose, quat};

/// Parses `a,b,c` into finite numbers; `field` names the flag in errors.
pub(crate) fn parse_list(field: &str, s: &str) -> anyhow::Result<Vec<f64>> {
    let s = s.trim();
    if s.is_empty() {
        return Err(bad(format!("{field}: no values given")));
    }
    s.split(',')
        .enumerate()
        .map(|(i, t)| {
            let t = t.trim();
            let v: f64 = t
                .parse()
                .map_err(|_| bad(format!("{field}[{i}]: \"{t}\" is not a number")))?;
            if !v.is_finite() {
                return Err(bad(format!("{field}[{i}]: \"{t}\" is not finite")));
            }
            Ok(v)
        })
        .collect()
}

/// Parses a list of exactly `n` values.
pub(crate) fn parse_n(field: &str, s: &str, n: usize, what: &str) -> anyhow::Result<Vec<f64>> {
    let v = parse_list(field, s)?;
    if v.len() != n {
        return Err(bad(format!(
            "{field}: expected {n} values ({what}), got {}",
            v.len()
        )));
    }
    Ok(v)
}

/// Parses `x,y,z,qx,qy,qz,qw`. A quaternion within 1e-3 of unit length is normalised (with a
/// warning on stderr beyond 1e-6); beyond that it is rejected.
pub(crate) fn parse_pose(field: &str, s: &str) -> anyhow::Result<Pose> {
    let v = parse_n(field, s, 7, "x,y,z,qx,qy,qz,qw")?;
    let q = [v[3], v[4], v[5], v[6]];
    let n = quat::norm(q);
    if (n - 1.0).abs() > 1e-3 {
        return Err(bad(format!(
            "{field}: quaternion [{}, {}, {}, {}] has norm {n:.6}, not 1 (tolerance 1e-3); is it wxyz or unnormalised?",
            q[0], q[1], q[2], q[3]
        )));
    }
    // Seven printed digits (0.7071068) are a unit quaternion to 1e-7: normalised silently.
    if (n - 1.0).abs() > 1e-6 {
        eprintln!("warning: {field}: quaternion norm {n:.6} normalised to 1");
    }
    Ok(Pose::from_pos_quat([v[0], v[1], v[2]], q))
}
