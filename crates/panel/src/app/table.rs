//! The candidate table.

use eframe::egui;
use egui::RichText;

use super::{AMBER, GREEN, PanelApp, RED, SortBy, VerdictFilter};
use crate::edit;
use physv2a_core::plan::StageId;

impl PanelApp {
    pub(super) fn table(&mut self, ui: &mut egui::Ui) {
        let Some(t) = &self.trace else {
            ui.label("running the first plan …");
            return;
        };
        ui.horizontal(|ui| {
            ui.label("show");
            ui.selectable_value(&mut self.filter, VerdictFilter::All, "all");
            ui.selectable_value(&mut self.filter, VerdictFilter::Passed, "passed");
            ui.selectable_value(&mut self.filter, VerdictFilter::Rejected, "rejected");
            if self.filter == VerdictFilter::Rejected {
                egui::ComboBox::from_id_salt("stage_filter")
                    .selected_text(self.stage_filter.map_or("any stage", |s| s.as_str()))
                    .show_ui(ui, |ui| {
                        ui.selectable_value(&mut self.stage_filter, None, "any stage");
                        for s in StageId::ALL {
                            ui.selectable_value(&mut self.stage_filter, Some(s), s.as_str());
                        }
                    });
            }
            ui.separator();
            ui.label("sort");
            ui.selectable_value(&mut self.sort, SortBy::Id, "id");
            ui.selectable_value(&mut self.sort, SortBy::Confidence, "confidence");
            ui.selectable_value(&mut self.sort, SortBy::Score, "score");
            ui.selectable_value(&mut self.sort, SortBy::Stage, "stage");
            ui.selectable_value(&mut self.sort, SortBy::Closest, "closest to passing")
                .on_hover_text(
                    "passed first, then the fewest threshold changes that let a rejected \
                     candidate pass (needs every stage measured: \"all stages\" in the editor)",
                );
        });
        let ids = self.visible_ids();
        egui::ScrollArea::vertical()
            .id_salt("table")
            .auto_shrink([false, false])
            .show(ui, |ui| {
                egui::Grid::new("candidates")
                    .striped(true)
                    .num_columns(8)
                    .show(ui, |ui| {
                        for h in [
                            "id",
                            "conf",
                            "verdict",
                            "value",
                            "threshold",
                            "frame",
                            "score",
                            "",
                        ] {
                            ui.label(RichText::new(h).strong());
                        }
                        ui.end_row();
                        for id in ids {
                            let c = &t.candidates[id];
                            let sel = Some(id) == t.selected;
                            let label = format!("{}#{id}", if sel { "★" } else { "" });
                            if ui
                                .selectable_label(self.selected == Some(id), label)
                                .clicked()
                            {
                                self.selected = Some(id);
                                // Open the plot of the quantity that rejected it.
                                if let Some(p) = super::failing_plot(c) {
                                    self.plot = p;
                                }
                            }
                            ui.label(format!("{:.3}", c.confidence));
                            match &c.verdict {
                                physv2a_core::plan::Verdict::Passed => {
                                    ui.colored_label(GREEN, "passed");
                                    ui.label("");
                                    ui.label("");
                                    ui.label("");
                                }
                                physv2a_core::plan::Verdict::Rejected {
                                    stage,
                                    value,
                                    threshold,
                                    frame,
                                    ..
                                } => {
                                    ui.colored_label(RED, stage.as_str());
                                    ui.label(physv2a_core::view::fmt_value(*value));
                                    ui.label(physv2a_core::view::fmt_value(*threshold));
                                    ui.label(frame.map_or("-".into(), |f| f.to_string()));
                                }
                            }
                            ui.label(c.score.map_or("-".into(), |s| format!("{s:.4}")));
                            let near = c
                                .failures
                                .first()
                                .is_some_and(|f| edit::near_miss(f.value, f.threshold));
                            if near {
                                ui.colored_label(AMBER, "near miss").on_hover_text(
                                    "the failing value is within 10 % of its threshold",
                                );
                            } else {
                                ui.label("");
                            }
                            ui.end_row();
                        }
                    });
            });
    }
}
