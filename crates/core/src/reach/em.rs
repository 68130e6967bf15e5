//! EM for a full-covariance Gaussian mixture (scikit-learn semantics): k-means++ initialisation
//! (seeded) refined by Lloyd iterations, `reg_covar` added to the diagonal, log-sum-exp
//! responsibilities, Cholesky log-densities, convergence when the mean log-likelihood changes by
//! less than `tol`. E- and M-step statistics are computed per fixed chunk of rows in parallel and
//! reduced in chunk order, so results are bit-identical on any number of threads.

// Dense numeric kernels: index loops over fixed-size arrays read like the formulas.
#![allow(clippy::needless_range_loop)]

use rand::SeedableRng as _;
use rayon::prelude::*;

use super::model::{Gmm, log_sum_exp};
use super::{DIM, Row};
use crate::{Error, Result};

const TRI: usize = DIM * (DIM + 1) / 2;
const CHUNK: usize = 4096;

/// EM settings.
#[derive(Clone, Copy, Debug)]
pub struct EmOptions {
    /// Mixture components K.
    pub components: usize,
    /// Iteration cap.
    pub max_iter: usize,
    /// Tolerance on the change of mean log-likelihood.
    pub tol: f64,
    /// Added to every covariance diagonal.
    pub reg_covar: f64,
    /// Seed of k-means++.
    pub seed: u64,
    /// Lloyd iterations after k-means++ seeding.
    pub kmeans_iters: usize,
    /// Fit a quaternion-sign-symmetric mixture: `components` pairs `(w/2, μ, Σ)` and
    /// `(w/2, Dμ, DΣD)` with `D = diag(1, 1, 1, −1, −1, −1, −1)`, by EM on the tied model. The
    /// exported mixture then has `2 · components` Gaussians and `p(q) = p(−q)` exactly.
    pub symmetric_quaternion: bool,
}

impl Default for EmOptions {
    fn default() -> Self {
        Self {
            components: 24,
            max_iter: 100,
            tol: 1e-3,
            reg_covar: 1e-6,
            seed: 0,
            kmeans_iters: 10,
            symmetric_quaternion: false,
        }
    }
}

/// What training did.
#[derive(Clone, Debug)]
pub struct TrainReport {
    /// EM iterations.
    pub iterations: usize,
    /// Met `tol` before `max_iter`.
    pub converged: bool,
    /// Mean log-likelihood at each iteration's E-step.
    pub curve: Vec<f64>,
    /// Mean log-likelihood under the final parameters.
    pub final_mean_log_likelihood: f64,
}

/// Sufficient statistics of one chunk.
#[derive(Clone)]
struct Stats {
    ll: f64,
    nk: Vec<f64>,
    s1: Vec<[f64; DIM]>,
    s2: Vec<[f64; TRI]>,
}

impl Stats {
    fn new(k: usize) -> Self {
        Self {
            ll: 0.0,
            nk: vec![0.0; k],
            s1: vec![[0.0; DIM]; k],
            s2: vec![[0.0; TRI]; k],
        }
    }

    fn add_weighted(&mut self, k: usize, r: f64, x: &Row) {
        self.nk[k] += r;
        let s1 = &mut self.s1[k];
        for i in 0..DIM {
            s1[i] += r * x[i];
        }
        let s2 = &mut self.s2[k];
        let mut idx = 0;
        for i in 0..DIM {
            let rx = r * x[i];
            for &xj in &x[..=i] {
                s2[idx] += rx * xj;
                idx += 1;
            }
        }
    }

    fn merge(&mut self, o: &Self) {
        self.ll += o.ll;
        for k in 0..self.nk.len() {
            self.nk[k] += o.nk[k];
            for i in 0..DIM {
                self.s1[k][i] += o.s1[k][i];
            }
            for i in 0..TRI {
                self.s2[k][i] += o.s2[k][i];
            }
        }
    }
}

/// Reduces per-chunk statistics in chunk order (deterministic).
fn reduce(parts: &[Stats], k: usize) -> Stats {
    let mut total = Stats::new(k);
    for p in parts {
        total.merge(p);
    }
    total
}

/// `D = diag(1, 1, 1, −1, −1, −1, −1)` as signs.
const MIRROR: [f64; DIM] = [1.0, 1.0, 1.0, -1.0, -1.0, -1.0, -1.0];

/// Folds the statistics of a 2K mirrored mixture into K pair statistics (component `k` plus
/// the `D`-mapped statistics of its mirror `k + K`).
fn fold_mirrored(st: &Stats) -> Stats {
    let k = st.nk.len() / 2;
    let mut out = Stats::new(k);
    out.ll = st.ll;
    for c in 0..k {
        let m = c + k;
        out.nk[c] = st.nk[c] + st.nk[m];
        for i in 0..DIM {
            out.s1[c][i] = st.s1[c][i] + MIRROR[i] * st.s1[m][i];
        }
        let mut idx = 0;
        for i in 0..DIM {
            for j in 0..=i {
                out.s2[c][idx] = st.s2[c][idx] + MIRROR[i] * MIRROR[j] * st.s2[m][idx];
                idx += 1;
            }
        }
    }
    out
}

/// The mirrored 2K mixture of K pair parameters (weights halved).
fn mirrored(g: &Gmm) -> Result<Gmm> {
    let k = g.components();
    let mut w = Vec::with_capacity(2 * k);
    let mut mu = Vec::with_capacity(2 * k);
    let mut cov = Vec::with_capacity(2 * k);
    for c in 0..k {
        w.push(0.5 * g.weights[c]);
        mu.push(g.means[c]);
        cov.push(g.covariances[c]);
    }
    for c in 0..k {
        w.push(0.5 * g.weights[c]);
        mu.push(std::array::from_fn(|i| MIRROR[i] * g.means[c][i]));
        cov.push(std::array::from_fn(|i| {
            std::array::from_fn(|j| MIRROR[i] * MIRROR[j] * g.covariances[c][i][j])
        }));
    }
    Gmm::new(w, mu, cov)
        .map_err(|c| Error::invalid("EM", format!("covariances[{c}]"), "not positive definite"))
}

/// M-step: parameters from statistics.
fn params_from_stats(st: &Stats, n: usize, reg: f64) -> Result<Gmm> {
    let k = st.nk.len();
    let mut weights = Vec::with_capacity(k);
    let mut means = Vec::with_capacity(k);
    let mut covs = Vec::with_capacity(k);
    for c in 0..k {
        let nk = st.nk[c] + 10.0 * f64::EPSILON;
        weights.push(nk / n as f64);
        let mu: Row = std::array::from_fn(|i| st.s1[c][i] / nk);
        let mut cov = [[0.0; DIM]; DIM];
        let mut idx = 0;
        for i in 0..DIM {
            for j in 0..=i {
                let v = st.s2[c][idx] / nk - mu[i] * mu[j];
                cov[i][j] = v;
                cov[j][i] = v;
                idx += 1;
            }
            cov[i][i] += reg;
        }
        means.push(mu);
        covs.push(cov);
    }
    let sum: f64 = weights.iter().sum();
    for w in &mut weights {
        *w /= sum;
    }
    Gmm::new(weights, means, covs).map_err(|c| {
        Error::invalid(
            "EM",
            format!("covariances[{c}]"),
            "became singular; increase reg_covar or use fewer components",
        )
    })
}

/// One E-step pass: mean log-likelihood under `gmm` and the statistics for the next M-step.
fn e_step(gmm: &Gmm, data: &[Row]) -> Stats {
    let k = gmm.components();
    let parts: Vec<Stats> = data
        .par_chunks(CHUNK)
        .map(|chunk| {
            let mut st = Stats::new(k);
            let mut lp = vec![0.0; gmm.padded_components()];
            for x in chunk {
                gmm.component_log_probs(x, &mut lp);
                let lse = log_sum_exp(&lp);
                st.ll += lse;
                for (c, &l) in lp[..k].iter().enumerate() {
                    if l < lse - 28.0 {
                        continue; // responsibility below 1e-12
                    }
                    let r = (l - lse).exp();
                    // Responsibilities below 1e-12 change no statistic beyond rounding.
                    if r > 1e-12 {
                        st.add_weighted(c, r, x);
                    }
                }
            }
            st
        })
        .collect();
    reduce(&parts, k)
}

fn dist2(a: &Row, b: &Row) -> f64 {
    (0..DIM).map(|i| (a[i] - b[i]) * (a[i] - b[i])).sum()
}

/// k-means++ seeding plus Lloyd iterations; returns hard-assignment statistics.
fn kmeans_init(data: &[Row], o: &EmOptions) -> Stats {
    use rand::RngExt as _;
    let k = o.components;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(o.seed);
    let mut centres: Vec<Row> = vec![data[rng.random_range(0..data.len())]];
    let mut d2: Vec<f64> = data.par_iter().map(|x| dist2(x, &centres[0])).collect();
    while centres.len() < k {
        let total: f64 = d2.iter().sum();
        let pick = if total > 0.0 {
            let mut t = rng.random_range(0.0..total);
            let mut idx = data.len() - 1;
            for (i, &d) in d2.iter().enumerate() {
                if t < d {
                    idx = i;
                    break;
                }
                t -= d;
            }
            idx
        } else {
            rng.random_range(0..data.len())
        };
        let c = data[pick];
        centres.push(c);
        d2.par_iter_mut()
            .zip(data.par_iter())
            .for_each(|(d, x)| *d = d.min(dist2(x, &c)));
    }
    let assign = |centres: &[Row]| -> Stats {
        let parts: Vec<Stats> = data
            .par_chunks(CHUNK)
            .map(|chunk| {
                let mut st = Stats::new(k);
                for x in chunk {
                    let mut best = (f64::INFINITY, 0);
                    for (c, m) in centres.iter().enumerate() {
                        let d = dist2(x, m);
                        if d < best.0 {
                            best = (d, c);
                        }
                    }
                    st.add_weighted(best.1, 1.0, x);
                }
                st
            })
            .collect();
        reduce(&parts, k)
    };
    let mut st = assign(&centres);
    for _ in 0..o.kmeans_iters {
        for c in 0..k {
            if st.nk[c] > 0.0 {
                centres[c] = std::array::from_fn(|i| st.s1[c][i] / st.nk[c]);
            }
        }
        st = assign(&centres);
    }
    st
}

/// Fits a mixture to `data`. `progress(iteration, mean_ll)` is called after every iteration.
pub fn fit(
    data: &[Row],
    o: &EmOptions,
    mut progress: impl FnMut(usize, f64),
) -> Result<(Gmm, TrainReport)> {
    if o.components == 0 || data.len() < o.components {
        return Err(Error::invalid(
            "qgmm train",
            "--components",
            format!(
                "{} components need at least as many samples (have {})",
                o.components,
                data.len()
            ),
        ));
    }
    // Centre the data (better conditioned second moments); means are shifted back at the end.
    let n = data.len();
    let mut centre = [0.0; DIM];
    for x in data {
        for i in 0..DIM {
            centre[i] += x[i];
        }
    }
    for c in &mut centre {
        *c /= n as f64;
    }
    if o.symmetric_quaternion {
        // Centring must commute with the mirror D: only the position part is shifted.
        for c in &mut centre[3..] {
            *c = 0.0;
        }
    }
    let centred: Vec<Row> = data
        .iter()
        .map(|x| std::array::from_fn(|i| x[i] - centre[i]))
        .collect();

    let sym = o.symmetric_quaternion;
    let expand = |g: Gmm| -> Result<Gmm> { if sym { mirrored(&g) } else { Ok(g) } };
    let mut gmm = expand(params_from_stats(
        &kmeans_init(&centred, o),
        n,
        o.reg_covar,
    )?)?;
    let mut curve = Vec::new();
    let mut converged = false;
    let mut prev = f64::NEG_INFINITY;
    let mut iterations = 0;
    for it in 1..=o.max_iter {
        let mut st = e_step(&gmm, &centred);
        if sym {
            st = fold_mirrored(&st);
        }
        let ll = st.ll / n as f64;
        curve.push(ll);
        gmm = expand(params_from_stats(&st, n, o.reg_covar)?)?;
        iterations = it;
        progress(it, ll);
        if (ll - prev).abs() < o.tol {
            converged = true;
            break;
        }
        prev = ll;
    }
    let final_ll = e_step(&gmm, &centred).ll / n as f64;
    let means = gmm
        .means
        .iter()
        .map(|m| std::array::from_fn(|i| m[i] + centre[i]))
        .collect();
    let gmm = Gmm::new(gmm.weights.clone(), means, gmm.covariances.clone())
        .map_err(|c| Error::invalid("EM", format!("covariances[{c}]"), "not positive definite"))?;
    Ok((
        gmm,
        TrainReport {
            iterations,
            converged,
            curve,
            final_mean_log_likelihood: final_ll,
        },
    ))
}
