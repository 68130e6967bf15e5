//! The toolbar (method, re-run, undo/redo, save, filters) and the help window.

use eframe::egui;
use egui::RichText;

use super::{PanelApp, RED};
use physv2a_core::plan::Method;

impl PanelApp {
    pub(super) fn toolbar(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            ui.heading("physv2a");
            ui.label(RichText::new(&self.ws.scene.id).monospace());
            ui.separator();
            let before = self.edit.clone();
            egui::ComboBox::from_label("method")
                .selected_text(self.edit.method.label())
                .show_ui(ui, |ui| {
                    for m in Method::ALL {
                        ui.selectable_value(&mut self.edit.method, m, m.label());
                    }
                });
            self.apply(before);
            if ui.button("⟳ Re-run (R)").clicked() {
                self.rerun();
            }
            let (u, r) = self.history.depths();
            if ui.add_enabled(u > 0, egui::Button::new("Undo")).clicked() {
                self.undo();
            }
            if ui.add_enabled(r > 0, egui::Button::new("Redo")).clicked() {
                self.redo();
            }
            if ui.button("💾 Save session").clicked() {
                self.do_save();
            }
            if ui.button("? Help (F1)").clicked() {
                self.help = !self.help;
            }
            if let Some(link) = &self.live
                && ui
                    .button("Open in Rerun")
                    .on_hover_text(link.command())
                    .clicked()
            {
                self.live_status = Some(link.open_viewer());
            }
            ui.separator();
            if self.busy() {
                ui.spinner();
                ui.label(format!("running #{}", self.worker.latest()));
            } else if let Some(ms) = self.last_millis {
                if self.stable_display {
                    ui.label(format!("run #{} done", self.worker.latest()));
                } else {
                    ui.label(format!("run #{} done in {ms:.0} ms", self.worker.latest()));
                }
            }
            if let Some(s) = &self.saved {
                ui.label(s.as_str());
            }
        });
        if let Some(e) = &self.error {
            ui.colored_label(RED, format!("⚠ {e}"));
        }
        if let Some(m) = &self.live_status {
            ui.label(m.as_str());
        }
    }

    pub(super) fn help_window(&mut self, ctx: &egui::Context) {
        let mut open = self.help;
        egui::Window::new("Keyboard shortcuts")
            .open(&mut open)
            .collapsible(false)
            .show(ctx, |ui| {
                egui::Grid::new("keys").show(ui, |ui| {
                    for (k, what) in [
                        ("R", "re-run the gate and the refinement"),
                        ("Ctrl+Z", "undo the last edit"),
                        ("Ctrl+Y / Ctrl+Shift+Z", "redo"),
                        (
                            "Ctrl+S",
                            "save the session (sessions/<name>.session.json + .rrd)",
                        ),
                        ("↑ / ↓", "previous / next candidate in the table"),
                        ("click / right-click a mask cell", "next / previous level"),
                        ("F1 or ?", "this help"),
                    ] {
                        ui.label(RichText::new(k).monospace().strong());
                        ui.label(what);
                        ui.end_row();
                    }
                });
            });
        self.help = open;
    }
}
