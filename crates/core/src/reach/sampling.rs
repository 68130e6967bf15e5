//! Sampling TCP poses by FK of joint configurations drawn uniformly within the limits.
//! Deterministic for any thread count: configurations come in fixed chunks, each with its own
//! ChaCha8 stream, and chunks are concatenated in index order.

use rand::SeedableRng as _;
use rayon::prelude::*;

use super::Row;
use crate::limits::MAX_SAMPLER_MISSES;
use crate::math::quat;
use crate::robot::{self, Data, Model};

/// Sampling settings.
#[derive(Clone, Copy, Debug)]
pub struct SampleOptions {
    /// Table-filtered poses wanted.
    pub count: usize,
    /// Seed.
    pub seed: u64,
    /// Poses with TCP z below this (base frame, m) are removed.
    pub table_z: f64,
    /// Stream offset, so held-out sets use streams disjoint from training.
    pub stream: u64,
}

const CHUNK: usize = 2048;

/// Samples `count` table-filtered TCP poses as rows `[p, q]`. The quaternion of each row has a
/// sign drawn at random (see the module docs on the double cover). Gives up early — returning
/// fewer rows — when no pose lies above the table after [`MAX_SAMPLER_MISSES`] draws, or
/// after `64 · count + MAX_SAMPLER_MISSES` draws in all; [`try_sample_tcp_poses`] makes that an
/// error.
pub fn sample_tcp_poses(model: &Model, opts: &SampleOptions) -> Vec<Row> {
    sample(model, opts).0
}

/// [`sample_tcp_poses`], refusing (naming `table_z`) when the table leaves too few poses.
pub fn try_sample_tcp_poses(model: &Model, opts: &SampleOptions) -> crate::Result<Vec<Row>> {
    let (rows, drawn) = sample(model, opts);
    if rows.len() < opts.count {
        return Err(crate::Error::invalid(
            "qgmm sampling",
            "table_z",
            format!(
                "only {} of {} poses lie above the table plane z = {} after {drawn} configurations: nothing (or too little) of the robot reaches above it",
                rows.len(),
                opts.count,
                opts.table_z
            ),
        ));
    }
    Ok(rows)
}

fn sample(model: &Model, opts: &SampleOptions) -> (Vec<Row>, usize) {
    let cap = opts
        .count
        .saturating_mul(64)
        .saturating_add(MAX_SAMPLER_MISSES);
    let mut drawn = 0usize;
    let mut out: Vec<Row> = Vec::with_capacity(opts.count.min(1 << 24));
    let mut next_chunk: u64 = 0;
    let batch = 32;
    while out.len() < opts.count {
        let chunks: Vec<Vec<Row>> = (next_chunk..next_chunk + batch)
            .into_par_iter()
            .map(|c| {
                let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(opts.seed);
                rng.set_stream(opts.stream.wrapping_mul(1 << 32).wrapping_add(c));
                let mut data = Data::new(model);
                let mut q = vec![0.0; model.dof()];
                let mut rows = Vec::with_capacity(CHUNK);
                for _ in 0..CHUNK {
                    model.random_configuration(&mut rng, &mut q);
                    let flip: bool = rand::RngExt::random(&mut rng);
                    let t = robot::fk(model, &mut data, &q);
                    if t.pos.z < opts.table_z {
                        continue;
                    }
                    let mut qq = quat::from_rotation(&t.rot);
                    if flip {
                        qq = qq.map(|c| -c);
                    }
                    rows.push([t.pos.x, t.pos.y, t.pos.z, qq[0], qq[1], qq[2], qq[3]]);
                }
                rows
            })
            .collect();
        next_chunk += batch;
        drawn = drawn.saturating_add(batch as usize * CHUNK);
        for c in chunks {
            out.extend(c);
        }
        if (out.is_empty() && drawn >= MAX_SAMPLER_MISSES) || drawn >= cap {
            break; // the table removes (nearly) everything; return what there is
        }
    }
    out.truncate(opts.count);
    (out, drawn)
}
