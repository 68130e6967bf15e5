//! `physv2a qgmm train|score`.

use std::path::PathBuf;

use anyhow::{Context as _, Result};
use clap::Subcommand;
use serde_json::json;

use super::common::bad;
use physv2a_core::reach::{self, EmOptions, QgmmFile, TrainOptions};

#[derive(Subcommand, Debug)]
pub(crate) enum QgmmCmd {
    /// Sample reachable TCP poses by FK and fit the QGMM reachability prior.
    Train {
        /// Shipped robot name or URDF path.
        #[arg(long)]
        robot: String,
        #[command(flatten)]
        tool: super::tool::ToolArgs,
        /// Table-filtered training poses (10 % more, at least 1,000, are drawn and held out
        /// for the threshold τ).
        #[arg(long, default_value_t = 200_000)]
        samples: usize,
        /// Mixture components.
        #[arg(long, default_value_t = 24)]
        components: usize,
        /// Seed.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Table height in the base frame (m); poses below are removed.
        #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
        table_z: f64,
        /// EM iteration cap.
        #[arg(long, default_value_t = 100)]
        max_iter: usize,
        /// Percentile of held-out log-likelihoods used as the threshold τ.
        #[arg(long, default_value_t = 1.0)]
        threshold_percentile: f64,
        /// Override τ with this value.
        #[arg(long, allow_hyphen_values = true)]
        threshold: Option<f64>,
        /// Also write the training samples (JSON rows [x,y,z,qx,qy,qz,qw]).
        #[arg(long)]
        save_samples: Option<PathBuf>,
        /// Output model file.
        #[arg(long)]
        out: PathBuf,
    },
    /// Log-likelihood of poses under a model.
    Score {
        /// Model file.
        #[arg(long)]
        model: PathBuf,
        /// JSON array of rows [x,y,z,qx,qy,qz,qw].
        #[arg(long)]
        poses: PathBuf,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
}

pub(crate) fn run(cmd: QgmmCmd) -> Result<()> {
    match cmd {
        QgmmCmd::Train {
            robot,
            tool,
            samples,
            components,
            seed,
            table_z,
            max_iter,
            threshold_percentile,
            threshold,
            save_samples,
            out,
        } => {
            if !table_z.is_finite() {
                return Err(bad("--table-z: not finite"));
            }
            if samples == 0 || samples > physv2a_core::limits::MAX_QGMM_SAMPLES {
                return Err(bad(format!(
                    "--samples: {samples} is not within 1..={}",
                    physv2a_core::limits::MAX_QGMM_SAMPLES
                )));
            }
            if components == 0
                || components > physv2a_core::limits::MAX_QGMM_COMPONENTS
                || components > samples
            {
                return Err(bad(format!(
                    "--components: {components} is not within 1..={} (and at most --samples)",
                    physv2a_core::limits::MAX_QGMM_COMPONENTS
                )));
            }
            if max_iter == 0 || max_iter > physv2a_core::limits::MAX_IK_ITERS {
                return Err(bad(format!(
                    "--max-iter: {max_iter} is not within 1..={}",
                    physv2a_core::limits::MAX_IK_ITERS
                )));
            }
            if !(0.0..=100.0).contains(&threshold_percentile) {
                return Err(bad("--threshold-percentile: must be within 0..100"));
            }
            let model = tool.model(&robot)?;
            let opts = TrainOptions {
                samples,
                held_out: (samples / 10).max(1000),
                seed,
                table_z,
                threshold_percentile,
                em: EmOptions {
                    components,
                    max_iter,
                    ..EmOptions::default()
                },
            };
            let bar = indicatif::ProgressBar::new(max_iter as u64);
            bar.set_style(
                indicatif::ProgressStyle::with_template("EM {bar:30} iteration {pos}/{len} {msg}")
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            bar.set_message("sampling");
            let (mut file, _gmm, rows) = reach::train(&model, &opts, |it, ll| {
                bar.set_position(it as u64);
                bar.set_message(format!("mean log-likelihood {ll:.4}"));
            })?;
            bar.finish_and_clear();
            if let Some(t) = threshold {
                if !t.is_finite() {
                    return Err(bad("--threshold: not finite"));
                }
                file.threshold = t;
            }
            file.save(&out)?;
            if let Some(p) = save_samples {
                let text = serde_json::to_string(&rows)?;
                physv2a_core::io::write_atomic(&p, text.as_bytes())?;
            }
            let m = &file.meta;
            println!(
                "trained {} components on {} poses of {} (tip {}) in {:.2} s: {} EM iterations ({}), mean log-likelihood {:.4} nats/sample",
                m.components,
                m.samples,
                m.robot,
                m.tip,
                m.train_seconds,
                m.iterations,
                if m.converged {
                    "converged"
                } else {
                    "hit max_iter"
                },
                m.final_mean_log_likelihood
            );
            println!(
                "held-out log-likelihood percentiles ({} poses): p1 {:.3}, p5 {:.3}, p50 {:.3}; threshold tau = {:.3}{}",
                m.held_out,
                m.held_out_percentiles[0],
                m.held_out_percentiles[1],
                m.held_out_percentiles[2],
                file.threshold,
                if threshold.is_some() {
                    " (overridden)"
                } else {
                    ""
                }
            );
            println!("wrote {}", out.display());
            Ok(())
        }
        QgmmCmd::Score { model, poses, json } => {
            let (file, gmm) = QgmmFile::load(&model)?;
            let src = poses.display().to_string();
            let text = physv2a_core::io::read_text(&poses)?;
            let rows: Vec<Vec<f64>> = serde_json::from_str(&text).map_err(|e| {
                bad(format!("{src}: line {} column {}: {e} (expected a JSON array of [x,y,z,qx,qy,qz,qw] rows)", e.line(), e.column()))
            })?;
            if rows.len() > physv2a_core::limits::MAX_POSES {
                return Err(bad(format!(
                    "{src}: has {} poses, more than the limit of {}",
                    rows.len(),
                    physv2a_core::limits::MAX_POSES
                )));
            }
            let mut ll = Vec::with_capacity(rows.len());
            for (i, r) in rows.iter().enumerate() {
                if r.len() != reach::DIM {
                    return Err(bad(format!(
                        "{src}: [{i}]: has {} values, expected 7",
                        r.len()
                    )));
                }
                if let Some(j) = r.iter().position(|v| !v.is_finite()) {
                    return Err(bad(format!("{src}: [{i}][{j}]: {} is not finite", r[j])));
                }
                let n = physv2a_core::math::quat::norm([r[3], r[4], r[5], r[6]]);
                if (n - 1.0).abs() > 1e-3 {
                    return Err(bad(format!(
                        "{src}: [{i}]: quaternion norm {n:.6} is not 1 (tolerance 1e-3)"
                    )));
                }
                let x: reach::Row = std::array::from_fn(|j| r[j]);
                ll.push(gmm.log_likelihood_canonical(&x));
            }
            if json {
                println!(
                    "{}",
                    serde_json::to_string(
                        &json!({ "log_likelihood": ll, "threshold": file.threshold })
                    )
                    .context("json")?
                );
            } else {
                for (i, l) in ll.iter().enumerate() {
                    println!(
                        "{i:>6} {l:>12.4} {}",
                        if *l >= file.threshold {
                            "reachable prior"
                        } else {
                            "below tau"
                        }
                    );
                }
            }
            Ok(())
        }
    }
}
