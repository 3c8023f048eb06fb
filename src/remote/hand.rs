//! The emulated hand: what `chahan play --emulate` without a script does
//! with the remote. The viewer writes the user's intent (a tilt from the
//! mouse, a toss or a turn-over from the keyboard, the Home button) into a
//! shared [`HandInput`]; the emulator samples [`Hand`] as its motion source,
//! so the remote's reports — and a recording of them — carry the motion.

use std::sync::{Arc, Mutex, PoisonError};

use nalgebra::{UnitQuaternion, Vector3};
use wiimote::emulator::{MotionSample, MotionSource};

use super::scripts::toss_height;
use crate::sim::pan::pitch_roll;

/// What the user asks of the hand.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct HandTarget {
    /// Pitch to hold (rad); clamped to ±70°.
    pub pitch: f64,
    /// Roll to hold (rad); clamped to ±70°.
    pub roll: f64,
    /// Tosses asked for so far (each new one starts a toss).
    pub tosses: u64,
    /// Pan turned over (roll + 180°).
    pub turned_over: bool,
    /// Home held.
    pub home: bool,
}

/// The shared intent, written by the viewer and read by the emulator.
#[derive(Debug, Default)]
pub struct HandInput(Mutex<HandTarget>);

impl HandInput {
    /// A shared, level, still hand.
    pub fn new() -> Arc<Self> {
        Arc::new(Self::default())
    }

    /// The current intent.
    pub fn get(&self) -> HandTarget {
        *self.0.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Changes the intent.
    pub fn update(&self, f: impl FnOnce(&mut HandTarget)) {
        f(&mut self.0.lock().unwrap_or_else(PoisonError::into_inner));
    }
}

/// How the hand moves: tilts follow the target as a critically damped
/// spring, a toss is the scripts' 6 cm, 0.25 s toss, a turn-over takes
/// about half a second.
#[derive(Debug, Clone, Copy)]
pub struct HandParams {
    /// Natural frequency of the tilt response (rad/s).
    pub tilt_omega: f64,
    /// Natural frequency of the turn-over (rad/s).
    pub flip_omega: f64,
    /// Toss height (m).
    pub toss_height: f64,
    /// Toss duration (s).
    pub toss_period: f64,
}

impl Default for HandParams {
    fn default() -> Self {
        Self { tilt_omega: 12.0, flip_omega: 9.0, toss_height: 0.06, toss_period: 0.25 }
    }
}

/// A critically damped second-order follower, integrated exactly enough
/// for 100 Hz with semi-implicit Euler and sub-steps of ≤ 2 ms.
#[derive(Debug, Clone, Copy, Default)]
struct Follower {
    x: f64,
    v: f64,
}

impl Follower {
    fn advance(&mut self, target: f64, omega: f64, dt: f64) {
        let n = (dt / 0.002).ceil().max(1.0);
        let h = dt / n;
        for _ in 0..n as usize {
            self.v += h * (omega * omega * (target - self.x) - 2.0 * omega * self.v);
            self.x += h * self.v;
        }
    }
}

/// The motion source the emulator samples.
pub struct Hand {
    input: Arc<HandInput>,
    params: HandParams,
    last_t: Option<f64>,
    pitch: Follower,
    roll: Follower,
    flip: Follower,
    tosses_seen: u64,
    toss_start: Option<f64>,
    last_q: UnitQuaternion<f64>,
}

/// Largest tilt the hand takes (rad).
const MAX_TILT: f64 = 70.0 * std::f64::consts::PI / 180.0;

impl Hand {
    /// A hand driven by `input`.
    pub fn new(input: Arc<HandInput>, params: HandParams) -> Self {
        Self {
            input,
            params,
            last_t: None,
            pitch: Follower::default(),
            roll: Follower::default(),
            flip: Follower::default(),
            tosses_seen: 0,
            toss_start: None,
            last_q: UnitQuaternion::identity(),
        }
    }

    fn height(&self, t: f64) -> f64 {
        self.toss_start.map_or(0.0, |t0| toss_height(t, t0, self.params.toss_height, self.params.toss_period))
    }
}

impl MotionSource for Hand {
    fn sample(&mut self, t: f64) -> MotionSample {
        let target = self.input.get();
        let dt = self.last_t.map_or(0.0, |l| (t - l).clamp(0.0, 0.1));
        self.last_t = Some(t);
        let p = &self.params;
        self.pitch.advance(target.pitch.clamp(-MAX_TILT, MAX_TILT), p.tilt_omega, dt);
        self.roll.advance(target.roll.clamp(-MAX_TILT, MAX_TILT), p.tilt_omega, dt);
        let flip_target = if target.turned_over { std::f64::consts::PI } else { 0.0 };
        self.flip.advance(flip_target, p.flip_omega, dt);
        let toss_over = self.toss_start.is_none_or(|t0| t - t0 >= p.toss_period);
        if target.tosses > self.tosses_seen && toss_over {
            self.tosses_seen = target.tosses;
            self.toss_start = Some(t);
        }
        let q = pitch_roll(self.pitch.x + self.flip.x, self.roll.x);
        let angular_velocity = if dt > 0.0 { (self.last_q.inverse() * q).scaled_axis() / dt } else { Vector3::zeros() };
        self.last_q = q;
        let h = 1e-4;
        let z = (self.height(t + h) - 2.0 * self.height(t) + self.height(t - h)) / (h * h);
        let buttons = if target.home { wiimote::protocol::buttons::HOME } else { 0 };
        MotionSample { orientation: q, acceleration: Vector3::new(0.0, 0.0, z), angular_velocity, buttons }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(hand: &mut Hand, from: f64, to: f64) -> MotionSample {
        let mut t = from;
        let mut last = hand.sample(t);
        while t < to {
            t += 0.01;
            last = hand.sample(t);
        }
        last
    }

    #[test]
    fn the_pan_follows_the_tilt_and_levels_again() {
        let input = HandInput::new();
        let mut hand = Hand::new(input.clone(), HandParams::default());
        input.update(|h| h.roll = 0.3);
        let s = run(&mut hand, 0.0, 1.0);
        let up = s.orientation.inverse() * Vector3::z();
        let (_, roll) = crate::fusion::pitch_roll_of(up);
        assert!((roll - 0.3).abs() < 0.01, "roll {roll}");
        input.update(|h| h.roll = 0.0);
        let s = run(&mut hand, 1.0, 2.0);
        assert!(s.orientation.angle() < 0.01);
    }

    #[test]
    fn a_toss_falls_away_faster_than_gravity_and_gyro_matches_the_turn() {
        let input = HandInput::new();
        let mut hand = Hand::new(input.clone(), HandParams::default());
        run(&mut hand, 0.0, 0.5);
        input.update(|h| h.tosses += 1);
        let mut lowest = f64::INFINITY;
        let mut t = 0.5;
        while t < 1.0 {
            t += 0.01;
            lowest = lowest.min(hand.sample(t).acceleration.z);
        }
        assert!(lowest < -crate::sim::pan::GRAVITY, "lowest {lowest}");
        input.update(|h| h.turned_over = true);
        let (mut turned, mut t) = (0.0, 1.0);
        hand.sample(t);
        while t < 3.0 {
            t += 0.01;
            turned += hand.sample(t).angular_velocity.x * 0.01;
        }
        assert!((turned - std::f64::consts::PI).abs() < 0.02, "integrated gyro {turned}");
    }
}
