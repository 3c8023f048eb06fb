//! Translation: the world-frame linear acceleration `a = q·a_body·g − g`,
//! integrated twice with leaks toward rest (exact exponential decay with
//! time constant [`FusionParams::translation_time_constant`], stable at any
//! step).

use nalgebra::{Rotation3, Vector3};

use super::params::FusionParams;
use super::rotation::alpha;
use crate::sim::pan::GRAVITY;

/// The pan's displacement from rest, its velocity and acceleration (world, SI).
#[derive(Debug, Clone)]
pub struct Translation {
    /// Velocity (m/s).
    pub velocity: Vector3<f64>,
    /// Displacement from rest (m).
    pub position: Vector3<f64>,
    /// Linear acceleration, gravity removed (m/s²).
    pub acceleration: Vector3<f64>,
    /// The leak factor `e^{−dt/τ}` for the step `keep.0`.
    keep: (f64, f64),
}

impl Default for Translation {
    fn default() -> Self {
        Self {
            velocity: Vector3::zeros(),
            position: Vector3::zeros(),
            acceleration: Vector3::zeros(),
            keep: (f64::NAN, 0.0),
        }
    }
}

impl Translation {
    /// The current position is the rest position from now on.
    pub fn reset(&mut self) {
        self.velocity = Vector3::zeros();
        self.position = Vector3::zeros();
    }

    /// One step with the accelerometer `accel` (g, remote frame) and the
    /// orientation `r` (remote → world).
    pub fn update(&mut self, dt: f64, accel: Option<Vector3<f64>>, r: &Rotation3<f64>, p: &FusionParams) {
        let tau = p.translation_time_constant;
        if self.keep.0 != dt {
            self.keep = (dt, 1.0 - alpha(dt, tau));
        }
        let keep = self.keep.1;
        // A clipped reading still points the right way and is a lower bound
        // on the magnitude: far closer to the truth than no acceleration.
        let acc = match accel {
            Some(a) => r * a * GRAVITY - Vector3::new(0.0, 0.0, GRAVITY),
            None => Vector3::zeros(),
        };
        // exact for a constant acceleration over the step, with both leaks
        self.velocity = self.velocity * keep + acc * (tau * (1.0 - keep));
        self.position = self.position * keep + self.velocity * (tau * (1.0 - keep));
        self.acceleration = acc;
    }
}
