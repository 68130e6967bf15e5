//! The per-frame plots and the singularity map.

use eframe::egui;
use egui::Color32;
use egui_plot::{HLine, Legend, Line, Plot, PlotPoints, Points};

use super::{AMBER, GREEN, ORANGE, PanelApp, PlotKind, RED, plot_name};
use physv2a_core::smask::AXES;

impl PanelApp {
    pub(super) fn plots(&mut self, ui: &mut egui::Ui) {
        let Some(t) = &self.trace else { return };
        ui.horizontal_wrapped(|ui| {
            for p in [
                PlotKind::Sigma,
                PlotKind::Kappa,
                PlotKind::Airm,
                PlotKind::Margin,
                PlotKind::Clearance,
                PlotKind::Map,
            ] {
                ui.selectable_value(&mut self.plot, p, plot_name(p));
            }
            for (k, axis) in AXES.iter().enumerate() {
                ui.selectable_value(&mut self.plot, PlotKind::DeltaXi(k), format!("Δ{axis}"));
            }
        });
        let Some(c) = self.selected.and_then(|i| t.candidates.get(i)) else {
            return;
        };
        let refined = t.refinement.as_ref().filter(|r| r.candidate == c.id);
        let s = &t.settings;
        let series = |v: &[f64]| -> Vec<[f64; 2]> {
            v.iter().enumerate().map(|(i, y)| [i as f64, *y]).collect()
        };
        let lk = physv2a_core::view::log_kappa;
        let plot = self.plot;
        if plot == PlotKind::Map {
            // A caption instead of a legend: the short bottom panel has no room for one.
            ui.horizontal(|ui| {
                ui.colored_label(GREEN, "green: passed");
                ui.colored_label(RED, "red: rejected");
                ui.label("white: the selected table row");
                ui.colored_label(RED, "red lines: σ_safe, κ_safe");
            });
        }
        let mut p = Plot::new("per_frame").height(ui.available_height().max(120.0));
        if plot != PlotKind::Map {
            p = p.legend(Legend::default());
        }
        p.x_axis_label(if plot == PlotKind::Map {
            "log10 worst σ_min(J_s)   (y: log10 worst κ)"
        } else {
            "frame"
        })
        .show(ui, |pu| {
            match plot {
                PlotKind::Sigma => {
                    pu.line(
                        Line::new("σ_min (gate)", PlotPoints::from(series(&c.sigma_min)))
                            .color(GREEN),
                    );
                    if let Some(r) = refined {
                        let v: Vec<f64> = r.frames.iter().map(|f| f.sigma_after).collect();
                        pu.line(
                            Line::new("σ_min (refined)", PlotPoints::from(series(&v)))
                                .color(ORANGE),
                        );
                    }
                    pu.hline(HLine::new("σ_safe", s.sigma_min_safe).color(RED));
                }
                PlotKind::Kappa => {
                    let v: Vec<f64> = c.kappa.iter().map(|k| lk(*k)).collect();
                    pu.line(Line::new("log10 κ (gate)", PlotPoints::from(series(&v))).color(GREEN));
                    if let Some(r) = refined {
                        let v: Vec<f64> = r.frames.iter().map(|f| lk(f.kappa_after)).collect();
                        pu.line(
                            Line::new("log10 κ (refined)", PlotPoints::from(series(&v)))
                                .color(ORANGE),
                        );
                    }
                    pu.hline(HLine::new("κ_safe", s.kappa_safe.log10()).color(RED));
                }
                PlotKind::Airm => {
                    if let Some(r) = refined {
                        let b: Vec<f64> = r.frames.iter().map(|f| f.airm_before).collect();
                        let a: Vec<f64> = r.frames.iter().map(|f| f.airm_after).collect();
                        pu.line(
                            Line::new("AIRM (gate)", PlotPoints::from(series(&b))).color(GREEN),
                        );
                        pu.line(
                            Line::new("AIRM (refined)", PlotPoints::from(series(&a))).color(ORANGE),
                        );
                    }
                }
                PlotKind::Margin => {
                    pu.line(
                        Line::new("margin", PlotPoints::from(series(&c.limit_margin))).color(GREEN),
                    );
                    pu.hline(HLine::new("ε_limit", s.joint_limit_margin).color(RED));
                }
                PlotKind::Clearance => {
                    if let Some(ct) = &c.collision {
                        let d: Vec<f64> = ct.distance.iter().map(|v| v * 1e3).collect();
                        let req: Vec<f64> = ct
                            .distance
                            .iter()
                            .zip(&ct.clearance)
                            .map(|(d, c)| (d - c) * 1e3)
                            .collect();
                        pu.line(
                            Line::new("closest pair (mm)", PlotPoints::from(series(&d)))
                                .color(GREEN),
                        );
                        pu.line(
                            Line::new("required (mm)", PlotPoints::from(series(&req))).color(RED),
                        );
                        if let Some(w) = &ct.worst {
                            pu.points(
                                Points::new(
                                    format!("{} – {}", w.a, w.b),
                                    vec![[w.frame as f64, w.distance * 1e3]],
                                )
                                .radius(4.0)
                                .color(AMBER),
                            );
                        }
                    }
                }
                PlotKind::Map => {}
                PlotKind::DeltaXi(k) => {
                    if let Some(r) = refined {
                        let scale = if k < 3 {
                            1e3
                        } else {
                            180.0 / std::f64::consts::PI
                        };
                        let a: Vec<f64> = r.frames.iter().map(|f| f.delta_xi[k] * scale).collect();
                        let b: Vec<f64> = r.frames.iter().map(|f| f.bound[k] * scale).collect();
                        let nb: Vec<f64> = b.iter().map(|x| -x).collect();
                        pu.line(Line::new("applied", PlotPoints::from(series(&a))).color(ORANGE));
                        pu.line(Line::new("+bound", PlotPoints::from(series(&b))).color(RED));
                        pu.line(Line::new("−bound", PlotPoints::from(series(&nb))).color(RED));
                    }
                }
            }
            if plot == PlotKind::Map {
                use physv2a_core::view::{map_point, map_x};
                let mut passed = Vec::new();
                let mut rejected = Vec::new();
                for x in &t.candidates {
                    if let (Some(sg), Some(k)) =
                        (x.features.worst_sigma_min, x.features.worst_kappa)
                    {
                        let p = map_point(sg, k);
                        if x.verdict.passed() {
                            passed.push(p);
                        } else {
                            rejected.push(p);
                        }
                    }
                }
                pu.points(Points::new("passed", passed).radius(3.0).color(GREEN));
                pu.points(Points::new("rejected", rejected).radius(3.0).color(RED));
                if let (Some(sg), Some(k)) = (c.features.worst_sigma_min, c.features.worst_kappa) {
                    pu.points(
                        Points::new(format!("#{} (table row)", c.id), vec![map_point(sg, k)])
                            .radius(7.0)
                            .color(Color32::WHITE),
                    );
                }
                if let Some(r) = refined {
                    pu.points(
                        Points::new(
                            "refined",
                            vec![map_point(r.after.min_sigma_min, r.after.max_kappa)],
                        )
                        .radius(6.0)
                        .color(ORANGE),
                    );
                }
                pu.vline(egui_plot::VLine::new("σ_safe", map_x(s.sigma_min_safe)).color(RED));
                pu.hline(HLine::new("κ_safe", physv2a_core::view::map_y(s.kappa_safe)).color(RED));
                return;
            }
            // The selected candidate's failing frame.
            if let Some(f) = c.failures.first().and_then(|f| f.frame) {
                pu.points(
                    Points::new("first failure", vec![[f as f64, 0.0]])
                        .radius(4.0)
                        .color(RED),
                );
            }
        });
    }
}
