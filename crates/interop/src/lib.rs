//! Interoperability with upstream formats: [`import`] converts pose and grasp files of other tools
//! (FoundationPose, GraspGen, GraspNet, Contact-GraspNet, camera extrinsics) into scene parts;
//! [`export`] writes a selected joint trajectory for a controller (ROS 2 `JointTrajectory`, CSV,
//! RealMan `movej_canfd`). The format crates (YAML, NumPy, zip, pickle) are confined here.

pub mod export;
pub mod import;
