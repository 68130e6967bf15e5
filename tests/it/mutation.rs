//! A seeded, time-bounded mutation test over the parsers (issue 9): scenes, settings, URDFs,
//! sessions, S-Mask files and QGMM model files, mutated thousands of times, must parse or return an error —
//! never panic.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::{Duration, Instant};

use rand::{RngExt as _, SeedableRng as _};

const TOKENS: &[&str] = &[
    "\"",
    "{",
    "}",
    "[",
    "]",
    ",",
    ":",
    "1e999",
    "-1e999",
    "-5",
    "null",
    "\"x\"",
    "1e308",
    "-0",
    "18446744073709551616",
    "NaN",
    "true",
    "<",
    ">",
    "/>",
    "</joint>",
    "<link name=\"z\"/>",
    "<joint name=\"q\" type=\"revolute\">",
    "xyz=\"1 2\"",
    "\\u0000",
    "0.5",
    "[[[[[[[[",
    "]]]]]]]]",
    "{\"a\":",
    "\"schema_version\": 9",
    "\"unknown\": 1,",
    "1e-320",
    "&amp;",
    "<!--",
];

fn mutate(rng: &mut rand_chacha::ChaCha8Rng, text: &[char]) -> String {
    let mut t = text.to_vec();
    for _ in 0..rng.random_range(1..4) {
        if t.is_empty() {
            break;
        }
        let i = rng.random_range(0..t.len());
        match rng.random_range(0..5) {
            0 => {
                let j = (i + rng.random_range(1..40)).min(t.len());
                t.drain(i..j);
            }
            1 => {
                let tok = TOKENS[rng.random_range(0..TOKENS.len())];
                for (k, c) in tok.chars().enumerate() {
                    t.insert(i + k, c);
                }
            }
            2 => {
                let j = (i + rng.random_range(1..60)).min(t.len());
                let dup: Vec<char> = t[i..j].to_vec();
                for (k, c) in dup.into_iter().enumerate() {
                    t.insert(j + k, c);
                }
            }
            3 => {
                if t[i].is_ascii_digit() {
                    t[i] = char::from(b'0' + rng.random_range(0..10u8));
                } else {
                    t[i] = ['-', '.', 'e', '9', ' ', '"'][rng.random_range(0..6)];
                }
            }
            _ => t.truncate(i),
        }
    }
    t.into_iter().collect()
}

fn fuzz(name: &str, seed: u64, budget: Duration, text: &str, parse: impl Fn(&str)) -> usize {
    let chars: Vec<char> = text.chars().collect();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let start = Instant::now();
    let mut n = 0;
    while start.elapsed() < budget && n < 20_000 {
        let m = mutate(&mut rng, &chars);
        if catch_unwind(AssertUnwindSafe(|| parse(&m))).is_err() {
            let p = std::env::temp_dir().join(format!("physv2a-mutation-{name}-{n}.txt"));
            let _ = std::fs::write(&p, &m);
            panic!(
                "{name}: mutation {n} panicked (input saved to {})",
                p.display()
            );
        }
        n += 1;
    }
    n
}

#[test]
fn mutated_inputs_never_panic() {
    let budget = Duration::from_millis(700);
    let asset = |p: &str| {
        std::fs::read_to_string(format!("{}/assets/{p}", env!("CARGO_MANIFEST_DIR"))).unwrap()
    };
    // Keep the scene small so that each parse is quick.
    let mut scene: serde_json::Value = serde_json::from_str(&asset("scenes/peg.json")).unwrap();
    scene["trajectory"].as_array_mut().unwrap().truncate(6);
    scene["grasps"].as_array_mut().unwrap().truncate(3);
    let scene_text = serde_json::to_string_pretty(&scene).unwrap();
    let mut total = 0;
    total += fuzz("scene", 1, budget, &scene_text, |t| {
        if let Ok(s) = physv2a_core::scene::Scene::parse(t, "m.json") {
            let _ = s.robot_model(std::path::Path::new("."), "m.json");
        }
    });
    let settings = serde_json::to_string_pretty(&physv2a_core::plan::Settings::default()).unwrap();
    total += fuzz("settings", 2, budget, &settings, |t| {
        let _ = physv2a_core::plan::Settings::parse(t, "s.json");
    });
    total += fuzz("urdf", 3, budget, &asset("robots/rm75.urdf"), |t| {
        let _ = physv2a_core::robot::model_from_urdf_str(t, "m.urdf", &Default::default());
    });
    let s = physv2a_core::scene::Scene::parse(&scene_text, "peg.json").unwrap();
    let session = physv2a_core::session::Session::new(
        &s,
        &physv2a_core::plan::Settings::default(),
        physv2a_core::plan::Method::M2,
        Default::default(),
    );
    let session_text = serde_json::to_string_pretty(&session).unwrap();
    total += fuzz("session", 4, budget, &session_text, |t| {
        let _ = physv2a_core::session::Session::parse(t, "x.session.json");
    });
    let mask = physv2a_core::smask::suggest_heuristic(&s).unwrap();
    let mask_text = serde_json::to_string_pretty(&mask).unwrap();
    total += fuzz("mask", 6, budget, &mask_text, |t| {
        if let Ok(m) = physv2a_core::smask::MaskFile::parse(t, "m.json") {
            let _ = physv2a_core::smask::from_labels(&s, &m, "m.json");
            let _ = physv2a_core::smask::agree::agree(&[m]);
        }
    });
    let reply = format!(
        "```json\n{}\n```",
        serde_json::json!({"phases": mask.phases, "reasons": {}, "relaxation_budget": "x"})
    );
    total += fuzz("vlm reply", 7, budget, &reply, |t| {
        let _ = physv2a_vlm::client::parse_reply(t, "http://127.0.0.1/v1/chat/completions");
    });
    let q = asset("qgmm/panda.json");
    // The model file is large: mutate its head (keys, meta, first parameters).
    let head: String = q.chars().take(6000).collect();
    total += fuzz("qgmm", 5, budget, &head, |t| {
        let _ = physv2a_core::reach::QgmmFile::parse(t, "q.json");
    });
    assert!(total > 200, "only {total} mutations ran");
}
