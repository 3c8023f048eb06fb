//! Sensor fusion: the remote's samples → the pan's pose (orientation from
//! gyro + accelerometer, translation from the accelerometer with gravity
//! removed).
//!
//! **Gyro bias.** Learnt whenever the remote rests (rest detection from both
//! sensors; seeded by the calibration file): a MotionPlus reads several °/s
//! off its calibration block's zero, more than a filter's internal bias
//! estimate (clipped to ±2 °/s in VQF) can absorb.
//!
//! **Orientation, the default ([`Filter::ClippedVqf`]).** VQF's core (Laidig &
//! Seel 2023, the `vqf-rs` port: the accelerometer low-passed in an
//! almost-inertial frame, Kalman estimation of the remaining bias in motion
//! and at rest) fed the gyro minus the bias learnt at rest, with chahan's
//! clipping handling in front of it.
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
//! **chahan's own filter ([`Filter::Chahan`]).** The gyro integrated exactly
//! (strapdown, `q_gyr ← q_gyr·Exp(ω dt)`), the accelerometer rotated into the
//! gyro's frame and low-passed there with a time constant that lengthens with
//! the violence of the motion, `q = q_inc·q_gyr` with `q_inc` the rotation
//! taking the filtered vector to "up" (the structure of VQF without its bias
//! filter), the same clipping handling; cheaper, less accurate.
//!
//! **Translation.** World-frame linear acceleration `a = q·a_body·g − g`,
//! integrated twice with leaks toward rest (exact exponential decay with time
//! constant [`FusionParams::translation_time_constant`], stable at any step).

pub mod score;

use nalgebra::{UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use wiimote::Sample;

use crate::sim::pan::{GRAVITY, PanPose};

/// The filter to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Filter {
    /// chahan's own: strapdown gyro + low-passed accelerometer inclination
    /// + clipping recovery + rest-learned bias.
    Chahan,
    /// A complementary filter on the up direction alone (the gyro turns it,
    /// unclipped samples near 1 g pull it toward the measured gravity; the
    /// bias learnt at rest): cheaper, far less accurate under fast motion.
    Cheap,
    /// The default: VQF's core (the `vqf-rs` port: inclination from a
    /// low-passed accelerometer in an almost-inertial frame, Kalman bias
    /// estimation in motion and at rest) fed the gyro minus the bias learnt
    /// at rest, with chahan's clipping handling: no accelerometer update from
    /// a clipped sample until `clip_recovery` after the last one.
    ClippedVqf,
    /// Reference: VQF (Laidig & Seel 2023, the `vqf-rs` port), 6D, fed the
    /// gyro minus a zero-rate taken from the first 0.4 s. For comparison only.
    Vqf,
    /// Reference: Madgwick's filter (the `ahrs` crate, β = 0.1), fed the same.
    /// For comparison only.
    Madgwick,
}

/// A reference filter from a crate, and the zero-rate it is fed with.
struct Reference {
    filter: ReferenceFilter,
    zero_rate: Vector3<f64>,
    rest_samples: Vec<Vector3<f64>>,
    t0: Option<f64>,
}

/// VQF's state, for [`Filter::ClippedVqf`], and the input it took before
/// the bias was first learnt (fed again once it is).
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
}

impl std::fmt::Debug for VqfCore {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("VqfCore")
    }
}

enum ReferenceFilter {
    Vqf(Box<vqf_rs::VQF>),
    Madgwick(Box<ahrs::Madgwick<f64>>),
}

impl Reference {
    fn new(filter: Filter, dt: f64) -> Option<Self> {
        let filter = match filter {
            Filter::Vqf => ReferenceFilter::Vqf(Box::new(vqf_rs::VQF::new(dt, None, None, None))),
            Filter::Madgwick => ReferenceFilter::Madgwick(Box::new(ahrs::Madgwick::new(dt, 0.1))),
            Filter::Chahan | Filter::Cheap | Filter::ClippedVqf => return None,
        };
        Some(Self { filter, zero_rate: Vector3::zeros(), rest_samples: Vec::new(), t0: None })
    }

    /// Feeds one sample; returns the orientation (remote → world).
    fn update(&mut self, t: f64, dt: f64, accel: Vector3<f64>, gyro: Vector3<f64>) -> Option<UnitQuaternion<f64>> {
        let t0 = *self.t0.get_or_insert(t);
        if t - t0 < 0.4 {
            self.rest_samples.push(gyro);
            self.zero_rate = self.rest_samples.iter().sum::<Vector3<f64>>() / self.rest_samples.len() as f64;
        }
        let w = gyro - self.zero_rate;
        match &mut self.filter {
            ReferenceFilter::Vqf(v) => {
                if dt > 0.0 {
                    v.update_gyr_with_ts([w.x, w.y, w.z], dt);
                }
                v.update_acc([accel.x * GRAVITY, accel.y * GRAVITY, accel.z * GRAVITY]);
                let q = v.quat_6d();
                UnitQuaternion::try_new(nalgebra::Quaternion::new(q.0, q.1, q.2, q.3), 1e-12)
            }
            ReferenceFilter::Madgwick(m) => {
                use ahrs::Ahrs as _;
                m.update_imu(&w, &accel).ok().copied()
            }
        }
    }
}

/// Fusion parameters (a scene's `fusion` key overrides them).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FusionParams {
    /// Which filter.
    pub filter: Filter,
    /// Time constant of the accelerometer low-pass during violent motion (s).
    /// 9 s: measured best on the BROAD trials (fixed time constant of 3 s:
    /// 1.48° mean, 6 s: 0.87°, 9 s: 0.82°, 12 s: 0.87°).
    pub accel_time_constant: f64,
    /// Time constant of the low-pass while the motion is gentle (s). 2 s
    /// (with it the mean falls from 0.82° to 0.78°; 1 s gives the same).
    pub calm_time_constant: f64,
    /// The mean |‖a‖ − 1 g| over the last second (g) at and above which the
    /// motion counts as violent; the time constant is interpolated below it. 0.1 g.
    pub violent_g: f64,
    /// Any axis beyond this (g) counts as clipped. 3.3 g: just inside the
    /// ADXL330's ±3.4 g.
    pub clip_g: f64,
    /// Seconds after the last clipped sample before the low-pass runs again
    /// (the rest of the motion that clipped is not gravity either). 1.5 s:
    /// measured best (0.2 s: 2.57° mean, 1 s: 0.87°, 1.5 s: 0.82°, 2.5 s: 0.84°).
    pub clip_recovery: f64,
    /// Rest: gyro within this of its 0.5 s mean (rad/s). 2 °/s.
    pub rest_gyro: f64,
    /// Rest: accelerometer within this of its 0.5 s mean (g). 0.05 g.
    pub rest_accel: f64,
    /// Rest: the gyro's mean within this of the bias learned so far (rad/s). 1 °/s.
    pub rest_gyro_offset: f64,
    /// Rest must last this long before the bias is learned (s). 1.5 s.
    pub rest_time: f64,
    /// Time constant of the bias learning at rest (s). 2 s.
    pub bias_time_constant: f64,
    /// Gyro gaps longer than this (s) are not integrated across. 0.25 s.
    pub max_gap: f64,
    /// Gain of the cheap filter (1/s). 0.1: mean 1.69°, worst 5.88° on the BROAD
    /// trials (0.05: 1.53°/6.32°, 0.2: 2.12°/6.68°, 0.4: 2.93°/11.6°); 0.1
    /// for the smaller worst case.
    pub cheap_gain: f64,
    /// Translation: time constant of the leaks back to rest (s). 0.4 s.
    pub translation_time_constant: f64,
    /// Without a MotionPlus: time constant of the accelerometer low-pass that
    /// is then the tilt (s). 0.1 s: the pan follows the hand, a shake's
    /// jitter is smoothed.
    pub accel_only_time_constant: f64,
    /// [`Filter::ClippedVqf`]: VQF's accelerometer low-pass time constant
    /// `τ_acc` (s). 4.5 s: measured best on the BROAD trials (VQF's default
    /// 3 s: 0.70° mean; 2 s: 0.84°; 4 s: 0.67°; 4.5 s: 0.66°; 6 s: 0.67°).
    pub vqf_tau_acc: f64,
}

impl Filter {
    /// The name in scene files, traces and the report.
    pub fn name(self) -> &'static str {
        match self {
            Self::Chahan => "chahan",
            Self::Cheap => "cheap",
            Self::ClippedVqf => "clipped_vqf",
            Self::Vqf => "vqf",
            Self::Madgwick => "madgwick",
        }
    }
}

impl Default for FusionParams {
    fn default() -> Self {
        Self {
            filter: Filter::ClippedVqf,
            accel_time_constant: 9.0,
            calm_time_constant: 2.0,
            violent_g: 0.1,
            clip_g: 3.3,
            clip_recovery: 1.5,
            rest_gyro: 2f64.to_radians(),
            rest_accel: 0.05,
            rest_gyro_offset: 1f64.to_radians(),
            rest_time: 1.5,
            bias_time_constant: 2.0,
            max_gap: 0.25,
            cheap_gain: 0.1,
            translation_time_constant: 0.4,
            accel_only_time_constant: 0.1,
            vqf_tau_acc: 4.5,
        }
    }
}

/// The fused pose at one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FusedPose {
    /// Sample time (s).
    pub t: f64,
    /// World up in the remote's frame (unit).
    pub up: Vector3<f64>,
    /// The pan's pose for the simulator.
    pub pose: PanPose,
}

impl FusedPose {
    /// Pitch (rad): rotation about the remote's x (computed on request:
    /// only the trace needs it).
    pub fn pitch(&self) -> f64 {
        pitch_roll_of(self.up).0
    }

    /// Roll (rad): rotation about y, after pitch.
    pub fn roll(&self) -> f64 {
        pitch_roll_of(self.up).1
    }
}

/// Pitch and roll of an up vector given in the remote's frame, with
/// `R = R_x(pitch)·R_y(roll)` taking the remote frame to the world:
/// `up = (−sin roll·cos pitch, sin pitch, cos roll·cos pitch)`.
pub fn pitch_roll_of(up: Vector3<f64>) -> (f64, f64) {
    (up.y.clamp(-1.0, 1.0).asin(), (-up.x).atan2(up.z))
}

/// `u` turned by the rotation `−θ` (a body-frame vector under the body's
/// rotation `θ = ω·dt`): the exponential's series to third order,
/// `u − θ×u + ½ θ×(θ×u) − ⅙ θ×(θ×(θ×u))`, off by `|θ|⁴/24` — at 1000 °/s and
/// 100 Hz about 1e-5 rad a step, where the first-order step is off by 3e-3.
fn turn(u: Vector3<f64>, theta: Vector3<f64>) -> Vector3<f64> {
    let c1 = theta.cross(&u);
    let c2 = theta.cross(&c1);
    let c3 = theta.cross(&c2);
    u - c1 + c2 * 0.5 - c3 * (1.0 / 6.0)
}

/// First-order low-pass coefficient for a step: `1 − e^{−dt/τ}` (exact,
/// stable for any step). A cache keyed by (dt, τ) was measured slower than
/// the exponential itself.
fn alpha(dt: f64, tau: f64) -> f64 {
    if tau <= 0.0 { 1.0 } else { 1.0 - (-dt / tau).exp() }
}

/// `R_x(pitch)·R_y(roll)` for the up vector `up = R⁻¹ ẑ` (unit), without
/// trigonometry. With `up = (−sin r·cos p, sin p, cos r·cos p)` the half
/// angles are the directions of `(1 + cos p, sin p)` and
/// `(cos p + up.z, −up.x) = cos p·(1 + cos r, sin r)`, so the quaternion
/// `(c_p c_r, s_p c_r, c_p s_r, s_p s_r)` (half angles) is their products
/// under one normalisation: two square roots in a row, not five.
fn pitch_roll_rotation(up: Vector3<f64>) -> UnitQuaternion<f64> {
    let sp = up.y.clamp(-1.0, 1.0);
    let cp = (1.0 - sp * sp).max(0.0).sqrt();
    let (pc, ps) = (1.0 + cp, sp);
    let (mut rc, mut rs) = (cp + up.z, -up.x);
    let roll_norm2 = rc * rc + rs * rs;
    if roll_norm2 < 1e-24 {
        // upside down (roll π), or pitch ±90° where roll is undefined (take 0)
        (rc, rs) = if cp > 1e-9 { (0.0, 1.0) } else { (1.0, 0.0) };
    }
    let inv = 1.0 / ((pc * pc + ps * ps) * (rc * rc + rs * rs)).sqrt();
    UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(pc * rc * inv, ps * rc * inv, pc * rs * inv, ps * rs * inv))
}

/// The decay factors of the fixed time constants for the current step,
/// recomputed only when the step changes (samples come at a steady rate).
#[derive(Debug, Clone, Copy)]
struct Factors {
    dt: f64,
    /// Rest detector's 0.5 s means.
    rest: f64,
    /// Translation leak (`e^{−dt/τ}`).
    keep: f64,
    /// The cheap filter's correction fraction (`1 − e^{−k·dt}`).
    cheap: f64,
}

impl Factors {
    fn for_step(dt: f64, p: &FusionParams) -> Self {
        Self {
            dt,
            rest: alpha(dt, 0.5),
            keep: 1.0 - alpha(dt, p.translation_time_constant),
            cheap: 1.0 - (-p.cheap_gain * dt).exp(),
        }
    }
}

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

/// The fusion filter.
#[derive(Debug)]
pub struct Fusion {
    params: FusionParams,
    q_gyr: UnitQuaternion<f64>,
    q_inc: UnitQuaternion<f64>,
    /// Low-passed accelerometer in the gyro frame (g).
    filtered: Option<Vector3<f64>>,
    bias: Vector3<f64>,
    bias_known: bool,
    rest: Rest,
    last_t: Option<f64>,
    last_gyro: Option<Vector3<f64>>,
    frozen_until: f64,
    violence: f64,
    velocity: Vector3<f64>,
    position: Vector3<f64>,
    acceleration: Vector3<f64>,
    last: Option<FusedPose>,
    rejected: u64,
    reference: Option<Reference>,
    clipped_vqf: Option<VqfCore>,
    factors: Factors,
}

impl std::fmt::Debug for Reference {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Reference")
    }
}

impl Fusion {
    /// A filter, with the gyro bias seeded from a calibration file if given.
    pub fn new(params: FusionParams, gyro_bias: Option<[f64; 3]>) -> Self {
        Self {
            params,
            q_gyr: UnitQuaternion::identity(),
            q_inc: UnitQuaternion::identity(),
            filtered: None,
            bias: gyro_bias.map_or_else(Vector3::zeros, Vector3::from),
            bias_known: gyro_bias.is_some(),
            rest: Rest::default(),
            last_t: None,
            last_gyro: None,
            frozen_until: f64::NEG_INFINITY,
            violence: 0.0,
            velocity: Vector3::zeros(),
            position: Vector3::zeros(),
            acceleration: Vector3::zeros(),
            last: None,
            rejected: 0,
            reference: None,
            clipped_vqf: None,
            factors: Factors { dt: f64::NAN, rest: 0.0, keep: 0.0, cheap: 0.0 },
        }
    }

    /// The gyro bias estimate (rad/s, remote frame).
    pub fn bias(&self) -> Vector3<f64> {
        self.bias
    }

    /// Samples rejected for not being finite.
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// The orientation, remote → world.
    pub fn orientation(&self) -> UnitQuaternion<f64> {
        match (self.params.filter, self.filtered) {
            // the cheap filter tracks no yaw: pitch and roll of its up
            (Filter::Cheap, Some(up)) => pitch_roll_rotation(up),
            // these keep the whole orientation in q_gyr (VQF while it runs:
            // without a gyro the inclination is q_inc)
            (Filter::Vqf | Filter::Madgwick, _) => self.q_gyr,
            (Filter::ClippedVqf, _) if self.clipped_vqf.is_some() => self.q_gyr,
            _ => self.q_inc * self.q_gyr,
        }
    }

    /// Sets the current position as the pan's rest position.
    pub fn reset_position(&mut self) {
        self.velocity = Vector3::zeros();
        self.position = Vector3::zeros();
    }

    /// Takes one sample. A sample with a non-finite value is rejected and the
    /// last good pose returned (`None` before the first good one).
    pub fn update(&mut self, s: &Sample) -> Option<FusedPose> {
        let finite = |v: &[f64; 3]| v.iter().all(|x| x.is_finite());
        let good = s.t.is_finite() && s.accel.as_ref().is_none_or(finite) && s.gyro.as_ref().is_none_or(finite);
        if !good || self.last_t.is_some_and(|t| s.t < t) {
            self.rejected += 1;
            return self.last;
        }
        let dt = self.last_t.map_or(0.0, |t| s.t - t);
        self.last_t = Some(s.t);
        let accel = s.accel.map(Vector3::from);
        let gyro = s.gyro.map(Vector3::from).or(if s.motion_plus { self.last_gyro } else { None });
        if let Some(g) = s.gyro {
            self.last_gyro = Some(Vector3::from(g));
        }
        self.learn_bias(s.t, dt, accel, gyro);
        match self.params.filter {
            Filter::Chahan | Filter::ClippedVqf if gyro.is_none() => self.update_accel_only(dt, accel),
            Filter::Chahan => self.update_chahan(s.t, dt, accel, gyro),
            Filter::Cheap => self.update_cheap(dt, accel, gyro),
            Filter::ClippedVqf => self.update_clipped_vqf(s.t, dt, accel, gyro),
            Filter::Vqf | Filter::Madgwick => self.update_reference(s.t, dt, accel, gyro),
        }
        // the orientation once, as a matrix: the translation rotates the
        // acceleration with it, and "up" is its third row
        let (up, rotation) = match (self.params.filter, self.filtered) {
            (Filter::Cheap, Some(up)) => (up, pitch_roll_rotation(up)),
            _ => {
                let r = self.orientation().to_rotation_matrix();
                let m = r.matrix();
                let up = Vector3::new(m[(2, 0)], m[(2, 1)], m[(2, 2)]);
                self.update_translation(dt, accel, &r);
                (up, pitch_roll_rotation(up))
            }
        };
        if self.params.filter == Filter::Cheap {
            self.update_translation(dt, accel, &rotation.to_rotation_matrix());
        }
        let pose = self.pose(s.t, up, rotation);
        self.last = Some(pose);
        Some(pose)
    }

    fn clipped(&self, a: &Vector3<f64>) -> bool {
        a.iter().any(|v| v.abs() >= self.params.clip_g)
    }

    /// Strapdown integration: each report's rate over the interval before
    /// it. A MotionPlus rate is the mean over its sample period, so this is
    /// exact for it (measured on the BROAD trials: the trapezoid of the two
    /// end rates is worse, 1.40° against 1.09° mean error).
    fn integrate(&mut self, dt: f64, gyro: Option<Vector3<f64>>) {
        if let Some(w) = gyro {
            if dt > 0.0 && dt <= self.params.max_gap {
                self.q_gyr *= UnitQuaternion::from_scaled_axis((w - self.bias) * dt);
            }
        }
    }

    /// The fixed-τ factors for this step.
    fn factors(&mut self, dt: f64) -> Factors {
        if self.factors.dt != dt {
            self.factors = Factors::for_step(dt, &self.params);
        }
        self.factors
    }

    /// Learns the gyro bias while the remote rests.
    fn learn_bias(&mut self, t: f64, dt: f64, accel: Option<Vector3<f64>>, gyro: Option<Vector3<f64>>) {
        let (Some(w), Some(a)) = (gyro, accel) else { return };
        let known = self.bias_known.then_some(self.bias);
        let k = self.factors(dt).rest;
        if self.rest.update(t, k, w, a, known, &self.params) {
            let k = if self.bias_known { alpha(dt, self.params.bias_time_constant) } else { 1.0 };
            self.bias += (self.rest.gyro_mean - self.bias) * k;
            if !self.bias_known {
                // what the unknown bias turned before now is undone: at rest
                // the accelerometer alone is the inclination
                self.filtered = None;
                self.bias_known = true;
            }
        }
    }

    fn update_chahan(&mut self, t: f64, dt: f64, accel: Option<Vector3<f64>>, gyro: Option<Vector3<f64>>) {
        let p = self.params.clone();
        self.integrate(dt, gyro);
        let Some(a) = accel else { return };
        if self.clipped(&a) {
            self.frozen_until = t + p.clip_recovery;
        }
        if t < self.frozen_until {
            return;
        }
        let a_i = self.q_gyr * a;
        // the time constant: short while the motion is gentle, long while violent
        self.violence += ((a.norm() - 1.0).abs() - self.violence) * alpha(dt, 1.0);
        let calm = p.calm_time_constant.min(p.accel_time_constant);
        let tau = calm + (p.accel_time_constant - calm) * (self.violence / p.violent_g).min(1.0);
        let f = match self.filtered {
            Some(f) if dt > 0.0 => f + (a_i - f) * alpha(dt, tau),
            _ => a_i,
        };
        self.filtered = Some(f);
        if let Some(q) = UnitQuaternion::rotation_between(&f, &Vector3::z()) {
            self.q_inc = q;
        }
    }

    /// The cheap filter: the world's up seen in the remote's frame, `u`,
    /// turned by the gyro (`u̇ = −ω × u`) and pulled toward the measured
    /// gravity direction by the fraction `1 − e^{−k·dt}` on unclipped samples
    /// within 0.1 g of 1 g (exact for the linear feedback, stable for any
    /// gain and step). Yaw is never tracked: the pan needs pitch and roll
    /// only, so three numbers are the whole state.
    fn update_cheap(&mut self, dt: f64, accel: Option<Vector3<f64>>, gyro: Option<Vector3<f64>>) {
        let fraction = self.factors(dt).cheap;
        let measured = accel.filter(|a| !self.clipped(a)).and_then(|a| {
            let n2 = a.norm_squared();
            // the first and gyro-less samples are normalised; later ones pull
            // as they are (|a| within 10 % of 1 g only scales the small gain)
            if self.filtered.is_none() || gyro.is_none() {
                Some(a * (1.0 / n2.sqrt()))
            } else {
                (0.81..1.21).contains(&n2).then_some(a)
            }
        });
        let mut u = match (self.filtered, measured) {
            (Some(u), _) => u,
            (None, Some(m)) => m,
            (None, None) => return,
        };
        match (gyro, dt > 0.0 && dt <= self.params.max_gap) {
            (Some(w), true) => u = turn(u, (w - self.bias) * dt),
            // without a gyro the measurement is the tilt
            (None, _) => u = measured.unwrap_or(u),
            _ => {}
        }
        if let (Some(m), Some(_)) = (measured, gyro) {
            u += (m - u) * fraction;
        }
        // back onto the unit sphere: the steps keep |u| within 1e-3 of 1, where
        // the first-order correction `u·(3 − |u|²)/2` is exact to 1e-6 and
        // needs no square root; anything farther is normalised exactly
        let n2 = u.norm_squared();
        self.filtered = Some(if (n2 - 1.0).abs() < 1e-2 {
            u * (1.5 - 0.5 * n2)
        } else if n2 > 1e-24 {
            u * (1.0 / n2.sqrt())
        } else {
            Vector3::z()
        });
    }

    /// A remote without MotionPlus: the tilt is the accelerometer's alone,
    /// low-passed with [`FusionParams::accel_only_time_constant`] (linear
    /// accelerations then tilt the pan: nothing can tell them from gravity),
    /// clipped samples skipped.
    fn update_accel_only(&mut self, dt: f64, accel: Option<Vector3<f64>>) {
        // a gyro that comes back starts its filters afresh from here
        self.clipped_vqf = None;
        self.q_gyr = UnitQuaternion::identity();
        let Some(a) = accel.filter(|a| !self.clipped(a)) else { return };
        let f = match self.filtered {
            Some(f) if dt > 0.0 => f + (a - f) * alpha(dt, self.params.accel_only_time_constant),
            _ => a,
        };
        self.filtered = Some(f);
        if let Some(q) = UnitQuaternion::rotation_between(&f, &Vector3::z()) {
            self.q_inc = q;
        }
    }

    fn update_clipped_vqf(&mut self, t: f64, dt: f64, accel: Option<Vector3<f64>>, gyro: Option<Vector3<f64>>) {
        if accel.is_some_and(|a| self.clipped(&a)) {
            self.frozen_until = t + self.params.clip_recovery;
        }
        let input = VqfInput {
            dt,
            gyro: gyro.filter(|_| dt > 0.0 && dt <= self.params.max_gap),
            accel: accel.filter(|_| t >= self.frozen_until),
        };
        let bias = self.bias;
        let core = match self.clipped_vqf.as_mut() {
            Some(core) => core,
            None if dt > 0.0 => self.clipped_vqf.insert(VqfCore::new(dt, &self.params)),
            None => return,
        };
        if !self.bias_known {
            core.remember(input);
        } else if !core.history.is_empty() {
            // the bias is known now: what came before is fed again without it,
            // so the filter starts as if it had been known from the start
            let history = std::mem::take(&mut core.history);
            *core = VqfCore::new(history[0].dt.max(dt), &self.params);
            for h in &history {
                core.feed(h, bias);
            }
        }
        core.feed(&input, bias);
        let q = core.filter.quat_6d();
        let q = nalgebra::Quaternion::new(q.0, q.1, q.2, q.3);
        // VQF keeps its quaternion normalised: checked, not normalised again
        if (q.norm_squared() - 1.0).abs() < 1e-9 {
            self.q_inc = UnitQuaternion::identity();
            self.q_gyr = UnitQuaternion::new_unchecked(q);
        }
    }

    /// The reference filters, on their own: their orientation is the output.
    fn update_reference(&mut self, t: f64, dt: f64, accel: Option<Vector3<f64>>, gyro: Option<Vector3<f64>>) {
        let (Some(a), Some(w)) = (accel, gyro) else { return };
        if self.reference.is_none() {
            if dt <= 0.0 {
                return; // the filters are built with the sample period
            }
            self.reference = Reference::new(self.params.filter, dt);
        }
        if let Some(q) = self.reference.as_mut().and_then(|r| r.update(t, dt, a, w)) {
            self.q_inc = UnitQuaternion::identity();
            self.q_gyr = q;
        }
    }

    fn update_translation(&mut self, dt: f64, accel: Option<Vector3<f64>>, r: &nalgebra::Rotation3<f64>) {
        let tau = self.params.translation_time_constant;
        let keep = self.factors(dt).keep;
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

    fn pose(&self, t: f64, up: Vector3<f64>, rotation: UnitQuaternion<f64>) -> FusedPose {
        FusedPose {
            t,
            up,
            pose: PanPose {
                rotation,
                position: self.position,
                velocity: self.velocity,
                acceleration: self.acceleration,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::pan::pitch_roll;

    fn sample(t: f64, accel: [f64; 3], gyro: Option<[f64; 3]>) -> Sample {
        Sample::from_values(t, accel, gyro)
    }

    #[test]
    fn pitch_and_roll_convention() {
        for (p, r) in [(0.3, 0.0), (0.0, -0.4), (0.5, 0.7), (-1.2, 2.5)] {
            let up = pitch_roll(p, r).inverse_transform_vector(&Vector3::z());
            let (p2, r2) = pitch_roll_of(up);
            assert!((p - p2).abs() < 1e-12 && (r - r2).abs() < 1e-12, "({p}, {r}) → ({p2}, {r2})");
        }
        // tilting the remote's +y end up (positive pitch) shows +y in "up"
        let up = pitch_roll(0.2, 0.0).inverse_transform_vector(&Vector3::z());
        assert!(up.y > 0.0);
    }

    #[test]
    fn the_rotation_from_up_matches_pitch_then_roll() {
        for (p, r) in [(0.3, 0.0), (0.0, -0.4), (0.5, 0.7), (-1.2, 2.5), (0.0, 3.1)] {
            let q = pitch_roll(p, r);
            let up = q.inverse_transform_vector(&Vector3::z());
            assert!(pitch_roll_rotation(up).angle_to(&q) < 1e-9, "({p}, {r})");
        }
    }

    #[test]
    fn a_still_remote_is_level_and_learns_its_bias() {
        let bias = [0.05, -0.03, 0.07];
        for filter in [Filter::ClippedVqf, Filter::Chahan, Filter::Cheap] {
            let mut f = Fusion::new(FusionParams { filter, ..FusionParams::default() }, None);
            let mut out = None;
            for k in 0..1000 {
                out = f.update(&sample(k as f64 * 0.01, [0.0, 0.0, 1.0], Some(bias)));
            }
            let out = out.unwrap();
            let err = out.up.angle(&Vector3::z()).to_degrees();
            assert!(err < 0.05, "{filter:?}: {err}°");
            assert!((f.bias() - Vector3::from(bias)).norm() < 1e-4, "{:?}", f.bias());
        }
        let mut f = Fusion::new(FusionParams::default(), None);
        for k in 0..400 {
            f.update(&sample(k as f64 * 0.01, [0.0, 0.0, 1.0], Some(bias)));
        }
        assert!((f.bias() - Vector3::from(bias)).norm() < 1e-6, "{:?}", f.bias());
    }

    #[test]
    fn input_that_is_not_finite_is_rejected_and_the_last_state_held() {
        let mut f = Fusion::new(FusionParams::default(), None);
        let good = f.update(&sample(0.0, [0.0, 0.5, 0.866], Some([0.0; 3]))).unwrap();
        for bad in [
            sample(0.01, [f64::NAN, 0.0, 1.0], Some([0.0; 3])),
            sample(0.01, [0.0, 0.0, 1.0], Some([f64::INFINITY, 0.0, 0.0])),
        ] {
            assert_eq!(f.update(&bad), Some(good));
        }
        assert_eq!(f.rejected(), 2);
        let next = f.update(&sample(0.02, [0.0, 0.5, 0.866], Some([0.0; 3]))).unwrap();
        assert!(next.up.iter().all(|v| v.is_finite()));
        assert!((next.pitch() - 30f64.to_radians()).abs() < 1e-3);
    }

    #[test]
    fn without_a_gyro_the_accelerometer_gives_the_tilt() {
        let mut f = Fusion::new(FusionParams::default(), None);
        let (s, c) = (20f64.to_radians().sin(), 20f64.to_radians().cos());
        let mut out = None;
        for k in 0..50 {
            out = f.update(&sample(k as f64 * 0.01, [-s, 0.0, c], None));
        }
        assert!((out.unwrap().roll() - 20f64.to_radians()).abs() < 0.01);
    }

    #[test]
    fn translation_stays_bounded_even_when_stiff() {
        for (tau, dt) in [(0.4, 0.01), (0.001, 1.0 / 30.0)] {
            let params = FusionParams { translation_time_constant: tau, ..FusionParams::default() };
            let mut f = Fusion::new(params, None);
            let mut out = None;
            // a constant 0.5 g sideways push for 5 s
            for k in 0..(5.0 / dt) as usize {
                out = f.update(&sample(k as f64 * dt, [0.5, 0.0, 1.0], Some([0.0; 3])));
            }
            let pose = out.unwrap().pose;
            let bound = 0.5 * GRAVITY * tau * tau * 1.01;
            assert!(pose.position.norm() <= bound + 1e-12, "tau {tau}: {:?}", pose.position);
            assert!(pose.velocity.iter().chain(pose.position.iter()).all(|v| v.is_finite()));
        }
    }
}
