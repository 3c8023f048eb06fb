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

    /// The time from the window's first sample to its last (s).
    fn span(&self) -> f64 {
        match (self.samples.front(), self.samples.back()) {
            (Some(a), Some(b)) => b.t - a.t,
            _ => 0.0,
        }
    }

    /// The gyro's mean when the window spans `span`, the gyro's spread is
    /// under `gyro`, the accelerometer's under `accel` and (with `turn`) its
    /// trend under that.
    fn still_mean(&self, span: f64, (gyro, accel, turn): (f64, f64, Option<f64>)) -> Option<Vector3<f64>> {
        let (first, last) = (self.samples.front()?, self.samples.back()?);
        if first.t > last.t - span + 1e-9 {
            return None;
        }
        let n = self.samples.len() as f64;
        // the cheapest test first: in motion the gyro's spread ends it
        let (gyro_mean, gyro_var) = self.gyro.mean_and_variance(n);
        if gyro_var >= gyro * gyro {
            return None;
        }
        let (_, accel_var) = self.accel.mean_and_variance(n);
        let turning = |limit: f64| self.trend.slope(n, self.accel.sum).norm_squared() >= limit * limit;
        (accel_var < accel * accel && !turn.is_some_and(turning)).then_some(gyro_mean)
    }
}

/// What a sample did to the bias.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BiasEvent {
    /// Nothing the filter must hear of.
    None,
    /// No bias is known yet and a hand held still gave a new guess.
    Guessed,
    /// The bias became known for the first time.
    Learnt,
}

/// The gyro bias: seeded by a calibration, learnt whenever the remote is
/// still; guessed (while none is known) while a hand holds it still.
#[derive(Debug, Clone)]
pub struct BiasLearner {
    bias: Vector3<f64>,
    known: bool,
    still: bool,
    window: Window,
    /// While no bias is known: the current stretch of the hand held still
    /// (its last [`FusionParams::hand_rest_time`] s at most).
    hand: Window,
    /// … and the last [`FusionParams::hand_guess_time`] s, the stretch's gate.
    gate: Window,
    /// Until a bias is known: the span (s) of the stillness the guess in
    /// `bias` came from (0: none).
    guessed_from: f64,
}

impl BiasLearner {
    /// Seeded with a calibration's bias (rad/s), or unknown (zero).
    pub fn new(seed: Option<[f64; 3]>) -> Self {
        Self {
            bias: seed.map_or_else(Vector3::zeros, Vector3::from),
            known: seed.is_some(),
            still: false,
            window: Window::default(),
            hand: Window::default(),
            gate: Window::default(),
            guessed_from: 0.0,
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

    /// Takes one sample; what it did to the bias. A gap longer than
    /// `max_gap` starts the window afresh.
    pub fn update(
        &mut self,
        t: f64,
        dt: f64,
        accel: Option<Vector3<f64>>,
        gyro: Option<Vector3<f64>>,
        p: &FusionParams,
    ) -> BiasEvent {
        let (Some(gyro), Some(accel)) = (gyro, accel) else {
            self.still = false;
            return BiasEvent::None;
        };
        if dt > p.max_gap {
            self.window.clear();
            self.hand.clear();
            self.gate.clear();
        }
        self.window.push(t, gyro, accel, p.rest_time);
        let mean = self.window.still_mean(p.rest_time, (p.rest_gyro, p.rest_accel, Some(p.rest_turn)));
        self.still = mean.is_some();
        let mean = match mean {
            Some(m) => m,
            None if !self.known && p.hand_rest_gyro > 0.0 => {
                return if self.guess(t, gyro, accel, p) { BiasEvent::Guessed } else { BiasEvent::None };
            }
            None => return BiasEvent::None,
        };
        self.guessed_from = 0.0;
        // the first stillness gives the bias at once; later ones refine it
        let k = if self.known { alpha(dt, p.bias_time_constant) } else { 1.0 };
        self.bias += (mean - self.bias) * k;
        let first = !self.known;
        self.known = true;
        if first { BiasEvent::Learnt } else { BiasEvent::None }
    }
}

impl BiasLearner {
    /// Until a bias is known, the gyro's mean over the longest stillness of
    /// the hand seen so far (at least [`FusionParams::hand_guess_time`], at
    /// most [`FusionParams::hand_rest_time`]) is the best guess. A stretch
    /// starts where the last `hand_guess_time` s (the gate) are still and
    /// ends where they are not, so a moment of stillness right after motion
    /// counts. It stays a guess: a hand that seems still may be turning
    /// slowly, so the filter keeps estimating the bias in motion as when
    /// none is known, from the guess instead of from nothing.
    fn guess(&mut self, t: f64, gyro: Vector3<f64>, accel: Vector3<f64>, p: &FusionParams) -> bool {
        let limits = (p.hand_rest_gyro, p.hand_rest_accel, Some(p.rest_turn));
        self.gate.push(t, gyro, accel, p.hand_guess_time);
        if self.gate.still_mean(p.hand_guess_time, limits).is_none() {
            self.hand.clear();
            return false;
        }
        self.hand.push(t, gyro, accel, p.hand_rest_time);
        // a new stretch (or one the longer view finds turning) starts with the gate's samples
        if self.hand.span() < p.hand_guess_time - 1e-9 || self.hand.still_mean(0.0, limits).is_none() {
            self.hand.clear();
            for s in &self.gate.samples {
                self.hand.push(s.t + self.gate.epoch, s.gyro, s.accel, p.hand_rest_time);
            }
        }
        let span = self.hand.span();
        // a steady turn about the vertical is no bias: a guess is at most
        // the offset a unit may have
        if span >= self.guessed_from
            && let Some(m) = self.hand.still_mean(0.0, limits).filter(|m| m.norm() <= p.vqf_unknown_bias)
        {
            self.bias = m;
            self.guessed_from = span;
            return true;
        }
        false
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
    fn a_quarter_second_of_stillness_gives_the_bias_however_far_off() {
        let bias = Vector3::new(8f64.to_radians(), -6f64.to_radians(), 5f64.to_radians());
        let mut l = BiasLearner::new(None);
        run(&mut l, 0.0, 0.2, |_| bias, Vector3::z());
        assert!(!l.known(), "less than 0.25 s");
        run(&mut l, 0.2, 0.27, |_| bias, Vector3::z());
        assert!(l.known() && (l.bias() - bias).norm() < 1e-9, "{:?}", l.bias());
    }

    #[test]
    fn motion_is_not_stillness() {
        // a 3 °/s wobble over a steady offset: at 2 Hz against half-second
        // rests, at 4 Hz against the default's quarter second (a window
        // shorter than about a period of the wobble would take its peak for a rest)
        for (hz, rest_time) in [(2.0, 0.5), (4.0, 0.25)] {
            let mut l = BiasLearner::new(None);
            let p = FusionParams { rest_time, hand_rest_gyro: 0.0, ..FusionParams::default() };
            let wobble = |t: f64| Vector3::new(3f64.to_radians() * (std::f64::consts::TAU * hz * t).sin(), 0.0, 0.02);
            let mut t = 0.0;
            while t < 3.0 {
                l.update(t, 0.01, Some(Vector3::z()), Some(wobble(t)), &p);
                t += 0.01;
            }
            assert!(!l.known(), "{hz} Hz");
        }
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
    fn a_hand_held_still_gives_a_guess_and_a_table_rest_the_bias() {
        let bias = Vector3::new(4f64.to_radians(), -3f64.to_radians(), 2f64.to_radians());
        // a tremor of about 3 °/s at 6–10 Hz about each axis
        let tremor = |t: f64| {
            let w = |hz: f64, phase: f64| 3f64.to_radians() * (std::f64::consts::TAU * hz * t + phase).sin();
            bias + Vector3::new(w(8.3, 0.0), w(9.7, 1.0), w(6.1, 2.0))
        };
        let mut l = BiasLearner::new(None);
        run(&mut l, 0.0, 0.05, tremor, Vector3::z());
        assert_eq!(l.bias(), Vector3::zeros(), "no guess from 50 ms");
        run(&mut l, 0.05, 2.0, tremor, Vector3::z());
        assert!(!l.known() && !l.still());
        assert!((l.bias() - bias).norm() < 0.15f64.to_radians(), "the guess: {:?}", l.bias());
        run(&mut l, 2.0, 2.6, |_| bias, Vector3::z());
        // the first window still holds the tremor's last samples (about
        // 0.1 °/s off); later rests refine it
        assert!(l.known() && (l.bias() - bias).norm() < 0.15f64.to_radians(), "{} {:?}", l.known(), l.bias());
        let legacy = FusionParams::for_filter(crate::fusion::Filter::ClippedVqf);
        let mut l = BiasLearner::new(None);
        for k in 0..300 {
            let t = k as f64 * 0.01;
            l.update(t, 0.01, Some(Vector3::z()), Some(tremor(t)), &legacy);
        }
        assert!(!l.known() && l.bias() == Vector3::zeros(), "clipped_vqf guesses nothing from a hand");
    }

    #[test]
    fn a_moment_of_stillness_right_after_motion_gives_a_guess() {
        // two seconds of a hand tilting the remote about (tens of °/s), then
        // 0.4 s held still with its tremor: the guess comes from the 0.4 s
        let bias = Vector3::new(4f64.to_radians(), -3f64.to_radians(), 2f64.to_radians());
        let p = FusionParams::default();
        let mut l = BiasLearner::new(None);
        let tremor = |t: f64| {
            let w = |hz: f64, phase: f64| 3f64.to_radians() * (std::f64::consts::TAU * hz * t + phase).sin();
            Vector3::new(w(8.3, 0.0), w(9.7, 1.0), w(6.1, 2.0))
        };
        for k in 0..240 {
            let t = k as f64 * 0.01;
            let (rate, accel) = if t < 2.0 {
                let angle = 0.3 * (1.5 * t).sin();
                (Vector3::new(0.45 * (1.5 * t).cos(), 0.0, 0.0), Vector3::new(0.0, angle.sin(), angle.cos()))
            } else {
                (tremor(t), Vector3::z())
            };
            l.update(t, 0.01, Some(accel), Some(bias + rate), &p);
        }
        assert!(!l.known());
        // (the tremor's mean over 0.4 s is some tenths of a °/s; no guess: 5.4 °/s off)
        assert!((l.bias() - bias).norm() < 0.6f64.to_radians(), "the guess: {:?}", l.bias());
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
