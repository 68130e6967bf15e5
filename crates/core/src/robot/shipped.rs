//! Shipped robots (embedded in the binary so the names work from any directory) and the
//! resolution of a ROBOT argument: a shipped name or a URDF path.

use super::collision::{GeometryModel, MeshSearch};
use super::model::Model;
use super::urdf::{ModelOptions, model_from_urdf_str};
use crate::math::{Pose, Vec3};
use crate::{Error, Result};

/// Names accepted wherever a robot is expected.
pub const SHIPPED_NAMES: [&str; 2] = ["rm75", "panda"];

const RM75_URDF: &str = include_str!("../../../../assets/robots/rm75.urdf");
const PANDA_URDF: &str = include_str!("../../../../assets/robots/panda.urdf");
/// Franka's published acceleration, jerk and torque limits (README "Robot limits").
const PANDA_LIMITS: &str = include_str!("../../../../assets/robots/panda.limits.json");

/// A robot = URDF text + default tip link + TCP offset (applied only to the default tip).
#[derive(Clone, Debug)]
pub struct RobotSpec {
    /// `rm75`, `panda`, or the URDF path.
    pub origin: String,
    /// The URDF source text.
    pub urdf: String,
    /// The default tip (shipped profiles), or `None` for the unique deepest leaf.
    pub default_tip: Option<String>,
    /// `tip_from_tcp` for the default tip (identity for third-party URDFs).
    pub tcp_offset: Pose,
    /// Values of movable joints off the chain (fingers, a jaw); the others are held at 0.
    pub fixed_joints: std::collections::BTreeMap<String, f64>,
    /// The limits file (`<robot>.limits.json` beside the URDF, or the shipped one) and its name:
    /// acceleration, jerk and effort limits ([`super::limits`]).
    pub limits: Option<(String, String)>,
}

/// Marker for the shipped-or-path resolution.
#[derive(Debug)]
pub struct Robot;

/// How the tip is chosen when building a model.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum TipChoice {
    /// The robot's default tip with its TCP offset.
    #[default]
    Default,
    /// The default tip without the TCP offset.
    DefaultNoTcp,
    /// A named link's own frame (no offset).
    Link(String),
}

impl Robot {
    /// Resolves a shipped name (`rm75`, `panda`) or reads a URDF file.
    pub fn resolve(arg: &str) -> Result<RobotSpec> {
        match arg {
            "rm75" => Ok(RobotSpec {
                origin: "rm75".into(),
                urdf: RM75_URDF.into(),
                default_tip: Some("link_7".into()),
                tcp_offset: Pose::from_translation(Vec3::new(0.0, 0.0, 0.13)),
                fixed_joints: Default::default(),
                // RealMan publishes no acceleration or jerk limits: none ship.
                limits: None,
            }),
            "panda" => Ok(RobotSpec {
                origin: "panda".into(),
                urdf: PANDA_URDF.into(),
                default_tip: Some("panda_hand_tcp".into()),
                tcp_offset: Pose::IDENTITY,
                fixed_joints: Default::default(),
                limits: Some((PANDA_LIMITS.into(), "panda.limits.json".into())),
            }),
            path => {
                let p = std::path::Path::new(path);
                if !p.exists() {
                    return Err(Error::invalid(
                        "command line",
                        "ROBOT",
                        format!(
                            "\"{path}\" is neither a shipped robot ({}) nor an existing URDF file",
                            SHIPPED_NAMES.join(", ")
                        ),
                    ));
                }
                let lf = super::limits::beside(p);
                let limits = if lf.is_file() {
                    Some((crate::io::read_text(&lf)?, lf.display().to_string()))
                } else {
                    None
                };
                Ok(RobotSpec {
                    origin: path.into(),
                    urdf: crate::io::read_text(p)?,
                    default_tip: None,
                    tcp_offset: Pose::IDENTITY,
                    fixed_joints: Default::default(),
                    limits,
                })
            }
        }
    }

    /// Resolves and builds in one step.
    pub fn load(arg: &str, tip: &TipChoice) -> Result<Model> {
        Self::resolve(arg)?.build(tip)
    }
}

impl RobotSpec {
    /// This description with the tool chosen by one rule, the same for the CLI (`--tip`,
    /// `--tcp-offset`) and scenes (`robot.tip`, `robot.tcp_offset`): the TCP offset is `tcp`
    /// when given; otherwise the robot's documented default offset when the tip is its default
    /// tip (or not given), and identity for any other tip. Build it with
    /// [`TipChoice::Default`].
    pub fn with_tool(mut self, tip: Option<&str>, tcp: Option<Pose>) -> Self {
        let other_tip = tip.is_some_and(|t| self.default_tip.as_deref() != Some(t));
        if let Some(t) = tip {
            self.default_tip = Some(t.to_owned());
        }
        self.tcp_offset = match tcp {
            Some(p) => p,
            None if other_tip => Pose::IDENTITY,
            None => self.tcp_offset,
        };
        self
    }

    /// Builds the chain model for a tip choice.
    pub fn build(&self, tip: &TipChoice) -> Result<Model> {
        let opts = match tip {
            TipChoice::Default => ModelOptions {
                tip: self.default_tip.clone(),
                tcp_offset: Some(self.tcp_offset),
                fixed_joints: self.fixed_joints.clone(),
            },
            TipChoice::DefaultNoTcp => ModelOptions {
                tip: self.default_tip.clone(),
                tcp_offset: None,
                fixed_joints: self.fixed_joints.clone(),
            },
            TipChoice::Link(l) => ModelOptions {
                tip: Some(l.clone()),
                tcp_offset: None,
                fixed_joints: self.fixed_joints.clone(),
            },
        };
        let mut model = model_from_urdf_str(&self.urdf, &self.origin, &opts)?;
        if let Some((text, src)) = &self.limits {
            super::limits::apply(&mut model, text, src)?;
        }
        Ok(model)
    }

    /// The geometry model of `model` (built from this description) from the URDF's
    /// `<collision>` elements, meshes found through `search`.
    pub fn geometry(&self, model: &Model, search: &MeshSearch) -> Result<GeometryModel> {
        GeometryModel::from_urdf_str(&self.urdf, model, search)
    }
}
