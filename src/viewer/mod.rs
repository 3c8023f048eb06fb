//! Drawing the pan and the rice, in a window or offscreen. The viewer only
//! reads the snapshots it is handed; the simulation never waits for it, and
//! the viewer knows no command (a command hands it what it draws).

mod convert;
pub mod draw;
mod error;
pub mod history;
pub mod layers;
mod offscreen;
pub mod overlay;
pub mod panel;
pub mod texture;
pub mod window;

pub use error::{NoViewer, ViewerError};
pub use offscreen::{Offscreen, Shown, write_png};
