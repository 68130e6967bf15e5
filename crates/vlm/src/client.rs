//! The VLM provider: any OpenAI-compatible `POST {base_url}/chat/completions` server (OpenAI,
//! vLLM, Ollama, llama.cpp's server, LiteLLM), through a blocking client with timeouts (ureq).
//!
//! - Structured output: `response_format` `json_schema` (the mask schema), falling back to
//!   `json_object` and then to none when the server refuses it with 400 or 422 (never on
//!   401/404/429).
//! - `timeout_s` bounds each request (connect + read); `retries` bounded retries with
//!   exponential backoff (0.5 s, 1 s, 2 s…, or the server's `Retry-After` when shorter than the
//!   timeout) on 429, 5xx and timeouts, so a call takes at most about (retries + 1) × timeout.
//! - `Authorization: Bearer $KEY` from the environment variable named by `api_key_env`, omitted
//!   when it is unset; the key is never printed, and the endpoint is shown without credentials.
//! - Errors: a reply that cannot be used (not JSON, a missing phase, an unknown axis, a value
//!   outside [0, 1]) is bad input ([`Error::InvalidInput`], exit 2); unreachable, timeout,
//!   401/403 or 5xx after the retries is [`Error::Remote`] (exit 1). Both name the endpoint.

use std::collections::BTreeMap;
use std::time::Duration;

use serde_json::Value;

use crate::prompt::{OutputFormat, Prompt, request_body};
use physv2a_core::scene::phases::Phase;
use physv2a_core::smask::VlmSettings;
use physv2a_core::smask::mask::{AXES, PhaseMask};
use physv2a_core::{Error, Result};

/// The endpoint URL without user credentials (`scheme://user:pass@host` → `scheme://host`).
pub fn public_endpoint(base_url: &str) -> String {
    let url = format!("{}/chat/completions", base_url.trim_end_matches('/'));
    match url.split_once("://") {
        Some((scheme, rest)) => {
            let host_end = rest.find('/').unwrap_or(rest.len());
            match rest[..host_end].rfind('@') {
                Some(at) => format!("{scheme}://{}", &rest[at + 1..]),
                None => url,
            }
        }
        None => url,
    }
}

/// What the server answered.
#[derive(Clone, Debug, PartialEq)]
pub struct Reply {
    /// The message content.
    pub content: String,
    /// The structured-output request that was accepted.
    pub format: OutputFormat,
}

fn head(s: &str) -> String {
    s.chars().take(200).collect()
}

/// Sends the prompt, with the format fallback and the retries.
pub fn call(settings: &VlmSettings, prompt: &Prompt) -> Result<Reply> {
    let endpoint = public_endpoint(&settings.base_url);
    let url = format!(
        "{}/chat/completions",
        settings.base_url.trim_end_matches('/')
    );
    let remote = |m: String| Error::Remote {
        endpoint: endpoint.clone(),
        message: m,
    };
    let timeout = Duration::from_secs_f64(settings.timeout_s);
    let agent: ureq::Agent = ureq::Agent::config_builder()
        .timeout_global(Some(timeout))
        .http_status_as_error(false)
        .build()
        .into();
    let key = std::env::var(&settings.api_key_env)
        .ok()
        .filter(|k| !k.is_empty());
    let mut formats = [
        OutputFormat::JsonSchema,
        OutputFormat::JsonObject,
        OutputFormat::Plain,
    ]
    .into_iter();
    let mut format = formats.next().unwrap_or(OutputFormat::Plain);
    let mut attempt = 0u32;
    loop {
        let body = request_body(
            prompt,
            &settings.model,
            settings.temperature,
            settings.seed,
            format,
        )
        .to_string();
        let mut req = agent.post(&url).header("Content-Type", "application/json");
        if let Some(k) = &key {
            req = req.header("Authorization", &format!("Bearer {k}"));
        }
        let retry_in = |attempt: u32, hint: Option<f64>| {
            let backoff = 0.5 * 2f64.powi(attempt as i32);
            Duration::from_secs_f64(hint.unwrap_or(backoff).min(settings.timeout_s).max(0.0))
        };
        match req.send(body.as_str()) {
            Ok(mut resp) => {
                let status = resp.status().as_u16();
                let retry_after = resp
                    .headers()
                    .get("retry-after")
                    .and_then(|v| v.to_str().ok())
                    .and_then(|v| v.trim().parse::<f64>().ok());
                let text = resp
                    .body_mut()
                    .with_config()
                    .limit(16 * 1024 * 1024)
                    .read_to_string()
                    .map_err(|e| remote(format!("reading the reply: {e}")))?;
                match status {
                    200..=299 => {
                        return Ok(Reply {
                            content: message_content(&text, &endpoint)?,
                            format,
                        });
                    }
                    400 | 422 if format != OutputFormat::Plain => {
                        // The server refuses this response_format: try the next one.
                        format = formats.next().unwrap_or(OutputFormat::Plain);
                        continue;
                    }
                    429 | 500..=599 if attempt < settings.retries => {
                        std::thread::sleep(retry_in(attempt, retry_after));
                        attempt += 1;
                        continue;
                    }
                    _ => {
                        return Err(remote(format!(
                            "HTTP {status}{}: {}",
                            if attempt > 0 {
                                format!(" after {attempt} retries")
                            } else {
                                String::new()
                            },
                            head(&text)
                        )));
                    }
                }
            }
            Err(ureq::Error::Timeout(_)) if attempt < settings.retries => {
                std::thread::sleep(retry_in(attempt, None));
                attempt += 1;
            }
            Err(ureq::Error::Timeout(_)) => {
                return Err(remote(format!(
                    "no reply within {} s ({} attempts)",
                    settings.timeout_s,
                    attempt + 1
                )));
            }
            Err(e) => return Err(remote(format!("unreachable: {e}"))),
        }
    }
}

fn bad_reply(endpoint: &str, field: impl Into<String>, message: String) -> Error {
    Error::BadReply {
        endpoint: endpoint.to_owned(),
        field: field.into(),
        message,
    }
}

/// `choices[0].message.content` of a chat-completions reply.
fn message_content(text: &str, endpoint: &str) -> Result<String> {
    let v: Value = serde_json::from_str(text).map_err(|e| {
        bad_reply(
            endpoint,
            "(reply)",
            format!("not JSON ({e}): {}", head(text)),
        )
    })?;
    v.pointer("/choices/0/message/content")
        .and_then(Value::as_str)
        .map(str::to_owned)
        .ok_or_else(|| {
            bad_reply(
                endpoint,
                "choices[0].message.content",
                format!("is missing: {}", head(text)),
            )
        })
}

/// The JSON object in a reply: the text itself, or inside a ``` fenced block, or the span from
/// the first `{` to the last `}`.
fn json_in(content: &str) -> Option<Value> {
    let t = content.trim();
    if let Ok(v) = serde_json::from_str::<Value>(t) {
        return Some(v);
    }
    if let Some(start) = t.find("```") {
        let after = &t[start + 3..];
        let body = after.split_once('\n').map_or(after, |(_, b)| b);
        if let Some(end) = body.find("```")
            && let Ok(v) = serde_json::from_str::<Value>(body[..end].trim())
        {
            return Some(v);
        }
    }
    let (a, b) = (t.find('{')?, t.rfind('}')?);
    serde_json::from_str(t.get(a..=b)?).ok()
}

/// A parsed reply: the proposed mask (values in [0, 1], not yet projected) and per-cell notes.
#[derive(Clone, Debug, PartialEq)]
pub struct ParsedReply {
    /// The proposal.
    pub mask: PhaseMask,
    /// Reasons per cell (phase → axis → text), and the relaxation-budget explanation under
    /// `relaxation_budget.all`.
    pub notes: BTreeMap<String, BTreeMap<String, String>>,
}

/// Parses the message content strictly: JSON (possibly fenced), `phases` with every phase and
/// axis and nothing else, values in [0, 1].
pub fn parse_reply(content: &str, endpoint: &str) -> Result<ParsedReply> {
    let bad = |field: String, msg: String| bad_reply(endpoint, field, msg);
    let v = json_in(content).ok_or_else(|| {
        bad(
            "(reply)".into(),
            format!("the reply is not JSON: {}", head(content)),
        )
    })?;
    let phases = v.get("phases").unwrap_or(&v);
    let obj = phases
        .as_object()
        .ok_or_else(|| bad("phases".into(), "is not an object".into()))?;
    for k in obj.keys() {
        if !Phase::ALL.iter().any(|p| p.as_str() == k) {
            return Err(bad(format!("phases.{k}"), "is not a phase".into()));
        }
    }
    let mut rows = [[0.0; 6]; 3];
    for p in Phase::ALL {
        let cells = obj
            .get(p.as_str())
            .and_then(Value::as_object)
            .ok_or_else(|| bad(format!("phases.{}", p.as_str()), "is missing".into()))?;
        for k in cells.keys() {
            if !AXES.contains(&k.as_str()) {
                return Err(bad(
                    format!("phases.{}.{k}", p.as_str()),
                    format!("is not an axis ({})", AXES.join(", ")),
                ));
            }
        }
        for (i, a) in AXES.iter().enumerate() {
            let field = format!("phases.{}.{a}", p.as_str());
            let x = cells
                .get(*a)
                .and_then(Value::as_f64)
                .ok_or_else(|| bad(field.clone(), "is missing or not a number".into()))?;
            if !(0.0..=1.0).contains(&x) {
                return Err(bad(field, format!("{x} is outside [0, 1]")));
            }
            rows[p.index()][i] = x;
        }
    }
    let mut notes: BTreeMap<String, BTreeMap<String, String>> = BTreeMap::new();
    if let Some(r) = v.get("reasons").and_then(Value::as_object) {
        for (p, cells) in r {
            if let Some(c) = cells.as_object() {
                for (a, why) in c {
                    if let Some(s) = why.as_str() {
                        notes
                            .entry(p.clone())
                            .or_default()
                            .insert(a.clone(), s.to_owned());
                    }
                }
            }
        }
    }
    if let Some(b) = v.get("relaxation_budget").and_then(Value::as_str) {
        notes
            .entry("relaxation_budget".into())
            .or_default()
            .insert("all".into(), b.to_owned());
    }
    Ok(ParsedReply {
        mask: PhaseMask::from_rows(rows),
        notes,
    })
}
