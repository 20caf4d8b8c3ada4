//! Background jobs of the TUI, the way gitui runs its async jobs: each job
//! runs on a thread of its own and reports back once, as an event carrying
//! its [`Outcome`]; while any runs, the status line shows it with a spinner
//! and its elapsed time, and Esc cancels it (its flag is set for the work to
//! look at, and its outcome is dropped when it arrives). Without an event
//! channel (tests that drive the app directly) a job runs at once.

use super::scores::Run;
use crate::session::SessionMeta;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::Sender;
use std::time::Instant;

/// What a finished job hands back, applied on the UI thread.
#[derive(Debug)]
pub enum Outcome {
    /// `W`: the batch config written (the status line), or why not.
    Exported(Result<String, String>),
    /// A run scored (an import, a reopened session, cached replies, a run's
    /// replies), with the status line to show (`None`: `scored …`; `Err`: in red).
    Scored {
        run: Box<Result<Run, String>>,
        line: Option<Result<String, String>>,
    },
    /// Runs rescored under new flags, by their index into the app's runs,
    /// and the status line (`Err`: in red).
    Rescored {
        runs: Vec<(usize, Run)>,
        line: Result<String, String>,
    },
    /// Nothing came of it; the status line to show, if any.
    Nothing(Option<String>),
    /// `S`: the store's directory and the pair's sessions, summaries refreshed.
    Sessions(Result<(String, Vec<SessionMeta>), String>),
}

/// A finished job: which one, and what it gave.
#[derive(Debug)]
pub struct Done {
    pub id: u64,
    pub outcome: Outcome,
}

/// The flag a job's work reads to stop early.
#[derive(Debug, Clone, Default)]
pub struct Cancel(Arc<AtomicBool>);

impl Cancel {
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }

    fn cancel(&self) {
        self.0.store(true, Ordering::Relaxed);
    }
}

struct Job {
    id: u64,
    label: String,
    started: Instant,
    cancel: Cancel,
}

/// The jobs running now.
#[derive(Default)]
pub struct Jobs {
    running: Vec<Job>,
    next: u64,
}

const SPINNER: [char; 10] = ['⠋', '⠙', '⠹', '⠸', '⠼', '⠴', '⠦', '⠧', '⠇', '⠏'];

impl Jobs {
    /// Starts `work` labelled `label` on a thread of its own; its outcome
    /// comes back through `tx` wrapped by `wrap`. Without `tx` it runs here
    /// and its outcome is returned at once.
    pub fn spawn<E: Send + 'static>(
        &mut self,
        tx: Option<&Sender<E>>,
        wrap: fn(Done) -> E,
        label: String,
        work: impl FnOnce(&Cancel) -> Outcome + Send + 'static,
    ) -> Option<Outcome> {
        let cancel = Cancel::default();
        let Some(tx) = tx.cloned() else {
            return Some(work(&cancel));
        };
        self.next += 1;
        let id = self.next;
        self.running.push(Job {
            id,
            label,
            started: Instant::now(),
            cancel: cancel.clone(),
        });
        std::thread::spawn(move || {
            let outcome = work(&cancel);
            let _ = tx.send(wrap(Done { id, outcome }));
        });
        None
    }

    /// Job `id` reported back: its outcome, unless it was cancelled.
    pub fn finish(&mut self, done: Done) -> Option<Outcome> {
        let at = self.running.iter().position(|j| j.id == done.id)?;
        self.running.remove(at);
        Some(done.outcome)
    }

    /// Cancels every running job; how many there were.
    pub fn cancel_all(&mut self) -> usize {
        for j in &self.running {
            j.cancel.cancel();
        }
        std::mem::take(&mut self.running).len()
    }

    pub fn is_empty(&self) -> bool {
        self.running.is_empty()
    }

    /// `⠹ exporting … 1.2 s · Esc cancels`, while any job runs.
    pub fn line(&self) -> Option<String> {
        let first = self.running.first()?;
        let elapsed = first.started.elapsed();
        let frame = SPINNER[(elapsed.as_millis() / 100) as usize % SPINNER.len()];
        let more = match self.running.len() {
            1 => String::new(),
            n => format!(" (+{} more)", n - 1),
        };
        Some(format!(
            "{frame} {}{more} · {:.1} s · Esc cancels",
            first.label,
            elapsed.as_secs_f64()
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::mpsc::channel;

    #[test]
    fn a_job_reports_once_and_a_cancelled_one_is_dropped() {
        let (tx, rx) = channel();
        let mut jobs = Jobs::default();
        let now = jobs.spawn(
            Some(&tx),
            |d| d,
            "one".into(),
            |_| Outcome::Exported(Ok("done".into())),
        );
        assert!(now.is_none() && !jobs.is_empty());
        assert!(jobs.line().unwrap().contains("one"));
        let done = rx.recv().unwrap();
        assert!(matches!(jobs.finish(done), Some(Outcome::Exported(Ok(_)))));
        assert!(jobs.is_empty());

        let (go, wait) = channel::<()>();
        jobs.spawn(
            Some(&tx),
            |d| d,
            "two".into(),
            move |c| {
                wait.recv().unwrap();
                Outcome::Exported(Err(format!("cancelled {}", c.is_cancelled())))
            },
        );
        assert_eq!(jobs.cancel_all(), 1);
        go.send(()).unwrap();
        let done = rx.recv().unwrap();
        assert!(matches!(&done.outcome, Outcome::Exported(Err(m)) if m == "cancelled true"));
        assert!(
            jobs.finish(done).is_none(),
            "a cancelled job's outcome is dropped"
        );
    }

    #[test]
    fn without_a_channel_a_job_runs_at_once() {
        let mut jobs = Jobs::default();
        let out = jobs.spawn::<Done>(
            None,
            |d| d,
            "x".into(),
            |_| Outcome::Exported(Ok("y".into())),
        );
        assert!(matches!(out, Some(Outcome::Exported(Ok(_)))));
        assert!(jobs.is_empty());
    }
}
