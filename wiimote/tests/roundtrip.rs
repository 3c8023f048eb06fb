//! A scripted motion through the emulated remote and the driver comes back
//! within quantisation: accelerometer (10-bit; 9 significant bits on y, z)
//! and gyro (14-bit, slow and fast range), with the unit's known bias.

use std::time::Duration;

use nalgebra::{UnitQuaternion, Vector3};
use wiimote::GRAVITY as G;
use wiimote::emulator::{Emulator, EmulatorConfig, MotionSource, Trajectory};
use wiimote::{Config, Event, Sample, Wiimote};

fn orientation(t: f64) -> UnitQuaternion<f64> {
    // tilt back and forth about x, slowly yaw, and a fast spin burst about z
    let spin = if t > 2.0 { 12.0 * (t - 2.0) } else { 0.0 };
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.3 * t + spin)
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.6 * (2.0 * t).sin())
}

fn position(t: f64) -> Vector3<f64> {
    Vector3::new(0.02 * (3.0 * t).sin(), 0.0, 0.03 * (5.0 * t).sin())
}

fn collect(config: EmulatorConfig, seconds: f64) -> Vec<Sample> {
    let emu = Emulator::new(config, Trajectory::new(orientation, position));
    let mut w = Wiimote::connect(emu, Config::default()).unwrap();
    let mut out = Vec::new();
    while w.now() < seconds {
        if let Some(Event::Sample(s)) = w.poll(Duration::from_millis(50)).unwrap() {
            out.push(s);
        }
    }
    out
}

#[test]
fn accelerometer_and_gyro_round_trip_within_quantisation() {
    let config = EmulatorConfig::noiseless();
    let bias = config.gyro_bias;
    let cal = config.gyro_calibration();
    // Half the widest gap between widened 14-bit values (7 counts), in °/s,
    // per remote axis (x = pitch, y = roll, z = yaw) and range.
    let tolerance = |i: usize, fast: bool| {
        let range = if fast { cal.fast } else { cal.slow };
        3.5 / range.counts_per_dps([2, 1, 0][i]).abs() + 1e-9
    };
    let per_g = [0, 1, 2].map(|i| f64::from(config.accel_one_g[i] - config.accel_zero[i]));
    let samples = collect(config, 3.0);
    assert!(samples.len() > 250);
    let mut truth = Trajectory::new(orientation, position);
    let (mut slow, mut fast) = (0, 0);
    for s in &samples {
        let m = truth.sample(s.t);
        let f = m.orientation.inverse_transform_vector(&(m.acceleration + Vector3::new(0.0, 0.0, G))) / G;
        let a = s.accel.unwrap();
        for i in 0..3 {
            // half a count on x; y and z lose bit 0, so 1.5 counts
            let tol = if i == 0 { 0.51 } else { 1.51 } / per_g[i];
            assert!((a[i] - f[i]).abs() <= tol, "t={} axis {i}: {} vs {}", s.t, a[i], f[i]);
        }
        let g = s.gyro.unwrap();
        let fast_flags = s.gyro_fast.unwrap();
        for i in 0..3 {
            let tol = tolerance(i, fast_flags[i]);
            let err = (g[i] - bias[i] - m.angular_velocity[i]).to_degrees().abs();
            assert!(err <= tol, "t={} axis {i}: error {err} °/s (fast {})", s.t, fast_flags[i]);
            if fast_flags[i] { fast += 1 } else { slow += 1 }
        }
    }
    assert!(fast > 50 && slow > 500, "both ranges exercised: {fast} fast, {slow} slow");
    // The spin burst about z (12 rad/s ≈ 690 °/s) is in the fast range.
    assert!(samples.iter().filter(|s| s.t > 2.1).all(|s| s.gyro_fast.unwrap()[2]));
}

#[test]
fn clipping_at_the_accelerometer_range() {
    let config = EmulatorConfig::noiseless();
    let emu = Emulator::new(config, |t: f64| {
        let mut m = wiimote::emulator::MotionSample::at_rest();
        m.acceleration = Vector3::new(0.0, 0.0, if t > 0.5 { 10.0 * G } else { 0.0 });
        m
    });
    let mut w = Wiimote::connect(emu, Config::default()).unwrap();
    let mut top: f64 = 0.0;
    while w.now() < 1.0 {
        if let Some(Event::Sample(s)) = w.poll(Duration::from_millis(50)).unwrap() {
            top = top.max(s.accel.unwrap()[2]);
        }
    }
    assert!((top - 3.4).abs() < 0.03, "clipped at {top} g");
}

#[test]
fn a_still_remote_reads_the_units_bias_with_its_noise() {
    let config = EmulatorConfig::default();
    let (bias, noise) = (config.gyro_bias, config.gyro_noise);
    let emu = Emulator::new(config, wiimote::emulator::motion::still());
    let mut w = Wiimote::connect(emu, Config::default()).unwrap();
    let mut rates = Vec::new();
    while w.now() < 5.0 {
        if let Some(Event::Sample(s)) = w.poll(Duration::from_millis(50)).unwrap() {
            rates.push(s.gyro.unwrap());
        }
    }
    let n = rates.len() as f64;
    for i in 0..3 {
        let mean = rates.iter().map(|r| r[i]).sum::<f64>() / n;
        let sd = (rates.iter().map(|r| (r[i] - mean).powi(2)).sum::<f64>() / n).sqrt();
        // several °/s away from the block's zero, as a real MotionPlus
        assert!((mean - bias[i]).abs() < 0.05f64.to_radians(), "axis {i}: mean {mean} vs bias {}", bias[i]);
        assert!((sd / noise - 1.0).abs() < 0.2, "axis {i}: sd {sd} vs {noise}");
    }
}
