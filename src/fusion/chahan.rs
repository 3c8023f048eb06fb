//! chahan's own filter ([`Filter::Chahan`](super::Filter::Chahan)): the gyro
//! integrated exactly (strapdown, `q_gyr ← q_gyr·Exp((ω − b) dt)`), the
//! accelerometer rotated into the gyro's frame and low-passed there with a
//! time constant that lengthens with the violence of the motion,
//! `q = q_inc·q_gyr` with `q_inc` the rotation taking the filtered vector to
//! "up" (the structure of VQF without its bias filter), and the clipping
//! handling of the default filter. Without a gyro, the accelerometer alone.

use nalgebra::UnitQuaternion;

use super::accel_only::Inclination;
use super::filter::{FilterInput, TiltFilter};
use super::params::FusionParams;
use super::rotation::alpha;

/// chahan's own filter's state.
#[derive(Debug, Clone)]
pub struct ChahanFilter {
    params: FusionParams,
    q_gyr: UnitQuaternion<f64>,
    inclination: Inclination,
    frozen_until: f64,
    violence: f64,
}

impl ChahanFilter {
    /// A filter at rest, level.
    pub fn new(params: FusionParams) -> Self {
        Self {
            params,
            q_gyr: UnitQuaternion::identity(),
            inclination: Inclination::default(),
            frozen_until: f64::NEG_INFINITY,
            violence: 0.0,
        }
    }

    /// The accelerometer's pull, unless clipping froze it.
    fn correct(&mut self, input: &FilterInput) {
        let p = &self.params;
        let Some(a) = input.accel else { return };
        if p.clipped(&a) {
            self.frozen_until = input.t + p.clip_recovery;
        }
        if input.t < self.frozen_until {
            return;
        }
        let a_i = self.q_gyr * a;
        // the time constant: short while the motion is gentle, long while violent
        self.violence += ((a.norm() - 1.0).abs() - self.violence) * alpha(input.dt, 1.0);
        let calm = p.calm_time_constant.min(p.accel_time_constant);
        let tau = calm + (p.accel_time_constant - calm) * (self.violence / p.violent_g).min(1.0);
        self.inclination.pull(a_i, (input.dt > 0.0).then(|| alpha(input.dt, tau)));
    }
}

impl TiltFilter for ChahanFilter {
    fn update(&mut self, input: &FilterInput) {
        let Some(w) = input.gyro else {
            self.q_gyr = UnitQuaternion::identity();
            self.inclination.accel_only(input.dt, input.accel, &self.params);
            return;
        };
        // strapdown: each report's rate over the interval before it (a
        // MotionPlus rate is the mean over its sample period; measured on
        // the BROAD trials: the trapezoid of the two end rates is worse,
        // 1.40° against 1.09° mean error)
        if input.dt > 0.0 && input.dt <= self.params.max_gap {
            self.q_gyr *= UnitQuaternion::from_scaled_axis((w - input.bias) * input.dt);
        }
        self.correct(input);
    }

    fn orientation(&self) -> UnitQuaternion<f64> {
        self.inclination.q_inc * self.q_gyr
    }

    fn bias_learnt(&mut self) {
        // at rest the accelerometer alone is the inclination
        self.inclination.filtered = None;
    }
}
