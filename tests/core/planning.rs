//! Planning helpers shared by the core's tests and the binary's (`tests/it` includes this file
//! with `#[path]`): a run of one scene through the pipeline object.

use physv2a_core::plan::{Method, PlanContext, Settings, Trace};
use physv2a_core::robot::collision::MeshSearch;
use physv2a_core::scene::Scene;
use physv2a_core::smask::MaskFile;

/// Runs `method` on `scene` without an S-Mask: the gate's trace.
pub(crate) fn plan_with(scene: &Scene, settings: &Settings, method: Method) -> Trace {
    PlanContext::load(
        scene,
        std::path::Path::new("."),
        "test",
        settings,
        "settings",
        &MeshSearch::from_env(),
    )
    .unwrap()
    .planner(settings)
    .unwrap()
    .run(scene, method)
    .unwrap()
}

/// Runs `method` on `scene` with the S-Mask `mask` (refining when the method refines).
pub(crate) fn plan_mask(scene: &Scene, s: &Settings, m: Method, mask: Option<MaskFile>) -> Trace {
    PlanContext::load(
        scene,
        std::path::Path::new("."),
        "test",
        s,
        "settings",
        &MeshSearch::from_env(),
    )
    .unwrap()
    .run(scene, s, m, mask)
    .unwrap()
}
