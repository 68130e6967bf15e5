//! The selected candidate's details: verdict, stages, metrics, collision pair.

use eframe::egui;
use egui::RichText;

use super::{AMBER, GREEN, ORANGE, PanelApp, RED};

/// `key = value` per line.
fn format_changes(c: &std::collections::BTreeMap<String, f64>) -> String {
    c.iter()
        .map(|(k, v)| format!("{k} = {v}"))
        .collect::<Vec<_>>()
        .join("\n")
}

impl PanelApp {
    pub(super) fn details(&mut self, ui: &mut egui::Ui) {
        let Some(t) = &self.trace else { return };
        ui.heading("Funnel");
        let raw = t.funnel.first().map_or(1, |f| f.remaining.max(1));
        for f in &t.funnel {
            ui.horizontal(|ui| {
                ui.label(RichText::new(format!("{:<12}", f.stage)).monospace());
                let frac = f.remaining as f32 / raw as f32;
                ui.add(
                    egui::ProgressBar::new(frac)
                        .desired_width(140.0)
                        .text(f.remaining.to_string()),
                );
                if let Some(d) = &self.diff
                    && let Some((_, b, a)) = d.funnel.iter().find(|x| x.0 == f.stage)
                    && b != a
                {
                    ui.colored_label(ORANGE, format!("{b} -> {a}"));
                }
            });
        }
        ui.label(format!(
            "selected: {} — {}",
            t.selected.map_or("none".into(), |i| format!("#{i}")),
            t.selection_rule
        ));
        if let Some(d) = &self.diff {
            ui.collapsing(
                format!("last re-run changed {} verdict(s)", d.changed.len()),
                |ui| {
                    ui.label(format!("selected {:?} -> {:?}", d.selected.0, d.selected.1));
                    let f = |v: Option<f64>| v.map_or("-".into(), |x| format!("{x:.3}"));
                    ui.label(format!(
                        "σ_min {} -> {}",
                        f(d.min_sigma_min.0),
                        f(d.min_sigma_min.1)
                    ));
                    ui.label(format!(
                        "pos adj {} -> {} mm, rot adj {} -> {} °",
                        f(d.pos_adj_mm.0),
                        f(d.pos_adj_mm.1),
                        f(d.rot_adj_deg.0),
                        f(d.rot_adj_deg.1)
                    ));
                    for (id, a, b) in &d.changed {
                        ui.label(format!("#{id}: {a} -> {b}"));
                    }
                },
            );
        }
        if let Some(r) = &t.refinement {
            ui.separator();
            ui.heading("Refinement");
            ui.label(format!("levels {:?}: {}", r.levels_used, r.level2_reason));
            // A seven-joint arm uses level 1; say so only when it could not.
            if r.level1_reason.starts_with("no redundancy") {
                ui.label(format!("level 1: {}", r.level1_reason));
            }
            egui::Grid::new("refined_metrics")
                .striped(true)
                .show(ui, |ui| {
                    ui.label("");
                    ui.label("gate");
                    ui.label("refined");
                    ui.end_row();
                    for (n, a, b) in [
                        ("mean AIRM", r.before.mean_airm, r.after.mean_airm),
                        ("min σ_min", r.before.min_sigma_min, r.after.min_sigma_min),
                        ("max κ", r.before.max_kappa, r.after.max_kappa),
                        (
                            "max jump (rad)",
                            r.before.max_joint_jump,
                            r.after.max_joint_jump,
                        ),
                        ("pos adj (mm)", r.before.pos_adj_mm, r.after.pos_adj_mm),
                        ("rot adj (°)", r.before.rot_adj_deg, r.after.rot_adj_deg),
                    ] {
                        ui.label(n);
                        ui.label(format!("{a:.4}"));
                        ui.label(format!("{b:.4}"));
                        ui.end_row();
                    }
                });
        }
        if let Some(d) = &t.diagnosis {
            ui.separator();
            ui.colored_label(AMBER, format!("diagnosis: {}", d.summary));
        }
        let Some(c) = self.selected.and_then(|i| t.candidates.get(i)) else {
            return;
        };
        ui.separator();
        ui.heading(format!(
            "Candidate #{} (confidence {:.3})",
            c.id, c.confidence
        ));
        egui::Grid::new("stages")
            .striped(true)
            .num_columns(5)
            .show(ui, |ui| {
                for h in ["stage", "", "value", "threshold", "frame"] {
                    ui.label(RichText::new(h).strong());
                }
                ui.end_row();
                for s in &c.stages {
                    ui.label(s.stage.as_str())
                        .on_hover_text(s.quantity.as_str());
                    if s.passed {
                        ui.colored_label(GREEN, "pass");
                    } else {
                        ui.colored_label(RED, "FAIL");
                    }
                    ui.label(physv2a_core::view::fmt_value(s.value));
                    ui.label(physv2a_core::view::fmt_value(s.threshold));
                    ui.label(s.frame.map_or("-".into(), |f| f.to_string()));
                    ui.end_row();
                }
            });
        // The culprit of each failure: which joint, direction or pair.
        for f in &c.failures {
            if let Some(d) = f
                .detail
                .as_ref()
                .map(|d| d.describe())
                .filter(|d| !d.is_empty())
            {
                ui.label(format!("{}: {d}", f.stage.as_str()));
            }
        }
        let mut apply = None;
        if let Some(w) = &c.why_not {
            ui.separator();
            let color = if w.passes { GREEN } else { AMBER };
            ui.colored_label(color, format!("why not: {}", w.summary));
            for b in &w.blocked {
                ui.small(format!("{}: {}", b.stage, b.why));
            }
            if !w.needs_rerun.is_empty() {
                ui.small(format!(
                    "needs a re-run (changes what is computed): {}",
                    w.needs_rerun.join(", ")
                ));
            }
            ui.horizontal(|ui| {
                if !w.stage_changes.is_empty()
                    && ui
                        .button(format!("apply the smallest change ({})", w.stage))
                        .on_hover_text(format_changes(&w.stage_changes))
                        .clicked()
                {
                    apply = Some(w.stage_changes.clone());
                }
                if w.passes
                    && w.changes.len() > w.stage_changes.len()
                    && ui
                        .button("apply all")
                        .on_hover_text(format_changes(&w.changes))
                        .clicked()
                {
                    apply = Some(w.changes.clone());
                }
            });
        }
        if let Some(w) = c.collision.as_ref().and_then(|x| x.worst.as_ref()) {
            let text = format!(
                "closest pair: {} – {}, {:.1} mm (needs {:.1} mm) at frame {}",
                w.a,
                w.b,
                w.distance * 1e3,
                w.required * 1e3,
                w.frame
            );
            if w.distance < w.required {
                ui.colored_label(RED, text);
            } else {
                ui.label(text);
            }
        }
        if let Some(changes) = apply {
            // An ordinary edit: undo restores the thresholds.
            match physv2a_core::plan::why_not::apply(&self.edit.settings, &changes) {
                Ok(s) => {
                    let before = self.edit.clone();
                    self.edit.settings = s;
                    self.apply(before);
                }
                Err(e) => self.error = Some(e.to_string()),
            }
            return;
        }
        if !self.stable_display {
            let tm: Vec<String> = t
                .timings_ms
                .iter()
                .map(|(k, v)| format!("{k} {v:.1}"))
                .collect();
            ui.small(format!("timings (ms): {}", tm.join(" · ")));
        }
    }
}
