//! The offline, deterministic S-Mask provider: rules from the trajectory statistics and the
//! instruction's words. Cell by cell (README "S-Mask: the heuristic provider"):
//!
//! - **departure** (lift-off): the translation axis of largest departure displacement 1.0 (the
//!   lift direction, Tz for a lift), the other two 0.8 (lift straight off: sliding along the
//!   support or a neighbour is a contact risk); Rx, Ry 0.8 when the object leaves without
//!   tilting (in-phase rotation variation < 10°; keep it so), else 0.5; Rz 0.5.
//! - **transport** (free motion): Tx, Ty 0.3 (relaxable), Tz 0.5 (clearance above the table);
//!   Rx, Ry 0.5 when the instruction asks to keep the object upright or it may spill (`upright`,
//!   `cup`, `glass`, `liquid`, `water`, `spill`), else 0.3; Rz 0.3.
//! - **target arrival**: translations 1.0 for an insertion (`insert`, `slot`, `hole`, `peg`,
//!   `shelf`), else 0.8, and 1.0 on the axis of largest arrival displacement (the approach
//!   direction); Rx, Ry 1.0 for an insertion (alignment), else 0.8 (set it down flat); Rz 1.0
//!   for a slot (`slot`, `shelf`, `book`: the orientation about the vertical must match), 0.3
//!   for round parts (`peg`, `round`, `cylinder`, `bowl`: yaw is free), else 0.5.

use std::collections::BTreeMap;

use super::mask::{AXES, AxisLevels, PhaseMask};
use super::phases::Phase;
use super::stats::TrajectoryStats;

fn has(text: &str, words: &[&str]) -> Option<String> {
    words
        .iter()
        .find(|w| text.contains(*w))
        .map(|w| (*w).to_owned())
}

fn argmax3(v: [f64; 3]) -> usize {
    if v[2] >= v[0] && v[2] >= v[1] {
        2
    } else if v[0] >= v[1] {
        0
    } else {
        1
    }
}

/// The heuristic's proposal and a note per cell saying why.
pub fn propose(
    stats: &TrajectoryStats,
    instruction: &str,
    task_id: Option<&str>,
) -> (PhaseMask, BTreeMap<String, BTreeMap<String, String>>) {
    let text = format!("{} {}", instruction.to_lowercase(), task_id.unwrap_or(""));
    let insertion = has(&text, &["insert", "slot", "hole", "peg", "shelf"]);
    let spill = has(
        &text,
        &["upright", "cup", "glass", "liquid", "water", "spill"],
    );
    let slot = has(&text, &["slot", "shelf", "book"]);
    let round = has(&text, &["peg", "round", "cylinder", "bowl"]);
    let mut notes: BTreeMap<String, BTreeMap<String, String>> = BTreeMap::new();
    let mut note = |p: Phase, k: usize, s: String| {
        notes
            .entry(p.as_str().into())
            .or_default()
            .insert(AXES[k].into(), s);
    };

    // Departure.
    let d = stats.departure.displacement_m.map(f64::abs);
    let lift_axis = argmax3(d);
    let mut dep = [0.8, 0.8, 0.8, 0.5, 0.5, 0.5];
    dep[lift_axis] = 1.0;
    for (k, dk) in d.iter().enumerate() {
        note(
            Phase::Departure,
            k,
            if k == lift_axis {
                format!("lift direction (departure displacement {dk:.3} m)")
            } else {
                "lift straight off the support".into()
            },
        );
    }
    let tilt = stats.departure.rotation_variation_rad.to_degrees();
    if tilt < 10.0 {
        dep[3] = 0.8;
        dep[4] = 0.8;
    }
    for k in 3..5 {
        note(
            Phase::Departure,
            k,
            format!("in-phase rotation variation {tilt:.1}° (< 10°: keep it level)"),
        );
    }
    note(
        Phase::Departure,
        5,
        "yaw during lift-off is moderately constrained".into(),
    );

    // Transport.
    let mut tra = [0.3, 0.3, 0.5, 0.3, 0.3, 0.3];
    note(Phase::Transport, 0, "free transport: relaxable".into());
    note(Phase::Transport, 1, "free transport: relaxable".into());
    note(Phase::Transport, 2, "keep clearance above the table".into());
    match &spill {
        Some(w) => {
            tra[3] = 0.5;
            tra[4] = 0.5;
            note(Phase::Transport, 3, format!("keep upright (\"{w}\")"));
            note(Phase::Transport, 4, format!("keep upright (\"{w}\")"));
        }
        None => {
            note(Phase::Transport, 3, "free transport: relaxable".into());
            note(Phase::Transport, 4, "free transport: relaxable".into());
        }
    }
    note(Phase::Transport, 5, "free transport: relaxable".into());

    // Target arrival.
    let a = stats.target_arrival.displacement_m.map(f64::abs);
    let approach = argmax3(a);
    let base = if insertion.is_some() { 1.0 } else { 0.8 };
    let mut arr = [base, base, base, 0.8, 0.8, 0.5];
    arr[approach] = 1.0;
    for (k, ak) in a.iter().enumerate() {
        let why = match &insertion {
            Some(w) => format!("insertion (\"{w}\"): position is critical"),
            None => "placement position is preserved".into(),
        };
        let why = if k == approach {
            format!("{why}; approach direction (arrival displacement {ak:.3} m)")
        } else {
            why
        };
        note(Phase::TargetArrival, k, why);
    }
    if let Some(w) = &insertion {
        arr[3] = 1.0;
        arr[4] = 1.0;
        note(
            Phase::TargetArrival,
            3,
            format!("alignment for the insertion (\"{w}\")"),
        );
        note(
            Phase::TargetArrival,
            4,
            format!("alignment for the insertion (\"{w}\")"),
        );
    } else {
        note(Phase::TargetArrival, 3, "set it down flat".into());
        note(Phase::TargetArrival, 4, "set it down flat".into());
    }
    if let Some(w) = &slot {
        arr[5] = 1.0;
        note(
            Phase::TargetArrival,
            5,
            format!("orientation about the vertical must match (\"{w}\")"),
        );
    } else if let Some(w) = &round {
        arr[5] = 0.3;
        note(
            Phase::TargetArrival,
            5,
            format!("round part (\"{w}\"): yaw is free"),
        );
    } else {
        note(
            Phase::TargetArrival,
            5,
            "yaw at placement moderately constrained".into(),
        );
    }
    (
        PhaseMask {
            departure: AxisLevels::from_array(dep),
            transport: AxisLevels::from_array(tra),
            target_arrival: AxisLevels::from_array(arr),
        },
        notes,
    )
}
