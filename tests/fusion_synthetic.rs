//! Scripted motions through the emulated remote (noise, bias, clipping,
//! slow/fast gyro ranges) and the driver into the fusion, scored against the
//! motion's own ground truth.

use std::time::Duration;

use chahan::fusion::{Fusion, FusionParams};
use nalgebra::{UnitQuaternion, Vector3};
use wiimote::emulator::{Emulator, EmulatorConfig, Trajectory};
use wiimote::{Config, Event, Wiimote};

/// RMSE and max of the inclination error (degrees) after the first `settle` s.
fn score(orientation: fn(f64) -> UnitQuaternion<f64>, position: fn(f64) -> Vector3<f64>, seconds: f64) -> (f64, f64) {
    let emu = Emulator::new(EmulatorConfig::default(), Trajectory::new(orientation, position));
    let mut w = Wiimote::connect(emu, Config::default()).unwrap();
    let mut f = Fusion::new(FusionParams::default(), None);
    let (mut e2, mut n, mut max) = (0.0, 0usize, 0.0f64);
    while w.now() < seconds {
        let Some(Event::Sample(s)) = w.poll(Duration::from_millis(50)).unwrap() else { continue };
        let Some(out) = f.update(&s) else { continue };
        if s.t < 3.0 {
            continue; // resting start: the bias is learnt
        }
        let truth = orientation(s.t).inverse_transform_vector(&Vector3::z());
        let e = out.up.angle(&truth).to_degrees();
        e2 += e * e;
        n += 1;
        max = max.max(e);
    }
    println!("{n} samples scored: rmse {:.2}°, max {max:.2}°", (e2 / n as f64).sqrt());
    ((e2 / n as f64).sqrt(), max)
}

fn after(t0: f64, t: f64) -> f64 {
    (t - t0).max(0.0)
}

#[test]
fn a_slow_tilt() {
    let (rmse, _) = score(
        |t| UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 0.5 * (1.0 - (after(3.0, t) * 1.5).cos())),
        |_| Vector3::zeros(),
        9.0,
    );
    assert!(rmse < 0.6, "{rmse}");
}

#[test]
fn tosses() {
    // vertical oscillation: ±1.8 g of linear acceleration at 3 Hz, level
    let (rmse, _) = score(
        |_| UnitQuaternion::identity(),
        |t| Vector3::new(0.0, 0.0, 0.05 * (std::f64::consts::TAU * 3.0 * after(3.0, t)).sin()),
        9.0,
    );
    assert!(rmse < 0.5, "{rmse}");
}

#[test]
fn turning_over() {
    let (rmse, max) = score(
        |t| UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI * (after(3.0, t) / 1.5).min(1.0)),
        |_| Vector3::zeros(),
        8.0,
    );
    assert!(rmse < 0.6 && max < 1.5, "{rmse} {max}");
}

#[test]
fn violent_shaking_that_clips() {
    // 10 g sideways at 6 Hz for 3 s, tilted 15°
    let (rmse, max) = score(
        |_| UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 0.26),
        |t| {
            let w = std::f64::consts::TAU * 6.0;
            let a = if (3.0..6.0).contains(&t) { 10.0 * 9.81 / (w * w) } else { 0.0 };
            Vector3::new(a * (w * t).sin(), 0.0, 0.0)
        },
        10.0,
    );
    assert!(rmse < 1.2 && max < 2.0, "{rmse} {max}");
}

#[test]
fn a_fast_spin_in_the_fast_gyro_range() {
    // 1000 °/s about the tilted remote's z for 2 s
    let (rmse, max) = score(
        |t| {
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.35)
                * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 1000f64.to_radians() * after(3.0, t).min(2.0))
        },
        |_| Vector3::zeros(),
        7.0,
    );
    assert!(rmse < 1.0 && max < 2.0, "{rmse} {max}");
}
