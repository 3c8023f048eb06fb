//! Rest detection from both sensors and the gyro bias learnt at rest: a
//! MotionPlus reads several °/s off its calibration block's zero, more than
//! a filter's internal bias estimate (clipped to ±2 °/s in VQF) can absorb.

use nalgebra::Vector3;

use super::params::FusionParams;
use super::rotation::alpha;

/// Rest detection from both sensors (short means and deviations).
#[derive(Debug, Clone, Default)]
struct Rest {
    started: bool,
    gyro_mean: Vector3<f64>,
    accel_mean: Vector3<f64>,
    since: Option<f64>,
}

impl Rest {
    /// Updates (`factor`: the 0.5 s means' low-pass fraction for this step)
    /// and says whether the remote has rested for `rest_time`. A
    /// slow steady turn also has a small deviation from its own mean, so
    /// the mean must also lie near the bias already learned (within
    /// `rest_gyro_offset`; the first rest may be anywhere within 10 °/s).
    fn update(
        &mut self,
        t: f64,
        factor: f64,
        gyro: Vector3<f64>,
        accel: Vector3<f64>,
        bias: Option<Vector3<f64>>,
        p: &FusionParams,
    ) -> bool {
        let k = if self.started { factor } else { 1.0 };
        self.started = true;
        self.gyro_mean += (gyro - self.gyro_mean) * k;
        self.accel_mean += (accel - self.accel_mean) * k;
        // (squared norms against squared thresholds: no square roots)
        let within = |v: Vector3<f64>, limit: f64| v.norm_squared() < limit * limit;
        let offset =
            bias.map_or(within(self.gyro_mean, 10f64.to_radians()), |b| within(self.gyro_mean - b, p.rest_gyro_offset));
        let calm =
            within(gyro - self.gyro_mean, p.rest_gyro) && within(accel - self.accel_mean, p.rest_accel) && offset;
        if !calm {
            self.since = None;
            return false;
        }
        let since = *self.since.get_or_insert(t);
        t - since >= p.rest_time
    }
}

/// The gyro bias: seeded by a calibration, learnt whenever the remote rests.
#[derive(Debug, Clone)]
pub struct BiasLearner {
    bias: Vector3<f64>,
    known: bool,
    rest: Rest,
    /// The rest means' low-pass fraction for the step `factor.0`.
    factor: (f64, f64),
}

impl BiasLearner {
    /// Seeded with a calibration's bias (rad/s), or unknown (zero).
    pub fn new(seed: Option<[f64; 3]>) -> Self {
        Self {
            bias: seed.map_or_else(Vector3::zeros, Vector3::from),
            known: seed.is_some(),
            rest: Rest::default(),
            factor: (f64::NAN, 0.0),
        }
    }

    /// The estimate (rad/s, remote frame).
    pub fn bias(&self) -> Vector3<f64> {
        self.bias
    }

    /// A bias was seeded or learnt.
    pub fn known(&self) -> bool {
        self.known
    }

    /// Takes one sample; true when this sample made the bias known for the
    /// first time.
    pub fn update(
        &mut self,
        t: f64,
        dt: f64,
        accel: Option<Vector3<f64>>,
        gyro: Option<Vector3<f64>>,
        p: &FusionParams,
    ) -> bool {
        let (Some(w), Some(a)) = (gyro, accel) else { return false };
        if self.factor.0 != dt {
            self.factor = (dt, alpha(dt, 0.5));
        }
        let known = self.known.then_some(self.bias);
        if !self.rest.update(t, self.factor.1, w, a, known, p) {
            return false;
        }
        let k = if self.known { alpha(dt, p.bias_time_constant) } else { 1.0 };
        self.bias += (self.rest.gyro_mean - self.bias) * k;
        let first = !self.known;
        self.known = true;
        first
    }
}
