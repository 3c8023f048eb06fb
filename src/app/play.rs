//! `chahan play`: live. An input thread owns the remote (real or emulated)
//! and sends timestamped samples over a channel to the simulation thread,
//! which runs fusion and simulator at the fixed step against the samples'
//! own timestamps; the raw reports go to the recorder as they are read
//! (`--record`, or a recording the window's panel starts and stops).
//! Ctrl-C ends play cleanly (recording flushed, summary printed); a lost
//! remote ends it with an error and the recording kept.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use crossbeam_channel::{Receiver, Sender, bounded};
use serde::Serialize;
use wiimote::emulator::Pacing;
use wiimote::{Sample, Transport, Wiimote};

use crate::remote::link::{self, Polled, Reconnect};

use crate::app::record::{self, RecordOptions, check_writable, header_for};
use crate::app::say;
use crate::pipeline::{Pipeline, Summary, TraceWriter};
use crate::recording::Writer;
use crate::scene::SceneFile;
use crate::session::{Control, Next, Publisher, Status, ViewerLink, next_control};
use crate::stats::{RollingMedian, percentile};

/// What to play with.
#[derive(Debug, Clone, Default)]
pub struct PlayOptions {
    /// The remote (real, or emulated with an optional script).
    pub input: RecordOptions,
    /// Record to this file.
    pub record: Option<PathBuf>,
    /// A scene file.
    pub scene: Option<PathBuf>,
    /// Write the trace here.
    pub trace: Option<PathBuf>,
    /// The user's calibration file (`chahan calibrate`): overrides the
    /// factory accelerometer values and seeds the gyro bias (only if it is
    /// this remote's, see [`calibration_for`]); stored in the recording's
    /// header. Without it, the file stored for this remote is used.
    pub calibration: Option<PathBuf>,
    /// The viewer, if one shows the play.
    pub viewer: Option<ViewerLink>,
}

/// Reads a calibration file written by `chahan calibrate`.
pub fn read_calibration(path: &Path) -> Result<wiimote::calibration::UserCalibration> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read the calibration file {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("{} is not a chahan calibration file", path.display()))
}

/// Where `chahan calibrate` stores one file per remote, `LABEL.json`.
pub const CALIBRATION_DIR: &str = "calibration";

/// The calibration to use for the remote labelled `label`: the file given
/// (`given`), or else the one stored for this remote in `dir`. A gyro bias
/// is only ever taken from this same remote's calibration: a given file of
/// another remote keeps its accelerometer values but not its bias (said on
/// stderr).
pub fn calibration_for(
    label: &str,
    given: Option<wiimote::calibration::UserCalibration>,
    dir: &Path,
) -> Option<wiimote::calibration::UserCalibration> {
    let Some(mut cal) = given else {
        let stored = dir.join(format!("{label}.json"));
        return stored.exists().then(|| read_calibration(&stored)).and_then(|r| match r {
            Ok(c) if c.device == label => Some(c),
            Ok(c) => {
                eprintln!("{} is for the remote {}, not {label}: not used", stored.display(), c.device);
                None
            }
            Err(e) => {
                eprintln!("{e:#}: not used");
                None
            }
        });
    };
    if cal.device != label && cal.gyro_bias.is_some() {
        eprintln!("the calibration is for the remote {}, this is {label}: its gyro bias is not used", cal.device);
        cal.gyro_bias = None;
        cal.gyro_noise = None;
    }
    Some(cal)
}

/// What the input thread sends.
enum Input {
    /// A sample with its stored (recording) time and when it was read.
    Sample(Sample, Instant),
    /// The remote's battery and MotionPlus state changed.
    Status(Option<u8>, String),
    /// A driver warning for the user.
    Warning(String),
    /// The remote is connected (false: it dropped out and is waited for).
    Connected(bool),
    /// What became of a recording.
    Recording(Recorded),
    /// The remote is gone (the message), or the input ended.
    End(Option<String>),
}

/// What the simulation thread asks of the input thread's recorder.
enum RecordCommand {
    /// Record into `path` from the next report, the scene now in the header,
    /// `at`: the play's time then (s).
    Start { path: PathBuf, scene: serde_json::Value, at: f64 },
    /// Stop recording (why).
    Stop(String),
}

/// What became of a recording.
enum Recorded {
    /// Started into this file.
    Started(String),
    /// Stopped: the file, its data reports, and why.
    Stopped(String, u64, String),
    /// Refused: why.
    Refused(String),
}

/// The recording the input thread writes.
struct Recorder {
    /// The header of every recording of this remote, less its scene.
    header: crate::recording::Header,
    /// The file written now, and its data reports so far.
    writer: Option<(Writer, u64)>,
}

impl Recorder {
    /// Does what `command` says; what became of it, for the panel.
    fn apply(&mut self, command: RecordCommand) -> std::io::Result<Recorded> {
        let (path, scene, at) = match command {
            RecordCommand::Stop(why) => {
                return Ok(match self.stop()? {
                    Some((file, n)) => Recorded::Stopped(file, n, why),
                    None => Recorded::Refused("no recording is running".into()),
                });
            }
            RecordCommand::Start { path, scene, at } => (path, scene, at),
        };
        if self.writer.is_some() {
            return Ok(Recorded::Refused("a recording is running already".into()));
        }
        if path.exists() {
            return Ok(Recorded::Refused(format!("{} exists: name another file", path.display())));
        }
        let header = crate::recording::Header {
            scene: Some(scene),
            notes: Some(format!(
                "started from the panel {at:.2} s into a live play (its replay starts there, the pan full)"
            )),
            ..self.header.clone()
        };
        Ok(match Writer::create(&path, &header) {
            Ok(w) => {
                self.writer = Some((w, 0));
                Recorded::Started(path.display().to_string())
            }
            Err(e) => Recorded::Refused(format!("cannot write {}: {e}", path.display())),
        })
    }

    /// Flushes and closes the file written, if any: it and its data reports.
    fn stop(&mut self) -> std::io::Result<Option<(String, u64)>> {
        let Some((mut w, n)) = self.writer.take() else { return Ok(None) };
        w.flush()?;
        Ok(Some((w.path().display().to_string(), n)))
    }

    /// Writes the raw reports read or sent.
    fn write(&mut self, raw: &[wiimote::RawReport]) -> std::io::Result<()> {
        if let Some((w, n)) = self.writer.as_mut() {
            for r in raw {
                match r.direction {
                    wiimote::Direction::In => {
                        w.input(r.t, &r.bytes)?;
                        *n += u64::from(r.bytes.first().is_some_and(|id| (0x30..=0x3f).contains(id)));
                    }
                    wiimote::Direction::Out => w.output(r.t, &r.bytes)?,
                }
            }
        }
        Ok(())
    }
}

/// What play reports.
#[derive(Debug, Clone, Serialize)]
pub struct PlaySummary {
    /// Run figures.
    #[serde(flatten)]
    pub run: Summary,
    /// Median time from a report read to its steps done (ms).
    pub latency_median_ms: f64,
    /// 99th percentile of the same (ms).
    pub latency_p99_ms: f64,
    /// The recording written, if any.
    pub recording: Option<String>,
    /// Why play ended early (the remote lost), if it did.
    pub lost: Option<String>,
}

/// `chahan play`: in the viewer (`view`: its screenshot arguments), or
/// headless when `view` is `None`; prints the summary. A lost remote is an
/// error naming the recording kept so far.
pub fn command(opts: PlayOptions, view: Option<super::cli::ScreenshotArgs>, json: bool) -> Result<()> {
    let stop = super::interrupt_flag()?;
    let summary = match view {
        None => play(&opts, stop)?,
        #[cfg(feature = "viewer")]
        Some(args) => in_window(opts, stop, args)?,
        #[cfg(not(feature = "viewer"))]
        Some(_) => {
            eprintln!("chahan: built without the viewer: playing headless");
            play(&opts, stop)?
        }
    };
    print(&summary, json)
}

/// Plays in the window until it is closed, the script ends or the remote is
/// lost; `play --emulate` without a script lets the mouse and keys drive
/// the emulated remote. Where no window opens, says to run `--headless`.
#[cfg(feature = "viewer")]
fn in_window(mut opts: PlayOptions, stop: Arc<AtomicBool>, args: super::cli::ScreenshotArgs) -> Result<PlaySummary> {
    use super::window::{Job, ViewOptions};
    let hand = (opts.input.emulate && opts.input.script.is_none()).then(crate::remote::hand::HandInput::new);
    opts.input.hand = hand.clone();
    let view = ViewOptions { interrupt: Some(stop.clone()), ..ViewOptions::from_args(args) };
    let job = Job { title: "chahan — play".into(), hand, hold_until_shown: false };
    super::window::in_window(job, &view, move |link| {
        opts.viewer = Some(link);
        play(&opts, stop)
    })
    .map_err(|e| match e.downcast::<crate::viewer::ViewerError>() {
        Ok(crate::viewer::ViewerError::NoWindow(why)) => anyhow::anyhow!("{why}; run with --headless"),
        Ok(other) => other.into(),
        Err(e) => e,
    })
}

/// Prints a play's summary (`json`: one object); a lost remote is the error.
fn print(summary: &PlaySummary, json: bool) -> Result<()> {
    if json {
        say(serde_json::to_string(summary)?)?;
    } else {
        let e = &summary.run.end;
        say(format_args!(
            "played {:.2} s ({} steps), latency median {:.2} ms (p99 {:.2} ms); end: inner {:.1} cm³, upper {:.1} cm³, outer {:.1} cm³, spilled {:.1} cm³",
            summary.run.duration_s,
            summary.run.steps,
            summary.latency_median_ms,
            summary.latency_p99_ms,
            e.inner * 1e6,
            e.upper * 1e6,
            e.outer * 1e6,
            e.spilled * 1e6
        ))?;
    }
    match &summary.lost {
        Some(why) => Err(anyhow::anyhow!(
            "{why}{}",
            summary.recording.as_ref().map(|r| format!("; the recording so far is in {r}")).unwrap_or_default()
        )),
        None => Ok(()),
    }
}

/// Plays until the script ends, Ctrl-C (`stop`), or the remote is lost.
pub fn play(opts: &PlayOptions, stop: Arc<AtomicBool>) -> Result<PlaySummary> {
    if let Some(p) = &opts.trace {
        check_writable(p)?;
    }
    // a script's own scene (the wok's) unless a scene file is given
    let script_scene = opts.input.script.as_deref().and_then(crate::remote::scripts::find).and_then(|s| s.scene);
    let mut scene = match (&opts.scene, script_scene) {
        (Some(f), _) => SceneFile::read(f)?,
        (None, Some(text)) => SceneFile::parse(text, Path::new("the script's scene"))?,
        (None, None) => SceneFile::default(),
    };
    // only a viewer draws the texture
    scene.sim.texture_sliding &= opts.viewer.is_some();
    // a scripted emulator runs on its own clock, as fast as it can, unless someone watches
    let given = match &opts.calibration {
        Some(p) => Some(read_calibration(p)?),
        None => None,
    };
    let pacing = if opts.input.script.is_some() && opts.viewer.is_none() { Pacing::Virtual } else { Pacing::RealTime };
    let mut user = None;
    let mut choose = |label: &str| {
        user = calibration_for(label, given.clone(), Path::new(CALIBRATION_DIR));
        user.clone()
    };
    let (open, source, script) =
        record::with_output(opts.record.as_deref(), || record::open(&opts.input, pacing, &mut choose))?;
    let seconds = opts.input.seconds.or(script.map(|s| s.seconds)).unwrap_or(f64::INFINITY);
    let mut header = header_for(open.remote.info(), open.product_id, source, opts.input.seed, script)?;
    header.user_calibration = user.clone();
    let writer = match &opts.record {
        Some(p) => Some((Writer::create(p, &header).with_context(|| format!("cannot write {}", p.display()))?, 0)),
        None => None,
    };
    let recorder = Recorder { header, writer };
    let model = remote_model(open.product_id, opts.input.emulate);
    let (tx, rx) = bounded::<Input>(1024);
    let (record_tx, record_rx) = crossbeam_channel::unbounded();
    let input_stop = stop.clone();
    let reconnect = Duration::from_secs_f64(opts.input.reconnect_timeout);
    let input =
        thread::spawn(move || input_loop(open.remote, recorder, &record_rx, (seconds, reconnect), &input_stop, &tx));
    let pipeline = Pipeline::for_scene(&scene, opts.input.seed, user.as_ref().and_then(|u| u.gyro_bias))?;
    let source = format!("live: {}", if opts.input.emulate { "emulator" } else { "Wii Remote" });
    let status = Status {
        source,
        remote_model: Some(model.0),
        remote_detail: Some(model.1),
        connected: Some(true),
        recording: opts.record.as_ref().map(|p| p.display().to_string()),
        ..Status::default()
    };
    let live = opts.viewer.as_ref().map(|link| Live { link, base: scene.clone(), scene, recorder: record_tx });
    let ahead = pacing == Pacing::Virtual;
    let mut summary = simulate(pipeline, &rx, opts.trace.as_deref(), (live, status), (&stop, ahead))?;
    stop.store(true, Ordering::Relaxed);
    let written = input.join().map_err(|_| anyhow::anyhow!("the input thread failed"))?;
    written.context("cannot write the recording")?;
    summary.recording = opts.record.as_ref().map(|p| p.display().to_string());
    Ok(summary)
}

/// The input thread: reads, records (as the simulation thread says), and
/// sends samples with their stored time.
fn input_loop<T: Transport>(
    mut remote: Wiimote<T>,
    mut recorder: Recorder,
    commands: &Receiver<RecordCommand>,
    (seconds, reconnect): (f64, Duration),
    stop: &AtomicBool,
    tx: &Sender<Input>,
) -> std::io::Result<()> {
    let start = remote.now();
    let mut stored = TimeBase::default();
    let mut status = None;
    let end = loop {
        let now = (remote.info().battery, motion_plus_label(remote.motion_plus()));
        if status.as_ref() != Some(&now) {
            status = Some(now.clone());
            let _ = tx.send(Input::Status(now.0, now.1));
        }
        while let Ok(c) = commands.try_recv() {
            let _ = tx.send(Input::Recording(recorder.apply(c)?));
        }
        if stop.load(Ordering::Relaxed) || remote.now() - start >= seconds {
            break None;
        }
        let away = |away: bool| {
            let _ = tx.send(Input::Connected(!away));
        };
        let event = link::poll(
            &mut remote,
            Duration::from_millis(20),
            Reconnect { timeout: reconnect, stop, away: &away },
            &mut |m| {
                let _ = tx.send(Input::Warning(m.to_string()));
            },
        );
        let read_at = Instant::now();
        if let (Polled::Reconnected { gap }, Some((w, _))) = (&event, recorder.writer.as_mut()) {
            w.mark_gap(*gap);
        }
        let raw = remote.take_raw();
        for r in &raw {
            stored.note(r.t);
        }
        recorder.write(&raw)?;
        match event {
            Polled::Sample(s) => {
                let sample = Sample { t: stored.of(s.t), ..s };
                if tx.send(Input::Sample(sample, read_at)).is_err() {
                    break None;
                }
            }
            Polled::Nothing | Polled::Reconnected { .. } => {}
            Polled::Lost(e) => break Some(e),
        }
    };
    if let Some((file, n)) = recorder.stop()? {
        let _ = tx.send(Input::Recording(Recorded::Stopped(file, n, "the play ended".into())));
    }
    let _ = tx.send(Input::End(end));
    Ok(())
}

/// How the panel names a remote: its model, then its product and whether
/// it is the emulator.
fn remote_model(product_id: u16, emulated: bool) -> (String, String) {
    let (name, product) = if product_id == wiimote::protocol::PRODUCT_RVL_CNT_01_TR {
        ("Wii Remote Plus", "RVL-CNT-01-TR")
    } else {
        ("Wii Remote", "RVL-CNT-01")
    };
    (name.into(), if emulated { format!("{product}, emulated") } else { product.into() })
}

/// The recording's time base: seconds since the first report read,
/// rounded to the microsecond, exactly as [`Writer`] stores them.
#[derive(Default)]
struct TimeBase {
    first: Option<f64>,
}

impl TimeBase {
    fn note(&mut self, t: f64) {
        self.first.get_or_insert(t);
    }

    fn of(&mut self, t: f64) -> f64 {
        let t0 = *self.first.get_or_insert(t);
        ((t - t0).max(0.0) * 1e6).round() / 1e6
    }
}

/// How the overlay names a MotionPlus state.
fn motion_plus_label(state: wiimote::MotionPlusState) -> String {
    match state {
        wiimote::MotionPlusState::Absent => "absent (accelerometer-only tilt)".into(),
        wiimote::MotionPlusState::Active(mode) => format!("active ({mode:?})"),
        wiimote::MotionPlusState::Missing => "lost (re-probing; accelerometer-only tilt)".into(),
    }
}

/// What the simulation thread of a play in the window has beyond the pipeline.
struct Live<'a> {
    /// The window's end.
    link: &'a ViewerLink,
    /// The scene play started with: a set-up from the panel applies to it.
    base: SceneFile,
    /// The scene now.
    scene: SceneFile,
    /// Starts and stops the input thread's recording.
    recorder: Sender<RecordCommand>,
}

impl Live<'_> {
    /// What a control from the window does; whether it changed what is shown.
    fn control(&mut self, control: Control, pipeline: &mut Pipeline, status: &mut Status) -> Result<bool> {
        match control {
            Control::ResetRest => pipeline.fusion_mut().reset_position(),
            Control::Refill => pipeline.refill()?,
            Control::Rebuild(setup) => self.rebuild(&setup, pipeline, status),
            Control::Record(Some(path)) => {
                let scene = serde_json::to_value(&self.scene)?;
                let _ = self.recorder.send(RecordCommand::Start { path, scene, at: pipeline.time() });
            }
            Control::Record(None) => {
                let _ = self.recorder.send(RecordCommand::Stop("stopped from the panel".into()));
            }
            // pausing, stepping, speed and restart are for replays
            _ => return Ok(false),
        }
        Ok(true)
    }

    /// A fresh simulator of `setup` at once, the steps' clock going on. A
    /// recording holds one scene (its header's), so a running one stops.
    fn rebuild(&mut self, setup: &crate::session::Setup, pipeline: &mut Pipeline, status: &mut Status) {
        let built = setup.apply(&self.base.sim).and_then(|scene| {
            pipeline.rebuild(scene.clone())?;
            Ok(scene)
        });
        let scene = match built {
            Ok(s) => s,
            Err(e) => {
                status.note = Some(format!("that scene cannot be built ({e})"));
                return;
            }
        };
        self.scene.sim = scene;
        status.note = Some(format!("new scene from {:.2} s", pipeline.time()));
        if status.recording.is_some() {
            let why = "the scene changed: a recording holds one scene; start a new one for this scene";
            let _ = self.recorder.send(RecordCommand::Stop(why.into()));
        }
    }
}

/// What the panel is told of a recording.
fn recorded(what: Recorded, status: &mut Status) {
    match what {
        Recorded::Started(file) => {
            status.recording_note = Some(format!("recording into {file}"));
            status.recording = Some(file);
        }
        Recorded::Stopped(file, n, why) => {
            eprintln!("chahan: wrote {file} ({n} data reports; {why})");
            status.recording_note = Some(format!("wrote {file} ({n} data reports; {why})"));
            status.recording = None;
        }
        Recorded::Refused(why) => status.recording_note = Some(format!("not recording: {why}")),
    }
}

/// The simulation thread's loop: samples in, steps run, frames published
/// to the viewer (if any), controls taken from it. `ahead`: the remote's
/// clock is virtual and reads ahead of the wall clock, so a sample's latency
/// starts when this thread takes it, not when it was read (its wait in the
/// channel is the pacing's): what a remote read in real time measures.
fn simulate(
    mut pipeline: Pipeline,
    rx: &Receiver<Input>,
    trace: Option<&Path>,
    (mut live, mut status): (Option<Live<'_>>, Status),
    (stop, ahead): (&AtomicBool, bool),
) -> Result<PlaySummary> {
    let mut trace = TraceWriter::create(trace, 1)?;
    let mut publisher = live.as_ref().map(|l| Publisher::new(&l.link.mailbox));
    let mut latencies = Vec::new();
    let mut recent = RollingMedian::default();
    let mut lost = None;
    let mut bias_told = None;
    loop {
        let mut changed = false;
        if let Some(l) = live.as_mut() {
            match next_control(&l.link.controls, Duration::ZERO) {
                Next::Got(Control::Quit) | Next::Closed => stop.store(true, Ordering::Relaxed),
                Next::Got(c) => changed = l.control(c, &mut pipeline, &mut status)?,
                Next::Nothing => {}
            }
        }
        let msg = match rx.recv_timeout(Duration::from_millis(20)) {
            Ok(m) => Some(m),
            Err(crossbeam_channel::RecvTimeoutError::Timeout) => None,
            Err(crossbeam_channel::RecvTimeoutError::Disconnected) => break,
        };
        match msg {
            None => {}
            Some(Input::Sample(s, read_at)) => {
                let before = pipeline.sim().steps();
                let start = Instant::now();
                let read_at = if ahead { start } else { read_at };
                pipeline.push(&s, &mut |r| trace.row(r));
                let known = s.gyro.is_some().then(|| pipeline.fusion().bias_known());
                if live.is_none() && known.is_some() && known != bias_told {
                    // headless: the same words on stderr, once each
                    eprintln!("{} (t {:.2} s)", crate::session::bias_message(known == Some(true)), s.t);
                    bias_told = known;
                }
                status.bias_known = known.or(status.bias_known);
                if let Some(p) = publisher.as_mut() {
                    p.timed(&pipeline, pipeline.sim().steps() - before, start.elapsed().as_secs_f64());
                    status.latency_median_s = Some(recent.median());
                    // every report's result is published at once: the latency is
                    // report read → snapshot published, with no throttling in between
                    p.offer(&pipeline, status.clone(), true);
                    changed = false;
                }
                let latency = read_at.elapsed().as_secs_f64();
                recent.push(latency);
                latencies.push(latency * 1e3);
            }
            Some(Input::Status(battery, motion_plus)) => {
                status.battery = battery;
                status.motion_plus = motion_plus;
            }
            Some(Input::Warning(message)) => match publisher {
                Some(_) => {
                    status.warning = Some(message);
                    changed = true;
                }
                None => link::warn_on_stderr(&message),
            },
            Some(Input::Connected(c)) => {
                status.connected = Some(c);
                changed = true;
            }
            Some(Input::Recording(what)) if live.is_some() => {
                recorded(what, &mut status);
                changed = true;
            }
            // headless, the summary names the recording
            Some(Input::Recording(_)) => {}
            Some(Input::End(reason)) => {
                lost = reason;
                break;
            }
        }
        if let (true, Some(p)) = (changed, publisher.as_mut()) {
            p.offer(&pipeline, status.clone(), true);
        }
    }
    let run = pipeline.finish(&mut |r| trace.row(r));
    trace.finish()?;
    if let Some(p) = publisher.as_mut() {
        status.ended = Some(lost.clone().unwrap_or_else(|| "play ended".into()));
        p.offer(&pipeline, status, true);
    }
    let (latency_median_ms, latency_p99_ms) = (percentile(&latencies, 0.5), percentile(&latencies, 0.99));
    Ok(PlaySummary { run, latency_median_ms, latency_p99_ms, recording: None, lost })
}

#[cfg(test)]
mod tests {
    use super::*;
    use wiimote::calibration::UserCalibration;

    fn cal(device: &str) -> UserCalibration {
        UserCalibration {
            format: UserCalibration::FORMAT.into(),
            version: 1,
            device: device.into(),
            gyro_bias: Some([0.05, -0.04, 0.07]),
            gyro_noise: Some([0.004; 3]),
            accel_offset: Some([514.0, 509.0, 517.0]),
            accel_scale: Some([104.0, 103.0, 103.0]),
        }
    }

    #[test]
    fn the_recorder_writes_a_recording_with_its_scene_and_never_over_a_file() {
        let dir = std::env::temp_dir().join(format!("chahan-recorder-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("panel.jsonl");
        let _ = std::fs::remove_file(&path);
        let header = crate::recording::Header {
            format: crate::recording::FORMAT.into(),
            version: crate::recording::VERSION,
            source: "emulator".into(),
            device: crate::recording::DeviceId { vendor_id: 0x057e, product_id: 0x0306, name: "n".into() },
            accel_calibration: "828581239a9f993a404c".into(),
            motion_plus_calibration: None,
            user_calibration: None,
            seed: 7,
            scene: None,
            notes: None,
        };
        let mut r = Recorder { header, writer: None };
        let scene = serde_json::json!({"pan": {"shape": "wok"}});
        let start = |at| RecordCommand::Start { path: path.clone(), scene: scene.clone(), at };
        assert!(matches!(r.apply(start(3.0)).unwrap(), Recorded::Started(_)));
        assert!(matches!(r.apply(start(3.5)).unwrap(), Recorded::Refused(_)), "one at a time");
        let report =
            |t, bytes: &[u8]| wiimote::RawReport { t, direction: wiimote::Direction::In, bytes: bytes.to_vec() };
        r.write(&[report(10.0, &[0x20, 0, 0, 0, 0, 0, 0xb0]), report(10.01, &[0x31, 0, 0, 0x80, 0x80, 0x9a])]).unwrap();
        let Recorded::Stopped(_, n, why) = r.apply(RecordCommand::Stop("done".into())).unwrap() else { panic!() };
        assert_eq!((n, why.as_str()), (1, "done"), "one data report");
        let rec = crate::recording::read(&path).unwrap();
        assert_eq!((rec.entries.len(), rec.header.scene), (2, Some(scene.clone())));
        assert!(rec.header.notes.is_some_and(|n| n.contains("3.00 s into a live play")));
        assert!(matches!(r.apply(start(4.0)).unwrap(), Recorded::Refused(why) if why.contains("exists")));
        assert!(matches!(r.apply(RecordCommand::Stop(String::new())).unwrap(), Recorded::Refused(_)));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_bias_comes_only_from_the_same_remote() {
        let dir = std::env::temp_dir().join(format!("chahan-calibration-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let write = |name: &str, c: &UserCalibration| {
            std::fs::write(dir.join(format!("{name}.json")), serde_json::to_string(c).unwrap()).unwrap()
        };
        write("00-1f-32-aa-bb-cc", &cal("00-1f-32-aa-bb-cc"));
        // a file copied under another remote's name
        write("00-1f-32-dd-ee-ff", &cal("00-1f-32-aa-bb-cc"));
        let stored = calibration_for("00-1f-32-aa-bb-cc", None, &dir).unwrap();
        assert_eq!(stored.gyro_bias, cal("x").gyro_bias);
        assert!(calibration_for("00-1f-32-dd-ee-ff", None, &dir).is_none());
        assert!(calibration_for("00-1f-32-00-00-00", None, &dir).is_none());
        // a file given for another remote: its accelerometer values, not its bias
        let given = calibration_for("00-1f-32-dd-ee-ff", Some(cal("00-1f-32-aa-bb-cc")), &dir).unwrap();
        assert_eq!((given.gyro_bias, given.accel_offset), (None, cal("x").accel_offset));
        let own = calibration_for("00-1f-32-aa-bb-cc", Some(cal("00-1f-32-aa-bb-cc")), &dir).unwrap();
        assert!(own.gyro_bias.is_some());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
