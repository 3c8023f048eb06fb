//! Arbitrary bytes anywhere never panic: input reports, the stateful
//! decoder, MotionPlus frames, calibration blocks, and output reports sent
//! to the emulator.

use std::time::Duration;

use proptest::prelude::*;
use wiimote::calibration::{AccelCalibration, MotionPlusCalibration};
use wiimote::emulator::{Emulator, EmulatorConfig, motion};
use wiimote::motion_plus::{MotionPlusMode, decode_frame};
use wiimote::protocol::decode_input;
use wiimote::{Decoded, Decoder, Transport};

proptest! {
    #[test]
    fn input_reports_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..40)) {
        let _ = decode_input(&bytes);
    }

    #[test]
    fn data_reports_of_known_modes_decode_to_finite_samples(
        mode in prop::sample::select(vec![0x30u8, 0x31, 0x32, 0x33, 0x34, 0x35, 0x36, 0x37, 0x3d]),
        body in proptest::collection::vec(any::<u8>(), 21),
    ) {
        let mut d = Decoder::new(&[], Some(&[0u8; 32]), None);
        let mut r = vec![mode];
        r.extend(body);
        if let Some(Decoded::Sample(s)) = d.feed(0.0, &r) {
            prop_assert!(s.accel.is_none_or(|a| a.iter().all(|v| v.is_finite())));
            prop_assert!(s.gyro.is_none_or(|g| g.iter().all(|v| v.is_finite())));
        } else {
            prop_assert!(false, "a full-length data report must decode");
        }
    }

    #[test]
    fn the_decoder_survives_any_stream(
        reports in proptest::collection::vec((0.0f64..10.0, proptest::collection::vec(any::<u8>(), 0..30)), 0..50),
        block in proptest::collection::vec(any::<u8>(), 0..40),
    ) {
        let mut d = Decoder::new(&block, Some(&block), None);
        for (t, bytes) in &reports {
            let _ = d.feed(*t, bytes);
        }
        prop_assert_eq!(d.counters().reports, reports.len() as u64);
    }

    #[test]
    fn frames_and_blocks_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..40)) {
        let _ = decode_frame(&bytes, MotionPlusMode::Standalone);
        let _ = decode_frame(&bytes, MotionPlusMode::NunchukPassthrough);
        if let Ok(c) = AccelCalibration::parse(&bytes) {
            prop_assert!(c.to_g([0, 512, 1023]).iter().all(|v| v.is_finite()));
        }
        if let Ok(c) = MotionPlusCalibration::parse(&bytes) {
            prop_assert!(c.rate([0, 8192, 16383], [true, false, true]).iter().all(|v| v.is_finite()));
        }
    }

    #[test]
    fn the_emulator_survives_any_output_report(
        writes in proptest::collection::vec(proptest::collection::vec(any::<u8>(), 0..24), 0..20),
    ) {
        let mut e = Emulator::new(EmulatorConfig::default(), motion::still());
        let mut buf = [0u8; 32];
        for w in &writes {
            e.write(w).unwrap();
            let _ = e.read(&mut buf, Duration::from_millis(5)).unwrap();
        }
    }
}
