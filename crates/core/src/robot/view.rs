//! One robot as a run uses it, borrowed: what the recorder draws.

use super::collision::GeometryModel;
use super::model::Model;
use super::shipped::RobotSpec;

/// One robot as a run uses it, borrowed: its description, kinematic model and geometry model
/// (what the recorder draws).
#[derive(Clone, Copy, Debug)]
pub struct RobotView<'a> {
    /// The description the models were built from.
    pub spec: &'a RobotSpec,
    /// The kinematic chain (with the run's tip).
    pub model: &'a Model,
    /// The collision geometry of the chain's links.
    pub geometry: &'a GeometryModel,
    /// The visual geometry of every link, when it was built.
    pub visual: Option<&'a super::visual::VisualModel>,
}
