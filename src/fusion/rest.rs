//! Stillness detection from both sensors and the gyro bias learnt there: a
//! MotionPlus reads several °/s off its calibration block's zero, more than
//! a filter's internal bias estimate (clipped to ±2 °/s in VQF) absorbs
//! quickly.
//!
//! Stillness is judged by the sensors' variation, never their level: over
//! the last [`FusionParams::rest_time`] seconds the gyro's and the
//! accelerometer's spread (the root of the summed per-axis variances) must
//! stay under [`FusionParams::rest_gyro`] and [`FusionParams::rest_accel`].
//! A steady slow turn has little spread, so the accelerometer must also show
//! no trend: its least-squares slope over the window, the rate at which
//! gravity turns in the remote's frame, must stay under
//! [`FusionParams::rest_turn`]. Whatever the gyro reads on average then is
//! its bias, however far from the block's zero.

use std::collections::VecDeque;

use nalgebra::Vector3;

use super::params::FusionParams;
use super::rotation::alpha;

/// Per-axis sums of a vector and of its squares over a window.
#[derive(Debug, Clone, Copy, Default)]
struct Moments {
    sum: Vector3<f64>,
    squares: Vector3<f64>,
}

impl Moments {
    fn add(&mut self, v: Vector3<f64>) {
        self.sum += v;
        self.squares += v.component_mul(&v);
    }

    fn remove(&mut self, v: Vector3<f64>) {
        self.sum -= v;
        self.squares -= v.component_mul(&v);
    }

    /// The mean and the summed per-axis variance over `n` values.
    fn mean_and_variance(&self, n: f64) -> (Vector3<f64>, f64) {
        let inv = 1.0 / n;
        let mean = self.sum * inv;
        let variance = (self.squares * inv - mean.component_mul(&mean)).map(|v| v.max(0.0)).sum();
        (mean, variance)
    }
}

/// Sums for the least-squares slope of a vector over time.
#[derive(Debug, Clone, Copy, Default)]
struct Trend {
    t: f64,
    tt: f64,
    tv: Vector3<f64>,
}

impl Trend {
    fn add(&mut self, t: f64, v: Vector3<f64>) {
        self.t += t;
        self.tt += t * t;
        self.tv += v * t;
    }

    fn remove(&mut self, t: f64, v: Vector3<f64>) {
        self.t -= t;
        self.tt -= t * t;
        self.tv -= v * t;
    }

    /// The slope over `n` values whose sum is `sum` (per second).
    fn slope(&self, n: f64, sum: Vector3<f64>) -> Vector3<f64> {
        let spread = self.tt - self.t * self.t / n;
        if spread <= 0.0 { Vector3::zeros() } else { (self.tv - sum * (self.t / n)) / spread }
    }
}

/// One sample in the window (`t` from the window's epoch).
#[derive(Debug, Clone, Copy)]
struct Still {
    t: f64,
    gyro: Vector3<f64>,
    accel: Vector3<f64>,
}

/// The last `rest_time` seconds of samples with their running moments.
#[derive(Debug, Clone, Default)]
struct Window {
    samples: VecDeque<Still>,
    gyro: Moments,
    accel: Moments,
    trend: Trend,
    /// The time the samples' `t` count from (s).
    epoch: f64,
    /// Samples removed since the moments were last summed afresh.
    removed: usize,
}

impl Window {
    /// The running sums are summed afresh after this many removals, so
    /// rounding cannot build up.
    const RESUM: usize = 1024;

    fn clear(&mut self) {
        self.samples.clear();
        self.resum();
    }

    fn add(&mut self, s: &Still) {
        self.gyro.add(s.gyro);
        self.accel.add(s.accel);
        self.trend.add(s.t, s.accel);
    }

    fn remove(&mut self, s: &Still) {
        self.gyro.remove(s.gyro);
        self.accel.remove(s.accel);
        self.trend.remove(s.t, s.accel);
    }

    fn push(&mut self, t: f64, gyro: Vector3<f64>, accel: Vector3<f64>, span: f64) {
        if self.samples.is_empty() {
            self.epoch = t;
        }
        let s = Still { t: t - self.epoch, gyro, accel };
        self.samples.push_back(s);
        self.add(&s);
        // the oldest sample kept is the last one at least `span` old
        while self.samples.get(1).is_some_and(|f| f.t <= s.t - span) {
            if let Some(old) = self.samples.pop_front() {
                self.remove(&old);
                self.removed += 1;
            }
        }
        if self.removed >= Self::RESUM {
            self.resum();
        }
    }

    fn resum(&mut self) {
        let shift = self.samples.front().map_or(0.0, |f| f.t);
        self.epoch += shift;
        (self.gyro, self.accel, self.trend, self.removed) = Default::default();
        let samples = std::mem::take(&mut self.samples);
        for s in samples {
            let s = Still { t: s.t - shift, ..s };
            self.samples.push_back(s);
            self.add(&s);
        }
    }

    /// The gyro's mean when the window spans `span` and the spreads and
    /// the trend are under their thresholds.
    fn still_mean(&self, span: f64, p: &FusionParams) -> Option<Vector3<f64>> {
        let (first, last) = (self.samples.front()?, self.samples.back()?);
        if first.t > last.t - span + 1e-9 {
            return None;
        }
        let n = self.samples.len() as f64;
        // the cheapest test first: in motion the gyro's spread ends it
        let (gyro_mean, gyro_var) = self.gyro.mean_and_variance(n);
        if gyro_var >= p.rest_gyro * p.rest_gyro {
            return None;
        }
        let (_, accel_var) = self.accel.mean_and_variance(n);
        let turn = || self.trend.slope(n, self.accel.sum).norm_squared();
        (accel_var < p.rest_accel * p.rest_accel && turn() < p.rest_turn * p.rest_turn).then_some(gyro_mean)
    }
}

/// The gyro bias: seeded by a calibration, learnt whenever the remote is still.
#[derive(Debug, Clone)]
pub struct BiasLearner {
    bias: Vector3<f64>,
    known: bool,
    still: bool,
    window: Window,
}

impl BiasLearner {
    /// Seeded with a calibration's bias (rad/s), or unknown (zero).
    pub fn new(seed: Option<[f64; 3]>) -> Self {
        Self {
            bias: seed.map_or_else(Vector3::zeros, Vector3::from),
            known: seed.is_some(),
            still: false,
            window: Window::default(),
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

    /// The remote was still over the last `rest_time` seconds.
    pub fn still(&self) -> bool {
        self.still
    }

    /// Takes one sample; true when this sample made the bias known for the
    /// first time. A gap longer than `max_gap` starts the window afresh.
    pub fn update(
        &mut self,
        t: f64,
        dt: f64,
        accel: Option<Vector3<f64>>,
        gyro: Option<Vector3<f64>>,
        p: &FusionParams,
    ) -> bool {
        let (Some(gyro), Some(accel)) = (gyro, accel) else {
            self.still = false;
            return false;
        };
        if dt > p.max_gap {
            self.window.clear();
        }
        self.window.push(t, gyro, accel, p.rest_time);
        let mean = self.window.still_mean(p.rest_time, p);
        self.still = mean.is_some();
        let Some(mean) = mean else { return false };
        // the first stillness gives the bias at once; later ones refine it
        let k = if self.known { alpha(dt, p.bias_time_constant) } else { 1.0 };
        self.bias += (mean - self.bias) * k;
        let first = !self.known;
        self.known = true;
        first
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(learner: &mut BiasLearner, from: f64, to: f64, gyro: impl Fn(f64) -> Vector3<f64>, accel: Vector3<f64>) {
        let p = FusionParams::default();
        let mut t = from;
        while t < to {
            learner.update(t, 0.01, Some(accel), Some(gyro(t)), &p);
            t += 0.01;
        }
    }

    #[test]
    fn half_a_second_of_stillness_gives_the_bias_however_far_off() {
        let bias = Vector3::new(8f64.to_radians(), -6f64.to_radians(), 5f64.to_radians());
        let mut l = BiasLearner::new(None);
        run(&mut l, 0.0, 0.45, |_| bias, Vector3::z());
        assert!(!l.known(), "less than 0.5 s");
        run(&mut l, 0.45, 0.52, |_| bias, Vector3::z());
        assert!(l.known() && (l.bias() - bias).norm() < 1e-9, "{:?}", l.bias());
    }

    #[test]
    fn motion_is_not_stillness() {
        let mut l = BiasLearner::new(None);
        // a 3 °/s wobble at 2 Hz over a steady offset
        let wobble = |t: f64| Vector3::new(3f64.to_radians() * (12.0 * t).sin(), 0.0, 0.02);
        run(&mut l, 0.0, 3.0, wobble, Vector3::z());
        assert!(!l.known());
    }

    #[test]
    fn a_steady_slow_turn_is_not_stillness() {
        // 5 °/s about the remote's x: the gyro is steady, gravity turns
        let w = 5f64.to_radians();
        let p = FusionParams::default();
        let mut l = BiasLearner::new(None);
        for k in 0..300 {
            let t = k as f64 * 0.01;
            let a = Vector3::new(0.0, (w * t).sin(), (w * t).cos());
            l.update(t, 0.01, Some(a), Some(Vector3::new(w, 0.0, 0.0)), &p);
        }
        assert!(!l.known());
    }

    #[test]
    fn a_later_pause_refines_the_bias() {
        let (b1, b2) = (Vector3::new(0.05, 0.0, 0.0), Vector3::new(0.06, 0.01, 0.0));
        let mut l = BiasLearner::new(Some(b1.into()));
        run(&mut l, 0.0, 0.6, |_| b2, Vector3::z());
        let early = (l.bias() - b2).norm();
        run(&mut l, 0.6, 15.0, |_| b2, Vector3::z());
        assert!(early > 1e-3 && (l.bias() - b2).norm() < 1e-4, "{early} {:?}", l.bias());
    }
}
