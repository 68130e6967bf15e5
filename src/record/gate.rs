//! The gate's 2D and text views: funnel, reasons table, rejection log, timings, the singularity
//! map, the selected trajectory's time series, and the diagnosis.

use rerun::{
    BarChart, Color, LineStrips2D, Points2D, RecordingStream, Scalars, SeriesLines, TextDocument,
    TextLog, TextLogLevel, TimeColumn,
};

use super::world::verdict_color;
use crate::plan::{Trace, Verdict};

fn num(v: f64) -> String {
    if !v.is_finite() {
        format!("{v}")
    } else if v != 0.0 && (v.abs() < 1e-3 || v.abs() >= 1e4) {
        format!("{v:.3e}")
    } else {
        format!("{v:.4}")
    }
}

/// Log10 of κ for the map (κ = ∞ is drawn at 6).
fn log_kappa(k: f64) -> f64 {
    if k.is_finite() {
        k.max(1.0).log10()
    } else {
        6.0
    }
}

/// The singularity map's x scale: σ_min(J_s) in [0, ~1] is stretched to the width of log10 κ.
const SIGMA_X_SCALE: f64 = 4.0;

pub(crate) fn log_gate(rec: &RecordingStream, t: &Trace) -> rerun::RecordingStreamResult<()> {
    // Funnel.
    let values: Vec<f64> = t.funnel.iter().map(|f| f.remaining as f64).collect();
    rec.log_static(
        "gate/funnel",
        &BarChart::new(values).with_color(Color::from_rgb(90, 160, 230)),
    )?;
    let stages: Vec<String> = t
        .funnel
        .iter()
        .enumerate()
        .map(|(i, f)| format!("{i}: {} ({})", f.stage, f.remaining))
        .collect();
    // Reasons table.
    let mut md = format!(
        "# Why each grasp was kept or rejected\n\nScene **{}**, method **{}**, robot **{}** (tip `{}`), τ = {:.3}.\n\n**Funnel** (bar index: stage): {}\n\n**Selected:** {}\n\n| id | confidence | verdict | stage | value | threshold | frame | quantity | score |\n|---:|---:|---|---|---:|---:|---:|---|---:|\n",
        t.scene_id,
        t.method.as_str(),
        t.robot.origin,
        t.robot.tip,
        t.qgmm_threshold,
        stages.join(" · "),
        t.selected.map_or("none".to_owned(), |i| format!(
            "#{i} — {}",
            t.selection_rule
        )),
    );
    for c in &t.candidates {
        match &c.verdict {
            Verdict::Passed => md.push_str(&format!(
                "| {} | {:.3} | passed | | | | | | {} |\n",
                c.id,
                c.confidence,
                c.score.map_or("-".into(), |s| format!("{s:.4}"))
            )),
            Verdict::Rejected {
                stage,
                value,
                threshold,
                frame,
                quantity,
            } => md.push_str(&format!(
                "| {} | {:.3} | rejected | {stage} | {} | {} | {} | {quantity} | |\n",
                c.id,
                c.confidence,
                num(*value),
                num(*threshold),
                frame.map_or("-".into(), |f| f.to_string())
            )),
        }
    }
    rec.log_static("gate/reasons", &TextDocument::from_markdown(md))?;
    // One log line per rejection, at its failing frame.
    for c in &t.candidates {
        if let Verdict::Rejected {
            stage,
            value,
            threshold,
            frame,
            quantity,
        } = &c.verdict
        {
            rec.set_time_sequence("frame", frame.unwrap_or(0) as i64);
            rec.log(
                "gate/log",
                &TextLog::new(format!(
                    "#{} rejected at {stage}: {} vs threshold {} at frame {} ({quantity})",
                    c.id,
                    num(*value),
                    num(*threshold),
                    frame.map_or("-".into(), |f| f.to_string())
                ))
                .with_level(TextLogLevel::WARN)
                .with_color(verdict_color(Some(*stage))),
            )?;
        }
    }
    rec.reset_time();
    // Stage timings on the `rerun` timeline (each re-run from the panel adds a row).
    for (k, v) in &t.timings_ms {
        rec.send_columns(
            format!("gate/timings/{k}"),
            [TimeColumn::new_sequence("rerun", [0])],
            Scalars::new([*v]).columns_of_unit_batches()?,
        )?;
    }
    // Singularity map.
    let with_map: Vec<_> = t
        .candidates
        .iter()
        .filter_map(|c| Some((c, c.features.worst_sigma_min?, c.features.worst_kappa?)))
        .collect();
    if !with_map.is_empty() {
        rec.log_static(
            "singularity_map/candidates",
            &Points2D::new(
                with_map
                    .iter()
                    .map(|(_, s, k)| [(s * SIGMA_X_SCALE) as f32, -(log_kappa(*k) as f32)]),
            )
            .with_colors(
                with_map
                    .iter()
                    .map(|(c, _, _)| verdict_color(c.verdict.stage())),
            )
            .with_radii([0.03])
            .with_labels(
                with_map
                    .iter()
                    .map(|(c, s, k)| format!("#{} σ={s:.3} κ={k:.0}", c.id)),
            )
            .with_show_labels(false),
        )?;
    }
    let sx = (t.settings.sigma_min_safe * SIGMA_X_SCALE) as f32;
    let ky = -(t.settings.kappa_safe.log10() as f32);
    rec.log_static(
        "singularity_map/thresholds",
        &LineStrips2D::new([vec![[sx, 0.0], [sx, -4.0]], vec![[0.0, ky], [4.5, ky]]])
            .with_colors([Color::from_rgb(230, 60, 60), Color::from_rgb(230, 60, 60)])
            .with_labels([
                format!("σ_min = {}", t.settings.sigma_min_safe),
                format!("κ = {}", t.settings.kappa_safe),
            ]),
    )?;
    rec.log_static(
        "singularity_map/axes",
        &LineStrips2D::new([vec![[0.0, 0.0], [4.5, 0.0]], vec![[0.0, 0.0], [0.0, -4.0]]])
            .with_colors([
                Color::from_rgb(200, 200, 200),
                Color::from_rgb(200, 200, 200),
            ]),
    )?;
    rec.log_static(
        "singularity_map/axis_labels",
        &Points2D::new([
            [4.5_f32, 0.0],
            [0.0, -4.0],
            [0.0, 0.0],
            [4.0, 0.0],
            [0.0, -3.0],
        ])
        .with_radii([0.001])
        .with_labels([
            format!("σ_min(J_s) → (×{SIGMA_X_SCALE})"),
            "log10 κ(J_s) ↑".into(),
            "0".into(),
            "σ = 1".into(),
            "κ = 1000".into(),
        ]),
    )?;
    // Selected trajectory: time series.
    if let Some(c) = t.selected_candidate() {
        let n = c.sigma_min.len();
        let frames = || {
            [
                TimeColumn::new_sequence("frame", 0..n as i64),
                TimeColumn::new_duration_secs("time_s", t.times.iter().copied().take(n)),
            ]
        };
        rec.log_static(
            "selected/series/sigma_min",
            &SeriesLines::new().with_names(["σ_min(J_s)"]),
        )?;
        rec.send_columns(
            "selected/series/sigma_min",
            frames(),
            Scalars::new(c.sigma_min.iter().copied()).columns_of_unit_batches()?,
        )?;
        rec.log_static(
            "selected/series/log10_kappa",
            &SeriesLines::new().with_names(["log10 κ(J_s)"]),
        )?;
        rec.send_columns(
            "selected/series/log10_kappa",
            frames(),
            Scalars::new(c.kappa.iter().map(|k| log_kappa(*k))).columns_of_unit_batches()?,
        )?;
        rec.log_static(
            "selected/series/limit_margin",
            &SeriesLines::new().with_names(["joint-limit margin"]),
        )?;
        rec.send_columns(
            "selected/series/limit_margin",
            frames(),
            Scalars::new(c.limit_margin.iter().copied()).columns_of_unit_batches()?,
        )?;
        if let Some(js) = &c.joints {
            for (j, name) in t.robot.joint_names.iter().enumerate() {
                let path = format!("selected/series/joints/{name}");
                rec.log_static(
                    path.as_str(),
                    &SeriesLines::new().with_names([name.clone()]),
                )?;
                rec.send_columns(
                    path.as_str(),
                    frames(),
                    Scalars::new(js.iter().take(n).map(|q| q[j])).columns_of_unit_batches()?,
                )?;
            }
        }
    }
    // Diagnosis.
    let diag = match &t.diagnosis {
        Some(d) => {
            let mut s = format!("# ⚠ Whole-scene diagnosis\n\n**{}**\n\n{}\n\n| alternative | passes the early stages | would fix |\n|---|---:|---|\n", d.summary, d.trigger);
            for f in &d.findings {
                s.push_str(&format!(
                    "| {}: {} | {} | {} |\n",
                    f.id,
                    f.description,
                    f.passing_early_stages.map_or("not testable".into(), |n| n.to_string()),
                    if f.would_fix { "yes" } else { "no" }
                ));
            }
            s
        }
        None => "# Whole-scene diagnosis\n\nDid not fire: fewer than 90 % of the candidates failed an early stage.".to_owned(),
    };
    rec.log_static("diagnosis", &TextDocument::from_markdown(diag))?;
    Ok(())
}
