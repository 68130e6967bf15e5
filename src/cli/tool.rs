//! A robot's tool on the command line (`--tip`, `--tcp-offset`, `--fixed-joint`), shared by
//! every command that takes a robot.

use anyhow::Result;

use super::common::bad;

/// A robot's tool on the command line: `--tip` and `--tcp-offset`, under the one rule of
/// [`physv2a_core::robot::RobotSpec::with_tool`] that scenes follow too.
#[derive(clap::Args, Debug, Clone, Default)]
pub(crate) struct ToolArgs {
    /// Tip link (default: the robot's default tip; for a URDF, the unique deepest leaf link).
    #[arg(long, value_name = "LINK")]
    pub(crate) tip: Option<String>,
    /// TCP offset from the tip, x,y,z,qx,qy,qz,qw. Default: the robot's documented tool offset
    /// at its default tip (rm75: 0.13 m along z), identity at any other tip, as a scene's
    /// robot.tip / robot.tcp_offset.
    #[arg(long, value_name = "X,Y,Z,QX,QY,QZ,QW", allow_hyphen_values = true)]
    pub(crate) tcp_offset: Option<String>,
    /// Place a movable joint off the chain (a finger, a jaw) at VALUE (rad or m) instead of 0,
    /// as a scene's robot.fixed_joints; repeatable.
    #[arg(long, value_name = "NAME=VALUE", allow_hyphen_values = true)]
    pub(crate) fixed_joint: Vec<String>,
}

impl ToolArgs {
    /// `robot` (a shipped name or a URDF path) with this tool.
    pub(crate) fn spec(&self, robot: &str) -> Result<physv2a_core::robot::RobotSpec> {
        let tcp = self
            .tcp_offset
            .as_deref()
            .map(|s| super::args::parse_pose("--tcp-offset", s))
            .transpose()?;
        let mut spec =
            physv2a_core::robot::Robot::resolve(robot)?.with_tool(self.tip.as_deref(), tcp);
        spec.fixed_joints = self.fixed_joints()?;
        Ok(spec)
    }

    /// `--fixed-joint NAME=VALUE`, parsed.
    fn fixed_joints(&self) -> Result<std::collections::BTreeMap<String, f64>> {
        let mut out = std::collections::BTreeMap::new();
        for (i, a) in self.fixed_joint.iter().enumerate() {
            let (name, v) = a
                .split_once('=')
                .ok_or_else(|| bad(format!("--fixed-joint[{i}]: \"{a}\" is not NAME=VALUE")))?;
            let v = super::args::parse_n(&format!("--fixed-joint[{i}]"), v, 1, "one value")?[0];
            if out.insert(name.trim().to_owned(), v).is_some() {
                return Err(bad(format!("--fixed-joint[{i}]: {name} given twice")));
            }
        }
        Ok(out)
    }

    /// The chain of `robot` with this tool.
    pub(crate) fn model(&self, robot: &str) -> Result<physv2a_core::robot::Model> {
        Ok(self
            .spec(robot)?
            .build(&physv2a_core::robot::TipChoice::Default)?)
    }

    /// The scene `robot` entry and placement scale of the synthetic tasks for `robot` (a
    /// shipped name, or a URDF stored as an absolute path so the scene can be read from
    /// anywhere).
    pub(crate) fn synth_robot(
        &self,
        robot: &str,
    ) -> Result<physv2a_core::scene::synth::SynthRobot> {
        let model = self.model(robot)?;
        let file = if physv2a_core::robot::SHIPPED_NAMES.contains(&robot) {
            physv2a_core::scene::RobotFile {
                name: Some(robot.to_owned()),
                ..Default::default()
            }
        } else {
            let abs =
                std::fs::canonicalize(robot).map_err(|e| bad(format!("--robot: {robot}: {e}")))?;
            physv2a_core::scene::RobotFile {
                urdf: Some(abs.display().to_string()),
                ..Default::default()
            }
        };
        let tcp = self
            .tcp_offset
            .as_deref()
            .map(|s| super::args::parse_pose("--tcp-offset", s))
            .transpose()?;
        Ok(physv2a_core::scene::synth::SynthRobot {
            file: physv2a_core::scene::RobotFile {
                tip: self.tip.clone(),
                tcp_offset: tcp.map(|p| physv2a_core::scene::PoseFile::from_pose(&p)),
                fixed_joints: self.fixed_joints()?,
                ..file
            },
            scale: physv2a_core::eval::placement_scale(&model)?,
        })
    }
}
