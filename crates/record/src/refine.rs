//! The refinement's views: the refined TCP path and ellipsoids under `/world/after/…`, per-frame
//! σ_min, κ and AIRM before and after, the applied Δξ per axis against its bound, the level that
//! produced each frame, and a summary table.

use rerun::{Color, LineStrips3D, RecordingStream, Scalars, SeriesLines, TextDocument, TimeColumn};

use physv2a_core::plan::Trace;
use physv2a_core::smask::AXES;

fn p3(r: &[f64]) -> [f32; 3] {
    [r[0] as f32, r[1] as f32, r[2] as f32]
}

fn after_color() -> Color {
    Color::from_rgb(255, 150, 40)
}

pub(crate) fn log_refinement(rec: &RecordingStream, t: &Trace) -> rerun::RecordingStreamResult<()> {
    let after_c = after_color();
    let Some(r) = &t.refinement else {
        return Ok(());
    };
    let n = r.frames.len();
    let frames = || {
        [
            TimeColumn::new_sequence("frame", 0..n as i64),
            TimeColumn::new_duration_secs("time_s", t.times.iter().copied().take(n)),
        ]
    };
    rec.log_static(
        "world/after/tcp",
        &LineStrips3D::new([r.tcp.iter().map(|x| p3(x)).collect::<Vec<_>>()])
            .with_colors([after_c])
            .with_radii([0.003])
            .with_labels([format!(
                "#{} refined (levels {:?}; {:.2} mm / {:.2}° mean adjustment)",
                r.candidate, r.levels_used, r.after.pos_adj_mm, r.after.rot_adj_deg
            )]),
    )?;
    if r.ellipsoids_after.len() == n {
        super::world::ellipsoid_columns(
            rec,
            "world/after/ellipsoid",
            frames(),
            &r.ellipsoids_after,
            Color::from_unmultiplied_rgba(255, 150, 40, 110),
        )?;
    }
    let series =
        |path: &str, name: &str, color: Color, v: Vec<f64>| -> rerun::RecordingStreamResult<()> {
            rec.log_static(
                path,
                &SeriesLines::new().with_names([name]).with_colors([color]),
            )?;
            rec.send_columns(path, frames(), Scalars::new(v).columns_of_unit_batches()?)?;
            Ok(())
        };
    let before_c = Color::from_rgb(40, 200, 90);
    let lk = physv2a_core::view::log_kappa;
    series(
        "refinement/sigma_min/before",
        "σ_min before",
        before_c,
        r.frames.iter().map(|f| f.sigma_before).collect(),
    )?;
    series(
        "refinement/sigma_min/after",
        "σ_min after",
        after_c,
        r.frames.iter().map(|f| f.sigma_after).collect(),
    )?;
    series(
        "refinement/log10_kappa/before",
        "log10 κ before",
        before_c,
        r.frames.iter().map(|f| lk(f.kappa_before)).collect(),
    )?;
    series(
        "refinement/log10_kappa/after",
        "log10 κ after",
        after_c,
        r.frames.iter().map(|f| lk(f.kappa_after)).collect(),
    )?;
    series(
        "refinement/airm/before",
        "AIRM before",
        before_c,
        r.frames.iter().map(|f| f.airm_before).collect(),
    )?;
    series(
        "refinement/airm/after",
        "AIRM after",
        after_c,
        r.frames.iter().map(|f| f.airm_after).collect(),
    )?;
    series(
        "refinement/level",
        "level (0 gate, 1 null-space, 2 relaxation)",
        Color::from_rgb(200, 200, 200),
        r.frames.iter().map(|f| f64::from(f.level)).collect(),
    )?;
    let bound_c = Color::from_rgb(230, 60, 60);
    for (k, axis) in AXES.iter().enumerate() {
        // mm for translations, degrees for rotations.
        let scale = if k < 3 {
            1e3
        } else {
            180.0 / std::f64::consts::PI
        };
        let unit = if k < 3 { "mm" } else { "°" };
        series(
            &format!("refinement/delta_xi/{axis}/applied"),
            &format!("Δ{axis} applied ({unit})"),
            after_c,
            r.frames.iter().map(|f| f.delta_xi[k] * scale).collect(),
        )?;
        series(
            &format!("refinement/delta_xi/{axis}/bound"),
            &format!("+bound {axis} ({unit})"),
            bound_c,
            r.frames.iter().map(|f| f.bound[k] * scale).collect(),
        )?;
        series(
            &format!("refinement/delta_xi/{axis}/neg_bound"),
            &format!("−bound {axis} ({unit})"),
            bound_c,
            r.frames.iter().map(|f| -f.bound[k] * scale).collect(),
        )?;
    }
    let (b, a) = (&r.before, &r.after);
    let mut md = format!(
        "# Refinement of candidate #{}\n\nLevels used: {:?} — level 1 {}; level 2 {}\n\nBounds: {}\n\n| metric | gate | refined |\n|---|---:|---:|\n",
        r.candidate, r.levels_used, r.level1_reason, r.level2_reason, r.bounds_from
    );
    for (name, x, y) in [
        ("mean SPD AIRM ↓", b.mean_airm, a.mean_airm),
        ("min σ_min ↑", b.min_sigma_min, a.min_sigma_min),
        ("max κ ↓", b.max_kappa, a.max_kappa),
        ("max joint jump (rad) ↓", b.max_joint_jump, a.max_joint_jump),
        ("pos. adjustment (mm)", b.pos_adj_mm, a.pos_adj_mm),
        ("rot. adjustment (°)", b.rot_adj_deg, a.rot_adj_deg),
        (
            "objective (Eq. 18) ↓",
            r.objective_before.total,
            r.objective_after.total,
        ),
    ] {
        md.push_str(&format!("| {name} | {x:.4} | {y:.4} |\n"));
    }
    let count = |l: u8| r.frames.iter().filter(|f| f.level == l).count();
    md.push_str(&format!(
        "\nFrames by level: gate {} · null-space {} · relaxation {}. Level-1 configurations seen {}; level-2 trials {} (kept {}), reconnections {}.\n\nRevalidation: {}{}\n",
        count(0),
        count(1),
        count(2),
        r.effort.level1_configs,
        r.effort.level2_trials,
        r.effort.level2_accepted,
        r.effort.level2_reconnections,
        if r.feasible { "every gate stage passes" } else { "FAILED" },
        r.fallback.as_ref().map_or(String::new(), |f| format!(" — {f}"))
    ));
    rec.log_static("refinement/summary", &TextDocument::from_markdown(md))?;
    Ok(())
}
