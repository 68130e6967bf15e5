//! Recording sinks for `run`, `demo` and `replay`, and the session files.

use std::path::Path;
#[cfg(feature = "rerun")]
use std::path::PathBuf;
#[cfg(feature = "rerun")]
use std::time::Duration;

use anyhow::Result;
#[cfg(feature = "rerun")]
use anyhow::{Context as _, bail};
use clap::Args;
use serde::{Deserialize, Serialize};

#[cfg(feature = "rerun")]
use physv2a::plan::Trace;
use physv2a::plan::{Method, Settings};
#[cfg(feature = "rerun")]
use physv2a::robot::Robot;
use physv2a::scene::{Scene, SceneFile};

/// Viewer options shared by `run`, `demo` and `replay`.
#[derive(Args, Debug, Clone, Default)]
pub(crate) struct ViewerArgs {
    /// Also serve the recording to viewers (`rerun --connect rerun+http://127.0.0.1:PORT/proxy`)
    /// until Ctrl-C or --serve-secs.
    #[arg(long)]
    pub(crate) serve: bool,
    /// With --serve: stop after this many seconds.
    #[arg(long)]
    pub(crate) serve_secs: Option<u64>,
    /// With --serve: the port.
    #[arg(long, default_value_t = 9876)]
    pub(crate) serve_port: u16,
    /// Stream to a running viewer at this URL (checked before streaming).
    #[arg(long)]
    pub(crate) connect: Option<String>,
    /// Start `rerun` (if on PATH) and stream to it.
    #[arg(long)]
    pub(crate) spawn: bool,
}

/// A saved session: everything needed to replay a run bit for bit.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct Session {
    /// Session schema version.
    pub(crate) schema_version: u32,
    /// Program version that wrote it.
    pub(crate) program_version: String,
    /// The scene, embedded.
    pub(crate) scene: SceneFile,
    /// Scene id.
    pub(crate) scene_id: String,
    /// Settings.
    pub(crate) settings: Settings,
    /// Seed (also in the settings).
    pub(crate) seed: u64,
    /// Method.
    pub(crate) method: Method,
    /// Stage timings of the original run (ms). A replay records these, not its own, so that its
    /// `.rrd` equals the original under `rerun rrd compare`; it prints its own.
    #[serde(default)]
    pub(crate) timings_ms: std::collections::BTreeMap<String, f64>,
}

impl Session {
    pub(crate) fn new(
        scene: &Scene,
        settings: &Settings,
        method: Method,
        timings_ms: std::collections::BTreeMap<String, f64>,
    ) -> Self {
        Self {
            schema_version: 1,
            program_version: env!("CARGO_PKG_VERSION").into(),
            scene: scene.file.clone(),
            scene_id: scene.id.clone(),
            settings: settings.clone(),
            seed: settings.seed,
            method,
            timings_ms,
        }
    }

    /// The recording id: derived from the session's content (timings excluded).
    #[cfg_attr(not(feature = "rerun"), allow(dead_code))]
    pub(crate) fn recording_id(&self) -> String {
        let mut s = self.clone();
        s.timings_ms.clear();
        let text = serde_json::to_string(&s).unwrap_or_default();
        physv2a::io::stable_id(&text)
    }
}

#[cfg(feature = "rerun")]
fn robot_spec(trace: &Trace) -> Option<physv2a::robot::RobotSpec> {
    Robot::resolve(&trace.robot.origin).ok()
}

#[cfg(feature = "rerun")]
/// Writes `path` (atomically) and feeds any live viewer requested.
pub(crate) fn emit(
    trace: &Trace,
    path: Option<&Path>,
    recording_id: &str,
    v: &ViewerArgs,
) -> Result<()> {
    let spec = robot_spec(trace);
    if let Some(p) = path {
        let t = std::time::Instant::now();
        physv2a::record::save_rrd(trace, spec.as_ref(), p, recording_id)?;
        let size = std::fs::metadata(p).map(|m| m.len()).unwrap_or(0);
        eprintln!(
            "recorded {} ({:.1} kB) in {:.0} ms",
            p.display(),
            size as f64 / 1024.0,
            t.elapsed().as_secs_f64() * 1e3
        );
    }
    if let Some(url) = &v.connect {
        check_viewer(url)?;
        let rec = physv2a::record::builder(trace, recording_id).connect_grpc_opts(url.clone())?;
        rec.set_log_time_enabled(false);
        physv2a::record::record(&rec, trace, spec.as_ref())?;
        rec.flush_with_timeout(Duration::from_secs(5))
            .context("streaming to the viewer")?;
        eprintln!("streamed to {url}");
    }
    if v.spawn {
        if which("rerun").is_none() {
            eprintln!(
                "warning: --spawn: no `rerun` on PATH (install the viewer: pip install rerun-sdk==0.36.3); the file is written regardless"
            );
        } else {
            let rec = physv2a::record::builder(trace, recording_id).spawn()?;
            rec.set_log_time_enabled(false);
            physv2a::record::record(&rec, trace, spec.as_ref())?;
            rec.flush_with_timeout(Duration::from_secs(5))
                .context("streaming to the spawned viewer")?;
            eprintln!("streamed to the spawned viewer");
        }
    }
    if v.serve {
        let sink = rerun::grpc_server::GrpcServerSink::new(
            "127.0.0.1",
            v.serve_port,
            rerun::ServerOptions::default(),
        )?;
        let rec = physv2a::record::builder(trace, recording_id).set_sinks((sink,))?;
        rec.set_log_time_enabled(false);
        physv2a::record::record(&rec, trace, spec.as_ref())?;
        let _ignored = rec.flush_with_timeout(Duration::from_secs(2));
        eprintln!(
            "serving on rerun+http://127.0.0.1:{}/proxy — open it with `rerun --connect rerun+http://127.0.0.1:{}/proxy`; {}",
            v.serve_port,
            v.serve_port,
            v.serve_secs
                .map_or("Ctrl-C to stop".to_owned(), |s| format!(
                    "stopping after {s} s"
                ))
        );
        match v.serve_secs {
            Some(s) => std::thread::sleep(Duration::from_secs(s)),
            None => loop {
                std::thread::sleep(Duration::from_secs(3600));
            },
        }
        drop(rec);
    }
    Ok(())
}

#[cfg(feature = "rerun")]
fn which(exe: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join(exe))
        .find(|p| p.is_file())
}

#[cfg(feature = "rerun")]
/// A viewer answers when its gRPC port accepts a TCP connection within a second.
fn check_viewer(url: &str) -> Result<()> {
    let rest = url.split("://").nth(1).unwrap_or(url);
    let hostport = rest.split('/').next().unwrap_or(rest);
    let addrs: Vec<std::net::SocketAddr> = std::net::ToSocketAddrs::to_socket_addrs(hostport)
        .map_err(|e| {
            super::bad(format!(
                "--connect: \"{url}\": cannot resolve {hostport}: {e}"
            ))
        })?
        .collect();
    for a in &addrs {
        if std::net::TcpStream::connect_timeout(a, Duration::from_secs(1)).is_ok() {
            return Ok(());
        }
    }
    bail!(
        "--connect: no viewer answers at {url} (start one with `rerun --serve-grpc`, or use --serve); nothing was streamed"
    )
}

/// Writes the session file atomically.
pub(crate) fn save_session(path: &Path, s: &Session) -> Result<()> {
    physv2a::io::write_atomic(path, serde_json::to_string_pretty(s)?.as_bytes())?;
    Ok(())
}

/// Loads a session file.
pub(crate) fn load_session(path: &Path) -> Result<Session> {
    let src = path.display().to_string();
    let text = physv2a::io::read_text(path)?;
    let de = &mut serde_json::Deserializer::from_str(&text);
    let s: Session = serde_path_to_error::deserialize(de).map_err(|e| {
        let p = e.path().to_string();
        super::bad(format!("{src}: {p}: {}", e.into_inner()))
    })?;
    s.settings.validate(&src)?;
    Ok(s)
}
