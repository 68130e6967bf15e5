//! The home configuration that seeds the gate's start IK.
//!
//! The middle of the joint limits is a poor seed for many arms: for the RM75 it is q = 0, the
//! arm stretched straight up — an exact singularity. The automatic home is instead the most
//! dexterous of a fixed, seeded set of configurations near the middle of the limits:
//!
//! - 4,096 samples, each bounded joint drawn uniformly within ±25 % of its range around the
//!   middle (so every sample keeps a normalised limit margin ≥ 0.25, Eq. 10), continuous joints
//!   within ±π/4 of 0, from ChaCha8 seeded with a constant;
//! - a sample is *admissible* when it is collision-free (its checked self pairs and every
//!   moving body against the table plane `z ≥ table_z`, no margin; [`super::collision`]), its
//!   TCP is above the table plane, and its σ_min of the scaled Jacobian `J_s` (Eq. 7,
//!   l0 = 0.13 m) is at least [`AUTO_HOME_SIGMA`];
//! - the admissible sample nearest the middle (Euclidean distance of `(q − mid) / range`) wins,
//!   the first on a tie. When none is admissible, the rules give way in reverse order: the
//!   samples that are collision-free and above the table, of largest σ_min; then those that are
//!   collision-free; then any.
//!
//! An elbow-up home comes out of these rules on arms whose middle configuration folds the
//! elbow under the table (UR5): no special case.
//!
//! Nearest the middle rather than most dexterous: the start IK's branch follows its seed, and a
//! seed near the middle of the limits leads to the branches an operator expects (elbow up, wrist
//! unflipped); the most dexterous samples sit at the corners of the box and lead the IK to
//! branches that track worse (measured on the synthetic tasks: 3× more `full_ik` rejections).
//!
//! It depends on the model, its geometry and the table height only, is the same on every
//! machine and thread count, and is computed once per planning context.

use rand::SeedableRng as _;

use super::collision::{CollisionSetup, FrameRule, GeometryData, GeometryModel, closest};
use super::data::Data;
use super::kinematics::jacobian;
use super::metrics::{L0_DEFAULT, conditioning};
use super::model::Model;

/// Samples drawn by [`auto_home`].
pub const AUTO_HOME_SAMPLES: usize = 4096;
/// Half-width of the sampling box around the middle, as a fraction of each joint's range.
pub const AUTO_HOME_SPREAD: f64 = 0.25;
/// The conditioning a home must have: σ_min(J_s) ≥ this, a little over three times the gate's
/// σ_safe (0.03), so the seed is never near-singular.
pub const AUTO_HOME_SIGMA: f64 = 0.10;
const AUTO_HOME_SEED: u64 = 0x4f4d_4548; // "HOME"

/// The automatic home configuration of `model` with `geometry` over a table at `table_z` (see
/// the module documentation).
pub fn auto_home(model: &Model, geometry: &GeometryModel, table_z: f64) -> Vec<f64> {
    use rand::RngExt as _;
    let n = model.dof();
    let mid = model.mid_configuration();
    let mut data = Data::new(model);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(AUTO_HOME_SEED);
    let mut q = vec![0.0; n];
    let setup = CollisionSetup::new(
        model,
        geometry,
        geometry.allowed_collisions().checked_links(),
        table_z,
        0.0,
        0.0,
    );
    let rule = FrameRule {
        tool_table: 0.0,
        object_table: None,
        object_region: 0.0,
    };
    let mut gdata = GeometryData::new(geometry);
    // Best so far: (collision-free, above the table, conditioned enough, distance to mid,
    // σ_min, q).
    let mut best: Option<(bool, bool, bool, f64, f64, Vec<f64>)> = None;
    for _ in 0..AUTO_HOME_SAMPLES {
        for ((qi, j), m) in q.iter_mut().zip(&model.joints).zip(&mid) {
            let half = if j.wraps() {
                std::f64::consts::FRAC_PI_4
            } else {
                AUTO_HOME_SPREAD * j.range()
            };
            let u: f64 = rng.random_range(-1.0..1.0);
            *qi = m + u * half;
        }
        model.project_to_limits(&mut q);
        jacobian(model, &mut data, &q);
        let above = data.tcp.pos.z >= table_z;
        super::collision::place_after_fk(geometry, &data, &mut gdata);
        let free = closest(geometry, &setup, None, &rule, &data, &mut gdata)
            .is_none_or(|c| c.clearance() >= 0.0);
        let s = conditioning(&data, L0_DEFAULT).sigma_min;
        if !s.is_finite() {
            continue;
        }
        let dist: f64 = q
            .iter()
            .zip(&mid)
            .zip(&model.joints)
            .map(|((a, b), j)| {
                let r = if j.wraps() || j.range() <= 0.0 {
                    std::f64::consts::TAU
                } else {
                    j.range()
                };
                ((a - b) / r).powi(2)
            })
            .sum::<f64>()
            .sqrt();
        let ok = s >= AUTO_HOME_SIGMA;
        let better = match &best {
            None => true,
            Some((b_free, b_above, b_ok, b_dist, b_s, _)) => {
                if free != *b_free {
                    free
                } else if above != *b_above {
                    above
                } else if ok != *b_ok {
                    ok
                } else if ok {
                    dist < *b_dist
                } else {
                    s > *b_s
                }
            }
        };
        if better {
            best = Some((free, above, ok, dist, s, q.clone()));
        }
    }
    best.map_or(mid, |(_, _, _, _, _, q)| q)
}
