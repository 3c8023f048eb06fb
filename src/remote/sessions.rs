//! The fusion's scored play sessions of other shapes than the project's own
//! ([`super::scripts::FusionSession`]): a shake right after pick-up, fast
//! rolls that turn the up vector over about the handle with lost reports,
//! six faces with fast turns between them, a wok toss, stirring, tosses
//! separated by stillness (their acceleration starting at its peak, or
//! rising from zero as a hand's does), and ten minutes of all of these
//! mixed. Each is
//! drawn from a seed: the unit's gyro offset (up to ±5 °/s per axis off its
//! block), how long the remote lies on the table before it is picked up
//! (0.3–0.5 s from its first sample, or not at all: every third seed
//! starts in the hand, tilted about gently for 1.5–3 s before its moves),
//! the wrist's lever (the remote turns about a point
//! 6–12 cm behind it and 1–3 cm off its axes, so fast turns push the
//! accelerometer too), the hand's tremor whenever it holds the remote
//! (about 3 °/s), and the moves' rates, directions and phases.

use std::f64::consts::{PI, TAU};
use std::sync::Arc;
use std::time::Duration;

use nalgebra::{UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use wiimote::Transport;
use wiimote::emulator::motion::body_rate;
use wiimote::emulator::{Emulator, EmulatorConfig, MotionSample, MotionSource, Trajectory};

use super::moves::{Axis, Move};
use super::scripts::FusionSession;

/// A session the fusion is scored on: the emulated unit, the motion and its
/// truth, and the data reports the link loses.
pub trait ScoredSession: Send + Sync {
    /// Its name in the report (`kind/seed`).
    fn name(&self) -> String;
    /// Length (s).
    fn seconds(&self) -> f64;
    /// The emulated unit.
    fn emulator_config(&self) -> EmulatorConfig;
    /// The true orientation at `t` (remote → world).
    fn orientation_at(&self, t: f64) -> UnitQuaternion<f64>;
    /// The hand's true displacement at `t` from where it holds the pan at
    /// rest (world, m): the pan's translation should show this.
    fn displacement_at(&self, t: f64) -> Vector3<f64>;
    /// Whether the translation is scored at `t` (not while the remote is
    /// picked up or put down, nor the second after: the hand's own rest
    /// place changes there).
    fn translation_scored(&self, _t: f64) -> bool {
        true
    }
    /// The windows of time (s) in which the link loses every data report.
    fn lost(&self) -> &[(f64, f64)] {
        &[]
    }
    /// The motion source for the emulator.
    fn motion(&self) -> Box<dyn MotionSource>;
}

/// `motion` with its gyro rate read `lag` s early (the rate of
/// `orientation` then), its accelerometer at the report's time.
fn lagging(
    mut motion: impl MotionSource + 'static,
    orientation: impl Fn(f64) -> UnitQuaternion<f64> + Send + 'static,
    lag: f64,
) -> Box<dyn MotionSource> {
    Box::new(move |t: f64| {
        let m = motion.sample(t);
        MotionSample { angular_velocity: body_rate(&orientation, t - lag), ..m }
    })
}

impl ScoredSession for FusionSession {
    fn name(&self) -> String {
        format!("project/{}", self.seed)
    }
    fn seconds(&self) -> f64 {
        FusionSession::seconds(self)
    }
    fn emulator_config(&self) -> EmulatorConfig {
        FusionSession::emulator_config(self)
    }
    fn orientation_at(&self, t: f64) -> UnitQuaternion<f64> {
        FusionSession::orientation_at(self, t)
    }
    fn displacement_at(&self, t: f64) -> Vector3<f64> {
        self.position_at(t)
    }
    fn motion(&self) -> Box<dyn MotionSource> {
        let s = *self;
        lagging(FusionSession::motion(s), move |t| s.orientation_at(t), s.gyro_lag)
    }
}

/// What a play session is made of.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Picked up, then shaken at 6–8 Hz and 8–12 g within half a second
    /// (the accelerometer clips at 3.4 g), held, shaken again.
    PickupShake,
    /// Fast rolls about the handle (1000–1800 °/s, one to three turns),
    /// each with 20–30 ms of lost reports in it, held between.
    Rolls,
    /// Six faces, each reached in a fast turn (0.15–0.25 s).
    Faces,
    /// A wok toss at 2.4–3 Hz for 15 s.
    Wok,
    /// Stirring circles of 3–5 cm at 1.2–1.8 Hz for 15 s.
    Stir,
    /// Strong tosses (13 cm in 0.35 s) and eight 6 cm tosses, the hand
    /// still for about a second between them.
    Tosses,
    /// Ten minutes of all of these in a random order, with holds, rests on
    /// the table and a lost report now and then.
    Mixed,
    /// Tosses of [`Kind::Tosses`]'s heights and periods made as a hand
    /// makes them: the acceleration rises from zero instead of starting at
    /// its peak. (Last: a kind's number seeds its session.)
    SmoothTosses,
}

impl Kind {
    /// Every kind.
    pub const ALL: [Kind; 8] = [
        Self::PickupShake,
        Self::Rolls,
        Self::Faces,
        Self::Wok,
        Self::Stir,
        Self::Tosses,
        Self::SmoothTosses,
        Self::Mixed,
    ];

    /// The name in the report.
    pub fn name(self) -> &'static str {
        match self {
            Self::PickupShake => "pickup-shake",
            Self::Rolls => "rolls",
            Self::Faces => "fast-faces",
            Self::Wok => "wok",
            Self::Stir => "stir",
            Self::Tosses => "tosses",
            Self::Mixed => "mixed-10min",
            Self::SmoothTosses => "smooth-tosses",
        }
    }
}

/// One move over its time.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Segment {
    start: f64,
    len: f64,
    mv: Move,
}

/// A play session (see the module's account).
#[derive(Debug, Clone)]
pub struct PlaySession {
    /// What it is made of.
    pub kind: Kind,
    /// The seed everything random comes from.
    pub seed: u64,
    /// The unit's true gyro offset (rad/s, remote frame).
    pub gyro_bias: [f64; 3],
    segments: Arc<[Segment]>,
    /// The hand's home above the table (m).
    lift: f64,
    /// From the accelerometer to the point the remote turns about (m, remote frame).
    lever: Vector3<f64>,
    /// Phases of the tremor's three waves (rad).
    tremor: [f64; 3],
    lost: Vec<(f64, f64)>,
    drop_rate: f64,
    /// How long before the report its gyro rate is read (s).
    gyro_lag: f64,
}

/// The emulated remote's first samples come this long after its clock
/// starts (the driver's set-up, s): a rest on the table counts from then.
pub const SETUP: f64 = 0.1;

/// The tremor's amplitude about each axis (rad): 0.05°, about 3 °/s at 6–10 Hz.
const TREMOR: f64 = 0.05 * PI / 180.0;
/// The tremor's frequencies (Hz).
const TREMOR_HZ: [f64; 3] = [8.3, 9.7, 6.1];

/// Builds a session's moves one after another.
struct Plan {
    rng: ChaCha8Rng,
    segments: Vec<Segment>,
    lost: Vec<(f64, f64)>,
    t: f64,
}

impl Plan {
    fn push(&mut self, mv: Move, len: f64) {
        self.segments.push(Segment { start: self.t, len, mv });
        self.t += len;
    }

    fn hold(&mut self, len: f64) {
        let tilt = self.rng.random_range(0.0..25f64.to_radians());
        let phases = [0; 3].map(|_| self.rng.random_range(0.0..TAU));
        self.push(Move::Hold { tilt, yaw: 0.7 * tilt, phases }, len);
    }

    /// Held still (tremor only) for `len` s.
    fn still(&mut self, len: f64) {
        self.push(Move::Hold { tilt: 0.0, yaw: 0.0, phases: [0.0; 3] }, len);
    }

    fn shake(&mut self, len: f64) {
        let mv = Move::Shake {
            hz: self.rng.random_range(6.0..8.0),
            g: self.rng.random_range(8.0..12.0),
            dir: self.rng.random_range(0.0..TAU),
            tilt: self.rng.random_range(-30f64..30.0).to_radians(),
            wrist: self.rng.random_range(3f64..8.0).to_radians(),
        };
        self.push(mv, len);
    }

    /// A fast turn about `axis` with a 20–30 ms loss of reports in it when it is fast.
    fn spin(&mut self, axis: Axis, turns: f64) {
        let sign = if self.rng.random_bool(0.5) { 1.0 } else { -1.0 };
        let rate = sign * self.rng.random_range(1000f64..1800.0).to_radians();
        let spin_up = self.rng.random_range(0.08..0.15);
        let angle = sign * turns * TAU;
        let len = Move::spin_seconds(rate, angle, spin_up);
        let at = self.t + spin_up + self.rng.random_range(0.0..(len - 2.0 * spin_up).max(0.01));
        self.lost.push((at, at + self.rng.random_range(0.02..0.03)));
        self.push(Move::Spin { axis, rate, angle, spin_up }, len);
    }

    fn faces(&mut self) {
        let turn = self.rng.random_range(0.15..0.25);
        let yaw = [0; 6].map(|_| self.rng.random_range(-0.5..0.5));
        let share = self.rng.random_range(0.8..1.4);
        self.push(Move::Faces { turn, yaw }, 7.0 * share);
    }

    fn wok(&mut self, len: f64) {
        let hz = self.rng.random_range(2.4..3.0);
        let mv = Move::Wok {
            hz,
            slide: self.rng.random_range(0.015..0.035),
            rock: self.rng.random_range(6f64..12.0).to_radians(),
        };
        self.push(mv, (len * hz).round() / hz);
    }

    fn stir(&mut self, len: f64) {
        let hz = self.rng.random_range(1.2..1.8);
        let mv = Move::Stir {
            hz,
            radius: self.rng.random_range(0.03..0.05),
            tilt: self.rng.random_range(3f64..10.0).to_radians(),
        };
        self.push(mv, (len * hz).round() / hz);
    }

    fn toss(&mut self, height: f64, period: f64, smooth: bool) {
        let flick = self.rng.random_range(0f64..6.0).to_radians();
        self.push(Move::Toss { height, period, flick, smooth }, period);
    }

    fn rest_on_table(&mut self, len: f64) {
        self.push(Move::PutDown, 0.4);
        self.push(Move::Table, len);
        self.push(Move::PickUp, 0.3);
    }
}

impl PlaySession {
    /// The session of this kind and seed.
    pub fn new(kind: Kind, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ kind as u64);
        let max = 5f64.to_radians();
        let gyro_bias = [0; 3].map(|_| rng.random_range(-max..=max));
        let lift = rng.random_range(0.06..0.12);
        let lever =
            Vector3::new(rng.random_range(-0.03..0.03), rng.random_range(-0.12..-0.06), rng.random_range(-0.03..-0.01));
        let tremor = [0; 3].map(|_| rng.random_range(0.0..TAU));
        let gyro_lag = rng.random_range(super::scripts::GYRO_LAG.0..super::scripts::GYRO_LAG.1);
        let mut plan = Plan { rng, segments: Vec::new(), lost: Vec::new(), t: 0.0 };
        if seed % 3 != 0 {
            let rest = plan.rng.random_range(0.3..0.5);
            plan.push(Move::Table, SETUP + rest);
            plan.push(Move::PickUp, 0.3);
        } else {
            // in the hand from the first sample, moving gently: no rest
            let len = plan.rng.random_range(1.5..3.0);
            plan.hold(len);
        }
        Self::moves(kind, &mut plan);
        plan.push(Move::PutDown, 0.4);
        plan.push(Move::Table, 1.0);
        Self {
            kind,
            seed,
            gyro_bias,
            segments: plan.segments.into(),
            lift,
            lever,
            tremor,
            lost: plan.lost,
            drop_rate: if kind == Kind::Mixed { 0.002 } else { 0.0 },
            gyro_lag,
        }
    }

    /// The moves after the pick-up.
    fn moves(kind: Kind, p: &mut Plan) {
        match kind {
            Kind::PickupShake => {
                let wait = p.rng.random_range(0.3..0.5);
                p.still(wait);
                let len = p.rng.random_range(3.0..4.0);
                p.shake(len);
                p.hold(2.5);
                p.shake(2.0);
                p.hold(2.0);
            }
            Kind::Rolls => {
                p.still(0.5);
                for turns in [2.0, 1.0, 3.0, 2.0] {
                    p.spin(Axis::Y, turns);
                    let len = p.rng.random_range(0.8..1.5);
                    p.hold(len);
                }
            }
            Kind::Faces => {
                p.still(0.3);
                p.faces();
                p.hold(1.0);
            }
            Kind::Wok => {
                p.still(0.5);
                p.wok(15.0);
                p.still(1.0);
            }
            Kind::Stir => {
                p.still(0.5);
                p.stir(15.0);
                p.still(1.0);
            }
            Kind::Tosses | Kind::SmoothTosses => {
                let smooth = kind == Kind::SmoothTosses;
                p.still(1.0);
                for _ in 0..3 {
                    p.toss(0.13, 0.35, smooth);
                    p.still(1.2);
                }
                for _ in 0..8 {
                    p.toss(0.06, 0.25, smooth);
                    let len = p.rng.random_range(0.9..1.2);
                    p.still(len);
                }
            }
            Kind::Mixed => Self::mixed(p, 600.0),
        }
    }

    /// Moves drawn at random until `end` s.
    fn mixed(p: &mut Plan, end: f64) {
        p.still(0.4);
        while p.t < end - 12.0 {
            match p.rng.random_range(0..10) {
                0 | 1 => {
                    let len = p.rng.random_range(1.0..4.0);
                    p.hold(len);
                }
                2 => {
                    for _ in 0..p.rng.random_range(2..6) {
                        let h = p.rng.random_range(0.04..0.13);
                        let period = p.rng.random_range(0.25..0.35);
                        p.toss(h, period, false);
                        let len = p.rng.random_range(0.6..1.5);
                        p.still(len);
                    }
                }
                3 => {
                    let len = p.rng.random_range(1.0..3.0);
                    p.shake(len);
                }
                4 => {
                    let axis = if p.rng.random_bool(0.7) { Axis::Y } else { Axis::X };
                    let turns = f64::from(p.rng.random_range(1..4));
                    p.spin(axis, turns);
                }
                5 => {
                    let len = p.rng.random_range(3.0..8.0);
                    p.stir(len);
                }
                6 => {
                    let len = p.rng.random_range(3.0..8.0);
                    p.wok(len);
                }
                7 => p.faces(),
                8 => {
                    let len = p.rng.random_range(1.0..4.0);
                    p.rest_on_table(len);
                }
                _ => {
                    let len = p.rng.random_range(0.3..1.0);
                    p.still(len);
                }
            }
            p.still(0.2);
        }
    }

    /// Every scored play session: each kind with seeds 1–3 (seed 3 starts
    /// in the hand), ten minutes of mixed play with seed 1.
    pub fn all() -> Vec<PlaySession> {
        let mut out: Vec<_> = Kind::ALL
            .iter()
            .filter(|&&k| k != Kind::Mixed)
            .flat_map(|&k| (1..=3).map(move |seed| PlaySession::new(k, seed)))
            .collect();
        out.push(PlaySession::new(Kind::Mixed, 1));
        out
    }

    /// The segment at `t` and the time into it.
    fn at(&self, t: f64) -> (&Segment, f64) {
        let k = self.segments.partition_point(|s| s.start <= t).saturating_sub(1);
        let s = &self.segments[k];
        (s, (t - s.start).clamp(0.0, s.len))
    }

    /// The tremor's rotation at `t` weighted by `held`.
    fn tremor_at(&self, t: f64, held: f64) -> UnitQuaternion<f64> {
        let v = Vector3::from_fn(|i, _| (TAU * TREMOR_HZ[i] * t + self.tremor[i]).sin());
        UnitQuaternion::from_scaled_axis(v * (TREMOR * held))
    }

    /// The remote's position relative to the hand's home (world, m), and the home's height.
    fn position(&self, t: f64) -> (Vector3<f64>, f64) {
        let (s, u) = self.at(t);
        let home = s.mv.home(u, s.len, self.lift);
        let own = s.mv.position(u, s.len);
        // the wok's see-saw turns about the hand already
        let lever = if matches!(s.mv, Move::Wok { .. }) {
            Vector3::zeros()
        } else {
            self.lever - self.orientation_at(t) * self.lever
        };
        (own + lever, home)
    }
}

impl ScoredSession for PlaySession {
    fn name(&self) -> String {
        format!("{}/{}", self.kind.name(), self.seed)
    }

    fn seconds(&self) -> f64 {
        self.segments.last().map_or(0.0, |s| s.start + s.len)
    }

    fn emulator_config(&self) -> EmulatorConfig {
        let mut c = EmulatorConfig { seed: self.seed, gyro_bias: self.gyro_bias, ..EmulatorConfig::default() };
        c.faults.drop_rate = self.drop_rate;
        c
    }

    fn orientation_at(&self, t: f64) -> UnitQuaternion<f64> {
        let (s, u) = self.at(t);
        s.mv.orientation(u, s.len) * self.tremor_at(t, s.mv.held(u, s.len))
    }

    fn displacement_at(&self, t: f64) -> Vector3<f64> {
        self.position(t).0
    }

    fn translation_scored(&self, t: f64) -> bool {
        let k = self.segments.partition_point(|s| s.start <= t).saturating_sub(1);
        let mut recent = self.segments[..=k].iter().rev().take_while(|s| s.start + s.len > t - 1.0);
        !recent.any(|s| matches!(s.mv, Move::PickUp | Move::PutDown))
    }

    fn lost(&self) -> &[(f64, f64)] {
        &self.lost
    }

    fn motion(&self) -> Box<dyn MotionSource> {
        let (a, b, c) = (self.clone(), self.clone(), self.clone());
        let trajectory = Trajectory::new(
            move |t| a.orientation_at(t),
            move |t| {
                let (p, home) = b.position(t);
                p + Vector3::new(0.0, 0.0, home)
            },
        );
        lagging(trajectory, move |t| c.orientation_at(t), self.gyro_lag)
    }
}

/// A link that loses every data report in the session's windows (the
/// driver then sees the gap a lost Bluetooth packet makes).
pub struct Lossy<T> {
    inner: T,
    lost: Vec<(f64, f64)>,
}

impl<T: Transport> Lossy<T> {
    /// `inner` losing the data reports in `lost`.
    pub fn new(inner: T, lost: &[(f64, f64)]) -> Self {
        Self { inner, lost: lost.to_vec() }
    }
}

impl<T: Transport> Transport for Lossy<T> {
    fn read(&mut self, buf: &mut [u8], timeout: Duration) -> wiimote::Result<usize> {
        loop {
            let n = self.inner.read(buf, timeout)?;
            let now = self.inner.now();
            let data = n > 0 && (0x30..=0x3f).contains(&buf[0]);
            if !(data && self.lost.iter().any(|&(a, b)| (a..b).contains(&now))) {
                return Ok(n);
            }
        }
    }
    fn write(&mut self, report: &[u8]) -> wiimote::Result<()> {
        self.inner.write(report)
    }
    fn reopen(&mut self, wait: Duration) -> wiimote::Result<()> {
        self.inner.reopen(wait)
    }
    fn now(&self) -> f64 {
        self.inner.now()
    }
}

/// The emulated remote of a session, losing its reports.
pub fn emulated(session: &dyn ScoredSession) -> Lossy<Emulator> {
    let mut motion = session.motion();
    Lossy::new(Emulator::new(session.emulator_config(), move |t| motion.sample(t)), session.lost())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sessions_are_whole_and_continuous() {
        for s in PlaySession::all() {
            let n = (s.seconds() * 200.0) as usize;
            let mut last = s.orientation_at(0.0);
            let mut fastest = 0.0f64;
            for k in 1..n {
                let t = k as f64 / 200.0;
                let q = s.orientation_at(t);
                // no jump: at most 2000 °/s over the 5 ms
                assert!(q.angle_to(&last) < 10f64.to_radians(), "{} at {t}", s.name());
                fastest = fastest.max(body_rate(&|t| s.orientation_at(t), t).norm());
                last = q;
            }
            assert!(s.displacement_at(s.seconds()).norm() < 1e-6, "{} ends at home", s.name());
            if s.kind == Kind::Rolls {
                assert!(fastest.to_degrees() > 1000.0 && fastest.to_degrees() < 1850.0, "{fastest}");
                assert_eq!(s.lost().len(), 4);
            }
        }
    }

    #[test]
    fn every_third_seed_starts_in_the_hand() {
        let (table, hand) = (PlaySession::new(Kind::PickupShake, 1), PlaySession::new(Kind::PickupShake, 3));
        let rest = table.segments[0].len - SETUP;
        assert!(matches!(table.segments[0].mv, Move::Table) && (0.3..0.5).contains(&rest), "{rest}");
        assert!(matches!(hand.segments[0].mv, Move::Hold { tilt, .. } if tilt > 0.0));
        // the shake starts within half a second of the pick-up
        let shake = table.segments.iter().find(|s| matches!(s.mv, Move::Shake { .. })).map(|s| s.start);
        let picked = table.segments[1].start + table.segments[1].len;
        assert!(shake.is_some_and(|t| (0.3..0.5).contains(&(t - picked))), "{shake:?}");
    }

    #[test]
    fn the_mixed_session_lasts_ten_minutes_and_holds_every_move() {
        let s = PlaySession::new(Kind::Mixed, 1);
        assert!((590.0..615.0).contains(&s.seconds()), "{}", s.seconds());
        let has = |f: fn(&Move) -> bool| s.segments.iter().any(|x| f(&x.mv));
        assert!(has(|m| matches!(m, Move::Shake { .. })) && has(|m| matches!(m, Move::Spin { .. })));
        assert!(has(|m| matches!(m, Move::Wok { .. })) && has(|m| matches!(m, Move::Stir { .. })));
        assert!(has(|m| matches!(m, Move::Toss { .. })) && has(|m| matches!(m, Move::Table)));
    }
}
