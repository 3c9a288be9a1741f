//! [`BackgroundRecording`]: a [`Recording`] written on its own thread, so that encoding
//! and writing the files runs beside the scenario instead of inside its loop.

use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use can_protocol::CanFrame;

use crate::plot::Plot;
use crate::{
    Pose, RecordError, Recording, RecordingFiles, RecordingMeta, RunEnd, Verdict, plot_for,
};

/// Items are handed over in batches of at most this many…
const BATCH_ITEMS: usize = 256;
/// …or collected over at most about this long (checked every [`BATCH_CHECK_ITEMS`]),
/// whichever comes first: in a real-time run a batch never holds more than this of the
/// recording back from the writer; in virtual time, where 100 ms of recording take a
/// tenth of a millisecond, batches stay large and the writer is woken seldom. (Batches
/// only carry items: where the files are flushed depends on the items alone.)
const BATCH_WALL: Duration = Duration::from_millis(100);
/// How often (in items) a batch's age is looked at.
const BATCH_CHECK_ITEMS: usize = 16;
/// Batches in flight before the run waits for the writer: memory stays bounded, and a
/// slow disk slows the run instead of losing records.
const BATCHES_IN_FLIGHT: usize = 64;

enum Item {
    Frame {
        t_ns: u64,
        tx: bool,
        frame: CanFrame,
    },
    Predicted {
        t_ns: u64,
        frame: CanFrame,
    },
    Pose(Box<Pose>),
    Verdict(Verdict),
    End(RunEnd),
}

/// A [`Recording`] on a writer thread. The methods only queue (in order, never dropping:
/// when the writer falls behind they wait); errors of the writer come back from
/// [`BackgroundRecording::finish`]. Dropping it (an unwinding panic included) hands over
/// what is queued and waits for the files to be finished. The plot is collected and
/// drawn on the caller's side, while the writer finishes the MCAP. The files are the
/// same, byte for byte, as a [`Recording`] given the same calls writes.
pub struct BackgroundRecording {
    files: RecordingFiles,
    /// `None` once drawn.
    plot: Option<Plot>,
    /// The last item queued is a verdict.
    after_verdict: bool,
    batch: Vec<Item>,
    /// When the current batch got its first item.
    batch_started: Instant,
    tx: Option<SyncSender<Vec<Item>>>,
    writer: Option<JoinHandle<Result<RecordingFiles, RecordError>>>,
}

impl std::fmt::Debug for BackgroundRecording {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BackgroundRecording")
            .field("files", &self.files)
            .finish_non_exhaustive()
    }
}

impl BackgroundRecording {
    /// Creates the folder and the files (errors here, on the caller's thread) and starts
    /// the writer, which writes what a recording starts with (header, attachment,
    /// metadata, channels) while the run begins.
    ///
    /// # Errors
    /// [`RecordError::Create`] as [`Recording::create`]; [`RecordError::Thread`] if no
    /// thread can be started. A failure to write the start comes from
    /// [`BackgroundRecording::finish`].
    pub fn create(dir: &std::path::Path, meta: &RecordingMeta) -> Result<Self, RecordError> {
        Self::create_tapped(dir, meta, None)
    }

    /// [`BackgroundRecording::create`] with a live copy of every message written ([`Tap`],
    /// called on the writer's thread).
    ///
    /// # Errors
    /// As [`BackgroundRecording::create`].
    pub fn create_tapped(
        dir: &std::path::Path,
        meta: &RecordingMeta,
        tap: Option<Box<dyn crate::Tap>>,
    ) -> Result<Self, RecordError> {
        let opened = Recording::open(dir, meta)?;
        let files = opened.files.clone();
        let plot = Some(plot_for(&files, meta));
        let (tx, rx) = sync_channel(BATCHES_IN_FLIGHT);
        let start_meta = meta.clone();
        let writer = std::thread::Builder::new()
            .name(format!("record {}", meta.scenario_name))
            .spawn(move || write_all(opened.start(&start_meta, tap)?, &rx))
            .map_err(|e| RecordError::Thread {
                path: files.mcap.clone(),
                reason: e.to_string(),
            })?;
        Ok(Self {
            files,
            plot,
            after_verdict: false,
            batch: Vec::with_capacity(BATCH_ITEMS),
            batch_started: Instant::now(),
            tx: Some(tx),
            writer: Some(writer),
        })
    }

    /// Queues [`Recording::frame`].
    pub fn frame(&mut self, t_ns: u64, tx: bool, frame: &CanFrame) {
        self.push(Item::Frame {
            t_ns,
            tx,
            frame: *frame,
        });
    }

    /// Queues [`Recording::predicted`].
    pub fn predicted(&mut self, t_ns: u64, frame: &CanFrame) {
        self.push(Item::Predicted {
            t_ns,
            frame: *frame,
        });
    }

    /// Queues [`Recording::pose`].
    pub fn pose(&mut self, pose: &Pose) {
        if let Some(plot) = &mut self.plot {
            plot.pose(pose);
        }
        self.push(Item::Pose(Box::new(*pose)));
    }

    /// Queues [`Recording::verdict`]. The batch is handed over with the next frame or
    /// pose, which is what makes the writer flush the verdict: in a real-time run one
    /// frame period after it was decided; a burst of verdicts goes together.
    pub fn verdict(&mut self, v: Verdict) {
        if let Some(plot) = &mut self.plot {
            plot.verdict(&v);
        }
        self.start_batch();
        self.batch.push(Item::Verdict(v));
        self.after_verdict = true;
    }

    /// Queues [`Recording::end_run`] and hands the batch over: the end of the run.
    pub fn end_run(&mut self, end: RunEnd) {
        self.start_batch();
        self.batch.push(Item::End(end));
        self.after_verdict = false;
        self.send();
    }

    fn start_batch(&mut self) {
        if self.batch.is_empty() {
            self.batch_started = Instant::now();
        }
    }

    /// Queues a frame or pose.
    fn push(&mut self, item: Item) {
        self.start_batch();
        self.batch.push(item);
        let n = self.batch.len();
        if std::mem::take(&mut self.after_verdict)
            || n >= BATCH_ITEMS
            || (n.is_multiple_of(BATCH_CHECK_ITEMS) && self.batch_started.elapsed() >= BATCH_WALL)
        {
            self.send();
        }
    }

    fn send(&mut self) {
        if self.batch.is_empty() {
            return;
        }
        let batch = std::mem::replace(&mut self.batch, Vec::with_capacity(BATCH_ITEMS));
        if let Some(tx) = &self.tx
            && tx.send(batch).is_err()
        {
            // The writer has stopped (it panicked): finish() reports it.
            self.tx = None;
        }
    }

    fn stop(&mut self) -> Result<RecordingFiles, RecordError> {
        self.send();
        self.tx = None;
        // Drawn here while the writer finishes the MCAP.
        let plotted = self.plot.take().map_or(Ok(()), |p| p.draw());
        let Some(writer) = self.writer.take() else {
            return plotted.map(|()| self.files.clone());
        };
        let written = writer.join().unwrap_or_else(|panic| {
            let reason = panic
                .downcast_ref::<&str>()
                .map(|s| (*s).to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "the writer thread panicked".into());
            Err(RecordError::Thread {
                path: self.files.mcap.clone(),
                reason,
            })
        });
        let files = written?;
        plotted.map(|()| files)
    }

    /// Hands over what is queued, waits for the writer and finishes the files.
    ///
    /// # Errors
    /// The first error the writer met (it goes on writing after one, so the other
    /// records still land), or [`RecordError::Thread`] if it panicked; else the plot's.
    pub fn finish(mut self) -> Result<RecordingFiles, RecordError> {
        self.stop()
    }
}

impl Drop for BackgroundRecording {
    fn drop(&mut self) {
        let _ = self.stop();
    }
}

/// The writer: records every item in order, keeps the first error, finishes the files
/// when the sender is gone (finish, drop or a panic of the run).
fn write_all(mut rec: Recording, rx: &Receiver<Vec<Item>>) -> Result<RecordingFiles, RecordError> {
    let mut first = None;
    for batch in rx {
        for item in batch {
            let r = match item {
                Item::Frame { t_ns, tx, frame } => rec.frame(t_ns, tx, &frame),
                Item::Predicted { t_ns, frame } => rec.predicted(t_ns, &frame),
                Item::Pose(p) => rec.pose(&p),
                Item::Verdict(v) => rec.verdict(&v),
                Item::End(end) => rec.end_run(&end),
            };
            if let Err(e) = r {
                first.get_or_insert(e);
            }
        }
    }
    let files = rec.finish();
    match first {
        Some(e) => Err(e),
        None => files,
    }
}
