//! Method selection (Section V's methods): which candidate each method executes, and the rule
//! it followed, from the gate's candidate traces and the best execution-suitability score
//! (Eq. 20–21).

use super::candidate::CandidateTrace;
use super::stage::StageId;
use super::trace::Method;

/// The candidate `method` selects among `cands`, and the rule, in words. `best_scored` is the
/// surviving candidate with the highest score (Eq. 21), as [`super::score::score_survivors`]
/// found it.
///
/// - M0: the highest-confidence grasp, whatever the gate says.
/// - M1: among the IK-valid candidates (start, end and full IK), the lowest accumulated residual.
/// - M2, M3, no-smask: `best_scored`.
pub fn select(
    method: Method,
    cands: &[CandidateTrace],
    best_scored: Option<usize>,
) -> (Option<usize>, String) {
    match method {
        Method::M0 => (
            cands
                .iter()
                .fold(None::<&CandidateTrace>, |b, c| match b {
                    Some(b) if b.confidence >= c.confidence => Some(b),
                    _ => Some(c),
                })
                .map(|c| c.id),
            "M0: the highest-confidence grasp, executed directly (gate verdicts recorded, not applied)".to_owned(),
        ),
        Method::M1 => {
            let ik_ok = |c: &CandidateTrace| {
                [StageId::StartIk, StageId::EndIk, StageId::FullIk]
                    .iter()
                    .all(|st| c.stages.iter().any(|r| r.stage == *st && r.passed))
            };
            (
                cands
                    .iter()
                    .filter(|c| ik_ok(c))
                    .fold(None::<&CandidateTrace>, |b, c| match b {
                        Some(b) if b.features.ik_residual_sum <= c.features.ik_residual_sum => Some(b),
                        _ => Some(c),
                    })
                    .map(|c| c.id),
                "M1 Full-Traj. IK: the IK-valid candidate (start, end and full IK) with the lowest accumulated residual sum_t (pos/l0 + rot)".to_owned(),
            )
        }
        Method::M2 => (
            best_scored,
            "M2: reachability gate, then the maximum execution-suitability score (Eq. 20-21)".to_owned(),
        ),
        Method::M3 => (
            best_scored,
            "M3: reachability gate and score (as M2), then S-Mask-constrained manipulability refinement".to_owned(),
        ),
        Method::NoSmask => (
            best_scored,
            "no-smask: reachability gate and score (as M2), then refinement with every mask cell 0".to_owned(),
        ),
    }
}
