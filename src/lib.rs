//! chahan: a Wii Remote with MotionPlus as the handle of a virtual frying
//! pan, with the fried rice in it simulated in real time.
//!
//! The data's way through the crate, one module per stage:
//! `wiimote` (the driver crate) → [`remote`] (opening a real or emulated
//! remote) → [`calibrate`] (the user's calibration) → … The command line is
//! in [`cli`].

pub mod calibrate;
pub mod cli;
pub mod devices;
pub mod fusion;
pub mod hand;
pub mod link;
pub mod play;
pub mod record;
pub mod recording;
pub mod remote;
pub mod replay;
pub mod report;
pub mod runtime;
pub mod scripts;
pub mod session;
pub mod sim;
#[cfg(feature = "viewer")]
pub mod viewer;
