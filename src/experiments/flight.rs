//! The rice in flight against a free-fall parabola.

use nalgebra::Vector3;
use serde::Serialize;

use super::harness::Replayed;
use crate::sim::Simulator;
use crate::sim::pan::GRAVITY;

/// The rice in flight against a free-fall parabola.
#[derive(Debug, Clone, Serialize)]
pub struct Ballistic {
    /// Recording.
    pub recording: String,
    /// Flights measured (all the rice off the pan's bottom, but for 1 %).
    pub flights: usize,
    /// RMSE of the centre of mass against the parabola through its release (m).
    pub rmse_m: f64,
    /// Largest height difference (m).
    pub max_m: f64,
    /// Time the model's centre of mass spends within 1 cm of its apex (s).
    pub model_near_apex_s: f64,
    /// The same for the parabola (s).
    pub parabola_near_apex_s: f64,
}

/// The flights in a run (all rice off the bottom but for 1 %) against free fall from
/// their release: position and velocity of the centre of mass at the first
/// two samples of the flight, then `p0 + v0 t − ½ g t²`.
pub fn flight(name: &str, r: &Replayed) -> Option<Ballistic> {
    let mut flights = Vec::new();
    let mut current: Vec<(f64, Vector3<f64>)> = Vec::new();
    // "all of it" up to crumbs that land and leave again while the pan's
    // acceleration flickers about −g
    let crumbs = 0.01 * r.rows.iter().map(|x| x.1).fold(0.0, f64::max);
    for &(t, inner, com) in &r.rows {
        if inner <= crumbs {
            current.push((t, com));
        } else if !current.is_empty() {
            flights.push(std::mem::take(&mut current));
        }
    }
    flights.retain(|f| f.len() >= 6);
    if flights.is_empty() {
        return None;
    }
    let (mut e2, mut n, mut max, mut model_top, mut free_top) = (0.0, 0usize, 0.0f64, 0.0, 0.0);
    for f in &flights {
        let (t0, p0) = f[0];
        let v0 = (f[1].1 - f[0].1) / (f[1].0 - f[0].0);
        let free = |t: f64| p0 + v0 * (t - t0) - Vector3::new(0.0, 0.0, 0.5 * GRAVITY * (t - t0).powi(2));
        let dt = f[1].0 - f[0].0;
        let model_apex = f.iter().map(|x| x.1.z).fold(f64::MIN, f64::max);
        let free_apex = f.iter().map(|x| free(x.0).z).fold(f64::MIN, f64::max);
        for &(t, c) in f {
            let d = (c - free(t)).norm();
            e2 += d * d;
            n += 1;
            max = max.max(d);
            if model_apex - c.z < 0.01 {
                model_top += dt;
            }
            if free_apex - free(t).z < 0.01 {
                free_top += dt;
            }
        }
    }
    Some(Ballistic {
        recording: name.into(),
        flights: flights.len(),
        rmse_m: (e2 / n as f64).sqrt(),
        max_m: max,
        model_near_apex_s: model_top / flights.len() as f64,
        parabola_near_apex_s: free_top / flights.len() as f64,
    })
}

/// A throw whose rice rises less than this (m) is the force flickering at
/// a throw, not a toss: it is not scored.
pub const MIN_TOSS_HEIGHT: f64 = 0.005;

/// One toss, from the throw to the next throw (or the end of the run).
#[derive(Debug, Clone, PartialEq)]
pub struct Toss {
    /// When it was thrown (s).
    pub launch_t: f64,
    /// Volume thrown (m³).
    pub thrown: f64,
    /// The rice's centroid and its world velocity at the throw.
    launch: (Vector3<f64>, Vector3<f64>),
    /// The centroid's height over the pan's bottom at the throw (m).
    launch_height: f64,
    /// Particles up to this id were in the air before the throw.
    after_id: u64,
    /// Vertical spread of the rice in the air at the throw (m).
    pub launch_spread: f64,
    /// The highest the rice's centroid reached while nearly all of it flew:
    /// time (s), height (m, world), vertical spread then (m).
    pub apex: Option<(f64, f64, f64)>,
    /// Where the centroid's parabola comes back down to its launch height
    /// over the pan's bottom, pan frame (m).
    pub meets_pan: Option<nalgebra::Vector2<f64>>,
    /// The rice that landed in the pan since the throw (less what landed and
    /// was thrown up again; it may hold particles of an earlier toss).
    pub landed: crate::sim::Landed,
    /// What came down from the field since the throw: the thrown group
    /// itself (what of it was thrown up again is not taken off).
    pub group_landed: crate::sim::Landed,
}

impl Toss {
    /// How high the rice's centroid rose over its launch point (m, world).
    pub fn rise(&self) -> f64 {
        self.apex.map_or(0.0, |(_, z, _)| z - self.launch.0.z)
    }

    /// Apex spread over launch spread.
    pub fn spread_growth(&self) -> Option<f64> {
        let (_, _, s) = self.apex?;
        (self.launch_spread > 0.0).then(|| s / self.launch_spread)
    }

    /// Distance (m) from the centroid of the thrown group's rice that came
    /// down from the field to where the group's parabola meets the pan, once
    /// at least half of it did (not the rice that landed as particles: in a
    /// wok most of a toss leaves over the lip after the throw and lands
    /// elsewhere, each particle where its own parabola comes down).
    pub fn landing_offset(&self) -> Option<f64> {
        let at = self.group_landed.centroid().filter(|_| self.group_landed.volume >= 0.5 * self.thrown)?;
        Some((at - self.meets_pan?).norm())
    }

    /// Follows the toss one step on.
    fn observe(&mut self, sim: &Simulator) {
        let pose = sim.pose();
        let s = sim.time() - self.launch_t;
        let (x0, v0) = self.launch;
        let parabola = x0 + v0 * s - Vector3::new(0.0, 0.0, 0.5 * GRAVITY * s * s);
        let in_pan = pose.rotation.inverse_transform_vector(&(parabola - pose.position));
        if self.meets_pan.is_none() && s > v0.z / GRAVITY && in_pan.z <= self.launch_height {
            self.meets_pan = Some(in_pan.xy());
        }
        // what landed, less what landed and was thrown up again
        let (landed, again) = (sim.last_step().landed, sim.last_step().rethrown);
        self.landed.volume += landed.volume - again.volume;
        self.landed.moment += landed.moment - again.moment;
        let group = sim.last_step().landed_from_field;
        self.group_landed.volume += group.volume;
        self.group_landed.moment += group.moment;
        let Some(air) = sim.air_rice(self.after_id).filter(|a| a.volume >= 0.9 * self.thrown) else { return };
        if self.apex.is_none_or(|(_, z, _)| air.centroid.z > z) {
            self.apex = Some((sim.time(), air.centroid.z, air.vertical_spread));
        }
    }
}

/// The tosses of a run, followed step by step ([`TossLog::observe`]).
#[derive(Debug, Clone, Default)]
pub struct TossLog {
    /// Every throw, scored or not.
    pub tosses: Vec<Toss>,
    throws: u64,
}

impl TossLog {
    /// Takes the simulator after a step: a throw starts a toss (measured
    /// from the rice in the air and the group's world velocity), and the
    /// current toss follows the rice.
    pub fn observe(&mut self, sim: &Simulator) {
        let throws = sim.conversions().inner_to_upper;
        if throws > self.throws {
            self.throws = throws;
            // particles made from the throw on belong to the toss
            let after_id = sim.toss_first_particle().saturating_sub(1);
            if let (Some(air), Some(up)) = (sim.air_rice(after_id), sim.upper()) {
                let pose = sim.pose();
                let v = pose.rotation * up.velocity + pose.velocity;
                let launch_height = pose.rotation.inverse_transform_vector(&(air.centroid - pose.position)).z;
                self.tosses.push(Toss {
                    launch_t: sim.time(),
                    thrown: sim.totals().upper,
                    launch: (air.centroid, v),
                    launch_height,
                    after_id,
                    launch_spread: air.vertical_spread,
                    apex: None,
                    meets_pan: None,
                    landed: Default::default(),
                    group_landed: Default::default(),
                });
            }
            return;
        }
        if let Some(t) = self.tosses.last_mut() {
            t.observe(sim);
        }
    }

    /// The tosses whose rice rose at least [`MIN_TOSS_HEIGHT`], with at
    /// least `fraction` of `total` rice thrown.
    pub fn scored(&self, total: f64, fraction: f64) -> impl Iterator<Item = &Toss> {
        self.tosses.iter().filter(move |t| t.rise() >= MIN_TOSS_HEIGHT && t.thrown >= fraction * total)
    }
}

/// The rice in flight of one recording: its tosses at 21² and 1/240 s
/// (how its spread grows, where it lands), and the particles made per
/// simulated second at each step.
#[derive(Debug, Clone, Serialize)]
pub struct FlightFigures {
    /// Recording.
    pub recording: String,
    /// The flights against free fall (time within 1 cm of the apex).
    pub ballistic: Option<Ballistic>,
    /// Tosses scored (the rice rose [`MIN_TOSS_HEIGHT`], a quarter of it or more thrown).
    pub tosses: usize,
    /// Vertical spread at the apex over at the throw: median and smallest.
    pub spread_growth: Option<(f64, f64)>,
    /// From the centroid of the thrown group's rice that came down from the
    /// field to where its parabola meets the pan (m): median and largest.
    pub landing_offset_m: Option<(f64, f64)>,
    /// Per step (s): particles made per simulated second.
    pub particles_per_s: Vec<(f64, f64)>,
}

/// Median and the worst (by `worse`) of `v`, if any.
pub(super) fn median_and(v: &[f64], worse: fn(f64, f64) -> f64) -> Option<(f64, f64)> {
    (!v.is_empty()).then(|| (crate::stats::median(v), v.iter().copied().reduce(worse).unwrap_or(f64::NAN)))
}
