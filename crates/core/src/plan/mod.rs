//! Planning: fusion (Eq. 3–5), the hierarchical reachability gate (Eq. 8–11), the
//! execution-suitability score (Eq. 20–21), methods M0–M2, the whole-scene diagnosis, and the
//! [`Trace`] that records all of it.

pub mod candidate;
pub mod cloud;
pub mod collision;
pub mod context;
mod diagnosis;
pub mod dynamics;
pub mod fuse;
pub mod gate;
pub mod metrics;
pub mod refine;
pub mod retime;
pub mod score;
pub mod select;
pub mod settings;
pub mod stage;
pub mod summary;
pub mod timing;
pub mod trace;
pub mod why_not;

use std::time::Instant;

use rayon::prelude::*;

pub use candidate::TraceDetail;
pub use context::{Pipeline, PlanContext};
pub use gate::{GateContext, Shell, StageClock};
pub use settings::{Home, Settings};
pub use timing::{Timing, Timings};
pub use trace::{CandidateTrace, Method, StageId, Trace, Verdict};

use crate::reach::Gmm;
use crate::robot::{Data, Model};
use crate::scene::Scene;
use crate::{Error, Result};

/// The QGMM model for a robot: `settings.qgmm_model` when given, else the shipped model of a
/// shipped robot. A model trained for another robot, tip or TCP is refused naming both.
pub fn load_qgmm(model: &Model, settings: &Settings) -> Result<(crate::reach::QgmmFile, Gmm)> {
    load_qgmm_named(model, settings, "settings")
}

/// [`load_qgmm`], naming `settings_src` (the settings file) when the model file it names is
/// missing or invalid.
pub fn load_qgmm_named(
    model: &Model,
    settings: &Settings,
    settings_src: &str,
) -> Result<(crate::reach::QgmmFile, Gmm)> {
    let (file, gmm, src) = match &settings.qgmm_model {
        Some(p) => {
            let (f, g) = crate::reach::QgmmFile::load(std::path::Path::new(p))
                .map_err(|e| Error::invalid(settings_src, "qgmm_model", format!("\"{p}\": {e}")))?;
            (f, g, p.clone())
        }
        None => match crate::reach::shipped_model(&model.origin) {
            Some(r) => {
                let (f, g) = r?;
                (f, g, format!("shipped QGMM model for {}", model.origin))
            }
            None => {
                return Err(Error::invalid(
                    "settings",
                    "qgmm_model",
                    format!(
                        "no shipped QGMM model for robot {}: train one with `physv2a qgmm train --robot {} --out FILE` and set qgmm_model in a --settings file",
                        model.origin, model.origin
                    ),
                ));
            }
        },
    };
    file.check_robot(model, &src)?;
    Ok((file, gmm))
}

/// The inputs of a run besides the scene; built by [`PlanContext::planner`].
#[derive(Debug)]
pub struct Planner<'a> {
    /// Robot.
    pub model: &'a Model,
    /// The robot's collision geometry (read when `settings.collision_stage` is on).
    pub geometry: &'a std::sync::Arc<crate::robot::collision::GeometryModel>,
    /// Reachability prior.
    pub gmm: &'a Gmm,
    /// The model's τ (overridden by `settings.qgmm_threshold`).
    pub model_threshold: f64,
    /// Settings.
    pub settings: &'a Settings,
    /// The robot's workspace shell ([`Shell::sample`]; a property of the robot, computed once).
    pub shell: Shell,
    /// The IK home, resolved (`settings.ik.home` against `model`).
    pub home: Vec<f64>,
    /// The display data the trace carries ([`TraceDetail::Full`] unless a batch asks for less).
    pub detail: TraceDetail,
}

fn funnel(cands: &[CandidateTrace], stages: &[StageId]) -> Vec<trace::FunnelEntry> {
    let mut out = vec![trace::FunnelEntry {
        stage: "raw".into(),
        remaining: cands.len(),
    }];
    for (k, s) in stages.iter().enumerate() {
        let remaining = cands
            .iter()
            .filter(|c| {
                stages[..=k]
                    .iter()
                    .all(|st| c.stages.iter().any(|r| r.stage == *st && r.passed))
            })
            .count();
        out.push(trace::FunnelEntry {
            stage: s.as_str().into(),
            remaining,
        });
    }
    out
}

/// Translational velocity ellipsoids along a joint trajectory (SVD of the 3 × n block `J_v`).
pub fn ellipsoids(model: &Model, joints: &[Vec<f64>]) -> Vec<trace::Ellipsoid> {
    let mut data = Data::new(model);
    joints
        .iter()
        .map(|q| {
            crate::robot::jacobian(model, &mut data, q);
            // J_v J_vᵀ = U Σ² Uᵀ: eigen-decomposition of the 3 × 3 Gram matrix.
            let mut g = crate::math::Mat3::zeros();
            for i in 0..model.dof() {
                let c = data.jacobian_column(i);
                let v = crate::math::Vec3::new(c[0], c[1], c[2]);
                g += v * v.transpose();
            }
            let eig = nalgebra::SymmetricEigen::new(g);
            let mut u = eig.eigenvectors;
            if u.determinant() < 0.0 {
                u.set_column(2, &(-u.column(2)));
            }
            let q = crate::math::quat::canonical_w_positive(crate::math::quat::from_rotation(&u));
            let half = eig.eigenvalues.map(|l| l.max(0.0).sqrt());
            let p = data.tcp.pos;
            trace::Ellipsoid {
                center: [p.x, p.y, p.z],
                half_axes: [half[0], half[1], half[2]],
                quaternion_xyzw: q,
            }
        })
        .collect()
}

impl Planner<'_> {
    /// Runs `method` on `scene` and returns the complete trace. Candidates are evaluated in
    /// parallel (one [`Data`] per worker); the trace without timings is identical on any number
    /// of threads.
    pub fn run(&self, scene: &Scene, method: Method) -> Result<Trace> {
        let start = Instant::now();
        let s = self.settings;
        let model = self.model;
        let home = self.home.clone();
        let shell = self.shell;
        let table_z = s.table_z.unwrap_or(scene.file.table_z);
        let tau = s.qgmm_threshold.unwrap_or(self.model_threshold);
        let ctx = GateContext {
            model,
            gmm: self.gmm,
            tau,
            settings: s,
            shell,
            table_z,
            times: &scene.times,
            object: &scene.object,
            wrist: crate::robot::culprit::SphericalWrist::detect(model),
            dynamics: dynamics::DynamicsContext::for_settings(model, s, scene, "settings")?,
            collision: collision::CollisionContext::new(
                model,
                self.geometry,
                s,
                scene,
                table_z,
                &home,
                "settings",
            )?,
            home,
        };
        let all = s.all_stages || method == Method::M1;
        // One candidate per task: candidates differ in cost by 10× (a QGMM rejection against a
        // full sequential IK near a limit), so rayon's default chunks leave a worker idle.
        let results: Vec<(CandidateTrace, StageClock)> = scene
            .grasps
            .par_iter()
            .with_max_len(1)
            .enumerate()
            .map_init(
                || Data::new(model),
                |data, (i, g)| {
                    let mut clock = StageClock::default();
                    let c = gate::evaluate(&ctx, data, i, g, all, self.detail, &mut clock);
                    (c, clock)
                },
            )
            .collect();
        let mut timings = Timings::new();
        let mut cands = Vec::with_capacity(results.len());
        for (c, clock) in results {
            for (k, v) in clock.secs {
                *timings.entry(k).or_default() += v * 1e3;
            }
            cands.push(c);
        }
        self.assemble(scene, method, &ctx, cands, timings, start)
    }

    /// A trace measured in every stage (`--all-stages`: `gate`) classified again under this
    /// planner's settings, which must differ from `gate.settings` in classify-only keys alone
    /// (README "Why not"): the stored measurements against the new thresholds, then the
    /// survivors, the score, the selection and the funnel as [`Self::run`] makes them. No IK
    /// runs; the result equals [`Self::run`]'s with the new settings (tested).
    pub fn reclassify(&self, scene: &Scene, gate: &Trace) -> Result<Trace> {
        let start = Instant::now();
        let mut ctx = self.context(scene, gate)?;
        ctx.tau = self.settings.qgmm_threshold.unwrap_or(self.model_threshold);
        let mut data = Data::new(self.model);
        let cands = gate
            .candidates
            .iter()
            .map(|c| gate::reclassify(&ctx, &mut data, c))
            .collect();
        let mut t = self.assemble(scene, gate.method, &ctx, cands, Timings::new(), start)?;
        let ms = start.elapsed().as_secs_f64() * 1e3;
        t.timings_ms.insert(Timing::Reclassify, ms);
        Ok(t)
    }

    /// Whether `b` differs from `a` only in the keys that classify (so a trace measured in
    /// every stage under `a` re-classifies exactly under `b`).
    pub fn only_classify_differs(a: &Settings, b: &Settings) -> bool {
        let (Ok(mut x), Ok(y)) = (serde_json::to_value(a), serde_json::to_value(b)) else {
            return false;
        };
        // Retiming measures with the scaled limits: there the dynamics factors change what is
        // computed.
        let retime = |s: &Settings| s.timing.mode == settings::TimingMode::Retime;
        let factors = |s: &Settings| {
            let d = &s.dynamics;
            [d.velocity, d.acceleration, d.jerk, d.effort]
        };
        if (retime(a) || retime(b)) && factors(a) != factors(b) {
            return false;
        }
        for k in why_not::CLASSIFY_ONLY {
            let ptr = format!("/{}", k.replace('.', "/"));
            if let (Some(slot), Some(v)) = (x.pointer_mut(&ptr), y.pointer(&ptr)) {
                slot.clone_from(v);
            }
        }
        x == y
    }

    /// The trace from the gate's candidate traces: survivors, score (Eq. 20), selection,
    /// funnels, diagnosis and warnings.
    fn assemble(
        &self,
        scene: &Scene,
        method: Method,
        ctx: &GateContext<'_>,
        mut cands: Vec<CandidateTrace>,
        mut timings: Timings,
        start: Instant,
    ) -> Result<Trace> {
        let s = self.settings;
        let model = self.model;
        let shell = self.shell;
        let table_z = ctx.table_z;
        let tau = ctx.tau;
        let stages: Vec<StageId> = gate::stage_order(s).iter().map(|(id, _)| *id).collect();
        for c in &mut cands {
            c.why_not = why_not::why_not(c, s, table_z, &stages);
        }
        let survivors: Vec<usize> = cands
            .iter()
            .filter(|c| c.verdict.passed())
            .map(|c| c.id)
            .collect();
        let t_score = Instant::now();
        let best_scored = score::score_survivors(&mut cands, &survivors, &s.weights);
        timings.insert(Timing::Score, t_score.elapsed().as_secs_f64() * 1e3);
        let (selected, rule) = select::select(method, &cands, best_scored);
        // M0 executes its grasp whatever the gate says: give it a best-effort joint trajectory
        // (every stage evaluated) when the gate stopped before full IK.
        if method == Method::M0
            && let Some(i) = selected
            && cands[i]
                .joints
                .as_ref()
                .is_none_or(|j| j.len() != cands[i].tcp.len())
        {
            let mut data = Data::new(model);
            let mut clock = StageClock::default();
            cands[i] = gate::evaluate(
                ctx,
                &mut data,
                i,
                &scene.grasps[i],
                true,
                TraceDetail::Full,
                &mut clock,
            );
        }
        let funnel = funnel(&cands, &stages);
        let at = |st: StageId| {
            funnel
                .iter()
                .find(|f| f.stage == st.as_str())
                .map_or(0, |f| f.remaining)
        };
        let paper_funnel = trace::PaperFunnel {
            raw: cands.len(),
            s_ik: at(StageId::StartIk),
            e_ik: at(StageId::EndIk),
            full: at(StageId::FullIk),
            safe: at(if s.collision_stage {
                StageId::Collision
            } else {
                StageId::Singularity
            }),
            selected,
            score: selected.and_then(|i| cands[i].score),
        };
        let selected_ellipsoids = selected
            .and_then(|i| cands[i].joints.as_ref())
            .map(|js| ellipsoids(model, js))
            .unwrap_or_default();
        let t_diag = Instant::now();
        let diagnosis = diagnosis::diagnose(ctx, scene, &cands);
        timings.insert(Timing::Diagnosis, t_diag.elapsed().as_secs_f64() * 1e3);
        let mut warnings = scene.warnings.clone();
        warnings.extend(model.warnings.iter().cloned());
        warnings.extend(self.geometry.warnings.iter().cloned());
        if let Some(d) = &ctx.dynamics {
            warnings.extend(
                d.info
                    .skipped
                    .iter()
                    .map(|s| format!("dynamics stage: skips {s}")),
            );
        }
        if cands.is_empty() {
            warnings.push("no candidates: the scene has no grasps".into());
        } else if selected.is_none() {
            warnings.push(format!(
                "no selection: no candidate satisfies {}",
                method.as_str()
            ));
        }
        timings.insert(Timing::Total, start.elapsed().as_secs_f64() * 1e3);
        Ok(Trace {
            schema_version: trace::TRACE_SCHEMA_VERSION,
            program_version: env!("CARGO_PKG_VERSION").into(),
            scene_id: scene.id.clone(),
            method,
            settings: s.clone(),
            robot: trace::RobotSummary {
                origin: model.origin.clone(),
                tip: model.tip_link.clone(),
                joint_names: model.joint_names(),
                shoulder: [shell.shoulder.x, shell.shoulder.y, shell.shoulder.z],
                max_reach_m: shell.max_reach,
            },
            qgmm_threshold: tau,
            table_z,
            home: self.home.clone(),
            times: scene.times.clone(),
            object: scene.object.iter().map(trace::pose_row).collect(),
            target: scene.target.as_ref().map(trace::pose_row),
            candidates: cands,
            funnel,
            paper_funnel,
            selected,
            selection_rule: rule,
            diagnosis,
            selected_ellipsoids,
            warnings,
            timings_ms: timings,
            smask: None,
            refinement: None,
            metrics: None,
            bodies: None,
            dynamics: ctx.dynamics.as_ref().map(|d| d.info.clone()),
            obstacles: scene
                .obstacles
                .iter()
                .chain(
                    cloud::cloud_obstacles(scene, model, self.geometry, &self.home, table_z, s)
                        .iter(),
                )
                .map(|o| {
                    trace::ObstacleTrace::of(o, s.collision_stage && !collision::disabled(s, &o.id))
                })
                .collect(),
        })
    }

    /// Runs `method` on `scene` with the S-Mask `mask` (validated for the scene), refining the
    /// selected trajectory when the method refines, and fills in the trajectory metrics.
    /// Without a mask, `m3` uses the offline heuristic provider; `no-smask` ignores the mask's
    /// values for its bounds (every s = 0) but keeps it in the trace.
    pub fn run_with_mask(
        &self,
        scene: &Scene,
        method: Method,
        mask: Option<crate::smask::MaskFile>,
    ) -> Result<Trace> {
        let trace = self.run(scene, method)?;
        self.finish_with_mask(scene, trace, mask)
    }

    /// The part of [`Self::run_with_mask`] after the gate: `gate` is [`Self::run`]'s trace for
    /// the same scene, settings and method (the panel keeps it, so that an edited mask re-runs
    /// only the refinement).
    pub fn finish_with_mask(
        &self,
        scene: &Scene,
        mut trace: Trace,
        mask: Option<crate::smask::MaskFile>,
    ) -> Result<Trace> {
        let method = trace.method;
        let start = Instant::now();
        let s = self.settings;
        let mask = match (mask, method) {
            (Some(m), _) => Some(m),
            // A mask the planner derives itself carries no creation time: the trace stays a
            // function of its inputs (same scene, settings and seed, same trace).
            (None, Method::M3) => Some(crate::smask::MaskFile {
                created: None,
                ..crate::smask::suggest_heuristic(scene)?
            }),
            (None, _) => None,
        };
        if let Some(m) = mask {
            trace.smask = Some(crate::smask::SmaskTrace::new(scene, m, s.refinement.b_max));
        }
        if method.refines() {
            if let Some(r) = self.refine_selected(scene, &trace, method)? {
                trace.metrics = Some(r.after);
                if let Some(why) = &r.fallback {
                    trace.warnings.push(format!("refinement: {why}"));
                }
                trace.refinement = Some(r);
            }
            trace
                .timings_ms
                .insert(Timing::Refinement, start.elapsed().as_secs_f64() * 1e3);
        } else {
            trace.metrics = self.assess_selected(scene, &trace)?;
            trace
                .timings_ms
                .insert(Timing::Metrics, start.elapsed().as_secs_f64() * 1e3);
        }
        trace.bodies = self.body_track(&trace);
        Ok(trace)
    }

    /// The collision bodies along the executed trajectory (with the `collision` stage on).
    fn body_track(&self, trace: &Trace) -> Option<trace::BodyTrack> {
        if !self.settings.collision_stage || self.geometry.is_empty() {
            return None;
        }
        let joints = trace.executed_joints()?;
        if joints.iter().any(|q| q.len() != self.model.dof()) {
            return None;
        }
        let mut data = Data::new(self.model);
        let mut gdata = crate::robot::collision::GeometryData::new(self.geometry);
        let frames = joints
            .iter()
            .map(|q| {
                crate::robot::collision::place(self.model, self.geometry, &mut data, &mut gdata, q);
                gdata
                    .body_frames(self.geometry)
                    .map(|p| candidate::pose_row(&p))
                    .collect()
            })
            .collect();
        Some(trace::BodyTrack {
            labels: self.geometry.labels(),
            frames,
        })
    }

    fn context<'s>(&'s self, scene: &'s Scene, trace: &Trace) -> Result<GateContext<'s>> {
        let s = self.settings;
        Ok(GateContext {
            model: self.model,
            gmm: self.gmm,
            tau: trace.qgmm_threshold,
            settings: s,
            shell: self.shell,
            table_z: trace.table_z,
            times: &scene.times,
            object: &scene.object,
            home: self.home.clone(),
            wrist: crate::robot::culprit::SphericalWrist::detect(self.model),
            dynamics: dynamics::DynamicsContext::for_settings(self.model, s, scene, "settings")?,
            collision: collision::CollisionContext::new(
                self.model,
                self.geometry,
                s,
                scene,
                trace.table_z,
                &self.home,
                "settings",
            )?,
        })
    }

    /// The selected candidate's id, TCP poses and complete joint trajectory, if it has one.
    fn selected_trajectory(trace: &Trace) -> Option<SelectedTrajectory<'_>> {
        let c = trace.selected_candidate()?;
        let joints = c.joints.as_deref().filter(|j| j.len() == c.tcp.len())?;
        let tcp = c
            .tcp
            .iter()
            .map(|r| crate::math::Pose::from_pos_quat([r[0], r[1], r[2]], [r[3], r[4], r[5], r[6]]))
            .collect();
        Some((c.id, tcp, joints))
    }

    /// Refines `trace`'s selected trajectory with `method`'s bounds: the trace's S-Mask for
    /// `m3`, every s = 0 (the full `b^max`) for `no-smask`. `None` without a complete selected
    /// trajectory.
    pub fn refine_selected(
        &self,
        scene: &Scene,
        trace: &Trace,
        method: Method,
    ) -> Result<Option<refine::Refinement>> {
        let s = self.settings;
        let ctx = self.context(scene, trace)?;
        let Some((id, tcp, joints)) = Self::selected_trajectory(trace) else {
            return Ok(None);
        };
        let mut data = Data::new(self.model);
        let (pos_err, rot_err) = residuals(self.model, &mut data, &tcp, joints);
        let n = tcp.len();
        let (bounds, from) = match (method, &trace.smask) {
            (Method::M3, Some(m)) => (m.bounds.clone(), format!("smask ({})", m.mask.source())),
            _ => (
                vec![s.refinement.b_max; n],
                "none: every s = 0 (full b_max on every axis)".to_owned(),
            ),
        };
        let rows = &trace.candidates[id].tcp;
        let input = refine::RefineInput {
            candidate: id,
            tcp: &tcp,
            tcp_rows: rows,
            joints,
            pos_err: &pos_err,
            rot_err: &rot_err,
            bounds: &bounds,
            bounds_from: &from,
        };
        Ok(Some(refine::refine(&ctx, &mut data, &input)))
    }

    /// The trajectory statistics of `trace`'s selected (unrefined) trajectory.
    pub fn assess_selected(
        &self,
        scene: &Scene,
        trace: &Trace,
    ) -> Result<Option<metrics::TrajectoryMetrics>> {
        let ctx = self.context(scene, trace)?;
        let Some((id, tcp, joints)) = Self::selected_trajectory(trace) else {
            return Ok(None);
        };
        let mut data = Data::new(self.model);
        let (pos_err, rot_err) = residuals(self.model, &mut data, &tcp, joints);
        Ok(Some(refine::assess(
            &ctx, &mut data, id, &tcp, joints, &pos_err, &rot_err,
        )))
    }
}

/// A candidate's id, TCP poses and joint trajectory.
type SelectedTrajectory<'t> = (usize, Vec<crate::math::Pose>, &'t [Vec<f64>]);

/// FK residuals (m, rad) of `joints` to the waypoints `tcp`.
pub fn residuals(
    model: &Model,
    data: &mut Data,
    tcp: &[crate::math::Pose],
    joints: &[Vec<f64>],
) -> (Vec<f64>, Vec<f64>) {
    tcp.iter()
        .zip(joints)
        .map(|(p, q)| {
            let f = crate::robot::fk(model, data, q);
            (
                (f.pos - p.pos).norm(),
                crate::math::so3::rotation_error(&f.rot, &p.rot),
            )
        })
        .unzip()
}
