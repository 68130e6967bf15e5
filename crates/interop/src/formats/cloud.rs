//! Point-cloud files: the x, y, z of every point.
//!
//! - PLY (<http://paulbourke.net/dataformats/ply/>), `ascii`, `binary_little_endian` or
//!   `binary_big_endian`: the `vertex` element's `x`, `y`, `z` properties (any scalar type; other
//!   properties such as colours and normals are read and ignored). The `vertex` element must
//!   come first and hold no list property, as every depth-camera and point-cloud library writes
//!   it (Open3D, PCL, trimesh, librealsense): the element counts are checked against the file's
//!   size before anything is allocated.
//! - NumPy `.npy` (format 1.0–3.0): an N × 3 array of float32 or float64, C or Fortran order.

use std::path::Path;

use ply_rs_bw::parser::Parser;
use ply_rs_bw::ply::{Encoding, Property, PropertyAccess, PropertyType, ScalarType};

#[derive(Default)]
struct Xyz([f64; 3], u8);

impl PropertyAccess for Xyz {
    fn new() -> Self {
        Self::default()
    }

    fn set_property(&mut self, name: &str, p: Property) {
        let k = match name {
            "x" => 0,
            "y" => 1,
            "z" => 2,
            _ => return,
        };
        let v = match p {
            Property::Char(v) => f64::from(v),
            Property::UChar(v) => f64::from(v),
            Property::Short(v) => f64::from(v),
            Property::UShort(v) => f64::from(v),
            Property::Int(v) => f64::from(v),
            Property::UInt(v) => f64::from(v),
            Property::Float(v) => f64::from(v),
            Property::Double(v) => v,
            _ => return,
        };
        self.0[k] = v;
        self.1 |= 1 << k;
    }
}

fn scalar_bytes(t: &ScalarType) -> u64 {
    match t {
        ScalarType::Char | ScalarType::UChar => 1,
        ScalarType::Short | ScalarType::UShort => 2,
        ScalarType::Int | ScalarType::UInt | ScalarType::Float => 4,
        ScalarType::Double => 8,
    }
}

/// The points of a PLY file's `vertex` element.
pub fn read_ply_points(path: &Path) -> Result<Vec<[f64; 3]>, String> {
    let len = std::fs::metadata(path).map_err(|e| e.to_string())?.len();
    let f = std::fs::File::open(path).map_err(|e| e.to_string())?;
    let mut r = std::io::BufReader::new(f);
    let parser = Parser::<Xyz>::new();
    let header = parser
        .read_header(&mut r)
        .map_err(|e| format!("PLY header: {e}"))?;
    let Some((name, vertex)) = header.elements.iter().next() else {
        return Err("PLY: no element (a point cloud has a `vertex` element)".into());
    };
    if name != "vertex" {
        return Err(format!(
            "PLY: the first element is \"{name}\"; a point cloud's `vertex` element must come first"
        ));
    }
    let mut row = 0;
    for p in vertex.properties.values() {
        match &p.data_type {
            PropertyType::Scalar(t) => row += scalar_bytes(t),
            PropertyType::List(..) => {
                return Err(format!(
                    "PLY: vertex property \"{}\" is a list (a point cloud's vertices hold scalars)",
                    p.name
                ));
            }
        }
    }
    for k in ["x", "y", "z"] {
        if !vertex.properties.contains_key(k) {
            return Err(format!("PLY: the vertex element has no \"{k}\" property"));
        }
    }
    // Every vertex takes at least `row` bytes (binary) or two characters a property (ASCII).
    let least = match header.encoding {
        Encoding::Ascii => 2 * vertex.properties.len() as u64,
        _ => row,
    };
    let n = vertex.count as u64;
    if n > physv2a_core::limits::MAX_CLOUD_POINTS as u64 || n.saturating_mul(least.max(1)) > len {
        return Err(format!(
            "PLY: the header declares {n} vertices, more than the file's {len} bytes hold \
             (or than the {} points accepted)",
            physv2a_core::limits::MAX_CLOUD_POINTS
        ));
    }
    let pts = parser
        .read_payload_for_element(&mut r, vertex, &header)
        .map_err(|e| format!("PLY vertex data: {e}"))?;
    Ok(pts.into_iter().map(|p| p.0).collect())
}

/// The rows of an N × 3 `.npy` array.
pub fn read_npy_points(path: &Path) -> Result<Vec<[f64; 3]>, String> {
    let bytes = std::fs::read(path).map_err(|e| e.to_string())?;
    let npy = npyz::NpyFile::new(&bytes[..]).map_err(|e| format!(".npy header: {e}"))?;
    let shape = npy.shape().to_vec();
    if shape.len() != 2 || shape[1] != 3 {
        return Err(format!(".npy: shape {shape:?} is not N × 3"));
    }
    let n = shape[0];
    let size = match npy.dtype() {
        npyz::DType::Plain(t) if t.type_char() == npyz::TypeChar::Float => t.size_field(),
        other => return Err(format!(".npy: dtype {other:?} is not float32 or float64")),
    };
    if !(size == 4 || size == 8) {
        return Err(format!(
            ".npy: {size}-byte floats are not float32 or float64"
        ));
    }
    if n > physv2a_core::limits::MAX_CLOUD_POINTS as u64
        || n.saturating_mul(3 * size) > bytes.len() as u64
    {
        return Err(format!(
            ".npy: {n} rows are more than the file's {} bytes hold (or than the {} points \
             accepted)",
            bytes.len(),
            physv2a_core::limits::MAX_CLOUD_POINTS
        ));
    }
    let fortran = npy.order() == npyz::Order::Fortran;
    let flat: Vec<f64> = if size == 4 {
        npy.into_vec::<f32>()
            .map_err(|e| format!(".npy data: {e}"))?
            .into_iter()
            .map(f64::from)
            .collect()
    } else {
        npy.into_vec::<f64>()
            .map_err(|e| format!(".npy data: {e}"))?
    };
    let n = n as usize;
    if flat.len() != 3 * n {
        return Err(format!(".npy: {} values for {n} rows of 3", flat.len()));
    }
    Ok((0..n)
        .map(|i| {
            if fortran {
                [flat[i], flat[n + i], flat[2 * n + i]]
            } else {
                [flat[3 * i], flat[3 * i + 1], flat[3 * i + 2]]
            }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, name: &str, bytes: &[u8]) -> std::path::PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        p
    }

    #[test]
    fn ply_ascii_and_binary_give_the_same_points() {
        let d = tempfile::tempdir().unwrap();
        let pts = [[0.1, -0.2, 0.3], [1.5, 2.25, -3.0]];
        let ascii = "ply\nformat ascii 1.0\ncomment from a test\nelement vertex 2\n\
                     property float x\nproperty float y\nproperty float z\nproperty uchar red\n\
                     element face 0\nproperty list uchar int vertex_indices\nend_header\n\
                     0.1 -0.2 0.3 255\n1.5 2.25 -3.0 0\n";
        let a = read_ply_points(&write(d.path(), "a.ply", ascii.as_bytes())).unwrap();
        for (k, p) in a.iter().enumerate() {
            for j in 0..3 {
                assert!((p[j] - pts[k][j]).abs() < 1e-6, "{a:?}");
            }
        }
        for (enc, le) in [("binary_little_endian", true), ("binary_big_endian", false)] {
            let mut b = format!(
                "ply\nformat {enc} 1.0\nelement vertex 2\nproperty double x\n\
                 property double y\nproperty double z\nend_header\n"
            )
            .into_bytes();
            for p in pts {
                for v in p {
                    b.extend(if le { v.to_le_bytes() } else { v.to_be_bytes() });
                }
            }
            let got = read_ply_points(&write(d.path(), "b.ply", &b)).unwrap();
            assert_eq!(got, pts.to_vec(), "{enc}");
            // Truncated: an error, never a panic.
            let cut = &b[..b.len() - 5];
            assert!(read_ply_points(&write(d.path(), "c.ply", cut)).is_err());
        }
    }

    #[test]
    fn ply_that_cannot_be_a_cloud_is_refused_before_allocating() {
        let d = tempfile::tempdir().unwrap();
        let huge = "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\n\
                    property float x\nproperty float y\nproperty float z\nend_header\n";
        let e = read_ply_points(&write(d.path(), "h.ply", huge.as_bytes())).unwrap_err();
        assert!(e.contains("4000000000"), "{e}");
        let no_z = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n\
                    property float y\nend_header\n1 2\n";
        let e = read_ply_points(&write(d.path(), "z.ply", no_z.as_bytes())).unwrap_err();
        assert!(e.contains("\"z\""), "{e}");
        let faces_first = "ply\nformat ascii 1.0\nelement face 1\n\
                           property list uchar int vertex_indices\nelement vertex 1\n\
                           property float x\nproperty float y\nproperty float z\nend_header\n\
                           3 0 0 0\n1 2 3\n";
        let e = read_ply_points(&write(d.path(), "f.ply", faces_first.as_bytes())).unwrap_err();
        assert!(e.contains("first"), "{e}");
        let e = read_ply_points(&write(d.path(), "g.ply", b"not a ply")).unwrap_err();
        assert!(e.contains("PLY header"), "{e}");
    }

    fn npy(shape: &str, descr: &str, fortran: bool, body: &[u8]) -> Vec<u8> {
        let mut h = format!(
            "{{'descr': '{descr}', 'fortran_order': {}, 'shape': {shape}, }}",
            if fortran { "True" } else { "False" }
        );
        while (10 + h.len() + 1) % 64 != 0 {
            h.push(' ');
        }
        h.push('\n');
        let mut out = b"\x93NUMPY\x01\x00".to_vec();
        out.extend((h.len() as u16).to_le_bytes());
        out.extend(h.as_bytes());
        out.extend(body);
        out
    }

    #[test]
    fn npy_rows_in_either_order_and_bad_shapes() {
        let d = tempfile::tempdir().unwrap();
        let vals: [f64; 6] = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let body: Vec<u8> = vals.iter().flat_map(|v| v.to_le_bytes()).collect();
        let c = read_npy_points(&write(
            d.path(),
            "c.npy",
            &npy("(2, 3)", "<f8", false, &body),
        ))
        .unwrap();
        assert_eq!(c, vec![[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]);
        let f = read_npy_points(&write(
            d.path(),
            "f.npy",
            &npy("(2, 3)", "<f8", true, &body),
        ))
        .unwrap();
        assert_eq!(f, vec![[1.0, 3.0, 5.0], [2.0, 4.0, 6.0]]);
        let body32: Vec<u8> = vals
            .iter()
            .flat_map(|v| (*v as f32).to_le_bytes())
            .collect();
        let s = read_npy_points(&write(
            d.path(),
            "s.npy",
            &npy("(2, 3)", "<f4", false, &body32),
        ))
        .unwrap();
        assert_eq!(s, c);
        let e = read_npy_points(&write(
            d.path(),
            "w.npy",
            &npy("(3, 2)", "<f8", false, &body),
        ))
        .unwrap_err();
        assert!(e.contains("N × 3"), "{e}");
        let e = read_npy_points(&write(
            d.path(),
            "big.npy",
            &npy("(1000000000, 3)", "<f8", false, &body),
        ))
        .unwrap_err();
        assert!(e.contains("1000000000"), "{e}");
        let e = read_npy_points(&write(
            d.path(),
            "i.npy",
            &npy("(2, 3)", "<i8", false, &body),
        ))
        .unwrap_err();
        assert!(e.contains("dtype"), "{e}");
    }
}
