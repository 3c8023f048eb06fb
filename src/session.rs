//! What runs behind the viewer: the simulation thread publishes frames into
//! a [`Mailbox`] (latest wins, so a slow viewer never slows the simulation)
//! and takes the viewer's [`Control`]s over a channel. Nothing here draws;
//! the viewer only reads what is published.
//!
//! A replay in the viewer is paced against the wall clock at a chosen speed,
//! but which samples reach the pipeline, in which order, is the recording's:
//! pacing, pausing and single steps change when the steps run, never what
//! they compute.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Mutex, PoisonError};
use std::time::{Duration, Instant};

use anyhow::Result;
use crossbeam_channel::{Receiver, RecvTimeoutError};

use crate::replay::{Prepared, ReplaySummary};
use crate::runtime::{Pipeline, TraceRow, TraceWriter};
use crate::sim::probability_field::ProbabilityField;
use crate::sim::{Snapshot, Totals};

/// What the viewer asks of the simulation thread.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Control {
    /// Pause or resume (replay).
    TogglePause,
    /// Pause, then run exactly one simulation step (replay).
    Step,
    /// Multiply the replay speed by this factor.
    Speed(f64),
    /// Start the replay again from its first report.
    Restart,
    /// The pan's position now is its rest position.
    ResetRest,
    /// End.
    Quit,
}

/// What the overlay shows.
#[derive(Debug, Clone, Default)]
pub struct Status {
    /// What is running ("replay FILE", "live: emulator").
    pub source: String,
    /// Simulation time (s).
    pub t: f64,
    /// The recording's length (s), for a replay.
    pub duration: Option<f64>,
    /// Replay speed (1 = real time), for a replay.
    pub speed: Option<f64>,
    /// Paused.
    pub paused: bool,
    /// Why it ended, once it has.
    pub ended: Option<String>,
    /// Median wall time of a simulation step over the last second (s).
    pub step_median_s: f64,
    /// Median end-to-end latency over the last second (s), in live play.
    pub latency_median_s: Option<f64>,
    /// Volumes per region.
    pub totals: Totals,
    /// The remote's battery (0–255), when known.
    pub battery: Option<u8>,
    /// The MotionPlus state ("active", "absent", …).
    pub motion_plus: String,
    /// Live play: whether the fusion knows the gyro bias yet (`None` where
    /// it is not reported).
    pub bias_known: Option<bool>,
}

/// What the player is told about the gyro bias (the "put it down"
/// convention: until the bias is known the remote should lie still).
pub fn bias_message(known: bool) -> &'static str {
    if known {
        "gyro bias learnt"
    } else {
        "put the remote down and hold it still for a moment: learning the gyro bias"
    }
}

/// One published frame.
#[derive(Debug, Clone)]
pub struct Frame {
    /// What to draw.
    pub snapshot: Snapshot,
    /// The probability field, when a debug layer asked for it.
    pub field: Option<ProbabilityField>,
    /// What the overlay shows.
    pub status: Status,
}

/// The latest frame, and what the viewer wants in the next one.
#[derive(Debug, Default)]
pub struct Mailbox {
    frame: Mutex<Option<Frame>>,
    /// The viewer draws a debug layer of the field: publish a copy of the field.
    pub want_field: AtomicBool,
    /// The simulation thread has ended (the viewer then closes).
    pub ended: AtomicBool,
    /// A replay waits for [`Mailbox::shown`] before its clock starts.
    pub hold_until_shown: AtomicBool,
    /// The viewer has drawn its first frame.
    pub shown: AtomicBool,
}

impl Mailbox {
    /// Replaces the frame waiting (if the viewer has not taken it, it is dropped).
    pub fn publish(&self, frame: Frame) {
        *self.frame.lock().unwrap_or_else(PoisonError::into_inner) = Some(frame);
    }

    /// The newest frame, if one came since the last call.
    pub fn take(&self) -> Option<Frame> {
        self.frame.lock().unwrap_or_else(PoisonError::into_inner).take()
    }
}

/// Median of values over the last second of wall time.
#[derive(Debug, Default)]
pub struct RollingMedian {
    values: VecDeque<(Instant, f64)>,
}

impl RollingMedian {
    /// Adds a value measured now.
    pub fn push(&mut self, v: f64) {
        let now = Instant::now();
        self.values.push_back((now, v));
        while self.values.front().is_some_and(|(t, _)| now.duration_since(*t) > Duration::from_secs(1)) {
            self.values.pop_front();
        }
    }

    /// The median (0 when empty).
    pub fn median(&self) -> f64 {
        let mut v: Vec<f64> = self.values.iter().map(|(_, x)| *x).collect();
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied().unwrap_or(0.0)
    }
}

/// Publishes at most this often: faster than any screen refreshes.
const PUBLISH_EVERY: Duration = Duration::from_millis(8);

/// Builds and publishes frames, no more often than [`PUBLISH_EVERY`].
pub struct Publisher<'a> {
    mailbox: &'a Mailbox,
    last: Option<Instant>,
    /// Step times over the last second.
    pub steps: RollingMedian,
}

impl<'a> Publisher<'a> {
    /// Publishing into `mailbox`.
    pub fn new(mailbox: &'a Mailbox) -> Self {
        Self { mailbox, last: None, steps: RollingMedian::default() }
    }

    /// Publishes the pipeline's state if it is time to (`force`: now).
    pub fn offer(&mut self, pipeline: &Pipeline, mut status: Status, force: bool) {
        if !force && self.last.is_some_and(|l| l.elapsed() < PUBLISH_EVERY) {
            return;
        }
        self.last = Some(Instant::now());
        let sim = pipeline.sim();
        status.t = sim.time();
        status.totals = sim.totals();
        status.step_median_s = self.steps.median();
        let field = if self.mailbox.want_field.load(Ordering::Relaxed) { sim.field().cloned() } else { None };
        self.mailbox.publish(Frame { snapshot: sim.snapshot(), field, status });
    }
}

/// A replay's clock: simulation seconds against wall seconds at a speed,
/// stopped while paused.
#[derive(Debug, Clone, Copy)]
struct Clock {
    wall0: Instant,
    sim0: f64,
    speed: f64,
    paused: bool,
}

impl Clock {
    fn new(speed: f64) -> Self {
        Self { wall0: Instant::now(), sim0: 0.0, speed, paused: false }
    }

    fn now(&self) -> f64 {
        if self.paused { self.sim0 } else { self.sim0 + self.wall0.elapsed().as_secs_f64() * self.speed }
    }

    /// Restarts the clock from simulation time `at`.
    fn rebase(&mut self, at: f64) {
        self.sim0 = at;
        self.wall0 = Instant::now();
    }

    /// Wall time until simulation time `t`.
    fn until(&self, t: f64) -> Duration {
        if self.paused {
            return Duration::from_millis(50);
        }
        Duration::from_secs_f64(((t - self.now()) / self.speed).clamp(0.0, 0.05))
    }
}

/// Replay speeds the viewer offers.
pub const SPEED_RANGE: (f64, f64) = (1.0 / 64.0, 64.0);

/// A replay in the viewer.
struct ReplayRun<'a> {
    prepared: &'a Prepared,
    pipeline: Pipeline,
    next: usize,
    clock: Clock,
    trace: Option<TraceWriter>,
    started: Instant,
}

impl ReplayRun<'_> {
    fn first_t(&self) -> f64 {
        self.prepared.samples.first().map_or(0.0, |s| s.t)
    }

    fn finished(&self) -> bool {
        self.next >= self.prepared.samples.len()
    }

    /// Pushes the next sample, timing the steps it runs.
    fn push_next(&mut self, publisher: &mut Publisher<'_>) {
        let s = self.prepared.samples[self.next];
        self.next += 1;
        let before = self.pipeline.sim().steps();
        let start = Instant::now();
        self.pipeline.push(&s, &mut trace_rows(&mut self.trace));
        let steps = self.pipeline.sim().steps() - before;
        if steps > 0 {
            publisher.steps.push(start.elapsed().as_secs_f64() / steps as f64);
        }
    }

    /// Exactly one simulation step (pushing samples until one runs).
    fn single_step(&mut self, publisher: &mut Publisher<'_>) {
        while !self.finished() {
            let t = self.prepared.samples[self.next].t;
            if self.pipeline.step_before(t, &mut trace_rows(&mut self.trace)) {
                break;
            }
            self.push_next(publisher);
        }
        self.clock.rebase(self.pipeline.sim().time());
    }

    fn status(&self) -> Status {
        let last = self.prepared.samples.last().map_or(0.0, |s| s.t);
        Status {
            source: format!("replay {}", self.prepared.path),
            duration: Some(last - self.first_t()),
            speed: Some(self.clock.speed),
            paused: self.clock.paused,
            ended: self.finished().then(|| "end of the recording (R: restart)".to_string()),
            motion_plus: if self.prepared.samples.iter().any(|s| s.gyro.is_some()) { "recorded" } else { "absent" }
                .into(),
            ..Status::default()
        }
    }
}

/// Rows into the trace of the first pass, if it is still open.
fn trace_rows(trace: &mut Option<TraceWriter>) -> impl FnMut(&TraceRow) + '_ {
    move |row| {
        if let Some(t) = trace.as_mut() {
            t.row(row);
        }
    }
}

/// Replays `prepared` at `speed` until [`Control::Quit`], publishing frames;
/// the window stays on the last frame at the end until restarted or closed.
/// The trace, if asked for, covers the first pass through the recording.
/// Returns the summary of what ran before the quit.
pub fn run_replay(
    prepared: &Prepared,
    speed: f64,
    trace: Option<&std::path::Path>,
    mailbox: &Mailbox,
    controls: &Receiver<Control>,
) -> Result<ReplaySummary> {
    let mut run = ReplayRun {
        prepared,
        pipeline: prepared.pipeline()?,
        next: 0,
        clock: Clock::new(speed.clamp(SPEED_RANGE.0, SPEED_RANGE.1)),
        trace: Some(TraceWriter::create(trace, 1)?),
        started: Instant::now(),
    };
    let mut publisher = Publisher::new(mailbox);
    // the replay starts when the window shows it, not while it opens
    while mailbox.hold_until_shown.load(Ordering::Relaxed) && !mailbox.shown.load(Ordering::Relaxed) {
        match next_control(controls, Duration::from_millis(5)) {
            Next::Closed | Next::Got(Control::Quit) => break,
            Next::Got(_) | Next::Nothing => publisher.offer(&run.pipeline, run.status(), true),
        }
    }
    run.clock.rebase(0.0);
    let mut trace_result = Ok(());
    loop {
        let mut changed = false;
        let wait = if run.finished() {
            Duration::from_millis(50)
        } else {
            let due = prepared.samples[run.next].t - run.first_t();
            if run.clock.now() >= due {
                run.push_next(&mut publisher);
                Duration::ZERO
            } else {
                run.clock.until(due)
            }
        };
        if run.finished() {
            if let Some(mut t) = run.trace.take() {
                // the first pass is over: its last steps, and the trace closed
                run.pipeline.finish(&mut |row| t.row(row));
                trace_result = t.finish();
                changed = true;
            }
        }
        match next_control(controls, wait) {
            Next::Closed | Next::Got(Control::Quit) => break,
            Next::Got(c) => {
                apply(&mut run, c, &mut publisher)?;
                changed = true;
            }
            Next::Nothing => {}
        }
        publisher.offer(&run.pipeline, run.status(), changed);
    }
    trace_result?;
    let wall = run.started.elapsed().as_secs_f64();
    let summary = run.pipeline.finish(&mut |_| {});
    Ok(prepared.summary(summary, wall))
}

/// What came from the viewer.
pub enum Next {
    /// A control.
    Got(Control),
    /// Nothing within the wait.
    Nothing,
    /// The viewer is gone.
    Closed,
}

/// The next control, waiting at most `wait`.
pub fn next_control(controls: &Receiver<Control>, wait: Duration) -> Next {
    let got = if wait.is_zero() {
        controls.try_recv().map_err(|e| e.is_disconnected())
    } else {
        controls.recv_timeout(wait).map_err(|e| matches!(e, RecvTimeoutError::Disconnected))
    };
    match got {
        Ok(c) => Next::Got(c),
        Err(true) => Next::Closed,
        Err(false) => Next::Nothing,
    }
}

fn apply(run: &mut ReplayRun<'_>, control: Control, publisher: &mut Publisher<'_>) -> Result<()> {
    match control {
        Control::TogglePause => {
            let now = run.clock.now();
            run.clock.paused = !run.clock.paused;
            run.clock.rebase(now);
        }
        Control::Step => {
            run.clock.paused = true;
            run.single_step(publisher);
        }
        Control::Speed(f) => {
            let now = run.clock.now();
            run.clock.speed = (run.clock.speed * f).clamp(SPEED_RANGE.0, SPEED_RANGE.1);
            run.clock.rebase(now);
        }
        Control::Restart => {
            run.pipeline = run.prepared.pipeline()?;
            run.next = 0;
            run.clock.rebase(0.0);
        }
        Control::ResetRest => run.pipeline.fusion_mut().reset_position(),
        Control::Quit => {}
    }
    Ok(())
}

/// The viewer's end of a session, handed to the simulation thread.
#[derive(Debug, Clone)]
pub struct ViewerLink {
    /// Where frames go.
    pub mailbox: std::sync::Arc<Mailbox>,
    /// Where controls come from.
    pub controls: Receiver<Control>,
}
