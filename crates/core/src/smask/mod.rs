//! The S-Mask (Section IV.E, Eq. 12–13 and 22), its offline parts: the phase split of the object
//! trajectory (in [`crate::scene::phases`]), its statistics, the provider interface
//! ([`MaskProvider`]) with the offline heuristic and label files, projection onto the levels and
//! the phase rules, per-frame bounds, and agreement metrics. The VLM provider (prompt and HTTP
//! client) is the `physv2a-vlm` crate. Below `plan` in the data flow: it reads a scene and
//! returns data, and names nothing of `plan`.

pub mod agree;
pub mod heuristic;
pub mod mask;
pub mod rules;
pub mod settings;
pub mod stats;

/// The phase split lives with the scene (the collision stage uses it too); re-exported here.
pub use crate::scene::phases;

pub use mask::{AXES, LEVELS, MaskFile, PhaseMask, Provider, RuleFired, project};
pub use phases::{Phase, PhaseSplit, SplitSource};
pub use settings::{ProviderChoice, SmaskSettings, VlmSettings};
pub use stats::{MotionStats, TrajectoryStats};

use crate::scene::Scene;
use crate::{Error, Result};

/// The phase split and statistics of a scene's object trajectory.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Analysis {
    /// The split used.
    pub split: PhaseSplit,
    /// Global and per-phase statistics under it.
    pub stats: TrajectoryStats,
}

/// Splits the scene's object trajectory into phases and computes the statistics.
pub fn analyse(scene: &Scene) -> Analysis {
    let pos: Vec<crate::math::Vec3> = scene.object.iter().map(|p| p.pos).collect();
    let split = phases::split(&pos, &scene.times, scene.file.task.phase_frames);
    let stats = stats::trajectory_stats(&scene.object, &scene.times, &split);
    Analysis { split, stats }
}

/// The current time (RFC 3339, UTC), for `created` fields.
pub fn now_rfc3339() -> String {
    jiff::Timestamp::now()
        .round(jiff::Unit::Second)
        .map_or_else(|_| String::new(), |t| t.to_string())
}

/// Validates `proposed` and builds the mask file with its provenance; also returns the cells
/// the projection moved.
fn finish(
    scene_id: &str,
    a: Option<&Analysis>,
    provider: Provider,
    proposed: &PhaseMask,
    src: &str,
) -> Result<(MaskFile, Vec<RuleFired>)> {
    let still = stats::motion_stats(&[], &[]);
    let none = TrajectoryStats {
        global: still.clone(),
        departure: still.clone(),
        transport: still.clone(),
        target_arrival: still,
    };
    let st = a.map_or(&none, |a| &a.stats);
    let v = rules::validate(proposed, st)
        .map_err(|(field, msg)| Error::invalid(src, format!("phases.{field}"), msg))?;
    let f = MaskFile {
        scene: scene_id.to_owned(),
        provider,
        annotator: None,
        run: 0,
        phases: v.validated,
        proposed: Some(v.proposed),
        projected: Some(v.projected),
        rules_fired: v.rules_fired,
        model: None,
        endpoint: None,
        prompt_sha256: None,
        raw_reply: None,
        notes: Default::default(),
        created: Some(now_rfc3339()),
        phase_frames: a.map(|a| a.split.boundaries),
    };
    Ok((f, v.projections))
}

/// What a provider proposes, before projection and the rules, with its provenance.
#[derive(Clone, Debug, PartialEq)]
pub struct Proposal {
    /// Values in [0, 1], not yet projected.
    pub mask: PhaseMask,
    /// Why, per cell (phase → axis → text).
    pub notes: std::collections::BTreeMap<String, std::collections::BTreeMap<String, String>>,
    /// Provider id.
    pub provider: Provider,
    /// Annotator, for label files.
    pub annotator: Option<String>,
    /// Run number.
    pub run: u64,
    /// Model (VLM).
    pub model: Option<String>,
    /// Endpoint without credentials (VLM).
    pub endpoint: Option<String>,
    /// Prompt hash (VLM).
    pub prompt_sha256: Option<String>,
    /// The reply as received (VLM).
    pub raw_reply: Option<String>,
    /// Creation time kept from a label file.
    pub created: Option<String>,
}

impl Proposal {
    /// A proposal of `mask` by `provider`, with no provenance yet.
    pub fn new(provider: Provider, mask: PhaseMask) -> Self {
        Self {
            mask,
            notes: Default::default(),
            provider,
            annotator: None,
            run: 0,
            model: None,
            endpoint: None,
            prompt_sha256: None,
            raw_reply: None,
            created: None,
        }
    }
}

/// An S-Mask provider: proposes a mask for a scene from its analysis. Projection and the rules
/// are applied by [`suggest`], the same for every provider.
pub trait MaskProvider {
    /// Where errors in the proposal are reported (a file, an endpoint).
    fn source(&self) -> String;
    /// The proposal.
    fn propose(&self, scene: &Scene, a: &Analysis) -> Result<Proposal>;
}

/// The offline rules of [`heuristic`].
#[derive(Clone, Copy, Debug, Default)]
pub struct HeuristicProvider;

impl MaskProvider for HeuristicProvider {
    fn source(&self) -> String {
        "heuristic".into()
    }

    fn propose(&self, scene: &Scene, a: &Analysis) -> Result<Proposal> {
        let (mask, notes) = heuristic::propose(
            &a.stats,
            &scene.file.task.instruction,
            scene.file.task.id.as_deref(),
        );
        Ok(Proposal {
            notes,
            ..Proposal::new(Provider::Heuristic, mask)
        })
    }
}

/// A label file (by hand, an annotator or another tool) for the scene it names.
#[derive(Clone, Copy, Debug)]
pub struct LabelsProvider<'a> {
    /// The file.
    pub file: &'a MaskFile,
    /// Its path, for errors.
    pub src: &'a str,
}

impl MaskProvider for LabelsProvider<'_> {
    fn source(&self) -> String {
        self.src.to_owned()
    }

    fn propose(&self, scene: &Scene, _: &Analysis) -> Result<Proposal> {
        let l = self.file;
        if l.scene != scene.id {
            return Err(Error::invalid(
                self.src,
                "scene",
                format!("\"{}\" is not the scene \"{}\"", l.scene, scene.id),
            ));
        }
        Ok(Proposal {
            notes: l.notes.clone(),
            annotator: l.annotator.clone(),
            run: l.run,
            model: l.model.clone(),
            endpoint: l.endpoint.clone(),
            prompt_sha256: l.prompt_sha256.clone(),
            raw_reply: l.raw_reply.clone(),
            created: l.created.clone(),
            ..Proposal::new(l.provider, l.phases)
        })
    }
}

/// Analyses the scene, asks `provider`, projects and validates the proposal, and returns the mask
/// file with its provenance (proposed → projected → validated, rules fired).
pub fn suggest(provider: &dyn MaskProvider, scene: &Scene) -> Result<MaskFile> {
    let a = analyse(scene);
    let p = provider.propose(scene, &a)?;
    let (mut f, _) = finish(&scene.id, Some(&a), p.provider, &p.mask, &provider.source())?;
    f.annotator = p.annotator;
    f.run = p.run;
    f.model = p.model;
    f.endpoint = p.endpoint;
    f.prompt_sha256 = p.prompt_sha256;
    f.raw_reply = p.raw_reply;
    f.notes = p.notes;
    f.created = p.created.or(f.created);
    Ok(f)
}

/// The heuristic provider's validated mask for `scene`.
pub fn suggest_heuristic(scene: &Scene) -> Result<MaskFile> {
    suggest(&HeuristicProvider, scene)
}

/// A label file, projected and validated: its `phases` become `proposed`, the rules' corrections
/// are reported, and its provider, annotator, run, notes and creation time are kept. With a
/// scene, a file for another scene is refused and the rules read the scene's motion; without
/// one, the departure rule raises Tz. Also returns the cells the projection moved.
pub fn validate_labels(
    scene: Option<&Scene>,
    labels: &MaskFile,
    src: &str,
) -> Result<(MaskFile, Vec<RuleFired>)> {
    if let Some(sc) = scene
        && labels.scene != sc.id
    {
        return Err(Error::invalid(
            src,
            "scene",
            format!("\"{}\" is not the scene \"{}\"", labels.scene, sc.id),
        ));
    }
    let a = scene.map(analyse);
    let (mut f, proj) = finish(
        &labels.scene,
        a.as_ref(),
        labels.provider,
        &labels.phases,
        src,
    )?;
    f.annotator = labels.annotator.clone();
    f.run = labels.run;
    f.notes = labels.notes.clone();
    f.created = labels.created.clone().or(f.created);
    f.phase_frames = f.phase_frames.or(labels.phase_frames);
    Ok((f, proj))
}

/// A label file for `scene` through [`LabelsProvider`].
pub fn from_labels(scene: &Scene, labels: &MaskFile, src: &str) -> Result<MaskFile> {
    suggest(&LabelsProvider { file: labels, src }, scene)
}

/// The S-Mask as the trace holds it: the mask file (validated values and provenance), the
/// phase split and statistics it was validated against, and the per-frame bounds
/// `b^max (1 − s)` (Eq. 13), base frame, `[Tx, Ty, Tz]` in m then `[Rx, Ry, Rz]` in rad.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SmaskTrace {
    /// The mask file.
    pub mask: MaskFile,
    /// The phase split.
    pub split: PhaseSplit,
    /// The statistics.
    pub stats: TrajectoryStats,
    /// `b^max` used.
    pub b_max: [f64; 6],
    /// Bounds per frame.
    pub bounds: Vec<[f64; 6]>,
}

impl SmaskTrace {
    /// For `mask` (already validated for `scene`) with `b_max`.
    pub fn new(scene: &Scene, mask: MaskFile, b_max: [f64; 6]) -> Self {
        let a = analyse(scene);
        let bounds = mask.phases.bounds(&a.split, &b_max);
        Self {
            mask,
            split: a.split,
            stats: a.stats,
            b_max,
            bounds,
        }
    }
}
