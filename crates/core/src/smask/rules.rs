//! Projection onto the levels and the paper's phase rules, applied to every provider's proposal
//! (labels included): proposed → projected → validated, with every change reported.
//!
//! | rule | phase | condition | change |
//! | --- | --- | --- | --- |
//! | `departure_translation` | departure | max(Tx, Ty, Tz) < 0.8 | raise the translation axis of largest departure displacement (Tz on a tie) to 0.8 |
//! | `transport_free` | transport | none | none (any level is allowed) |
//! | `arrival_placement` | target_arrival | any of Tx, Ty, Tz < 0.8 | raise each to 0.8 (placement position is preserved) |
//! | `arrival_rotations` | target_arrival | none | rotations keep the provider's levels |

use serde::{Deserialize, Serialize};

use super::mask::{AXES, CRITICAL, PhaseMask, RuleFired, project};
use super::phases::Phase;
use super::stats::TrajectoryStats;

/// The outcome of validation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Validated {
    /// As proposed.
    pub proposed: PhaseMask,
    /// Projected onto the levels.
    pub projected: PhaseMask,
    /// After the rules.
    pub validated: PhaseMask,
    /// What the rules changed.
    pub rules_fired: Vec<RuleFired>,
    /// Cells the projection moved (phase.axis: from → to).
    pub projections: Vec<RuleFired>,
}

/// Projects and validates `proposed`; an out-of-range value is an error naming `phase.axis`.
/// The error is `(phase.axis, message)`.
pub fn validate(
    proposed: &PhaseMask,
    stats: &TrajectoryStats,
) -> Result<Validated, (String, String)> {
    let mut projections = Vec::new();
    let mut rows = proposed.to_rows();
    for (p, row) in Phase::ALL.iter().zip(rows.iter_mut()) {
        for (k, v) in row.iter_mut().enumerate() {
            let l = project(*v).map_err(|e| (format!("{}.{}", p.as_str(), AXES[k]), e))?;
            if l != *v {
                projections.push(RuleFired {
                    rule: "projection".into(),
                    phase: p.as_str().into(),
                    axis: AXES[k].into(),
                    from: *v,
                    to: l,
                });
            }
            *v = l;
        }
    }
    let projected = PhaseMask::from_rows(rows);
    let mut fired = Vec::new();
    let mut raise = |rows: &mut [[f64; 6]; 3], rule: &str, p: Phase, k: usize| {
        let from = rows[p.index()][k];
        if from < CRITICAL {
            rows[p.index()][k] = CRITICAL;
            fired.push(RuleFired {
                rule: rule.into(),
                phase: p.as_str().into(),
                axis: AXES[k].into(),
                from,
                to: CRITICAL,
            });
        }
    };
    // departure_translation
    let dep = rows[Phase::Departure.index()];
    if dep[..3].iter().all(|&v| v < CRITICAL) {
        let d = stats.departure.displacement_m.map(f64::abs);
        // Largest displacement; Tz on a tie.
        let k = if d[2] >= d[0] && d[2] >= d[1] {
            2
        } else if d[0] >= d[1] {
            0
        } else {
            1
        };
        raise(&mut rows, "departure_translation", Phase::Departure, k);
    }
    // arrival_placement
    for k in 0..3 {
        raise(&mut rows, "arrival_placement", Phase::TargetArrival, k);
    }
    Ok(Validated {
        proposed: *proposed,
        projected,
        validated: PhaseMask::from_rows(rows),
        rules_fired: fired,
        projections,
    })
}
