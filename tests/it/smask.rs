//! S-Mask (issue 11): phase split, heuristic, projection and rules, agreement metrics, CLI.

use crate::common::{asset, run};
use std::process::Command;

use physv2a_core::scene::{Scene, synth};
use physv2a_core::smask::{self, MaskFile, Phase, PhaseMask, agree};
use rand::{RngExt as _, SeedableRng as _};

/// Frames within which the computed split must match the generator's phase boundaries.
const SPLIT_TOLERANCE: i64 = 3;

#[test]
fn computed_phase_split_matches_the_generator_on_every_task_and_seed() {
    let mut worst = 0;
    for task in synth::TASKS {
        for seed in 0..20 {
            let file = synth::generate(task, seed).unwrap();
            let sc = Scene::from_file(file, "synth", "synth").unwrap();
            let a = smask::analyse(&sc);
            let [b1, b2] = a.split.computed;
            assert!(
                0 < b1 && b1 < b2 && b2 < sc.frames(),
                "{task} {seed}: {:?}",
                a.split
            );
            let off = a.split.offset_from_scene.unwrap();
            worst = worst.max(off[0].abs()).max(off[1].abs());
            assert!(
                off[0].abs() <= SPLIT_TOLERANCE && off[1].abs() <= SPLIT_TOLERANCE,
                "{task} seed {seed}: computed {:?} vs scene {:?} ({:?})",
                a.split.computed,
                sc.file.task.phase_frames,
                a.split.computed_source
            );
            assert_eq!(
                a.split.computed_source,
                smask::SplitSource::Dips,
                "{task} {seed}"
            );
        }
    }
    println!("worst boundary offset {worst} frames");
}

#[test]
fn heuristic_masks_of_the_shipped_scenes_satisfy_the_rules() {
    for t in ["book", "bowl", "peg", "tray", "demo"] {
        let sc = Scene::load(std::path::Path::new(&asset(&format!("scenes/{t}.json")))).unwrap();
        let f = smask::suggest_heuristic(&sc).unwrap();
        assert!(f.rules_fired.is_empty(), "{t}: {:?}", f.rules_fired);
        assert_eq!(f.projected, Some(f.phases));
        assert!(agree::indices(&f.phases).is_some(), "{t}: off the levels");
        assert_eq!(f.scene, sc.id);
        // Insertion tasks keep the arrival alignment critical; free transport is relaxable.
        let arr = f.phases.target_arrival;
        if t == "peg" || t == "book" {
            assert!(arr.Rx == 1.0 && arr.Ry == 1.0, "{t}");
        }
        assert!(f.phases.transport.Tx <= 0.3, "{t}");
        // Bounds: b_max (1 − s) per frame.
        let a = smask::analyse(&sc);
        let b = f
            .phases
            .bounds(&a.split, &physv2a_core::plan::settings::B_MAX_DEFAULT);
        assert_eq!(b.len(), sc.frames());
        let t_mid = a.split.range(Phase::Transport).start;
        assert!((b[t_mid][0] - 0.010 * (1.0 - f.phases.transport.Tx)).abs() < 1e-15);
    }
}

fn stats_of(scene: &str) -> (Scene, smask::Analysis) {
    let sc = Scene::load(std::path::Path::new(&asset(scene))).unwrap();
    let a = smask::analyse(&sc);
    (sc, a)
}

#[test]
fn each_rule_fires_and_reports_its_change() {
    let (_, a) = stats_of("scenes/peg.json");
    let mut m = PhaseMask::uniform(0.3);
    m.set(Phase::TargetArrival, 1, 0.8);
    m.set(Phase::Departure, 3, 0.64); // projected to 0.5
    let v = smask::rules::validate(&m, &a.stats).unwrap();
    let fired: Vec<(String, String, String, f64, f64)> = v
        .rules_fired
        .iter()
        .map(|r| {
            (
                r.rule.clone(),
                r.phase.clone(),
                r.axis.clone(),
                r.from,
                r.to,
            )
        })
        .collect();
    assert_eq!(
        fired,
        vec![
            (
                "departure_translation".into(),
                "departure".into(),
                "Tz".into(),
                0.3,
                0.8
            ),
            (
                "arrival_placement".into(),
                "target_arrival".into(),
                "Tx".into(),
                0.3,
                0.8
            ),
            (
                "arrival_placement".into(),
                "target_arrival".into(),
                "Tz".into(),
                0.3,
                0.8
            ),
        ]
    );
    assert_eq!(v.projections.len(), 1);
    assert_eq!(v.projected.departure.Rx, 0.5);
    // Rotations at arrival keep the provider's levels; transport is free.
    assert_eq!(v.validated.target_arrival.Rz, 0.3);
    assert_eq!(v.validated.transport, PhaseMask::uniform(0.3).transport);
    // Out of range is an error naming the cell.
    m.set(Phase::Transport, 5, 1.2);
    assert_eq!(
        smask::rules::validate(&m, &a.stats).unwrap_err().0,
        "transport.Rz"
    );
}

/// An independent weighted κ: scikit-learn's formulation with normalised weights
/// `(i − j)² / (k − 1)²` and the expected matrix as the normalised outer product.
fn reference_kappa(a: &[usize], b: &[usize]) -> Option<f64> {
    let k = 5;
    let n = a.len() as f64;
    let mut conf = [[0.0f64; 5]; 5];
    for (&x, &y) in a.iter().zip(b) {
        conf[x][y] += 1.0;
    }
    let rows: Vec<f64> = (0..k).map(|i| conf[i].iter().sum()).collect();
    let cols: Vec<f64> = (0..k).map(|j| (0..k).map(|i| conf[i][j]).sum()).collect();
    let (mut o, mut e) = (0.0, 0.0);
    for i in 0..k {
        for j in 0..k {
            let w = ((i as f64 - j as f64) / (k as f64 - 1.0)).powi(2);
            o += w * conf[i][j] / n;
            e += w * rows[i] * cols[j] / (n * n);
        }
    }
    (e > 0.0).then(|| 1.0 - o / e)
}

#[test]
fn kappa_equals_an_independent_implementation_on_random_label_sets() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    for case in 0..300 {
        let n = rng.random_range(2..60);
        let spread = rng.random_range(1..6);
        let a: Vec<usize> = (0..n).map(|_| rng.random_range(0..spread)).collect();
        let b: Vec<usize> = a
            .iter()
            .map(|&x| {
                if rng.random_bool(0.6) {
                    x
                } else {
                    rng.random_range(0..5)
                }
            })
            .collect();
        match (agree::weighted_kappa(&a, &b), reference_kappa(&a, &b)) {
            (agree::Metric::Value(v), Some(r)) => {
                assert!((v - r).abs() < 1e-12, "case {case}: {v} vs {r}")
            }
            (agree::Metric::Undefined { .. }, None) => {}
            (x, y) => panic!("case {case}: {x:?} vs {y:?}"),
        }
    }
}

fn mask_file(
    scene: &str,
    annotator: Option<&str>,
    provider: smask::Provider,
    run: u64,
    rows: [[f64; 6]; 3],
) -> MaskFile {
    MaskFile {
        scene: scene.into(),
        provider,
        annotator: annotator.map(str::to_owned),
        run,
        phases: PhaseMask::from_rows(rows),
        proposed: None,
        projected: None,
        rules_fired: vec![],
        model: None,
        endpoint: None,
        prompt_sha256: None,
        raw_reply: None,
        notes: Default::default(),
        created: None,
        phase_frames: None,
    }
}

#[test]
fn agree_groups_by_scene_and_source_and_reports_what_applies() {
    use smask::Provider::{Annotator, Heuristic};
    let base = [
        [1.0, 0.8, 1.0, 0.5, 0.5, 0.3],
        [0.3; 6],
        [0.8, 0.8, 1.0, 0.8, 0.8, 0.5],
    ];
    let mut other = base;
    other[1][0] = 0.5;
    let files = vec![
        mask_file("s1", Some("ann"), Annotator, 0, base),
        mask_file("s1", Some("bob"), Annotator, 0, other),
        mask_file("s1", None, Heuristic, 0, base),
        mask_file("s1", None, Heuristic, 1, other),
        mask_file("s2", Some("ann"), Annotator, 0, base),
        mask_file("s2", Some("bob"), Annotator, 0, base),
    ];
    let r = agree::agree(&files).unwrap();
    assert_eq!(r.groups.len(), 2);
    let g1 = &r.groups[0];
    assert_eq!(g1.cells, 18);
    assert!((g1.exact_agreement.unwrap() - 17.0 / 18.0).abs() < 1e-12);
    let st = g1.by_provider["heuristic"].stability.as_ref().unwrap();
    assert_eq!(g1.stability.as_ref(), Some(st));
    assert!((st.pairwise_agreement.mean - 17.0 / 18.0).abs() < 1e-12);
    // Human consensus of s1: the tie at transport.Tx (0.3 vs 0.5) goes to 0.5.
    let v = g1.by_provider["heuristic"]
        .versus_consensus
        .as_ref()
        .unwrap();
    assert_eq!(g1.provider_vs_consensus.as_ref(), Some(v));
    assert_eq!(v.cells, 36);
    assert!((v.cell_accuracy - 35.0 / 36.0).abs() < 1e-12);
    // Pooled: 36 human cells, 35 equal.
    assert_eq!(r.pooled.cells, 36);
    assert!((r.pooled.exact_agreement.unwrap() - 35.0 / 36.0).abs() < 1e-12);
    // Perfect agreement on s2 alone.
    let g2 = &r.groups[1];
    assert_eq!(g2.exact_agreement, Some(1.0));
    assert_eq!(g2.weighted_kappa, Some(agree::Metric::Value(1.0)));
    // One level everywhere: κ undefined, with a reason, never NaN.
    let flat = [[0.8; 6]; 3];
    let r = agree::agree(&[
        mask_file("s3", Some("a"), Annotator, 0, flat),
        mask_file("s3", Some("b"), Annotator, 0, flat),
    ])
    .unwrap();
    let j = serde_json::to_value(&r).unwrap();
    assert!(j["weighted_kappa"]["value"].is_null(), "{j}");
    assert!(j["weighted_kappa"]["reason"].is_string(), "{j}");
}

#[test]
fn smask_cli_suggest_validate_agree() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("peg.mask.json");
    let (code, stdout, err) = run(&[
        "smask",
        "suggest",
        &asset("scenes/peg.json"),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("validated:"), "{stdout}");
    let f = MaskFile::load(&out).unwrap();
    assert_eq!(f.provider, smask::Provider::Heuristic);
    // A hand-written label file with an off-level value and a rule violation.
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    v["phases"]["transport"]["Tx"] = serde_json::json!(0.42);
    v["phases"]["target_arrival"]["Ty"] = serde_json::json!(0.1);
    v["provider"] = serde_json::json!("labels");
    v["annotator"] = serde_json::json!("ann");
    let labels = dir.path().join("labels.json");
    std::fs::write(&labels, v.to_string()).unwrap();
    let (code, stdout, err) = run(&["smask", "validate", labels.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("phases.transport.Tx") && err.contains("projected to 0.5"),
        "{err}"
    );
    let j: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(j["valid_as_written"], false);
    assert_eq!(j["rules_fired"][0]["rule"], "arrival_placement");
    assert_eq!(j["phases"]["target_arrival"]["Ty"], 0.8);
    // Labels as a provider: corrected and reported, the original kept in `proposed`.
    let lab_out = dir.path().join("lab.mask.json");
    let (code, _, err) = run(&[
        "smask",
        "suggest",
        &asset("scenes/peg.json"),
        "--provider",
        "labels",
        "--labels",
        labels.to_str().unwrap(),
        "--out",
        lab_out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let l = MaskFile::load(&lab_out).unwrap();
    assert_eq!(l.proposed.unwrap().target_arrival.Ty, 0.1);
    assert_eq!(l.phases.target_arrival.Ty, 0.8);
    assert_eq!(l.annotator.as_deref(), Some("ann"));
    // Out of range exits 2 naming the key.
    v["phases"]["departure"]["Rz"] = serde_json::json!(1.5);
    std::fs::write(&labels, v.to_string()).unwrap();
    let (code, _, err) = run(&["smask", "validate", labels.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("phases.departure.Rz"), "{err}");
    // Agreement between the heuristic and the annotator's corrected labels.
    let (code, stdout, err) = run(&[
        "smask",
        "agree",
        out.to_str().unwrap(),
        lab_out.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let j: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert!(
        j["groups"].is_array()
            && j["cell_accuracy"].is_number()
            && j["by_provider"]["heuristic"]["cell_accuracy"].is_number(),
        "{j}"
    );
}

#[test]
fn run_puts_the_mask_into_the_trace_and_sessions_replay_it_without_a_provider() {
    let dir = tempfile::tempdir().unwrap();
    let (code, out, err) = run(&[
        "run",
        &asset("scenes/peg.json"),
        "--smask",
        "heuristic",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(j["smask"]["provider"], "heuristic");
    assert!(j["smask"]["phases"]["target_arrival"]["Tz"].is_number());
    // A mask file for another scene is refused.
    let m = dir.path().join("tray.mask.json");
    let (code, _, err) = run(&[
        "smask",
        "suggest",
        &asset("scenes/tray.json"),
        "--out",
        m.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = run(&[
        "run",
        &asset("scenes/peg.json"),
        "--smask",
        m.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("scene"), "{err}");
    // The demo session stores its mask; a replay's trace carries the same one.
    let o = Command::new(env!("CARGO_BIN_EXE_physv2a"))
        .arg("demo")
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(o.status.success());
    let sp = dir.path().join("sessions/demo.session.json");
    let (session, _) = physv2a_core::session::Session::load(&sp).unwrap();
    let stored = session.mask.expect("the demo stores its mask");
    let tr = dir.path().join("t.json");
    let (code, _, err) = run(&[
        "replay",
        sp.to_str().unwrap(),
        "--trace",
        tr.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    // (The trace is read as plain JSON: an infinite κ is written as null.)
    let t: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&tr).unwrap()).unwrap();
    assert_eq!(t["smask"]["mask"], serde_json::to_value(&stored).unwrap());
}

#[test]
fn the_other_metrics_equal_a_direct_implementation_on_random_label_sets() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
    for _ in 0..300 {
        let n = rng.random_range(1..80);
        let p: Vec<usize> = (0..n).map(|_| rng.random_range(0..5)).collect();
        let r: Vec<usize> = (0..n).map(|_| rng.random_range(0..5)).collect();
        let v = agree::versus(&p, &r);
        let lv = smask::LEVELS;
        let acc = p.iter().zip(&r).filter(|(a, b)| a == b).count() as f64 / n as f64;
        let one = p
            .iter()
            .zip(&r)
            .filter(|(a, b)| (**a as i64 - **b as i64).abs() <= 1)
            .count() as f64
            / n as f64;
        let mae = p
            .iter()
            .zip(&r)
            .map(|(a, b)| (lv[*a] - lv[*b]).abs())
            .sum::<f64>()
            / n as f64;
        let crit = |i: usize| lv[i] >= 0.8;
        let tp = p
            .iter()
            .zip(&r)
            .filter(|(a, b)| crit(**a) && crit(**b))
            .count() as f64;
        let pp = p.iter().filter(|a| crit(**a)).count() as f64;
        let rp = r.iter().filter(|a| crit(**a)).count() as f64;
        assert!((v.cell_accuracy - acc).abs() < 1e-12);
        assert!((v.one_step_accuracy - one).abs() < 1e-12);
        assert!((v.mae - mae).abs() < 1e-12);
        match v.critical_f1 {
            agree::Metric::Value(f) => {
                let (prec, rec) = (tp / pp, tp / rp);
                let want = if tp == 0.0 {
                    0.0
                } else {
                    2.0 * prec * rec / (prec + rec)
                };
                assert!((f - want).abs() < 1e-12, "{f} vs {want}");
            }
            agree::Metric::Undefined { .. } => assert!(pp == 0.0 && rp == 0.0),
        }
    }
}
