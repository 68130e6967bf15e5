//! The refactoring guard: `run --json` of every shipped scene under every method, the demo's
//! session file and an `eval` report, byte for byte against the files recorded before the
//! workspace split (`scripts/golden.py`), after the same normalisation: stage timings, the recording's
//! hash and creation times are replaced by `null`. A change here is a change of behaviour: re-approve
//! the golden files on purpose, with the diff reviewed in its own commit.

use crate::common::run;

const KEYS: [&str; 3] = ["timings_ms", "rrd_sha256", "created"];
const SCENES: [&str; 5] = ["book", "bowl", "demo", "peg", "tray"];
const METHODS: [&str; 5] = ["m0", "m1", "m2", "m3", "no-smask"];

fn golden(name: &str) -> String {
    let p = format!("{}/tests/golden/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{p}: {e}"))
}

/// Index just past the JSON value starting at byte `i` (as scripts/golden.py's `value_end`).
fn value_end(s: &[u8], i: usize) -> usize {
    let string_end = |mut j: usize| {
        let mut esc = false;
        while j < s.len() {
            match s[j] {
                _ if esc => esc = false,
                b'\\' => esc = true,
                b'"' => return j + 1,
                _ => {}
            }
            j += 1;
        }
        j
    };
    match s[i] {
        b'{' | b'[' => {
            let (mut depth, mut j) = (0i64, i);
            while j < s.len() {
                match s[j] {
                    b'"' => {
                        j = string_end(j + 1);
                        continue;
                    }
                    b'{' | b'[' => depth += 1,
                    b'}' | b']' => {
                        depth -= 1;
                        if depth == 0 {
                            return j + 1;
                        }
                    }
                    _ => {}
                }
                j += 1;
            }
            j
        }
        b'"' => string_end(i + 1),
        _ => {
            let mut j = i;
            while j < s.len() && !b",}]\n".contains(&s[j]) {
                j += 1;
            }
            j
        }
    }
}

/// Replaces the value of every key in [`KEYS`] by `null`, keeping every other byte.
fn normalise(text: &str) -> String {
    let mut s = text.to_owned();
    for key in KEYS {
        let pat = format!("\"{key}\":");
        let mut pos = 0;
        while let Some(k) = s[pos..].find(&pat).map(|k| k + pos) {
            let mut i = k + pat.len();
            let b = s.as_bytes();
            while i < b.len() && (b[i] == b' ' || b[i] == b'\t') {
                i += 1;
            }
            if i >= b.len() {
                break;
            }
            let e = value_end(b, i);
            s.replace_range(i..e, "null");
            pos = i + 4;
        }
    }
    s
}

fn first_difference(a: &str, b: &str) -> String {
    let i = a.bytes().zip(b.bytes()).take_while(|(x, y)| x == y).count();
    let from = i.saturating_sub(80);
    let clip = |s: &str| s.get(from..(i + 80).min(s.len())).unwrap_or("").to_owned();
    format!(
        "at byte {i}:\n  now:    …{}…\n  golden: …{}…",
        clip(a),
        clip(b)
    )
}

#[test]
fn the_normaliser_blanks_only_the_listed_values() {
    let t = r#"{"a":1,"timings_ms":{"gate":1.5,"x":{"y":"}"}},"b":[2],"rrd_sha256":"ab\"c","c":3}"#;
    assert_eq!(
        normalise(t),
        r#"{"a":1,"timings_ms":null,"b":[2],"rrd_sha256":null,"c":3}"#
    );
    let pretty = "{\n  \"timings_ms\": {\n    \"total\": 3.0\n  },\n  \"rrd_sha256\": \"00\"\n}";
    assert_eq!(
        normalise(pretty),
        "{\n  \"timings_ms\": null,\n  \"rrd_sha256\": null\n}"
    );
}

#[test]
fn run_json_of_every_shipped_scene_and_method_is_unchanged() {
    let root = env!("CARGO_MANIFEST_DIR");
    let mut bad = Vec::new();
    for sc in SCENES {
        for m in METHODS {
            let scene = format!("{root}/assets/scenes/{sc}.json");
            // The golden files were recorded with the relative path, as a user types it.
            let out = std::process::Command::new(env!("CARGO_BIN_EXE_physv2a"))
                .current_dir(root)
                .args([
                    "run",
                    &format!("assets/scenes/{sc}.json"),
                    "--method",
                    m,
                    "--json",
                ])
                .output()
                .unwrap();
            assert!(
                out.status.success(),
                "{scene} {m}: {}",
                String::from_utf8_lossy(&out.stderr)
            );
            let now = normalise(&String::from_utf8_lossy(&out.stdout));
            let want = golden(&format!("run/{sc}.{m}.json"));
            if now != want {
                bad.push(format!("{sc} {m}: {}", first_difference(&now, &want)));
            }
        }
    }
    assert!(bad.is_empty(), "run --json changed:\n{}", bad.join("\n"));
}

#[test]
fn the_demo_session_and_an_eval_report_are_unchanged() {
    let dir = tempfile::tempdir().unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_physv2a"))
        .current_dir(dir.path())
        .arg("demo")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "demo: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let session = std::fs::read_to_string(dir.path().join("sessions/demo.session.json")).unwrap();
    let (now, want) = (normalise(&session), golden("demo.session.json"));
    assert!(
        now == want,
        "demo session changed {}",
        first_difference(&now, &want)
    );

    let ev = dir.path().join("eval");
    let (code, _, stderr) = run(&["eval", "--trials", "2", "--out", ev.to_str().unwrap()]);
    assert_eq!(code, 0, "{stderr}");
    for name in ["report.json", "report.md"] {
        let text = std::fs::read_to_string(ev.join(name)).unwrap();
        let (now, want) = (normalise(&text), golden(&format!("eval.{name}")));
        assert!(
            now == want,
            "eval {name} changed {}",
            first_difference(&now, &want)
        );
    }
}
