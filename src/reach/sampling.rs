//! Sampling TCP poses by FK of joint configurations drawn uniformly within the limits.
//! Deterministic for any thread count: configurations come in fixed chunks, each with its own
//! ChaCha8 stream, and chunks are concatenated in index order.

use rand::SeedableRng as _;
use rayon::prelude::*;

use super::Row;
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
/// sign drawn at random (see the module docs on the double cover).
pub fn sample_tcp_poses(model: &Model, opts: &SampleOptions) -> Vec<Row> {
    let mut out: Vec<Row> = Vec::with_capacity(opts.count);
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
        for c in chunks {
            out.extend(c);
        }
        if next_chunk > 1 << 24 {
            break; // the table removes (nearly) everything; return what there is
        }
    }
    out.truncate(opts.count);
    out
}
