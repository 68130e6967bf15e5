//! `physv2a gui [SCENE|SESSION]`: the debugger panel.

use std::path::{Path, PathBuf};

use anyhow::{Context as _, Result};
use clap::Args;

use physv2a_core::plan::Method;
use physv2a_core::scene::Scene;

#[derive(Args, Debug)]
pub(crate) struct GuiArgs {
    /// A scene file or a saved `*.session.json` (default: the shipped demo scene, method m3).
    input: Option<PathBuf>,
    /// Settings file (JSON, any subset of fields; a session brings its own).
    #[arg(long)]
    settings: Option<PathBuf>,
    /// Method to start with (a session brings its own).
    #[arg(long, value_enum, default_value_t = super::common::MethodArg::M3)]
    method: super::common::MethodArg,
    /// Name of the session "Save session" writes (`sessions/<name>.session.json`).
    #[arg(long, default_value = "panel")]
    session_name: String,
    /// Serve every re-run live to a Rerun viewer on this port (`rerun --connect
    /// rerun+http://127.0.0.1:PORT/proxy`); 0 turns the link off.
    #[arg(long, default_value_t = 9877)]
    serve_port: u16,
    /// Annotator mode: label the S-Masks of the scene files in DIR (saved as
    /// `DIR/masks/<scene id>.<annotator>.json`).
    #[arg(long, value_name = "DIR", requires = "annotator")]
    annotate: Option<PathBuf>,
    /// The annotator's name (annotator mode).
    #[arg(long)]
    annotator: Option<String>,
    /// Evaluate candidates in the gate's first-failure mode. By default the panel measures
    /// every stage, so that each rejection shows what would let it pass and an edit of a
    /// threshold that only classifies re-classifies the stored measurements at once (README
    /// "Why not"); a session keeps the mode it was saved with.
    #[arg(long)]
    first_failure: bool,
}

pub(crate) fn run(a: &GuiArgs, search: &physv2a_core::robot::collision::MeshSearch) -> Result<()> {
    if let Some(dir) = &a.annotate {
        let name = a.annotator.as_deref().unwrap_or_default();
        physv2a_panel::annotate::run(dir, name)?;
        return Ok(());
    }
    let (scene, src, base, settings, method, mask) = match &a.input {
        None => {
            let scene = Scene::parse(super::session_cmd::DEMO_SCENE, "assets/scenes/demo.json")
                .context("the shipped demo scene")?;
            let mask = physv2a_core::smask::suggest_heuristic(&scene)?;
            let settings = super::common::load_settings(a.settings.as_deref())?;
            (
                scene,
                "assets/scenes/demo.json".to_owned(),
                PathBuf::from("."),
                settings,
                Method::M3,
                Some(mask),
            )
        }
        Some(p) if p.to_string_lossy().ends_with(".session.json") => {
            let session = super::record_cmd::load_session(p)?;
            let src = p.display().to_string();
            let scene = Scene::from_file(session.scene.clone(), &src, &session.scene_id)?;
            let base = p.parent().unwrap_or(Path::new(".")).to_path_buf();
            (
                scene,
                src,
                base,
                session.settings.clone(),
                session.method,
                session.mask.clone(),
            )
        }
        Some(p) => {
            let scene = Scene::load(p)?;
            let settings = super::common::load_settings(a.settings.as_deref())?;
            let method: Method = a.method.into();
            let mask = if method == Method::M3 {
                Some(physv2a_core::smask::suggest_heuristic(&scene)?)
            } else {
                None
            };
            let base = p.parent().unwrap_or(Path::new(".")).to_path_buf();
            (scene, p.display().to_string(), base, settings, method, mask)
        }
    };
    let mut settings = settings;
    let from_session = a
        .input
        .as_ref()
        .is_some_and(|p| p.to_string_lossy().ends_with(".session.json"));
    if !from_session {
        settings.all_stages = !a.first_failure;
    }
    let ws = physv2a_panel::workspace(scene, &base, &src, &settings, search)?;
    let port = (a.serve_port != 0).then_some(a.serve_port);
    physv2a_panel::run(ws, settings, method, mask, a.session_name.clone(), port)?;
    Ok(())
}
