//! The S-Mask (Eq. 12–13, 22): a 3 × 6 phase × axis criticality mask on the ordinal levels
//! {1.0, 0.8, 0.5, 0.3, 0.1}, its per-frame expansion, the correction budget `a = 1 − s`, the
//! bounds `b_k^t = b_k^max (1 − s_k^t)`, and the mask file.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::phases::{Phase, PhaseSplit};

/// The allowed levels, ascending (index 0–4 is the ordinal used by the agreement metrics).
pub const LEVELS: [f64; 5] = [0.1, 0.3, 0.5, 0.8, 1.0];
/// Axis names in order: base-frame translations, then rotations.
pub const AXES: [&str; 6] = ["Tx", "Ty", "Tz", "Rx", "Ry", "Rz"];
/// A value at or above this marks a critical axis.
pub const CRITICAL: f64 = 0.8;
/// The ordinal index (0–4) of an allowed level, or `None` for a value off the scale.
pub fn level_index(v: f64) -> Option<usize> {
    LEVELS.iter().position(|&l| (l - v).abs() < 1e-9)
}

/// Projects `v` ∈ [0, 1] onto the nearest allowed level, ties upwards (towards more critical).
/// Values outside [0, 1] (or NaN) are refused.
pub fn project(v: f64) -> Result<f64, String> {
    if !(0.0..=1.0).contains(&v) {
        return Err(format!("{v} is outside [0, 1]"));
    }
    let mut best = LEVELS[0];
    for &l in &LEVELS {
        // Ascending scan with `<=`: on a tie the higher level wins.
        if (v - l).abs() <= (v - best).abs() + 1e-12 {
            best = l;
        }
    }
    Ok(best)
}

/// The six axis values of one phase.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct AxisLevels {
    /// Base-frame x translation.
    pub Tx: f64,
    /// Base-frame y translation.
    pub Ty: f64,
    /// Base-frame z translation.
    pub Tz: f64,
    /// Rotation about base x.
    pub Rx: f64,
    /// Rotation about base y.
    pub Ry: f64,
    /// Rotation about base z.
    pub Rz: f64,
}

impl AxisLevels {
    /// The values in axis order.
    pub fn to_array(self) -> [f64; 6] {
        [self.Tx, self.Ty, self.Tz, self.Rx, self.Ry, self.Rz]
    }

    /// From values in axis order.
    pub fn from_array(a: [f64; 6]) -> Self {
        Self {
            Tx: a[0],
            Ty: a[1],
            Tz: a[2],
            Rx: a[3],
            Ry: a[4],
            Rz: a[5],
        }
    }
}

/// The 3 × 6 mask (`phases` in the file).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhaseMask {
    /// Departure.
    pub departure: AxisLevels,
    /// Transport.
    pub transport: AxisLevels,
    /// Target arrival.
    pub target_arrival: AxisLevels,
}

impl PhaseMask {
    /// Every cell at `v`.
    pub fn uniform(v: f64) -> Self {
        let a = AxisLevels::from_array([v; 6]);
        Self {
            departure: a,
            transport: a,
            target_arrival: a,
        }
    }

    /// Rows in phase order, columns in axis order.
    pub fn to_rows(&self) -> [[f64; 6]; 3] {
        [
            self.departure.to_array(),
            self.transport.to_array(),
            self.target_arrival.to_array(),
        ]
    }

    /// From rows in phase order.
    pub fn from_rows(r: [[f64; 6]; 3]) -> Self {
        Self {
            departure: AxisLevels::from_array(r[0]),
            transport: AxisLevels::from_array(r[1]),
            target_arrival: AxisLevels::from_array(r[2]),
        }
    }

    /// Cell value.
    pub fn get(&self, p: Phase, axis: usize) -> f64 {
        self.to_rows()[p.index()][axis]
    }

    /// Sets a cell.
    pub fn set(&mut self, p: Phase, axis: usize, v: f64) {
        let mut r = self.to_rows();
        r[p.index()][axis] = v;
        *self = Self::from_rows(r);
    }

    /// Per-frame expansion `s^t` (Eq. 12) under `split`.
    pub fn per_frame(&self, split: &PhaseSplit) -> Vec<[f64; 6]> {
        let rows = self.to_rows();
        (0..split.frames)
            .map(|t| rows[split.phase_of(t).index()])
            .collect()
    }

    /// Per-frame bounds `b_k^t = b_k^max (1 − s_k^t)` (Eq. 13, 22), base frame, m then rad.
    pub fn bounds(&self, split: &PhaseSplit, b_max: &[f64; 6]) -> Vec<[f64; 6]> {
        self.per_frame(split)
            .into_iter()
            .map(|s| std::array::from_fn(|k| b_max[k] * (1.0 - s[k])))
            .collect()
    }
}

/// Who proposed a mask.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Provider {
    /// The offline rules of [`super::heuristic`].
    Heuristic,
    /// A vision-language model over an OpenAI-compatible API.
    Vlm,
    /// A label file (by hand or another tool).
    Labels,
    /// A human annotator (the panel's annotator mode).
    Annotator,
}

impl Provider {
    /// The id as written in files.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Heuristic => "heuristic",
            Self::Vlm => "vlm",
            Self::Labels => "labels",
            Self::Annotator => "annotator",
        }
    }
}

/// One change made by a validation rule.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RuleFired {
    /// Rule id (README "S-Mask rules").
    pub rule: String,
    /// Phase id.
    pub phase: String,
    /// Axis name.
    pub axis: String,
    /// Value before.
    pub from: f64,
    /// Value after.
    pub to: f64,
}

/// The mask file. Core keys (fixed: other tools read and write them): `scene`, `provider`,
/// `annotator`, `run`, `phases` (the validated values). Provenance: `proposed` and `projected`
/// (same shape as `phases`), `rules_fired`, `model`, `endpoint` (without credentials),
/// `prompt_sha256`, `raw_reply`, `notes` (per cell: phase → axis → text), `created`, and the
/// phase split used (`phase_frames`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaskFile {
    /// The scene's `id`.
    pub scene: String,
    /// Who proposed it.
    pub provider: Provider,
    /// The annotator's name, or null.
    #[serde(default)]
    pub annotator: Option<String>,
    /// Tells repeated provider runs apart.
    #[serde(default)]
    pub run: u64,
    /// The validated mask.
    pub phases: PhaseMask,
    /// The provider's proposal as received.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub proposed: Option<PhaseMask>,
    /// The proposal projected onto the levels.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub projected: Option<PhaseMask>,
    /// What the rules changed, projected → validated.
    #[serde(default)]
    pub rules_fired: Vec<RuleFired>,
    /// Model name (VLM).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<String>,
    /// Endpoint (VLM), without credentials.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub endpoint: Option<String>,
    /// SHA-256 of the prompt (VLM).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub prompt_sha256: Option<String>,
    /// The reply as received (VLM).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub raw_reply: Option<String>,
    /// Per-cell notes: phase id → axis → text.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub notes: BTreeMap<String, BTreeMap<String, String>>,
    /// Creation time (RFC 3339, UTC).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub created: Option<String>,
    /// The phase split the mask was made for, `[first transport frame, first arrival frame]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phase_frames: Option<[usize; 2]>,
}

impl MaskFile {
    /// Parses a mask file (JSON paths in errors).
    pub fn parse(text: &str, src: &str) -> crate::Result<Self> {
        let f: Self = crate::io::parse_json(text, src)?;
        for (p, row) in Phase::ALL.iter().zip(f.phases.to_rows()) {
            for (a, v) in AXES.iter().zip(row) {
                if !(0.0..=1.0).contains(&v) {
                    return Err(crate::Error::invalid(
                        src,
                        format!("phases.{}.{a}", p.as_str()),
                        format!("{v} is outside [0, 1]"),
                    ));
                }
            }
        }
        if let Some(a) = &f.annotator
            && a.trim().is_empty()
        {
            return Err(crate::Error::invalid(
                src,
                "annotator",
                "is empty (use null)",
            ));
        }
        Ok(f)
    }

    /// Reads a mask file.
    pub fn load(path: &std::path::Path) -> crate::Result<Self> {
        Self::parse(&crate::io::read_text(path)?, &path.display().to_string())
    }

    /// Who made it, for grouping: the annotator's name, else the provider.
    pub fn source(&self) -> String {
        match &self.annotator {
            Some(a) => format!("annotator:{a}"),
            None => self.provider.as_str().to_owned(),
        }
    }

    /// True when a human made it (an annotator file, or labels with an annotator name).
    pub fn is_human(&self) -> bool {
        self.annotator.is_some() || self.provider == Provider::Annotator
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projection_goes_to_the_nearest_level_ties_upwards() {
        for (v, want) in [
            (0.0, 0.1),
            (0.1, 0.1),
            (0.2, 0.3),
            (0.4, 0.5),
            (0.64, 0.5),
            (0.65, 0.8),
            (0.66, 0.8),
            (0.9, 1.0),
            (0.89, 0.8),
            (1.0, 1.0),
        ] {
            assert_eq!(project(v).unwrap(), want, "{v}");
        }
        assert!(project(1.01).is_err() && project(-0.1).is_err() && project(f64::NAN).is_err());
    }
}
