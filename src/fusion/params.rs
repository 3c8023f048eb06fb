//! The fusion's settings: which filter runs ([`Filter`], the serde name a
//! scene file gives) and every threshold and time constant
//! ([`FusionParams`], a scene's `fusion` key).

use serde::{Deserialize, Serialize};

/// The filter to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Filter {
    /// chahan's own: strapdown gyro + low-passed accelerometer inclination
    /// + clipping recovery + rest-learned bias.
    Chahan,
    /// The default: VQF's core (the `vqf-rs` port: inclination from a
    /// low-passed accelerometer in an almost-inertial frame, Kalman bias
    /// estimation in motion and at rest) fed the gyro minus the bias learnt
    /// at rest, with chahan's clipping handling: no accelerometer update from
    /// a clipped sample until `clip_recovery` after the last one.
    ClippedVqf,
    /// Reference: VQF (Laidig & Seel 2023, the `vqf-rs` port), 6D, fed the
    /// gyro minus a zero-rate taken from the first
    /// [`REFERENCE_ZERO_RATE_S`] s. For comparison only.
    Vqf,
    /// Reference: Madgwick's filter (the `ahrs` crate, β =
    /// [`MADGWICK_BETA`]), fed the same. For comparison only.
    Madgwick,
}

/// The reference filters' zero-rate: the gyro's mean over this many
/// seconds from the first sample (s).
pub const REFERENCE_ZERO_RATE_S: f64 = 0.4;

/// The Madgwick reference's gain β (the `ahrs` crate's usual value).
pub const MADGWICK_BETA: f64 = 0.1;

impl Filter {
    /// The name in scene files, traces and the report.
    pub fn name(self) -> &'static str {
        match self {
            Self::Chahan => "chahan",
            Self::ClippedVqf => "clipped_vqf",
            Self::Vqf => "vqf",
            Self::Madgwick => "madgwick",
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
    /// Stillness: the gyro's spread over `rest_time` (root of the summed
    /// per-axis variances) under this (rad/s). 1 °/s: a remote lying on a
    /// table shows about 0.4 °/s, a hand holding it several.
    pub rest_gyro: f64,
    /// Stillness: the accelerometer's spread over `rest_time` under this (g).
    /// 0.03 g: a remote lying still shows 0.007 g in the emulator and
    /// 0.014–0.018 g on the BROAD trials' rests (one 10-bit count is 0.01 g).
    pub rest_accel: f64,
    /// Stillness: the accelerometer's trend over `rest_time` (the rate at
    /// which gravity turns in the remote's frame, rad/s) under this. 3 °/s:
    /// the BROAD rests' noise gives up to 1.6 °/s; a steady turn faster than
    /// this about a level axis is motion, a slower one is taken for bias
    /// (and corrected by VQF's own estimate in the default filter).
    pub rest_turn: f64,
    /// Stillness must last this long before the bias is learnt (s). 0.5 s.
    pub rest_time: f64,
    /// Time constant of the bias refinement at later rests (s). 2 s.
    pub bias_time_constant: f64,
    /// Gyro gaps longer than this (s) are not integrated across. 0.25 s.
    pub max_gap: f64,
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
    /// [`Filter::ClippedVqf`] until a bias is known: `τ_acc` (s), short so
    /// that the inclination follows the accelerometer while the gyro drifts
    /// with its unknown offset (VQF's own start-up averages over its first
    /// τ for the same reason). 1 s.
    pub vqf_unknown_tau_acc: f64,
    /// [`Filter::ClippedVqf`] until a bias is known: the initial uncertainty
    /// of VQF's motion bias estimate and its clipping bound (rad/s), wide
    /// enough for a MotionPlus several °/s off its block. 10 °/s.
    pub vqf_unknown_bias: f64,
    /// VQF's motion bias estimate counts as known once its uncertainty
    /// across the vertical (the part that tilts the estimate) is under this
    /// (rad/s). 0.3 °/s.
    pub bias_known_sigma: f64,
    /// [`Filter::ClippedVqf`]: VQF's own rest detection and rest bias
    /// update as well as chahan's ([`FusionParams::rest_time`]). Off by
    /// default: both learn the same bias at the same rests (BROAD-12 with
    /// it: 0.66° mean, 1.53° worst; without: 0.65°, 1.47°, and 3 % fewer
    /// instructions per update).
    pub vqf_rest_bias: bool,
    /// [`Filter::ClippedVqf`]: VQF takes the mean accelerometer reading
    /// over this period (s; rounded to whole samples, at least one) and the
    /// gyro every sample. Its inclination correction low-passes the
    /// accelerometer over seconds (`τ_acc`), so 50 Hz loses nothing and
    /// halves the cost of its accelerometer update at the remote's 100 Hz.
    /// 0.02 s. BROAD-12 (mean / worst): every sample 0.65° / 1.47°, 0.02 s
    /// 0.66° / 1.48°, 0.05 s the same; averaged in the remote's frame
    /// instead, 0.02 s gives 0.81° / 2.62°.
    pub vqf_acc_period: f64,
    /// The pan's angular velocity (the simulator's tilt rate) is the
    /// rotation over the last this many seconds (at least one sample). 0.02 s:
    /// one `vqf_acc_period`, so an accelerometer correction is spread over
    /// it (over one 10 ms sample a jerk's correction read as 140 °/s and
    /// set off the transition plate in `throw-out`; spread, 70 °/s).
    pub tilt_rate_time: f64,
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
            rest_gyro: 1f64.to_radians(),
            rest_accel: 0.03,
            rest_turn: 3f64.to_radians(),
            rest_time: 0.5,
            bias_time_constant: 2.0,
            max_gap: 0.25,
            translation_time_constant: 0.4,
            accel_only_time_constant: 0.1,
            vqf_tau_acc: 4.5,
            vqf_unknown_tau_acc: 1.0,
            vqf_unknown_bias: 10f64.to_radians(),
            bias_known_sigma: 0.3f64.to_radians(),
            vqf_rest_bias: false,
            vqf_acc_period: 0.02,
            tilt_rate_time: 0.02,
        }
    }
}

impl FusionParams {
    /// Any axis of `a` (g) at or beyond [`FusionParams::clip_g`].
    pub fn clipped(&self, a: &nalgebra::Vector3<f64>) -> bool {
        a.iter().any(|v| v.abs() >= self.clip_g)
    }
}
