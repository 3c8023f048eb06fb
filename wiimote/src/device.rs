//! The driver: the handshake as an explicit state machine over a
//! [`Transport`], then streaming samples, with hot-plug of the extension
//! port, periodic re-probing of a missing MotionPlus, and a raw log of every
//! report read and sent (what a recording stores).

use std::collections::VecDeque;
use std::time::Duration;

use crate::calibration::{
    ACCEL_CALIBRATION_ADDRESS, CalibrationSource, MOTION_PLUS_CALIBRATION_ADDRESS, MOTION_PLUS_CALIBRATION_LEN,
    UserCalibration,
};
use crate::decoder::{DecodeCounters, Decoded, Decoder, Sample};
use crate::motion_plus::{self, MotionPlusId, MotionPlusMode};
use crate::protocol::{AddressSpace, MAX_REPORT_LEN, OutputReport, RemoteError, StatusReport, id, mode};
use crate::transport::Transport;
use crate::{Error, Result};

/// Driver settings, with the defaults a real remote needs.
#[derive(Debug, Clone)]
pub struct Config {
    /// How long to wait for the answer to one request (default 250 ms; a
    /// remote answers in 10–30 ms).
    pub request_timeout: Duration,
    /// How many times a request is sent before giving up (default 4).
    pub attempts: u32,
    /// Look for and activate a MotionPlus (default true).
    pub use_motion_plus: bool,
    /// Seconds between probes for a MotionPlus that is missing (default 3).
    pub reprobe_interval: f64,
    /// Seconds without a valid gyro frame after which an active MotionPlus
    /// counts as missing (default 0.5).
    pub motion_plus_timeout: f64,
    /// Seconds to wait after the activation write before checking the
    /// identifier (default 0.03; activation takes about 20 ms).
    pub activation_wait: f64,
    /// Identifier checks per activation attempt (default 6).
    pub activation_checks: u32,
    /// Activation attempts before running without gyro (default 3).
    pub activation_attempts: u32,
    /// Player LEDs to light while streaming (default LED 1); they blink
    /// during a set-up that takes longer than `blink_period`.
    pub leds: u8,
    /// Seconds between LED toggles during set-up (default 0.25).
    pub blink_period: f64,
    /// Seconds of rumble once connected (default 0.15; 0 for none).
    pub connect_rumble: f64,
    /// Seconds between battery reads (default 10).
    pub battery_interval: f64,
    /// The user's calibration (`chahan calibrate`), overriding the factory
    /// accelerometer values.
    pub user_calibration: Option<UserCalibration>,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            request_timeout: Duration::from_millis(250),
            attempts: 4,
            use_motion_plus: true,
            reprobe_interval: 3.0,
            motion_plus_timeout: 0.5,
            activation_wait: 0.03,
            activation_checks: 6,
            activation_attempts: 3,
            leds: 0b0001,
            blink_period: 0.25,
            connect_rumble: 0.15,
            battery_interval: 10.0,
            user_calibration: None,
        }
    }
}

/// The MotionPlus as the driver sees it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MotionPlusState {
    /// None found (yet): accelerometer only. Re-probed periodically.
    Absent,
    /// Active and sending frames.
    Active(MotionPlusMode),
    /// Was there or failed to activate; re-probed periodically.
    Missing,
}

/// Which way a raw report went.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Remote → host (input report).
    In,
    /// Host → remote (output report).
    Out,
}

/// One report exactly as read or sent, with the host time.
#[derive(Debug, Clone, PartialEq)]
pub struct RawReport {
    /// Transport clock, seconds.
    pub t: f64,
    /// In or out.
    pub direction: Direction,
    /// The bytes, report id first.
    pub bytes: Vec<u8>,
}

/// What the driver tells its user.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Event {
    /// A data report.
    Sample(Sample),
    /// A status report (battery, extension flag).
    Status {
        /// Transport clock, seconds.
        t: f64,
        /// The report.
        report: StatusReport,
    },
    /// The MotionPlus state changed.
    MotionPlus {
        /// Transport clock, seconds.
        t: f64,
        /// The new state.
        state: MotionPlusState,
    },
    /// The remote came back after dropping out, and was set up anew.
    Reconnected {
        /// Transport clock, seconds.
        t: f64,
        /// Seconds it was away.
        gap: f64,
    },
    /// Something the user should know (a fallback taken, a retry exhausted).
    Warning {
        /// Transport clock, seconds.
        t: f64,
        /// One sentence.
        message: String,
    },
}

/// What the handshake learnt: everything a recording's header needs.
#[derive(Debug, Clone, PartialEq)]
pub struct DeviceInfo {
    /// The 10-byte block at EEPROM 0x0016 as read (nominal-valued block if unreadable).
    pub accel_block: Vec<u8>,
    /// Which accelerometer calibration is in use.
    pub accel_source: CalibrationSource,
    /// The 32 bytes at 0xA60020, if a MotionPlus was found.
    pub motion_plus_block: Option<Vec<u8>>,
    /// Which gyro calibration is in use.
    pub motion_plus_source: CalibrationSource,
    /// Last battery level.
    pub battery: Option<u8>,
    /// Extension flag of the last status report.
    pub extension: bool,
}

/// The steps of the set-up, one state each. [`Wiimote::connect`] runs them
/// from `RequestStatus`; a hot-plug or a re-probe runs them from
/// `ProbeMotionPlus`; any other status report only repeats `SetReportingMode`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Setup {
    RequestStatus,
    ReadAccelCalibration,
    ProbeMotionPlus,
    ReadMotionPlusCalibration,
    ActivateMotionPlus { mode: MotionPlusMode, attempt: u32 },
    VerifyMotionPlus { mode: MotionPlusMode, attempt: u32, check: u32 },
    InitExtension,
    SetReportingMode,
    Done,
}

/// What a probing register read found.
enum Probe {
    /// Six bytes came back.
    Found(Vec<u8>),
    /// The remote answered that nothing is there (NACK, no such address).
    Nothing,
    /// No answer (timeout) or busy: nothing may be concluded, so nothing may
    /// be written (a 0x55 to 0xA400F0 would deactivate an active MotionPlus).
    NoAnswer,
}

/// Whether a NACK answer is worth asking again.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum OnNack {
    Retry,
    Fail,
}

/// How a reply handler judged one report.
enum Reply<R> {
    NotMine,
    Partial,
    Done(R),
    Refused(RemoteError),
}

/// A connected remote.
pub struct Wiimote<T: Transport> {
    transport: T,
    config: Config,
    decoder: Decoder,
    info: DeviceInfo,
    motion_plus: MotionPlusState,
    rumble: bool,
    events: VecDeque<Event>,
    raw: Vec<RawReport>,
    pending: Option<Setup>,
    in_setup: bool,
    next_probe: f64,
    last_gyro: f64,
    warned_passthrough: bool,
    warned_battery: bool,
    next_battery: f64,
    leds_lit: bool,
    next_blink: f64,
    user_rumble: bool,
    rumble_off_at: Option<f64>,
}

impl<T: Transport> Wiimote<T> {
    /// Runs the whole handshake: status, factory calibration, MotionPlus
    /// detection, calibration and activation (or plain extension
    /// initialisation), reporting mode. Every wait has a timeout.
    pub fn connect(transport: T, config: Config) -> Result<Self> {
        let decoder = Decoder::new(&[], None, config.user_calibration.as_ref());
        let mut w = Self {
            transport,
            decoder,
            info: DeviceInfo {
                accel_block: Vec::new(),
                accel_source: CalibrationSource::Nominal,
                motion_plus_block: None,
                motion_plus_source: CalibrationSource::Nominal,
                battery: None,
                extension: false,
            },
            motion_plus: MotionPlusState::Absent,
            rumble: false,
            events: VecDeque::new(),
            raw: Vec::new(),
            pending: None,
            in_setup: false,
            next_probe: 0.0,
            last_gyro: 0.0,
            warned_passthrough: false,
            warned_battery: false,
            next_battery: 0.0,
            leds_lit: false,
            next_blink: 0.0,
            user_rumble: false,
            rumble_off_at: None,
            config,
        };
        w.pass_on_notices();
        w.run_setup(Setup::RequestStatus)?;
        w.rumble_pulse()?;
        Ok(w)
    }

    /// After [`Error::Disconnected`]: waits up to `timeout` for the remote to
    /// come back ([`Transport::reopen`], tried every second), then sets it
    /// up anew and queues [`Event::Reconnected`]. [`Error::Disconnected`] if
    /// it did not come back in time.
    pub fn reconnect(&mut self, timeout: Duration) -> Result<()> {
        let lost = self.transport.now();
        let give_up = lost + timeout.as_secs_f64();
        loop {
            let Some(left) = self.left_until(give_up) else { return Err(Error::Disconnected) };
            match self.transport.reopen(left.min(Duration::from_secs(1))) {
                Ok(()) => break,
                Err(Error::Disconnected) => {}
                Err(e) => return Err(e),
            }
        }
        self.pass_on_notices();
        self.pending = None;
        self.leds_lit = false;
        self.set_motion_plus(MotionPlusState::Absent);
        self.run_setup(Setup::RequestStatus)?;
        self.rumble_pulse()?;
        let t = self.transport.now();
        self.events.push_back(Event::Reconnected { t, gap: t - lost });
        Ok(())
    }

    /// What the handshake learnt.
    pub fn info(&self) -> &DeviceInfo {
        &self.info
    }

    /// The MotionPlus state.
    pub fn motion_plus(&self) -> MotionPlusState {
        self.motion_plus
    }

    /// The decoder's skip counters.
    pub fn counters(&self) -> DecodeCounters {
        self.decoder.counters()
    }

    /// The transport's clock, seconds.
    pub fn now(&self) -> f64 {
        self.transport.now()
    }

    /// The transport (the emulator, in tests).
    pub fn transport_mut(&mut self) -> &mut T {
        &mut self.transport
    }

    /// Every report read and sent since the last call, in order.
    pub fn take_raw(&mut self) -> Vec<RawReport> {
        std::mem::take(&mut self.raw)
    }

    /// Turns rumble on or off (carried in every output report from now on).
    pub fn set_rumble(&mut self, on: bool) -> Result<()> {
        self.user_rumble = on;
        self.rumble_off_at = None;
        self.rumble = on;
        self.send(&OutputReport::Leds(self.config.leds))
    }

    /// The transport's notices (e.g. the kernel driver bound), as warnings.
    fn pass_on_notices(&mut self) {
        for n in self.transport.take_notices() {
            self.warn(&n);
        }
    }

    /// The short rumble that says "connected" (`Config::connect_rumble`).
    fn rumble_pulse(&mut self) -> Result<()> {
        if self.config.connect_rumble <= 0.0 || self.user_rumble {
            return Ok(());
        }
        self.rumble = true;
        self.rumble_off_at = Some(self.transport.now() + self.config.connect_rumble);
        self.send(&OutputReport::Leds(self.config.leds))
    }

    /// Ends the connection rumble and asks for the battery level when due.
    fn housekeeping(&mut self, now: f64) -> Result<()> {
        if self.rumble_off_at.is_some_and(|t| now >= t) {
            self.rumble_off_at = None;
            self.rumble = self.user_rumble;
            self.send(&OutputReport::Leds(self.config.leds))?;
        }
        if now >= self.next_battery {
            self.next_battery = now + self.config.battery_interval;
            self.send(&OutputReport::StatusRequest)?;
        }
        Ok(())
    }

    /// During set-up: toggles the LEDs every `blink_period`; at its end they
    /// are lit steadily.
    fn blink(&mut self, done: bool) -> Result<()> {
        let now = self.transport.now();
        if done {
            if !self.leds_lit {
                self.leds_lit = true;
                self.send(&OutputReport::Leds(self.config.leds))?;
            }
        } else if now >= self.next_blink {
            self.next_blink = now + self.config.blink_period;
            self.leds_lit = !self.leds_lit;
            self.send(&OutputReport::Leds(if self.leds_lit { self.config.leds } else { 0 }))?;
        }
        Ok(())
    }

    /// The next event, waiting at most `timeout`. `Ok(None)` when nothing
    /// came; [`Error::Disconnected`] when the remote is gone.
    pub fn poll(&mut self, timeout: Duration) -> Result<Option<Event>> {
        if let Some(e) = self.events.pop_front() {
            return Ok(Some(e));
        }
        self.maintain()?;
        if self.events.is_empty() {
            if let Some(d) = self.read_one(timeout)? {
                self.handle_background(d);
            }
        }
        Ok(self.events.pop_front())
    }

    /// Work between reads: a set-up asked for by a status report, the
    /// MotionPlus watchdog, and the periodic re-probe.
    fn maintain(&mut self) -> Result<()> {
        let now = self.transport.now();
        self.housekeeping(now)?;
        if let MotionPlusState::Active(_) = self.motion_plus {
            if now - self.last_gyro > self.config.motion_plus_timeout {
                self.set_motion_plus(MotionPlusState::Missing);
                self.warn("the MotionPlus stopped sending gyro data; looking for it again");
                self.next_probe = now;
            }
        }
        let probe_due = self.config.use_motion_plus
            && !matches!(self.motion_plus, MotionPlusState::Active(_))
            && now >= self.next_probe;
        if probe_due && self.pending.is_none() {
            self.pending = Some(Setup::ProbeMotionPlus);
        }
        if let Some(start) = self.pending.take() {
            self.run_setup(start)?;
        }
        Ok(())
    }

    fn run_setup(&mut self, mut state: Setup) -> Result<()> {
        self.in_setup = true;
        let result = loop {
            if let Err(e) = self.blink(state == Setup::Done) {
                break Err(e);
            }
            if state == Setup::Done {
                break Ok(());
            }
            match self.advance(state) {
                Ok(next) => state = next,
                Err(e) => break Err(e),
            }
        };
        self.in_setup = false;
        result
    }

    /// One step of the set-up.
    fn advance(&mut self, state: Setup) -> Result<Setup> {
        Ok(match state {
            Setup::RequestStatus => {
                let s = self.request_status()?;
                self.next_battery = self.transport.now() + self.config.battery_interval;
                self.info.extension = s.extension;
                Setup::ReadAccelCalibration
            }
            Setup::ReadAccelCalibration => {
                self.read_accel_calibration()?;
                if self.config.use_motion_plus { Setup::ProbeMotionPlus } else { Setup::InitExtension }
            }
            Setup::ProbeMotionPlus => self.probe_motion_plus()?,
            Setup::ReadMotionPlusCalibration => {
                self.read_motion_plus_calibration()?;
                let mode = self.passthrough_mode()?;
                Setup::ActivateMotionPlus { mode, attempt: 1 }
            }
            Setup::ActivateMotionPlus { mode, attempt } => {
                let written = self
                    .write_register(motion_plus::INIT_ADDRESS, &[0x55])
                    .and_then(|()| self.write_register(motion_plus::ACTIVATE_ADDRESS, &[mode.activation_byte()]));
                match written {
                    Ok(()) => Setup::VerifyMotionPlus { mode, attempt, check: 1 },
                    Err(e) => self.give_up_motion_plus(e)?,
                }
            }
            Setup::VerifyMotionPlus { mode, attempt, check } => self.verify_motion_plus(mode, attempt, check)?,
            Setup::InitExtension => {
                if self.info.extension {
                    // The unencrypted initialisation of a plain extension.
                    let written =
                        self.write_register(0xA400F0, &[0x55]).and_then(|()| self.write_register(0xA400FB, &[0x00]));
                    if let Err(e) = written {
                        fatal(e)?;
                        self.warn("the extension did not answer its initialisation; ignoring it");
                    }
                }
                Setup::SetReportingMode
            }
            Setup::SetReportingMode => {
                let m = match self.motion_plus {
                    MotionPlusState::Active(_) => mode::BUTTONS_ACCEL_EXT16,
                    _ if self.info.extension => mode::BUTTONS_ACCEL_EXT16,
                    _ => mode::BUTTONS_ACCEL,
                };
                self.send(&OutputReport::ReportingMode { continuous: true, mode: m })?;
                Setup::Done
            }
            Setup::Done => Setup::Done,
        })
    }

    fn read_accel_calibration(&mut self) -> Result<()> {
        match self.read_memory(AddressSpace::Eeprom, ACCEL_CALIBRATION_ADDRESS, 20, OnNack::Retry) {
            Ok(bytes) => {
                self.decoder = Decoder::new(&bytes, None, self.config.user_calibration.as_ref());
                let (_, source) = self.decoder.accel_calibration();
                self.info.accel_source = source;
                self.info.accel_block = bytes[..10].to_vec();
                if source == CalibrationSource::FactoryCopy {
                    self.warn("the accelerometer calibration block is corrupt; using its copy");
                } else if source == CalibrationSource::Nominal {
                    self.warn("both accelerometer calibration blocks are corrupt; using nominal values");
                }
            }
            Err(e @ (Error::Disconnected | Error::Hid { .. })) => return Err(e),
            Err(e) => {
                self.warn(&format!("could not read the accelerometer calibration ({e}); using nominal values"));
                self.info.accel_block = nominal_accel_block().to_vec();
                self.info.accel_source = self.decoder.accel_calibration().1;
            }
        }
        Ok(())
    }

    /// Looks for an inactive MotionPlus at 0xA600FA, then for an active one at
    /// 0xA400FA. A read that got no answer or a busy one stops the probe
    /// there without any write (it is tried again at the next re-probe).
    fn probe_motion_plus(&mut self) -> Result<Setup> {
        self.next_probe = self.transport.now() + self.config.reprobe_interval;
        match self.probe(motion_plus::INACTIVE_ID_ADDRESS)? {
            Probe::Found(id) if MotionPlusId::parse(&id).is_some_and(|m| m.active.is_none()) => {
                return Ok(Setup::ReadMotionPlusCalibration);
            }
            Probe::NoAnswer => return Ok(Setup::SetReportingMode),
            Probe::Found(_) | Probe::Nothing => {}
        }
        match self.probe(motion_plus::ACTIVE_ID_ADDRESS)? {
            Probe::Found(id) => {
                if let Some(mode) = MotionPlusMode::from_active_id(&id) {
                    self.mark_active(mode);
                    return Ok(Setup::SetReportingMode);
                }
            }
            Probe::Nothing => {}
            Probe::NoAnswer => return Ok(Setup::SetReportingMode),
        }
        if matches!(self.motion_plus, MotionPlusState::Active(_)) {
            self.set_motion_plus(MotionPlusState::Missing);
        }
        Ok(Setup::InitExtension)
    }

    /// The mode to activate an inactive MotionPlus in: standalone with the
    /// port free; with an extension plugged into it, that extension (visible
    /// at 0xA4 while the MotionPlus is inactive, so initialising it cannot
    /// deactivate anything) is identified: a Classic Controller gets 0x07,
    /// anything else (a Nunchuk) 0x05.
    fn passthrough_mode(&mut self) -> Result<MotionPlusMode> {
        if !self.info.extension {
            return Ok(MotionPlusMode::Standalone);
        }
        let initialised = self.write_register(0xA400F0, &[0x55]).and_then(|()| self.write_register(0xA400FB, &[0x00]));
        if let Err(e) = initialised {
            fatal(e)?;
            return Ok(MotionPlusMode::NunchukPassthrough);
        }
        Ok(match self.probe(motion_plus::ACTIVE_ID_ADDRESS)? {
            Probe::Found(id) if id.get(4..6) == Some(&[0x01, 0x01][..]) => MotionPlusMode::ClassicPassthrough,
            _ => MotionPlusMode::NunchukPassthrough,
        })
    }

    fn read_motion_plus_calibration(&mut self) -> Result<()> {
        let read = self.read_memory(
            AddressSpace::Register,
            MOTION_PLUS_CALIBRATION_ADDRESS,
            MOTION_PLUS_CALIBRATION_LEN as u16,
            OnNack::Retry,
        );
        match read {
            Ok(block) => {
                self.decoder.set_motion_plus_block(&block);
                self.info.motion_plus_source = self.decoder.motion_plus_calibration().1;
                match self.info.motion_plus_source {
                    CalibrationSource::Nominal => self.warn(
                        "the MotionPlus calibration block is implausible (a zero scale, or values no real unit has); using nominal gyro constants",
                    ),
                    CalibrationSource::FactoryUnverified => self.warn(
                        "the MotionPlus calibration block fails its CRC but its values are plausible; using it",
                    ),
                    _ => {}
                }
                self.info.motion_plus_block = Some(block);
            }
            Err(e @ (Error::Disconnected | Error::Hid { .. })) => return Err(e),
            Err(e) => self.warn(&format!("could not read the MotionPlus calibration ({e}); using nominal values")),
        }
        Ok(())
    }

    fn verify_motion_plus(&mut self, mode: MotionPlusMode, attempt: u32, check: u32) -> Result<Setup> {
        self.wait(self.config.activation_wait)?;
        let id = self.read_optional(motion_plus::ACTIVE_ID_ADDRESS, 6)?;
        if id.as_deref().and_then(MotionPlusMode::from_active_id) == Some(mode) {
            self.mark_active(mode);
            return Ok(Setup::SetReportingMode);
        }
        Ok(if check < self.config.activation_checks {
            Setup::VerifyMotionPlus { mode, attempt, check: check + 1 }
        } else if attempt < self.config.activation_attempts {
            Setup::ActivateMotionPlus { mode, attempt: attempt + 1 }
        } else {
            self.warn("the MotionPlus did not activate; continuing with the accelerometer only");
            self.set_motion_plus(MotionPlusState::Missing);
            Setup::SetReportingMode
        })
    }

    /// A MotionPlus write failed: carry on without gyro (re-probed later),
    /// unless the link itself is gone.
    fn give_up_motion_plus(&mut self, e: Error) -> Result<Setup> {
        let message =
            format!("the MotionPlus did not answer its activation ({e}); continuing with the accelerometer only");
        fatal(e)?;
        self.warn(&message);
        self.set_motion_plus(MotionPlusState::Missing);
        Ok(Setup::SetReportingMode)
    }

    fn mark_active(&mut self, mode: MotionPlusMode) {
        self.last_gyro = self.transport.now();
        self.set_motion_plus(MotionPlusState::Active(mode));
    }

    fn set_motion_plus(&mut self, state: MotionPlusState) {
        if self.motion_plus != state {
            self.motion_plus = state;
            let t = self.transport.now();
            self.events.push_back(Event::MotionPlus { t, state });
        }
    }

    fn warn(&mut self, message: &str) {
        let t = self.transport.now();
        self.events.push_back(Event::Warning { t, message: message.to_string() });
    }

    /// Handles a report that is not the answer being waited for.
    fn handle_background(&mut self, d: Decoded) {
        match d {
            Decoded::Sample(s) => {
                if s.gyro.is_some() {
                    self.last_gyro = s.t;
                }
                self.check_passthrough(&s);
                self.events.push_back(Event::Sample(s));
            }
            Decoded::Status(report) => {
                let t = self.transport.now();
                self.info.battery = Some(report.battery);
                self.check_battery(&report);
                let changed = report.extension != self.info.extension;
                self.info.extension = report.extension;
                self.events.push_back(Event::Status { t, report });
                if !self.in_setup {
                    // The remote stops data reporting after every status report.
                    let next = if changed { Setup::ProbeMotionPlus } else { Setup::SetReportingMode };
                    if self.pending != Some(Setup::ProbeMotionPlus) {
                        self.pending = Some(next);
                    }
                }
            }
            Decoded::ReadData(_) | Decoded::Ack(_) => {}
        }
    }

    /// Warns once when the remote says its battery is low (again after it
    /// recovered, e.g. new batteries).
    fn check_battery(&mut self, report: &StatusReport) {
        if report.battery_low && !self.warned_battery {
            self.warned_battery = true;
            self.warn(&format!(
                "the Wii Remote's battery is low ({} %); replace the batteries soon",
                battery_percent(report.battery)
            ));
        } else if !report.battery_low {
            self.warned_battery = false;
        }
    }

    fn check_passthrough(&mut self, s: &Sample) {
        let plugged =
            s.motion_plus_extension && self.motion_plus == MotionPlusState::Active(MotionPlusMode::Standalone);
        if plugged && !self.warned_passthrough {
            self.warned_passthrough = true;
            self.warn(
                "an extension was plugged into the MotionPlus; reconnect the remote to use it in passthrough mode",
            );
        }
    }

    // ---- requests -------------------------------------------------------

    fn send(&mut self, report: &OutputReport) -> Result<()> {
        let bytes = report.encode(self.rumble);
        self.transport.write(&bytes)?;
        let t = self.transport.now();
        self.raw.push(RawReport { t, direction: Direction::Out, bytes });
        Ok(())
    }

    /// Reads one report and decodes it; `None` on timeout or a skipped report.
    fn read_one(&mut self, timeout: Duration) -> Result<Option<Decoded>> {
        let mut buf = [0u8; MAX_REPORT_LEN + 10];
        let n = self.transport.read(&mut buf, timeout)?;
        if n == 0 {
            return Ok(None);
        }
        let t = self.transport.now();
        let bytes = buf[..n.min(buf.len())].to_vec();
        let decoded = self.decoder.feed(t, &bytes);
        self.raw.push(RawReport { t, direction: Direction::In, bytes });
        Ok(decoded)
    }

    /// The time left until `deadline` (transport clock), or `None` once
    /// less than a microsecond is left (so rounding can never spin).
    fn left_until(&self, deadline: f64) -> Option<Duration> {
        let left = deadline - self.transport.now();
        (left >= 1e-6).then(|| Duration::from_secs_f64(left))
    }

    /// Lets time pass while handling what arrives.
    fn wait(&mut self, seconds: f64) -> Result<()> {
        let until = self.transport.now() + seconds;
        while let Some(left) = self.left_until(until) {
            if let Some(d) = self.read_one(left)? {
                self.handle_background(d);
            }
        }
        Ok(())
    }

    /// Sends `request` and waits for the reply `judge` accepts, handling
    /// everything else that arrives meanwhile; re-sends on timeout and on
    /// busy, up to `attempts` times.
    fn transact<R>(
        &mut self,
        what: &str,
        request: &OutputReport,
        on_nack: OnNack,
        mut judge: impl FnMut(&Decoded) -> Reply<R>,
    ) -> Result<R> {
        let timeout = self.config.request_timeout;
        let attempts = self.config.attempts.max(1);
        let mut last_refusal = None;
        for _ in 0..attempts {
            self.send(request)?;
            let deadline = self.transport.now() + timeout.as_secs_f64();
            while let Some(left) = self.left_until(deadline) {
                let Some(d) = self.read_one(left)? else { continue };
                match judge(&d) {
                    Reply::Done(r) => return Ok(r),
                    Reply::Partial => {}
                    Reply::Refused(code @ RemoteError::Busy) => {
                        last_refusal = Some(code);
                        break;
                    }
                    Reply::Refused(code @ RemoteError::Nack) if on_nack == OnNack::Retry => {
                        last_refusal = Some(code);
                        break;
                    }
                    Reply::Refused(code) => return Err(Error::Remote { what: what.to_string(), code }),
                    Reply::NotMine => self.handle_background(d),
                }
            }
        }
        match last_refusal {
            Some(code) => Err(Error::Remote { what: what.to_string(), code }),
            None => Err(Error::Timeout { what: what.to_string(), timeout, attempts }),
        }
    }

    fn request_status(&mut self) -> Result<StatusReport> {
        let status = self.transact("a status request", &OutputReport::StatusRequest, OnNack::Fail, |d| match d {
            Decoded::Status(s) => Reply::Done(*s),
            _ => Reply::NotMine,
        })?;
        self.info.battery = Some(status.battery);
        let t = self.transport.now();
        self.events.push_back(Event::Status { t, report: status });
        Ok(status)
    }

    /// Reads `size` bytes; answers arrive in 0x21 reports of up to 16 bytes,
    /// matched by their address.
    fn read_memory(&mut self, space: AddressSpace, address: u32, size: u16, on_nack: OnNack) -> Result<Vec<u8>> {
        let what = format!("a read of {size} bytes at 0x{address:06x}");
        let request = OutputReport::ReadMemory { space, address, size };
        let mut data = Vec::with_capacity(usize::from(size));
        self.transact(&what, &request, on_nack, |d| {
            let Decoded::ReadData(r) = d else { return Reply::NotMine };
            if r.offset == address as u16 {
                data.clear(); // the first packet, possibly of a re-sent request
            }
            if r.offset != (address as u16).wrapping_add(data.len() as u16) {
                return Reply::NotMine;
            }
            if let Some(code) = r.error {
                return Reply::Refused(code);
            }
            data.extend_from_slice(r.bytes());
            if data.len() >= usize::from(size) {
                data.truncate(usize::from(size));
                Reply::Done(std::mem::take(&mut data))
            } else {
                Reply::Partial
            }
        })
    }

    /// A 6-byte identifier read, telling "nothing there" from "no answer".
    fn probe(&mut self, address: u32) -> Result<Probe> {
        match self.read_memory(AddressSpace::Register, address, 6, OnNack::Fail) {
            Ok(b) => Ok(Probe::Found(b)),
            Err(Error::Remote {
                code: RemoteError::Nack | RemoteError::BadAddress | RemoteError::InvalidSpace,
                ..
            }) => Ok(Probe::Nothing),
            Err(Error::Timeout { .. } | Error::Remote { .. }) => Ok(Probe::NoAnswer),
            Err(e) => Err(e),
        }
    }

    /// A register read where "nothing there" (NACK, bad address) is an answer.
    fn read_optional(&mut self, address: u32, size: u16) -> Result<Option<Vec<u8>>> {
        match self.read_memory(AddressSpace::Register, address, size, OnNack::Fail) {
            Ok(b) => Ok(Some(b)),
            Err(Error::Remote { code: RemoteError::Nack | RemoteError::BadAddress, .. }) => Ok(None),
            Err(Error::Timeout { .. } | Error::Remote { .. }) => Ok(None),
            Err(e) => Err(e),
        }
    }

    fn write_register(&mut self, address: u32, data: &[u8]) -> Result<()> {
        let what = format!("a write to 0x{address:06x}");
        let request = OutputReport::WriteMemory { space: AddressSpace::Register, address, data: data.to_vec() };
        self.transact(&what, &request, OnNack::Fail, |d| match d {
            Decoded::Ack(a) if a.report == id::WRITE_MEMORY => match a.error {
                None => Reply::Done(()),
                Some(code) => Reply::Refused(code),
            },
            _ => Reply::NotMine,
        })
    }
}

/// Passes on the errors no retry can mend (the link is gone); swallows the rest.
fn fatal(e: Error) -> Result<()> {
    match e {
        Error::Disconnected | Error::Hid { .. } => Err(e),
        _ => Ok(()),
    }
}

/// A battery level as a percentage of what a fresh set reads (0xC8).
pub fn battery_percent(level: u8) -> u32 {
    (u32::from(level) * 100 / 0xC8).min(100)
}

/// A factory-format block holding the nominal values (for a recording's
/// header when the real block could not be read).
pub fn nominal_accel_block() -> [u8; 10] {
    crate::calibration::AccelCalibration::encode_block([512; 3], [616; 3])
}
