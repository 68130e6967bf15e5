//! The pipeline object: what every run reads besides the scene's candidates, built in one place.
//!
//! - [`PlanContext`] holds a robot's immutable planning inputs: its description, the kinematic
//!   [`Model`] and the [`GeometryModel`] (Pinocchio's split), its QGMM
//!   prior (Eq. 11) and the prior's τ, the workspace [`Shell`], and the resolved IK home. One
//!   context serves any number of scenes with that robot, on any number of threads.
//! - [`Pipeline`] is one scene with its context and the gate's trace of its last run, so that a
//!   run that differs only in its S-Mask (or one that only refines again) re-runs only what
//!   follows the gate ([`Planner::finish_with_mask`]), for every caller: the CLI, the panel's
//!   worker, eval, the benches and the tests.

use std::sync::{Arc, Mutex};

use super::settings::Home;
use super::{Method, Planner, Settings, Shell, Trace};
use crate::Result;
use crate::reach::{Gmm, QgmmFile};
use crate::robot::collision::{GeometryModel, MeshSearch};
use crate::robot::{Model, RobotSpec, RobotView};
use crate::scene::Scene;
use crate::smask::MaskFile;

/// A robot's planning inputs (docs/ARCHITECTURE.md#data-flow). Immutable once built.
#[derive(Debug)]
pub struct PlanContext {
    /// The robot's description (URDF text, default tip, TCP offset).
    pub spec: RobotSpec,
    /// The robot's kinematic chain.
    pub model: Model,
    /// The robot's collision geometry (the chain's links).
    pub geometry: Arc<GeometryModel>,
    /// The QGMM model file (metadata, and the model's τ, which a run's `settings.qgmm_threshold`
    /// overrides).
    pub qgmm: QgmmFile,
    /// The QGMM prior itself.
    pub gmm: Gmm,
    /// The workspace shell, sampled once with the settings the context was built with.
    pub shell: Shell,
    /// The home the context's settings name, resolved against the model.
    pub home: Vec<f64>,
    /// Which home `home` is, and the table height it was resolved over (a run with another
    /// `ik.home` or `table_z` resolves its own).
    home_of: (Home, f64),
    /// Where the robot's meshes are found (the visuals are read with it on first use).
    search: MeshSearch,
    /// The visual geometry, read on the first [`Self::robot`] (drawing only: planning never
    /// reads meshes it does not collide with).
    visual: std::sync::OnceLock<crate::robot::visual::VisualModel>,
}

impl PlanContext {
    /// The context of `model` (built from `spec`, with `geometry`) under `settings`, for scenes
    /// whose table is at `table_z` (`settings.table_z` overrides it): loads the QGMM model
    /// (`settings.qgmm_model`, or the shipped one), resolves the home and samples the shell.
    /// Errors name `settings_src`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        spec: RobotSpec,
        model: Model,
        geometry: GeometryModel,
        table_z: f64,
        settings: &Settings,
        settings_src: &str,
        search: &MeshSearch,
    ) -> Result<Self> {
        // An explicit home is checked against the robot here, and an automatic one computed
        // once, outside the gate's time, like the shell.
        let table_z = settings.table_z.unwrap_or(table_z);
        let home = settings
            .ik
            .home
            .resolve(&model, &geometry, table_z, settings_src)?;
        let (qgmm, gmm) = super::load_qgmm_named(&model, settings, settings_src)?;
        let shell = Shell::sample(&model, settings.workspace.reach_samples, settings.seed);
        Ok(Self {
            spec,
            model,
            geometry: Arc::new(geometry),
            qgmm,
            gmm,
            shell,
            home,
            home_of: (settings.ik.home.clone(), table_z),
            search: search.clone(),
            visual: std::sync::OnceLock::new(),
        })
    }

    /// The context of `scene`'s robot (relative URDF paths resolve against `base_dir`, meshes
    /// are found through `search`; errors name `scene_src` and `settings_src`).
    pub fn load(
        scene: &Scene,
        base_dir: &std::path::Path,
        scene_src: &str,
        settings: &Settings,
        settings_src: &str,
        search: &MeshSearch,
    ) -> Result<Self> {
        let (spec, model, geometry) = scene.robot(base_dir, scene_src, search)?;
        // Obstacle ids the settings turn off must be the scene's (named with the settings
        // file; the run checks again for contexts built otherwise).
        super::collision::checked_obstacles(scene, settings, settings_src)?;
        Self::new(
            spec,
            model,
            geometry,
            scene.file.table_z,
            settings,
            settings_src,
            search,
        )
    }

    /// The robot, borrowed, with its visual geometry (for the recorder; the visuals are read
    /// on the first call).
    pub fn robot(&self) -> RobotView<'_> {
        let visual = self.visual.get_or_init(|| {
            crate::robot::visual::VisualModel::from_urdf_str(
                &self.spec.urdf,
                &self.model,
                &self.search,
            )
        });
        RobotView {
            spec: &self.spec,
            model: &self.model,
            geometry: &self.geometry,
            visual: Some(visual),
        }
    }

    /// The planner of one run with `settings` (which may differ from the context's own: the
    /// panel edits them). A different `ik.home` is resolved for the run; the QGMM prior and the
    /// workspace shell stay the context's (built from its `qgmm_model`, `seed` and
    /// `workspace.reach_samples`): build a new context to change those.
    pub fn planner<'a>(&'a self, settings: &'a Settings) -> Result<Planner<'a>> {
        let table_z = settings.table_z.unwrap_or(self.home_of.1);
        let home = if settings.ik.home == self.home_of.0 && table_z == self.home_of.1 {
            self.home.clone()
        } else {
            settings
                .ik
                .home
                .resolve(&self.model, &self.geometry, table_z, "settings")?
        };
        Ok(Planner {
            model: &self.model,
            geometry: &self.geometry,
            gmm: &self.gmm,
            model_threshold: self.qgmm.threshold,
            settings,
            shell: self.shell,
            home,
            detail: super::TraceDetail::Full,
        })
    }

    /// Runs `method` on `scene` with `settings` and the S-Mask `mask` (see
    /// [`Planner::run_with_mask`]).
    pub fn run(
        &self,
        scene: &Scene,
        settings: &Settings,
        method: Method,
        mask: Option<MaskFile>,
    ) -> Result<Trace> {
        self.planner(settings)?.run_with_mask(scene, method, mask)
    }
}

/// The gate's trace of the last run, with the settings and method it was run with.
type GateCache = Option<(Settings, Method, Trace)>;

/// One scene with its [`PlanContext`] and the gate's trace of its last run.
#[derive(Debug)]
pub struct Pipeline {
    /// The scene.
    pub scene: Scene,
    /// Its robot's planning inputs.
    pub context: PlanContext,
    gate: Mutex<GateCache>,
}

impl Pipeline {
    /// `scene` with the context of its robot (see [`PlanContext::load`]).
    pub fn load(
        scene: Scene,
        base_dir: &std::path::Path,
        scene_src: &str,
        settings: &Settings,
        settings_src: &str,
        search: &MeshSearch,
    ) -> Result<Self> {
        let context =
            PlanContext::load(&scene, base_dir, scene_src, settings, settings_src, search)?;
        Ok(Self::new(scene, context))
    }

    /// `scene` with a context built for it.
    pub fn new(scene: Scene, context: PlanContext) -> Self {
        Self {
            scene,
            context,
            gate: Mutex::new(None),
        }
    }

    /// Runs `method` with `settings` and `mask`. When the previous run had the same settings
    /// and method, its gate trace is reused and only what follows the gate runs again (the
    /// S-Mask, the refinement, the metrics); when it measured every stage and the settings
    /// differ in classify-only keys alone, its measurements are classified again without any
    /// IK ([`super::Planner::reclassify`]). Either way the result is the same trace as a full
    /// run.
    pub fn run(
        &self,
        settings: &Settings,
        method: Method,
        mask: Option<MaskFile>,
    ) -> Result<Trace> {
        let planner = self.context.planner(settings)?;
        let cached = {
            let g = self
                .gate
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner);
            match &*g {
                Some((s, m, t)) if s == settings && *m == method => Some((t.clone(), false)),
                Some((s, m, t))
                    if *m == method
                        && s.all_stages
                        && settings.all_stages
                        && super::Planner::only_classify_differs(s, settings) =>
                {
                    Some((t.clone(), true))
                }
                _ => None,
            }
        };
        let gate = match cached {
            Some((t, false)) => t,
            Some((measured, true)) => {
                let t = planner.reclassify(&self.scene, &measured)?;
                *self
                    .gate
                    .lock()
                    .unwrap_or_else(std::sync::PoisonError::into_inner) =
                    Some((settings.clone(), method, t.clone()));
                t
            }
            None => {
                let t = planner.run(&self.scene, method)?;
                *self
                    .gate
                    .lock()
                    .unwrap_or_else(std::sync::PoisonError::into_inner) =
                    Some((settings.clone(), method, t.clone()));
                t
            }
        };
        planner.finish_with_mask(&self.scene, gate, mask)
    }
}
