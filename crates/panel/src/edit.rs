//! What the panel edits, its undo/redo history, and the difference between two runs. Pure data
//! (no egui types), so it is tested without a window.

use serde::{Deserialize, Serialize};

use physv2a_core::plan::{Method, Settings, Trace};
use physv2a_core::smask::{MaskFile, PhaseMask};

/// Everything the user can change between runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EditState {
    /// Settings (thresholds, τ, `b^max`, refinement weights …).
    pub settings: Settings,
    /// Method.
    pub method: Method,
    /// The S-Mask as loaded or proposed (`None`: no mask; m3 then uses the heuristic one).
    pub mask: Option<MaskFile>,
    /// Cells the user changed: (phase index, axis index).
    pub changed_cells: Vec<(usize, usize)>,
}

impl EditState {
    /// Sets a mask cell (recording that the user changed it, and the previous value in the
    /// cell's note).
    pub fn set_cell(&mut self, phase: usize, axis: usize, level: f64) {
        let Some(m) = &mut self.mask else { return };
        let mut rows = m.phases.to_rows();
        let old = rows[phase][axis];
        if old == level {
            return;
        }
        rows[phase][axis] = level;
        m.phases = PhaseMask::from_rows(rows);
        let pname = physv2a_core::scene::phases::Phase::ALL[phase]
            .as_str()
            .to_owned();
        let axis_name = physv2a_core::smask::AXES[axis].to_owned();
        m.notes.entry(pname).or_default().insert(
            axis_name,
            format!("edited in the panel (provider value {old})"),
        );
        if !self.changed_cells.contains(&(phase, axis)) {
            self.changed_cells.push((phase, axis));
        }
    }
}

/// Undo/redo stacks of whole edit states.
#[derive(Clone, Debug, Default)]
pub struct History {
    undo: Vec<EditState>,
    redo: Vec<EditState>,
}

impl History {
    /// Records `before` as the state to return to; clears the redo stack.
    pub fn push(&mut self, before: EditState) {
        if self.undo.last() != Some(&before) {
            self.undo.push(before);
        }
        self.redo.clear();
    }

    /// Steps back; true when something changed.
    pub fn undo(&mut self, cur: &mut EditState) -> bool {
        match self.undo.pop() {
            Some(prev) => {
                self.redo.push(std::mem::replace(cur, prev));
                true
            }
            None => false,
        }
    }

    /// Steps forward again; true when something changed.
    pub fn redo(&mut self, cur: &mut EditState) -> bool {
        match self.redo.pop() {
            Some(next) => {
                self.undo.push(std::mem::replace(cur, next));
                true
            }
            None => false,
        }
    }

    /// Depths (undo, redo).
    pub fn depths(&self) -> (usize, usize) {
        (self.undo.len(), self.redo.len())
    }
}

/// A value within 10 % of its threshold (on either side).
pub fn near_miss(value: f64, threshold: f64) -> bool {
    value.is_finite() && threshold.is_finite() && (value - threshold).abs() <= 0.1 * threshold.abs()
}

/// How a re-run changed the result.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RunDiff {
    /// Per funnel stage: remaining before → after.
    pub funnel: Vec<(String, usize, usize)>,
    /// Candidates whose verdict changed: (id, before, after).
    pub changed: Vec<(usize, String, String)>,
    /// Selected candidate before → after.
    pub selected: (Option<usize>, Option<usize>),
    /// Mean position adjustment (mm) before → after.
    pub pos_adj_mm: (Option<f64>, Option<f64>),
    /// Mean rotation adjustment (°) before → after.
    pub rot_adj_deg: (Option<f64>, Option<f64>),
    /// Minimum σ_min of the executed trajectory before → after.
    pub min_sigma_min: (Option<f64>, Option<f64>),
}

fn verdict_text(c: &physv2a_core::plan::CandidateTrace) -> String {
    match c.verdict.stage() {
        None => "passed".into(),
        Some(s) => format!("rejected at {s}"),
    }
}

/// The difference between the previous and the new trace of the same scene.
pub fn diff(old: &Trace, new: &Trace) -> RunDiff {
    let funnel = new
        .funnel
        .iter()
        .map(|f| {
            let before = old
                .funnel
                .iter()
                .find(|o| o.stage == f.stage)
                .map_or(0, |o| o.remaining);
            (f.stage.clone(), before, f.remaining)
        })
        .collect();
    let changed = old
        .candidates
        .iter()
        .zip(&new.candidates)
        .filter(|(a, b)| a.verdict.stage() != b.verdict.stage())
        .map(|(a, b)| (a.id, verdict_text(a), verdict_text(b)))
        .collect();
    RunDiff {
        funnel,
        changed,
        selected: (old.selected, new.selected),
        pos_adj_mm: (
            old.metrics.map(|m| m.pos_adj_mm),
            new.metrics.map(|m| m.pos_adj_mm),
        ),
        rot_adj_deg: (
            old.metrics.map(|m| m.rot_adj_deg),
            new.metrics.map(|m| m.rot_adj_deg),
        ),
        min_sigma_min: (
            old.metrics.map(|m| m.min_sigma_min),
            new.metrics.map(|m| m.min_sigma_min),
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn undo_and_redo_walk_the_history() {
        let a = EditState {
            settings: Settings::default(),
            method: Method::M2,
            mask: None,
            changed_cells: Vec::new(),
        };
        let mut cur = a.clone();
        let mut h = History::default();
        h.push(cur.clone());
        cur.settings.sigma_min_safe = 0.1;
        h.push(cur.clone());
        cur.method = Method::M3;
        assert!(h.undo(&mut cur));
        assert_eq!(cur.settings.sigma_min_safe, 0.1);
        assert_eq!(cur.method, Method::M2);
        assert!(h.undo(&mut cur));
        assert_eq!(cur, a);
        assert!(!h.undo(&mut cur));
        assert!(h.redo(&mut cur));
        assert!(h.redo(&mut cur));
        assert_eq!(cur.method, Method::M3);
        assert!(!h.redo(&mut cur));
    }

    #[test]
    fn near_misses_are_within_ten_percent() {
        assert!(near_miss(0.028, 0.03));
        assert!(near_miss(215.0, 200.0));
        assert!(!near_miss(0.02, 0.03));
        assert!(!near_miss(f64::INFINITY, 200.0));
    }
}
