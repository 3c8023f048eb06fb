//! The hand's moves the fusion's scored play sessions are made of: each
//! starts and ends with the remote level at the hand's home, so they chain
//! in any order. A move gives the remote's orientation and the hand's
//! displacement from its home over its own time `u` (s) of its length `d`.

use std::f64::consts::{PI, TAU};

use nalgebra::{UnitQuaternion, Vector3};

use super::scripts::{ramp, toss_height};
use crate::sim::pan::{GRAVITY, pitch_roll};

/// An axis of the remote's own frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    /// Across the remote (pitch: the up vector turns over end on end).
    X,
    /// The handle's axis (roll: the up vector turns over about it).
    Y,
    /// Out of the remote's face (yaw while level).
    Z,
}

impl Axis {
    fn unit(self) -> nalgebra::Unit<Vector3<f64>> {
        match self {
            Self::X => Vector3::x_axis(),
            Self::Y => Vector3::y_axis(),
            Self::Z => Vector3::z_axis(),
        }
    }
}

/// The six faces up in turn, as (pitch, roll): +z, −z, +x, −x, +y, −y.
pub const FACES: [(f64, f64); 6] =
    [(0.0, 0.0), (PI, 0.0), (0.0, -PI / 2.0), (0.0, PI / 2.0), (PI / 2.0, 0.0), (-PI / 2.0, 0.0)];

/// One move of the hand.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Move {
    /// Lying on the table, untouched.
    Table,
    /// Lifted off the table to the hand's home, `lift` m up.
    PickUp,
    /// Put back down on the table.
    PutDown,
    /// Held, with slow tilts of up to `tilt` (rad) and wrist yaw of up to
    /// `yaw` (rad); `phases` of the pitch, roll and yaw waves.
    Hold {
        /// Largest tilt (rad).
        tilt: f64,
        /// Largest wrist yaw (rad).
        yaw: f64,
        /// Phases (rad).
        phases: [f64; 3],
    },
    /// Shaken sideways along the world direction `dir` (rad from +x) at
    /// `hz`, `g` (in g) at its peak, the pan held tilted by `tilt` (rad) and
    /// the wrist turning ±`wrist` (rad) at the shake's rate.
    Shake {
        /// Frequency (Hz).
        hz: f64,
        /// Peak acceleration (g).
        g: f64,
        /// Direction (rad).
        dir: f64,
        /// Tilt held (rad).
        tilt: f64,
        /// Wrist turn (rad).
        wrist: f64,
    },
    /// A fast turn of `angle` (rad) about a remote axis at up to `rate`
    /// (rad/s), reached and left over `spin_up` s.
    Spin {
        /// The axis.
        axis: Axis,
        /// Peak rate (rad/s, signed).
        rate: f64,
        /// Angle turned (rad, signed like `rate`).
        angle: f64,
        /// Seconds to reach the rate.
        spin_up: f64,
    },
    /// The six faces up in turn, each reached in `turn` s and held for the
    /// rest of its share, laid with the yaws `yaw` (rad), then level.
    Faces {
        /// Seconds of each turn.
        turn: f64,
        /// Yaw of each face (rad).
        yaw: [f64; 6],
    },
    /// A wok toss (after Ko & Hu 2020): a slide of `slide` m along the
    /// handle and a see-saw of `rock` (rad) about the hand 0.25 m behind
    /// the pan's centre, a quarter cycle behind it, at `hz`.
    Wok {
        /// Frequency (Hz).
        hz: f64,
        /// Slide amplitude (m).
        slide: f64,
        /// See-saw amplitude (rad).
        rock: f64,
    },
    /// Stirring circles of `radius` m in the horizontal plane at `hz`, the
    /// pan tipped `tilt` (rad) toward the way it moves.
    Stir {
        /// Frequency (Hz).
        hz: f64,
        /// Radius (m).
        radius: f64,
        /// Tilt (rad).
        tilt: f64,
    },
    /// A toss: the hand rises `height` m and comes back in `period` s, the
    /// wrist flicking the pan up by `flick` (rad) on the way.
    Toss {
        /// Height (m).
        height: f64,
        /// Up and down (s).
        period: f64,
        /// Wrist flick (rad).
        flick: f64,
        /// The hand's acceleration rises from zero (a smooth toss) rather
        /// than starting at its peak (a cosine's).
        smooth: bool,
    },
}

/// The lever from the see-saw's axis (the hand) to the pan's centre in a wok toss (m).
const WOK_LEVER: f64 = 0.25;

/// `∫₀^x` of the smooth step `3s² − 2s³` (clamped to [0, 1]): x³ − x⁴/2, then x − ½.
fn smooth_integral(x: f64) -> f64 {
    if x <= 0.0 {
        0.0
    } else if x >= 1.0 {
        x - 0.5
    } else {
        x * x * x - x * x * x * x / 2.0
    }
}

impl Move {
    /// A spin's length for its angle, rate and spin-up (s): `angle/rate + spin_up`.
    pub fn spin_seconds(rate: f64, angle: f64, spin_up: f64) -> f64 {
        (angle / rate).abs() + spin_up
    }

    /// How much the hand holds the remote (0 on the table, 1 in the hand):
    /// the weight of its tremor.
    pub fn held(&self, u: f64, d: f64) -> f64 {
        match self {
            Self::Table => 0.0,
            Self::PickUp => ramp(u, 0.0, d),
            Self::PutDown => 1.0 - ramp(u, 0.0, d),
            _ => 1.0,
        }
    }

    /// The hand's home height above the table (m) for a lift of `lift`.
    pub fn home(&self, u: f64, d: f64, lift: f64) -> f64 {
        lift * self.held(u, d)
    }

    /// The remote's orientation (remote → world) `u` s into a move of `d` s.
    pub fn orientation(&self, u: f64, d: f64) -> UnitQuaternion<f64> {
        match *self {
            Self::Table => UnitQuaternion::identity(),
            Self::PickUp | Self::PutDown => pitch_roll(6f64.to_radians() * (PI * ramp(u, 0.0, d)).sin(), 0.0),
            Self::Hold { tilt, yaw, phases: [a, b, c] } => {
                let edge = (d / 2.0).min(0.8);
                let fade = ramp(u, 0.0, edge) * (1.0 - ramp(u, d - edge, d));
                let w = TAU * u;
                let yaw = yaw * fade * (0.25 * w + c).sin();
                let tilt = pitch_roll(tilt * fade * (0.3 * w + a).sin(), 0.8 * tilt * fade * (0.2 * w + b).sin());
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw) * tilt
            }
            Self::Shake { hz, tilt, wrist, .. } => {
                let held = ramp(u, 0.0, 0.3) * (1.0 - ramp(u, d - 0.3, d));
                let env = shake_envelope(u, d);
                let w = TAU * hz * u;
                pitch_roll(tilt * held + wrist * env * (w + 1.0).sin(), 0.5 * wrist * env * w.cos())
            }
            Self::Spin { axis, rate, spin_up, .. } => {
                let r = spin_up.max(1e-6);
                let angle = rate * r * (smooth_integral(u / r) - smooth_integral((u - (d - r)) / r));
                UnitQuaternion::from_axis_angle(&axis.unit(), angle)
            }
            Self::Faces { turn, yaw } => faces(u, d, turn, &yaw),
            Self::Wok { hz, rock, .. } => pitch_roll(0.0, wok_rock(u, d, hz, rock)),
            Self::Stir { hz, tilt, .. } => {
                let env = ramp(u, 0.0, 1.0 / hz) * (1.0 - ramp(u, d - 1.0 / hz, d));
                let w = TAU * hz * u;
                pitch_roll(tilt * env * w.cos(), -tilt * env * w.sin())
            }
            Self::Toss { period, flick, .. } => {
                let x = (u / period).clamp(0.0, 1.0);
                pitch_roll(flick * (TAU * x).sin() * (PI * x).sin(), 0.0)
            }
        }
    }

    /// The hand's displacement from its home (world, m) `u` s into the move
    /// (the lever of the wrist is the session's).
    pub fn position(&self, u: f64, d: f64) -> Vector3<f64> {
        match *self {
            Self::Shake { hz, g, dir, .. } => {
                let w = TAU * hz;
                let amp = g * GRAVITY / (w * w) * shake_envelope(u, d);
                Vector3::new(dir.cos(), dir.sin(), 0.0) * (amp * (w * u).sin())
            }
            Self::Wok { hz, slide, rock } => {
                let w = TAU * hz;
                let slide = slide * wok_envelope(u, d, hz) * (w * u).sin();
                let rock = wok_rock(u, d, hz, rock);
                Vector3::new(slide + WOK_LEVER * (rock.cos() - 1.0), 0.0, -WOK_LEVER * rock.sin())
            }
            Self::Stir { hz, radius, .. } => {
                let env = ramp(u, 0.0, 1.0 / hz) * (1.0 - ramp(u, d - 1.0 / hz, d));
                let w = TAU * hz * u;
                Vector3::new(w.cos() - 1.0, w.sin(), 0.0) * (radius * env)
            }
            Self::Toss { height, period, smooth: false, .. } => {
                Vector3::new(0.0, 0.0, toss_height(u, 0.0, height, period))
            }
            Self::Toss { height, period, smooth: true, .. } => {
                Vector3::new(0.0, 0.0, smooth_toss_height(u, height, period))
            }
            _ => Vector3::zeros(),
        }
    }

    /// The hand moves the remote (for the translation's scoring: a toss, a
    /// shake, stirring, a wok toss, a spin; not holding or lying still).
    pub fn translates(&self) -> bool {
        !matches!(self, Self::Table | Self::Hold { .. } | Self::PickUp | Self::PutDown)
    }
}

/// A smooth toss: position, velocity and acceleration all start and end
/// at zero, as a hand's do (`64 h x³(1 − x)³`, `x = u/period`): +19.2 h/T²
/// m/s² at most on the way up, −24 h/T² at the top.
fn smooth_toss_height(u: f64, height: f64, period: f64) -> f64 {
    let x = (u / period).clamp(0.0, 1.0);
    64.0 * height * (x * (1.0 - x)).powi(3)
}

/// A shake's strength: on over 0.15 s, off over the last 0.15 s.
fn shake_envelope(u: f64, d: f64) -> f64 {
    ramp(u, 0.0, 0.15) - ramp(u, d - 0.15, d)
}

/// A wok toss's strength: on over one cycle, off over the last one.
fn wok_envelope(u: f64, d: f64, hz: f64) -> f64 {
    ramp(u, 0.0, 1.0 / hz) - ramp(u, d - 1.0 / hz, d)
}

/// The wok toss's see-saw angle (rad), a quarter cycle behind the slide.
fn wok_rock(u: f64, d: f64, hz: f64, rock: f64) -> f64 {
    rock * wok_envelope(u, d, hz) * (TAU * hz * u - PI / 2.0).sin()
}

/// Resting on the six faces in turn for `d` s, each reached in `turn` s, then level again.
fn faces(u: f64, d: f64, turn: f64, yaw: &[f64; 6]) -> UnitQuaternion<f64> {
    let face = |k: usize| {
        let (p, r) = FACES[k];
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw[k]) * pitch_roll(p, r)
    };
    let period = d / 7.0;
    let k = ((u / period).floor() as usize).min(6);
    let local = u - k as f64 * period;
    let from = if k == 0 { UnitQuaternion::identity() } else { face(k - 1) };
    let to = if k == 6 { UnitQuaternion::identity() } else { face(k) };
    from.try_slerp(&to, ramp(local, 0.0, turn.min(period)), 1e-9).unwrap_or(to)
}

#[cfg(test)]
mod tests {
    use super::*;
    use wiimote::emulator::motion::body_rate;

    fn ends_level_at_home(m: Move, d: f64) {
        for u in [0.0, d] {
            assert!(m.orientation(u, d).angle() < 1e-9, "{m:?} at {u}: {:?}", m.orientation(u, d));
            assert!(m.position(u, d).norm() < 1e-9, "{m:?} at {u}");
        }
    }

    #[test]
    fn every_move_starts_and_ends_level_at_home() {
        let yaw = [0.1, -0.2, 0.3, 0.0, 0.4, -0.1];
        ends_level_at_home(Move::Hold { tilt: 0.4, yaw: 0.6, phases: [0.3, 1.0, 2.0] }, 3.0);
        ends_level_at_home(Move::Shake { hz: 7.0, g: 10.0, dir: 0.5, tilt: 0.3, wrist: 0.1 }, 3.0);
        let d = Move::spin_seconds(24.0, 4.0 * PI, 0.1);
        ends_level_at_home(Move::Spin { axis: Axis::Y, rate: 24.0, angle: 4.0 * PI, spin_up: 0.1 }, d);
        ends_level_at_home(Move::Faces { turn: 0.2, yaw }, 7.0);
        ends_level_at_home(Move::Wok { hz: 2.7, slide: 0.03, rock: 0.2 }, 10.0 / 2.7);
        ends_level_at_home(Move::Stir { hz: 1.5, radius: 0.04, tilt: 0.1 }, 6.0);
        for smooth in [false, true] {
            ends_level_at_home(Move::Toss { height: 0.13, period: 0.35, flick: 0.1, smooth }, 0.6);
        }
    }

    #[test]
    fn a_spin_turns_its_angle_at_its_rate() {
        let (rate, angle, spin_up) = (1400f64.to_radians(), 4.0 * PI, 0.1);
        let d = Move::spin_seconds(rate, angle, spin_up);
        let m = Move::Spin { axis: Axis::Y, rate, angle, spin_up };
        let w = body_rate(&|u| m.orientation(u, d), d / 2.0);
        assert!((w - Vector3::new(0.0, rate, 0.0)).norm() < 1e-6, "{w:?}");
        // the whole turn: the up vector has gone round twice
        let turned: f64 = (0..1000).map(|k| body_rate(&|u| m.orientation(u, d), (k as f64 + 0.5) * d / 1000.0).y).sum();
        assert!((turned * d / 1000.0 - angle).abs() < 1e-3, "{turned}");
    }

    #[test]
    fn a_shake_peaks_at_its_acceleration() {
        let m = Move::Shake { hz: 7.0, g: 10.0, dir: 0.0, tilt: 0.0, wrist: 0.0 };
        let h = 1e-4;
        let u = 1.0 + 0.25 / 7.0; // a peak of the sine
        let a = (m.position(u + h, 3.0) - 2.0 * m.position(u, 3.0) + m.position(u - h, 3.0)) / (h * h);
        assert!((a.norm() / GRAVITY - 10.0).abs() < 0.01, "{a:?}");
    }
}
