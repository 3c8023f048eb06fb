//! A software Wii Remote with MotionPlus that speaks the protocol byte for
//! byte, as either model ([`RemoteModel`]: the original remote with a
//! MotionPlus accessory, or the Wii Remote Plus with it built in): EEPROM and
//! register memory with calibration blocks copied from real units, the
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

use crate::GRAVITY as G;
use crate::calibration::{AccelCalibration, MotionPlusCalibration};
use crate::motion_plus::{self, GyroFrame, MotionPlusId, MotionPlusMode};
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
    /// The next N memory reads are answered busy (code 4).
    pub busy_reads: u32,
    /// The next N reads of the active extension's identifier (0xA400FA)
    /// get no answer at all.
    pub silent_active_id_reads: u32,
    /// The next N reads of it are answered busy (code 4).
    pub busy_active_id_reads: u32,
    /// Memory-read replies (0x21) are cut after their data, as some
    /// third-party remotes send them, instead of padded to 22 bytes.
    pub short_read_replies: bool,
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
    /// … and the remote can be reached again from this time (its state is
    /// then a freshly switched-on remote's: MotionPlus inactive, no reporting).
    pub reconnect_at: Option<f64>,
}

/// Which Wii Remote is emulated.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum RemoteModel {
    /// The original remote, RVL-CNT-01 (product 0x0306), with a MotionPlus
    /// accessory in its port.
    #[default]
    RvlCnt01,
    /// The Wii Remote Plus, RVL-CNT-01-TR (product 0x0330): MotionPlus built
    /// in (identifier byte 0 is 0x01), the extension port free.
    RvlCnt01Tr,
}

impl RemoteModel {
    /// The product id the model reports.
    pub fn product_id(self) -> u16 {
        match self {
            Self::RvlCnt01 => protocol::PRODUCT_RVL_CNT_01,
            Self::RvlCnt01Tr => protocol::PRODUCT_RVL_CNT_01_TR,
        }
    }

    /// Whether the MotionPlus is built in.
    pub fn built_in_motion_plus(self) -> bool {
        self == Self::RvlCnt01Tr
    }

    /// The MotionPlus calibration block of the emulated unit: one of the
    /// blocks Dolphin copied from real hardware, per model (yaw and pitch
    /// scales below their zero, roll above, as on real units).
    pub fn motion_plus_block(self) -> [u8; 32] {
        match self {
            Self::RvlCnt01 => REAL_MOTION_PLUS_BLOCK_A,
            Self::RvlCnt01Tr => REAL_MOTION_PLUS_BLOCK_C,
        }
    }
}

/// A MotionPlus calibration block from real hardware (Dolphin's 2019
/// `MotionPlus.cpp`, the block in use).
const REAL_MOTION_PLUS_BLOCK_A: [u8; 32] = [
    0x78, 0xd9, 0x78, 0x38, 0x77, 0x9d, 0x2f, 0x0c, 0xcf, 0xf0, 0x31, 0xad, 0xc8, 0x0b, 0x5e, 0x39, 0x6f, 0x81, 0x7b,
    0x89, 0x78, 0x51, 0x33, 0x60, 0xc9, 0xf5, 0x37, 0xc1, 0x2d, 0xe9, 0x15, 0x8d,
];
/// Another (the second of the two commented out there).
const REAL_MOTION_PLUS_BLOCK_C: [u8; 32] = [
    0x7d, 0xe2, 0x80, 0x5f, 0x78, 0x56, 0x31, 0x04, 0xce, 0xce, 0x33, 0xf9, 0xc8, 0x04, 0x63, 0x22, 0x77, 0x26, 0x7c,
    0xb7, 0x79, 0x62, 0x34, 0x56, 0xc9, 0xa3, 0x3a, 0x35, 0x2d, 0xa8, 0xa9, 0xbc,
];
/// The first MotionPlus frame after activation: not gyro data (Dolphin
/// documents it; byte 4 carries the extension bit).
const FIRST_FRAME_AFTER_ACTIVATION: [u8; 6] = [0x81, 0x46, 0x46, 0xb6, 0x00, 0x02];

/// The emulated unit: calibration, sensor imperfections, timing.
#[derive(Debug, Clone, PartialEq)]
pub struct EmulatorConfig {
    /// Seed of the noise and drop generator.
    pub seed: u64,
    /// A MotionPlus is plugged in.
    pub motion_plus: bool,
    /// A Nunchuk is plugged in (into the MotionPlus, if there is one).
    pub nunchuk: bool,
    /// A Classic Controller is plugged in instead (into the MotionPlus, if there is one).
    pub classic: bool,
    /// The MotionPlus is already active when the driver connects (another
    /// program left it so).
    pub motion_plus_active_at_start: bool,
    /// Which remote (product id, built-in MotionPlus).
    pub model: RemoteModel,
    /// Accelerometer raw zero-g readings.
    pub accel_zero: [u16; 3],
    /// Accelerometer raw 1 g readings.
    pub accel_one_g: [u16; 3],
    /// Accelerometer range, g (the ADXL330 clips at about 3.4 g).
    pub accel_range_g: f64,
    /// Accelerometer noise, g (standard deviation).
    pub accel_noise_g: f64,
    /// The MotionPlus calibration block (32 bytes at 0xA60020, as stored).
    pub gyro_block: [u8; 32],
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
        Self::for_model(RemoteModel::default())
    }
}

impl EmulatorConfig {
    /// A unit of the given model, otherwise the defaults.
    pub fn for_model(model: RemoteModel) -> Self {
        Self {
            seed: 1,
            motion_plus: true,
            nunchuk: false,
            classic: false,
            motion_plus_active_at_start: false,
            model,
            accel_zero: [514, 510, 518],
            accel_one_g: [618, 613, 621],
            accel_range_g: 3.4,
            accel_noise_g: 0.004,
            gyro_block: model.motion_plus_block(),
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

    /// The product id reported.
    pub fn product_id(&self) -> u16 {
        self.model.product_id()
    }

    /// The MotionPlus calibration the unit's block holds (its values, CRC or not).
    pub fn gyro_calibration(&self) -> MotionPlusCalibration {
        MotionPlusCalibration::parse_unverified(&self.gyro_block).unwrap_or(MotionPlusCalibration::NOMINAL)
    }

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
    first_frame_due: bool,
    gyro: MotionPlusCalibration,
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
        let mut cal = config.gyro_block;
        if config.faults.corrupt_motion_plus_block {
            cal[0x1f] ^= 0xff;
        }
        mp_registers[0x20..0x40].copy_from_slice(&cal);
        let mut emulator = Self {
            gyro: config.gyro_calibration(),
            first_frame_due: false,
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
            motion_plus: MotionPlusPhase::Unplugged,
            mp_registers,
            nunchuk_frame_next: false,
            leds: 0,
            rumble: false,
            disconnected: false,
            reports_sent: 0,
            reports_dropped: 0,
        };
        emulator.power_on();
        if emulator.config.motion_plus && emulator.config.motion_plus_active_at_start {
            let mode = emulator.passthrough_mode();
            emulator.set_motion_plus_id(Some(mode));
            emulator.motion_plus = MotionPlusPhase::Active(mode);
        }
        emulator
    }

    /// The state of a remote just switched on (or reconnected): MotionPlus
    /// inactive, no reporting, LEDs off.
    fn power_on(&mut self) {
        self.set_motion_plus_id(None);
        self.motion_plus = if self.config.motion_plus {
            MotionPlusPhase::Inactive { initialised: false }
        } else {
            MotionPlusPhase::Unplugged
        };
        self.reporting = None;
        self.outbox.clear();
        self.leds = 0;
        self.rumble = false;
    }

    fn set_motion_plus_id(&mut self, active: Option<MotionPlusMode>) {
        let id = MotionPlusId { built_in: self.config.model.built_in_motion_plus(), active };
        self.mp_registers[0xfa..].copy_from_slice(&id.encode());
    }

    /// The mode a MotionPlus with this unit's extension activates in.
    fn passthrough_mode(&self) -> MotionPlusMode {
        if self.config.classic {
            MotionPlusMode::ClassicPassthrough
        } else if self.config.nunchuk {
            MotionPlusMode::NunchukPassthrough
        } else {
            MotionPlusMode::Standalone
        }
    }

    /// A Nunchuk or Classic Controller is plugged in.
    fn has_extension(&self) -> bool {
        self.config.nunchuk || self.config.classic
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
            _ => self.has_extension(),
        }
    }

    fn core_bytes(&self) -> [u8; 2] {
        [0, 0]
    }

    /// Sends a status report; the remote then stops data reporting until the
    /// mode is set again.
    fn send_status(&mut self) {
        let low = u8::from(self.config.battery < LOW_BATTERY);
        let flags = low | (u8::from(self.extension_flag()) << 1) | (self.leds << 4);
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
        let reconnect = self.faults.reconnect_at.filter(|_| self.disconnected);
        for f in
            [self.faults.unplug_at, self.faults.replug_at, self.faults.disconnect_at, reconnect].into_iter().flatten()
        {
            t = t.min(f);
        }
        t
    }

    fn run_timed_events(&mut self) {
        let now = self.clock_now();
        if let MotionPlusPhase::Activating { mode, at } = self.motion_plus {
            if at <= now {
                self.motion_plus = MotionPlusPhase::Active(mode);
                self.set_motion_plus_id(Some(mode));
                self.first_frame_due = true;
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
            self.set_motion_plus_id(None);
            self.motion_plus = MotionPlusPhase::Inactive { initialised: false };
        }
        if self.faults.disconnect_at.is_some_and(|t| t <= now) {
            self.faults.disconnect_at = None;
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
                    (0xA4, _) if self.has_extension() => Ok(extension_register(self.config.classic, low)),
                    (0xA4 | 0xA6, _) => Err(RemoteError::Nack),
                    _ => Err(RemoteError::BadAddress),
                }
            }
        }
    }

    fn answer_read(&mut self, space: AddressSpace, address: u32, size: u16) {
        let active_id = space == AddressSpace::Register && address == motion_plus::ACTIVE_ID_ADDRESS;
        if active_id && self.faults.silent_active_id_reads > 0 {
            self.faults.silent_active_id_reads -= 1;
            return;
        }
        if self.faults.silent_reads > 0 {
            self.faults.silent_reads -= 1;
            return;
        }
        let forced = if active_id && self.faults.busy_active_id_reads > 0 {
            self.faults.busy_active_id_reads -= 1;
            Some(RemoteError::Busy)
        } else if self.faults.busy_reads > 0 {
            self.faults.busy_reads -= 1;
            Some(RemoteError::Busy)
        } else if self.faults.nack_reads > 0 {
            self.faults.nack_reads -= 1;
            Some(RemoteError::Nack)
        } else {
            None
        };
        let mut offset = 0u32;
        let mut packet = 0;
        while offset < u32::from(size) {
            let n = (u32::from(size) - offset).min(16);
            let addr = address + offset;
            let mut data = [0u8; 16];
            let mut error = forced;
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
            let kept = if self.faults.short_read_replies { n as usize } else { 16 };
            report.extend_from_slice(&data[..kept]);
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
                let Some(mode) = MotionPlusMode::from_byte(first) else { return Ok(()) };
                if self.faults.ignored_activations > 0 {
                    self.faults.ignored_activations -= 1;
                } else if initialised {
                    let at = self.clock_now() + self.config.activation_delay;
                    self.motion_plus = MotionPlusPhase::Activating { mode, at };
                }
            }
            (motion_plus::DEACTIVATE_ADDRESS, MotionPlusPhase::Active(_)) if first == 0x55 => {
                self.set_motion_plus_id(None);
                self.motion_plus = MotionPlusPhase::Inactive { initialised: false };
                self.send_status();
            }
            (a, _) if a >> 16 == 0xA4 && (self.has_extension() || self.motion_plus_active()) => {}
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
        let raw = self.gyro.raw(rate, fast);
        GyroFrame { raw, fast: [fast[2], fast[1], fast[0]], extension_connected: self.has_extension() }.encode()
    }

    fn extension_bytes(&mut self, m: &MotionSample) -> [u8; 6] {
        if self.first_frame_due && self.motion_plus_active() {
            self.first_frame_due = false;
            let mut frame = FIRST_FRAME_AFTER_ACTIVATION;
            frame[4] |= u8::from(self.has_extension());
            return frame;
        }
        match self.motion_plus {
            MotionPlusPhase::Active(mode) if mode.is_passthrough() && self.has_extension() => {
                self.nunchuk_frame_next = !self.nunchuk_frame_next;
                match (self.nunchuk_frame_next, self.config.classic) {
                    (true, _) => self.gyro_frame(m),
                    (false, false) => NUNCHUK_PASSTHROUGH_FRAME,
                    (false, true) => CLASSIC_PASSTHROUGH_FRAME,
                }
            }
            MotionPlusPhase::Active(_) => self.gyro_frame(m),
            _ if self.config.classic => CLASSIC_FRAME,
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

/// Below this battery level the emulated remote sets its battery-low flag
/// (the emulator's choice: about 15 % of the 0xC8 a fresh set reads).
pub const LOW_BATTERY: u8 = 0x1e;

/// A Nunchuk at rest, as its own extension (stick centred, buttons up).
const NUNCHUK_FRAME: [u8; 6] = [0x80, 0x80, 0x80, 0x80, 0xb3, 0x03];
/// The same through a MotionPlus in passthrough mode (bit 1 of byte 5 clear).
const NUNCHUK_PASSTHROUGH_FRAME: [u8; 6] = [0x80, 0x80, 0x80, 0x80, 0xb2, 0x0c];

/// A Classic Controller at rest (sticks centred, buttons up: their bits read 1).
const CLASSIC_FRAME: [u8; 6] = [0x9f, 0x60, 0x10, 0x00, 0xff, 0xff];
/// The same through a MotionPlus in passthrough mode (bits 1–0 of byte 5 clear).
const CLASSIC_PASSTHROUGH_FRAME: [u8; 6] = [0x9f, 0x60, 0x10, 0x00, 0xff, 0xfc];

/// The register of the extension plugged in (Nunchuk or Classic Controller).
fn extension_register(classic: bool, low: usize) -> u8 {
    const NUNCHUK: [u8; 6] = [0x00, 0x00, 0xA4, 0x20, 0x00, 0x00];
    const CLASSIC: [u8; 6] = [0x00, 0x00, 0xA4, 0x20, 0x01, 0x01];
    let id = if classic { CLASSIC } else { NUNCHUK };
    if low >= 0xfa { id[low - 0xfa] } else { 0 }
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

    fn reopen(&mut self, wait: Duration) -> Result<()> {
        if !self.disconnected {
            return Ok(());
        }
        let Some(back) = self.faults.reconnect_at else {
            self.advance_to(self.clock_now() + wait.as_secs_f64());
            return Err(Error::Disconnected);
        };
        let until = self.clock_now() + wait.as_secs_f64();
        if back > until {
            self.advance_to(until);
            return Err(Error::Disconnected);
        }
        self.advance_to(back);
        self.faults.reconnect_at = None;
        self.disconnected = false;
        self.power_on();
        Ok(())
    }
}

fn copy_into(buf: &mut [u8], bytes: &[u8]) -> usize {
    let n = bytes.len().min(buf.len());
    buf[..n].copy_from_slice(&bytes[..n]);
    n
}
