//! A driver for the Nintendo Wii Remote with Wii MotionPlus over HID, and an
//! emulated remote that speaks the same protocol.
//!
//! Layers, bottom up:
//! - [`transport`]: the one platform seam (read with timeout, write), with a
//!   `hidapi` implementation and the [`emulator`];
//! - [`protocol`], [`calibration`], [`motion_plus`]: pure encode/decode over
//!   byte slices;
//! - [`decoder`]: reports → [`Sample`]s, the same code for a live remote and
//!   a replayed recording;
//! - [`device`]: the handshake as a state machine, streaming, hot-plug.
//!
//! ```
//! use std::time::Duration;
//! use wiimote::emulator::{Emulator, EmulatorConfig, motion};
//! use wiimote::{Config, Event, Wiimote};
//!
//! let remote = Emulator::new(EmulatorConfig::default(), motion::still());
//! let mut w = Wiimote::connect(remote, Config::default()).unwrap();
//! let mut got = None;
//! while got.is_none() {
//!     if let Some(Event::Sample(s)) = w.poll(Duration::from_millis(100)).unwrap() {
//!         got = s.gyro.map(|_| s);
//!     }
//! }
//! let s = got.unwrap();
//! assert!((s.accel.unwrap()[2] - 1.0).abs() < 0.05); // face up: +1 g on z
//! ```

#![warn(missing_docs)]

pub mod calibration;
pub mod decoder;
pub mod device;
pub mod emulator;
mod error;
pub mod motion_plus;
pub mod protocol;
pub mod transport;

pub use decoder::{DecodeCounters, Decoded, Decoder, Sample};
pub use device::{Config, DeviceInfo, Direction, Event, MotionPlusState, RawReport, Wiimote};
pub use error::{Error, Result};
pub use transport::Transport;

/// Standard gravity (m/s²): the unit the accelerometer reads in (1 g), and
/// the one gravity of the whole program (the simulator's too).
pub const GRAVITY: f64 = 9.80665;
