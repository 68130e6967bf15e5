//! The S-Mask in the recording: a readable 3 × 6 table with its provenance, the phase
//! boundaries on the `frame` timeline, the per-frame bounds as time series (translations in mm,
//! rotations in degrees), and the translational bounds as an axis-aligned box (base frame,
//! Eq. 13) around the selected TCP with half-extents `b^max (1 − s)`. Rendering only: every value
//! comes from `trace.smask`.

use rerun::{
    Boxes3D, Color, RecordingStream, Scalars, SeriesLines, TextDocument, TextLog, TextLogLevel,
    TimeColumn,
};

use physv2a_core::plan::Trace;
use physv2a_core::smask::{AXES, MaskFile, Phase, PhaseMask, SmaskTrace};

fn md_table(title: &str, m: &PhaseMask) -> String {
    let mut s = format!(
        "**{title}**\n\n| phase | {} |\n|---|{}\n",
        AXES.join(" | "),
        "---|".repeat(6)
    );
    for (p, row) in Phase::ALL.iter().zip(m.to_rows()) {
        let cells: Vec<String> = row.iter().map(|v| format!("{v:.1}")).collect();
        s.push_str(&format!("| {} | {} |\n", p.as_str(), cells.join(" | ")));
    }
    s.push('\n');
    s
}

fn document(s: &SmaskTrace) -> String {
    let m: &MaskFile = &s.mask;
    let mut d = format!(
        "# S-Mask\n\nProvider **{}**{}{}, run {}. Levels 1.0 fixed · 0.8 strongly preserved · 0.5 moderate · 0.3 relaxable · 0.1 weak; a refinement may move axis k by at most b_max,k · (1 − s_k).\n\n",
        m.provider.as_str(),
        m.annotator
            .as_deref()
            .map_or(String::new(), |a| format!(", annotator {a}")),
        m.model
            .as_deref()
            .map_or(String::new(), |x| format!(", model {x}")),
        m.run
    );
    d.push_str(&md_table("validated (used)", &m.phases));
    if let Some(p) = &m.proposed {
        d.push_str(&md_table("proposed", p));
    }
    if let Some(p) = &m.projected {
        d.push_str(&md_table("projected onto the levels", p));
    }
    if m.rules_fired.is_empty() {
        d.push_str("Rules fired: none.\n\n");
    } else {
        d.push_str("Rules fired:\n\n");
        for r in &m.rules_fired {
            d.push_str(&format!(
                "- `{}`: {}.{} {} → {}\n",
                r.rule, r.phase, r.axis, r.from, r.to
            ));
        }
        d.push('\n');
    }
    let [b1, b2] = s.split.boundaries;
    d.push_str(&format!(
        "Phases: departure [0, {b1}) · transport [{b1}, {b2}) · target arrival [{b2}, {}) ({:?}{}).\n\nb_max = [{:.1} mm, {:.1} mm, {:.1} mm, {:.2}°, {:.2}°, {:.2}°].\n",
        s.split.frames,
        s.split.source,
        s.split
            .offset_from_scene
            .map_or(String::new(), |o| format!("; the computed split differs by {o:?} frames")),
        s.b_max[0] * 1e3,
        s.b_max[1] * 1e3,
        s.b_max[2] * 1e3,
        s.b_max[3].to_degrees(),
        s.b_max[4].to_degrees(),
        s.b_max[5].to_degrees(),
    ));
    if !m.notes.is_empty() {
        d.push_str("\n## Notes\n\n");
        for (p, cells) in &m.notes {
            for (a, n) in cells {
                d.push_str(&format!("- {p}.{a}: {n}\n"));
            }
        }
    }
    d
}

pub(crate) fn log_smask(rec: &RecordingStream, t: &Trace) -> rerun::RecordingStreamResult<()> {
    let Some(s) = &t.smask else {
        return Ok(());
    };
    rec.log_static("smask/table", &TextDocument::from_markdown(document(s)))?;
    // Phase boundaries on the frame timeline.
    for p in Phase::ALL {
        let start = s.split.range(p).start;
        rec.set_time_sequence("frame", start as i64);
        rec.log(
            "smask/phases",
            &TextLog::new(format!("{} begins at frame {start}", p.as_str()))
                .with_level(TextLogLevel::INFO),
        )?;
    }
    rec.reset_time();
    let n = s.bounds.len().min(t.times.len());
    let frames = || {
        [
            TimeColumn::new_sequence("frame", 0..n as i64),
            TimeColumn::new_duration_secs("time_s", t.times.iter().copied().take(n)),
        ]
    };
    rec.log_static(
        "smask/series/phase",
        &SeriesLines::new().with_names(["phase (0 departure, 1 transport, 2 arrival)"]),
    )?;
    rec.send_columns(
        "smask/series/phase",
        frames(),
        Scalars::new((0..n).map(|f| s.split.phase_of(f).index() as f64))
            .columns_of_unit_batches()?,
    )?;
    for (k, axis) in AXES.iter().enumerate() {
        let (scale, unit) = if k < 3 {
            (1e3, "mm")
        } else {
            (180.0 / std::f64::consts::PI, "°")
        };
        let path = format!("smask/series/bound_{axis}");
        rec.log_static(
            path.as_str(),
            &SeriesLines::new().with_names([format!("{axis} bound ({unit})")]),
        )?;
        rec.send_columns(
            path.as_str(),
            frames(),
            Scalars::new(s.bounds.iter().take(n).map(|b| b[k] * scale))
                .columns_of_unit_batches()?,
        )?;
    }
    // The translational bounds around the selected TCP.
    if let Some(c) = t.selected_candidate() {
        let m = n.min(c.tcp.len());
        rec.send_columns(
            "world/selected/smask_bounds",
            [
                TimeColumn::new_sequence("frame", 0..m as i64),
                TimeColumn::new_duration_secs("time_s", t.times.iter().copied().take(m)),
            ],
            Boxes3D::from_centers_and_half_sizes(
                c.tcp
                    .iter()
                    .take(m)
                    .map(|r| [r[0] as f32, r[1] as f32, r[2] as f32]),
                s.bounds
                    .iter()
                    .take(m)
                    .map(|b| [b[0] as f32, b[1] as f32, b[2] as f32]),
            )
            .with_colors(vec![Color::from_unmultiplied_rgba(255, 170, 60, 150); m])
            .columns_of_unit_batches()?,
        )?;
        rec.log_static(
            "world/selected/smask_bounds",
            &Boxes3D::update_fields()
                .with_labels(["S-Mask translational bounds b_max (1 − s), base frame"])
                .with_show_labels(false),
        )?;
    }
    Ok(())
}
