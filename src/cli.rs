//! The command line (the contract is in the README's command table).

use std::path::PathBuf;

use clap::{Parser, Subcommand};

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
        /// The remote's HID path (default: the first one found).
        #[arg(long)]
        device: Option<String>,
        /// Use the emulated remote, turned through the faces by an emulated user.
        #[arg(long, conflicts_with = "device")]
        emulate: bool,
        /// Where to write the calibration (default: calibration/<device>.json).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}
