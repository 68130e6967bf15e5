//! Helpers shared by the integration tests.

use std::process::Command;

/// A shipped asset's path.
pub(crate) fn asset(p: &str) -> String {
    format!("{}/assets/{p}", env!("CARGO_MANIFEST_DIR"))
}

/// Runs the CLI; returns (exit code, stdout, stderr).
pub(crate) fn run(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_physv2a"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Runs `method` on `scene` through the pipeline object, without an S-Mask (the gate's trace).
pub(crate) fn plan_with(
    scene: &physv2a_core::scene::Scene,
    settings: &physv2a_core::plan::Settings,
    method: physv2a_core::plan::Method,
) -> physv2a_core::plan::Trace {
    physv2a_core::plan::PlanContext::load(
        scene,
        std::path::Path::new("."),
        "test",
        settings,
        "settings",
    )
    .unwrap()
    .planner(settings)
    .unwrap()
    .run(scene, method)
    .unwrap()
}

/// Runs `method` on `scene` with the S-Mask `mask` (refining when the method refines).
pub(crate) fn plan_mask(
    scene: &physv2a_core::scene::Scene,
    s: &physv2a_core::plan::Settings,
    m: physv2a_core::plan::Method,
    mask: Option<physv2a_core::smask::MaskFile>,
) -> physv2a_core::plan::Trace {
    physv2a_core::plan::PlanContext::load(scene, std::path::Path::new("."), "test", s, "settings")
        .unwrap()
        .run(scene, s, m, mask)
        .unwrap()
}
