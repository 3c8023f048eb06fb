//! The default filter ([`Filter::ClippedVqf`](super::Filter::ClippedVqf)):
//! VQF's core (Laidig & Seel 2023, the `vqf-rs` port: the accelerometer
//! low-passed in an almost-inertial frame, Kalman estimation of the
//! remaining bias in motion and at rest) fed the gyro minus the bias learnt
//! at rest, with chahan's clipping handling in front of it.
//!
//! **Clipping.** The accelerometer saturates at about ±3.4 g. A clipped
//! sample is not gravity plus the true linear acceleration, and skipping
//! just it leaves the low-pass with the other half of a velocity change
//! (the braking after a clipped push), which tilts the estimate. So no
//! accelerometer update happens from a clipped sample until
//! [`FusionParams::clip_recovery`] seconds after the last one (meanwhile
//! the orientation follows the gyro alone); then the low-pass continues from
//! what it held.
//!
//! **Until a bias is known** (neither seeded by a calibration nor learnt at
//! a rest) VQF runs with a short `τ_acc` ([`FusionParams::vqf_unknown_tau_acc`])
//! and a motion bias estimate wide and loose enough for the whole offset
//! ([`FusionParams::vqf_unknown_bias`]): VQF's motion bias estimation
//! (Laidig & Seel 2023, §3.3: the inclination correction's horizontal rate
//! as a measurement of the bias in a Kalman filter) learns it while the
//! remote moves. Once that estimate is certain to
//! [`FusionParams::bias_known_sigma`], or a rest gives the bias, VQF
//! continues with the long `τ_acc`; a rest also feeds the samples so far
//! again with the bias it gave.

use nalgebra::{UnitQuaternion, Vector3};

use super::accel_only::Inclination;
use super::filter::{FilterInput, TiltFilter};
use super::params::FusionParams;
use crate::sim::pan::GRAVITY;

/// VQF's state and the input it took before the bias was first learnt
/// (fed again once it is).
struct VqfCore {
    filter: Box<vqf_rs::VQF>,
    history: Vec<VqfInput>,
    /// More than [`VqfCore::HISTORY`] samples came before a rest: the history
    /// is dropped, and the filter takes the learnt bias as a step.
    overflowed: bool,
    /// Fed a known bias, or its own estimate has converged: the long `τ_acc`.
    converged: bool,
    /// The accelerometer readings since VQF's last accelerometer update.
    pending: AccelMean,
}

/// Accelerometer readings averaged over [`AccelMean::every`] samples: VQF
/// takes the accelerometer at a lower rate than the gyro
/// ([`FusionParams::vqf_acc_period`]). The readings are averaged in VQF's
/// almost-inertial frame (each turned by the gyro's orientation at its
/// sample, the mean turned back by the current one), as VQF filters them:
/// a body-frame mean would blur them while the remote turns.
#[derive(Debug, Clone, Copy)]
struct AccelMean {
    every: usize,
    samples: usize,
    readings: usize,
    sum: Vector3<f64>,
}

impl AccelMean {
    /// `every` samples of `dt` per update.
    fn new(dt: f64, p: &FusionParams) -> Self {
        let every = (p.vqf_acc_period / dt).round().max(1.0) as usize;
        Self { every, samples: 0, readings: 0, sum: Vector3::zeros() }
    }

    /// Takes one sample's reading (if any); the mean once `every` samples
    /// have passed and at least one gave a reading.
    fn take(
        &mut self,
        accel: Option<Vector3<f64>>,
        gyro_frame: impl Fn() -> UnitQuaternion<f64>,
    ) -> Option<Vector3<f64>> {
        if self.every == 1 {
            return accel;
        }
        let gyro_frame = gyro_frame();
        self.samples += 1;
        if let Some(a) = accel {
            self.sum += gyro_frame * a;
            self.readings += 1;
        }
        if self.samples < self.every {
            return None;
        }
        let mean = (self.readings > 0).then(|| gyro_frame.inverse_transform_vector(&(self.sum / self.readings as f64)));
        (self.samples, self.readings, self.sum) = (0, 0, Vector3::zeros());
        mean
    }
}

/// One sample as VQF takes it: the raw gyro (if integrated) and the
/// accelerometer (if not frozen by clipping).
#[derive(Debug, Clone, Copy)]
struct VqfInput {
    dt: f64,
    gyro: Option<Vector3<f64>>,
    accel: Option<Vector3<f64>>,
}

impl VqfCore {
    /// VQF for the step `dt`; with `known`, fed a known bias, otherwise
    /// set up to find the whole bias in motion.
    fn new(dt: f64, p: &FusionParams, known: bool) -> Self {
        let defaults = vqf_rs::Params { rest_bias_est_enabled: p.vqf_rest_bias, ..vqf_rs::Params::default() };
        let params = if known {
            vqf_rs::Params { tau_acc: p.vqf_tau_acc, ..defaults }
        } else {
            let wide = p.vqf_unknown_bias.to_degrees();
            vqf_rs::Params { tau_acc: p.vqf_unknown_tau_acc, bias_sigma_init: wide, bias_clip: wide, ..defaults }
        };
        let pending = AccelMean::new(dt, p);
        let acc_ts = dt * pending.every as f64;
        Self {
            filter: Box::new(vqf_rs::VQF::new(dt, Some(acc_ts), None, Some(params))),
            history: Vec::new(),
            overflowed: false,
            converged: known,
            pending,
        }
    }

    /// VQF's own bias estimate (on top of the bias it is fed).
    fn own_bias(&self) -> Vector3<f64> {
        Vector3::from(self.filter.bias_estimate().0)
    }

    /// The uncertainty of the bias estimate across the current vertical
    /// (rad/s, root mean square over the two level directions): the part
    /// of the bias that tilts the estimate. About the vertical the bias is
    /// unobservable in motion and only turns the pan's yaw.
    fn level_sigma(&self) -> f64 {
        let (w, x, y, z) = {
            let q = self.filter.quat_6d();
            (q.0, q.1, q.2, q.3)
        };
        let up = Vector3::new(2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y));
        let p = nalgebra::Matrix3::from_fn(|i, j| self.filter.state().bias_p.0[i][j]);
        let level = (p.trace() - up.dot(&(p * up))).max(0.0) / 2.0;
        // VQF keeps P in (0.01 °/s)²
        (level.sqrt() / 100.0).to_radians()
    }

    /// Once the motion bias estimate is certain enough, the long `τ_acc`.
    fn check_convergence(&mut self, p: &FusionParams) {
        if !self.converged && self.level_sigma() < p.bias_known_sigma {
            self.converged = true;
            self.filter.set_tau_acc(p.vqf_tau_acc);
        }
    }

    /// At most about 40 s at 100 Hz are kept.
    const HISTORY: usize = 4096;

    fn remember(&mut self, input: VqfInput) {
        if self.history.len() >= Self::HISTORY {
            self.history = Vec::new();
            self.overflowed = true;
        }
        if !self.overflowed {
            self.history.push(input);
        }
    }

    fn feed(&mut self, input: &VqfInput, bias: Vector3<f64>) {
        if let Some(w) = input.gyro {
            let w = w - bias;
            self.filter.update_gyr_with_ts([w.x, w.y, w.z], input.dt);
        }
        let filter = &self.filter;
        let gyro_frame = || {
            let q = filter.quat_3d();
            UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(q.0, q.1, q.2, q.3))
        };
        if let Some(a) = self.pending.take(input.accel, gyro_frame) {
            self.filter.update_acc([a.x * GRAVITY, a.y * GRAVITY, a.z * GRAVITY]);
        }
    }

    /// The bias is known now: what came before is fed again without it, so
    /// the filter starts as if it had been known from the start.
    fn replay(&mut self, dt: f64, bias: Vector3<f64>, p: &FusionParams) {
        let history = std::mem::take(&mut self.history);
        *self = VqfCore::new(history[0].dt.max(dt), p, true);
        for h in &history {
            self.feed(h, bias);
        }
    }
}

/// The default filter's state.
pub struct ClippedVqf {
    params: FusionParams,
    core: Option<VqfCore>,
    /// VQF's last orientation.
    orientation: UnitQuaternion<f64>,
    /// Without a gyro: the accelerometer's inclination.
    fallback: Inclination,
    frozen_until: f64,
}

impl std::fmt::Debug for ClippedVqf {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ClippedVqf").field("running", &self.core.is_some()).finish()
    }
}

impl ClippedVqf {
    /// A filter that has seen nothing yet.
    pub fn new(params: FusionParams) -> Self {
        Self {
            params,
            core: None,
            orientation: UnitQuaternion::identity(),
            fallback: Inclination::default(),
            frozen_until: f64::NEG_INFINITY,
        }
    }

    /// A remote without MotionPlus: the accelerometer alone; a gyro that
    /// comes back starts VQF afresh.
    fn without_gyro(&mut self, input: &FilterInput) {
        self.core = None;
        self.orientation = UnitQuaternion::identity();
        self.fallback.accel_only(input.dt, input.accel, &self.params);
    }
}

impl TiltFilter for ClippedVqf {
    fn update(&mut self, input: &FilterInput) {
        let Some(gyro) = input.gyro else { return self.without_gyro(input) };
        let (t, dt) = (input.t, input.dt);
        if input.accel.is_some_and(|a| self.params.clipped(&a)) {
            self.frozen_until = t + self.params.clip_recovery;
        }
        let step = VqfInput {
            dt,
            gyro: Some(gyro).filter(|_| dt > 0.0 && dt <= self.params.max_gap),
            accel: input.accel.filter(|_| t >= self.frozen_until),
        };
        let core = match self.core.as_mut() {
            Some(core) => core,
            None if dt > 0.0 => self.core.insert(VqfCore::new(dt, &self.params, input.bias_known)),
            None => return,
        };
        if !input.bias_known {
            core.remember(step);
        } else if !core.history.is_empty() {
            core.replay(dt, input.bias, &self.params);
        }
        core.feed(&step, input.bias);
        core.check_convergence(&self.params);
        let q = core.filter.quat_6d();
        let q = nalgebra::Quaternion::new(q.0, q.1, q.2, q.3);
        // VQF keeps its quaternion normalised: checked, not normalised again
        if (q.norm_squared() - 1.0).abs() < 1e-9 {
            self.orientation = UnitQuaternion::new_unchecked(q);
        }
    }

    fn orientation(&self) -> UnitQuaternion<f64> {
        if self.core.is_some() { self.orientation } else { self.fallback.q_inc }
    }

    fn bias_learnt(&mut self) {
        self.fallback.filtered = None;
        // without a history to feed again, VQF's own estimate (of the whole
        // bias) gives way to the one learnt at rest
        if let Some(core) = self.core.as_mut().filter(|c| c.history.is_empty()) {
            core.filter.set_bias_estimate([0.0; 3], Some(0.03f64.to_radians()));
            core.converged = true;
            core.filter.set_tau_acc(self.params.vqf_tau_acc);
        }
    }

    fn own_bias(&self) -> Option<Vector3<f64>> {
        self.core.as_ref().map(VqfCore::own_bias)
    }

    fn bias_converged(&self) -> bool {
        self.core.as_ref().is_some_and(|c| c.converged)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_accelerometer_is_averaged_in_the_gyro_s_frame() {
        let p = FusionParams { vqf_acc_period: 0.02, ..FusionParams::default() };
        let mut mean = AccelMean::new(0.01, &p);
        assert_eq!(mean.every, 2);
        // gravity fixed in the world while the remote turns 20° between samples
        let g = Vector3::z();
        let q1 = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.3);
        let q2 = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.3 + 20f64.to_radians());
        let (a1, a2) = (q1.inverse_transform_vector(&g), q2.inverse_transform_vector(&g));
        assert_eq!(mean.take(Some(a1), || q1), None);
        let m = mean.take(Some(a2), || q2).unwrap();
        assert!((q2 * m - g).norm() < 1e-12, "{m:?}");
        // the remote-frame mean would lag the turn by half of it
        assert!((q2 * ((a1 + a2) / 2.0)).angle(&g) > 9f64.to_radians());
    }

    #[test]
    fn samples_without_a_reading_are_left_out_of_the_mean() {
        let p = FusionParams { vqf_acc_period: 0.03, ..FusionParams::default() };
        let mut mean = AccelMean::new(0.01, &p);
        let q = UnitQuaternion::identity();
        let a = Vector3::new(0.1, 0.0, 1.0);
        assert_eq!(mean.take(None, || q), None);
        assert_eq!(mean.take(Some(a), || q), None);
        assert!((mean.take(None, || q).unwrap() - a).norm() < 1e-15);
        for _ in 0..2 {
            assert_eq!(mean.take(None, || q), None);
        }
        assert_eq!(mean.take(None, || q), None, "three samples, none with a reading");
        let every_sample = AccelMean::new(0.01, &FusionParams { vqf_acc_period: 0.0, ..FusionParams::default() });
        assert_eq!(every_sample.every, 1);
    }
}
