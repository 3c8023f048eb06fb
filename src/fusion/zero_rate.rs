//! The reference filters' zero-rate: the mean gyro over their first
//! [`REFERENCE_ZERO_RATE_S`] seconds, as a reference user would take it.

use nalgebra::Vector3;

use super::params::REFERENCE_ZERO_RATE_S;

/// The running mean of the gyro over the first samples.
#[derive(Debug, Clone, Default)]
pub(crate) struct ZeroRate {
    t0: Option<f64>,
    sum: Vector3<f64>,
    count: usize,
    mean: Vector3<f64>,
}

impl ZeroRate {
    /// Takes the sample at `t` (while within the first seconds) and returns
    /// the gyro minus the zero-rate.
    pub fn corrected(&mut self, t: f64, gyro: Vector3<f64>) -> Vector3<f64> {
        let t0 = *self.t0.get_or_insert(t);
        if t - t0 < REFERENCE_ZERO_RATE_S {
            self.sum += gyro;
            self.count += 1;
            self.mean = self.sum / self.count as f64;
        }
        gyro - self.mean
    }
}
