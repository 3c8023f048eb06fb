//! The simulation thread's link to a viewer: frames published into a
//! [`Mailbox`] (latest wins, so a slow viewer never slows the simulation)
//! and the viewer's [`Control`]s over a channel. Nothing here draws.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Mutex, PoisonError};
use std::time::{Duration, Instant};

use crossbeam_channel::{Receiver, RecvTimeoutError};

use crate::pipeline::Pipeline;
use crate::sim::probability_field::ProbabilityField;
use crate::sim::{Model, PanShape, PanSpec, Scene, SceneError, Snapshot, Totals};
use crate::stats::RollingMedian;

/// What the viewer asks of the simulation thread.
#[derive(Debug, Clone, PartialEq)]
pub enum Control {
    /// Pause or resume (replay).
    TogglePause,
    /// Pause, then run exactly one simulation step (replay).
    Step,
    /// Multiply the replay speed by this factor.
    Speed(f64),
    /// Set the replay speed (1 = real time; slow motion below).
    SetSpeed(f64),
    /// Start the replay again from its first report.
    Restart,
    /// The pan's position now is its rest position.
    ResetRest,
    /// A fresh simulator, the pan full again (live play; a replay restarts).
    Refill,
    /// A fresh simulator of this set-up: in live play at once, the steps'
    /// clock going on; a replay restarts from its start with it.
    Rebuild(Setup),
    /// Live play: record into this file from now on, or stop (`None`).
    Record(Option<PathBuf>),
    /// End.
    Quit,
}

/// What the simulator was built with, as the panel shows it.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Setup {
    /// The pan.
    pub pan: PanShape,
    /// Heightfield cells along a side (the grid is n²).
    pub grid: usize,
    /// The model moving the rice in the pan.
    pub model: Model,
    /// Angle of repose (degrees).
    pub repose_deg: f64,
    /// The step (s).
    pub dt: f64,
}

impl Setup {
    /// A scene's set-up.
    pub fn of(scene: &Scene) -> Self {
        Self {
            pan: scene.pan.shape,
            grid: scene.heightfield_cells,
            model: scene.model,
            repose_deg: scene.params.repose_deg,
            dt: scene.dt,
        }
    }

    /// `base` with this set-up: its pan kept if of this shape (else that
    /// shape's defaults), the field `grid + 2` layers high on a new grid,
    /// the bed's friction at most the angle of repose; validated.
    pub fn apply(&self, base: &Scene) -> Result<Scene, SceneError> {
        let mut scene = base.clone();
        if scene.pan.shape != self.pan {
            scene.pan = PanSpec { shape: self.pan, sides: base.pan.sides, ..PanSpec::default() };
        }
        if scene.heightfield_cells != self.grid {
            scene.heightfield_cells = self.grid;
            scene.field_layers = self.grid + 2;
        }
        scene.model = self.model;
        scene.params.repose_deg = self.repose_deg;
        scene.params.bed_friction_deg = base.params.bed_friction_deg.map(|d| d.min(self.repose_deg));
        scene.dt = self.dt;
        scene.validate()?;
        Ok(scene)
    }
}

/// What the overlay shows.
#[derive(Debug, Clone, Default)]
pub struct Status {
    /// The simulator's set-up.
    pub setup: Setup,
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
    /// The real-time budget of a step: its simulated time, `dt` (s).
    pub step_budget_s: f64,
    /// Steps so far that took longer than their budget.
    pub steps_behind: u64,
    /// Median end-to-end latency over the last second (s), in live play.
    pub latency_median_s: Option<f64>,
    /// Volumes per region.
    pub totals: Totals,
    /// The remote's battery (0–255), when known.
    pub battery: Option<u8>,
    /// The MotionPlus state ("active", "absent", …).
    pub motion_plus: String,
    /// The remote's latest warning, in live play.
    pub warning: Option<String>,
    /// Live play: whether the fusion knows the gyro bias yet (`None` where
    /// it is not reported).
    pub bias_known: Option<bool>,
    /// Live play: the remote's model ("Wii Remote Plus").
    pub remote_model: Option<String>,
    /// Live play: its product, and whether it is emulated ("RVL-CNT-01-TR, emulated").
    pub remote_detail: Option<String>,
    /// Live play: whether the remote is connected (false while it is waited for).
    pub connected: Option<bool>,
    /// Live play: the recording being written.
    pub recording: Option<String>,
    /// The latest change of scene, said to the user.
    pub note: Option<String>,
    /// Live play: what became of the latest recording.
    pub recording_note: Option<String>,
    /// The fused pitch and roll (rad), once known.
    pub tilt: Option<(f64, f64)>,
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

/// Publishes at most this often: faster than any screen refreshes.
const PUBLISH_EVERY: Duration = Duration::from_millis(8);

/// Builds and publishes frames, no more often than [`PUBLISH_EVERY`].
pub struct Publisher<'a> {
    mailbox: &'a Mailbox,
    last: Option<Instant>,
    /// Step times over the last second.
    steps: RollingMedian,
    /// Steps that took longer than `dt`.
    behind: u64,
}

impl<'a> Publisher<'a> {
    /// Publishing into `mailbox`.
    pub fn new(mailbox: &'a Mailbox) -> Self {
        Self { mailbox, last: None, steps: RollingMedian::default(), behind: 0 }
    }

    /// `steps` steps of `pipeline` just took `wall` seconds together.
    pub fn timed(&mut self, pipeline: &Pipeline, steps: u64, wall: f64) {
        if steps > 0 {
            let each = wall / steps as f64;
            self.steps.push(each);
            if each > pipeline.sim().scene().dt {
                self.behind += steps;
            }
        }
    }

    /// Publishes the pipeline's state if it is time to (`force`: now).
    pub fn offer(&mut self, pipeline: &Pipeline, mut status: Status, force: bool) {
        if !force && self.last.is_some_and(|l| l.elapsed() < PUBLISH_EVERY) {
            return;
        }
        self.last = Some(Instant::now());
        let sim = pipeline.sim();
        status.t = pipeline.time();
        status.tilt = pipeline.tilt();
        status.totals = sim.totals();
        status.step_median_s = self.steps.median();
        status.step_budget_s = sim.scene().dt;
        status.steps_behind = self.behind;
        status.setup = Setup::of(sim.scene());
        let field = if self.mailbox.want_field.load(Ordering::Relaxed) { sim.field().cloned() } else { None };
        self.mailbox.publish(Frame { snapshot: sim.snapshot(), field, status });
    }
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

/// The viewer's end of a session, handed to the simulation thread.
#[derive(Debug, Clone)]
pub struct ViewerLink {
    /// Where frames go.
    pub mailbox: std::sync::Arc<Mailbox>,
    /// Where controls come from.
    pub controls: Receiver<Control>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_set_up_applied_keeps_what_it_can_of_the_scene_and_is_validated() {
        let mut base = Scene::default();
        base.pan.polygon = Some(vec![[-0.1, -0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, 0.1]]);
        let setup = Setup { pan: PanShape::Wok, grid: 41, model: Model::Thesis, repose_deg: 20.0, dt: 1.0 / 300.0 };
        let wok = setup.apply(&base).unwrap();
        assert_eq!(
            (wok.pan.shape, wok.pan.polygon.clone()),
            (PanShape::Wok, None),
            "a flat pan's polygon is not a wok's"
        );
        assert_eq!((wok.heightfield_cells, wok.field_layers), (41, 43));
        // the wok's own bed friction (21°), at most the angle of repose
        assert_eq!((wok.params.repose_deg, wok.bed_friction_deg()), (20.0, 20.0));
        let mut oiled = base.clone();
        oiled.params.bed_friction_deg = Some(25.0);
        let oiled = Setup { repose_deg: 22.0, ..setup }.apply(&oiled).unwrap();
        assert_eq!(oiled.params.bed_friction_deg, Some(22.0), "a scene's own δ, held at most φ");
        assert_eq!(Setup::of(&wok), setup);
        let flat = Setup { pan: PanShape::Flat, ..setup }.apply(&base).unwrap();
        assert!(flat.pan.polygon.is_some(), "the pan of the scene's own shape is kept");
        let mut set = base.clone();
        set.params.bed_friction_deg = Some(30.0);
        let steep = Setup { repose_deg: 45.0, ..setup }.apply(&set).unwrap();
        assert_eq!(steep.params.bed_friction_deg, Some(30.0), "a scene's own δ below φ is kept");
        let unset = Setup { repose_deg: 45.0, ..setup }.apply(&base).unwrap();
        assert_eq!(unset.params.bed_friction_deg, None, "an unset δ stays the pan's");
        let e = Setup { grid: 0, ..setup }.apply(&base).unwrap_err();
        assert!(matches!(e, SceneError::Range { key: "heightfield_cells", .. }), "{e}");
    }
}
