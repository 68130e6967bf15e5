//! Execution-suitability score (Eq. 20, `eq:candidate_score`) over the gate's survivors, each
//! term min–max normalised scene-wise (a term constant over the survivors scores 1), and
//! selection by maximum (Eq. 21) with ties broken by the lower candidate id.

use super::candidate::{CandidateTrace, ScoreTerms};
use super::settings::ScoreWeights;

fn normaliser(values: &[f64], increasing: bool) -> impl Fn(f64) -> f64 {
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    move |v| {
        if hi <= lo || !hi.is_finite() || !lo.is_finite() {
            1.0
        } else {
            let x = ((v - lo) / (hi - lo)).clamp(0.0, 1.0);
            if increasing { x } else { 1.0 - x }
        }
    }
}

/// Scores the candidates listed in `survivors` (ids into `cands`) and returns the id of the
/// best one (`None` when there are no survivors).
pub fn score_survivors(
    cands: &mut [CandidateTrace],
    survivors: &[usize],
    w: &ScoreWeights,
) -> Option<usize> {
    if survivors.is_empty() {
        return None;
    }
    let feat = |f: &dyn Fn(&CandidateTrace) -> Option<f64>| -> Vec<f64> {
        survivors
            .iter()
            .map(|&i| f(&cands[i]).unwrap_or(0.0))
            .collect()
    };
    let grasp = feat(&|c| Some(c.confidence));
    let reach = feat(&|c| c.features.mean_log_likelihood);
    let ik = feat(&|c| c.features.ik_residual_ratio);
    let margin = feat(&|c| c.features.min_limit_margin);
    let cont = feat(&|c| c.features.max_joint_step);
    let sigma = feat(&|c| c.features.worst_sigma_min);
    let kappa = feat(&|c| c.features.worst_kappa);
    let (ng, nr, ni, nm, nc, ns, nk) = (
        normaliser(&grasp, true),
        normaliser(&reach, true),
        normaliser(&ik, false),
        normaliser(&margin, true),
        normaliser(&cont, false),
        normaliser(&sigma, true),
        normaliser(&kappa, false),
    );
    let mut best: Option<(f64, usize)> = None;
    for (k, &i) in survivors.iter().enumerate() {
        let t = ScoreTerms {
            grasp: ng(grasp[k]),
            reach: nr(reach[k]),
            ik: ni(ik[k]),
            margin: nm(margin[k]),
            continuity: nc(cont[k]),
            manipulability: 0.5 * (ns(sigma[k]) + nk(kappa[k])),
            total: 0.0,
        };
        let total = w.grasp * t.grasp
            + w.reach * t.reach
            + w.ik * t.ik
            + w.margin * t.margin
            + w.continuity * t.continuity
            + w.manipulability * t.manipulability;
        cands[i].score = Some(total);
        cands[i].score_terms = Some(ScoreTerms { total, ..t });
        // Strictly greater: equal scores keep the lower id (survivors are in id order).
        if best.is_none_or(|(b, _)| total > b) {
            best = Some((total, i));
        }
    }
    best.map(|(_, i)| i)
}
