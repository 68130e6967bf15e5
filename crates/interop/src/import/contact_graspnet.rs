//! Contact-GraspNet `predictions_<stem>.npz`: `pred_grasps_cam` and `scores`, each a 0-d object
//! array holding a pickled dict `{segment_id: float32 array}`. The unsegmented case (key `-1`,
//! a Python int) is read natively; segmented files (numpy-scalar keys) must first be flattened
//! to one entry (writer: NVlabs/contact_graspnet `contact_graspnet/inference.py`). Poses are
//! the panda_hand base in the OpenCV camera frame: +z approach, +x closing; the fingertip
//! baseline (the TCP) is 0.1034 m along +z (`build_6d_grasp`, `contact_graspnet.py`).

use std::io::Read as _;

use serde_pickle::{HashableValue, Value};

use super::{SourceGrasp, bad, canonical_from_base_x_closing, pose_from_rows};
use physv2a_core::Result;

/// Depth from the panda_hand base to the fingertip baseline (m).
pub const CGN_TCP_DEPTH_M: f64 = 0.1034;

/// An ndarray state tuple `(1, shape, dtype, fortran, bytes)` holding float32 data.
fn state_array(items: &[Value]) -> Option<(Vec<usize>, Vec<f64>)> {
    let [_, Value::Tuple(shape), _, _, Value::Bytes(raw)] = items else {
        return None;
    };
    let shape: Vec<usize> = shape
        .iter()
        .map(|s| {
            if let Value::I64(n) = s {
                usize::try_from(*n).ok()
            } else {
                None
            }
        })
        .collect::<Option<_>>()?;
    let count: usize = shape.iter().product();
    (raw.len() == count * 4).then(|| {
        let data = raw
            .chunks_exact(4)
            .map(|c| f64::from(f32::from_le_bytes([c[0], c[1], c[2], c[3]])))
            .collect();
        (shape, data)
    })
}

/// The float32 payload and shape of the first pickled ndarray inside `v`.
fn array_of(v: &Value) -> Option<(Vec<usize>, Vec<f64>)> {
    match v {
        Value::Tuple(items) | Value::List(items) => {
            state_array(items).or_else(|| items.iter().find_map(array_of))
        }
        Value::Dict(d) => d.values().find_map(array_of),
        _ => None,
    }
}

/// Finds the dict with the segment keys inside the pickled object array.
fn segment_dict(v: &Value) -> Option<&std::collections::BTreeMap<HashableValue, Value>> {
    match v {
        Value::Dict(d)
            if d.keys()
                .any(|k| matches!(k, HashableValue::I64(_) | HashableValue::None)) =>
        {
            Some(d)
        }
        Value::Tuple(items) | Value::List(items) => items.iter().find_map(segment_dict),
        Value::Dict(d) => d.values().find_map(segment_dict),
        _ => None,
    }
}

fn read_member(
    archive: &mut zip::ZipArchive<std::io::Cursor<Vec<u8>>>,
    name: &str,
    src: &str,
) -> Result<Value> {
    let mut f = archive
        .by_name(name)
        .map_err(|e| bad(src, name, format!("missing: {e}")))?;
    let mut bytes = Vec::new();
    f.read_to_end(&mut bytes)
        .map_err(|e| bad(src, name, e.to_string()))?;
    // npy header: magic, version, header length, header; the body is a pickle for object arrays.
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err(bad(src, name, "is not an .npy member"));
    }
    let (hlen, off) = if bytes[6] == 1 {
        (usize::from(u16::from_le_bytes([bytes[8], bytes[9]])), 10)
    } else {
        (
            u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
            12,
        )
    };
    let header = String::from_utf8_lossy(&bytes[off..off + hlen]);
    if !header.contains("'|O'") {
        return Err(bad(
            src,
            name,
            format!("expected a pickled object array, header {header}"),
        ));
    }
    let body = &bytes[off + hlen..];
    serde_pickle::value_from_slice(
        body,
        serde_pickle::DeOptions::new().replace_unresolved_globals(),
    )
    .map_err(|e| bad(src, name, format!("cannot unpickle: {e}")))
}

/// Reads the unsegmented (`-1`) grasps as canonical TCP poses in the camera frame.
pub fn load_contact_graspnet_npz(path: &std::path::Path) -> Result<Vec<SourceGrasp>> {
    let src = path.display().to_string();
    let bytes = physv2a_core::io::read_bytes(path)?;
    let mut archive = zip::ZipArchive::new(std::io::Cursor::new(bytes))
        .map_err(|e| bad(&src, "(zip)", e.to_string()))?;
    let grasps_v = read_member(&mut archive, "pred_grasps_cam.npy", &src)?;
    let scores_v = read_member(&mut archive, "scores.npy", &src)?;
    let gd = segment_dict(&grasps_v)
        .ok_or_else(|| bad(&src, "pred_grasps_cam", "no {segment: array} dict inside"))?;
    let sd = segment_dict(&scores_v)
        .ok_or_else(|| bad(&src, "scores", "no {segment: array} dict inside"))?;
    if gd.keys().any(|k| !matches!(k, HashableValue::I64(-1))) || gd.len() != 1 {
        return Err(bad(
            &src,
            "pred_grasps_cam",
            "is segmented (numpy-scalar keys): flatten it to the single key -1 first (README)",
        ));
    }
    let key = HashableValue::I64(-1);
    let (gshape, g) = gd
        .get(&key)
        .and_then(array_of)
        .ok_or_else(|| bad(&src, "pred_grasps_cam[-1]", "is not a float32 array"))?;
    let (sshape, s) = sd
        .get(&key)
        .and_then(array_of)
        .ok_or_else(|| bad(&src, "scores[-1]", "is not a float32 array"))?;
    if gshape.len() != 3 || gshape[1..] != [4, 4] {
        return Err(bad(
            &src,
            "pred_grasps_cam[-1]",
            format!("shape {gshape:?} is not N×4×4"),
        ));
    }
    if sshape.first() != gshape.first() {
        return Err(bad(
            &src,
            "scores[-1]",
            format!("shape {sshape:?} does not match {} grasps", gshape[0]),
        ));
    }
    let mut out = Vec::with_capacity(gshape[0]);
    for (i, m) in g.chunks_exact(16).enumerate() {
        let m: [f64; 16] = std::array::from_fn(|k| m[k]);
        // float32 rotations: allow their rounding, then re-orthonormalise.
        let mut mm = m;
        mm[12..16].copy_from_slice(&[0.0, 0.0, 0.0, 1.0]);
        if m[12..16]
            .iter()
            .zip([0.0, 0.0, 0.0, 1.0])
            .any(|(a, b)| (a - b).abs() > 1e-6)
        {
            return Err(bad(
                &src,
                format!("pred_grasps_cam[-1][{i}]"),
                "bottom row is not [0, 0, 0, 1]",
            ));
        }
        let base = pose_from_rows(&mm, &src, &format!("pred_grasps_cam[-1][{i}]"))?;
        out.push(SourceGrasp {
            pose: canonical_from_base_x_closing(&base, CGN_TCP_DEPTH_M),
            confidence: s[i],
            width_m: None,
            source_id: format!("contact_graspnet:{i}"),
        });
    }
    Ok(out)
}
