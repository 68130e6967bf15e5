//! `physv2a smask suggest|validate|agree`.

use std::path::{Path, PathBuf};

use anyhow::Result;
use clap::{Subcommand, ValueEnum};

use super::common::{bad, load_settings};
use physv2a_core::scene::Scene;
use physv2a_core::smask::{self, AXES, MaskFile, Phase, PhaseMask};

#[derive(Clone, Copy, Debug, ValueEnum)]
pub(crate) enum ProviderArg {
    Heuristic,
    Vlm,
    Labels,
}

#[derive(Subcommand, Debug)]
pub(crate) enum SmaskCmd {
    /// Propose, project and validate a mask for a scene; writes the mask file.
    Suggest {
        /// Scene file.
        scene: PathBuf,
        /// Who proposes the mask (default: the `smask.provider` setting, `heuristic`).
        #[arg(long, value_enum)]
        provider: Option<ProviderArg>,
        /// With --provider labels: the label file.
        #[arg(long)]
        labels: Option<PathBuf>,
        /// Settings file (the `smask.vlm.*` keys, `refinement.b_max`).
        #[arg(long)]
        settings: Option<PathBuf>,
        /// Run number, telling repeated provider runs apart (default 0; a label file keeps its
        /// own unless this is given).
        #[arg(long)]
        run: Option<u64>,
        /// Output mask file.
        #[arg(long)]
        out: PathBuf,
    },
    /// Print the VLM prompt, or with --json the exact request body (send it with curl).
    Prompt {
        /// Scene file.
        scene: PathBuf,
        /// Settings file.
        #[arg(long)]
        settings: Option<PathBuf>,
        /// Print the request body.
        #[arg(long)]
        json: bool,
    },
    /// Check a mask file: project its values onto the levels (with a warning) and apply the
    /// phase rules; a value outside [0, 1] exits 2.
    Validate {
        /// Mask file.
        file: PathBuf,
        /// The scene, for the rules that read its motion (without it the departure rule raises
        /// Tz).
        #[arg(long)]
        scene: Option<PathBuf>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Agreement and stability of mask files, grouped by scene and by provider/annotator.
    Agree {
        /// Mask files.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
}

/// The mask as a readable 3 × 6 table.
pub(crate) fn table(m: &PhaseMask) -> String {
    let mut s = format!("{:<15}", "");
    for a in AXES {
        s.push_str(&format!("{a:>6}"));
    }
    s.push('\n');
    for (p, row) in Phase::ALL.iter().zip(m.to_rows()) {
        s.push_str(&format!("{:<15}", p.as_str()));
        for v in row {
            s.push_str(&format!("{v:>6.1}"));
        }
        s.push('\n');
    }
    s
}

fn print_provenance(f: &MaskFile) {
    if let Some(p) = &f.proposed {
        println!("proposed:\n{}", table(p));
    }
    if let Some(p) = &f.projected {
        println!("projected:\n{}", table(p));
    }
    println!("validated:\n{}", table(&f.phases));
    if f.rules_fired.is_empty() {
        println!("rules fired: none");
    }
    for r in &f.rules_fired {
        println!(
            "rule {}: {}.{} {} -> {}",
            r.rule, r.phase, r.axis, r.from, r.to
        );
    }
}

fn load_scene(p: &Path) -> Result<Scene> {
    Ok(Scene::load(p)?)
}

pub(crate) fn run(cmd: SmaskCmd) -> Result<()> {
    match cmd {
        SmaskCmd::Suggest {
            scene,
            provider,
            labels,
            settings,
            run,
            out,
        } => {
            let sc = load_scene(&scene)?;
            let settings = load_settings(settings.as_deref())?;
            let provider = provider.unwrap_or(match settings.smask.provider {
                physv2a_core::plan::settings::ProviderChoice::Heuristic => ProviderArg::Heuristic,
                physv2a_core::plan::settings::ProviderChoice::Vlm => ProviderArg::Vlm,
            });
            let f = match (provider, labels) {
                (ProviderArg::Heuristic, None) => smask::suggest_heuristic(&sc)?,
                (ProviderArg::Vlm, None) => physv2a_vlm::suggest_vlm(
                    &sc,
                    &scene.display().to_string(),
                    scene.parent().unwrap_or(Path::new(".")),
                    &settings,
                    run.unwrap_or(0),
                )?,
                (ProviderArg::Labels, Some(l)) => {
                    let src = l.display().to_string();
                    smask::from_labels(&sc, &MaskFile::load(&l)?, &src)?
                }
                (ProviderArg::Labels, None) => {
                    return Err(bad("--provider labels needs --labels FILE"));
                }
                (_, Some(_)) => {
                    return Err(bad("--labels is for --provider labels"));
                }
            };
            let mut f = f;
            if let Some(r) = run {
                f.run = r;
            }
            physv2a_core::io::write_atomic(&out, serde_json::to_string_pretty(&f)?.as_bytes())?;
            print_provenance(&f);
            println!("wrote {}", out.display());
            Ok(())
        }
        SmaskCmd::Prompt {
            scene,
            settings,
            json,
        } => {
            let sc = load_scene(&scene)?;
            let settings = load_settings(settings.as_deref())?;
            let a = smask::analyse(&sc);
            let p = physv2a_vlm::prompt::build(
                &sc,
                &scene.display().to_string(),
                scene.parent().unwrap_or(Path::new(".")),
                &a,
                &settings.refinement.b_max,
            )?;
            if json {
                let vs = &settings.smask.vlm;
                let body = physv2a_vlm::prompt::request_body(
                    &p,
                    &vs.model,
                    vs.temperature,
                    vs.seed,
                    physv2a_vlm::prompt::OutputFormat::JsonSchema,
                );
                println!("{}", serde_json::to_string_pretty(&body)?);
            } else {
                println!("[system]\n{}\n\n[user]\n{}", p.system, p.text);
                for (path, url) in &p.images {
                    println!("[image] {path} ({} bytes as a data URL)", url.len());
                }
            }
            Ok(())
        }
        SmaskCmd::Validate { file, scene, json } => {
            let src = file.display().to_string();
            let f = MaskFile::load(&file)?;
            let sc = scene.as_deref().map(load_scene).transpose()?;
            let (checked, projections) = smask::validate_labels(sc.as_ref(), &f, &src)?;
            for p in &projections {
                eprintln!(
                    "warning: {src}: phases.{}.{}: {} is not a level; projected to {}",
                    p.phase, p.axis, p.from, p.to
                );
            }
            if json {
                println!(
                    "{}",
                    serde_json::to_string(&serde_json::json!({
                        "file": src,
                        "valid_as_written": projections.is_empty() && checked.rules_fired.is_empty(),
                        "projections": projections,
                        "rules_fired": checked.rules_fired,
                        "phases": checked.phases,
                    }))?
                );
            } else {
                print_provenance(&checked);
            }
            Ok(())
        }
        SmaskCmd::Agree { files, json } => {
            let masks: Vec<MaskFile> = files
                .iter()
                .map(|p| MaskFile::load(p))
                .collect::<Result<_, _>>()?;
            let report = smask::agree::agree(&masks).map_err(bad)?;
            if json {
                println!("{}", serde_json::to_string(&report)?);
            } else {
                println!("{}", serde_json::to_string_pretty(&report)?);
            }
            Ok(())
        }
    }
}
