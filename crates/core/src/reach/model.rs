//! A full-covariance Gaussian mixture over pose rows, its log-likelihood, and the model file.

// Dense numeric kernels: index loops over fixed-size arrays read like the formulas.
#![allow(clippy::needless_range_loop)]

use serde::{Deserialize, Serialize};

use super::{DIM, Row};
use crate::math::{Pose, quat};
use crate::{Error, Result};

/// Packed lower-triangular 7 × 7 (row-major, 28 entries).
const TRI: usize = DIM * (DIM + 1) / 2;

/// Canonical pose row for scoring: position, quaternion of the rotation with `w ≥ 0` (ties
/// broken deterministically, see [`quat::canonical_w_positive`]).
pub fn canonical_pose_row(pose: &Pose) -> Row {
    let q = quat::canonical_w_positive(quat::from_rotation(&pose.rot));
    [pose.pos.x, pose.pos.y, pose.pos.z, q[0], q[1], q[2], q[3]]
}

/// A Gaussian mixture with precomputed scoring terms: for each component the inverse of the
/// lower Cholesky factor of Σ (`M = L⁻¹`, so the Mahalanobis term is `‖M (x − μ)‖²`) and
/// `log w − ½ (d log 2π + log det Σ)`.
#[derive(Clone, Debug)]
pub struct Gmm {
    /// Mixture weights (sum 1).
    pub weights: Vec<f64>,
    /// Component means.
    pub means: Vec<Row>,
    /// Component covariances.
    pub covariances: Vec<[[f64; DIM]; DIM]>,
    soa: Soa,
}

/// Components per block in the vectorised scorer.
const BLOCK: usize = 4;

/// Component-minor copy of the scoring terms, padded to whole blocks (padding has
/// `log_norm = −∞`).
#[derive(Clone, Debug, Default)]
struct Soa {
    blocks: usize,
    /// The mixture is the quaternion-mirror pairing of its first half (as the trainer writes
    /// it): `soa` then holds only the first half and each mirror's Mahalanobis term shares the
    /// position part of the product with its base.
    paired: bool,
    mu: Vec<[[f64; BLOCK]; DIM]>,
    m: Vec<[[f64; BLOCK]; TRI]>,
    ln: Vec<[f64; BLOCK]>,
}

impl Soa {
    fn new(means: &[Row], inv_chol: &[[f64; TRI]], log_norm: &[f64], paired: bool) -> Self {
        let k = if paired { means.len() / 2 } else { means.len() };
        let blocks = k.div_ceil(BLOCK);
        let mut s = Self {
            blocks,
            paired,
            mu: vec![[[0.0; BLOCK]; DIM]; blocks],
            m: vec![[[0.0; BLOCK]; TRI]; blocks],
            ln: vec![[f64::NEG_INFINITY; BLOCK]; blocks],
        };
        for c in 0..k {
            let (b, j) = (c / BLOCK, c % BLOCK);
            for i in 0..DIM {
                s.mu[b][i][j] = means[c][i];
            }
            for t in 0..TRI {
                s.m[b][t][j] = inv_chol[c][t];
            }
            s.ln[b][j] = log_norm[c];
        }
        s
    }
}

/// Lower Cholesky factor of a 7 × 7 matrix, or `None` when it is not positive definite.
pub(crate) fn cholesky7(a: &[[f64; DIM]; DIM]) -> Option<[[f64; DIM]; DIM]> {
    let mut l = [[0.0; DIM]; DIM];
    for j in 0..DIM {
        let mut d = a[j][j];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        if d.is_nan() || d <= 0.0 {
            return None;
        }
        l[j][j] = d.sqrt();
        for i in j + 1..DIM {
            let mut s = a[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            l[i][j] = s / l[j][j];
        }
    }
    Some(l)
}

fn invert_lower(l: &[[f64; DIM]; DIM]) -> [f64; TRI] {
    let mut m = [[0.0; DIM]; DIM];
    for c in 0..DIM {
        m[c][c] = 1.0 / l[c][c];
        for r in c + 1..DIM {
            let mut s = 0.0;
            for k in c..r {
                s -= l[r][k] * m[k][c];
            }
            m[r][c] = s / l[r][r];
        }
    }
    let mut packed = [0.0; TRI];
    let mut i = 0;
    for (r, row) in m.iter().enumerate() {
        for &v in &row[..=r] {
            packed[i] = v;
            i += 1;
        }
    }
    packed
}

impl Gmm {
    /// Builds the scoring terms; fails when a covariance is not positive definite.
    pub fn new(
        weights: Vec<f64>,
        means: Vec<Row>,
        covariances: Vec<[[f64; DIM]; DIM]>,
    ) -> std::result::Result<Self, usize> {
        let mut inv_chol = Vec::with_capacity(weights.len());
        let mut log_norm = Vec::with_capacity(weights.len());
        for (k, (w, c)) in weights.iter().zip(&covariances).enumerate() {
            let l = cholesky7(c).ok_or(k)?;
            let logdet: f64 = (0..DIM).map(|i| 2.0 * l[i][i].ln()).sum();
            inv_chol.push(invert_lower(&l));
            log_norm.push(w.ln() - 0.5 * (DIM as f64 * (2.0 * std::f64::consts::PI).ln() + logdet));
        }
        let paired = is_mirror_paired(&weights, &means, &covariances);
        let soa = Soa::new(&means, &inv_chol, &log_norm, paired);
        Ok(Self {
            weights,
            covariances,
            soa,
            means,
        })
    }

    /// Number of components.
    pub fn components(&self) -> usize {
        self.weights.len()
    }

    /// Length of the buffer [`Self::component_log_probs`] fills: K rounded up to whole blocks
    /// (padding entries are `−∞`).
    #[inline]
    pub(crate) fn padded_components(&self) -> usize {
        if self.soa.paired {
            2 * self.soa.blocks * BLOCK
        } else {
            self.soa.blocks * BLOCK
        }
    }

    /// Weighted component log-densities `log w_k + log N(x; μ_k, Σ_k)` into `out` (length
    /// [`Self::padded_components`]; entries past K are `−∞`).
    /// Components are evaluated in blocks of [`BLOCK`] from a component-minor copy of the
    /// parameters, so the Mahalanobis products vectorise.
    ///
    /// Compiled for AVX as well and chosen at run time where the CPU has it (four lanes
    /// instead of SSE2's two; the same IEEE operations, so the same bits: no FMA contraction).
    #[inline]
    pub(crate) fn component_log_probs(&self, x: &Row, out: &mut [f64]) {
        component_log_probs(self, x, out);
    }

    /// The body of [`Self::component_log_probs`].
    #[inline(always)]
    fn component_log_probs_body(&self, x: &Row, out: &mut [f64]) {
        let soa = &self.soa;
        debug_assert_eq!(out.len(), self.padded_components());
        if soa.paired {
            self.paired_log_probs(x, out);
            return;
        }
        for (b, out) in out.chunks_exact_mut(BLOCK).enumerate() {
            let mu = &soa.mu[b];
            let m = &soa.m[b];
            let mut d = [[0.0; BLOCK]; DIM];
            for i in 0..DIM {
                for j in 0..BLOCK {
                    d[i][j] = x[i] - mu[i][j];
                }
            }
            let mut maha = [0.0; BLOCK];
            let mut idx = 0;
            for r in 0..DIM {
                let mut y = [0.0; BLOCK];
                for dc in &d[..=r] {
                    let mr = &m[idx];
                    for j in 0..BLOCK {
                        y[j] += mr[j] * dc[j];
                    }
                    idx += 1;
                }
                for j in 0..BLOCK {
                    maha[j] += y[j] * y[j];
                }
            }
            let ln = &soa.ln[b];
            for j in 0..BLOCK {
                out[j] = ln[j] - 0.5 * maha[j];
            }
        }
    }

    /// [`Self::component_log_probs`] for a mirror-paired mixture: base `c` and mirror `K/2 + c`
    /// share `M_p d_p`. Mirror of `(μ, M = L⁻¹)` is `(Dμ, DMD)`, so its term is
    /// `‖M [x_p − μ_p; −(x_q + μ_q)]‖²`.
    #[inline(always)]
    fn paired_log_probs(&self, x: &Row, out: &mut [f64]) {
        let soa = &self.soa;
        let half = soa.blocks * BLOCK;
        let (base_out, mirror_out) = out.split_at_mut(half);
        for (b, (bo, mo)) in base_out
            .chunks_exact_mut(BLOCK)
            .zip(mirror_out.chunks_exact_mut(BLOCK))
            .enumerate()
        {
            let mu = &soa.mu[b];
            let m = &soa.m[b];
            let mut dp = [[0.0; BLOCK]; 3];
            let mut dq = [[0.0; BLOCK]; 4];
            let mut sq = [[0.0; BLOCK]; 4];
            for i in 0..3 {
                for j in 0..BLOCK {
                    dp[i][j] = x[i] - mu[i][j];
                }
            }
            for i in 0..4 {
                for j in 0..BLOCK {
                    dq[i][j] = x[3 + i] - mu[3 + i][j];
                    sq[i][j] = x[3 + i] + mu[3 + i][j];
                }
            }
            let mut maha = [0.0; BLOCK];
            let mut maha_m = [0.0; BLOCK];
            let mut idx = 0;
            for r in 0..DIM {
                let mut p = [0.0; BLOCK];
                for dc in &dp[..r.min(2) + 1] {
                    let mr = &m[idx];
                    for j in 0..BLOCK {
                        p[j] += mr[j] * dc[j];
                    }
                    idx += 1;
                }
                if r < 3 {
                    for j in 0..BLOCK {
                        let pp = p[j] * p[j];
                        maha[j] += pp;
                        maha_m[j] += pp;
                    }
                    continue;
                }
                let mut a = [0.0; BLOCK];
                let mut bq = [0.0; BLOCK];
                for i in 0..=(r - 3) {
                    let mr = &m[idx];
                    for j in 0..BLOCK {
                        a[j] += mr[j] * dq[i][j];
                        bq[j] += mr[j] * sq[i][j];
                    }
                    idx += 1;
                }
                for j in 0..BLOCK {
                    let y = p[j] + a[j];
                    let ym = p[j] - bq[j];
                    maha[j] += y * y;
                    maha_m[j] += ym * ym;
                }
            }
            let ln = &soa.ln[b];
            for j in 0..BLOCK {
                bo[j] = ln[j] - 0.5 * maha[j];
                mo[j] = ln[j] - 0.5 * maha_m[j];
            }
        }
    }

    /// `log p(x)` of a row as given (no canonicalisation), by log-sum-exp.
    pub fn log_likelihood_row(&self, x: &Row) -> f64 {
        let k = self.padded_components();
        let mut buf = [0.0; 256];
        if k <= buf.len() {
            let l = &mut buf[..k];
            self.component_log_probs(x, l);
            log_sum_exp(l)
        } else {
            let mut v = vec![0.0; k];
            self.component_log_probs(x, &mut v);
            log_sum_exp(&v)
        }
    }

    /// `log p` of a pose, canonicalised first (a pose and its negated quaternion score
    /// identically).
    pub fn log_likelihood_pose(&self, pose: &Pose) -> f64 {
        self.log_likelihood_row(&canonical_pose_row(pose))
    }

    /// `log p` of a row `[p, q]` whose quaternion is canonicalised to `w ≥ 0` first (it is
    /// normalised too). Used by `qgmm score`.
    pub fn log_likelihood_canonical(&self, x: &Row) -> f64 {
        let q = [x[3], x[4], x[5], x[6]];
        let n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
        let q = if (n2 - 1.0).abs() <= 4.0 * f64::EPSILON {
            q
        } else {
            quat::normalize(q).unwrap_or([0.0, 0.0, 0.0, 1.0])
        };
        let q = quat::canonical_w_positive(q);
        self.log_likelihood_row(&[x[0], x[1], x[2], q[0], q[1], q[2], q[3]])
    }
}

/// [`Gmm::component_log_probs`], compiled for the baseline and for AVX.
#[multiversion::multiversion(targets("x86_64+avx"))]
fn component_log_probs(gmm: &Gmm, x: &Row, out: &mut [f64]) {
    gmm.component_log_probs_body(x, out);
}

/// True when the second half of the mixture is exactly the quaternion mirror of the first
/// (`w` equal, `μ' = Dμ`, `Σ' = DΣD`) and the half is a whole number of blocks.
fn is_mirror_paired(w: &[f64], mu: &[Row], cov: &[[[f64; DIM]; DIM]]) -> bool {
    const D: [f64; DIM] = [1.0, 1.0, 1.0, -1.0, -1.0, -1.0, -1.0];
    let k = w.len();
    if !k.is_multiple_of(2) || !(k / 2).is_multiple_of(BLOCK) {
        return false;
    }
    let h = k / 2;
    (0..h).all(|c| {
        w[c] == w[h + c]
            && (0..DIM).all(|i| mu[h + c][i] == D[i] * mu[c][i])
            && (0..DIM).all(|i| (0..DIM).all(|j| cov[h + c][i][j] == D[i] * D[j] * cov[c][i][j]))
    })
}

/// `log Σ exp(v)`, stable. Terms more than 40 nats below the maximum are skipped: together
/// they change the sum by less than `len · e⁻⁴⁰` relative, i.e. rounding.
#[inline]
pub(crate) fn log_sum_exp(v: &[f64]) -> f64 {
    let m = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !m.is_finite() {
        return m;
    }
    let mut sum = 0.0;
    for &x in v {
        if x > m - 40.0 {
            sum += (x - m).exp();
        }
    }
    m + sum.ln()
}

/// Metadata stored beside the parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QgmmMeta {
    /// Robot (shipped name or URDF path) the model was trained for.
    pub robot: String,
    /// Tip link.
    pub tip: String,
    /// TCP offset `tip_from_tcp`: position (m).
    pub tcp_offset_position: [f64; 3],
    /// TCP offset: quaternion `[x, y, z, w]`.
    pub tcp_offset_quaternion_xyzw: [f64; 4],
    /// Training samples (table-filtered poses).
    pub samples: usize,
    /// Held-out samples used for the threshold.
    pub held_out: usize,
    /// Seed.
    pub seed: u64,
    /// Table height (m, base frame); poses below it were removed.
    pub table_z: f64,
    /// Gaussians in the exported mixture (`2 × component_pairs`).
    pub components: usize,
    /// Trained components, each exported with its quaternion mirror.
    pub component_pairs: usize,
    /// EM iterations run.
    pub iterations: usize,
    /// Whether EM met its tolerance before `max_iter`.
    pub converged: bool,
    /// Convergence tolerance on the change of mean log-likelihood.
    pub tol: f64,
    /// Covariance regularisation added to the diagonal.
    pub reg_covar: f64,
    /// Mean log-likelihood of the training samples under the final parameters (nats/sample).
    pub final_mean_log_likelihood: f64,
    /// Mean log-likelihood per EM iteration (before each M-step, as scikit-learn reports).
    pub log_likelihood_curve: Vec<f64>,
    /// Percentile of held-out log-likelihoods the threshold was taken at.
    pub threshold_percentile: f64,
    /// Held-out log-likelihood percentiles 1, 5, 50.
    pub held_out_percentiles: [f64; 3],
    /// How quaternion signs were handled.
    pub canonicalisation: String,
    /// Wall-clock training time (s).
    pub train_seconds: f64,
    /// The robot's content identity (chain, tip, TCP offset): a model is used for any robot
    /// with the same identity, whatever its path. Files written before it was stored match by
    /// robot name or canonical path, tip and offset.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub identity: Option<crate::robot::RobotIdentity>,
}

/// The model file: `weights` (K), `means` (K × 7), `covariances` (K × 7 × 7), `threshold`,
/// `meta`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QgmmFile {
    /// Mixture weights.
    pub weights: Vec<f64>,
    /// Means, rows `[px, py, pz, qx, qy, qz, qw]`.
    pub means: Vec<Vec<f64>>,
    /// Full covariances.
    pub covariances: Vec<Vec<Vec<f64>>>,
    /// Reachability threshold τ on `log p` (Eq. 11).
    pub threshold: f64,
    /// Training metadata.
    pub meta: QgmmMeta,
}

impl QgmmFile {
    /// From a fitted mixture.
    pub fn from_gmm(gmm: &Gmm, threshold: f64, meta: QgmmMeta) -> Self {
        Self {
            weights: gmm.weights.clone(),
            means: gmm.means.iter().map(|m| m.to_vec()).collect(),
            covariances: gmm
                .covariances
                .iter()
                .map(|c| c.iter().map(|r| r.to_vec()).collect())
                .collect(),
            threshold,
            meta,
        }
    }

    /// Parses and validates a model file's text; errors name `source` and the field.
    pub fn parse(text: &str, source: &str) -> Result<(Self, Gmm)> {
        let f: Self = crate::io::parse_json(text, source)?;
        let gmm = f.validate(source)?;
        Ok((f, gmm))
    }

    /// Reads and validates a model file.
    pub fn load(path: &std::path::Path) -> Result<(Self, Gmm)> {
        Self::parse(&crate::io::read_text(path)?, &path.display().to_string())
    }

    /// Writes the model atomically.
    pub fn save(&self, path: &std::path::Path) -> Result<()> {
        let text = serde_json::to_string_pretty(self).map_err(|e| Error::Internal {
            what: "serialising a QGMM model",
            message: e.to_string(),
        })?;
        crate::io::write_atomic(path, text.as_bytes())
    }

    /// Checks shapes, finiteness, weights, symmetry and positive-definiteness.
    pub fn validate(&self, source: &str) -> Result<Gmm> {
        let bad = |field: String, msg: String| Error::invalid(source, field, msg);
        let k = self.weights.len();
        if k == 0 {
            return Err(bad("weights".into(), "is empty".into()));
        }
        if k > 2 * crate::limits::MAX_QGMM_COMPONENTS {
            return Err(bad(
                "weights".into(),
                format!(
                    "has {k} Gaussians, more than the limit of {}",
                    2 * crate::limits::MAX_QGMM_COMPONENTS
                ),
            ));
        }
        if self.means.len() != k {
            return Err(bad(
                "means".into(),
                format!("has {} rows, weights has {k}", self.means.len()),
            ));
        }
        if self.covariances.len() != k {
            return Err(bad(
                "covariances".into(),
                format!("has {} matrices, weights has {k}", self.covariances.len()),
            ));
        }
        if !self.threshold.is_finite() {
            return Err(bad(
                "threshold".into(),
                format!("{} is not finite", self.threshold),
            ));
        }
        for (i, w) in self.weights.iter().enumerate() {
            if !w.is_finite() || *w <= 0.0 {
                return Err(bad(
                    format!("weights[{i}]"),
                    format!("{w} is not a positive number"),
                ));
            }
        }
        let sum: f64 = self.weights.iter().sum();
        if (sum - 1.0).abs() > 1e-6 {
            return Err(bad("weights".into(), format!("sum to {sum}, not 1")));
        }
        let mut means = Vec::with_capacity(k);
        for (i, m) in self.means.iter().enumerate() {
            if m.len() != DIM {
                return Err(bad(
                    format!("means[{i}]"),
                    format!("has {} values, expected {DIM}", m.len()),
                ));
            }
            if let Some(j) = m.iter().position(|v| !v.is_finite()) {
                return Err(bad(
                    format!("means[{i}][{j}]"),
                    format!("{} is not finite", m[j]),
                ));
            }
            means.push(std::array::from_fn(|j| m[j]));
        }
        let mut covs = Vec::with_capacity(k);
        for (i, c) in self.covariances.iter().enumerate() {
            if c.len() != DIM || c.iter().any(|r| r.len() != DIM) {
                return Err(bad(
                    format!("covariances[{i}]"),
                    format!("is not {DIM}×{DIM}"),
                ));
            }
            let mut a = [[0.0; DIM]; DIM];
            for r in 0..DIM {
                for s in 0..DIM {
                    let v = c[r][s];
                    if !v.is_finite() {
                        return Err(bad(
                            format!("covariances[{i}][{r}][{s}]"),
                            format!("{v} is not finite"),
                        ));
                    }
                    a[r][s] = v;
                }
            }
            for r in 0..DIM {
                for s in 0..r {
                    let scale = a[r][r].abs().max(a[s][s].abs()).max(1e-300);
                    if (a[r][s] - a[s][r]).abs() > 1e-9 * scale {
                        return Err(bad(
                            format!("covariances[{i}]"),
                            format!(
                                "is not symmetric ([{r}][{s}] = {} vs [{s}][{r}] = {})",
                                a[r][s], a[s][r]
                            ),
                        ));
                    }
                }
            }
            covs.push(a);
        }
        Gmm::new(self.weights.clone(), means, covs).map_err(|i| {
            bad(
                format!("covariances[{i}]"),
                "is not positive definite".into(),
            )
        })
    }

    /// Refuses a model trained for another robot, tip or TCP offset; the error names what
    /// differs (with the stored identity: the joint, the tip or the offset).
    pub fn check_robot(&self, model: &crate::robot::Model, source: &str) -> Result<()> {
        let m = &self.meta;
        if let Some(id) = &m.identity {
            return match id.difference(&crate::robot::RobotIdentity::of(model)) {
                None => Ok(()),
                Some(d) => Err(Error::invalid(
                    source,
                    "meta.identity",
                    format!(
                        "model trained for robot {} tip {}, but the scene's robot {} differs: {d}",
                        m.robot, m.tip, model.origin
                    ),
                )),
            };
        }
        let off = model.tcp_offset;
        let q = off.quaternion_xyzw();
        let same_offset = (0..3).all(|i| (m.tcp_offset_position[i] - off.pos[i]).abs() < 1e-9)
            && (0..4).all(|i| (m.tcp_offset_quaternion_xyzw[i] - q[i]).abs() < 1e-9);
        // The same file by two paths (`a/../a/r.urdf`, relative and absolute) is the same robot.
        let canonical = |p: &str| std::fs::canonicalize(p).ok();
        let same_robot = m.robot == model.origin
            || canonical(&m.robot).is_some_and(|a| Some(a) == canonical(&model.origin));
        if !same_robot || m.tip != model.tip_link || !same_offset {
            return Err(Error::invalid(
                source,
                "meta",
                format!(
                    "model trained for robot {} tip {} TCP offset {:?}/{:?}, but the scene's robot is {} tip {} TCP offset {:?}/{:?}",
                    m.robot,
                    m.tip,
                    m.tcp_offset_position,
                    m.tcp_offset_quaternion_xyzw,
                    model.origin,
                    model.tip_link,
                    [off.pos.x, off.pos.y, off.pos.z],
                    q
                ),
            ));
        }
        Ok(())
    }
}

const RM75_QGMM: &str = include_str!("../../../../assets/qgmm/rm75.json");
const PANDA_QGMM: &str = include_str!("../../../../assets/qgmm/panda.json");

/// The shipped, pre-trained model for a shipped robot name (`rm75`, `panda`), embedded in the
/// binary. `None` for other robots.
pub fn shipped_model(robot: &str) -> Option<Result<(QgmmFile, Gmm)>> {
    let text = match robot {
        "rm75" => RM75_QGMM,
        "panda" => PANDA_QGMM,
        _ => return None,
    };
    Some(QgmmFile::parse(
        text,
        &format!("shipped QGMM model for {robot}"),
    ))
}
