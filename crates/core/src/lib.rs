//! # physv2a
//!
//! Turns video-derived 6D object motion into robot-executable arm trajectories, following the
//! PhysV2A method (trajectory-conditioned grasps, a hierarchical reachability gate, S-Mask
//! constrained manipulability refinement), and exposes every decision it makes as plain data.
//!
//! This is the computational core of the workspace (docs/ARCHITECTURE.md#crates-and-modules):
//! everything planning, refinement and evaluation need, and no presentation, network or
//! file-format dependency. The recorder (`physv2a-record`), the panel (`physv2a-panel`), the VLM
//! provider (`physv2a-vlm`), the importers and exporters (`physv2a-interop`) and the report
//! figures (`physv2a-report`) are crates above it.
//!
//! Module map (dependency direction `math → robot → reach / scene → smask → plan → eval`, with
//! `session` on top; no module names one to its right):
//! - [`math`]: SE(3)/SO(3) exp/log, geodesic rotation error (Eq. 9), quaternion canonicalisation,
//!   SPD square root / log and the AIRM distance (Eq. 17).
//! - [`robot`]: URDF → immutable serial-chain [`robot::Model`]; per-thread [`robot::Data`];
//!   forward kinematics, geometric and scaled Jacobians (Eq. 7), σ_min / κ, joint-limit margin
//!   (Eq. 10), and damped-least-squares IK (single pose and sequential along a trajectory).
//! - [`reach`]: the QGMM reachability prior (Eq. 11): sampling by FK, EM, model files.
//! - [`scene`]: scene files, the phase split of the object trajectory, the synthetic tasks.
//! - [`smask`]: the S-Mask's offline parts (Eq. 12–13, 22).
//! - [`plan`]: fusion (Eq. 3–5), the gate (Eq. 8–11), the score (Eq. 20–21), refinement
//!   (Eq. 14–19), the [`plan::Trace`].
//! - [`eval`]: the execution model and the paper's tables.
//! - [`session`]: saved runs.
//! - [`screen`]: dataset-scale screening, one row per scene (docs/screen.md).
//! - [`files`]: the reader of mesh and point-cloud files a program installs (the core reads no
//!   file format itself).
//! - [`view`]: display values derived from the trace, shared by the recorder and the panel.
//!
//! Nothing in this crate names a Rerun, egui, HTTP or file-format type.

pub mod error;
pub mod eval;
pub mod files;
pub mod io;
pub mod limits;
pub mod math;
mod named_keys;
pub mod plan;
pub mod reach;
pub mod robot;
pub mod scene;
pub mod screen;
pub mod session;
pub mod smask;
pub mod view;

pub use error::{Error, Result};
/// Re-export of the linear-algebra crate used in every public signature.
pub use nalgebra as na;
