//! The whole training recipe: sample, fit, threshold from held-out reachable samples.

use super::em::{EmOptions, fit};
use super::model::{QgmmFile, QgmmMeta};
use super::sampling::{SampleOptions, try_sample_tcp_poses};
use super::{Gmm, Row};
use crate::Result;
use crate::robot::Model;

/// Training settings.
#[derive(Clone, Copy, Debug)]
pub struct TrainOptions {
    /// Table-filtered training poses (the paper: up to 200,000).
    pub samples: usize,
    /// Held-out poses for the threshold (default: a tenth of `samples`, at least 1,000).
    pub held_out: usize,
    /// Seed for sampling and k-means++.
    pub seed: u64,
    /// Table height (m, base frame).
    pub table_z: f64,
    /// Percentile of held-out log-likelihoods taken as τ (default 1).
    pub threshold_percentile: f64,
    /// EM settings.
    pub em: EmOptions,
}

/// Linear-interpolated percentile (`p` in 0..100) of unsorted values.
pub fn percentile(values: &[f64], p: f64) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return f64::NAN;
    }
    let pos = (p / 100.0).clamp(0.0, 1.0) * (v.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = pos.ceil() as usize;
    v[lo] + (v[hi] - v[lo]) * (pos - lo as f64)
}

/// Trains a QGMM for `model`; returns the file, the scoring mixture, and the training samples.
pub fn train(
    model: &Model,
    opts: &TrainOptions,
    progress: impl FnMut(usize, f64),
) -> Result<(QgmmFile, Gmm, Vec<Row>)> {
    let start = std::time::Instant::now();
    let samples = try_sample_tcp_poses(
        model,
        &SampleOptions {
            count: opts.samples,
            seed: opts.seed,
            table_z: opts.table_z,
            stream: 0,
        },
    )?;
    let em = EmOptions {
        seed: opts.seed,
        symmetric_quaternion: true,
        ..opts.em
    };
    let (gmm, report) = fit(&samples, &em, progress)?;
    let held = try_sample_tcp_poses(
        model,
        &SampleOptions {
            count: opts.held_out,
            seed: opts.seed,
            table_z: opts.table_z,
            stream: 1,
        },
    )?;
    let ll: Vec<f64> = {
        use rayon::prelude::*;
        held.par_iter()
            .map(|x| gmm.log_likelihood_canonical(x))
            .collect()
    };
    let threshold = percentile(&ll, opts.threshold_percentile);
    let off = model.tcp_offset;
    let meta = QgmmMeta {
        robot: model.origin.clone(),
        tip: model.tip_link.clone(),
        tcp_offset_position: [off.pos.x, off.pos.y, off.pos.z],
        tcp_offset_quaternion_xyzw: off.quaternion_xyzw(),
        samples: samples.len(),
        held_out: held.len(),
        seed: opts.seed,
        table_z: opts.table_z,
        components: gmm.components(),
        component_pairs: em.components,
        iterations: report.iterations,
        converged: report.converged,
        tol: em.tol,
        reg_covar: em.reg_covar,
        final_mean_log_likelihood: report.final_mean_log_likelihood,
        log_likelihood_curve: report.curve,
        threshold_percentile: opts.threshold_percentile,
        held_out_percentiles: [percentile(&ll, 1.0), percentile(&ll, 5.0), percentile(&ll, 50.0)],
        canonicalisation: "sign-symmetric mixture: each trained component (w/2, mu, Sigma) is paired with its quaternion mirror (w/2, D mu, D Sigma D), D = diag(1,1,1,-1,-1,-1,-1), fitted by EM on the tied model, so p(q) = p(-q); samples carry random signs (seeded); scoring canonicalises to w >= 0, ties broken by the first non-zero of x, y, z".into(),
        train_seconds: start.elapsed().as_secs_f64(),
        identity: Some(crate::robot::RobotIdentity::of(model)),
    };
    Ok((QgmmFile::from_gmm(&gmm, threshold, meta), gmm, samples))
}
