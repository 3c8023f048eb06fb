//! `replay`, `play` and the default job in the window: the simulation on
//! its own thread ([`crate::session`]), the window on this one.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{Result, anyhow};

use super::window::{self, Screenshot, WindowOptions};
use crate::hand::HandInput;
use crate::play::{PlayOptions, PlaySummary};
use crate::replay::{Prepared, ReplaySummary};
use crate::session::{Mailbox, ViewerLink};

/// No window can be opened here (no display, no OpenGL): one sentence why.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct NoViewer(pub String);

/// Sets [`Mailbox::ended`] when the simulation thread ends, however it ends.
struct EndGuard(Arc<Mailbox>);

impl Drop for EndGuard {
    fn drop(&mut self) {
        self.0.ended.store(true, Ordering::Relaxed);
    }
}

/// Where to open the window, and what to photograph.
#[derive(Debug, Clone, Default)]
pub struct ViewOptions {
    /// A screenshot, then close.
    pub screenshot: Option<Screenshot>,
    /// Set by Ctrl-C: close the window (then the summary is printed).
    pub interrupt: Option<Arc<AtomicBool>>,
}

/// Replays `prepared` in the window at `speed` until the window is closed.
/// [`NoViewer`] (nothing replayed) when no window can open.
pub fn replay(
    prepared: Prepared,
    speed: f64,
    trace: Option<std::path::PathBuf>,
    view: &ViewOptions,
) -> Result<ReplaySummary> {
    if !window::display_available() {
        return Err(NoViewer("no display for the viewer (neither DISPLAY nor WAYLAND_DISPLAY is set)".into()).into());
    }
    let mailbox = Arc::new(Mailbox::default());
    let (tx, rx) = crossbeam_channel::unbounded();
    let title = format!("chahan — replay {}", prepared.path);
    mailbox.hold_until_shown.store(true, Ordering::Relaxed);
    let sim = {
        let mailbox = mailbox.clone();
        std::thread::spawn(move || {
            let _guard = EndGuard(mailbox.clone());
            crate::session::run_replay(&prepared, speed, trace.as_deref(), &mailbox, &rx)
        })
    };
    let shown = window::run(WindowOptions {
        title,
        mailbox,
        controls: tx,
        hand: None,
        screenshot: view.screenshot.clone(),
        interrupt: view.interrupt.clone(),
        size: (1024, 720),
    });
    let summary = sim.join().map_err(|_| anyhow!("the simulation thread failed"))?;
    shown?;
    summary
}

/// Plays in the window until it is closed, the script ends or the remote is
/// lost; `play --emulate` without a script lets the mouse and keys drive
/// the emulated remote. [`NoViewer`] (nothing opened) when no window can open.
pub fn play(mut opts: PlayOptions, stop: Arc<AtomicBool>, view: &ViewOptions) -> Result<PlaySummary> {
    if !window::display_available() {
        return Err(NoViewer(
            "no display for the viewer (neither DISPLAY nor WAYLAND_DISPLAY is set); run with --headless".into(),
        )
        .into());
    }
    let mailbox = Arc::new(Mailbox::default());
    let (tx, rx) = crossbeam_channel::unbounded();
    let hand = (opts.input.emulate && opts.input.script.is_none()).then(HandInput::new);
    opts.input.hand = hand.clone();
    opts.viewer = Some(ViewerLink { mailbox: mailbox.clone(), controls: rx });
    let sim = {
        let (mailbox, stop) = (mailbox.clone(), stop.clone());
        std::thread::spawn(move || {
            let _guard = EndGuard(mailbox);
            crate::play::play(&opts, stop)
        })
    };
    let shown = window::run(WindowOptions {
        title: "chahan — play".into(),
        mailbox,
        controls: tx,
        hand,
        screenshot: view.screenshot.clone(),
        interrupt: Some(stop.clone()),
        size: (1024, 720),
    });
    stop.store(true, Ordering::Relaxed);
    let summary = sim.join().map_err(|_| anyhow!("the simulation thread failed"))?;
    shown?;
    summary
}
