//! The inclination from a low-passed accelerometer vector: chahan's own
//! filter keeps its gyro-frame vector here, and a remote without a
//! MotionPlus has nothing else (the tilt is then the accelerometer's alone).

use nalgebra::{UnitQuaternion, Vector3};

use super::params::FusionParams;
use super::rotation::alpha;

/// A low-passed accelerometer vector and the rotation taking it to "up".
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Inclination {
    /// The low-passed vector (g), if any sample came.
    pub filtered: Option<Vector3<f64>>,
    /// The rotation taking `filtered` to world up.
    pub q_inc: UnitQuaternion<f64>,
}

impl Default for Inclination {
    fn default() -> Self {
        Self { filtered: None, q_inc: UnitQuaternion::identity() }
    }
}

impl Inclination {
    /// Low-passes `a` with the fraction `k` (the first vector is taken as
    /// it is) and turns "up" toward the result.
    pub fn pull(&mut self, a: Vector3<f64>, k: Option<f64>) {
        let f = match (self.filtered, k) {
            (Some(f), Some(k)) => f + (a - f) * k,
            _ => a,
        };
        self.filtered = Some(f);
        if let Some(q) = UnitQuaternion::rotation_between(&f, &Vector3::z()) {
            self.q_inc = q;
        }
    }

    /// A remote without MotionPlus: the accelerometer low-passed with
    /// [`FusionParams::accel_only_time_constant`] is the tilt (linear
    /// accelerations then tilt the pan: nothing can tell them from
    /// gravity), clipped samples skipped.
    pub fn accel_only(&mut self, dt: f64, accel: Option<Vector3<f64>>, p: &FusionParams) {
        let Some(a) = accel.filter(|a| !p.clipped(a)) else { return };
        self.pull(a, (dt > 0.0).then(|| alpha(dt, p.accel_only_time_constant)));
    }
}
