//! Background work: the bake, the baked AO texture and the error map against the exact
//! intersector run on their own threads (each uses rayon's pool inside), report their progress
//! through atomics (the baked AO counts none: its running time is shown instead) and hand
//! their result back through a channel, so the window never waits for them.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc::{self, Receiver, TryRecvError};
use std::sync::Arc;
use std::time::Instant;

/// What a job's closure sees: where to count its progress and whether it was cancelled.
#[derive(Clone)]
pub struct Progress {
    done: Arc<AtomicUsize>,
    cancel: Arc<AtomicBool>,
    ctx: egui::Context,
}

impl Progress {
    /// Sets the units done (out of the job's total) and asks the window for a repaint.
    pub fn set(&self, done: usize) {
        self.done.fetch_max(done, Ordering::Relaxed);
        self.ctx.request_repaint();
    }

    /// Adds `n` units done.
    pub fn add(&self, n: usize) {
        self.done.fetch_add(n, Ordering::Relaxed);
        self.ctx.request_repaint();
    }

    /// Whether the job was cancelled (its result will be dropped).
    pub fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }
}

/// What polling a job gives.
pub enum Poll<T> {
    /// Still running.
    Running,
    /// Finished with this value.
    Done(T),
    /// The thread ended without a value (it panicked).
    Failed,
}

/// A job on its own thread.
pub struct Job<T> {
    /// What it does, for the progress bar.
    pub what: String,
    done: Arc<AtomicUsize>,
    total: usize,
    cancel: Arc<AtomicBool>,
    rx: Receiver<T>,
    started: Instant,
    finished: Arc<AtomicBool>,
}

impl<T: Send + 'static> Job<T> {
    /// Starts `work` on a new thread; `total` units of progress make 100 % (0: the work
    /// cannot count its progress, see [`Job::counted`]).
    pub fn spawn(
        what: impl Into<String>,
        total: usize,
        ctx: &egui::Context,
        work: impl FnOnce(&Progress) -> T + Send + 'static,
    ) -> Self {
        let done = Arc::new(AtomicUsize::new(0));
        let cancel = Arc::new(AtomicBool::new(false));
        let (tx, rx) = mpsc::channel();
        let finished = Arc::new(AtomicBool::new(false));
        let finished_thread = Arc::clone(&finished);
        let progress = Progress {
            done: Arc::clone(&done),
            cancel: Arc::clone(&cancel),
            ctx: ctx.clone(),
        };
        std::thread::spawn(move || {
            let value = work(&progress);
            finished_thread.store(true, Ordering::Relaxed);
            // The viewer may have dropped the job (cancelled): nobody to tell then.
            let _ = tx.send(value);
            progress.ctx.request_repaint();
        });
        Self {
            what: what.into(),
            done,
            total,
            cancel,
            rx,
            started: Instant::now(),
            finished,
        }
    }

    /// Share done, in `[0, 1]` (0 for a job that does not count its progress).
    pub fn fraction(&self) -> f32 {
        (self.done.load(Ordering::Relaxed) as f32 / self.total.max(1) as f32).clamp(0.0, 1.0)
    }

    /// Whether the job counts its progress (else only its running time can be shown).
    pub fn counted(&self) -> bool {
        self.total > 0
    }

    /// Whether the work is still going on (its thread has not returned yet; a job whose
    /// result waits to be polled is not running).
    pub fn running(&self) -> bool {
        !self.finished.load(Ordering::Relaxed)
    }

    /// Seconds since the job started.
    pub fn elapsed_s(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }

    /// The result, if the job has finished.
    pub fn poll(&self) -> Poll<T> {
        match self.rx.try_recv() {
            Ok(v) => Poll::Done(v),
            Err(TryRecvError::Empty) => Poll::Running,
            Err(TryRecvError::Disconnected) => Poll::Failed,
        }
    }
}

impl<T> Drop for Job<T> {
    fn drop(&mut self) {
        self.cancel.store(true, Ordering::Relaxed);
    }
}
