//! The command line (the contract is in the README's command table).

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};
use wiimote::emulator::RemoteModel;

/// Which remote: a real one (by path, or the first found) or the emulated one.
#[derive(Debug, Clone, Args)]
pub struct RemoteArgs {
    /// The remote's HID path (default: the first one found).
    #[arg(long)]
    pub device: Option<String>,
    /// Use the emulated remote instead.
    #[arg(long, conflicts_with = "device")]
    pub emulate: bool,
    /// With --emulate: which remote (rvl-cnt-01: MotionPlus accessory; rvl-cnt-01-tr: Wii Remote Plus).
    #[arg(long, value_enum, default_value_t = RemoteModelArg::RvlCnt01, requires = "emulate")]
    pub remote_model: RemoteModelArg,
    /// Seconds play and record wait for a remote that drops out to come back (0: end at once).
    #[arg(long, default_value_t = 30.0, value_parser = parse_seconds)]
    pub reconnect_timeout: f64,
}

/// A picture of the viewer's window (tests and the README's pictures use it).
#[derive(Debug, Clone, Args)]
pub struct ScreenshotArgs {
    /// Save the window as a PNG after --screenshot-after seconds, then close it.
    #[arg(long)]
    pub screenshot: Option<PathBuf>,
    /// Seconds before the screenshot.
    #[arg(long, default_value_t = 3.0, requires = "screenshot", value_parser = parse_seconds)]
    pub screenshot_after: f64,
}

/// A Wii Remote with MotionPlus as the handle of a virtual frying pan, with
/// the fried rice simulated in real time.
#[derive(Debug, Parser)]
#[command(name = "chahan", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Option<Command>,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// List connected Wii Remotes (path, product, serial), or say how to pair one.
    Devices,
    /// Read the factory calibration, measure the gyro bias (hold still) and a
    /// six-face accelerometer calibration, and write a calibration file.
    Calibrate {
        /// The remote (with --emulate, an emulated user turns it through the faces).
        #[command(flatten)]
        remote: RemoteArgs,
        /// Where to write the calibration (default: calibration/<device>.json).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Play live: remote → fusion → simulator (→ viewer).
    Play {
        /// The remote.
        #[command(flatten)]
        remote: RemoteArgs,
        /// With --emulate: play a scripted motion (slide, tosses, throw-out, flip, shake, spin).
        #[arg(long, requires = "emulate")]
        script: Option<String>,
        /// Record the play to this file.
        #[arg(long)]
        record: Option<PathBuf>,
        /// A calibration file from `chahan calibrate` (default: the one stored
        /// for this remote, calibration/<device>.json). Its gyro bias seeds
        /// the fusion only if it is this same remote's.
        #[arg(long)]
        calibration: Option<PathBuf>,
        /// A scene file.
        #[arg(long)]
        scene: Option<PathBuf>,
        /// No viewer: print the summary at the end.
        #[arg(long)]
        headless: bool,
        /// Write the trace here.
        #[arg(long)]
        trace: Option<PathBuf>,
        /// Stop after this many seconds (default: the script's length, or Ctrl-C).
        #[arg(long, value_parser = parse_seconds)]
        seconds: Option<f64>,
        /// The simulator's seed.
        #[arg(long, default_value_t = 7)]
        seed: u64,
        /// Print the summary as one JSON object.
        #[arg(long)]
        json: bool,
        /// A screenshot of the viewer's window.
        #[command(flatten)]
        view: ScreenshotArgs,
    },
    /// Replay a recording through decoding, fusion and the simulator.
    Replay {
        /// The recording (*.jsonl).
        file: PathBuf,
        /// Run as fast as possible and print a summary (no viewer).
        #[arg(long)]
        headless: bool,
        /// Replay speed in the viewer (1 = real time).
        #[arg(long, default_value_t = 1.0)]
        speed: f64,
        /// A scene file overriding the recording's scene.
        #[arg(long)]
        scene: Option<PathBuf>,
        /// The simulator's seed (default: the recording's).
        #[arg(long)]
        seed: Option<u64>,
        /// Write the trace (one JSON object per step) here.
        #[arg(long)]
        trace: Option<PathBuf>,
        /// Write every Nth step to the trace.
        #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
        trace_every: u64,
        /// Write the simulator's state at this simulated time (s) to `--state` (headless).
        #[arg(long, requires = "state")]
        state_at: Option<f64>,
        /// Where `--state-at` writes the state (one JSON object).
        #[arg(long, requires = "state_at")]
        state: Option<PathBuf>,
        /// Print the summary as one JSON object.
        #[arg(long)]
        json: bool,
        /// A screenshot of the viewer's window.
        #[command(flatten)]
        view: ScreenshotArgs,
    },
    /// Write a recording of a remote's raw reports (no simulation).
    Record {
        /// The recording to write (*.jsonl).
        file: PathBuf,
        /// The remote.
        #[command(flatten)]
        remote: RemoteArgs,
        /// With --emulate: the scripted motion (slide, tosses, throw-out, flip, shake, spin).
        #[arg(long, requires = "emulate")]
        script: Option<String>,
        /// How long (default: the script's length, or until Ctrl-C).
        #[arg(long, value_parser = parse_seconds)]
        seconds: Option<f64>,
        /// The simulator seed written into the header.
        #[arg(long, default_value_t = 7)]
        seed: u64,
    },
    /// The error-against-run-time report: writes report.md, report.json and plots.
    Report {
        /// A reduced set for CI (under a minute).
        #[arg(long)]
        quick: bool,
        /// Where to write (default: report/).
        #[arg(long, default_value = "report")]
        out: PathBuf,
        /// The rigid-body peer's results (`cargo run --release -p chahan-peer --features rapier -- --out FILE`).
        #[arg(long)]
        peer: Option<PathBuf>,
        /// Runs at a time (default: the logical cores); the figures are the same for any number, only the timings differ.
        #[arg(long, value_parser = clap::value_parser!(u16).range(1..=256))]
        threads: Option<u16>,
    },
    /// Render a recording offscreen to PNG frames (needs EGL, no display).
    #[cfg(feature = "viewer")]
    Render {
        /// The recording (*.jsonl).
        file: PathBuf,
        /// Where to write the frames.
        #[arg(long)]
        out: PathBuf,
        /// Frames per second of simulated time (1–240).
        #[arg(long, default_value_t = 30, value_parser = clap::value_parser!(u32).range(1..=240))]
        fps: u32,
        /// One frame at this time (s).
        #[arg(long, value_parser = parse_seconds)]
        at: Option<f64>,
        /// Image width (16–4096 px).
        #[arg(long, default_value_t = 800, value_parser = clap::value_parser!(u32).range(16..=4096))]
        width: u32,
        /// Image height (16–4096 px).
        #[arg(long, default_value_t = 600, value_parser = clap::value_parser!(u32).range(16..=4096))]
        height: u32,
        /// Debug layers to draw: voxels, labels, regions, hypersurface, all.
        #[arg(long, value_delimiter = ',')]
        layers: Vec<String>,
        /// A scene file overriding the recording's scene.
        #[arg(long)]
        scene: Option<PathBuf>,
    },
    /// One line per check between a remote and a session (adapter, pairing,
    /// permission, kernel driver, set-up, calibration, report rate, gyro at
    /// rest, battery), each ok or the problem with its fix; exit status 0 only
    /// when a session would work.
    Doctor {
        /// The remote (with --emulate, the host checks are skipped).
        #[command(flatten)]
        remote: RemoteArgs,
        /// With --emulate: a fault for the emulated remote to have (the tests use it).
        #[arg(long, value_enum, hide = true, requires = "emulate")]
        emulate_fault: Option<EmulatedFault>,
    },
    /// Print every decoded data report of a recording as JSON Lines.
    Decode {
        /// The recording (*.jsonl).
        file: PathBuf,
    },
}

/// `--remote-model`: which remote the emulator is.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum RemoteModelArg {
    /// The original Wii Remote with a MotionPlus accessory (product 0x0306).
    #[default]
    #[value(name = "rvl-cnt-01")]
    RvlCnt01,
    /// The Wii Remote Plus, MotionPlus built in (product 0x0330).
    #[value(name = "rvl-cnt-01-tr")]
    RvlCnt01Tr,
}

impl From<RemoteModelArg> for RemoteModel {
    fn from(m: RemoteModelArg) -> Self {
        match m {
            RemoteModelArg::RvlCnt01 => Self::RvlCnt01,
            RemoteModelArg::RvlCnt01Tr => Self::RvlCnt01Tr,
        }
    }
}

/// `--emulate-fault`: what is wrong with the emulated remote `doctor` checks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum EmulatedFault {
    /// No MotionPlus plugged in.
    NoMotionPlus,
    /// Both accelerometer blocks and the MotionPlus block fail their checks.
    CorruptBlocks,
    /// Nine data reports in ten are lost.
    Drops,
    /// The battery is nearly empty.
    LowBattery,
    /// The link is gone before the set-up.
    Dead,
    /// The remote is waved about during the checks.
    Moving,
}

/// A number of seconds on the command line: finite and not negative.
pub fn parse_seconds(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("{s} is not a number of seconds (0 or more)")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seconds_and_models() {
        assert_eq!(parse_seconds("30"), Ok(30.0));
        assert_eq!(parse_seconds("0"), Ok(0.0));
        assert!(parse_seconds("-1").is_err() && parse_seconds("inf").is_err() && parse_seconds("x").is_err());
        assert_eq!(RemoteModel::from(RemoteModelArg::RvlCnt01Tr).product_id(), 0x0330);
        assert_eq!(RemoteModel::from(RemoteModelArg::default()).product_id(), 0x0306);
    }
}
