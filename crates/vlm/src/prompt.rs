//! The structured S-Mask prompt (Section IV.E): task instruction, key-frame evidence (the
//! scene's images as base64 data URLs), phase semantics, global and phase-wise statistics, rule
//! hints, the output schema and the validation constraints, the statement that the object is
//! already grasped, and a request for critical / soft / relaxable axes with reasons and a
//! relaxation-budget explanation — and the OpenAI-compatible request body that carries it.

use std::path::Path;

use base64::Engine as _;
use serde_json::{Value, json};

use physv2a_core::scene::Scene;
use physv2a_core::scene::phases::Phase;
use physv2a_core::smask::Analysis;
use physv2a_core::smask::mask::{AXES, LEVELS};
use physv2a_core::{Error, Result};

/// Key frames sent at most.
pub const MAX_KEY_FRAMES: usize = 16;

/// The prompt: system text, user text and the key frames as data URLs.
#[derive(Clone, Debug, PartialEq)]
pub struct Prompt {
    /// System message.
    pub system: String,
    /// User message text.
    pub text: String,
    /// `(path as given in the scene, data URL)` per key frame.
    pub images: Vec<(String, String)>,
}

/// How structured output is requested.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutputFormat {
    /// `response_format: {type: json_schema}` with the mask schema.
    JsonSchema,
    /// `response_format: {type: json_object}`.
    JsonObject,
    /// No `response_format` (the prompt still asks for JSON).
    Plain,
}

impl OutputFormat {
    /// Name for provenance.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::JsonSchema => "json_schema",
            Self::JsonObject => "json_object",
            Self::Plain => "none",
        }
    }
}

fn per_phase(kind: &Value) -> Value {
    let axes: serde_json::Map<String, Value> = AXES
        .iter()
        .map(|a| ((*a).to_owned(), kind.clone()))
        .collect();
    let phase = json!({
        "type": "object",
        "additionalProperties": false,
        "required": AXES,
        "properties": axes,
    });
    let names: Vec<&str> = Phase::ALL.iter().map(|p| p.as_str()).collect();
    let props: serde_json::Map<String, Value> = names
        .iter()
        .map(|n| ((*n).to_owned(), phase.clone()))
        .collect();
    json!({
        "type": "object",
        "additionalProperties": false,
        "required": names,
        "properties": props,
    })
}

/// The JSON schema of the reply.
pub fn reply_schema() -> Value {
    json!({
        "type": "object",
        "additionalProperties": false,
        "required": ["phases", "reasons", "relaxation_budget"],
        "properties": {
            "phases": per_phase(&json!({"type": "number", "enum": LEVELS})),
            "reasons": per_phase(&json!({"type": "string"})),
            "relaxation_budget": {"type": "string"},
        }
    })
}

fn data_url(path: &Path, shown: &str, scene_src: &str, i: usize) -> Result<String> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_lowercase())
        .unwrap_or_default();
    let mime = match ext.as_str() {
        "png" => "image/png",
        "jpg" | "jpeg" => "image/jpeg",
        "webp" => "image/webp",
        _ => {
            return Err(Error::invalid(
                scene_src,
                format!("task.key_frames[{i}]"),
                format!("\"{shown}\": not a PNG, JPEG or WebP image"),
            ));
        }
    };
    let bytes = physv2a_core::io::read_bytes(path)
        .map_err(|e| Error::invalid(scene_src, format!("task.key_frames[{i}]"), e.to_string()))?;
    Ok(format!(
        "data:{mime};base64,{}",
        base64::engine::general_purpose::STANDARD.encode(bytes)
    ))
}

fn f3(v: [f64; 3]) -> String {
    format!("[{:.4}, {:.4}, {:.4}]", v[0], v[1], v[2])
}

/// Builds the prompt for `scene` (key-frame paths relative to `scene_dir`).
pub fn build(
    scene: &Scene,
    scene_src: &str,
    scene_dir: &Path,
    a: &Analysis,
    b_max: &[f64; 6],
) -> Result<Prompt> {
    let task = &scene.file.task;
    if task.key_frames.len() > MAX_KEY_FRAMES {
        return Err(Error::invalid(
            scene_src,
            "task.key_frames",
            format!(
                "has {} images, more than the {MAX_KEY_FRAMES} sent to a VLM",
                task.key_frames.len()
            ),
        ));
    }
    let mut images = Vec::new();
    for (i, k) in task.key_frames.iter().enumerate() {
        images.push((k.clone(), data_url(&scene_dir.join(k), k, scene_src, i)?));
    }
    let system = "You label task-critical Cartesian components of a robot manipulation trajectory \
for PhysV2A's S-Mask. You answer with one JSON object and nothing else."
        .to_owned();
    let [b1, b2] = a.split.boundaries;
    let n = a.split.frames;
    let mut t = String::new();
    t.push_str(&format!(
        "## Task\nInstruction: \"{}\"\nTask id: {}\nThe object is already grasped: the gripper holds it rigidly from the first frame; do not reason about grasping.\n\n",
        task.instruction,
        task.id.as_deref().unwrap_or("unknown")
    ));
    t.push_str(&format!(
        "## Key-frame evidence\n{} image(s) attached{}.\n\n",
        images.len(),
        if images.is_empty() {
            " (none: rely on the statistics)"
        } else {
            ", in time order"
        }
    ));
    t.push_str(&format!(
        "## Phases ({n} frames, base frame of the robot, z up)\n- departure: frames [0, {b1}) — lift-off from the start support.\n- transport: frames [{b1}, {b2}) — free motion towards the target.\n- target_arrival: frames [{b2}, {n}) — final approach and placement or insertion.\n\n"
    ));
    t.push_str("## Trajectory statistics (object, base frame; m, rad)\n");
    let sci = |v: [f64; 3]| format!("[{:.2e}, {:.2e}, {:.2e}]", v[0], v[1], v[2]);
    for (name, s) in [
        ("global", &a.stats.global),
        ("departure", &a.stats.departure),
        ("transport", &a.stats.transport),
        ("target_arrival", &a.stats.target_arrival),
    ] {
        t.push_str(&format!(
            "- {name}: frames {}, duration {:.2} s, displacement {} (|d| {:.4}), range {}, variance {}, path length {:.4}, cumulative rotation {:.4}, dominant rotation axis {}, in-phase rotation variation {:.4}\n",
            s.frames,
            s.duration_s,
            f3(s.displacement_m),
            s.displacement_norm_m,
            f3(s.range_m),
            sci(s.variance_m2),
            s.path_length_m,
            s.cumulative_rotation_rad,
            s.dominant_rotation_axis,
            s.rotation_variation_rad
        ));
    }
    t.push_str(&format!(
        "\n## The mask\nFor each phase and each base-frame axis Tx Ty Tz (translations) Rx Ry Rz (rotations about the base axes), give how task-critical it is, on exactly these levels: 1.0 fixed, 0.8 strongly preserved, 0.5 moderately constrained, 0.3 relaxable, 0.1 weakly constrained. The correction budget is a = 1 − s: a later refinement may move axis k at a frame by at most b_max·(1 − s), with b_max = [{:.0} mm, {:.0} mm, {:.0} mm, {:.4} rad, {:.4} rad, {:.4} rad]. Mark critical the axes whose change would break the task, soft the ones that matter a little, relaxable the ones that do not.\n\n",
        b_max[0] * 1e3, b_max[1] * 1e3, b_max[2] * 1e3, b_max[3], b_max[4], b_max[5]
    ));
    t.push_str("## Rule hints (applied after you answer; a violation is corrected)\n- departure: at least one translation axis ≥ 0.8 (the lift direction).\n- transport: any level is allowed.\n- target_arrival: Tx, Ty and Tz ≥ 0.8 (the placement position is preserved); rotations keep your levels, so mark critical only the rotations that constrain the placement.\n\n");
    t.push_str(&format!(
        "## Output\nOne JSON object, no prose, matching this schema: {}\nConstraints: every phase (departure, transport, target_arrival) and every axis (Tx, Ty, Tz, Rx, Ry, Rz) present, no other keys, every value one of {LEVELS:?}. In `reasons`, say per cell why it is critical, soft or relaxable; in `relaxation_budget`, explain where the refinement may move the trajectory and where it may not.\n",
        reply_schema()
    ));
    Ok(Prompt {
        system,
        text: t,
        images,
    })
}

/// The `POST /chat/completions` body.
pub fn request_body(
    p: &Prompt,
    model: &str,
    temperature: f64,
    seed: Option<u64>,
    format: OutputFormat,
) -> Value {
    // Without key frames the user message is a plain string, which text-only servers accept too;
    // with them, the OpenAI content-part array (text, then one image_url part per frame).
    let content = if p.images.is_empty() {
        json!(p.text)
    } else {
        let mut parts = vec![json!({"type": "text", "text": p.text})];
        for (_, url) in &p.images {
            parts.push(json!({"type": "image_url", "image_url": {"url": url}}));
        }
        Value::Array(parts)
    };
    let mut body = json!({
        "model": model,
        "messages": [
            {"role": "system", "content": p.system},
            {"role": "user", "content": content},
        ],
        "temperature": temperature,
    });
    if let Some(s) = seed {
        body["seed"] = json!(s);
    }
    match format {
        OutputFormat::JsonSchema => {
            body["response_format"] = json!({
                "type": "json_schema",
                "json_schema": {"name": "smask", "strict": true, "schema": reply_schema()},
            });
        }
        OutputFormat::JsonObject => {
            body["response_format"] = json!({"type": "json_object"});
        }
        OutputFormat::Plain => {}
    }
    body
}
