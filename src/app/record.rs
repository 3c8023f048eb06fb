//! `chahan record`: a remote's raw reports written as a recording, with no
//! simulation. With `--emulate --script NAME` the emulated remote plays a
//! scripted motion on its own clock (as fast as the CPU goes).

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use anyhow::{Context, Result, bail};
use wiimote::emulator::{EmulatorConfig, Pacing};
use wiimote::transport::hid::DeviceDescription;
use wiimote::{DeviceInfo, Direction, Transport, Wiimote};

use crate::recording::{self, DeviceId, Header, Writer};
use crate::remote::link::{Polled, Reconnect};
use crate::remote::scripts;
use crate::remote::{self, OpenRemote};

/// The header for a recording of a remote that completed its handshake.
/// A recording's header; a script's scene goes into it, so that a replay
/// plays it in the same pan.
pub fn header_for(
    info: &DeviceInfo,
    product_id: u16,
    source: &str,
    seed: u64,
    script: Option<&scripts::Script>,
) -> Result<Header> {
    Ok(Header {
        format: recording::FORMAT.into(),
        version: recording::VERSION,
        source: source.into(),
        device: DeviceId {
            vendor_id: wiimote::protocol::VENDOR_ID,
            product_id,
            name: DeviceDescription::model(product_id).into(),
        },
        accel_calibration: recording::to_hex(&info.accel_block),
        motion_plus_calibration: info.motion_plus_block.as_deref().map(recording::to_hex),
        user_calibration: None,
        seed,
        scene: script.and_then(|s| s.scene).map(serde_json::from_str).transpose()?,
        notes: script.map(|s| format!("script {}: {}", s.name, s.about)),
    })
}

/// Writes every raw report the driver read or sent since the last call.
pub fn drain_raw<T: Transport>(remote: &mut Wiimote<T>, out: &mut Writer) -> std::io::Result<()> {
    for r in remote.take_raw() {
        match r.direction {
            Direction::In => out.input(r.t, &r.bytes)?,
            Direction::Out => out.output(r.t, &r.bytes)?,
        }
    }
    Ok(())
}

/// Runs `open` after making sure `path` can be written; if `open` fails, a
/// file this call created is removed again (no empty recording is left).
pub fn with_output<T>(path: Option<&Path>, open: impl FnOnce() -> Result<T>) -> Result<T> {
    let created = path.filter(|p| !p.exists());
    if let Some(p) = path {
        check_writable(p)?;
    }
    open().inspect_err(|_| {
        if let Some(p) = created {
            let _ = std::fs::remove_file(p);
        }
    })
}

/// Fails before anything starts if `path` cannot be written.
pub fn check_writable(path: &Path) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create the folder {}", dir.display()))?;
    }
    std::fs::OpenOptions::new()
        .append(true)
        .create(true)
        .open(path)
        .map(|_| ())
        .with_context(|| format!("cannot write {}", path.display()))
}

/// What to record from.
#[derive(Debug, Clone, Default)]
pub struct RecordOptions {
    /// A real remote's path.
    pub device: Option<String>,
    /// The emulated remote.
    pub emulate: bool,
    /// Which remote the emulator is.
    pub model: wiimote::emulator::RemoteModel,
    /// Seconds to wait for a remote that drops out (0: end at once).
    pub reconnect_timeout: f64,
    /// The script it plays.
    pub script: Option<String>,
    /// How long (s); default: the script's length, or until Ctrl-C.
    pub seconds: Option<f64>,
    /// The seed written into the header.
    pub seed: u64,
    /// With `emulate` and no script: the hand the viewer drives.
    pub hand: Option<std::sync::Arc<crate::remote::hand::HandInput>>,
}

impl RecordOptions {
    /// From the command line's remote arguments.
    pub fn new(remote: super::cli::RemoteArgs, script: Option<String>, seconds: Option<f64>, seed: u64) -> Self {
        Self {
            device: remote.device,
            emulate: remote.emulate,
            model: remote.remote_model.into(),
            reconnect_timeout: remote.reconnect_timeout,
            script,
            seconds,
            seed,
            hand: None,
        }
    }
}

/// `chahan record FILE`: records until the time is up or Ctrl-C.
pub fn command(file: &Path, opts: &RecordOptions) -> Result<()> {
    let stop = super::interrupt_flag()?;
    let n = record(file, opts, &stop)?;
    super::say(format_args!("wrote {} ({n} data reports)", file.display()))
}

/// Opens the remote a recording or a play asks for, with the user
/// calibration `user` gives for the remote's label (if any).
pub fn open(
    opts: &RecordOptions,
    pacing: Pacing,
    user: &mut dyn FnMut(&str) -> Option<wiimote::calibration::UserCalibration>,
) -> Result<(OpenRemote, &'static str, Option<&'static scripts::Script>)> {
    let mut driver = |label: &str| wiimote::Config { user_calibration: user(label), ..wiimote::Config::default() };
    if !opts.emulate {
        if opts.script.is_some() {
            bail!("--script needs --emulate");
        }
        return Ok((remote::open_device_for(opts.device.as_deref(), driver)?, "wiimote", None));
    }
    let driver = driver(remote::EMULATOR_LABEL);
    let script = match opts.script.as_deref() {
        Some(name) => Some(scripts::find(name).ok_or_else(|| {
            super::UsageError(format!("no script named {name}; the scripts are {}", scripts::names()))
        })?),
        None => None,
    };
    let config = EmulatorConfig { seed: opts.seed, ..EmulatorConfig::for_model(opts.model) };
    let open = match (script, &opts.hand) {
        (Some(s), _) => remote::open_emulator(config, s.motion(), pacing, driver)?,
        (None, Some(hand)) => {
            let hand = crate::remote::hand::Hand::new(hand.clone(), crate::remote::hand::HandParams::default());
            remote::open_emulator(config, hand, pacing, driver)?
        }
        (None, None) => remote::open_emulator(config, wiimote::emulator::motion::still(), pacing, driver)?,
    };
    Ok((open, "emulator", script))
}

/// What `record` says when it starts: what, where, and how it stops.
fn recording_message(path: &Path, opts: &RecordOptions, seconds: f64) -> String {
    let from = match (&opts.script, opts.emulate) {
        (Some(name), _) => format!("the emulator playing the script {name}"),
        (None, true) => "the emulated remote".into(),
        (None, false) => "the Wii Remote".into(),
    };
    let until = if seconds.is_finite() {
        format!("for {seconds:.1} s (Ctrl-C stops sooner)")
    } else {
        "until Ctrl-C (press it to stop; the file is kept)".into()
    };
    format!("recording {from} into {} {until}", path.display())
}

/// Records until the time is up or `stop` is set. A remote lost midway ends
/// the recording with what was read so far on disk, and an error.
pub fn record(path: &Path, opts: &RecordOptions, stop: &AtomicBool) -> Result<u64> {
    let pacing = if opts.script.is_some() { Pacing::Virtual } else { Pacing::RealTime };
    let (mut open, source, script) = with_output(Some(path), || open(opts, pacing, &mut |_| None))?;
    let seconds = opts.seconds.or(script.map(|s| s.seconds)).unwrap_or(f64::INFINITY);
    let header = header_for(open.remote.info(), open.product_id, source, opts.seed, script)?;
    let mut out = Writer::create(path, &header).with_context(|| format!("cannot write {}", path.display()))?;
    eprintln!("{}", recording_message(path, opts, seconds));
    let start = open.remote.now();
    let mut reports = 0u64;
    let result = loop {
        if stop.load(Ordering::Relaxed) || open.remote.now() - start >= seconds {
            break Ok(());
        }
        let reconnect = Reconnect::new(Duration::from_secs_f64(opts.reconnect_timeout), stop);
        match crate::remote::link::poll(
            &mut open.remote,
            Duration::from_millis(20),
            reconnect,
            &mut crate::remote::link::warn_on_stderr,
        ) {
            Polled::Sample(_) => reports += 1,
            Polled::Nothing => {}
            Polled::Reconnected { gap } => out.mark_gap(gap),
            Polled::Lost(e) => break Err(e),
        }
        drain_raw(&mut open.remote, &mut out).with_context(|| format!("cannot write {}", path.display()))?;
    };
    drain_raw(&mut open.remote, &mut out)?;
    out.flush().with_context(|| format!("cannot write {}", path.display()))?;
    match result {
        Ok(()) => Ok(reports),
        Err(e) => Err(anyhow::anyhow!("{e}; the recording so far is in {}", path.display())),
    }
}
