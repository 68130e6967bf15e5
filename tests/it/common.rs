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
