//! Exporters of a selected joint trajectory to robot-stack formats: ROS 2
//! `trajectory_msgs/JointTrajectory` (message-shaped JSON or YAML; ros2/common_interfaces
//! `trajectory_msgs/msg/JointTrajectory.msg`, rules from ros-controls/ros2_controllers
//! `joint_trajectory_controller.cpp` `validate_trajectory_msg`), CSV `t_s,<joints>` with a
//! JSON sidecar (no upstream standard exists), and RealMan `movej_canfd` JSON lines (RealMan
//! JSON protocol, develop.realman-robotics.com/en/robot/json/motionConfig.html). Each refuses
//! a trajectory that breaks its format's rules and names the waypoint and joint.

pub mod csv;
pub mod realman;
pub mod ros2;

pub use csv::write_csv;
pub use realman::{RealmanOptions, write_realman};
pub use ros2::{Ros2Trajectory, write_ros2};

use physv2a_core::{Error, Result};

/// A joint trajectory to export.
#[derive(Clone, Debug)]
pub struct JointTrajectory<'a> {
    /// Joint names, in the order of every `positions` row.
    pub joint_names: &'a [String],
    /// Times (s), strictly increasing.
    pub times: &'a [f64],
    /// Positions per waypoint (rad or m).
    pub positions: &'a [Vec<f64>],
    /// Lower / upper position limits per joint.
    pub limits: Vec<(f64, f64)>,
    /// Which joints are prismatic (metres rather than radians).
    pub prismatic: Vec<bool>,
}

pub(crate) fn refuse(format: &str, field: impl Into<String>, msg: impl Into<String>) -> Error {
    Error::invalid(format!("{format} export"), field, msg)
}

impl JointTrajectory<'_> {
    /// Checks the rules every format shares: at least two waypoints, one value per joint,
    /// finite values within the limits, strictly increasing times.
    pub fn check(&self, format: &str) -> Result<()> {
        let n = self.joint_names.len();
        if self.positions.len() < 2 || self.positions.len() != self.times.len() {
            return Err(refuse(
                format,
                "points",
                format!(
                    "{} waypoints for {} times; at least 2 are needed",
                    self.positions.len(),
                    self.times.len()
                ),
            ));
        }
        for (t, q) in self.positions.iter().enumerate() {
            if q.len() != n {
                return Err(refuse(
                    format,
                    format!("points[{t}]"),
                    format!("has {} values for {n} joints", q.len()),
                ));
            }
            for (j, v) in q.iter().enumerate() {
                let (lo, hi) = self.limits[j];
                if !v.is_finite() || *v < lo - 1e-9 || *v > hi + 1e-9 {
                    return Err(refuse(
                        format,
                        format!("points[{t}].{}", self.joint_names[j]),
                        format!("{v} is outside the limits [{lo}, {hi}]"),
                    ));
                }
            }
            if t > 0 && self.times[t] <= self.times[t - 1] {
                return Err(refuse(
                    format,
                    format!("points[{t}].time"),
                    format!(
                        "{} does not increase (previous {})",
                        self.times[t],
                        self.times[t - 1]
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Velocities by central differences, zero at both ends (the controller's rule for the
    /// last point; a start at rest).
    pub fn velocities(&self) -> Vec<Vec<f64>> {
        let m = self.positions.len();
        let n = self.joint_names.len();
        (0..m)
            .map(|t| {
                if t == 0 || t + 1 == m {
                    vec![0.0; n]
                } else {
                    let dt = self.times[t + 1] - self.times[t - 1];
                    (0..n)
                        .map(|j| (self.positions[t + 1][j] - self.positions[t - 1][j]) / dt)
                        .collect()
                }
            })
            .collect()
    }
}
