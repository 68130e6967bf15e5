//! Typed timing keys of a run: every gate stage by its [`StageId`], and the steps around the
//! gate. Written as the same strings as the stage ids (`"full_ik"`, `"score"`, …) and ordered
//! by them, so a trace's `timings_ms` reads as it always did (docs/ARCHITECTURE.md#trace-contract).

use std::collections::BTreeMap;

use super::stage::StageId;

/// What a timing measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Timing {
    /// The fusion of a grasp with the object trajectory (Eq. 3–5), summed over candidates.
    Fuse,
    /// A gate stage, summed over candidates (CPU time on all workers).
    Stage(StageId),
    /// Scoring the survivors (Eq. 20).
    Score,
    /// The whole-scene diagnosis.
    Diagnosis,
    /// Wall clock of the gate part of the run ([`super::Planner::run`]).
    Total,
    /// The refinement (methods `m3`, `no-smask`).
    Refinement,
    /// The trajectory metrics of the selection (the other methods).
    Metrics,
    /// Re-classifying a stored all-stages trace after a classify-only edit (no IK).
    Reclassify,
}

/// Milliseconds per timing key.
pub type Timings = BTreeMap<Timing, f64>;

impl Timing {
    /// Every key that is not a stage.
    pub const STEPS: [Self; 7] = [
        Self::Fuse,
        Self::Score,
        Self::Diagnosis,
        Self::Total,
        Self::Refinement,
        Self::Metrics,
        Self::Reclassify,
    ];

    /// The key as written in traces and sessions.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Fuse => "fuse",
            Self::Stage(s) => s.as_str(),
            Self::Score => "score",
            Self::Diagnosis => "diagnosis",
            Self::Total => "total",
            Self::Refinement => "refinement",
            Self::Metrics => "metrics",
            Self::Reclassify => "reclassify",
        }
    }

    /// The key written as `s`, if any.
    pub fn parse(s: &str) -> Option<Self> {
        Self::STEPS
            .into_iter()
            .chain(StageId::ALL.into_iter().map(Self::Stage))
            .find(|t| t.as_str() == s)
    }
}

impl std::fmt::Display for Timing {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl PartialOrd for Timing {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

/// By the written key, so that maps of timings serialise in the order they always had.
impl Ord for Timing {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.as_str().cmp(other.as_str())
    }
}

impl serde::Serialize for Timing {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

impl<'de> serde::Deserialize<'de> for Timing {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        Self::parse(&s).ok_or_else(|| {
            serde::de::Error::custom(format!(
                "unknown timing \"{s}\" (a stage id, or fuse, score, diagnosis, total, refinement, metrics, reclassify)"
            ))
        })
    }
}

/// Reads a map of timings leniently: a key this build does not know (a stage a newer build
/// added, a hand-edited file) is skipped instead of refusing the file, as the string-keyed map
/// of earlier versions did. For `#[serde(deserialize_with)]`.
pub fn deserialize_lenient<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Timings, D::Error> {
    let raw: BTreeMap<String, f64> = serde::Deserialize::deserialize(d)?;
    Ok(raw
        .into_iter()
        .filter_map(|(k, v)| Timing::parse(&k).map(|t| (t, v)))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_key_round_trips_and_keys_are_distinct() {
        let all: Vec<Timing> = Timing::STEPS
            .into_iter()
            .chain(StageId::ALL.into_iter().map(Timing::Stage))
            .collect();
        for t in &all {
            assert_eq!(Timing::parse(t.as_str()), Some(*t));
            let j = serde_json::to_string(t).unwrap();
            assert_eq!(serde_json::from_str::<Timing>(&j).unwrap(), *t);
        }
        let mut names: Vec<&str> = all.iter().map(|t| t.as_str()).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), all.len());
        assert!(Timing::parse("gate").is_none());
        assert!(serde_json::from_str::<Timing>("\"gate\"").is_err());
    }

    #[test]
    fn unknown_keys_are_skipped_when_reading_a_file() {
        #[derive(serde::Deserialize)]
        struct F {
            #[serde(deserialize_with = "deserialize_lenient")]
            t: Timings,
        }
        let f: F = serde_json::from_str(r#"{"t":{"score":1.5,"a_future_stage":2.0}}"#).unwrap();
        assert_eq!(f.t.len(), 1);
        assert_eq!(f.t[&Timing::Score], 1.5);
    }

    #[test]
    fn a_map_of_timings_serialises_in_key_order() {
        let mut m = Timings::new();
        m.insert(Timing::Total, 3.0);
        m.insert(Timing::Stage(StageId::Workspace), 1.0);
        m.insert(Timing::Fuse, 2.0);
        m.insert(Timing::Stage(StageId::Collision), 4.0);
        assert_eq!(
            serde_json::to_string(&m).unwrap(),
            r#"{"collision":4.0,"fuse":2.0,"total":3.0,"workspace":1.0}"#
        );
    }
}
