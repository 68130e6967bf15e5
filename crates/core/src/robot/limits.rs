//! Joint limits beyond the URDF's: acceleration, jerk and effort, from a small file next to the
//! URDF (`<robot>.limits.json`; README "Robot limits"). The URDF gives position, velocity and
//! effort limits; manufacturers publish acceleration and jerk limits apart (Franka does;
//! RealMan publishes none, so the RM75 ships without them and every check of those quantities
//! is skipped, saying so). A file's `effort` overrides the URDF's. Every number a file gives is
//! finite and > 0, and every joint it names is one of the URDF's: a file for another robot is
//! refused naming the file and the joint.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::Model;
pub use super::model::DynamicLimits;
use crate::{Error, Result};

/// The limits file format this build reads.
pub const LIMITS_SCHEMA_VERSION: u32 = 1;

/// A limits file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsFile {
    /// Must be [`LIMITS_SCHEMA_VERSION`].
    pub schema_version: u32,
    /// The robot it is for (informative).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<String>,
    /// Where the numbers come from (required: a shipped number names its source).
    pub source: String,
    /// Per joint (URDF names).
    pub joints: BTreeMap<String, JointLimitsFile>,
}

/// One joint's limits in a file (each optional).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointLimitsFile {
    /// rad/s² (m/s² for a prismatic joint).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acceleration: Option<f64>,
    /// rad/s³ (m/s³).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub jerk: Option<f64>,
    /// N·m (N), overriding the URDF's `effort`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub effort: Option<f64>,
}

/// Applies the limits file `text` (named `src` in errors) to `model`: its chain joints get the
/// file's numbers; joints off the chain may be named and are ignored; any other name, a
/// number that is not finite and > 0, or an unknown key is an error naming the file and the
/// field.
pub fn apply(model: &mut Model, text: &str, src: &str) -> Result<()> {
    let f: LimitsFile = crate::io::parse_json(text, src)?;
    if f.schema_version != LIMITS_SCHEMA_VERSION {
        return Err(Error::invalid(
            src,
            "schema_version",
            format!(
                "{} is not supported (this program reads {LIMITS_SCHEMA_VERSION})",
                f.schema_version
            ),
        ));
    }
    if f.source.trim().is_empty() {
        return Err(Error::invalid(
            src,
            "source",
            "is empty: name where the numbers come from",
        ));
    }
    let mut limits = model.urdf_dynamic_limits();
    for (name, jl) in &f.joints {
        let at = |k: &str| format!("joints.{name}.{k}");
        for (k, v) in [
            ("acceleration", jl.acceleration),
            ("jerk", jl.jerk),
            ("effort", jl.effort),
        ] {
            if let Some(x) = v
                && !(x.is_finite() && x > 0.0)
            {
                return Err(Error::invalid(
                    src,
                    at(k),
                    format!("{x} is not a limit > 0"),
                ));
            }
        }
        match model.joints.iter().position(|j| j.name == *name) {
            Some(i) => {
                let l = &mut limits[i];
                l.acceleration = jl.acceleration;
                l.jerk = jl.jerk;
                l.effort = jl.effort.or(l.effort);
            }
            None if model.off_chain.iter().any(|o| o.name == *name) => {}
            None => {
                return Err(Error::invalid(
                    src,
                    format!("joints.{name}"),
                    format!(
                        "is not a joint of {} (its movable joints: {})",
                        model.origin,
                        model.joint_names().join(", ")
                    ),
                ));
            }
        }
    }
    model.dynamic_limits = limits;
    model.limits_source = Some(format!("{src}: {}", f.source));
    Ok(())
}

/// The limits file next to a URDF file: `dir/robot.urdf` → `dir/robot.limits.json`.
pub fn beside(urdf: &std::path::Path) -> std::path::PathBuf {
    urdf.with_extension("limits.json")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rm75() -> Model {
        crate::robot::model_from_urdf_str(
            include_str!("../../../../assets/robots/rm75.urdf"),
            "rm75",
            &crate::robot::ModelOptions {
                tip: Some("link_7".into()),
                ..Default::default()
            },
        )
        .unwrap()
    }

    #[test]
    fn a_file_for_another_robot_or_a_bad_number_is_refused() {
        let mut m = rm75();
        let other =
            r#"{"schema_version": 1, "source": "x", "joints": {"panda_joint1": {"jerk": 5}}}"#;
        let e = apply(&mut m, other, "rm75.limits.json")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("rm75.limits.json") && e.contains("panda_joint1"),
            "{e}"
        );
        for bad in ["0", "-1", "1e999"] {
            let t = format!(
                r#"{{"schema_version": 1, "source": "x", "joints": {{"joint_2": {{"acceleration": {bad}}}}}}}"#
            );
            let e = apply(&mut m, &t, "f.json").unwrap_err().to_string();
            assert!(
                e.contains("joint_2") && e.contains("acceleration"),
                "{bad}: {e}"
            );
        }
        let unknown =
            r#"{"schema_version": 1, "source": "x", "joints": {"joint_2": {"accel": 5}}}"#;
        assert!(apply(&mut m, unknown, "f.json").is_err());
        let ok = r#"{"schema_version": 1, "source": "own measurement", "joints": {"joint_2": {"acceleration": 5, "effort": 20}}}"#;
        apply(&mut m, ok, "f.json").unwrap();
        assert_eq!(m.dynamic_limits[1].acceleration, Some(5.0));
        assert_eq!(m.dynamic_limits[1].effort, Some(20.0));
        assert!(m.dynamic_limits[0].acceleration.is_none());
    }
}
