//! S-Mask settings (the `smask` block of the planner settings): the default provider and the VLM
//! endpoint. The settings file's range checks live with the rest in `plan::settings`.

use serde::{Deserialize, Serialize};

/// S-Mask settings.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SmaskSettings {
    /// The default provider (`heuristic` or `vlm`; a label file is always named explicitly).
    pub provider: ProviderChoice,
    /// The VLM provider.
    pub vlm: VlmSettings,
}

/// The VLM provider (any OpenAI-compatible `POST {base_url}/chat/completions` server).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VlmSettings {
    /// Base URL up to and including `/v1` (e.g. `http://127.0.0.1:11434/v1` for Ollama).
    pub base_url: String,
    /// Model name.
    pub model: String,
    /// The *name* of the environment variable holding the API key (no header when unset).
    pub api_key_env: String,
    /// Timeout of one request, connect and read (s).
    pub timeout_s: f64,
    /// Retries on 429 / 5xx / timeouts, with backoff.
    pub retries: u32,
    /// Sampling temperature.
    pub temperature: f64,
    /// Sampling seed (servers that support it), or null.
    pub seed: Option<u64>,
}

impl Default for VlmSettings {
    fn default() -> Self {
        Self {
            base_url: "http://127.0.0.1:11434/v1".into(),
            model: "qwen2.5vl:7b".into(),
            api_key_env: "OPENAI_API_KEY".into(),
            timeout_s: 60.0,
            retries: 2,
            temperature: 0.0,
            seed: Some(0),
        }
    }
}

/// Which provider `smask suggest` uses when `--provider` is not given.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ProviderChoice {
    /// The offline heuristic.
    #[default]
    Heuristic,
    /// The VLM of `smask.vlm`.
    Vlm,
}
