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
    fn new(dt: f64, p: &FusionParams) -> Self {
        let params = vqf_rs::Params { tau_acc: p.vqf_tau_acc, ..Default::default() };
        Self {
            filter: Box::new(vqf_rs::VQF::new(dt, None, None, Some(params))),
            history: Vec::new(),
            overflowed: false,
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
        if let Some(a) = input.accel {
            self.filter.update_acc([a.x * GRAVITY, a.y * GRAVITY, a.z * GRAVITY]);
        }
    }

    /// The bias is known now: what came before is fed again without it, so
    /// the filter starts as if it had been known from the start.
    fn replay(&mut self, dt: f64, bias: Vector3<f64>, p: &FusionParams) {
        let history = std::mem::take(&mut self.history);
        *self = VqfCore::new(history[0].dt.max(dt), p);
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
            None if dt > 0.0 => self.core.insert(VqfCore::new(dt, &self.params)),
            None => return,
        };
        if !input.bias_known {
            core.remember(step);
        } else if !core.history.is_empty() {
            core.replay(dt, input.bias, &self.params);
        }
        core.feed(&step, input.bias);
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
    }
}
