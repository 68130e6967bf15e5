//! The benches' shared setup: a shipped scene and its planning context (included by `#[path]`).

use physv2a_core::plan::{PlanContext, Settings};
use physv2a_core::scene::Scene;

/// `assets/scenes/<name>.json` and its robot's context under `settings`.
pub(crate) fn shipped(name: &str, settings: &Settings) -> (Scene, PlanContext) {
    let path = format!(
        "{}/assets/scenes/{name}.json",
        concat!(env!("CARGO_MANIFEST_DIR"), "/../..")
    );
    let scene = Scene::load(std::path::Path::new(&path)).unwrap();
    let ctx = PlanContext::load(
        &scene,
        std::path::Path::new("."),
        &path,
        settings,
        "settings",
        &physv2a_core::robot::collision::MeshSearch::from_env(),
    )
    .unwrap();
    (scene, ctx)
}
