//! The panel's background planner: re-runs the gate and the refinement on a worker thread so
//! the UI never blocks. A newer request supersedes the ones still queued, and a result that is
//! older than the latest request is dropped by [`Worker::poll`].

use std::sync::Arc;
use std::sync::mpsc::{Receiver, Sender, TryRecvError, channel};

use physv2a_core::plan::{Method, Pipeline, Settings, Trace};
use physv2a_core::smask::MaskFile;

/// What a run reads that does not change between edits: the scene with its planning context,
/// and the gate's trace of the last run (a mask-only edit re-runs only what follows the gate).
pub type Workspace = Pipeline;

/// One re-run request.
#[derive(Clone, Debug)]
pub struct Job {
    /// Increases with every request.
    pub generation: u64,
    /// Settings (validated by the caller).
    pub settings: Settings,
    /// Method.
    pub method: Method,
    /// S-Mask.
    pub mask: Option<MaskFile>,
}

/// A finished run.
#[derive(Debug)]
pub struct Done {
    /// The request's generation.
    pub generation: u64,
    /// The trace, or why the run failed.
    pub result: Result<Trace, physv2a_core::Error>,
    /// Wall time (ms).
    pub millis: f64,
}

/// The worker thread and its channels.
#[derive(Debug)]
pub struct Worker {
    tx: Sender<Job>,
    rx: Receiver<Done>,
    latest: u64,
    running: bool,
}

impl Worker {
    /// Starts the thread.
    pub fn start(ws: Arc<Workspace>) -> Self {
        let (tx, jobs) = channel::<Job>();
        let (done, rx) = channel::<Done>();
        let _handle = std::thread::Builder::new()
            .name("physv2a-planner".into())
            .spawn(move || {
                while let Ok(mut job) = jobs.recv() {
                    // Supersede: only the newest queued request runs.
                    while let Ok(newer) = jobs.try_recv() {
                        job = newer;
                    }
                    let t = std::time::Instant::now();
                    let result = ws.run(&job.settings, job.method, job.mask);
                    let d = Done {
                        generation: job.generation,
                        result,
                        millis: t.elapsed().as_secs_f64() * 1e3,
                    };
                    if done.send(d).is_err() {
                        break;
                    }
                }
            });
        Self {
            tx,
            rx,
            latest: 0,
            running: false,
        }
    }

    /// Requests a run; returns its generation.
    pub fn request(&mut self, settings: Settings, method: Method, mask: Option<MaskFile>) -> u64 {
        self.latest += 1;
        self.running = true;
        let _sent = self.tx.send(Job {
            generation: self.latest,
            settings,
            method,
            mask,
        });
        self.latest
    }

    /// The newest finished run, if it is the latest request's (older ones are dropped).
    pub fn poll(&mut self) -> Option<Done> {
        let mut out = None;
        loop {
            match self.rx.try_recv() {
                Ok(d) if d.generation == self.latest => {
                    self.running = false;
                    out = Some(d);
                }
                Ok(_) => {}
                Err(TryRecvError::Empty | TryRecvError::Disconnected) => break,
            }
        }
        out
    }

    /// True while the latest request has not come back.
    pub fn busy(&self) -> bool {
        self.running
    }

    /// The latest request's generation.
    pub fn latest(&self) -> u64 {
        self.latest
    }
}
