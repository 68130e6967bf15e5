//! Robot model and kinematics, Pinocchio-style: an immutable [`Model`] shared across threads
//! and a per-thread [`Data`] scratch that every algorithm writes into (`fk(&model, &mut data,
//! q)`), so hot loops never allocate.
//!
//! Conventions (docs/ARCHITECTURE.md#frames-and-conventions): the base frame is the URDF root
//! link; the Jacobian is geometric, 6 × n, at the origin of the tip/TCP frame, expressed in
//! base axes, translational rows first; FK does not check joint limits.

mod chain;
pub mod collision;
pub mod culprit;
mod data;
pub mod dynamics;
mod home;
mod identity;
pub mod ik;
mod kinematics;
pub mod limits;
mod metrics;
mod model;
pub mod sequential;
mod shipped;
mod urdf;
mod urdf_check;
mod view;
pub mod visual;

pub use chain::{ChainLink, Inertial};
pub use data::Data;
pub use home::{AUTO_HOME_SAMPLES, AUTO_HOME_SIGMA, AUTO_HOME_SPREAD, auto_home};
pub use identity::{JointIdentity, RobotIdentity};
pub use ik::{IkOptions, IkReport, IkSolution, LIMIT_ZONE, solve, solve_into};
pub use kinematics::{fk, fk_all_links, jacobian};
pub use metrics::{
    Conditioning, L0_DEFAULT, conditioning, joint_limit_margin, joint_step_sq, scaled_jacobian_gram,
};
pub use model::{Joint, JointKind, Model, OffChainJoint};
pub use sequential::{SEQUENTIAL_MAX_ITERS, SeqOptions, SeqResult, WaypointStatus, solve_sequence};
pub use shipped::{Robot, RobotSpec, SHIPPED_NAMES, TipChoice};
pub use urdf::{ModelOptions, model_from_urdf, model_from_urdf_str};
pub use view::RobotView;
