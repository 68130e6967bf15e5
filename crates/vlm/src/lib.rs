//! The S-Mask from any OpenAI-compatible vision-language model (Section IV.E): the structured
//! [`prompt`], the HTTP [`client`], and [`VlmProvider`], an implementation of the core's
//! [`MaskProvider`]. Projection and the phase rules are the core's ([`smask::suggest`]), the same
//! for every provider.

pub mod client;
pub mod prompt;

pub use client::{call, parse_reply, public_endpoint};

use physv2a_core::scene::Scene;
use physv2a_core::smask::{
    self, Analysis, MaskFile, MaskProvider, Proposal, Provider, VlmSettings,
};
use physv2a_core::{Result, plan};

/// Any OpenAI-compatible VLM ([`client`]), with the structured [`prompt`].
#[derive(Clone, Debug)]
pub struct VlmProvider<'a> {
    /// Endpoint, model, key variable, timeouts.
    pub settings: &'a VlmSettings,
    /// `b^max`, stated in the prompt.
    pub b_max: [f64; 6],
    /// The scene's path (errors about key frames name it).
    pub scene_src: &'a str,
    /// Key-frame paths are relative to this folder.
    pub scene_dir: &'a std::path::Path,
    /// Run number.
    pub run: u64,
}

impl MaskProvider for VlmProvider<'_> {
    fn source(&self) -> String {
        client::public_endpoint(&self.settings.base_url)
    }

    fn propose(&self, scene: &Scene, a: &Analysis) -> Result<Proposal> {
        let p = prompt::build(scene, self.scene_src, self.scene_dir, a, &self.b_max)?;
        let reply = client::call(self.settings, &p)?;
        let endpoint = self.source();
        let parsed = client::parse_reply(&reply.content, &endpoint)?;
        Ok(Proposal {
            notes: parsed.notes,
            run: self.run,
            model: Some(self.settings.model.clone()),
            endpoint: Some(endpoint),
            prompt_sha256: Some(prompt_sha256(&p)),
            raw_reply: Some(reply.content),
            ..Proposal::new(Provider::Vlm, parsed.mask)
        })
    }
}

/// SHA-256 of a prompt (system text, user text, key-frame data URLs).
pub fn prompt_sha256(p: &prompt::Prompt) -> String {
    let urls: Vec<&str> = p.images.iter().map(|(_, u)| u.as_str()).collect();
    physv2a_core::io::sha256_hex(
        serde_json::to_string(&(&p.system, &p.text, urls))
            .unwrap_or_default()
            .as_bytes(),
    )
}

/// The VLM provider's validated mask for `scene` (key frames relative to `scene_dir`), with its
/// provenance: model, endpoint (without credentials), prompt hash, the raw reply, the reasons
/// as notes, and `run`.
pub fn suggest_vlm(
    scene: &Scene,
    scene_src: &str,
    scene_dir: &std::path::Path,
    settings: &plan::Settings,
    run: u64,
) -> Result<MaskFile> {
    let p = VlmProvider {
        settings: &settings.smask.vlm,
        b_max: settings.refinement.b_max,
        scene_src,
        scene_dir,
        run,
    };
    smask::suggest(&p, scene)
}
