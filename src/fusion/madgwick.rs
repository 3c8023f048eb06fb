//! Reference: Madgwick's filter (the `ahrs` crate, β = [`MADGWICK_BETA`]),
//! fed the gyro minus the [`ZeroRate`] of its first samples. For
//! comparison only.

use nalgebra::UnitQuaternion;

use super::filter::{FilterInput, TiltFilter};
use super::params::MADGWICK_BETA;
use super::zero_rate::ZeroRate;

/// The Madgwick reference's state (built at the first sample with a step).
#[derive(Default)]
pub struct MadgwickReference {
    filter: Option<Box<ahrs::Madgwick<f64>>>,
    zero_rate: ZeroRate,
    orientation: Option<UnitQuaternion<f64>>,
}

impl std::fmt::Debug for MadgwickReference {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("MadgwickReference")
    }
}

impl TiltFilter for MadgwickReference {
    fn update(&mut self, input: &FilterInput) {
        use ahrs::Ahrs as _;
        let (Some(a), Some(gyro)) = (input.accel, input.gyro) else { return };
        let filter = match self.filter.as_mut() {
            Some(f) => f,
            // the filter is built with the sample period
            None if input.dt > 0.0 => self.filter.insert(Box::new(ahrs::Madgwick::new(input.dt, MADGWICK_BETA))),
            None => return,
        };
        let w = self.zero_rate.corrected(input.t, gyro);
        if let Ok(q) = filter.update_imu(&w, &a) {
            self.orientation = Some(*q);
        }
    }

    fn orientation(&self) -> UnitQuaternion<f64> {
        self.orientation.unwrap_or_else(UnitQuaternion::identity)
    }
}
