//! Recording sinks for `run`, `demo` and `replay`, and the session files.

use std::path::Path;
use std::path::PathBuf;
use std::time::Duration;

use anyhow::Result;
use anyhow::{Context as _, bail};
use clap::Args;

use physv2a_core::plan::Trace;
use physv2a_core::robot::RobotView;
use physv2a_core::session::Session;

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

/// Writes `path` (atomically) and feeds any live viewer requested; `robot` is the one the trace
/// was planned with.
pub(crate) fn emit(
    trace: &Trace,
    robot: RobotView<'_>,
    path: Option<&Path>,
    recording_id: &str,
    v: &ViewerArgs,
) -> Result<()> {
    let spec = Some(robot);
    for w in robot.visual.iter().flat_map(|v| &v.warnings) {
        eprintln!("warning: {w}");
    }
    if let Some(p) = path {
        let t = std::time::Instant::now();
        physv2a_record::save_rrd(trace, spec, p, recording_id)?;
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
        let rec = physv2a_record::builder(trace, recording_id).connect_grpc_opts(url.clone())?;
        rec.set_log_time_enabled(false);
        physv2a_record::record(&rec, trace, spec)?;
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
            let rec = physv2a_record::builder(trace, recording_id).spawn()?;
            rec.set_log_time_enabled(false);
            physv2a_record::record(&rec, trace, spec)?;
            rec.flush_with_timeout(Duration::from_secs(5))
                .context("streaming to the spawned viewer")?;
            eprintln!("streamed to the spawned viewer");
        }
    }
    if v.serve {
        let sink = physv2a_record::rerun::grpc_server::GrpcServerSink::new(
            "127.0.0.1",
            v.serve_port,
            physv2a_record::rerun::ServerOptions::default(),
        )?;
        let rec = physv2a_record::builder(trace, recording_id).set_sinks((sink,))?;
        rec.set_log_time_enabled(false);
        physv2a_record::record(&rec, trace, spec)?;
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

fn which(exe: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join(exe))
        .find(|p| p.is_file())
}

/// A viewer answers when its gRPC port accepts a TCP connection within a second.
fn check_viewer(url: &str) -> Result<()> {
    let rest = url.split("://").nth(1).unwrap_or(url);
    let hostport = rest.split('/').next().unwrap_or(rest);
    let addrs: Vec<std::net::SocketAddr> = std::net::ToSocketAddrs::to_socket_addrs(hostport)
        .map_err(|e| {
            super::common::bad(format!(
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

/// Loads a session file, printing what differs from this build.
pub(crate) fn load_session(path: &Path) -> Result<Session> {
    let (s, warnings) = Session::load(path)?;
    for w in warnings {
        eprintln!("warning: {w}");
    }
    let rrd = physv2a_core::session::rrd_path(path);
    if rrd.exists()
        && let Some(w) = s.verify_rrd(&rrd)
    {
        eprintln!("warning: {w}");
    }
    Ok(s)
}

/// Writes the session and (with the `rerun` feature) its recording as a locked pair.
pub(crate) fn save_session_pair(
    path: &Path,
    session: &mut Session,
    trace_for_rrd: Option<(&physv2a_core::plan::Trace, RobotView<'_>)>,
) -> Result<()> {
    if let Some((trace, robot)) = trace_for_rrd {
        let rid = session.recording_id();
        let spec = Some(robot);
        let rrd = physv2a_core::session::rrd_path(path);
        let t = std::time::Instant::now();
        session.save_pair(path, Some(&rrd), |p| {
            physv2a_record::save_rrd(trace, spec, p, &rid)
        })?;
        let size = std::fs::metadata(&rrd).map(|m| m.len()).unwrap_or(0);
        eprintln!(
            "recorded {} ({:.1} kB) in {:.0} ms",
            rrd.display(),
            size as f64 / 1024.0,
            t.elapsed().as_secs_f64() * 1e3
        );
        return Ok(());
    }
    let _ = trace_for_rrd;
    session.save_pair::<physv2a_core::Error>(path, None, |_| Ok(()))?;
    Ok(())
}
