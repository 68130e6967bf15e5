//! A per-frame series of per-joint values (frames × joints), stored flat: one allocation per
//! series instead of one per frame. Serialised as an array of per-frame arrays, as a
//! `Vec<Vec<f64>>` would be, so files written before it read the same.

use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// Values per frame and joint, row-major (frame-major).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FrameSeries {
    width: usize,
    values: Vec<f64>,
}

impl FrameSeries {
    /// `frames` rows of `width` zeros.
    pub fn zeros(frames: usize, width: usize) -> Self {
        Self {
            width,
            values: vec![0.0; frames * width],
        }
    }

    /// The series of `rows`, each of the same length; `None` when they differ.
    pub fn from_rows(rows: &[Vec<f64>]) -> Option<Self> {
        let width = rows.first().map_or(0, Vec::len);
        if rows.iter().any(|r| r.len() != width) {
            return None;
        }
        Some(Self {
            width,
            values: rows.concat(),
        })
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.values.len().checked_div(self.width).unwrap_or(0)
    }

    /// Whether there is no frame.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Values per frame (joints).
    pub fn width(&self) -> usize {
        self.width
    }

    /// The frames' rows, in order.
    pub fn rows(&self) -> impl ExactSizeIterator<Item = &[f64]> + '_ {
        // A width of 0 has no row (`chunks_exact` needs a positive size).
        self.values.chunks_exact(self.width.max(1)).take(self.len())
    }

    /// The frames' rows as vectors.
    pub fn to_rows(&self) -> Vec<Vec<f64>> {
        self.rows().map(<[f64]>::to_vec).collect()
    }
}

impl std::ops::Index<usize> for FrameSeries {
    type Output = [f64];

    /// Frame `k`'s row.
    fn index(&self, k: usize) -> &[f64] {
        &self.values[k * self.width..(k + 1) * self.width]
    }
}

impl std::ops::IndexMut<usize> for FrameSeries {
    fn index_mut(&mut self, k: usize) -> &mut [f64] {
        &mut self.values[k * self.width..(k + 1) * self.width]
    }
}

impl Serialize for FrameSeries {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(self.rows())
    }
}

impl<'de> Deserialize<'de> for FrameSeries {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let rows = Vec::<Vec<f64>>::deserialize(d)?;
        Self::from_rows(&rows).ok_or_else(|| D::Error::custom("rows of different lengths"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_index_and_serialise_as_nested_arrays() {
        let rows = vec![vec![1.0, 2.0], vec![3.0, 4.0], vec![5.0, 6.0]];
        let mut s = FrameSeries::from_rows(&rows).unwrap();
        assert_eq!((s.len(), s.width()), (3, 2));
        assert_eq!(&s[1], &[3.0, 4.0]);
        s[2][0] = 7.0;
        assert_eq!(s.rows().nth(2).unwrap(), &[7.0, 6.0]);
        let json = serde_json::to_string(&s).unwrap();
        assert_eq!(json, "[[1.0,2.0],[3.0,4.0],[7.0,6.0]]");
        let back: FrameSeries = serde_json::from_str(&json).unwrap();
        assert_eq!(back, s);
        assert_eq!(back.to_rows()[2], vec![7.0, 6.0]);
        assert!(serde_json::from_str::<FrameSeries>("[[1.0],[2.0,3.0]]").is_err());
        let empty: FrameSeries = serde_json::from_str("[]").unwrap();
        assert!(empty.is_empty() && empty.rows().next().is_none());
        assert_eq!(
            serde_json::to_string(&FrameSeries::default()).unwrap(),
            "[]"
        );
    }
}
