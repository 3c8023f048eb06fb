//! A replay paced against the wall clock at a chosen speed. Which samples
//! reach the pipeline, in which order, is the recording's: pacing, pausing
//! and single steps change when the steps run, never what they compute.

use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use crossbeam_channel::Receiver;

use super::link::{Control, Mailbox, Next, Publisher, Setup, Status, next_control};
use crate::pipeline::{Pipeline, TraceRow, TraceWriter};
use crate::replay::{Prepared, ReplayError, ReplaySummary};
use crate::scene::SceneFile;
use crate::sim::SceneError;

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
    /// The scene it runs with: the recording's, or the one the panel chose.
    scene: SceneFile,
    /// The latest scene change, said to the user.
    note: Option<String>,
    pipeline: Pipeline,
    next: usize,
    clock: Clock,
    trace: Option<TraceWriter>,
    started: Instant,
}

impl ReplayRun<'_> {
    /// A fresh pipeline of `scene` at the recording's start, its steps timed.
    fn pipeline(&self) -> Result<Pipeline, SceneError> {
        let mut pipeline = Pipeline::for_scene(&self.scene, self.prepared.seed, self.prepared.bias)?;
        pipeline.set_profiling();
        Ok(pipeline)
    }

    /// From the start again, the rice refilled.
    fn restart(&mut self) -> Result<(), SceneError> {
        self.pipeline = self.pipeline()?;
        self.next = 0;
        self.clock.rebase(0.0);
        Ok(())
    }

    /// Restarts with `setup`: a replay is only the play it recorded in its
    /// own scene, so another scene starts it again from its first report.
    /// The trace, if still open, ends with the first scene.
    fn rebuild(&mut self, setup: &Setup) -> Result<(), ReplayError> {
        let scene = match setup.apply(&self.prepared.scene.sim) {
            Ok(s) => s,
            Err(e) => {
                self.note = Some(format!("that scene cannot be built ({e})"));
                return Ok(());
            }
        };
        self.scene.sim = scene;
        self.restart()?;
        if let Some(t) = self.trace.take() {
            t.finish()?;
        }
        self.note =
            Some("new scene: the replay restarted from 0 s (a replay is the play only in its own scene)".into());
        Ok(())
    }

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
        publisher.timed(&self.pipeline, steps, start.elapsed().as_secs_f64());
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
            note: self.note.clone(),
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
) -> Result<ReplaySummary, ReplayError> {
    let mut run = ReplayRun {
        prepared,
        scene: prepared.scene.clone(),
        note: None,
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
    Ok(prepared.summary(summary, run.pipeline.take_profile(), wall))
}

/// What a control does to a replay.
fn apply(run: &mut ReplayRun<'_>, control: Control, publisher: &mut Publisher<'_>) -> Result<(), ReplayError> {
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
        Control::SetSpeed(x) => {
            let now = run.clock.now();
            run.clock.speed = x.clamp(SPEED_RANGE.0, SPEED_RANGE.1);
            run.clock.rebase(now);
        }
        Control::Restart | Control::Refill => run.restart()?,
        Control::Rebuild(setup) => run.rebuild(&setup)?,
        Control::ResetRest => run.pipeline.fusion_mut().reset_position(),
        // recording is live play's
        Control::Record(_) | Control::Quit => {}
    }
    Ok(())
}
