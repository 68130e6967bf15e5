//! The three-phase split of an object trajectory (Section IV.E): departure (lift-off),
//! transport, target arrival. Boundaries are half-open, as the scene's `task.phase_frames` =
//! `[first transport frame, first arrival frame]`.
//!
//! **Rule** (deterministic, robust to tracking jitter of a few millimetres):
//! 1. Positions are smoothed with a centred moving average over [`SMOOTH`] frames (shrinking at
//!    the ends) and the speed is taken by central differences of the smoothed positions.
//! 2. A *dip* is a frame whose smoothed speed is the minimum over ±[`DIP_HALF`] frames and at most
//!    [`DIP_FRACTION`] of the trajectory's peak speed.
//! 3. The first transport frame is the first dip after the object has risen [`LIFT_M`] (or half
//!    its largest rise, if smaller) above its start height that is at least half as prominent as
//!    the most prominent dip after the rise; the first arrival frame is the most prominent dip
//!    more than [`DIP_HALF`] frames after it. A dip's prominence is how far the speed rises on
//!    both sides, `min(max speed since the previous boundary, max speed after) − its speed`:
//!    the phase boundaries are the deepest pauses, jitter only makes shallow ones. Both must
//!    leave at least [`ARRIVAL_M`] of path to the end.
//! 4. Without such dips (a motion that never pauses) the rise crossing and the last frame with
//!    [`ARRIVAL_M`] of path left are used; the split is then clamped so that every phase has at
//!    least one frame, in order.
//!
//! When the scene gives `task.phase_frames`, those are used, and the distance of the computed
//! split from them is reported.

use serde::{Deserialize, Serialize};

use crate::math::Vec3;

/// Moving-average window (frames).
pub const SMOOTH: usize = 5;
/// Half-width of the neighbourhood in which a dip is a speed minimum (frames).
pub const DIP_HALF: usize = 3;
/// A dip's speed is at most this fraction of the peak speed.
pub const DIP_FRACTION: f64 = 0.35;
/// Rise above the start height that marks lift-off (m).
pub const LIFT_M: f64 = 0.02;
/// Path length that must remain after the first arrival frame (m).
pub const ARRIVAL_M: f64 = 0.02;

/// The three phases.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// Lift-off from the start.
    Departure,
    /// Free motion between.
    Transport,
    /// The final approach and placement.
    TargetArrival,
}

impl Phase {
    /// All phases in order.
    pub const ALL: [Self; 3] = [Self::Departure, Self::Transport, Self::TargetArrival];

    /// The id as written in files.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Departure => "departure",
            Self::Transport => "transport",
            Self::TargetArrival => "target_arrival",
        }
    }

    /// Index 0–2.
    pub fn index(self) -> usize {
        self as usize
    }
}

/// Where the split came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SplitSource {
    /// The scene's `task.phase_frames`.
    Scene,
    /// The rule above, from dips of the speed profile.
    Dips,
    /// The rule's fallback (no pauses in the motion).
    Fallback,
}

/// A phase split: `[first transport frame, first arrival frame]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PhaseSplit {
    /// The split used.
    pub boundaries: [usize; 2],
    /// Where it came from.
    pub source: SplitSource,
    /// The split the rule computes (equal to `boundaries` unless the scene gave its own).
    pub computed: [usize; 2],
    /// How the computed split was found.
    pub computed_source: SplitSource,
    /// `computed − scene` per boundary (frames), when the scene gives `phase_frames`.
    pub offset_from_scene: Option<[i64; 2]>,
    /// Number of frames.
    pub frames: usize,
}

impl PhaseSplit {
    /// The phase of frame `t`.
    pub fn phase_of(&self, t: usize) -> Phase {
        if t < self.boundaries[0] {
            Phase::Departure
        } else if t < self.boundaries[1] {
            Phase::Transport
        } else {
            Phase::TargetArrival
        }
    }

    /// The half-open frame range of `p`.
    pub fn range(&self, p: Phase) -> std::ops::Range<usize> {
        let [a, b] = self.boundaries;
        match p {
            Phase::Departure => 0..a,
            Phase::Transport => a..b,
            Phase::TargetArrival => b..self.frames,
        }
    }
}

fn smooth(p: &[Vec3]) -> Vec<Vec3> {
    let h = SMOOTH / 2;
    (0..p.len())
        .map(|t| {
            let (a, b) = (t.saturating_sub(h), (t + h).min(p.len() - 1));
            let s: Vec3 = p[a..=b].iter().sum();
            s / (b - a + 1) as f64
        })
        .collect()
}

/// Clamps a split so that every phase has at least one frame, in order (n ≥ 3), or the best
/// possible for shorter trajectories.
fn clamp(b: [usize; 2], n: usize) -> [usize; 2] {
    if n < 3 {
        return [1.min(n), n];
    }
    let a = b[0].clamp(1, n - 2);
    let c = b[1].clamp(a + 1, n - 1);
    [a, c]
}

/// Computes the split of the trajectory with positions `p` at times `times`; uses
/// `scene_frames` when given (clamped to the trajectory, which scene validation ensures).
pub fn split(p: &[Vec3], times: &[f64], scene_frames: Option<[usize; 2]>) -> PhaseSplit {
    let n = p.len();
    let (computed, computed_source) = compute(p, times);
    let (boundaries, source) = match scene_frames {
        Some(b) => (clamp(b, n), SplitSource::Scene),
        None => (computed, computed_source),
    };
    PhaseSplit {
        boundaries,
        source,
        computed,
        computed_source,
        offset_from_scene: scene_frames.map(|b| {
            [
                computed[0] as i64 - b[0] as i64,
                computed[1] as i64 - b[1] as i64,
            ]
        }),
        frames: n,
    }
}

fn compute(p: &[Vec3], times: &[f64]) -> ([usize; 2], SplitSource) {
    let n = p.len();
    if n < 3 {
        return (clamp([1, 2], n), SplitSource::Fallback);
    }
    let s = smooth(p);
    let speed: Vec<f64> = (0..n)
        .map(|t| {
            let (a, b) = (t.saturating_sub(1), (t + 1).min(n - 1));
            let dt = times[b] - times[a];
            if dt > 0.0 {
                (s[b] - s[a]).norm() / dt
            } else {
                0.0
            }
        })
        .collect();
    let peak = speed.iter().copied().fold(0.0, f64::max);
    let is_dip = |t: usize| {
        let (a, b) = (t.saturating_sub(DIP_HALF), (t + DIP_HALF).min(n - 1));
        t >= 1
            && t + 1 < n
            && speed[t] <= DIP_FRACTION * peak
            && speed[a..=b].iter().all(|&v| v >= speed[t])
    };
    // Lift-off: the rise above the start height.
    let z0 = s[0].z;
    let max_rise = s.iter().map(|q| q.z - z0).fold(0.0, f64::max);
    let lift = LIFT_M.min(0.5 * max_rise).max(1e-9);
    let risen = (0..n).find(|&t| s[t].z - z0 >= lift).unwrap_or(n / 3);
    // Path remaining to the end, per frame.
    let mut remaining = vec![0.0; n];
    for t in (0..n - 1).rev() {
        remaining[t] = remaining[t + 1] + (s[t + 1] - s[t]).norm();
    }
    let last_with_path = (0..n)
        .rev()
        .find(|&t| remaining[t] >= ARRIVAL_M)
        .unwrap_or(2 * n / 3);
    // Prominence of a dip at t after `from`: how far the speed rises on both sides of it,
    // min(max speed in [from, t], max speed in [t, n)) − speed at t. The phase boundaries are
    // the deepest pauses; jitter makes shallow dips inside a slow phase.
    let mut suffix_max = vec![0.0_f64; n + 1];
    for t in (0..n).rev() {
        suffix_max[t] = suffix_max[t + 1].max(speed[t]);
    }
    let prominence = |from: usize, t: usize| {
        let before = speed[from..=t].iter().copied().fold(0.0, f64::max);
        before.min(suffix_max[t]) - speed[t]
    };
    let dips = |from: usize, start: usize| -> Vec<(usize, f64)> {
        (start..n)
            .filter(|&t| is_dip(t) && remaining[t] >= ARRIVAL_M)
            .map(|t| (t, prominence(from, t)))
            .collect()
    };
    let top = |d: &[(usize, f64)]| d.iter().map(|x| x.1).fold(0.0, f64::max);
    // Lift-off ends at the first pause at least half as deep as the deepest one after it;
    // arrival starts at the deepest pause after that.
    let after_rise = dips(0, risen);
    let first = after_rise
        .iter()
        .find(|d| d.1 >= 0.5 * top(&after_rise) && d.1 > 0.0)
        .map(|d| d.0);
    let second = first.and_then(|f| {
        let d = dips(f, f + DIP_HALF + 1);
        let best = top(&d);
        d.iter().find(|x| x.1 == best && best > 0.0).map(|x| x.0)
    });
    match (first, second) {
        (Some(a), Some(b)) => (clamp([a, b], n), SplitSource::Dips),
        (a, b) => (
            clamp([a.unwrap_or(risen), b.unwrap_or(last_with_path)], n),
            SplitSource::Fallback,
        ),
    }
}
