//! A software Wii Remote with MotionPlus that speaks the protocol byte for
//! byte: EEPROM and register memory with valid calibration blocks, the
//! MotionPlus activation with its delay and identifier change, status
//! reports on extension changes, and continuous data at 100 Hz in the
//! requested mode, driven by a [`MotionSource`] with 10-/14-bit
//! quantisation, noise, per-unit bias, accelerometer clipping and the
//! slow/fast gyro range switch. [`Faults`] injects what real links do.
//!
//! Its clock is virtual by default (time jumps to the next report, so tests
//! run as fast as the CPU allows) or real time ([`Pacing::RealTime`]).

pub mod motion;

use std::collections::VecDeque;
use std::time::{Duration, Instant};

use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::calibration::{AccelCalibration, G, MotionPlusCalibration};
use crate::motion_plus::{self, GyroFrame, MotionPlusMode};
use crate::protocol::{self, AddressSpace, OutputReport, RemoteError, data_layout, encode_core, id};
use crate::transport::Transport;
use crate::{Error, Result};
pub use motion::{MotionSample, MotionSource, Trajectory};

/// How the emulator's clock runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pacing {
    /// Time jumps to the next event: as fast as possible, deterministic.
    Virtual,
    /// Real time: reads sleep until the next report is due.
    RealTime,
}

/// Faults to inject.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Faults {
    /// Probability that a data report is lost.
    pub drop_rate: f64,
    /// The next N memory reads are answered with NACK (code 7).
    pub nack_reads: u32,
    /// The next N memory reads get no answer at all.
    pub silent_reads: u32,
    /// The next N writes are answered busy (code 4).
    pub busy_writes: u32,
    /// The MotionPlus ignores this many activation writes.
    pub ignored_activations: u32,
    /// The first accelerometer block's checksum is wrong.
    pub corrupt_accel_block: bool,
    /// The copy's checksum is wrong too.
    pub corrupt_accel_copy: bool,
    /// The MotionPlus block's CRC is wrong.
    pub corrupt_motion_plus_block: bool,
    /// The MotionPlus is pulled out at this time, seconds.
    pub unplug_at: Option<f64>,
    /// … and put back at this time.
    pub replug_at: Option<f64>,
    /// The link is lost at this time.
    pub disconnect_at: Option<f64>,
}

/// The emulated unit: calibration, sensor imperfections, timing.
#[derive(Debug, Clone, PartialEq)]
pub struct EmulatorConfig {
    /// Seed of the noise and drop generator.
    pub seed: u64,
    /// A MotionPlus is plugged in.
    pub motion_plus: bool,
    /// A Nunchuk is plugged in (into the MotionPlus, if there is one).
    pub nunchuk: bool,
    /// Product id reported (0x0306 or 0x0330).
    pub product_id: u16,
    /// Accelerometer raw zero-g readings.
    pub accel_zero: [u16; 3],
    /// Accelerometer raw 1 g readings.
    pub accel_one_g: [u16; 3],
    /// Accelerometer range, g (the ADXL330 clips at about 3.4 g).
    pub accel_range_g: f64,
    /// Accelerometer noise, g (standard deviation).
    pub accel_noise_g: f64,
    /// The MotionPlus calibration block's contents.
    pub gyro_calibration: MotionPlusCalibration,
    /// The unit's true zero-rate offset in the remote frame, rad/s (a real
    /// MotionPlus sits several °/s away from its block's zero).
    pub gyro_bias: [f64; 3],
    /// Gyro noise, rad/s (standard deviation).
    pub gyro_noise: f64,
    /// Rates above this (°/s, per axis) are sent in the fast range.
    pub fast_above_dps: f64,
    /// Seconds between data reports (0.01: 100 Hz).
    pub report_period: f64,
    /// Seconds from a request to its answer.
    pub latency: f64,
    /// Seconds from the activation write to the active MotionPlus.
    pub activation_delay: f64,
    /// Battery level, 0–255.
    pub battery: u8,
    /// Faults to inject.
    pub faults: Faults,
}

impl Default for EmulatorConfig {
    fn default() -> Self {
        let mut gyro = MotionPlusCalibration::NOMINAL;
        gyro.slow.zero = [32768.0 + 120.0, 32768.0 - 88.0, 32768.0 + 36.0];
        gyro.fast.zero = gyro.slow.zero;
        Self {
            seed: 1,
            motion_plus: true,
            nunchuk: false,
            product_id: protocol::PRODUCT_RVL_CNT_01,
            accel_zero: [514, 510, 518],
            accel_one_g: [618, 613, 621],
            accel_range_g: 3.4,
            accel_noise_g: 0.004,
            gyro_calibration: gyro,
            gyro_bias: [3.1f64.to_radians(), -2.2f64.to_radians(), 4.0f64.to_radians()],
            gyro_noise: 0.25f64.to_radians(),
            fast_above_dps: 380.0,
            report_period: 0.01,
            latency: 0.008,
            activation_delay: 0.02,
            battery: 0xc0,
            faults: Faults::default(),
        }
    }
}

impl EmulatorConfig {
    /// The same unit with no noise (for exact round-trip tests).
    pub fn noiseless() -> Self {
        Self { accel_noise_g: 0.0, gyro_noise: 0.0, ..Self::default() }
    }
}

/// The MotionPlus's life cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
enum MotionPlusPhase {
    Unplugged,
    Inactive { initialised: bool },
    Activating { mode: MotionPlusMode, at: f64 },
    Active(MotionPlusMode),
}

/// The emulated remote. Implements [`Transport`].
pub struct Emulator {
    config: EmulatorConfig,
    motion: Box<dyn MotionSource>,
    pacing: Pacing,
    started: Instant,
    clock: f64,
    rng: ChaCha8Rng,
    outbox: VecDeque<(f64, Vec<u8>)>,
    reporting: Option<u8>,
    next_data: f64,
    eeprom: Vec<u8>,
    motion_plus: MotionPlusPhase,
    mp_registers: [u8; 256],
    nunchuk_frame_next: bool,
    leds: u8,
    rumble: bool,
    disconnected: bool,
    faults: Faults,
    reports_sent: u64,
    reports_dropped: u64,
}

impl Emulator {
    /// An emulated remote driven by `motion`, on a virtual clock.
    pub fn new(config: EmulatorConfig, motion: impl MotionSource + 'static) -> Self {
        let mut eeprom = vec![0u8; 0x1700];
        let block = AccelCalibration::encode_block(config.accel_zero, config.accel_one_g);
        eeprom[0x16..0x20].copy_from_slice(&block);
        eeprom[0x20..0x2a].copy_from_slice(&block);
        if config.faults.corrupt_accel_block {
            eeprom[0x16 + 9] ^= 0x5a;
        }
        if config.faults.corrupt_accel_copy {
            eeprom[0x20 + 9] ^= 0x5a;
        }
        let mut mp_registers = [0u8; 256];
        let mut cal = config.gyro_calibration.encode_block([0x0b, 0xe9]);
        if config.faults.corrupt_motion_plus_block {
            cal[0x1f] ^= 0xff;
        }
        mp_registers[0x20..0x40].copy_from_slice(&cal);
        mp_registers[0xfa..].copy_from_slice(&motion_plus::INACTIVE_ID);
        let motion_plus = if config.motion_plus {
            MotionPlusPhase::Inactive { initialised: false }
        } else {
            MotionPlusPhase::Unplugged
        };
        Self {
            rng: ChaCha8Rng::seed_from_u64(config.seed),
            faults: config.faults.clone(),
            config,
            motion: Box::new(motion),
            pacing: Pacing::Virtual,
            started: Instant::now(),
            clock: 0.0,
            outbox: VecDeque::new(),
            reporting: None,
            next_data: 0.0,
            eeprom,
            motion_plus,
            mp_registers,
            nunchuk_frame_next: false,
            leds: 0,
            rumble: false,
            disconnected: false,
            reports_sent: 0,
            reports_dropped: 0,
        }
    }

    /// Runs on the real clock instead of the virtual one.
    pub fn with_pacing(mut self, pacing: Pacing) -> Self {
        self.pacing = pacing;
        self.started = Instant::now();
        self
    }

    /// The unit's configuration.
    pub fn config(&self) -> &EmulatorConfig {
        &self.config
    }

    /// Whether the MotionPlus is active.
    pub fn motion_plus_active(&self) -> bool {
        matches!(self.motion_plus, MotionPlusPhase::Active(_))
    }

    /// Data reports sent and dropped so far.
    pub fn report_counts(&self) -> (u64, u64) {
        (self.reports_sent, self.reports_dropped)
    }

    /// The LEDs and rumble as last set.
    pub fn leds_and_rumble(&self) -> (u8, bool) {
        (self.leds, self.rumble)
    }

    /// The current data reporting mode, if reporting.
    pub fn reporting_mode(&self) -> Option<u8> {
        self.reporting
    }

    fn clock_now(&self) -> f64 {
        match self.pacing {
            Pacing::Virtual => self.clock,
            Pacing::RealTime => self.started.elapsed().as_secs_f64(),
        }
    }

    fn advance_to(&mut self, t: f64) {
        match self.pacing {
            Pacing::Virtual => self.clock = self.clock.max(t),
            Pacing::RealTime => {
                let wait = t - self.clock_now();
                if wait > 0.0 {
                    std::thread::sleep(Duration::from_secs_f64(wait));
                }
                self.clock = self.clock_now();
            }
        }
    }

    fn schedule(&mut self, delay: f64, bytes: Vec<u8>) {
        let due = self.clock_now() + delay;
        let at = self.outbox.iter().position(|(t, _)| *t > due).unwrap_or(self.outbox.len());
        self.outbox.insert(at, (due, bytes));
    }

    /// The extension flag the remote reports: what its port sees.
    fn extension_flag(&self) -> bool {
        match self.motion_plus {
            MotionPlusPhase::Active(_) => true,
            _ => self.config.nunchuk,
        }
    }

    fn core_bytes(&self) -> [u8; 2] {
        [0, 0]
    }

    /// Sends a status report; the remote then stops data reporting until the
    /// mode is set again.
    fn send_status(&mut self) {
        let flags = (u8::from(self.extension_flag()) << 1) | (self.leds << 4);
        let [b0, b1] = self.core_bytes();
        let report = vec![id::STATUS, b0, b1, flags, 0, 0, self.config.battery];
        self.schedule(self.config.latency, report);
        self.reporting = None;
    }

    // ---- timed events ----------------------------------------------------

    /// The next time something happens on its own (activation, a fault).
    fn next_timed_event(&self) -> f64 {
        let mut t = f64::INFINITY;
        if let MotionPlusPhase::Activating { at, .. } = self.motion_plus {
            t = t.min(at);
        }
        for f in [self.faults.unplug_at, self.faults.replug_at, self.faults.disconnect_at].into_iter().flatten() {
            t = t.min(f);
        }
        t
    }

    fn run_timed_events(&mut self) {
        let now = self.clock_now();
        if let MotionPlusPhase::Activating { mode, at } = self.motion_plus {
            if at <= now {
                self.motion_plus = MotionPlusPhase::Active(mode);
                self.mp_registers[0xfa..].copy_from_slice(&mode.active_id());
                self.send_status();
            }
        }
        if self.faults.unplug_at.is_some_and(|t| t <= now) {
            self.faults.unplug_at = None;
            let was_active = matches!(self.motion_plus, MotionPlusPhase::Active(_));
            self.motion_plus = MotionPlusPhase::Unplugged;
            if was_active {
                self.send_status();
            }
        }
        if self.faults.replug_at.is_some_and(|t| t <= now) {
            self.faults.replug_at = None;
            // An inactive MotionPlus is invisible to the remote: no status report.
            self.mp_registers[0xfa..].copy_from_slice(&motion_plus::INACTIVE_ID);
            self.motion_plus = MotionPlusPhase::Inactive { initialised: false };
        }
        if self.faults.disconnect_at.is_some_and(|t| t <= now) {
            self.disconnected = true;
        }
    }

    // ---- memory ------------------------------------------------------------

    fn read_byte(&self, space: AddressSpace, address: u32) -> std::result::Result<u8, RemoteError> {
        match space {
            AddressSpace::Eeprom => self.eeprom.get(address as usize).copied().ok_or(RemoteError::BadAddress),
            AddressSpace::Register => {
                let low = (address & 0xff) as usize;
                match (address >> 16, self.motion_plus) {
                    (0xA6, MotionPlusPhase::Inactive { .. }) => Ok(self.mp_registers[low]),
                    (0xA4, MotionPlusPhase::Active(_)) => Ok(self.mp_registers[low]),
                    (0xA4, _) if self.config.nunchuk => Ok(nunchuk_register(low)),
                    (0xA4 | 0xA6, _) => Err(RemoteError::Nack),
                    _ => Err(RemoteError::BadAddress),
                }
            }
        }
    }

    fn answer_read(&mut self, space: AddressSpace, address: u32, size: u16) {
        if self.faults.silent_reads > 0 {
            self.faults.silent_reads -= 1;
            return;
        }
        let forced_nack = self.faults.nack_reads > 0;
        if forced_nack {
            self.faults.nack_reads -= 1;
        }
        let mut offset = 0u32;
        let mut packet = 0;
        while offset < u32::from(size) {
            let n = (u32::from(size) - offset).min(16);
            let addr = address + offset;
            let mut data = [0u8; 16];
            let mut error = forced_nack.then_some(RemoteError::Nack);
            for i in 0..n {
                match self.read_byte(space, addr + i) {
                    Ok(b) => data[i as usize] = b,
                    Err(e) => error = error.or(Some(e)),
                }
            }
            let code = error.map_or(0, RemoteError::code);
            let size_nibble = if error.is_some() { 0 } else { (n - 1) as u8 };
            let [b0, b1] = self.core_bytes();
            let [a0, a1] = (addr as u16).to_be_bytes();
            let mut report = vec![id::READ_DATA, b0, b1, (size_nibble << 4) | code, a0, a1];
            report.extend_from_slice(&data);
            self.schedule(self.config.latency + 0.002 * f64::from(packet), report);
            if error.is_some() {
                return;
            }
            offset += n;
            packet += 1;
        }
    }

    fn answer_write(&mut self, space: AddressSpace, address: u32, data: &[u8]) {
        let code = if self.faults.busy_writes > 0 {
            self.faults.busy_writes -= 1;
            Some(RemoteError::Busy)
        } else {
            self.write_memory(space, address, data).err()
        };
        let [b0, b1] = self.core_bytes();
        self.schedule(self.config.latency, vec![id::ACK, b0, b1, id::WRITE_MEMORY, code.map_or(0, RemoteError::code)]);
    }

    fn write_memory(&mut self, space: AddressSpace, address: u32, data: &[u8]) -> std::result::Result<(), RemoteError> {
        if space == AddressSpace::Eeprom {
            let end = address as usize + data.len();
            let slot = self.eeprom.get_mut(address as usize..end).ok_or(RemoteError::BadAddress)?;
            slot.copy_from_slice(data);
            return Ok(());
        }
        let first = data.first().copied().unwrap_or(0);
        match (address, self.motion_plus) {
            (motion_plus::INIT_ADDRESS, MotionPlusPhase::Inactive { .. }) if first == 0x55 => {
                self.motion_plus = MotionPlusPhase::Inactive { initialised: true };
            }
            (motion_plus::ACTIVATE_ADDRESS, MotionPlusPhase::Inactive { initialised }) => {
                let mode = match first {
                    0x04 => MotionPlusMode::Standalone,
                    0x05 => MotionPlusMode::NunchukPassthrough,
                    _ => return Ok(()),
                };
                if self.faults.ignored_activations > 0 {
                    self.faults.ignored_activations -= 1;
                } else if initialised {
                    let at = self.clock_now() + self.config.activation_delay;
                    self.motion_plus = MotionPlusPhase::Activating { mode, at };
                }
            }
            (motion_plus::DEACTIVATE_ADDRESS, MotionPlusPhase::Active(_)) if first == 0x55 => {
                self.mp_registers[0xfa..].copy_from_slice(&motion_plus::INACTIVE_ID);
                self.motion_plus = MotionPlusPhase::Inactive { initialised: false };
                self.send_status();
            }
            (a, _) if a >> 16 == 0xA4 && (self.config.nunchuk || self.motion_plus_active()) => {}
            (a, MotionPlusPhase::Inactive { .. } | MotionPlusPhase::Activating { .. }) if a >> 16 == 0xA6 => {}
            (a, _) if a >> 16 == 0xA4 || a >> 16 == 0xA6 => return Err(RemoteError::Nack),
            _ => {}
        }
        Ok(())
    }

    fn handle_output(&mut self, bytes: &[u8]) {
        let Some((report, rumble)) = OutputReport::decode(bytes) else { return };
        self.rumble = rumble;
        match report {
            OutputReport::Leds(l) => self.leds = l & 0x0f,
            OutputReport::ReportingMode { mode, .. } => {
                if data_layout(mode).is_some() {
                    self.reporting = Some(mode);
                    self.next_data = self.clock_now() + self.config.latency;
                }
            }
            OutputReport::StatusRequest => self.send_status(),
            OutputReport::WriteMemory { space, address, data } => self.answer_write(space, address, &data),
            OutputReport::ReadMemory { space, address, size } => self.answer_read(space, address, size),
        }
    }

    // ---- data reports ------------------------------------------------------

    fn accel_raw(&mut self, m: &MotionSample) -> [u16; 3] {
        let specific_force = m.acceleration + Vector3::new(0.0, 0.0, G);
        let body = m.orientation.inverse_transform_vector(&specific_force) / G;
        let noise = Normal::new(0.0, self.config.accel_noise_g.max(0.0)).ok();
        let range = self.config.accel_range_g;
        let g = [0, 1, 2].map(|i| {
            let n = noise.map_or(0.0, |d| d.sample(&mut self.rng));
            (body[i] + n).clamp(-range, range)
        });
        let cal = AccelCalibration::from_points(
            self.config.accel_zero.map(f64::from),
            self.config.accel_one_g.map(f64::from),
        )
        .unwrap_or(AccelCalibration::NOMINAL);
        cal.to_raw(g)
    }

    fn gyro_frame(&mut self, m: &MotionSample) -> [u8; 6] {
        let noise = Normal::new(0.0, self.config.gyro_noise.max(0.0)).ok();
        let rate = [0, 1, 2].map(|i| {
            let n = noise.map_or(0.0, |d| d.sample(&mut self.rng));
            m.angular_velocity[i] + self.config.gyro_bias[i] + n
        });
        let fast = rate.map(|w| w.to_degrees().abs() > self.config.fast_above_dps);
        let raw = self.config.gyro_calibration.raw(rate, fast);
        GyroFrame { raw, fast: [fast[2], fast[1], fast[0]], extension_connected: self.config.nunchuk }.encode()
    }

    fn extension_bytes(&mut self, m: &MotionSample) -> [u8; 6] {
        match self.motion_plus {
            MotionPlusPhase::Active(MotionPlusMode::NunchukPassthrough) if self.config.nunchuk => {
                self.nunchuk_frame_next = !self.nunchuk_frame_next;
                if self.nunchuk_frame_next { self.gyro_frame(m) } else { NUNCHUK_PASSTHROUGH_FRAME }
            }
            MotionPlusPhase::Active(_) => self.gyro_frame(m),
            _ if self.config.nunchuk => NUNCHUK_FRAME,
            _ => [0; 6],
        }
    }

    fn data_report(&mut self, mode: u8, t: f64) -> Vec<u8> {
        let (len, has_accel, ext_off, ext_len) = data_layout(mode).unwrap_or((3, false, 0, 0));
        let m = self.motion.sample(t);
        let mut r = vec![0u8; len];
        r[0] = mode;
        let accel = if has_accel { self.accel_raw(&m) } else { [0; 3] };
        if mode != protocol::mode::EXT21 {
            let core = encode_core(m.buttons, accel);
            let n = if has_accel { 5 } else { 2 };
            r[1..1 + n].copy_from_slice(&core[..n]);
        }
        let ir_start = if has_accel { 6 } else { 3 };
        let ext_start = 1 + ext_off;
        for b in r.iter_mut().take(ext_start).skip(ir_start) {
            *b = 0xff; // no IR points
        }
        if ext_len > 0 {
            let ext = self.extension_bytes(&m);
            let n = ext_len.min(6);
            r[ext_start..ext_start + n].copy_from_slice(&ext[..n]);
        }
        r
    }
}

/// A Nunchuk at rest, as its own extension (stick centred, buttons up).
const NUNCHUK_FRAME: [u8; 6] = [0x80, 0x80, 0x80, 0x80, 0xb3, 0x03];
/// The same through a MotionPlus in passthrough mode (bit 1 of byte 5 clear).
const NUNCHUK_PASSTHROUGH_FRAME: [u8; 6] = [0x80, 0x80, 0x80, 0x80, 0xb2, 0x0c];

fn nunchuk_register(low: usize) -> u8 {
    const ID: [u8; 6] = [0x00, 0x00, 0xA4, 0x20, 0x00, 0x00];
    if low >= 0xfa { ID[low - 0xfa] } else { 0 }
}

impl Transport for Emulator {
    fn read(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize> {
        let deadline = self.clock_now() + timeout.as_secs_f64();
        loop {
            self.run_timed_events();
            if self.disconnected {
                return Err(Error::Disconnected);
            }
            let next_out = self.outbox.front().map_or(f64::INFINITY, |(t, _)| *t);
            let next_data = if self.reporting.is_some() { self.next_data } else { f64::INFINITY };
            let next = next_out.min(next_data).min(self.next_timed_event());
            if next > deadline {
                self.advance_to(deadline);
                return Ok(0);
            }
            self.advance_to(next);
            if next_out <= next {
                let Some((_, bytes)) = self.outbox.pop_front() else { continue };
                return Ok(copy_into(buf, &bytes));
            }
            if let (Some(mode), true) = (self.reporting, next_data <= next) {
                self.next_data += self.config.report_period;
                let report = self.data_report(mode, next);
                if self.rng.random::<f64>() < self.faults.drop_rate {
                    self.reports_dropped += 1;
                    continue;
                }
                self.reports_sent += 1;
                return Ok(copy_into(buf, &report));
            }
        }
    }

    fn write(&mut self, report: &[u8]) -> Result<()> {
        self.run_timed_events();
        if self.disconnected {
            return Err(Error::Disconnected);
        }
        self.handle_output(report);
        Ok(())
    }

    fn now(&self) -> f64 {
        self.clock_now()
    }
}

fn copy_into(buf: &mut [u8], bytes: &[u8]) -> usize {
    let n = bytes.len().min(buf.len());
    buf[..n].copy_from_slice(&bytes[..n]);
    n
}
