//! Agreement and stability of S-Masks (Table `tab:smask_stability`).
//!
//! - Weighted Cohen's κ: quadratic weights over the five level indices 0–4, all five counted
//!   whether present or not (scikit-learn's `cohen_kappa_score(a, b, labels=[0,1,2,3,4],
//!   weights="quadratic")`); undefined (`null` with a reason) when the expected disagreement is 0.
//! - Exact agreement: the fraction of equal cells. MAE: on the level values.
//! - Consensus of several masks: the cell-wise mode, ties to the more critical level.
//! - Provider vs consensus: cell accuracy, one-step accuracy (same or adjacent level), MAE,
//!   critical-axis F1 (critical = value ≥ 0.8; the consensus's critical cells are the positives).
//! - Repeated runs: pairwise agreement (mean / min / max over pairs of runs), mode frequency (the
//!   mean over cells of the fraction of runs at the cell's mode), consensus agreement (each run
//!   against the runs' consensus: mean / min).

use std::collections::BTreeMap;

use serde::Serialize;

use super::mask::{CRITICAL, LEVELS, MaskFile, PhaseMask, level_index};

/// A metric that may be undefined.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Metric {
    /// Defined.
    Value(f64),
    /// Undefined, and why.
    Undefined {
        /// Always null.
        value: Option<f64>,
        /// Why.
        reason: String,
    },
}

impl Metric {
    fn undefined(reason: &str) -> Self {
        Self::Undefined {
            value: None,
            reason: reason.into(),
        }
    }
}

/// The 18 cells of a mask as level indices; `None` for a value off the scale.
pub fn indices(m: &PhaseMask) -> Option<Vec<usize>> {
    m.to_rows()
        .iter()
        .flatten()
        .map(|&v| level_index(v))
        .collect()
}

/// Quadratically weighted Cohen's κ of paired level indices over the five levels.
pub fn weighted_kappa(a: &[usize], b: &[usize]) -> Metric {
    let k = LEVELS.len();
    let n = a.len() as f64;
    if a.is_empty() || a.len() != b.len() {
        return Metric::undefined("no paired cells");
    }
    let mut obs = vec![vec![0.0; k]; k];
    let (mut ra, mut rb) = (vec![0.0; k], vec![0.0; k]);
    for (&x, &y) in a.iter().zip(b) {
        obs[x][y] += 1.0;
        ra[x] += 1.0;
        rb[y] += 1.0;
    }
    let (mut num, mut den) = (0.0, 0.0);
    for i in 0..k {
        for j in 0..k {
            let w = ((i as f64) - (j as f64)).powi(2);
            num += w * obs[i][j];
            den += w * ra[i] * rb[j] / n;
        }
    }
    if den == 0.0 {
        return Metric::undefined(
            "both label sets use a single level and agree on it: the expected disagreement is 0",
        );
    }
    Metric::Value(1.0 - num / den)
}

/// Fraction of equal cells.
pub fn exact_agreement(a: &[usize], b: &[usize]) -> f64 {
    a.iter().zip(b).filter(|(x, y)| x == y).count() as f64 / a.len().max(1) as f64
}

/// The cell-wise mode of several masks' indices, ties to the more critical (higher) level.
pub fn consensus(masks: &[Vec<usize>]) -> Vec<usize> {
    let cells = masks.first().map_or(0, Vec::len);
    (0..cells)
        .map(|c| {
            let mut count = [0usize; 5];
            for m in masks {
                count[m[c]] += 1;
            }
            // Highest count; on a tie the higher index.
            (0..5).rev().max_by_key(|&i| (count[i], i)).unwrap_or(0)
        })
        .collect()
}

/// Provider against a reference (a consensus), cell by cell.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct VersusReference {
    /// Cells compared.
    pub cells: usize,
    /// Equal level.
    pub cell_accuracy: f64,
    /// Same or adjacent level.
    pub one_step_accuracy: f64,
    /// Mean |value − reference value|.
    pub mae: f64,
    /// F1 of "critical" (≥ 0.8), the reference's critical cells being the positives.
    pub critical_f1: Metric,
}

/// Compares paired indices `pred` to `reference`.
pub fn versus(pred: &[usize], reference: &[usize]) -> VersusReference {
    let n = pred.len().max(1) as f64;
    let mut acc = 0.0;
    let mut one = 0.0;
    let mut mae = 0.0;
    let (mut tp, mut fp, mut fnn) = (0.0, 0.0, 0.0);
    for (&p, &r) in pred.iter().zip(reference) {
        acc += f64::from(u8::from(p == r));
        one += f64::from(u8::from(p.abs_diff(r) <= 1));
        mae += (LEVELS[p] - LEVELS[r]).abs();
        let (pc, rc) = (LEVELS[p] >= CRITICAL, LEVELS[r] >= CRITICAL);
        match (pc, rc) {
            (true, true) => tp += 1.0,
            (true, false) => fp += 1.0,
            (false, true) => fnn += 1.0,
            (false, false) => {}
        }
    }
    let f1 = if 2.0 * tp + fp + fnn == 0.0 {
        Metric::undefined("no critical cell in the prediction or the reference")
    } else {
        Metric::Value(2.0 * tp / (2.0 * tp + fp + fnn))
    };
    VersusReference {
        cells: pred.len(),
        cell_accuracy: acc / n,
        one_step_accuracy: one / n,
        mae: mae / n,
        critical_f1: f1,
    }
}

/// Mean / min / max.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Spread {
    /// Mean.
    pub mean: f64,
    /// Minimum.
    pub min: f64,
    /// Maximum.
    pub max: f64,
}

fn spread(v: &[f64]) -> Option<Spread> {
    if v.is_empty() {
        return None;
    }
    Some(Spread {
        mean: v.iter().sum::<f64>() / v.len() as f64,
        min: v.iter().copied().fold(f64::INFINITY, f64::min),
        max: v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    })
}

/// Stability of repeated runs.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Stability {
    /// Runs compared.
    pub runs: usize,
    /// Agreement of every pair of runs.
    pub pairwise_agreement: Spread,
    /// Mean over cells of the fraction of runs at the cell's mode.
    pub mode_frequency: f64,
    /// Each run against the runs' consensus (`max` included for completeness).
    pub consensus_agreement: Spread,
}

/// Stability over runs (pooled: `groups` of runs, one group per scene).
pub fn stability(groups: &[Vec<Vec<usize>>]) -> Option<Stability> {
    let (mut pairs, mut cons, mut modes, mut runs) = (Vec::new(), Vec::new(), Vec::new(), 0);
    for g in groups.iter().filter(|g| g.len() >= 2) {
        runs += g.len();
        for i in 0..g.len() {
            for j in i + 1..g.len() {
                pairs.push(exact_agreement(&g[i], &g[j]));
            }
        }
        let c = consensus(g);
        for r in g {
            cons.push(exact_agreement(r, &c));
        }
        for (cell, &m) in c.iter().enumerate() {
            modes.push(g.iter().filter(|r| r[cell] == m).count() as f64 / g.len() as f64);
        }
    }
    Some(Stability {
        runs,
        pairwise_agreement: spread(&pairs)?,
        mode_frequency: modes.iter().sum::<f64>() / modes.len().max(1) as f64,
        consensus_agreement: spread(&cons)?,
    })
}

/// The metrics of one group (a scene) or of all (pooled).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Agreement {
    /// The scene (absent at the pooled top level).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scene: Option<String>,
    /// Sources (annotators and providers) and their file counts.
    pub sources: BTreeMap<String, usize>,
    /// Cells in the human-vs-human comparison (18 per scene and annotator pair).
    pub cells: usize,
    /// Between annotators (pairwise, pooled).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub exact_agreement: Option<f64>,
    /// Between annotators (pairwise, pooled).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub weighted_kappa: Option<Metric>,
    /// Every machine provider's cells against the human consensus (pooled over providers):
    /// `cell_accuracy`, `one_step_accuracy`, `mae`, `critical_f1` at this level.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub provider_vs_consensus: Option<VersusReference>,
    /// Repeated runs of the machine providers (pooled over providers).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stability: Option<Stability>,
    /// The same two per machine provider.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub by_provider: BTreeMap<String, ProviderAgreement>,
}

/// One machine provider's agreement with the human consensus and its run-to-run stability.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ProviderAgreement {
    /// Against the human consensus (when there are annotators).
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub versus_consensus: Option<VersusReference>,
    /// Repeated runs (when there are several).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stability: Option<Stability>,
}

/// Pairs of cells (annotator a, annotator b) and runs per provider, for one scene.
struct SceneData {
    human_pairs: (Vec<usize>, Vec<usize>),
    versus: BTreeMap<String, (Vec<usize>, Vec<usize>)>,
    runs: BTreeMap<String, Vec<Vec<usize>>>,
    sources: BTreeMap<String, usize>,
}

fn scene_data(files: &[&MaskFile]) -> Result<SceneData, String> {
    let mut humans: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    let mut machines: BTreeMap<String, Vec<Vec<usize>>> = BTreeMap::new();
    let mut sources = BTreeMap::new();
    for f in files {
        let idx = indices(&f.phases).ok_or_else(|| {
            format!(
                "scene {}: {}: a value is not one of the levels {LEVELS:?} (run `smask validate`)",
                f.scene,
                f.source()
            )
        })?;
        *sources.entry(f.source()).or_default() += 1;
        if f.is_human() {
            humans.insert(f.source(), idx);
        } else {
            machines.entry(f.source()).or_default().push(idx);
        }
    }
    let hs: Vec<&Vec<usize>> = humans.values().collect();
    let mut human_pairs = (Vec::new(), Vec::new());
    for i in 0..hs.len() {
        for j in i + 1..hs.len() {
            human_pairs.0.extend_from_slice(hs[i]);
            human_pairs.1.extend_from_slice(hs[j]);
        }
    }
    let mut versus_map = BTreeMap::new();
    if !hs.is_empty() {
        let owned: Vec<Vec<usize>> = hs.iter().map(|v| (*v).clone()).collect();
        let c = consensus(&owned);
        for (src, runs) in &machines {
            let e: &mut (Vec<usize>, Vec<usize>) = versus_map.entry(src.clone()).or_default();
            for r in runs {
                e.0.extend_from_slice(r);
                e.1.extend_from_slice(&c);
            }
        }
    }
    Ok(SceneData {
        human_pairs,
        versus: versus_map,
        runs: machines,
        sources,
    })
}

fn summarise(scene: Option<String>, data: &[SceneData]) -> Agreement {
    let mut a = Vec::new();
    let mut b = Vec::new();
    let mut sources: BTreeMap<String, usize> = BTreeMap::new();
    let mut versus_all: BTreeMap<String, (Vec<usize>, Vec<usize>)> = BTreeMap::new();
    let mut runs_all: BTreeMap<String, Vec<Vec<Vec<usize>>>> = BTreeMap::new();
    for d in data {
        a.extend_from_slice(&d.human_pairs.0);
        b.extend_from_slice(&d.human_pairs.1);
        for (k, v) in &d.sources {
            *sources.entry(k.clone()).or_default() += v;
        }
        for (k, (p, r)) in &d.versus {
            let e = versus_all.entry(k.clone()).or_default();
            e.0.extend_from_slice(p);
            e.1.extend_from_slice(r);
        }
        for (k, r) in &d.runs {
            runs_all.entry(k.clone()).or_default().push(r.clone());
        }
    }
    Agreement {
        scene,
        sources,
        cells: a.len(),
        exact_agreement: (!a.is_empty()).then(|| exact_agreement(&a, &b)),
        weighted_kappa: (!a.is_empty()).then(|| weighted_kappa(&a, &b)),
        provider_vs_consensus: {
            let (p, r): (Vec<usize>, Vec<usize>) =
                versus_all
                    .values()
                    .fold((Vec::new(), Vec::new()), |(mut p, mut r), (a, b)| {
                        p.extend_from_slice(a);
                        r.extend_from_slice(b);
                        (p, r)
                    });
            (!p.is_empty()).then(|| versus(&p, &r))
        },
        stability: stability(&runs_all.values().flatten().cloned().collect::<Vec<_>>()),
        by_provider: runs_all
            .keys()
            .map(|k| {
                let v = versus_all.get(k).filter(|(p, _)| !p.is_empty());
                (
                    k.clone(),
                    ProviderAgreement {
                        versus_consensus: v.map(|(p, r)| versus(p, r)),
                        stability: stability(&runs_all[k]),
                    },
                )
            })
            .filter(|(_, a)| a.versus_consensus.is_some() || a.stability.is_some())
            .collect(),
    }
}

/// The full report: pooled over scenes, and per scene.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AgreeReport {
    /// Pooled over every scene.
    #[serde(flatten)]
    pub pooled: Agreement,
    /// Per scene.
    pub groups: Vec<Agreement>,
}

/// Groups mask files by scene and by source and computes every metric that applies.
pub fn agree(files: &[MaskFile]) -> Result<AgreeReport, String> {
    let mut by_scene: BTreeMap<&str, Vec<&MaskFile>> = BTreeMap::new();
    for f in files {
        by_scene.entry(f.scene.as_str()).or_default().push(f);
    }
    let mut data = Vec::new();
    let mut groups = Vec::new();
    for (scene, fs) in by_scene {
        let d = scene_data(&fs)?;
        groups.push(summarise(Some(scene.to_owned()), std::slice::from_ref(&d)));
        data.push(d);
    }
    Ok(AgreeReport {
        pooled: summarise(None, &data),
        groups,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kappa(a: &[usize], b: &[usize]) -> f64 {
        match weighted_kappa(a, b) {
            Metric::Value(v) => v,
            Metric::Undefined { reason, .. } => panic!("{reason}"),
        }
    }

    #[test]
    fn kappa_on_hand_computed_examples() {
        // Perfect agreement.
        assert!((kappa(&[0, 1, 2, 3, 4], &[0, 1, 2, 3, 4]) - 1.0).abs() < 1e-12);
        // a = [0, 1], b = [1, 0]: O = off-diagonal 1/1, weights 1; E = 0.5 each of the four
        // cells of {0,1}², weighted sum 1; κ = 1 − 2/1 = −1.
        assert!((kappa(&[0, 1], &[1, 0]) + 1.0).abs() < 1e-12);
        // a = [0, 0, 4], b = [0, 4, 4]: O weights: (0,4) once, w 16 → 16; row marginals
        // a: {0: 2, 4: 1}, b: {0: 1, 4: 2}; E(0,4) = 2·2/3, E(4,0) = 1·1/3, weighted 16·5/3;
        // κ = 1 − 16 / (80/3) = 0.4.
        assert!((kappa(&[0, 0, 4], &[0, 4, 4]) - 0.4).abs() < 1e-12);
        // One level everywhere on both sides: undefined, not NaN.
        assert!(matches!(
            weighted_kappa(&[3, 3, 3], &[3, 3, 3]),
            Metric::Undefined { .. }
        ));
    }

    #[test]
    fn consensus_ties_go_to_the_more_critical_level() {
        let c = consensus(&[vec![0, 4, 2], vec![1, 4, 3], vec![1, 0, 2], vec![0, 0, 3]]);
        assert_eq!(c, vec![1, 4, 3]);
    }

    #[test]
    fn versus_reference_metrics() {
        let r = versus(&[4, 3, 1, 0], &[4, 2, 1, 3]);
        assert!((r.cell_accuracy - 0.5).abs() < 1e-12);
        assert!((r.one_step_accuracy - 0.75).abs() < 1e-12);
        // |1.0−1.0| + |0.8−0.5| + 0 + |0.1−0.8| = 1.0 → 0.25.
        assert!((r.mae - 0.25).abs() < 1e-12);
        // Critical: pred {0, 1}, ref {0, 3}: tp 1, fp 1, fn 1 → F1 = 0.5.
        assert_eq!(r.critical_f1, Metric::Value(0.5));
    }
}
