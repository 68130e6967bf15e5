//! The panel's live Rerun link: one recording stream served over gRPC, to which each re-run is
//! logged through the existing recorder as a new step on the `rerun` timeline, so a stock viewer
//! (`rerun --connect …`) follows the panel.

use std::path::PathBuf;

use physv2a_core::plan::Trace;
use physv2a_core::robot::RobotView;

/// A served recording stream.
#[derive(Debug)]
pub struct LiveLink {
    rec: Option<physv2a_record::rerun::RecordingStream>,
    port: u16,
    recording_id: String,
}

impl LiveLink {
    /// A link that serves on `127.0.0.1:port` once the first trace arrives.
    pub fn new(port: u16, recording_id: String) -> Self {
        Self {
            rec: None,
            port,
            recording_id,
        }
    }

    /// The URL a viewer connects to.
    pub fn url(&self) -> String {
        format!("rerun+http://127.0.0.1:{}/proxy", self.port)
    }

    /// The command that opens a viewer on the link.
    pub fn command(&self) -> String {
        format!("rerun --connect {}", self.url())
    }

    /// Logs `trace` as re-run `step` (starting the server with the first one).
    pub fn log(
        &mut self,
        trace: &Trace,
        robot: RobotView<'_>,
        step: i64,
    ) -> physv2a_record::Result<()> {
        let err = |e: &dyn std::fmt::Display| physv2a_record::Error::Rerun {
            message: format!("live link: {e}"),
        };
        if self.rec.is_none() {
            // The server binds on its own thread and only reports "shut down" when the port is
            // taken: check it here to say so.
            if let Err(e) = std::net::TcpListener::bind(("127.0.0.1", self.port)) {
                return Err(err(&format!(
                    "port {} is not available ({e}; another panel or viewer?): start the panel with --serve-port N, or 0 to serve nothing",
                    self.port
                )));
            }
            let sink = physv2a_record::rerun::grpc_server::GrpcServerSink::new(
                "127.0.0.1",
                self.port,
                physv2a_record::rerun::ServerOptions::default(),
            )
            .map_err(|e| err(&e))?;
            let rec = physv2a_record::builder(trace, &self.recording_id)
                .set_sinks((sink,))
                .map_err(|e| err(&e))?;
            rec.set_log_time_enabled(false);
            self.rec = Some(rec);
        }
        let Some(rec) = &self.rec else {
            return Ok(());
        };
        physv2a_record::record_step(rec, trace, Some(robot), step)?;
        rec.flush_with_timeout(std::time::Duration::from_millis(500))
            .map_err(|e| err(&e))
    }

    /// Starts `rerun --connect` when `rerun` is on PATH; otherwise says what to run.
    pub fn open_viewer(&self) -> String {
        let found = std::env::var_os("PATH").and_then(|p| {
            std::env::split_paths(&p)
                .map(|d| d.join("rerun"))
                .find(|p: &PathBuf| p.is_file())
        });
        match found {
            Some(exe) => match std::process::Command::new(exe)
                .args(["--connect", &self.url()])
                .spawn()
            {
                Ok(_) => format!("started `{}`", self.command()),
                Err(e) => format!("could not start rerun ({e}); run `{}`", self.command()),
            },
            None => format!("no `rerun` on PATH: run `{}`", self.command()),
        }
    }
}
