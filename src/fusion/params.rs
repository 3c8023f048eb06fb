//! The fusion's settings: which filter runs ([`Filter`], the serde name a
//! scene file gives) and every threshold and time constant
//! ([`FusionParams`], a scene's `fusion` key). Each filter brings its own
//! defaults ([`FusionParams::for_filter`]): a scene naming `clipped_vqf`
//! gets the fusion that was the default before the gated filter, bit for
//! bit, and any key it gives overrides them.

use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// The filter to run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Filter {
    /// The default: [`Filter::ClippedVqf`] with the accelerometer weighted
    /// by how far it is from measuring gravity (`gravity.rs`), the gyro
    /// integrated to second order (`integrate.rs`), the bias also learnt
    /// from a short rest or the hand held still.
    #[default]
    GatedVqf,
    /// chahan's own: strapdown gyro + low-passed accelerometer inclination
    /// + clipping recovery + rest-learned bias.
    Chahan,
    /// The default before [`Filter::GatedVqf`], kept bit for bit with its
    /// own defaults (half-second rests, the spring translation): VQF's core
    /// (the `vqf-rs` port: inclination from a low-passed accelerometer in
    /// an almost-inertial frame, Kalman bias estimation in motion and at
    /// rest) fed the gyro minus the bias learnt at rest, with chahan's
    /// clipping handling: no accelerometer update from a clipped sample
    /// until `clip_recovery` after the last one.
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
            Self::GatedVqf => "gated_vqf",
            Self::Chahan => "chahan",
            Self::ClippedVqf => "clipped_vqf",
            Self::Vqf => "vqf",
            Self::Madgwick => "madgwick",
        }
    }
}

/// How the pan's translation is made from the accelerometer (`translation.rs`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TranslationModel {
    /// Integrated freely while the hand moves, brought to rest by
    /// zero-velocity updates where the remote is still.
    #[default]
    Zupt,
    /// Pulled back to rest by a critically damped spring all the time (the
    /// translation before [`TranslationModel::Zupt`]).
    Spring,
}

/// Fusion parameters (a scene's `fusion` key overrides them; the defaults
/// are its filter's, [`FusionParams::for_filter`]). The derive is serde's
/// `remote = "Self"`: its inherent `FusionParams::deserialize` reads the keys
/// over the default's only; outside this file read through the trait
/// (`serde_json::from_value::<FusionParams>`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(remote = "Self", deny_unknown_fields, default)]
pub struct FusionParams {
    /// Which filter.
    pub filter: Filter,
    /// How the translation is made.
    pub translation: TranslationModel,
    /// Time constant of the accelerometer low-pass during violent motion (s)
    /// (default: 9, the best on the BROAD trials; the sweep is in the README).
    pub accel_time_constant: f64,
    /// Time constant of the low-pass while the motion is gentle (s) (default: 2).
    pub calm_time_constant: f64,
    /// The mean |‖a‖ − 1 g| over the last second (g) at and above which the
    /// motion counts as violent; the time constant is interpolated below it. 0.1 g.
    pub violent_g: f64,
    /// Any axis beyond this (g) counts as clipped. 3.3 g: just inside the
    /// ADXL330's ±3.4 g.
    pub clip_g: f64,
    /// Seconds after the last clipped sample before the low-pass runs again
    /// (the rest of the motion that clipped is not gravity either) (default:
    /// 1.5, the best on the BROAD trials).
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
    /// Stillness must last this long before the bias is learnt (s). 0.25 s
    /// (`clipped_vqf`: 0.5 s): a remote lying on the table for a moment
    /// before it is picked up gives it (the gyro's mean over 25 samples is
    /// within 0.05 °/s of its offset).
    pub rest_time: f64,
    /// A hand holding the remote still: the gyro's spread under this
    /// (rad/s), the accelerometer's spread and trend as for a rest. While no
    /// bias is known, the gyro's mean over the longest such stillness is
    /// the filter's guess (`rest.rs`). 6 °/s (a hand's tremor is a few °/s
    /// about a mean of zero); 0: never (`clipped_vqf`).
    pub hand_rest_gyro: f64,
    /// A hand holding the remote still: the accelerometer's spread under
    /// this (g). 0.06 g: the tremor turns the remote about the wrist, some
    /// centimetres away.
    pub hand_rest_accel: f64,
    /// The longest hand-held stillness the guess is taken over (s). 1 s:
    /// the mean of a tremor of a few °/s at 6–10 Hz over it is within
    /// about 0.1 °/s of zero.
    pub hand_rest_time: f64,
    /// The shortest (s), and how long the hand must be still before a
    /// stretch starts. 0.2 s (over 0.1 s the accelerometer's trend is
    /// noise of about 3 °/s per axis).
    pub hand_guess_time: f64,
    /// How far a guess may be off (rad/s): the VQF-based filters' motion
    /// bias estimate starts from it with this uncertainty. 1 °/s.
    pub hand_guess_sigma: f64,
    /// [`Filter::GatedVqf`]: the rotation rate at which an accelerometer
    /// reading weighs half (rad/s; see `gravity.rs`). 1500 °/s.
    pub gravity_rate: f64,
    /// [`Filter::GatedVqf`]: the distance of `|a|` from 1 g at which a
    /// reading weighs half (g). 100 g: off (see `gravity.rs`).
    pub gravity_norm: f64,
    /// [`Filter::GatedVqf`]: the jerk at which a reading weighs half (g/s):
    /// a knock. 100 g/s.
    pub gravity_jerk: f64,
    /// [`Filter::GatedVqf`]: how long before the report the gyro's rate is
    /// read (s); the accelerometer is turned back by the rotation since, and
    /// the estimate forward to the report's time.
    pub gyro_lag: f64,
    /// [`Filter::GatedVqf`]: a gyro rate at or beyond this on any axis
    /// (rad/s) may be saturated. 1600 °/s: the fast range of real
    /// MotionPlus calibration blocks ends at 1645–2385 °/s per axis and
    /// direction.
    pub gyro_saturation: f64,
    /// [`Filter::GatedVqf`]: after a saturated rate, VQF runs with
    /// `saturation_tau_acc` for this long (s), so the accelerometer puts
    /// right what the gyro lost (x-io Fusion's recovery after the gyro
    /// exceeds 98 % of its range). 2 s.
    pub saturation_recovery: f64,
    /// [`Filter::GatedVqf`]: `τ_acc` while recovering (s). 1 s.
    pub saturation_tau_acc: f64,
    /// [`Filter::GatedVqf`]: the recovery's `τ_acc` holds only while the
    /// remote turns slower than this (rad/s). 160 °/s.
    pub saturation_calm: f64,
    /// [`Filter::GatedVqf`]: after the gyro saturated, VQF's accelerometer
    /// low-pass restarts once the remote has been calm (as for
    /// `saturation_calm`) for `restart_settle` (its own start-up: the mean
    /// of its next `τ_acc` s from the first, in its inertial frame), so
    /// the turn the gyro lost is put right at once. On by default.
    pub saturation_restart: bool,
    /// [`Filter::GatedVqf`]: … and after the accelerometer weighed nothing
    /// (clipping) for so long that the gyro alone may have drifted this far
    /// (rad): the time blind × the bias estimate's uncertainty across the
    /// vertical. 1°: a second blind with a hand's guess (1 °/s), half a
    /// minute with a bias learnt at rest.
    pub blind_drift: f64,
    /// [`Filter::GatedVqf`]: at a restart after clipping, what the low-pass
    /// held counts as this many readings of the mean it starts (readings
    /// at VQF's accelerometer rate, [`FusionParams::vqf_acc_period`]), so a
    /// single reading cannot swing the estimate (after a saturated gyro:
    /// none, the turn lost is put right at once). 12.
    pub restart_prior: f64,
    /// [`Filter::GatedVqf`]: how long the remote must be calm before the
    /// restart (s): a spin's braking reads about 1 g in a wrong direction. 0.1 s.
    pub restart_settle: f64,
    /// [`Filter::GatedVqf`] with a bias known: how far (rad/s) VQF's motion
    /// bias estimation takes the inclination correction's rate to be off
    /// the bias (its `bias_sigma_motion`). 0.2 °/s (VQF's own 0.1 °/s: a
    /// wok toss's rectified motion then reads as a bias).
    pub known_bias_sigma_motion: f64,
    /// Time constant of the bias refinement at later rests (s). 2 s.
    pub bias_time_constant: f64,
    /// Gyro gaps longer than this (s) are not integrated across. 0.25 s.
    pub max_gap: f64,
    /// [`TranslationModel::Spring`]: time constant of the pull back to rest (s). 0.4 s.
    pub translation_time_constant: f64,
    /// [`TranslationModel::Zupt`]: for the first `free_motion` s of a
    /// motion, the time constant (s) of the weak pull back to rest: a toss
    /// moves freely. 10 s.
    pub free_time_constant: f64,
    /// [`TranslationModel::Zupt`]: how long a motion counts as a toss (s);
    /// over as long again the time constant becomes `moving_time_constant`. 0.4 s.
    pub free_motion: f64,
    /// [`TranslationModel::Zupt`]: a motion in which the remote turns
    /// faster than this (rad/s) is no toss: a fast turn's tilt errors and
    /// the wrist's lever read as large accelerations. 200 °/s.
    pub free_rate: f64,
    /// [`TranslationModel::Zupt`]: the time constant (s) for motion that
    /// goes on without a stop (stirring, a wok toss): it bounds the drift a
    /// tilt error builds (`u·τ²`). 0.5 s.
    pub moving_time_constant: f64,
    /// [`TranslationModel::Zupt`]: the remote is still while `|a|` stays
    /// within this of 1 g (g). 0.05 g: a hand's tremor reads about 0.03 g.
    pub still_accel: f64,
    /// [`TranslationModel::Zupt`]: … and its rotation rate under this (rad/s). 15 °/s.
    pub still_rate: f64,
    /// [`TranslationModel::Zupt`]: … for this long (s). 0.03 s: the fourth
    /// calm sample at 100 Hz.
    pub still_time: f64,
    /// [`TranslationModel::Zupt`]: once still, the pan returns to its rest
    /// position by a critically damped third-order system of this time
    /// constant (s). 0.015 s: home within 0.1 s of the hand's stop, after
    /// the 30 ms the detector takes.
    pub home_time: f64,
    /// [`TranslationModel::Zupt`]: the return home is slowed so that its
    /// peak speed stays under this (m/s). 2 m/s, a quick hand's: the
    /// corrections up to 11 cm take `home_time`, one of 40 cm (a clipped
    /// shake's error) about 0.3 s.
    pub home_speed: f64,
    /// Without a MotionPlus: time constant of the accelerometer low-pass that
    /// is then the tilt (s). 0.1 s: the pan follows the hand, a shake's
    /// jitter is smoothed.
    pub accel_only_time_constant: f64,
    /// [`Filter::ClippedVqf`]: VQF's accelerometer low-pass time constant
    /// `τ_acc` (s) (default: 4.5, the best on the BROAD trials; VQF's own is 3).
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
            filter: Filter::GatedVqf,
            translation: TranslationModel::Zupt,
            accel_time_constant: 9.0,
            calm_time_constant: 2.0,
            violent_g: 0.1,
            clip_g: 3.3,
            clip_recovery: 1.5,
            rest_gyro: 1f64.to_radians(),
            rest_accel: 0.03,
            rest_turn: 3f64.to_radians(),
            rest_time: 0.25,
            hand_rest_gyro: 6f64.to_radians(),
            hand_rest_accel: 0.06,
            hand_rest_time: 1.0,
            hand_guess_time: 0.2,
            hand_guess_sigma: 1f64.to_radians(),
            gravity_rate: 1500f64.to_radians(),
            gravity_norm: 100.0,
            gravity_jerk: 100.0,
            gyro_lag: 0.004,
            gyro_saturation: 1600f64.to_radians(),
            saturation_recovery: 2.0,
            saturation_tau_acc: 1.0,
            saturation_calm: 160f64.to_radians(),
            saturation_restart: true,
            blind_drift: 2f64.to_radians(),
            restart_prior: 12.0,
            restart_settle: 0.1,
            known_bias_sigma_motion: 0.2f64.to_radians(),
            bias_time_constant: 2.0,
            max_gap: 0.25,
            translation_time_constant: 0.4,
            free_time_constant: 10.0,
            free_motion: 0.4,
            free_rate: 200f64.to_radians(),
            moving_time_constant: 0.4,
            still_accel: 0.05,
            still_rate: 15f64.to_radians(),
            still_time: 0.03,
            home_time: 0.015,
            home_speed: 2.0,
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
    /// The first of the translation's times and rates that is not a
    /// positive finite number (they are divided by): its key, value and
    /// the rule.
    pub fn out_of_range(&self) -> Option<(&'static str, f64, &'static str)> {
        let positive = [
            ("fusion.translation_time_constant", self.translation_time_constant),
            ("fusion.free_time_constant", self.free_time_constant),
            ("fusion.free_motion", self.free_motion),
            ("fusion.moving_time_constant", self.moving_time_constant),
            ("fusion.home_time", self.home_time),
            ("fusion.home_speed", self.home_speed),
        ];
        let at_least_zero = [("fusion.still_time", self.still_time)];
        let bad_positive = positive.into_iter().find(|(_, v)| !(v.is_finite() && *v > 0.0));
        let bad_zero = at_least_zero.into_iter().find(|(_, v)| !(v.is_finite() && *v >= 0.0));
        bad_positive.map(|(k, v)| (k, v, "> 0")).or(bad_zero.map(|(k, v)| (k, v, ">= 0")))
    }

    /// The defaults of `filter`: `clipped_vqf` those it had as the default
    /// (its translation the spring, half-second rests, no hand rests), the
    /// others the default's.
    pub fn for_filter(filter: Filter) -> Self {
        let now = Self { filter, ..Self::default() };
        match filter {
            Filter::ClippedVqf => {
                Self { translation: TranslationModel::Spring, rest_time: 0.5, hand_rest_gyro: 0.0, ..now }
            }
            _ => now,
        }
    }

    /// Any axis of `a` (g) at or beyond [`FusionParams::clip_g`].
    pub fn clipped(&self, a: &nalgebra::Vector3<f64>) -> bool {
        a.iter().any(|v| v.abs() >= self.clip_g)
    }
}

impl Serialize for FusionParams {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        FusionParams::serialize(self, serializer)
    }
}

/// The keys given over the defaults of the filter they name (or the default's).
impl<'de> Deserialize<'de> for FusionParams {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        let given = serde_json::Value::deserialize(deserializer)?;
        let Some(keys) = given.as_object() else { return FusionParams::deserialize(given).map_err(D::Error::custom) };
        let filter = match keys.get("filter") {
            Some(f) => Filter::deserialize(f).map_err(D::Error::custom)?,
            None => Filter::default(),
        };
        let mut merged = FusionParams::serialize(&Self::for_filter(filter), serde_json::value::Serializer)
            .map_err(D::Error::custom)?;
        if let Some(base) = merged.as_object_mut() {
            base.extend(keys.iter().map(|(k, v)| (k.clone(), v.clone())));
        }
        FusionParams::deserialize(merged).map_err(D::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_filter_brings_its_own_defaults_and_keys_override_them() {
        let legacy: FusionParams = serde_json::from_str(r#"{"filter": "clipped_vqf"}"#).unwrap();
        assert_eq!(legacy, FusionParams::for_filter(Filter::ClippedVqf));
        assert_eq!((legacy.translation, legacy.rest_time), (TranslationModel::Spring, 0.5));
        let given: FusionParams = serde_json::from_str(r#"{"filter": "clipped_vqf", "rest_time": 0.3}"#).unwrap();
        assert_eq!(given, FusionParams { rest_time: 0.3, ..legacy });
        let default: FusionParams = serde_json::from_str("{}").unwrap();
        assert_eq!(default, FusionParams::default());
        let round: FusionParams = serde_json::from_value(serde_json::to_value(&given).unwrap()).unwrap();
        assert_eq!(round, given);
    }

    #[test]
    fn unknown_keys_and_filters_are_refused() {
        let e = serde_json::from_str::<FusionParams>(r#"{"filtre": "vqf"}"#).unwrap_err().to_string();
        assert!(e.contains("unknown field `filtre`"), "{e}");
        let e = serde_json::from_str::<FusionParams>(r#"{"filter": "cheap"}"#).unwrap_err().to_string();
        assert!(e.contains("unknown variant `cheap`"), "{e}");
        assert!(serde_json::from_str::<FusionParams>("3").is_err());
    }
}
