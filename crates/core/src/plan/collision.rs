//! The gate's `collision` stage: self-collision, arm–table and held-object contact along a
//! joint trajectory (the paper's stated limitation: its gate is a kinematic feasibility set,
//! not a collision-free one).
//!
//! Per waypoint, the closest pair by *clearance* (signed distance minus the distance the pair
//! must keep) over the enabled robot pairs ([`GeometryModel::allowed_collisions`] or the
//! settings' `collision.disabled_pairs`), every moving body against the table half-space
//! `z ≥ table_z`, and — when the scene gives the object's geometry (schema 2) — the held object,
//! attached rigidly to the TCP from the grasp frame on, against the arm (not the tool bodies
//! that hold it) and the table.
//!
//! **Contact the task implies** is allowed: during departure and target arrival (the S-Mask's
//! phase split, [`crate::scene::phases`]) the tool bodies and the object only have to stay above
//! `−table_margin_m` (they rest on, or reach down to, the table at the grasp and at placement);
//! during arrival at a hole or a slot the object is not checked against the table at all (the
//! task puts it below the table plane). Everything else keeps `table_margin_m` from the table and
//! `self_margin_m` from other bodies.

use std::sync::Arc;

use super::candidate::{CollisionTrace, CollisionWitness};
use super::settings::Settings;
use crate::math::Pose;
use crate::math::spline::JointSpline;
use crate::robot::collision::sweep::{SegmentStart, SweepRadii, SweepScratch, sweep_segment};
use crate::robot::collision::{
    Closest, CollisionSetup, FrameRule, GeometryData, GeometryModel, HeldObject, Party, any_below,
    closest, place, place_after_fk,
};
use crate::robot::{Data, Model};
use crate::scene::Scene;
use crate::scene::phases::{Phase, PhaseSplit};
use crate::scene::{ObjectFile, RegionKind, Shape};
use crate::{Error, Result};

/// The frames of a closest pair's robot bodies (`None` for the object and the table).
type BodyPoses = [Option<[f64; 7]>; 2];

/// What the stage reads for one scene (shared by every candidate).
#[derive(Clone, Debug)]
pub struct CollisionContext {
    /// Enabled pairs, table and margins.
    pub setup: CollisionSetup,
    /// The phase split of the object trajectory.
    pub split: PhaseSplit,
    /// The object's geometry, when the scene gives it.
    pub object: Option<ObjectFile>,
    /// The task places the object below the table plane (a hole or a slot).
    pub sinks: bool,
    /// Body labels (`link` or `link[k]`).
    pub labels: Vec<String>,
    /// The robot's geometry.
    pub geometry: Arc<GeometryModel>,
    /// How deep the held object may press into its region's furniture during arrival (m).
    pub region_contact: f64,
    /// Check between waypoints too (`collision.swept`).
    pub swept: bool,
    /// The waypoints' times (s): the path model's knots.
    pub times: Vec<f64>,
}

/// What one trajectory's collision checks reuse from waypoint to waypoint: the held object and
/// the geometry scratch ([`CollisionContext::probe`]).
#[derive(Clone, Debug)]
pub struct CollisionProbe {
    /// The held object, when the scene gives its geometry.
    pub held: Option<HeldObject>,
    gdata: GeometryData,
}

impl CollisionProbe {
    /// The closest pair under `setup` and `rule` for the configuration of the last FK in
    /// `data`.
    pub fn closest_after_fk(
        &mut self,
        geometry: &GeometryModel,
        setup: &CollisionSetup,
        rule: &FrameRule,
        data: &Data,
    ) -> Option<Closest> {
        place_after_fk(geometry, data, &mut self.gdata);
        closest(
            geometry,
            setup,
            self.held.as_ref(),
            rule,
            data,
            &mut self.gdata,
        )
    }

    /// Whether no pair is closer than its requirement, for the configuration of the last FK
    /// in `data`: [`Self::closest_after_fk`]`.is_none_or(|c| c.clearance() >= 0.0)` as a
    /// decision query, which does not measure the pairs its bounds certify.
    pub fn free_after_fk(
        &mut self,
        geometry: &GeometryModel,
        setup: &CollisionSetup,
        rule: &FrameRule,
        data: &Data,
    ) -> bool {
        place_after_fk(geometry, data, &mut self.gdata);
        any_below(
            geometry,
            setup,
            self.held.as_ref(),
            rule,
            data,
            &mut self.gdata,
            0.0,
        )
        .is_none()
    }
}

/// The checked link pairs: every pair of links with geometry, minus the adjacent ones, minus
/// the settings' list (when given) or the computed default/always/never list.
fn checked_links(
    model: &Model,
    geometry: &GeometryModel,
    settings: &Settings,
    src: &str,
) -> Result<Vec<(usize, usize)>> {
    let allowed = geometry.allowed_collisions();
    let Some(list) = &settings.collision.disabled_pairs else {
        return Ok(allowed.checked_links().to_vec());
    };
    let with = crate::robot::collision::allowed::links_with_bodies(geometry);
    let index = |i: usize, name: &str| -> Result<usize> {
        match model.links.iter().position(|l| l.name == name) {
            Some(l) if with.contains(&l) => Ok(l),
            Some(_) => Err(Error::invalid(
                src,
                format!("collision.disabled_pairs[{i}]"),
                format!("link \"{name}\" has no collision geometry"),
            )),
            None => Err(Error::invalid(
                src,
                format!("collision.disabled_pairs[{i}]"),
                format!("link \"{name}\" is not a link of robot {}", model.origin),
            )),
        }
    };
    let mut off = Vec::with_capacity(list.len());
    for (i, [a, b]) in list.iter().enumerate() {
        let (a, b) = (index(i, a)?, index(i, b)?);
        off.push((a.min(b), a.max(b)));
    }
    let adjacent = crate::robot::collision::allowed::adjacent(model, geometry);
    let mut out = Vec::new();
    for (x, &a) in with.iter().enumerate() {
        for &b in &with[x + 1..] {
            if !adjacent.contains(&(a, b)) && !off.contains(&(a, b)) {
                out.push((a, b));
            }
        }
    }
    Ok(out)
}

/// Whether the settings turn obstacle `id` off (`collision.obstacles` off, or the id in
/// `collision.disabled_obstacles`; a decomposed mesh's parts `<id>#k` go with `<id>`).
pub(crate) fn disabled(settings: &Settings, id: &str) -> bool {
    let c = &settings.collision;
    let base = id.split_once('#').map_or(id, |(b, _)| b);
    !c.obstacles || c.disabled_obstacles.iter().any(|d| d == id || d == base)
}

/// The scene's obstacles the gate checks: none with `collision.obstacles` off, else all but the
/// ids in `collision.disabled_obstacles` (a decomposed mesh's parts `<id>#k` go with `<id>`;
/// point clouds by their id). An id the scene does not have is bad input naming the settings
/// entry.
pub(crate) fn checked_obstacles(
    scene: &Scene,
    settings: &Settings,
    src: &str,
) -> Result<Vec<crate::robot::collision::Obstacle>> {
    let c = &settings.collision;
    if !c.obstacles {
        return Ok(Vec::new());
    }
    let base = |id: &str| id.split_once('#').map_or(id, |(b, _)| b).to_owned();
    let mut ids: Vec<String> = scene.obstacles.iter().map(|o| base(&o.id)).collect();
    ids.dedup();
    ids.extend(scene.clouds.iter().map(|c| c.id.clone()));
    for (i, id) in c.disabled_obstacles.iter().enumerate() {
        if !ids.iter().any(|o| o == id) && !scene.obstacles.iter().any(|o| o.id == *id) {
            return Err(Error::invalid(
                src,
                format!("collision.disabled_obstacles[{i}]"),
                format!(
                    "\"{id}\" is not an obstacle of scene {} (it has: {})",
                    scene.id,
                    if ids.is_empty() {
                        "none".to_owned()
                    } else {
                        ids.join(", ")
                    }
                ),
            ));
        }
    }
    Ok(scene
        .obstacles
        .iter()
        .filter(|o| !disabled(settings, &o.id))
        .cloned()
        .collect())
}

impl CollisionContext {
    /// The stage's context for `scene`, or `None` when `collision_stage` is off: the scene's
    /// obstacles and its point clouds (filtered with the robot at `home`, the IK home;
    /// [`super::cloud`]). `src` names the settings in errors (an unknown link in
    /// `collision.disabled_pairs`).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        model: &Model,
        geometry: &Arc<GeometryModel>,
        settings: &Settings,
        scene: &Scene,
        table_z: f64,
        home: &[f64],
        src: &str,
    ) -> Result<Option<Self>> {
        if !settings.collision_stage {
            return Ok(None);
        }
        let checked = checked_links(model, geometry, settings, src)?;
        let c = &settings.collision;
        let mut obstacles = checked_obstacles(scene, settings, src)?;
        obstacles.extend(
            super::cloud::cloud_obstacles(scene, model, geometry, home, table_z, settings)
                .iter()
                .filter(|o| !disabled(settings, &o.id))
                .cloned(),
        );
        let setup = CollisionSetup::new(
            model,
            geometry,
            &checked,
            table_z,
            c.self_margin_m,
            c.table_margin_m,
        )
        .with_obstacles(obstacles, c.obstacle_margin_m);
        let pos: Vec<_> = scene.object.iter().map(|p| p.pos).collect();
        let split = crate::scene::phases::split(&pos, &scene.times, scene.file.task.phase_frames);
        let sinks = scene
            .file
            .task
            .target
            .as_ref()
            .and_then(|t| t.region.as_ref())
            .is_some_and(|r| matches!(r.kind, RegionKind::Hole | RegionKind::Slot));
        Ok(Some(Self {
            setup,
            split,
            object: scene.file.object.clone(),
            sinks,
            labels: geometry.labels(),
            geometry: Arc::clone(geometry),
            region_contact: c.region_contact_m,
            swept: c.swept,
            times: scene.times.clone(),
        }))
    }

    /// The probe of one trajectory whose grasp puts the TCP at `tcp_from_object` from the object
    /// frame.
    pub fn probe(&self, tcp_from_object: &Pose) -> CollisionProbe {
        CollisionProbe {
            held: self.held(tcp_from_object),
            gdata: GeometryData::new(&self.geometry),
        }
    }

    /// The closest pair at waypoint `t` for the configuration of the last FK in `data`.
    pub fn closest_after_fk(
        &self,
        data: &Data,
        probe: &mut CollisionProbe,
        t: usize,
    ) -> Option<Closest> {
        probe.closest_after_fk(&self.geometry, &self.setup, &self.rule(t), data)
    }

    /// True when no pair at waypoint `t` is closer than its requirement, for the
    /// configuration of the last FK in `data` ([`CollisionProbe::free_after_fk`]).
    pub fn free_after_fk(&self, data: &Data, probe: &mut CollisionProbe, t: usize) -> bool {
        probe.free_after_fk(&self.geometry, &self.setup, &self.rule(t), data)
    }

    /// The table requirements at waypoint `t`.
    pub fn rule(&self, t: usize) -> FrameRule {
        let m = self.setup.table_margin;
        let om = self.setup.obstacle_margin;
        match self.split.phase_of(t) {
            Phase::Transport => FrameRule {
                tool_table: m,
                object_table: Some(m),
                object_region: om,
            },
            Phase::Departure => FrameRule {
                tool_table: -m,
                object_table: Some(-m),
                object_region: om,
            },
            Phase::TargetArrival => FrameRule {
                tool_table: -m,
                object_table: (!self.sinks).then_some(-m),
                object_region: -self.region_contact,
            },
        }
    }

    /// The held object for a grasp whose TCP is `tcp_from_object` from the object frame.
    pub fn held(&self, tcp_from_object: &Pose) -> Option<HeldObject> {
        let o = self.object.as_ref()?;
        Some(match o.shape {
            Shape::Box => HeldObject::cuboid(o.size_m, *tcp_from_object),
            Shape::Cylinder => HeldObject::cylinder(o.size_m[0], o.size_m[2], *tcp_from_object),
        })
    }

    /// The frames of the pair's robot bodies, as placed in `probe`.
    fn poses(&self, probe: &CollisionProbe, c: &Closest) -> BodyPoses {
        let pose = |p: Party| match p {
            Party::Body(i) => Some(super::candidate::pose_row(
                &probe.gdata.body_frame(&self.geometry, i),
            )),
            Party::Object | Party::Table | Party::Obstacle(_) => None,
        };
        [pose(c.a), pose(c.b)]
    }

    /// The label of a party in reasons: a body label, `object`, `table` or `obstacle:<id>`.
    pub(crate) fn name(&self, p: Party) -> String {
        match p {
            Party::Body(i) => self.labels[i].clone(),
            Party::Object => "object".into(),
            Party::Table => "table".into(),
            Party::Obstacle(k) => self.setup.obstacles[k].label(),
        }
    }

    /// The closest pair at every waypoint of `joints`; `tcp_from_object` attaches the held
    /// object (the grasp's TCP → object frame). Returns the trace and the first waypoint with a
    /// negative clearance.
    pub fn evaluate(
        &self,
        model: &Model,
        data: &mut Data,
        joints: &[Vec<f64>],
        tcp_from_object: &Pose,
    ) -> (CollisionTrace, Option<usize>) {
        let mut probe = self.probe(tcp_from_object);
        let mut tr = CollisionTrace {
            object_attached: probe.held.is_some(),
            ..CollisionTrace::default()
        };
        let mut first_fail = None;
        let mut worst: Option<(usize, Option<f64>, Closest, BodyPoses)> = None;
        // The path model between waypoints (docs/ARCHITECTURE.md, "Path model").
        let sweep = if self.swept && joints.len() > 1 && joints.len() == self.times.len() {
            let unwrapped =
                crate::math::spline::unwrap_continuous(joints, &model.continuous_joints());
            JointSpline::new(&self.times, &unwrapped).ok().map(|path| {
                let radii = SweepRadii::new(model, &self.geometry, probe.held.as_ref());
                (path, radii, SweepScratch::new(model))
            })
        } else {
            None
        };
        let mut sweep = sweep;
        let mut parties: Vec<(Party, Party)> = Vec::new();
        for (t, q) in joints.iter().enumerate() {
            place(model, &self.geometry, data, &mut probe.gdata, q);
            let Some(c) = closest(
                &self.geometry,
                &self.setup,
                probe.held.as_ref(),
                &self.rule(t),
                data,
                &mut probe.gdata,
            ) else {
                continue;
            };
            // Parties name their pair uniquely (bodies have unique labels), so the names are
            // made once per distinct pair.
            let k = match parties.iter().position(|p| *p == (c.a, c.b)) {
                Some(k) => k,
                None => {
                    parties.push((c.a, c.b));
                    tr.pairs.push([self.name(c.a), self.name(c.b)]);
                    tr.pairs.len() - 1
                }
            };
            tr.distance.push(c.separation.distance);
            tr.clearance.push(c.clearance());
            tr.pair.push(k);
            if first_fail.is_none() && c.clearance() < 0.0 {
                first_fail = Some(t);
                worst = Some((t, None, c, self.poses(&probe, &c)));
            } else if first_fail.is_none()
                && worst.is_none_or(|(_, _, w, _)| c.clearance() < w.clearance())
            {
                worst = Some((t, None, c, self.poses(&probe, &c)));
            }
            // The segment to the next waypoint, until the first contact.
            if let (None, Some((path, radii, scratch))) = (first_fail, sweep.as_mut())
                && t + 1 < joints.len()
            {
                let (hit, n) = sweep_segment(
                    model,
                    &self.geometry,
                    &self.setup,
                    probe.held.as_ref(),
                    &self.rule(t),
                    radii,
                    path,
                    t,
                    data,
                    &mut probe.gdata,
                    scratch,
                    Some(SegmentStart {
                        q,
                        clearance: c.clearance(),
                    }),
                );
                tr.swept_evaluations.push(n);
                if let Some(h) = hit
                    && h.s > 0.0
                {
                    let at = t as f64 + h.s / path.duration(t);
                    first_fail = Some(t);
                    worst = Some((t, Some(at), h.closest, self.poses(&probe, &h.closest)));
                }
            }
        }
        tr.worst = worst.map(|(frame, frame_at, c, [pose_a, pose_b])| CollisionWitness {
            frame,
            frame_at,
            a: self.name(c.a),
            b: self.name(c.b),
            distance: c.separation.distance,
            required: c.required,
            point_a: c.separation.point_a,
            point_b: c.separation.point_b,
            pose_a,
            pose_b,
        });
        (tr, first_fail)
    }
}
