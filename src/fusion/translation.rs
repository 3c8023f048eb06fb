//! Translation: the world-frame linear acceleration `u = q·a_body·g − g`
//! measured by the accelerometer, and the pan's motion made from it
//! (position, velocity, acceleration): the acceleration is exactly the
//! velocity's change over each step while the hand moves, and the velocity
//! the position's but for the return home after a stillness (below).
//!
//! Integrating `u` twice drifts without bound (a bias of 0.01 g is 5 m
//! after 10 s). Two models keep it bounded ([`TranslationModel`]):
//!
//! **Spring** (`clipped_vqf`'s): the motion is pulled back to rest by a
//! critically damped spring with time constant
//! [`FusionParams::translation_time_constant`] `τ` all the time:
//! `p̈ = u − 2ṗ/τ − p/τ²` (transfer function `1/(s + 1/τ)²`). A 13 cm toss
//! in 0.35 s shows as 8 cm, and the pan then sinks below rest.
//!
//! **Zero-velocity updates** (the default; the foot-mounted inertial
//! navigation technique): while the hand moves, `u` is integrated freely
//! (a spring of [`FusionParams::moving_time_constant`] only bounds the
//! drift of continuous motion). Where the remote is still (the fusion's
//! detector: `|a|` within [`FusionParams::still_accel`] of 1 g and the rate
//! under [`FusionParams::still_rate`] for [`FusionParams::still_time`]), its
//! true velocity and acceleration are zero and it is where the hand holds
//! the pan at rest: the velocity and acceleration read zero from then on,
//! the position the motion reached is handed over to a critically damped
//! third-order return home from rest (its velocity was its error)
//! ([`FusionParams::home_time`], slower where the way is so long that it
//! would go faster than [`FusionParams::home_speed`]: an error of tens of
//! centimetres, after a clipped shake, slides home instead of the pan
//! leaping under the rice), so the pan does not jump, and the
//! integration starts afresh from rest (the next motion inherits no
//! velocity error). The return is a correction of the estimate, not a
//! motion of the hand: it is not in the velocity and acceleration the
//! simulator gets (a 2 cm correction within 50 ms would push the rice at
//! some 16 m/s²; with it the tossing band's acceleration error on the
//! scripted tosses was 0.4–1.0 m/s², without it 0.06–0.10).
//!
//! Each step holds the acceleration `A` constant and moves
//! `v ← v + A·dt`, `p ← p + v·dt + ½A·dt²` (exact for that `A`, as the
//! simulator steps the rice); `A` is taken implicitly, at the end of the
//! step, so either spring is stable at any step and stiffness
//! (a held push overshoots its rest point `u·τ²` by under 10 %, even with
//! a step of 30 τ).

use nalgebra::{Rotation3, Vector3};

use super::params::{FusionParams, TranslationModel};
use crate::sim::pan::GRAVITY;

/// The world-frame linear acceleration the accelerometer `accel` (g, remote
/// frame) reads at orientation `r` (remote → world), gravity removed (m/s²).
/// A clipped reading still points the right way and is a lower bound on the
/// magnitude: far closer to the truth than none; no reading gives zero.
pub fn measured(accel: Option<Vector3<f64>>, r: &Rotation3<f64>) -> Vector3<f64> {
    match accel {
        Some(a) => r * a * GRAVITY - Vector3::new(0.0, 0.0, GRAVITY),
        None => Vector3::zeros(),
    }
}

/// What the translation takes from a sample (held over the steps until the next).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Measured {
    /// The linear acceleration the accelerometer read (world, gravity
    /// removed, m/s²).
    pub acceleration: Vector3<f64>,
    /// The remote is still (the fusion's detector).
    pub still: bool,
    /// The remote turns faster than [`FusionParams::free_rate`].
    pub turning: bool,
}

/// The fusion's stillness detector for the zero-velocity updates: the
/// remote is still once every sample of the last
/// [`FusionParams::still_time`] s read `|a|` within
/// [`FusionParams::still_accel`] of 1 g, changing by less than that from
/// the last, and a rate under [`FusionParams::still_rate`]. A toss passes
/// 1 g only for an instant, and its acceleration changes fast there.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StillDetector {
    since: Option<f64>,
    last: Option<Vector3<f64>>,
}

impl StillDetector {
    /// Takes a sample at `t`: accelerometer `accel` (g), rate `rate` (rad/s,
    /// bias removed); whether the remote is still.
    pub fn update(
        &mut self,
        t: f64,
        accel: Option<Vector3<f64>>,
        rate: Option<Vector3<f64>>,
        p: &FusionParams,
    ) -> bool {
        let last = std::mem::replace(&mut self.last, accel);
        let calm = match (accel, rate) {
            (Some(a), Some(w)) => {
                (a.norm() - 1.0).abs() < p.still_accel
                    && last.is_none_or(|l| (a - l).norm() < p.still_accel)
                    && w.norm() < p.still_rate
            }
            _ => false,
        };
        if !calm {
            self.since = None;
        }
        let since = *self.since.get_or_insert(t);
        calm && t - since >= p.still_time - 1e-9
    }
}

/// A position and velocity (world, SI).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct State {
    position: Vector3<f64>,
    velocity: Vector3<f64>,
}

impl State {
    /// A step pulled by a critically damped spring of `tau` toward `rest`;
    /// the step's acceleration. With `k = 1/τ` the step's `A` solves
    /// `A = u − 2k·v' − k²·(p' − rest)` at its end (`v' = v + A dt`,
    /// `p' = p + v dt + ½A dt²`).
    fn spring(&mut self, dt: f64, u: Vector3<f64>, rest: Vector3<f64>, tau: f64) -> Vector3<f64> {
        let k = 1.0 / tau;
        let pull = self.velocity * (2.0 * k) + (self.position + self.velocity * dt - rest) * (k * k);
        let a = (u - pull) / (1.0 + 2.0 * k * dt + 0.5 * (k * dt).powi(2));
        self.position += self.velocity * dt + a * (0.5 * dt * dt);
        self.velocity += a * dt;
        a
    }
}

/// The return home after a stillness: a displacement, velocity and
/// acceleration brought to zero by a critically damped third-order system
/// of time constant `τ` (`c⃛ = −c/τ³ − 3ċ/τ² − 3c̈/τ`), so the acceleration
/// stays continuous.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Homing {
    state: State,
    acceleration: Vector3<f64>,
    /// This return's time constant (s).
    tau: f64,
}

impl Homing {
    /// One step of `dt`: the jerk is taken at the step's end (stable at any
    /// step), the acceleration then held over the step.
    fn step(&mut self, dt: f64, tau: f64) {
        let (k, s) = (1.0 / tau, &mut self.state);
        let a = self.acceleration;
        let drive = (s.position + s.velocity * dt + a * (0.5 * dt * dt)) * k.powi(3)
            + (s.velocity + a * dt) * (3.0 * k * k)
            + a * (3.0 * k);
        let kd = k * dt;
        let jerk = -drive / (1.0 + 3.0 * kd + 3.0 * kd * kd + 0.5 * kd.powi(3));
        self.acceleration += jerk * dt;
        s.position += s.velocity * dt + self.acceleration * (0.5 * dt * dt);
        s.velocity += self.acceleration * dt;
    }
}

/// The pan's displacement from rest, its velocity and acceleration (world,
/// SI; see the module's account).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Translation {
    /// Velocity (m/s).
    pub velocity: Vector3<f64>,
    /// Displacement from rest (m).
    pub position: Vector3<f64>,
    /// The acceleration over the last step (m/s²): the measured one less the
    /// pull back to rest, so `Δvelocity = acceleration·dt` exactly while
    /// the hand moves; zero while it is still.
    pub acceleration: Vector3<f64>,
    /// Zero-velocity updates: the time moved since the last stillness (s).
    moving: f64,
    /// … the motion integrated since the last stillness.
    motion: State,
    /// … the position the motions reached at their stillnesses, on its way home.
    homing: Homing,
}

impl Translation {
    /// The current position is the rest position from now on (and the pan
    /// at rest there).
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// One step of `dt` with the sample's measurement held over it.
    pub fn advance(&mut self, dt: f64, m: Measured, p: &FusionParams) {
        match p.translation {
            TranslationModel::Spring => {
                let mut s = State { position: self.position, velocity: self.velocity };
                self.acceleration = s.spring(dt, m.acceleration, Vector3::zeros(), p.translation_time_constant);
                (self.position, self.velocity) = (s.position, s.velocity);
            }
            TranslationModel::Zupt => self.zupt(dt, m, p),
        }
    }

    /// A step of the zero-velocity-update model (see the module's account).
    fn zupt(&mut self, dt: f64, m: Measured, p: &FusionParams) {
        let u = m.acceleration;
        let a = if m.still {
            if self.moving > 0.0 || self.motion != State::default() {
                // the motion's velocity and acceleration were its error: the
                // position it reached goes home from rest (joining a return
                // still under way)
                let h = &mut self.homing;
                h.state.position += self.motion.position;
                // from rest, the way home's peak speed is 2/e² |c|/τ: no
                // faster than `home_speed`
                let slowest = 2.0 * (-2.0f64).exp() * h.state.position.norm() / p.home_speed;
                h.tau = p.home_time.max(slowest);
                (self.motion, self.moving) = (State::default(), 0.0);
            }
            Vector3::zeros()
        } else {
            self.moving += dt;
            if m.turning {
                // a fast turn's tilt errors read as large accelerations
                self.moving = self.moving.max(2.0 * p.free_motion);
            }
            // a toss moves freely; motion that goes on without a stop is
            // held to its rest by the continuous motion's spring
            let x = ((self.moving - p.free_motion) / p.free_motion).clamp(0.0, 1.0);
            let tau = p.free_time_constant + (p.moving_time_constant - p.free_time_constant) * x;
            self.motion.spring(dt, u, Vector3::zeros(), tau)
        };
        self.homing.step(dt, self.homing.tau.max(p.home_time));
        // the return home corrects the position only (see the module's account)
        self.position = self.motion.position + self.homing.state.position;
        self.velocity = self.motion.velocity;
        self.acceleration = a;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(tau: f64) -> FusionParams {
        FusionParams {
            translation: TranslationModel::Spring,
            translation_time_constant: tau,
            ..FusionParams::default()
        }
    }

    /// A moving sample's measurement.
    fn moving(acceleration: Vector3<f64>) -> Measured {
        Measured { acceleration, ..Measured::default() }
    }

    #[test]
    fn the_acceleration_is_the_change_of_the_velocity_and_the_velocity_of_the_position() {
        let p = params(0.4);
        let mut tr = Translation::default();
        let dt = 1.0 / 240.0;
        for k in 0..2000 {
            let t = k as f64 * dt;
            let u = Vector3::new(3.0 * (7.0 * t).sin(), 0.0, if t < 1.0 { 20.0 } else { -5.0 });
            let before = tr.clone();
            tr.advance(dt, moving(u), &p);
            let dv = (tr.velocity - before.velocity) / dt - tr.acceleration;
            let dp = tr.position - before.position - before.velocity * dt - tr.acceleration * (0.5 * dt * dt);
            assert!(dv.norm() < 1e-9 && dp.norm() < 1e-12, "step {k}: {dv:?} {dp:?}");
        }
    }

    /// A motion the hand did not make (0.3 s of 1 m/s² read, a tilt's
    /// error) and then stillness, stepped at `dt`: the pan's states.
    fn a_false_push_then_stillness(dt: f64) -> Vec<(Translation, bool)> {
        let p = FusionParams::default();
        let mut tr = Translation::default();
        let mut out = Vec::new();
        for k in 0..(0.6 / dt).round() as usize {
            let still = k as f64 * dt >= 0.3 - 1e-9;
            let acceleration = if still { Vector3::zeros() } else { Vector3::new(1.0, 0.0, 0.0) };
            tr.advance(dt, Measured { acceleration, still, turning: false }, &p);
            out.push((tr.clone(), still));
        }
        out
    }

    #[test]
    fn once_still_the_pan_returns_home_without_a_jump() {
        for dt in [0.01, 0.001] {
            let run = a_false_push_then_stillness(dt);
            let onset = run.iter().position(|r| r.1).unwrap();
            let at = |s: f64| &run[onset + (s / dt).round() as usize].0;
            let off = run[onset - 1].0.position.norm();
            assert!(off > 0.04, "{off}");
            // 0.1 s after the stillness began, velocity error and all: within 5 %
            assert!(at(0.1).position.norm() < 0.05 * off, "dt {dt}: {off} {:?}", at(0.1));
            assert!(at(0.25).position.norm() < 1e-4, "dt {dt}");
            // still: the velocity and acceleration the rice feels are zero
            for (t, still) in &run {
                assert!(!still || (t.velocity.norm() == 0.0 && t.acceleration.norm() == 0.0), "dt {dt}: {t:?}");
            }
            // moving: one kinematic state
            for w in run[..onset].windows(2) {
                let (a, b) = (&w[0].0, &w[1].0);
                let dv = (b.velocity - a.velocity) / dt - b.acceleration;
                let dp = b.position - a.position - a.velocity * dt - b.acceleration * (0.5 * dt * dt);
                assert!(dv.norm() < 1e-9 && dp.norm() < 1e-12, "dt {dt}: {dv:?} {dp:?}");
            }
            if dt < 0.005 {
                // no jump: at 1 ms steps the way home is a small part of
                // the offset per step
                let most = run[onset - 1..].windows(2).map(|w| (w[1].0.position - w[0].0.position).norm());
                let most = most.fold(0.0, f64::max);
                assert!(most < 0.1 * off, "{most} of {off}");
            }
        }
    }

    #[test]
    fn the_next_motion_inherits_no_velocity() {
        let p = FusionParams::default();
        let mut tr = Translation::default();
        let dt = 0.01;
        let push = Measured { acceleration: Vector3::new(0.0, 0.0, 2.0), ..Measured::default() };
        for _ in 0..30 {
            tr.advance(dt, push, &p);
        }
        // two samples of stillness (a flicker), then motion that reads nothing
        for _ in 0..2 {
            tr.advance(dt, Measured { still: true, ..Measured::default() }, &p);
        }
        for _ in 0..40 {
            tr.advance(dt, Measured::default(), &p);
        }
        assert!(tr.position.norm() < 1e-3 && tr.velocity.norm() < 1e-3, "{tr:?}");
    }

    /// A 13 cm toss in 0.35 s whose true acceleration is given at 100 Hz
    /// samples (the first `onset` s after the toss starts), still before and
    /// after: the largest position error while it moves (m).
    fn toss_error(smooth: bool, onset: f64) -> f64 {
        let (h, period, dt) = (0.13, 0.35, 0.01);
        let w = std::f64::consts::TAU / period;
        // the scored sessions' two toss shapes (`remote::moves`, which
        // itself reads the fusion: not imported here)
        let z = |u: f64| {
            let x = (u / period).clamp(0.0, 1.0);
            if smooth { 64.0 * h * (x * (1.0 - x)).powi(3) } else { h * (1.0 - (w * x * period).cos()) / 2.0 }
        };
        let p = FusionParams::default();
        let mut tr = Translation::default();
        let mut worst = 0.0f64;
        for k in 0..200 {
            let u = k as f64 * dt - 0.5 - onset;
            let inside = (0.0..period).contains(&u);
            let acc = if inside { (z(u + 1e-4) - 2.0 * z(u) + z(u - 1e-4)) / 1e-8 } else { 0.0 };
            let m =
                Measured { acceleration: Vector3::new(0.0, 0.0, acc), still: u < 0.0 || u > period, turning: false };
            tr.advance(dt, m, &p);
            if inside {
                worst = worst.max((tr.position.z - z(u)).abs());
            }
        }
        worst
    }

    #[test]
    fn a_toss_is_followed_as_closely_as_its_samples_allow() {
        let onsets = [0.0, 0.002, 0.005, 0.008];
        let worst = |smooth| onsets.iter().map(|&o| toss_error(smooth, o)).fold(0.0, f64::max);
        let (cosine, smooth) = (worst(false), worst(true));
        // a hand's smooth toss: 1.3 cm, within the 2 cm target (the
        // sample's acceleration held over the interval before it is half a
        // sample early, and the free motion's 10 s spring pulls 0.5 cm; a
        // trapezoid over the samples measured 0.7 cm)
        assert!(smooth < 0.015, "{smooth}");
        // a cosine toss's 21 m/s² step at the start cannot be placed within
        // its 10 ms sample interval: its velocity is up to 0.2 m/s off for
        // the whole toss, 3.0 cm (a trapezoid: 3.0 cm too)
        assert!(cosine > 0.025 && cosine > 2.0 * smooth, "{cosine} {smooth}");
    }

    #[test]
    fn a_held_push_settles_at_u_tau_squared_at_any_stiffness() {
        for (tau, dt) in [(0.4, 0.01), (0.4, 1.0 / 960.0), (0.001, 1.0 / 30.0), (0.01, 1.0 / 120.0)] {
            let mut tr = Translation::default();
            let u = Vector3::new(4.9, 0.0, 0.0);
            let bound = 4.9 * tau * tau;
            // the implicit step overshoots by 0.3 % at dt = τ/1.2 and 9 % at dt = 33τ
            for _ in 0..(20.0f64 * tau / dt).max(200.0) as usize {
                tr.advance(dt, moving(u), &params(tau));
                assert!(tr.position.x <= bound * 1.1, "tau {tau} dt {dt}: {:?}", tr.position);
            }
            assert!((tr.position.x - bound).abs() < 1e-3 * bound, "tau {tau} dt {dt}: {:?}", tr.position);
            assert!(tr.velocity.norm() < 1e-3 * bound / tau, "tau {tau} dt {dt}: {:?}", tr.velocity);
        }
    }

    #[test]
    fn a_short_push_returns_to_rest() {
        let p = params(0.4);
        let mut tr = Translation::default();
        let dt = 0.01;
        for k in 0..1000 {
            let u = if k < 10 { Vector3::new(0.0, 0.0, 20.0) } else { Vector3::zeros() };
            tr.advance(dt, moving(u), &p);
        }
        assert!(tr.position.norm() < 1e-6 && tr.velocity.norm() < 1e-6, "{tr:?}");
    }
}
