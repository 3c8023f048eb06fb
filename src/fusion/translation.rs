//! Translation: the world-frame linear acceleration `u = q·a_body·g − g`
//! measured by the accelerometer, and the pan's motion made from it: one
//! kinematic state (position, velocity, acceleration) in which the
//! acceleration is exactly the velocity's change over each step and the
//! velocity the position's.
//!
//! Integrating `u` twice drifts without bound (a bias of 0.01 g is 5 m
//! after 10 s), so the motion is pulled back to rest by a critically damped
//! spring with time constant [`FusionParams::translation_time_constant`] `τ`:
//! `p̈ = u − 2ṗ/τ − p/τ²`. Its transfer function `1/(s + 1/τ)²` is the one of
//! the two exponential leaks this replaces (velocity and position each
//! leaking with `τ`), but the acceleration handed on now includes the
//! leak's terms, so rice moved by the acceleration (in the pan frame) and
//! particles moved by the velocity and position (in the world) see one and
//! the same pan.
//!
//! Each step holds the acceleration `A` constant and moves
//! `v ← v + A·dt`, `p ← p + v·dt + ½A·dt²` (exact for that `A`, as the
//! simulator steps the rice); `A` is taken implicitly, at the end of the
//! step, so the spring is stable at any step and stiffness
//! (a held push overshoots its rest point `u·τ²` by under 10 %, even with
//! a step of 30 τ).

use nalgebra::{Rotation3, Vector3};

use super::params::FusionParams;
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

/// The pan's displacement from rest, its velocity and acceleration (world,
/// SI): one kinematic state (see the module's account).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Translation {
    /// Velocity (m/s).
    pub velocity: Vector3<f64>,
    /// Displacement from rest (m).
    pub position: Vector3<f64>,
    /// The acceleration over the last step (m/s²): the measured one less the
    /// spring's pull back to rest, so `Δvelocity = acceleration·dt` exactly.
    pub acceleration: Vector3<f64>,
}

impl Translation {
    /// The current position is the rest position from now on (and the pan
    /// at rest there).
    pub fn reset(&mut self) {
        self.velocity = Vector3::zeros();
        self.position = Vector3::zeros();
    }

    /// One step of `dt` with the measured acceleration `u` (m/s², world,
    /// gravity removed) held over it. With `k = 1/τ` the step's `A` solves
    /// `A = u − 2k·v' − k²·p'` at its end (`v' = v + A dt`,
    /// `p' = p + v dt + ½A dt²`).
    pub fn advance(&mut self, dt: f64, u: Vector3<f64>, p: &FusionParams) {
        let k = 1.0 / p.translation_time_constant;
        let pull = self.velocity * (2.0 * k) + (self.position + self.velocity * dt) * (k * k);
        let a = (u - pull) / (1.0 + 2.0 * k * dt + 0.5 * (k * dt).powi(2));
        self.position += self.velocity * dt + a * (0.5 * dt * dt);
        self.velocity += a * dt;
        self.acceleration = a;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(tau: f64) -> FusionParams {
        FusionParams { translation_time_constant: tau, ..FusionParams::default() }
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
            tr.advance(dt, u, &p);
            let dv = (tr.velocity - before.velocity) / dt - tr.acceleration;
            let dp = tr.position - before.position - before.velocity * dt - tr.acceleration * (0.5 * dt * dt);
            assert!(dv.norm() < 1e-9 && dp.norm() < 1e-12, "step {k}: {dv:?} {dp:?}");
        }
    }

    #[test]
    fn a_held_push_settles_at_u_tau_squared_at_any_stiffness() {
        for (tau, dt) in [(0.4, 0.01), (0.4, 1.0 / 960.0), (0.001, 1.0 / 30.0), (0.01, 1.0 / 120.0)] {
            let mut tr = Translation::default();
            let u = Vector3::new(4.9, 0.0, 0.0);
            let bound = 4.9 * tau * tau;
            // the implicit step overshoots by 0.3 % at dt = τ/1.2 and 9 % at dt = 33τ
            for _ in 0..(20.0f64 * tau / dt).max(200.0) as usize {
                tr.advance(dt, u, &params(tau));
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
            tr.advance(dt, u, &p);
        }
        assert!(tr.position.norm() < 1e-6 && tr.velocity.norm() < 1e-6, "{tr:?}");
    }
}
