//! What the input loops of `play`, `record` and `calibrate` do with the
//! driver's events beyond samples: every warning reaches the user (through
//! the `warn` callback: stderr in headless runs, the panel in the viewer),
//! and a remote that drops out is waited for (`--reconnect-timeout`) and set
//! up again instead of ending the run.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use wiimote::{Error, Event, Sample, Transport, Wiimote};

/// What one poll came to.
#[derive(Debug, Clone, PartialEq)]
pub enum Polled {
    /// A data report.
    Sample(Sample),
    /// Nothing the loop needs (a status report, a warning already passed on, no report).
    Nothing,
    /// The remote dropped out and came back, `gap` seconds later, set up anew.
    Reconnected {
        /// Seconds it was away.
        gap: f64,
    },
    /// The remote is gone: the message says why.
    Lost(String),
}

/// How long to wait for a remote that dropped out, and the flag (Ctrl-C,
/// a closed window) that ends the wait early.
#[derive(Clone, Copy)]
pub struct Reconnect<'a> {
    /// The longest wait; zero: none.
    pub timeout: Duration,
    /// Set: stop waiting.
    pub stop: &'a AtomicBool,
    /// Told `true` when the wait starts, `false` when it ends.
    pub away: &'a dyn Fn(bool),
}

impl<'a> Reconnect<'a> {
    /// Waits up to `timeout`, `stop` ending the wait; nobody told of it.
    pub fn new(timeout: Duration, stop: &'a AtomicBool) -> Self {
        Self { timeout, stop, away: &|_| {} }
    }
}

/// Polls once, passing warnings to `warn` and waiting for a remote that
/// dropped out as `reconnect` says.
pub fn poll<T: Transport>(
    remote: &mut Wiimote<T>,
    timeout: Duration,
    reconnect: Reconnect<'_>,
    warn: &mut dyn FnMut(&str),
) -> Polled {
    match remote.poll(timeout) {
        Ok(Some(Event::Sample(s))) => Polled::Sample(s),
        Ok(Some(Event::Warning { message, .. })) => {
            warn(&message);
            Polled::Nothing
        }
        Ok(_) => Polled::Nothing,
        Err(Error::Disconnected) if !reconnect.timeout.is_zero() => wait_for_return(remote, reconnect, warn),
        Err(e) => Polled::Lost(e.to_string()),
    }
}

/// Waits in steps of a second (so that `stop` is seen) until the remote is
/// back or the timeout has passed.
fn wait_for_return<T: Transport>(
    remote: &mut Wiimote<T>,
    reconnect: Reconnect<'_>,
    warn: &mut dyn FnMut(&str),
) -> Polled {
    let limit = reconnect.timeout.as_secs_f64();
    warn(&format!("the Wii Remote dropped out; waiting up to {limit} s for it to come back (press a button on it)"));
    (reconnect.away)(true);
    let polled = wait(remote, reconnect, warn);
    (reconnect.away)(false);
    polled
}

fn wait<T: Transport>(remote: &mut Wiimote<T>, reconnect: Reconnect<'_>, warn: &mut dyn FnMut(&str)) -> Polled {
    let limit = reconnect.timeout.as_secs_f64();
    let lost = remote.now();
    loop {
        let left = limit - (remote.now() - lost);
        if left <= 0.0 || reconnect.stop.load(Ordering::Relaxed) {
            return Polled::Lost(format!("the Wii Remote was disconnected and did not come back within {limit} s"));
        }
        match remote.reconnect(Duration::from_secs_f64(left.min(1.0))) {
            Ok(()) => {
                let gap = remote.now() - lost;
                warn(&format!("the Wii Remote is back after {gap:.1} s"));
                return Polled::Reconnected { gap };
            }
            Err(Error::Disconnected) => {}
            Err(e) => return Polled::Lost(e.to_string()),
        }
    }
}

/// The sample of an event, if it is one; a warning goes to stderr (for the
/// loops that only want samples, like `calibrate`'s).
pub fn sample_of(event: Option<Event>) -> Option<Sample> {
    match event {
        Some(Event::Sample(s)) => Some(s),
        Some(Event::Warning { message, .. }) => {
            warn_on_stderr(&message);
            None
        }
        _ => None,
    }
}

/// Prints a driver warning on stderr (headless runs).
pub fn warn_on_stderr(message: &str) {
    eprintln!("warning: {message}");
}

#[cfg(test)]
mod tests {
    use super::*;
    use wiimote::emulator::{Emulator, EmulatorConfig, Faults, motion};

    fn remote(faults: Faults) -> Wiimote<Emulator> {
        let config = EmulatorConfig { faults, ..EmulatorConfig::default() };
        Wiimote::connect(Emulator::new(config, motion::still()), wiimote::Config::default()).unwrap()
    }

    fn run(remote: &mut Wiimote<Emulator>, until: f64, reconnect: f64) -> (Vec<Polled>, Vec<String>) {
        let (mut got, mut warnings) = (Vec::new(), Vec::new());
        let stop = AtomicBool::new(false);
        let reconnect = Reconnect::new(Duration::from_secs_f64(reconnect), &stop);
        while remote.now() < until {
            let p = poll(remote, Duration::from_millis(20), reconnect, &mut |m| warnings.push(m.to_string()));
            let lost = matches!(p, Polled::Lost(_));
            got.push(p);
            if lost {
                break;
            }
        }
        (got, warnings)
    }

    #[test]
    fn warnings_reach_the_callback() {
        let mut r = remote(Faults { corrupt_accel_block: true, ..Faults::default() });
        let (_, warnings) = run(&mut r, 0.5, 30.0);
        assert!(warnings.iter().any(|m| m.contains("accelerometer calibration block is corrupt")), "{warnings:?}");
    }

    #[test]
    fn a_remote_back_within_the_timeout_carries_on() {
        let mut r = remote(Faults { disconnect_at: Some(1.0), reconnect_at: Some(5.0), ..Faults::default() });
        let (got, warnings) = run(&mut r, 7.0, 30.0);
        let gap = got.iter().find_map(|p| if let Polled::Reconnected { gap } = p { Some(*gap) } else { None });
        assert!(gap.is_some_and(|g| (3.9..4.3).contains(&g)), "{gap:?}");
        assert!(got.iter().filter_map(|p| if let Polled::Sample(s) = p { Some(s) } else { None }).any(|s| s.t > 6.0));
        assert!(warnings.iter().any(|m| m.contains("dropped out")) && warnings.iter().any(|m| m.contains("is back")));
    }

    #[test]
    fn the_stop_flag_ends_the_wait() {
        let mut r = remote(Faults { disconnect_at: Some(1.0), reconnect_at: Some(20.0), ..Faults::default() });
        let stop = AtomicBool::new(true);
        let reconnect = Reconnect::new(Duration::from_secs(30), &stop);
        let mut last = Polled::Nothing;
        while !matches!(last, Polled::Lost(_)) {
            last = poll(&mut r, Duration::from_millis(20), reconnect, &mut |_| {});
        }
        assert!(r.now() < 2.0, "stopped at once, not after waiting: {}", r.now());
    }

    #[test]
    fn a_remote_away_longer_is_lost_with_the_reason() {
        let mut r = remote(Faults { disconnect_at: Some(1.0), reconnect_at: Some(50.0), ..Faults::default() });
        let (got, _) = run(&mut r, 60.0, 30.0);
        assert!(matches!(got.last(), Some(Polled::Lost(m)) if m.contains("did not come back within 30 s")));
        let mut r = remote(Faults { disconnect_at: Some(1.0), reconnect_at: Some(2.0), ..Faults::default() });
        let (got, _) = run(&mut r, 5.0, 0.0);
        assert!(matches!(got.last(), Some(Polled::Lost(m)) if m.contains("disconnected")));
    }
}
