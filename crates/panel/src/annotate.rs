//! Annotator mode (`physv2a gui --annotate DIR --annotator NAME`): step through the scene files
//! of DIR, label each scene's 3 × 6 S-Mask with mouse or keyboard, save it beside the scenes as
//! `masks/<scene id>.<annotator>.json` (the S-Mask file format), and compare it with the
//! provider's suggestion (hidden until every cell is labelled, switchable) and with the other
//! annotators' files found there (the `smask agree` metrics).

use std::path::{Path, PathBuf};

use eframe::egui;
use egui::{Color32, RichText};
use egui_plot::{Legend, Line, Plot, PlotPoints, VLine};

use physv2a_core::scene::Scene;
use physv2a_core::smask::{self, AXES, LEVELS, MaskFile, Phase, PhaseMask, Provider};

/// One scene being labelled.
#[derive(Debug)]
pub struct SceneItem {
    /// The scene file.
    pub path: PathBuf,
    /// The scene.
    pub scene: Scene,
    /// The provider's (heuristic) suggestion.
    pub suggestion: MaskFile,
    /// The phase split and statistics.
    pub analysis: smask::Analysis,
}

/// The annotator's state (pure data; the UI only draws and edits it).
#[derive(Debug)]
pub struct Annotator {
    /// Folder of the scene files.
    pub dir: PathBuf,
    /// Annotator name (in the file name and the file).
    pub name: String,
    /// The scenes, in file-name order.
    pub scenes: Vec<SceneItem>,
    /// Current scene.
    pub index: usize,
    /// Labels of the current scene (`None`: not labelled yet).
    pub labels: [[Option<f64>; 6]; 3],
    /// Notes of the current scene.
    pub note: String,
    /// Selected cell (phase, axis).
    pub cursor: (usize, usize),
    /// Show the provider's suggestion before every cell is labelled.
    pub reveal: bool,
    /// Last message (saved, errors).
    pub status: Option<String>,
    /// Where the `reveal` toggle is remembered ([`super::prefs`]).
    pub prefs_path: Option<PathBuf>,
    saved_reveal: bool,
    /// Key-frame images decoded so far (path → texture, or why it cannot be shown).
    key_frames: KeyFrames,
}

/// Decoded key-frame textures by path (or why one cannot be shown).
#[derive(Default)]
struct KeyFrames(std::collections::HashMap<PathBuf, Result<egui::TextureHandle, String>>);

impl std::fmt::Debug for KeyFrames {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "KeyFrames({} decoded)", self.0.len())
    }
}

/// Largest key-frame image decoded (pixels per side).
const KEY_FRAME_MAX_SIDE: u32 = 8192;

/// Decodes a key frame; errors name it as the scene does (`shown`, relative to the scene).
fn decode_key_frame(
    ctx: &egui::Context,
    path: &Path,
    shown: &str,
) -> Result<egui::TextureHandle, String> {
    let bytes = match std::fs::metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(format!("{shown}: no such file beside the scene"));
        }
        _ => physv2a_core::io::read_bytes(path).map_err(|e| format!("{shown}: {e}"))?,
    };
    let img = image::load_from_memory(&bytes)
        .map_err(|e| format!("{shown}: not a PNG or JPEG image ({e})"))?;
    if img.width() > KEY_FRAME_MAX_SIDE || img.height() > KEY_FRAME_MAX_SIDE {
        return Err(format!(
            "{shown}: {}×{} pixels, larger than {KEY_FRAME_MAX_SIDE} per side",
            img.width(),
            img.height()
        ));
    }
    let rgba = img.to_rgba8();
    let size = [rgba.width() as usize, rgba.height() as usize];
    let color = egui::ColorImage::from_rgba_unmultiplied(size, rgba.as_raw());
    Ok(ctx.load_texture(
        path.display().to_string(),
        color,
        egui::TextureOptions::LINEAR,
    ))
}

/// Where an annotator's mask for `scene_id` lives.
pub fn mask_path(dir: &Path, scene_id: &str, annotator: &str) -> PathBuf {
    dir.join("masks")
        .join(format!("{scene_id}.{annotator}.json"))
}

impl Annotator {
    /// Loads every `*.json` scene of `dir`.
    pub fn open(dir: &Path, name: &str) -> physv2a_core::Result<Self> {
        if name.is_empty()
            || !name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            return Err(physv2a_core::Error::invalid(
                "--annotator",
                name,
                "must be a non-empty name of letters, digits, _ and -",
            ));
        }
        let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
            .map_err(|source| physv2a_core::Error::Io {
                action: "reading",
                path: dir.to_path_buf(),
                source,
            })?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "json"))
            .collect();
        files.sort();
        let mut scenes = Vec::new();
        for path in files {
            let scene = Scene::load(&path)?;
            let suggestion = smask::suggest_heuristic(&scene)?;
            let analysis = smask::analyse(&scene);
            scenes.push(SceneItem {
                path,
                scene,
                suggestion,
                analysis,
            });
        }
        if scenes.is_empty() {
            return Err(physv2a_core::Error::invalid(
                "--annotate",
                dir.display().to_string(),
                "holds no .json scene files",
            ));
        }
        let mut a = Self {
            dir: dir.to_path_buf(),
            name: name.to_owned(),
            scenes,
            index: 0,
            labels: [[None; 6]; 3],
            note: String::new(),
            cursor: (0, 0),
            reveal: false,
            status: None,
            prefs_path: None,
            saved_reveal: false,
            key_frames: KeyFrames::default(),
        };
        a.load_current();
        Ok(a)
    }

    /// The current scene.
    pub fn current(&self) -> &SceneItem {
        &self.scenes[self.index]
    }

    /// Loads the annotator's saved labels of the current scene, if any.
    fn load_current(&mut self) {
        self.labels = [[None; 6]; 3];
        self.note.clear();
        let p = mask_path(&self.dir, &self.current().scene.id, &self.name);
        if p.is_file() {
            match MaskFile::load(&p) {
                Ok(m) => {
                    let rows = m.phases.to_rows();
                    for (pi, row) in rows.iter().enumerate() {
                        for (ai, v) in row.iter().enumerate() {
                            self.labels[pi][ai] = Some(*v);
                        }
                    }
                    self.note = m
                        .notes
                        .get("scene")
                        .and_then(|n| n.get("note"))
                        .cloned()
                        .unwrap_or_default();
                    self.status = Some(format!("loaded {}", p.display()));
                }
                Err(e) => self.status = Some(format!("could not read {}: {e}", p.display())),
            }
        }
    }

    /// Moves to scene `i`.
    pub fn goto(&mut self, i: usize) {
        if i < self.scenes.len() && i != self.index {
            self.index = i;
            self.reveal = false;
            self.load_current();
        }
    }

    /// Every cell labelled.
    pub fn complete(&self) -> bool {
        self.labels.iter().flatten().all(Option::is_some)
    }

    /// Sets the cell under the cursor to level `LEVELS[k]`.
    pub fn label(&mut self, k: usize) {
        if let Some(&v) = LEVELS.get(k) {
            self.labels[self.cursor.0][self.cursor.1] = Some(v);
        }
    }

    /// The labels as a mask file (`None` until every cell is labelled).
    pub fn mask_file(&self) -> Option<MaskFile> {
        if !self.complete() {
            return None;
        }
        let rows: [[f64; 6]; 3] =
            std::array::from_fn(|p| std::array::from_fn(|a| self.labels[p][a].unwrap_or(0.1)));
        let it = self.current();
        let mut notes = std::collections::BTreeMap::new();
        if !self.note.trim().is_empty() {
            let mut n = std::collections::BTreeMap::new();
            n.insert("note".to_owned(), self.note.trim().to_owned());
            notes.insert("scene".to_owned(), n);
        }
        Some(MaskFile {
            scene: it.scene.id.clone(),
            provider: Provider::Annotator,
            annotator: Some(self.name.clone()),
            run: 0,
            phases: PhaseMask::from_rows(rows),
            proposed: None,
            projected: None,
            rules_fired: Vec::new(),
            model: None,
            endpoint: None,
            prompt_sha256: None,
            raw_reply: None,
            notes,
            created: Some(smask::now_rfc3339()),
            phase_frames: Some(it.analysis.split.boundaries),
        })
    }

    /// Saves the current labels atomically; returns the path.
    pub fn save(&mut self) -> physv2a_core::Result<PathBuf> {
        let Some(m) = self.mask_file() else {
            return Err(physv2a_core::Error::invalid(
                "annotation",
                "phases",
                "label every cell before saving",
            ));
        };
        let p = mask_path(&self.dir, &m.scene, &self.name);
        if let Some(d) = p.parent() {
            std::fs::create_dir_all(d).map_err(|source| physv2a_core::Error::Io {
                action: "writing",
                path: d.to_path_buf(),
                source,
            })?;
        }
        let text = serde_json::to_string_pretty(&m).map_err(|e| physv2a_core::Error::Io {
            action: "writing",
            path: p.clone(),
            source: std::io::Error::other(e),
        })?;
        physv2a_core::io::write_atomic(&p, text.as_bytes())?;
        self.status = Some(format!("saved {}", p.display()));
        Ok(p)
    }

    /// Agreement of this annotator's labels with the provider and with the other annotators'
    /// files of the same scene (`smask agree` metrics), when every cell is labelled.
    pub fn agreement(&self) -> Option<smask::agree::AgreeReport> {
        let mine = self.mask_file()?;
        let mut files = vec![mine, self.current().suggestion.clone()];
        let id = &self.current().scene.id;
        if let Ok(rd) = std::fs::read_dir(self.dir.join("masks")) {
            let mut others: Vec<PathBuf> = rd
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| {
                    let n = p
                        .file_name()
                        .map(|n| n.to_string_lossy().into_owned())
                        .unwrap_or_default();
                    n.starts_with(&format!("{id}."))
                        && n.ends_with(".json")
                        && n != format!("{id}.{}.json", self.name)
                })
                .collect();
            others.sort();
            for p in others {
                if let Ok(m) = MaskFile::load(&p) {
                    files.push(m);
                }
            }
        }
        smask::agree::agree(&files).ok()
    }

    fn keys(&mut self, ui: &egui::Ui) {
        let (digit, mv, save, next, prev) = ui.input(|i| {
            let digit = [
                egui::Key::Num1,
                egui::Key::Num2,
                egui::Key::Num3,
                egui::Key::Num4,
                egui::Key::Num5,
            ]
            .iter()
            .position(|k| i.key_pressed(*k));
            let mv = if i.key_pressed(egui::Key::ArrowLeft) {
                Some((0, -1))
            } else if i.key_pressed(egui::Key::ArrowRight) {
                Some((0, 1))
            } else if i.key_pressed(egui::Key::ArrowUp) {
                Some((-1, 0))
            } else if i.key_pressed(egui::Key::ArrowDown) {
                Some((1, 0))
            } else {
                None
            };
            (
                digit,
                mv,
                i.modifiers.command && i.key_pressed(egui::Key::S),
                i.key_pressed(egui::Key::PageDown),
                i.key_pressed(egui::Key::PageUp),
            )
        });
        if ui.ctx().memory(|m| m.focused().is_some()) {
            return; // typing a note
        }
        if let Some(d) = digit {
            self.label(d);
        }
        if let Some((dp, da)) = mv {
            self.cursor.0 = (self.cursor.0 as i32 + dp).clamp(0, 2) as usize;
            self.cursor.1 = (self.cursor.1 as i32 + da).clamp(0, 5) as usize;
        }
        if save && let Err(e) = self.save() {
            self.status = Some(e.to_string());
        }
        if next {
            self.goto(self.index + 1);
        }
        if prev && self.index > 0 {
            self.goto(self.index - 1);
        }
    }

    /// Draws the annotator into `ui`.
    pub fn show(&mut self, ui: &mut egui::Ui) {
        self.keys(ui);
        egui::Panel::left("scenes")
            .default_size(220.0)
            .show(ui, |ui| {
                ui.heading(format!("Scenes ({})", self.scenes.len()));
                ui.label(format!("annotator: {}", self.name));
                ui.small("green: your labels are saved");
                let mut go = None;
                for (i, it) in self.scenes.iter().enumerate() {
                    let done = mask_path(&self.dir, &it.scene.id, &self.name).is_file();
                    let text = format!("{} {}", if done { "✔" } else { "·" }, it.scene.id);
                    if ui.selectable_label(i == self.index, text).clicked() {
                        go = Some(i);
                    }
                }
                if let Some(i) = go {
                    self.goto(i);
                }
            });
        egui::CentralPanel::default().show(ui, |ui| {
            let it = &self.scenes[self.index];
            ui.heading(&it.scene.id);
            ui.label(it.scene.file.task.instruction.as_str());
            if !it.scene.file.task.key_frames.is_empty() {
                let dir = it.path.parent().map(Path::to_path_buf).unwrap_or_default();
                let ctx = ui.ctx().clone();
                let frames = &mut self.key_frames.0;
                egui::ScrollArea::horizontal()
                    .id_salt("key_frames")
                    .show(ui, |ui| {
                        ui.horizontal(|ui| {
                            for k in &it.scene.file.task.key_frames {
                                let p = dir.join(k);
                                let tex = frames
                                    .entry(p.clone())
                                    .or_insert_with(|| decode_key_frame(&ctx, &p, k));
                                ui.vertical(|ui| {
                                    match tex {
                                        Ok(t) => {
                                            ui.add(
                                                egui::Image::from_texture(&*t)
                                                    .max_height(150.0)
                                                    .max_width(240.0),
                                            );
                                        }
                                        Err(e) => {
                                            ui.colored_label(
                                                egui::Color32::from_rgb(230, 80, 70),
                                                e.as_str(),
                                            );
                                        }
                                    }
                                    if tex.is_ok() {
                                        ui.small(k.as_str());
                                    }
                                });
                            }
                        });
                    });
            }
            // Phase plot: object speed per frame with the phase boundaries.
            let pts: Vec<[f64; 2]> = it
                .scene
                .object
                .windows(2)
                .zip(it.scene.times.windows(2))
                .enumerate()
                .map(|(t, (p, tt))| [t as f64, (p[1].pos - p[0].pos).norm() / (tt[1] - tt[0]).max(1e-9)])
                .collect();
            let [b0, b1] = it.analysis.split.boundaries;
            Plot::new("phase_plot")
                .height(180.0)
                .legend(Legend::default())
                .x_axis_label("frame")
                .y_axis_label("object speed (m/s)")
                .show(ui, |pu| {
                    pu.line(Line::new("speed", PlotPoints::from(pts)));
                    pu.vline(VLine::new("transport starts", b0 as f64));
                    pu.vline(VLine::new("arrival starts", b1 as f64));
                });
            let st = &it.analysis.stats;
            ui.label(format!(
                "phases: departure 0..{b0}, transport {b0}..{b1}, target arrival {b1}..{} ({:?})",
                it.analysis.split.frames, it.analysis.split.source
            ));
            ui.collapsing("trajectory statistics", |ui| {
                ui.label(RichText::new(serde_json::to_string_pretty(st).unwrap_or_default()).monospace().small());
            });
            ui.separator();
            ui.heading("Your labels (digits 1–5 = 0.1 0.3 0.5 0.8 1.0, arrows move, click cycles)");
            let reveal = self.reveal || self.complete();
            let sugg = it.suggestion.phases.to_rows();
            let mut clicked = None;
            egui::Grid::new("labels").num_columns(7).show(ui, |ui| {
                ui.label("");
                for a in AXES {
                    ui.label(RichText::new(a).strong());
                }
                ui.end_row();
                for (pi, p) in Phase::ALL.iter().enumerate() {
                    ui.label(p.as_str());
                    #[allow(clippy::needless_range_loop)] // three parallel 3 × 6 tables
                    for ai in 0..6 {
                        let v = self.labels[pi][ai];
                        let mut text = v.map_or("?".to_owned(), |v| format!("{v:.1}"));
                        if reveal {
                            text.push_str(&format!(" ({:.1})", sugg[pi][ai]));
                        }
                        let mut rt = RichText::new(text);
                        if (pi, ai) == self.cursor {
                            rt = rt.strong().color(Color32::from_rgb(255, 200, 60));
                        }
                        let r = ui.button(rt);
                        if r.clicked() {
                            clicked = Some((pi, ai, 1));
                        } else if r.secondary_clicked() {
                            clicked = Some((pi, ai, LEVELS.len() - 1));
                        }
                    }
                    ui.end_row();
                }
            });
            if let Some((pi, ai, step)) = clicked {
                self.cursor = (pi, ai);
                let idx = self.labels[pi][ai]
                    .and_then(|v| LEVELS.iter().position(|l| (l - v).abs() < 1e-9))
                    .map_or(0, |i| (i + step) % LEVELS.len());
                self.labels[pi][ai] = Some(LEVELS[idx]);
            }
            ui.checkbox(&mut self.reveal, "show the provider's suggestion (in parentheses) now");
            ui.horizontal(|ui| {
                ui.label("note");
                ui.text_edit_singleline(&mut self.note);
            });
            ui.horizontal(|ui| {
                if ui.add_enabled(self.complete(), egui::Button::new("Save (Ctrl+S)")).clicked()
                    && let Err(e) = self.save()
                {
                    self.status = Some(e.to_string());
                }
                if ui.button("Previous (PgUp)").clicked() && self.index > 0 {
                    self.goto(self.index - 1);
                }
                if ui.button("Next (PgDn)").clicked() {
                    self.goto(self.index + 1);
                }
            });
            if let Some(s) = &self.status {
                ui.label(s.as_str());
            }
            if let Some(rep) = self.agreement() {
                ui.separator();
                ui.heading("Agreement");
                let p = &rep.pooled;
                if let Some(v) = &p.provider_vs_consensus {
                    ui.label(format!(
                        "provider vs labels: cell accuracy {:.3} · one-step {:.3} · MAE {:.3} · critical-axis F1 {}",
                        v.cell_accuracy,
                        v.one_step_accuracy,
                        v.mae,
                        metric(&v.critical_f1)
                    ));
                }
                if let Some(e) = p.exact_agreement {
                    ui.label(format!(
                        "with the other annotators: exact agreement {e:.3}{}",
                        p.weighted_kappa
                            .as_ref()
                            .map_or(String::new(), |k| format!(" · weighted κ {}", metric(k)))
                    ));
                } else {
                    ui.label("no other annotator's file for this scene yet");
                }
            }
        });
        self.persist_reveal();
    }

    /// Key frames of the current scene drawn so far: (decoded images, ones that cannot be shown).
    pub fn key_frames_shown(&self) -> (usize, usize) {
        let Some(dir) = self.scenes[self.index].path.parent() else {
            return (0, 0);
        };
        let mut out = (0, 0);
        for k in &self.scenes[self.index].scene.file.task.key_frames {
            match self.key_frames.0.get(&dir.join(k)) {
                Some(Ok(_)) => out.0 += 1,
                Some(Err(_)) => out.1 += 1,
                None => {}
            }
        }
        out
    }

    /// Remembers the suggestion toggle in `path` ([`super::prefs`]), starting from its value.
    pub fn remember_view(&mut self, path: PathBuf) {
        let p = super::prefs::UiPrefs::load(&path);
        self.reveal = p.show_suggestion;
        self.saved_reveal = p.show_suggestion;
        self.prefs_path = Some(path);
    }

    fn persist_reveal(&mut self) {
        let Some(path) = &self.prefs_path else {
            return;
        };
        if self.reveal != self.saved_reveal {
            let p = super::prefs::UiPrefs {
                show_suggestion: self.reveal,
                ..super::prefs::UiPrefs::load(path)
            };
            if let Err(e) = p.save(path) {
                self.status = Some(format!("view state not saved: {e}"));
            }
            self.saved_reveal = self.reveal;
        }
    }
}

fn metric(m: &smask::agree::Metric) -> String {
    match m {
        smask::agree::Metric::Value(v) => format!("{v:.3}"),
        smask::agree::Metric::Undefined { reason, .. } => format!("undefined ({reason})"),
    }
}

impl eframe::App for Annotator {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.show(ui);
    }
}

/// Opens the annotator window (blocks until it is closed).
pub fn run(dir: &Path, name: &str) -> crate::Result<()> {
    let mut app = Annotator::open(dir, name)?;
    if let Some(p) = super::prefs::default_path() {
        app.remember_view(p);
    }
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title(format!("physv2a annotator — {name}"))
            .with_inner_size([1300.0, 900.0]),
        ..Default::default()
    };
    eframe::run_native(
        "physv2a-annotate",
        options,
        Box::new(|_cc| Ok(Box::new(app))),
    )
    .map_err(|e| crate::Error::Window {
        which: "annotator",
        message: e.to_string(),
    })
}
