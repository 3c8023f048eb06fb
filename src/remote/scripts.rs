//! Scripted motions for the emulated remote: what `chahan record --emulate
//! --script NAME` plays to make the bundled recordings. The remote is the
//! pan's handle with the pan's normal along the remote's +z, so a level pan
//! is a remote lying face up. Every script starts with two seconds at rest
//! (the fusion learns the gyro bias there).

use nalgebra::{UnitQuaternion, Vector3};
use wiimote::emulator::Trajectory;

use crate::sim::pan::{GRAVITY, pitch_roll};

/// A script's motion as the emulator takes it.
pub type ScriptMotion = Trajectory<fn(f64) -> UnitQuaternion<f64>, fn(f64) -> Vector3<f64>>;

/// A scripted motion.
#[derive(Debug, Clone, Copy)]
pub struct Script {
    /// Its name on the command line.
    pub name: &'static str,
    /// Default length (s).
    pub seconds: f64,
    /// What it does (goes into the recording's `notes`).
    pub about: &'static str,
    orientation: fn(f64) -> UnitQuaternion<f64>,
    position: fn(f64) -> Vector3<f64>,
}

impl Script {
    /// The motion source for the emulator.
    pub fn motion(&self) -> ScriptMotion {
        Trajectory::new(self.orientation, self.position)
    }

    /// The true orientation at `t` (remote → world).
    pub fn orientation_at(&self, t: f64) -> UnitQuaternion<f64> {
        (self.orientation)(t)
    }

    /// The true position at `t` (world, m, relative to rest).
    pub fn position_at(&self, t: f64) -> Vector3<f64> {
        (self.position)(t)
    }
}

/// 0 before `a`, 1 after `b`, smooth (C¹) in between.
fn ramp(t: f64, a: f64, b: f64) -> f64 {
    let x = ((t - a) / (b - a)).clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

fn level(_: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::identity()
}

fn still(_: f64) -> Vector3<f64> {
    Vector3::zeros()
}

/// One toss starting at `t0`: the pan rises `height` and comes back in
/// `period` s (for 6 cm in 0.25 s, ±19 m/s²: at the top it falls away
/// faster than gravity and the rice leaves it).
pub(crate) fn toss_height(t: f64, t0: f64, height: f64, period: f64) -> f64 {
    let u = t - t0;
    if (0.0..period).contains(&u) { height * (1.0 - (std::f64::consts::TAU * u / period).cos()) / 2.0 } else { 0.0 }
}

fn slide(t: f64) -> UnitQuaternion<f64> {
    let roll = 20f64.to_radians() * (ramp(t, 2.0, 3.0) - 2.0 * ramp(t, 6.0, 8.0) + ramp(t, 11.0, 12.0));
    pitch_roll(0.0, roll)
}

fn tosses(t: f64) -> Vector3<f64> {
    Vector3::new(0.0, 0.0, [2.0, 4.0, 6.0].iter().map(|&t0| toss_height(t, t0, 0.06, 0.25)).sum())
}

fn throw_out(t: f64) -> Vector3<f64> {
    // a high toss, then while the rice is in the air the pan jerks 20 cm
    // sideways from under it
    Vector3::new(0.2 * ramp(t, 2.08, 2.28), 0.0, toss_height(t, 2.0, 0.1, 0.3))
}

fn flip(t: f64) -> UnitQuaternion<f64> {
    pitch_roll(std::f64::consts::PI * (ramp(t, 2.0, 2.8) - ramp(t, 4.5, 5.5)), 0.0)
}

fn shake(t: f64) -> Vector3<f64> {
    // 10 g sideways at 6 Hz for 3 s: far beyond the ±3.4 g the accelerometer reads
    let w = std::f64::consts::TAU * 6.0;
    let amp = 10.0 * GRAVITY / (w * w) * (ramp(t, 2.0, 2.2) - ramp(t, 4.8, 5.0));
    Vector3::new(amp * (w * t).sin(), 0.0, 0.0)
}

fn spin(t: f64) -> UnitQuaternion<f64> {
    // 1000 °/s about the remote's z for two seconds, tilted 10°: the fast gyro range
    let yaw = 1000f64.to_radians() * (t - 2.5).clamp(0.0, 2.0);
    pitch_roll(10f64.to_radians() * ramp(t, 2.0, 2.5), 0.0) * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw)
}

/// Every script.
pub const SCRIPTS: [Script; 6] = [
    Script {
        name: "slide",
        seconds: 14.0,
        about: "a gentle slide: tilted 20° one way, then the other, then level",
        orientation: slide,
        position: still,
    },
    Script {
        name: "tosses",
        seconds: 9.0,
        about: "three tosses, 2 s apart, the pan level",
        orientation: level,
        position: tosses,
    },
    Script {
        name: "throw-out",
        seconds: 6.0,
        about: "a toss, then the pan jerks sideways under the rice in the air and part of it falls out",
        orientation: level,
        position: throw_out,
    },
    Script {
        name: "flip",
        seconds: 7.0,
        about: "the pan turned over (pitch 180°) and held, then turned back",
        orientation: flip,
        position: still,
    },
    Script {
        name: "shake",
        seconds: 7.0,
        about: "violent shaking, 10 g sideways at 6 Hz for 3 s: the accelerometer clips",
        orientation: level,
        position: shake,
    },
    Script {
        name: "spin",
        seconds: 7.0,
        about: "a fast spin, 1000 °/s about the handle's axis for 2 s: the MotionPlus fast range",
        orientation: spin,
        position: still,
    },
];

/// The script of that name.
pub fn find(name: &str) -> Option<&'static Script> {
    SCRIPTS.iter().find(|s| s.name == name)
}

/// The names, for messages.
pub fn names() -> String {
    SCRIPTS.iter().map(|s| s.name).collect::<Vec<_>>().join(", ")
}
