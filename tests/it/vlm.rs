//! The VLM provider against a small OpenAI-compatible server on 127.0.0.1 playing good,
//! fenced, malformed, slow, 401, 429-then-good, `response_format`-refusing and refused-
//! connection replies.

use crate::common::asset;
use std::process::Command;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

const GOOD: &str = r#"{"phases": {"departure": {"Tx": 0.8, "Ty": 0.8, "Tz": 1.0, "Rx": 0.5, "Ry": 0.5, "Rz": 0.3}, "transport": {"Tx": 0.3, "Ty": 0.3, "Tz": 0.5, "Rx": 0.3, "Ry": 0.3, "Rz": 0.1}, "target_arrival": {"Tx": 1.0, "Ty": 1.0, "Tz": 1.0, "Rx": 1.0, "Ry": 1.0, "Rz": 0.45}}, "reasons": {"transport": {"Tx": "free"}}, "relaxation_budget": "transport may move"}"#;

/// One scripted reply: status, message content (wrapped in a chat-completions body unless the
/// status is an error), delay.
#[derive(Clone)]
struct Play {
    status: u16,
    content: String,
    delay: Duration,
    raw: bool,
}

fn ok(content: &str) -> Play {
    Play {
        status: 200,
        content: content.into(),
        delay: Duration::ZERO,
        raw: false,
    }
}

fn status(code: u16, body: &str) -> Play {
    Play {
        status: code,
        content: body.into(),
        delay: Duration::ZERO,
        raw: true,
    }
}

/// (body, Authorization header) of every request the server saw.
type Seen = Arc<Mutex<Vec<(serde_json::Value, Option<String>)>>>;

fn serve(script: Vec<Play>) -> (u16, Seen) {
    let server = tiny_http::Server::http("127.0.0.1:0").unwrap();
    let port = server.server_addr().to_ip().unwrap().port();
    let seen: Seen = Arc::default();
    let s2 = seen.clone();
    let spawned = std::thread::Builder::new().name("vlm-server".into()).spawn(move || {
        for play in script {
            let Ok(Some(mut req)) = server.recv_timeout(Duration::from_secs(20)) else {
                return;
            };
            let mut body = String::new();
            let _ = req.as_reader().read_to_string(&mut body);
            let auth = req
                .headers()
                .iter()
                .find(|h| h.field.equiv("Authorization"))
                .map(|h| h.value.as_str().to_owned());
            s2.lock()
                .unwrap()
                .push((serde_json::from_str(&body).unwrap_or_default(), auth));
            std::thread::sleep(play.delay);
            let text = if play.raw {
                play.content.clone()
            } else {
                serde_json::json!({"choices": [{"message": {"role": "assistant", "content": play.content}}]})
                    .to_string()
            };
            let _ =
                req.respond(tiny_http::Response::from_string(text).with_status_code(play.status));
        }
    });
    assert!(spawned.is_ok());
    (port, seen)
}

fn suggest(
    port: u16,
    timeout: f64,
    retries: u32,
    key: Option<&str>,
) -> (i32, String, String, Duration, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap();
    let settings = dir.path().join("s.json");
    std::fs::write(
        &settings,
        serde_json::json!({"smask": {"vlm": {
            // Credentials in the URL (when a key is given) must not show in errors or files.
            "base_url": if key.is_some() {
                format!("http://user:secret@127.0.0.1:{port}/v1")
            } else {
                format!("http://127.0.0.1:{port}/v1")
            },
            "model": "test-model", "timeout_s": timeout, "retries": retries,
            "api_key_env": "PHYSV2A_TEST_KEY", "temperature": 0.2, "seed": 7}}})
        .to_string(),
    )
    .unwrap();
    let out = dir.path().join("m.json");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_physv2a"));
    cmd.args([
        "smask",
        "suggest",
        &asset("scenes/peg.json"),
        "--provider",
        "vlm",
        "--settings",
        settings.to_str().unwrap(),
        "--run",
        "3",
        "--out",
        out.to_str().unwrap(),
    ]);
    match key {
        Some(k) => cmd.env("PHYSV2A_TEST_KEY", k),
        None => cmd.env_remove("PHYSV2A_TEST_KEY"),
    };
    let t = Instant::now();
    let o = cmd.output().unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
        t.elapsed(),
        dir,
    )
}

#[test]
fn a_good_reply_becomes_a_validated_mask_with_provenance() {
    let (port, seen) = serve(vec![ok(GOOD)]);
    let (code, _, err, _, dir) = suggest(port, 5.0, 0, Some("sk-test-123"));
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("sk-test-123") && !err.contains("secret"));
    let f = physv2a_core::smask::MaskFile::load(&dir.path().join("m.json")).unwrap();
    assert_eq!(f.provider, physv2a_core::smask::Provider::Vlm);
    assert_eq!(f.run, 3);
    assert_eq!(f.model.as_deref(), Some("test-model"));
    assert_eq!(
        f.endpoint.as_deref(),
        Some(format!("http://127.0.0.1:{port}/v1/chat/completions").as_str())
    );
    assert_eq!(f.raw_reply.as_deref(), Some(GOOD));
    assert!(f.prompt_sha256.as_ref().is_some_and(|h| h.len() == 64));
    // 0.45 projected to 0.5 (ties and nearest), kept in `proposed`.
    assert_eq!(f.proposed.unwrap().target_arrival.Rz, 0.45);
    assert_eq!(f.phases.target_arrival.Rz, 0.5);
    assert_eq!(f.notes["transport"]["Tx"], "free");
    let seen = seen.lock().unwrap();
    let (body, auth) = &seen[0];
    assert_eq!(auth.as_deref(), Some("Bearer sk-test-123"));
    assert_eq!(body["model"], "test-model");
    assert_eq!(body["seed"], 7);
    assert_eq!(body["temperature"], 0.2);
    assert_eq!(body["response_format"]["type"], "json_schema");
    assert!(
        body["messages"][1]["content"]
            .as_str()
            .unwrap()
            .contains("already grasped")
    );
}

#[test]
fn fenced_replies_are_read_and_no_key_means_no_header() {
    let (port, seen) = serve(vec![ok(&format!("Here you go:\n```json\n{GOOD}\n```\n"))]);
    let (code, _, err, _, _) = suggest(port, 5.0, 0, None);
    assert_eq!(code, 0, "{err}");
    assert_eq!(seen.lock().unwrap()[0].1, None);
}

#[test]
fn unusable_replies_exit_2_naming_the_endpoint_and_the_field() {
    let missing = GOOD.replace("\"transport\"", "\"transit\"");
    let axis = GOOD.replace("\"Rz\": 0.1", "\"Rw\": 0.1");
    let range = GOOD.replace("\"Tz\": 0.5", "\"Tz\": 1.5");
    for (content, want) in [
        ("I think Tz matters most.".to_owned(), "not JSON"),
        (missing, "phases.transit"),
        (axis, "phases.transport.Rw"),
        (range, "phases.transport.Tz"),
    ] {
        let (port, _) = serve(vec![ok(&content)]);
        let (code, _, err, _, dir) = suggest(port, 5.0, 0, None);
        assert_eq!(code, 2, "{content}: {err}");
        assert!(
            err.contains(&format!("127.0.0.1:{port}")) && err.contains(want),
            "{err}"
        );
        assert!(!dir.path().join("m.json").exists());
    }
}

#[test]
fn http_errors_retries_and_format_fallback() {
    // 401: no retry, exit 1 with the status.
    let (port, seen) = serve(vec![status(401, "{\"error\": \"bad key\"}"), ok(GOOD)]);
    let (code, _, err, _, _) = suggest(port, 5.0, 2, Some("k"));
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("HTTP 401") && err.contains("bad key"), "{err}");
    assert_eq!(seen.lock().unwrap().len(), 1);
    // 429 then good: retried.
    let (port, seen) = serve(vec![status(429, "slow down"), ok(GOOD)]);
    let (code, _, err, _, _) = suggest(port, 5.0, 2, None);
    assert_eq!(code, 0, "{err}");
    assert_eq!(seen.lock().unwrap().len(), 2);
    // 5xx past the retries: exit 1.
    let (port, _) = serve(vec![status(503, "down"); 3]);
    let (code, _, err, _, _) = suggest(port, 5.0, 1, None);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("HTTP 503"), "{err}");
    // json_schema refused with 400, json_object refused with 422, then no response_format.
    let (port, seen) = serve(vec![
        status(400, "no schema"),
        status(422, "no json mode"),
        ok(GOOD),
    ]);
    let (code, _, err, _, _) = suggest(port, 5.0, 0, None);
    assert_eq!(code, 0, "{err}");
    let seen = seen.lock().unwrap();
    assert_eq!(seen[0].0["response_format"]["type"], "json_schema");
    assert_eq!(seen[1].0["response_format"]["type"], "json_object");
    assert!(seen[2].0.get("response_format").is_none());
}

#[test]
fn slow_and_absent_servers_fail_within_the_timeout() {
    let slow = Play {
        delay: Duration::from_secs(3),
        ..ok(GOOD)
    };
    let (port, _) = serve(vec![slow.clone(), slow]);
    let (code, _, err, took, _) = suggest(port, 0.5, 1, None);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("no reply within"), "{err}");
    // (retries + 1) × timeout plus one backoff of 0.5 s, and process start-up.
    assert!(took < Duration::from_secs(3), "{took:?}");
    // Nothing listening.
    let port = {
        let l = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        l.local_addr().unwrap().port()
    };
    let (code, _, err, took, _) = suggest(port, 2.0, 2, None);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("unreachable") && err.contains(&port.to_string()),
        "{err}"
    );
    assert!(took < Duration::from_secs(3), "{took:?}");
}

#[test]
fn prompt_json_is_the_exact_request_body() {
    let o = Command::new(env!("CARGO_BIN_EXE_physv2a"))
        .args(["smask", "prompt", &asset("scenes/peg.json"), "--json"])
        .output()
        .unwrap();
    assert!(o.status.success());
    let body: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let text = body["messages"][1]["content"].as_str().unwrap();
    for part in [
        "Instruction",
        "already grasped",
        "target_arrival",
        "cumulative rotation",
        "Rule hints",
        "b_max",
        "relaxation_budget",
    ] {
        assert!(text.contains(part), "prompt lacks {part}");
    }
    assert_eq!(body["response_format"]["json_schema"]["strict"], true);
}

#[test]
fn key_frames_go_as_data_urls_and_a_missing_one_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let mut scene: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(asset("scenes/peg.json")).unwrap()).unwrap();
    scene["task"]["key_frames"] = serde_json::json!(["frames/000.png"]);
    std::fs::create_dir_all(dir.path().join("frames")).unwrap();
    std::fs::write(dir.path().join("frames/000.png"), b"\x89PNG\r\n\x1a\nfake").unwrap();
    let sp = dir.path().join("s.json");
    std::fs::write(&sp, scene.to_string()).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_physv2a"))
        .args(["smask", "prompt", sp.to_str().unwrap(), "--json"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let body: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let url = body["messages"][1]["content"][1]["image_url"]["url"]
        .as_str()
        .unwrap();
    assert_eq!(url, "data:image/png;base64,iVBORw0KGgpmYWtl");
    std::fs::remove_file(dir.path().join("frames/000.png")).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_physv2a"))
        .args(["smask", "prompt", sp.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("s.json") && err.contains("task.key_frames[0]"),
        "{err}"
    );
}
