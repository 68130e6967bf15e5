//! Which link pairs are never checked, computed the way MoveIt's setup assistant does
//! (`moveit_setup_srdf_plugins` "Self-Collisions"):
//!
//! 1. **Adjacent**: a link and its parent in the URDF tree (links without collision geometry
//!    are skipped: their children count as adjacent to the nearest ancestor with geometry).
//! 2. **Default**: pairs in contact (signed distance < [`CONTACT_TOL`]) in the default configuration
//!    ([`default_configuration`]: every joint at 0, or at the middle of its limits when 0 is
//!    outside them, as MoveIt's `setToDefaultValues`).
//! 3. **Always**: pairs in contact in every one of [`SAMPLES`] seeded random configurations.
//! 4. **Never**: pairs in contact in none of them.
//!
//! Every other pair of links with geometry is checked. Contact in the samples is signed distance
//! below [`CONTACT_TOL`] (1 µm), as MoveIt's contact test (no padding), so a pair that only comes *near* in the samples is disabled
//! as "never"; the margins of the gate's `collision` stage apply to the enabled pairs. The
//! samples are seeded ([`SEED`]), so the list is the same on every machine and thread count.
//! Settings can replace rules 2–4 with their own list (`collision.disabled_pairs`).

use std::collections::BTreeMap;

use serde::Serialize;

use super::check::{bodies_separation, place};
use super::{GeometryData, GeometryModel};
use crate::robot::{Data, Model};

/// Random configurations sampled (MoveIt's default sampling density).
pub const SAMPLES: usize = 10_000;
/// Contact tolerance (m): a pair closer than this is in contact (bodies that touch exactly, e.g.
/// a gripper mounted on a flange, give distances of ±1e-17).
pub const CONTACT_TOL: f64 = 1e-6;
/// Seed of the samples.
pub const SEED: u64 = 0xC011_1DE5;

/// Why a pair is not checked.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DisabledReason {
    /// Parent and child links.
    Adjacent,
    /// In contact in the default configuration.
    Default,
    /// In contact in every sample.
    Always,
    /// In contact in no sample.
    Never,
    /// Named in the settings' `collision.disabled_pairs`.
    Settings,
}

impl DisabledReason {
    /// The reason as written in files.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Adjacent => "adjacent",
            Self::Default => "default",
            Self::Always => "always",
            Self::Never => "never",
            Self::Settings => "settings",
        }
    }
}

/// A disabled link pair (`a` before `b` in link order).
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct DisabledPair {
    /// First link.
    pub a: String,
    /// Second link.
    pub b: String,
    /// Why.
    pub reason: DisabledReason,
}

/// The disabled pairs and the pairs left to check, as link-index pairs.
#[derive(Clone, Debug, Default, Serialize)]
pub struct AllowedPairs {
    /// Disabled link pairs with their reasons, in link order.
    pub disabled: Vec<DisabledPair>,
    /// Link pairs (link names) that are checked.
    pub checked: Vec<[String; 2]>,
    /// Samples used for rules 3–4.
    pub samples: usize,
    /// Internal: checked pairs as link indices.
    #[serde(skip)]
    pub(crate) checked_idx: Vec<(usize, usize)>,
}

/// MoveIt's default state: 0 where the limits allow it, else the middle of the limits.
pub fn default_configuration(model: &Model) -> Vec<f64> {
    model
        .joints
        .iter()
        .map(|j| {
            if j.wraps() || (j.lower..=j.upper).contains(&0.0) {
                0.0
            } else {
                0.5 * (j.lower + j.upper)
            }
        })
        .collect()
}

/// Links (indices into `model.links`) that have collision bodies, in link order.
pub(crate) fn links_with_bodies(geometry: &GeometryModel) -> Vec<usize> {
    let mut v: Vec<usize> = geometry.bodies.iter().map(|b| b.link_index).collect();
    v.dedup();
    v
}

/// Parent–child pairs, skipping links without geometry.
pub(crate) fn adjacent(model: &Model, geometry: &GeometryModel) -> Vec<(usize, usize)> {
    let with: std::collections::HashSet<usize> = links_with_bodies(geometry).into_iter().collect();
    let mut out = Vec::new();
    for &l in &with {
        let mut p = model.links[l].parent;
        while let Some(pi) = p {
            if with.contains(&pi) {
                out.push((pi.min(l), pi.max(l)));
                break;
            }
            p = model.links[pi].parent;
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}

/// Whether links `a` and `b` are in contact at the placed configuration.
fn in_contact(
    geometry: &GeometryModel,
    data: &GeometryData,
    by_link: &BTreeMap<usize, Vec<usize>>,
    a: usize,
    b: usize,
) -> bool {
    by_link[&a].iter().any(|&i| {
        by_link[&b].iter().any(|&j| {
            bodies_separation(geometry, data, i, j, CONTACT_TOL)
                .is_some_and(|s| s.distance < CONTACT_TOL)
        })
    })
}

/// Computes the disabled pairs of `model` with `geometry`'s bodies (rules 1–4 above; the
/// geometry's own `allowed` is not read).
pub fn compute(model: &Model, geometry: &GeometryModel) -> AllowedPairs {
    use rand::SeedableRng as _;
    let links = links_with_bodies(geometry);
    let mut by_link: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
    for (i, b) in geometry.bodies.iter().enumerate() {
        by_link.entry(b.link_index).or_default().push(i);
    }
    let adjacent = adjacent(model, geometry);
    let mut reasons: BTreeMap<(usize, usize), DisabledReason> = adjacent
        .iter()
        .map(|&p| (p, DisabledReason::Adjacent))
        .collect();
    let mut open: Vec<(usize, usize)> = Vec::new();
    for (x, &a) in links.iter().enumerate() {
        for &b in &links[x + 1..] {
            if !reasons.contains_key(&(a, b)) {
                open.push((a, b));
            }
        }
    }
    let mut data = Data::new(model);
    let mut gdata = GeometryData::new(geometry);
    let mut q = default_configuration(model);
    place(model, geometry, &mut data, &mut gdata, &q);
    open.retain(|&(a, b)| {
        if in_contact(geometry, &gdata, &by_link, a, b) {
            reasons.insert((a, b), DisabledReason::Default);
            false
        } else {
            true
        }
    });
    let mut hits = vec![0usize; open.len()];
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(SEED);
    for _ in 0..SAMPLES {
        model.random_configuration(&mut rng, &mut q);
        place(model, geometry, &mut data, &mut gdata, &q);
        for (h, &(a, b)) in hits.iter_mut().zip(&open) {
            if in_contact(geometry, &gdata, &by_link, a, b) {
                *h += 1;
            }
        }
    }
    let mut checked_idx = Vec::new();
    for (&(a, b), &h) in open.iter().zip(&hits) {
        if h == SAMPLES {
            reasons.insert((a, b), DisabledReason::Always);
        } else if h == 0 {
            reasons.insert((a, b), DisabledReason::Never);
        } else {
            checked_idx.push((a, b));
        }
    }
    let name = |i: usize| model.links[i].name.clone();
    AllowedPairs {
        disabled: reasons
            .iter()
            .map(|(&(a, b), &reason)| DisabledPair {
                a: name(a),
                b: name(b),
                reason,
            })
            .collect(),
        checked: checked_idx
            .iter()
            .map(|&(a, b)| [name(a), name(b)])
            .collect(),
        samples: SAMPLES,
        checked_idx,
    }
}

impl AllowedPairs {
    /// The checked link pairs as link indices (for [`super::CollisionSetup::new`]).
    pub fn checked_links(&self) -> &[(usize, usize)] {
        &self.checked_idx
    }
}
