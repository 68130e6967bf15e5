//! The QGMM reachability prior (Eq. 11, `eq:qgmm_threshold`): TCP poses
//! `x = [px, py, pz, qx, qy, qz, qw]` sampled by FK within the joint limits, a full-covariance
//! Gaussian mixture fitted by EM, and a log-likelihood threshold τ taken from held-out
//! reachable samples.
//!
//! **Double cover.** `q` and `−q` are the same rotation. Top-down grasps have `w ≈ 0`, and the
//! set of top-down orientations is a great circle of S³ that every hemisphere cuts, so no single
//! hemisphere rule is stable for all of them. The mixture is therefore *sign-symmetric*: each of
//! the K trained components `(w/2, μ, Σ)` comes with its quaternion mirror `(w/2, Dμ, DΣD)`,
//! `D = diag(1, 1, 1, −1, −1, −1, −1)`, fitted jointly by EM on the tied model, so
//! `p(q) = p(−q)` exactly and no hemisphere boundary exists at all: jitter across `w = 0` is
//! harmless. The file holds the 2K Gaussians as an ordinary mixture (weights sum to 1), so any
//! Gaussian-mixture library evaluates it identically whatever sign convention it feeds in.
//! Training samples carry random (seeded) signs; scoring still canonicalises to `w ≥ 0` (ties
//! broken deterministically) so a pose and its negation score identically bit for bit.

mod em;
mod model;
mod sampling;
mod train;

pub use em::{EmOptions, TrainReport, fit};
pub use model::{Gmm, QgmmFile, QgmmMeta, canonical_pose_row, shipped_model};
pub use sampling::{SampleOptions, sample_tcp_poses, try_sample_tcp_poses};
pub use train::{TrainOptions, percentile, train};

/// Dimension of a pose row `[px, py, pz, qx, qy, qz, qw]`.
pub const DIM: usize = 7;
/// A pose row.
pub type Row = [f64; DIM];
