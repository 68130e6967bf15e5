//! # physv2a
//!
//! Turns video-derived 6D object motion into robot-executable arm trajectories, following the
//! PhysV2A method (trajectory-conditioned grasps, a hierarchical reachability gate, S-Mask
//! constrained manipulability refinement), and exposes every decision it makes as plain data.
//!
//! Module map (dependency direction `math → robot → …`):
//! - [`math`]: SE(3)/SO(3) exp/log, geodesic rotation error (Eq. 9), quaternion canonicalisation,
//!   SPD square root / log and the AIRM distance (Eq. 17).
//! - [`robot`]: URDF → immutable serial-chain [`robot::Model`]; per-thread [`robot::Data`];
//!   forward kinematics, geometric and scaled Jacobians (Eq. 7), σ_min / κ, joint-limit margin
//!   (Eq. 10), and damped-least-squares IK (single pose and sequential along a trajectory).
//!
//! Nothing in this crate below the presentation layers names a Rerun or egui type.

pub mod error;
pub mod eval;
pub mod export;
pub mod io;
pub mod limits;
pub mod math;
pub mod plan;
pub mod reach;
#[cfg(feature = "rerun")]
pub mod record;
pub mod robot;
pub mod scene;
pub mod session;
pub mod smask;
#[cfg(feature = "gui")]
pub mod ui;

pub use error::{Error, Result};
/// Re-export of the linear-algebra crate used in every public signature.
pub use nalgebra as na;
