//! The paper-style tables from trial results: `report.json` (keys in
//! docs/ARCHITECTURE.md#json-contracts) and `report.md` (Tables `tab:main_comparison`,
//! `tab:trajectory_statistics`, `tab:ablation`, `tab:reachability_screening`, the per-task
//! breakdown, rejections per stage, failure reasons, and which of the paper's findings hold).

use std::collections::BTreeMap;
use std::fmt::Write as _;

use serde::{Deserialize, Serialize};

use super::TrialResult;
use crate::plan::Method;

/// Mean and sample standard deviation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Stat {
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (0 for fewer than 2 values).
    pub sd: f64,
    /// Number of values.
    pub n: usize,
}

impl Stat {
    /// Of `v`.
    pub fn of(v: &[f64]) -> Self {
        let n = v.len();
        if n == 0 {
            return Self {
                mean: f64::NAN,
                sd: f64::NAN,
                n,
            };
        }
        let mean = v.iter().sum::<f64>() / n as f64;
        let sd = if n > 1 {
            (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
        } else {
            0.0
        };
        Self { mean, sd, n }
    }

    fn pm(&self, digits: usize) -> String {
        if self.n == 0 {
            "–".into()
        } else {
            format!("{:.*} ± {:.*}", digits, self.mean, digits, self.sd)
        }
    }
}

/// Success rates and metric statistics of one method over a set of trials.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MethodStats {
    /// Trials.
    pub trials: usize,
    /// Task success rate.
    pub task_sr: f64,
    /// Grasp success rate.
    pub grasp_sr: f64,
    /// Execution success rate.
    pub exec_sr: f64,
    /// Mean SPD AIRM.
    pub mean_airm: Stat,
    /// Minimum σ_min.
    pub min_sigma_min: Stat,
    /// Maximum κ.
    pub max_kappa: Stat,
    /// Maximum joint jump (rad).
    pub max_joint_jump: Stat,
    /// Mean position adjustment (mm).
    pub pos_adj_mm: Stat,
    /// Mean rotation adjustment (degrees).
    pub rot_adj_deg: Stat,
    /// Failures by kind.
    pub failures: BTreeMap<String, usize>,
}

fn stats(rs: &[&TrialResult]) -> MethodStats {
    let n = rs.len();
    let rate = |f: &dyn Fn(&TrialResult) -> bool| {
        if n == 0 {
            0.0
        } else {
            rs.iter().filter(|r| f(r)).count() as f64 / n as f64
        }
    };
    let m: Vec<_> = rs.iter().filter_map(|r| r.metrics).collect();
    let col = |f: &dyn Fn(&crate::plan::metrics::TrajectoryMetrics) -> f64| {
        Stat::of(
            &m.iter()
                .map(f)
                .filter(|v| v.is_finite())
                .collect::<Vec<_>>(),
        )
    };
    let mut failures = BTreeMap::new();
    for r in rs {
        if let Some(k) = &r.outcome.failure_kind {
            *failures.entry(k.clone()).or_insert(0) += 1;
        }
    }
    MethodStats {
        trials: n,
        task_sr: rate(&|r| r.outcome.task),
        grasp_sr: rate(&|r| r.outcome.grasp),
        exec_sr: rate(&|r| r.outcome.exec),
        mean_airm: col(&|x| x.mean_airm),
        min_sigma_min: col(&|x| x.min_sigma_min),
        max_kappa: col(&|x| x.max_kappa),
        max_joint_jump: col(&|x| x.max_joint_jump),
        pos_adj_mm: col(&|x| x.pos_adj_mm),
        rot_adj_deg: col(&|x| x.rot_adj_deg),
        failures,
    }
}

/// One method's report entry.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MethodReport {
    /// The paper's row label.
    pub label: String,
    /// Over all trials.
    #[serde(flatten)]
    pub all: MethodStats,
    /// Per task.
    pub per_task: BTreeMap<String, MethodStats>,
}

/// One row of the reachability-screening table (means over a task's trials, M2's gate).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ScreeningRow {
    /// Task.
    pub task: String,
    /// Mean raw candidates.
    pub raw: f64,
    /// Mean after start IK.
    pub s_ik: f64,
    /// Mean after end IK.
    pub e_ik: f64,
    /// Mean after full IK.
    pub full: f64,
    /// Mean after the safety stages.
    pub safe: f64,
    /// Trial 0's selection.
    pub selected: Option<usize>,
    /// Its score.
    pub score: Option<f64>,
}

/// A finding of the paper and whether this benchmark reproduces it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Finding {
    /// The claim.
    pub claim: String,
    /// Whether it holds here.
    pub holds: bool,
    /// The numbers behind it.
    pub evidence: String,
}

/// The evaluation report (`report.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// Per method id.
    pub methods: BTreeMap<String, MethodReport>,
    /// Trials per task.
    pub trials: usize,
    /// Seed.
    pub seed: u64,
    /// Tasks, in order.
    pub tasks: Vec<String>,
    /// Methods, in order.
    pub method_order: Vec<String>,
    /// Joint tracking noise of the execution model (rad).
    pub tracking_noise_rad: f64,
    /// Where M3's S-Mask came from.
    pub smask_provider: String,
    /// Rejections per gate stage, summed over trials (M2's gate).
    pub rejected_at: BTreeMap<String, usize>,
    /// The screening table.
    pub screening: Vec<ScreeningRow>,
    /// The paper's findings, checked.
    pub findings: Vec<Finding>,
    /// Per-frame AIRM before/after of the representative refined trial (task, trial, before,
    /// after).
    pub representative: Option<(String, usize, Vec<f64>, Vec<f64>)>,
}

/// Aggregates trial results.
pub fn build(
    results: &[TrialResult],
    methods: &[Method],
    tasks: &[String],
    trials: usize,
    seed: u64,
    smask_provider: &str,
) -> Report {
    let mut out = BTreeMap::new();
    for &m in methods {
        let rs: Vec<&TrialResult> = results.iter().filter(|r| r.method == m).collect();
        let per_task = tasks
            .iter()
            .map(|t| {
                let v: Vec<&TrialResult> = rs.iter().copied().filter(|r| &r.task == t).collect();
                (t.clone(), stats(&v))
            })
            .collect();
        out.insert(
            m.as_str().to_owned(),
            MethodReport {
                label: m.label().into(),
                all: stats(&rs),
                per_task,
            },
        );
    }
    let gate_method = methods
        .iter()
        .copied()
        .find(|m| *m == Method::M2)
        .or_else(|| methods.first().copied());
    let gate: Vec<&TrialResult> = results
        .iter()
        .filter(|r| Some(r.method) == gate_method)
        .collect();
    let mut rejected_at = BTreeMap::new();
    for r in &gate {
        for (k, v) in &r.rejected_at {
            *rejected_at.entry(k.clone()).or_insert(0) += v;
        }
    }
    let screening = tasks
        .iter()
        .map(|t| {
            let v: Vec<&&TrialResult> = gate.iter().filter(|r| &r.task == t).collect();
            let mean = |f: &dyn Fn(&crate::plan::trace::PaperFunnel) -> usize| {
                if v.is_empty() {
                    f64::NAN
                } else {
                    v.iter().map(|r| f(&r.paper_funnel) as f64).sum::<f64>() / v.len() as f64
                }
            };
            let first = v.iter().find(|r| r.trial == 0);
            ScreeningRow {
                task: t.clone(),
                raw: mean(&|p| p.raw),
                s_ik: mean(&|p| p.s_ik),
                e_ik: mean(&|p| p.e_ik),
                full: mean(&|p| p.full),
                safe: mean(&|p| p.safe),
                selected: first.and_then(|r| r.selected),
                score: first.and_then(|r| r.score),
            }
        })
        .collect();
    // The representative refined trial: among M3's trials in which level 2 ran (else any
    // refined one), the one whose mean-AIRM change is the median change.
    let mut refined: Vec<(&TrialResult, f64)> = results
        .iter()
        .filter(|r| r.method == Method::M3 && r.airm_frames.is_some())
        .filter_map(|r| {
            let (b, a) = r.airm_frames.as_ref()?;
            let n = b.len().max(1) as f64;
            Some((r, (a.iter().sum::<f64>() - b.iter().sum::<f64>()) / n))
        })
        .collect();
    if refined
        .iter()
        .any(|(r, _)| r.levels_used.as_ref().is_some_and(|l| l.contains(&2)))
    {
        refined.retain(|(r, _)| r.levels_used.as_ref().is_some_and(|l| l.contains(&2)));
    }
    refined.sort_by(|a, b| a.1.total_cmp(&b.1));
    let representative = refined.get(refined.len() / 2).and_then(|(r, _)| {
        r.airm_frames
            .as_ref()
            .map(|(b, a)| (r.task.clone(), r.trial, b.clone(), a.clone()))
    });
    let mut rep = Report {
        methods: out,
        trials,
        seed,
        tasks: tasks.to_vec(),
        method_order: methods.iter().map(|m| m.as_str().to_owned()).collect(),
        tracking_noise_rad: super::execution::TRACKING_NOISE_RAD,
        smask_provider: smask_provider.into(),
        rejected_at,
        screening,
        findings: Vec::new(),
        representative,
    };
    rep.findings = findings(&rep);
    rep
}

fn findings(r: &Report) -> Vec<Finding> {
    let g = |m: &str| r.methods.get(m).map(|x| &x.all);
    let mut f = Vec::new();
    if let (Some(m0), Some(m1), Some(m2), Some(m3)) = (g("m0"), g("m1"), g("m2"), g("m3")) {
        f.push(Finding {
            claim: "task success is ordered M0 ≤ M1 ≤ M2 ≤ M3".into(),
            holds: m0.task_sr <= m1.task_sr && m1.task_sr <= m2.task_sr && m2.task_sr <= m3.task_sr,
            evidence: format!(
                "task SR M0 {:.1}%, M1 {:.1}%, M2 {:.1}%, M3 {:.1}%",
                m0.task_sr * 100.0,
                m1.task_sr * 100.0,
                m2.task_sr * 100.0,
                m3.task_sr * 100.0
            ),
        });
    }
    if let (Some(m2), Some(m3)) = (g("m2"), g("m3")) {
        f.push(Finding {
            claim: "M3 raises the minimum σ_min and lowers the maximum κ over M2".into(),
            holds: m3.min_sigma_min.mean > m2.min_sigma_min.mean
                && m3.max_kappa.mean < m2.max_kappa.mean,
            evidence: format!(
                "min σ_min {:.4} → {:.4}, max κ {:.2} → {:.2}",
                m2.min_sigma_min.mean, m3.min_sigma_min.mean, m2.max_kappa.mean, m3.max_kappa.mean
            ),
        });
        f.push(Finding {
            claim: "M3 lowers the mean SPD AIRM over M2".into(),
            holds: m3.mean_airm.mean < m2.mean_airm.mean,
            evidence: format!(
                "mean AIRM {:.3} → {:.3}",
                m2.mean_airm.mean, m3.mean_airm.mean
            ),
        });
    }
    if let (Some(m3), Some(ns)) = (g("m3"), g("no-smask")) {
        f.push(Finding {
            claim: "no-S-Mask has a better (lower) mean AIRM than M3".into(),
            holds: ns.mean_airm.mean <= m3.mean_airm.mean,
            evidence: format!(
                "mean AIRM {:.3} vs M3 {:.3}",
                ns.mean_airm.mean, m3.mean_airm.mean
            ),
        });
        f.push(Finding {
            claim: "no-S-Mask has a better (higher) minimum σ_min than M3".into(),
            holds: ns.min_sigma_min.mean >= m3.min_sigma_min.mean,
            evidence: format!(
                "min σ_min {:.4} vs M3 {:.4}",
                ns.min_sigma_min.mean, m3.min_sigma_min.mean
            ),
        });
        f.push(Finding {
            claim: "no-S-Mask has larger position and rotation adjustments than M3".into(),
            holds: ns.pos_adj_mm.mean > m3.pos_adj_mm.mean
                && ns.rot_adj_deg.mean > m3.rot_adj_deg.mean,
            evidence: format!(
                "{:.2} mm / {:.2}° vs M3 {:.2} mm / {:.2}°",
                ns.pos_adj_mm.mean, ns.rot_adj_deg.mean, m3.pos_adj_mm.mean, m3.rot_adj_deg.mean
            ),
        });
        f.push(Finding {
            claim: "M3 has a higher task success than no-S-Mask".into(),
            holds: m3.task_sr > ns.task_sr,
            evidence: format!(
                "task SR M3 {:.1}% vs no-S-Mask {:.1}%",
                m3.task_sr * 100.0,
                ns.task_sr * 100.0
            ),
        });
    }
    f
}

fn pct(v: f64) -> String {
    format!("{:.2}%", v * 100.0)
}

impl Report {
    /// The Markdown report; `figures` are file names embedded as images.
    pub fn markdown(&self, figures: &[(&str, &str)]) -> String {
        let mut s = String::new();
        let order: Vec<&String> = self.method_order.iter().collect();
        let _ = writeln!(s, "# physv2a evaluation\n");
        let _ = writeln!(
            s,
            "{} trials per task · tasks {} · seed {} · joint tracking noise σ = {} rad (AR(1), ρ = {}) · M3's S-Mask: {}\n",
            self.trials,
            self.tasks.join(", "),
            self.seed,
            self.tracking_noise_rad,
            super::execution::TRACKING_NOISE_RHO,
            self.smask_provider
        );
        let _ = writeln!(
            s,
            "The paper's four video-prior baselines (flow-prior, rigid-video, video-action, generated-flow) are not determined by its text and are not implemented.\n"
        );
        let _ = writeln!(s, "## Main comparison (Table `tab:main_comparison`)\n");
        let _ = writeln!(
            s,
            "| Method | Task SR ↑ | Grasp SR ↑ | Exec. SR ↑ |\n| --- | ---: | ---: | ---: |"
        );
        for m in &order {
            let r = &self.methods[*m];
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} |",
                r.label,
                pct(r.all.task_sr),
                pct(r.all.grasp_sr),
                pct(r.all.exec_sr)
            );
        }
        let _ = writeln!(
            s,
            "\n## Trajectory statistics (Table `tab:trajectory_statistics`)\n"
        );
        let _ = writeln!(
            s,
            "Mean ± sd over the trials in which the method had a complete joint trajectory (n).\n"
        );
        let _ = writeln!(
            s,
            "| Method | n | SPD AIRM ↓ | Min. σ_min ↑ | Max cond. ↓ | Max joint jump ↓ (rad) | Pos. adj. (mm) | Rot. adj. (°) |\n| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"
        );
        for m in &order {
            let r = &self.methods[*m].all;
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} | {} |",
                self.methods[*m].label,
                r.mean_airm.n,
                r.mean_airm.pm(3),
                r.min_sigma_min.pm(4),
                r.max_kappa.pm(2),
                r.max_joint_jump.pm(3),
                r.pos_adj_mm.pm(2),
                r.rot_adj_deg.pm(2)
            );
        }
        let _ = writeln!(s, "\n## Ablation (Table `tab:ablation`)\n");
        let _ = writeln!(
            s,
            "| Variant | Reach. | Redun. | S-Mask | TCP Adj. | SR ↑ | SPD ↓ | Min. σ ↑ | Pos. Adj. | Rot. Adj. |\n| --- | :---: | :---: | :---: | :---: | ---: | ---: | ---: | ---: | ---: |"
        );
        // The paper's row order: the no-S-Mask ablation before the full method.
        let mut ablation = order.clone();
        ablation.sort_by_key(|m| match m.as_str() {
            "m0" => 0,
            "m1" => 1,
            "m2" => 2,
            "no-smask" => 3,
            _ => 4,
        });
        for m in &ablation {
            let (reach, red, mask, adj, label) = match m.as_str() {
                "m0" => ("–", "–", "–", "–", "Visual-motion-only"),
                "m1" => ("IK-only", "–", "–", "–", "+ IK-filtered selection"),
                "m2" => ("✓", "–", "–", "–", "+ Reachability gate"),
                "no-smask" => ("✓", "✓", "–", "✓", "+ Reachability + SPD, no S-Mask"),
                _ => ("✓", "✓", "✓", "✓", "Full PhysV2A"),
            };
            let r = &self.methods[*m].all;
            let _ = writeln!(
                s,
                "| {label} | {reach} | {red} | {mask} | {adj} | {} | {:.3} | {:.4} | {:.2} mm | {:.2}° |",
                pct(r.task_sr),
                r.mean_airm.mean,
                r.min_sigma_min.mean,
                r.pos_adj_mm.mean,
                r.rot_adj_deg.mean
            );
        }
        let _ = writeln!(
            s,
            "\n## Reachability screening (Table `tab:reachability_screening`)\n"
        );
        let _ = writeln!(
            s,
            "Means over each task's trials (M2's gate); Sel. and Score are trial 0's.\n"
        );
        let _ = writeln!(
            s,
            "| Task | Raw | S-IK | E-IK | Full | Safe | Sel. | Score |\n| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"
        );
        for r in &self.screening {
            let _ = writeln!(
                s,
                "| {} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {} | {} |",
                r.task,
                r.raw,
                r.s_ik,
                r.e_ik,
                r.full,
                r.safe,
                r.selected.map_or("–".into(), |i| format!("#{i}")),
                r.score.map_or("–".into(), |v| format!("{v:.4}"))
            );
        }
        let _ = writeln!(s, "\n## Per task (task SR / grasp SR / exec. SR)\n");
        let _ = write!(s, "| Method |");
        for t in &self.tasks {
            let _ = write!(s, " {t} |");
        }
        let _ = write!(s, "\n| --- |");
        for _ in &self.tasks {
            let _ = write!(s, " ---: |");
        }
        let _ = writeln!(s);
        for m in &order {
            let r = &self.methods[*m];
            let _ = write!(s, "| {} |", r.label);
            for t in &self.tasks {
                let x = &r.per_task[t];
                let _ = write!(
                    s,
                    " {:.0} / {:.0} / {:.0} % |",
                    x.task_sr * 100.0,
                    x.grasp_sr * 100.0,
                    x.exec_sr * 100.0
                );
            }
            let _ = writeln!(s);
        }
        let _ = writeln!(
            s,
            "\n## Where candidates were rejected (M2's gate, all trials)\n"
        );
        let _ = writeln!(s, "| Stage | Rejected |\n| --- | ---: |");
        for st in crate::plan::StageId::ALL.iter().map(|s| s.as_str()) {
            if let Some(v) = self.rejected_at.get(st) {
                let _ = writeln!(s, "| {st} | {v} |");
            }
        }
        let _ = writeln!(s, "\n## Failure reasons\n");
        let _ = writeln!(
            s,
            "| Method | Failures (first reason per trial) |\n| --- | --- |"
        );
        for m in &order {
            let r = &self.methods[*m];
            let f: Vec<String> = r
                .all
                .failures
                .iter()
                .map(|(k, v)| format!("{k} {v}"))
                .collect();
            let _ = writeln!(
                s,
                "| {} | {} |",
                r.label,
                if f.is_empty() {
                    "none".into()
                } else {
                    f.join(", ")
                }
            );
        }
        let _ = writeln!(s, "\n## The paper's findings on this benchmark\n");
        for f in &self.findings {
            let _ = writeln!(
                s,
                "- **{}** — {}: {}",
                if f.holds { "holds" } else { "does not hold" },
                f.claim,
                f.evidence
            );
        }
        if !figures.is_empty() {
            let _ = writeln!(s, "\n## Figures\n");
            for (file, caption) in figures {
                let _ = writeln!(s, "![{caption}]({file})\n\n*{caption}*\n");
            }
        }
        s
    }
}
