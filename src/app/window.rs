//! `replay`, `play` and the demo in the window: the simulation on its own
//! thread ([`crate::session`]), the window on this one; where no window can
//! open, the command runs headless instead (one place decides that).

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{Result, anyhow};

use crate::remote::hand::HandInput;
use crate::replay::{Prepared, ReplaySummary};
use crate::session::{Mailbox, ViewerLink};
use crate::viewer::ViewerError;
use crate::viewer::window::{self, Screenshot, WindowOptions};

/// Runs `in_window`; where it finds no window to open ([`ViewerError::NoWindow`]), says
/// so on stderr and runs `headless` instead (`what`: "replaying", "playing").
pub fn or_headless<T>(
    what: &str,
    in_window: impl FnOnce() -> Result<T>,
    headless: impl FnOnce() -> Result<T>,
) -> Result<T> {
    match in_window() {
        Err(e) if matches!(e.downcast_ref::<ViewerError>(), Some(ViewerError::NoWindow(_))) => {
            eprintln!("chahan: {e}: {what} headless");
            headless()
        }
        other => other,
    }
}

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

/// What a window is opened for.
pub struct Job {
    /// Its title.
    pub title: String,
    /// The emulated hand the mouse and keys drive (`play --emulate` without a script).
    pub hand: Option<Arc<HandInput>>,
    /// Hold the simulation until the window has drawn its first frame (a
    /// replay's clock starts then, not while the window opens).
    pub hold_until_shown: bool,
}

/// Runs `simulate` on its own thread, linked to a window on this one, until
/// the window closes or the simulation ends; its result then.
/// [`ViewerError::NoWindow`] (nothing run) when no window can open.
pub fn in_window<T: Send + 'static>(
    job: Job,
    view: &ViewOptions,
    simulate: impl FnOnce(ViewerLink) -> Result<T> + Send + 'static,
) -> Result<T> {
    window::check_display().map_err(ViewerError::from)?;
    let mailbox = Arc::new(Mailbox::default());
    let (tx, rx) = crossbeam_channel::unbounded();
    mailbox.hold_until_shown.store(job.hold_until_shown, Ordering::Relaxed);
    let link = ViewerLink { mailbox: mailbox.clone(), controls: rx };
    let sim = std::thread::spawn(move || {
        let _guard = EndGuard(link.mailbox.clone());
        simulate(link)
    });
    let shown = window::run(WindowOptions {
        title: job.title,
        mailbox,
        controls: tx,
        hand: job.hand,
        screenshot: view.screenshot.clone(),
        interrupt: view.interrupt.clone(),
        size: (1024, 720),
    });
    if let Some(stop) = &view.interrupt {
        stop.store(true, Ordering::Relaxed);
    }
    let result = sim.join().map_err(|_| anyhow!("the simulation thread failed"))?;
    shown?;
    result
}

/// Replays `prepared` in the window at `speed` until the window is closed.
pub fn replay(
    prepared: Prepared,
    speed: f64,
    trace: Option<std::path::PathBuf>,
    view: &ViewOptions,
) -> Result<ReplaySummary> {
    let job = Job { title: format!("chahan — replay {}", prepared.path), hand: None, hold_until_shown: true };
    in_window(job, view, move |link| {
        Ok(crate::session::run_replay(&prepared, speed, trace.as_deref(), &link.mailbox, &link.controls)?)
    })
}

impl ViewOptions {
    /// The screenshot the command line asks for (no interrupt flag yet).
    pub fn from_args(args: super::cli::ScreenshotArgs) -> Self {
        let screenshot = args.screenshot.map(|path| Screenshot { path, after_s: args.screenshot_after });
        Self { screenshot, interrupt: None }
    }
}
