//! The full handshake and streaming against the emulated remote, with each
//! fault injected. Every case ends streaming or with a clear error, and
//! nothing hangs: the emulator's clock is virtual, so each test also checks
//! how much emulated time the driver needed.

use wiimote::calibration::CalibrationSource;
use wiimote::emulator::{Emulator, EmulatorConfig, Faults, motion};
use wiimote::motion_plus::MotionPlusMode;
use wiimote::{Config, Decoded, Decoder, Direction, Error, Event, MotionPlusState, Sample, Wiimote};

mod common;
use common::{run_until, samples, warnings};

fn connect(config: EmulatorConfig) -> wiimote::Result<Wiimote<Emulator>> {
    Wiimote::connect(Emulator::new(config, motion::still()), Config::default())
}

fn with_faults(faults: Faults) -> EmulatorConfig {
    EmulatorConfig { faults, ..EmulatorConfig::default() }
}

#[test]
fn clean_handshake_streams_gyro_at_100_hz() {
    let mut w = connect(EmulatorConfig::default()).unwrap();
    assert!(w.now() < 0.5, "handshake took {} s of remote time", w.now());
    assert_eq!(w.motion_plus(), MotionPlusState::Active(MotionPlusMode::Standalone));
    assert_eq!(w.info().accel_source, CalibrationSource::Factory);
    assert_eq!(w.info().motion_plus_source, CalibrationSource::Factory);
    assert_eq!(w.info().accel_block.len(), 10);
    assert_eq!(w.info().motion_plus_block.as_ref().map(Vec::len), Some(32));
    assert_eq!(w.transport_mut().reporting_mode(), Some(0x35));
    // LED 1 lit, and a short rumble that says "connected"…
    assert_eq!(w.transport_mut().leds_and_rumble(), (0b0001, true));
    let start = w.now();
    let s = samples(&run_until(&mut w, start + 2.0).unwrap());
    // … which is over well before two seconds.
    assert_eq!(w.transport_mut().leds_and_rumble(), (0b0001, false));
    assert!((195..=205).contains(&s.len()), "{} samples in 2 s", s.len());
    // The first frame after activation is not gyro data: its report is
    // dropped, every other one decodes with gyro.
    assert!(s.iter().all(|s| s.gyro.is_some() && s.accel.is_some() && s.motion_plus));
    assert!(s.windows(2).all(|p| p[1].t > p[0].t));
    assert_eq!(w.counters().skipped(), 0);
    assert_eq!(w.counters().activation_frames, 1);
}

#[test]
fn rumble_bit_is_kept_in_every_output_report() {
    let mut w = connect(EmulatorConfig::default()).unwrap();
    w.set_rumble(true).unwrap();
    assert_eq!(w.transport_mut().leds_and_rumble(), (0b0001, true));
    w.take_raw();
    // A re-probe and a status-triggered mode change later all carry the bit.
    let t = w.now();
    run_until(&mut w, t + 0.2).unwrap();
    let outs: Vec<_> = w.take_raw().into_iter().filter(|r| r.direction == Direction::Out).collect();
    assert!(outs.iter().all(|r| r.bytes[1] & 1 == 1));
}

#[test]
fn dropped_reports_are_survived() {
    let mut w = connect(with_faults(Faults { drop_rate: 0.3, ..Faults::default() })).unwrap();
    let start = w.now();
    let s = samples(&run_until(&mut w, start + 2.0).unwrap());
    assert!((100..180).contains(&s.len()), "{} samples", s.len());
    assert_eq!(w.motion_plus(), MotionPlusState::Active(MotionPlusMode::Standalone));
    let (sent, dropped) = w.transport_mut().report_counts();
    assert!(dropped > 30 && sent > 100);
}

#[test]
fn nacked_reads_are_retried() {
    let mut w = connect(with_faults(Faults { nack_reads: 2, ..Faults::default() })).unwrap();
    assert_eq!(w.info().accel_source, CalibrationSource::Factory);
    let t = w.now();
    run_until(&mut w, t + 4.0).unwrap();
    assert_eq!(w.motion_plus(), MotionPlusState::Active(MotionPlusMode::Standalone));
}

#[test]
fn unanswered_reads_time_out_and_are_resent() {
    let w = connect(with_faults(Faults { silent_reads: 2, ..Faults::default() })).unwrap();
    assert_eq!(w.info().accel_source, CalibrationSource::Factory);
    assert_eq!(w.motion_plus(), MotionPlusState::Active(MotionPlusMode::Standalone));
    // two timeouts of 250 ms
    assert!(w.now() > 0.5 && w.now() < 1.5);
}

#[test]
fn a_remote_that_never_answers_reads_still_streams_with_nominal_values() {
    let mut w = connect(with_faults(Faults { silent_reads: u32::MAX, ..Faults::default() })).unwrap();
    assert_eq!(w.info().accel_source, CalibrationSource::Nominal);
    assert_ne!(w.motion_plus(), MotionPlusState::Active(MotionPlusMode::Standalone));
    let t = w.now();
    let ev = run_until(&mut w, t + 1.0).unwrap();
    assert!(!samples(&ev).is_empty());
}

#[test]
fn busy_writes_are_resent() {
    let w = connect(with_faults(Faults { busy_writes: 2, ..Faults::default() })).unwrap();
    assert_eq!(w.motion_plus(), MotionPlusState::Active(MotionPlusMode::Standalone));
}

#[test]
fn a_motion_plus_that_needs_a_second_activation_gets_it() {
    let w = connect(with_faults(Faults { ignored_activations: 1, ..Faults::default() })).unwrap();
    assert_eq!(w.motion_plus(), MotionPlusState::Active(MotionPlusMode::Standalone));
}

#[test]
fn a_motion_plus_that_never_activates_leaves_accelerometer_only() {
    let mut w = connect(with_faults(Faults { ignored_activations: 1000, ..Faults::default() })).unwrap();
    assert_eq!(w.motion_plus(), MotionPlusState::Missing);
    let t = w.now();
    let ev = run_until(&mut w, t + 1.0).unwrap();
    assert!(warnings(&ev).iter().any(|m| m.contains("did not activate")));
    let s = samples(&ev);
    assert!(s.len() > 50 && s.iter().all(|s| s.gyro.is_none() && s.accel.is_some()));
}

#[test]
fn corrupt_accelerometer_blocks_fall_back_in_order() {
    let w = connect(with_faults(Faults { corrupt_accel_block: true, ..Faults::default() })).unwrap();
    assert_eq!(w.info().accel_source, CalibrationSource::FactoryCopy);
    let mut w =
        connect(with_faults(Faults { corrupt_accel_block: true, corrupt_accel_copy: true, ..Faults::default() }))
            .unwrap();
    assert_eq!(w.info().accel_source, CalibrationSource::Nominal);
    let ev = run_until(&mut w, 0.5).unwrap();
    assert!(warnings(&ev).iter().any(|m| m.contains("nominal")));
}

#[test]
fn a_motion_plus_block_failing_its_crc_but_plausible_is_used_with_a_warning() {
    let mut w = connect(with_faults(Faults { corrupt_motion_plus_block: true, ..Faults::default() })).unwrap();
    assert_eq!(w.info().motion_plus_source, CalibrationSource::FactoryUnverified);
    assert_eq!(w.motion_plus(), MotionPlusState::Active(MotionPlusMode::Standalone));
    let ev = run_until(&mut w, 0.5).unwrap();
    assert!(warnings(&ev).iter().any(|m| m.contains("CRC") && m.contains("plausible")));
}

#[test]
fn an_implausible_motion_plus_block_uses_nominal_constants() {
    let mut config = with_faults(Faults { corrupt_motion_plus_block: true, ..Faults::default() });
    config.gyro_block.copy_within(0x16..0x18, 0x10); // slow yaw zero = its scale
    let mut w = connect(config).unwrap();
    assert_eq!(w.info().motion_plus_source, CalibrationSource::Nominal);
    assert_eq!(w.motion_plus(), MotionPlusState::Active(MotionPlusMode::Standalone));
    let ev = run_until(&mut w, 0.5).unwrap();
    assert!(warnings(&ev).iter().any(|m| m.contains("implausible") && m.contains("nominal")));
}

#[test]
fn unplug_and_replug_of_the_motion_plus() {
    let faults = Faults { unplug_at: Some(1.0), replug_at: Some(2.0), ..Faults::default() };
    let mut w = connect(with_faults(faults)).unwrap();
    let ev = run_until(&mut w, 1.5).unwrap();
    assert!(ev.iter().any(|e| matches!(e, Event::Status { report, .. } if !report.extension)));
    assert_eq!(w.motion_plus(), MotionPlusState::Missing);
    let s = samples(&ev);
    assert!(s.iter().filter(|s| s.t > 1.1).all(|s| s.gyro.is_none()));
    assert!(s.iter().filter(|s| s.t > 1.1).count() > 20, "accelerometer keeps streaming");
    // The re-probe (every 3 s) finds and re-activates it.
    let ev = run_until(&mut w, 6.0).unwrap();
    assert_eq!(w.motion_plus(), MotionPlusState::Active(MotionPlusMode::Standalone));
    assert!(samples(&ev).iter().filter(|s| s.t > 5.0).all(|s| s.gyro.is_some()));
}

#[test]
fn disconnect_mid_stream_is_an_error_not_a_hang() {
    let mut w = connect(with_faults(Faults { disconnect_at: Some(1.0), ..Faults::default() })).unwrap();
    let err = run_until(&mut w, 5.0).unwrap_err();
    assert!(matches!(err, Error::Disconnected));
    assert_eq!(err.to_string(), "the Wii Remote was disconnected");
    assert!(w.now() < 1.1);
}

#[test]
fn disconnect_during_the_handshake() {
    let err = connect(with_faults(Faults { disconnect_at: Some(0.0), ..Faults::default() })).err().unwrap();
    assert!(matches!(err, Error::Disconnected));
}

#[test]
fn a_remote_without_motion_plus_works_with_the_accelerometer() {
    let mut w = connect(EmulatorConfig { motion_plus: false, ..EmulatorConfig::default() }).unwrap();
    assert_eq!(w.motion_plus(), MotionPlusState::Absent);
    assert_eq!(w.transport_mut().reporting_mode(), Some(0x31));
    let s = samples(&run_until(&mut w, 1.0).unwrap());
    assert!(s.len() > 80 && s.iter().all(|s| s.gyro.is_none() && !s.motion_plus));
    assert!((s[0].accel.unwrap()[2] - 1.0).abs() < 0.05);
}

#[test]
fn nunchuk_in_the_motion_plus_uses_passthrough() {
    let mut w = connect(EmulatorConfig { nunchuk: true, ..EmulatorConfig::default() }).unwrap();
    assert_eq!(w.motion_plus(), MotionPlusState::Active(MotionPlusMode::NunchukPassthrough));
    let start = w.now();
    let s = samples(&run_until(&mut w, start + 1.0).unwrap());
    let gyro = s.iter().filter(|s| s.gyro.is_some()).count();
    assert!((45..=55).contains(&gyro), "{gyro} gyro frames of {}", s.len());
    assert!(w.counters().passthrough_frames >= 45);
    assert_eq!(w.counters().invalid_gyro_frames, 0);
}

/// The raw log replayed through a fresh decoder gives the same samples as
/// the live driver: this is what makes recordings bit-for-bit replays.
#[test]
fn the_raw_log_replays_to_the_same_samples() {
    let mut w = connect(with_faults(Faults { drop_rate: 0.05, ..Faults::default() })).unwrap();
    let live = samples(&run_until(&mut w, 2.0).unwrap());
    let info = w.info().clone();
    let raw = w.take_raw();
    let mut d = Decoder::new(&info.accel_block, info.motion_plus_block.as_deref(), None);
    let replayed: Vec<Sample> = raw
        .iter()
        .filter(|r| r.direction == Direction::In)
        .filter_map(|r| match d.feed(r.t, &r.bytes) {
            Some(Decoded::Sample(s)) => Some(s),
            _ => None,
        })
        .collect();
    assert_eq!(live.len(), replayed.len());
    for (a, b) in live.iter().zip(&replayed) {
        assert_eq!((a.t, a.accel, a.gyro, a.gyro_fast), (b.t, b.accel, b.gyro, b.gyro_fast));
    }
}

#[test]
fn unplug_during_the_handshake_is_survived() {
    for at in [0.02, 0.04, 0.05, 0.06, 0.08] {
        let mut w = connect(with_faults(Faults { unplug_at: Some(at), ..Faults::default() }))
            .unwrap_or_else(|e| panic!("unplug at {at}: {e}"));
        let t = w.now();
        let ev = run_until(&mut w, t + 1.0).unwrap();
        assert_ne!(w.motion_plus(), MotionPlusState::Active(MotionPlusMode::Standalone), "unplug at {at}");
        assert!(samples(&ev).iter().filter(|s| s.accel.is_some()).count() > 50, "unplug at {at}");
    }
}
