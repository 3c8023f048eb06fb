//! The chef's toss in a wok (Ko & Hu, "The physics of tossing fried rice",
//! J. R. Soc. Interface 17:20190622, 2020), driven straight into the
//! simulator (no remote, no fusion): per cycle, how high the rice's centre
//! of mass rises over the wok and how long it stays up, what spills, what is
//! in the air.

use serde::Serialize;

use super::flight::{Toss, TossLog};
pub use crate::remote::wok::WokToss;
use crate::sim::{PanShape, PanSpec, Scene, Simulator};

/// Ko & Hu's wok (39 cm across, 13 cm deep) at `n²` cells and `dt`.
pub fn wok_scene(n: usize, dt: f64) -> Scene {
    let pan = PanSpec { shape: PanShape::Wok, ..PanSpec::default() };
    Scene { pan, heightfield_cells: n, field_layers: n + 2, dt, texture_sliding: false, ..Scene::default() }
}

/// What a toss did, per cycle and over the run.
#[derive(Debug, Clone, Serialize)]
pub struct TossFigures {
    /// Cells across.
    pub n: usize,
    /// The step (s).
    pub dt: f64,
    /// Per full cycle: how high the centre of mass rose over its height at
    /// rest (m, wok frame) and how long it stayed at least 2 cm up (s).
    pub cycles: Vec<(f64, f64)>,
    /// Median of the cycles' rises (m).
    pub rise_median: f64,
    /// Median of the cycles' times up (s).
    pub up_median: f64,
    /// The share of the rice spilled by the end.
    pub spilled: f64,
    /// The mean share of the rice in the air while tossing.
    pub airborne: f64,
    /// Median over the tosses that threw a tenth of the rice or more: the
    /// spread in height at the apex over that at launch.
    pub spread_growth: Option<f64>,
    /// Median over the same tosses: how far (m) the thrown group's rice
    /// that came down from the field lies from where its centroid's
    /// parabola meets the wok.
    pub landing_offset: Option<f64>,
}

/// How far up the rice counts as up in a cycle (m).
pub const UP: f64 = 0.02;

/// Runs `toss` in `scene` and measures it.
pub fn run_toss(scene: Scene, toss: &WokToss, seed: u64) -> anyhow::Result<TossFigures> {
    let (n, dt) = (scene.heightfield_cells, scene.dt);
    let mut sim = Simulator::new(scene, seed)?;
    let total = sim.totals().sum();
    let steps = (toss.length() / dt).round() as usize;
    let period = 1.0 / toss.hz;
    let (mut rest_z, mut rows) = (None, Vec::with_capacity(steps));
    let mut air = (0.0, 0usize);
    let mut log = TossLog::default();
    for k in 1..=steps {
        let t = k as f64 * dt;
        let pose = toss.pose(t);
        sim.step(&pose);
        log.observe(&sim);
        let Some(com) = sim.centre_of_mass() else { continue };
        let z = pose.rotation.inverse_transform_vector(&(com - pose.position)).z;
        if t <= toss.rest {
            rest_z = Some(z);
        } else if t < toss.rest + toss.seconds {
            rows.push((t, z));
            let tot = sim.totals();
            air = (air.0 + (tot.upper + tot.outer) / total, air.1 + 1);
        }
    }
    let rest_z = rest_z.unwrap_or(0.0);
    // full cycles once the fade-in's rice has come down, before the fade-out
    let mut cycles = Vec::new();
    let whole = (toss.seconds / period).floor() as usize;
    for c in 2..whole.saturating_sub(1) {
        let (a, b) = (toss.rest + c as f64 * period, toss.rest + (c + 1) as f64 * period);
        let inside = rows.iter().filter(|r| r.0 > a && r.0 <= b);
        let rise = inside.clone().map(|r| r.1 - rest_z).fold(f64::NEG_INFINITY, f64::max);
        let up = inside.filter(|r| r.1 - rest_z >= UP).count() as f64 * dt;
        if rise.is_finite() {
            cycles.push((rise, up));
        }
    }
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        if v.is_empty() { f64::NAN } else { v[v.len() / 2] }
    };
    let scored: Vec<_> = log.scored(total, 0.1).collect();
    let of = |f: &dyn Fn(&Toss) -> Option<f64>| {
        let v: Vec<f64> = scored.iter().filter_map(|t| f(t)).collect();
        (!v.is_empty()).then(|| median(v))
    };
    Ok(TossFigures {
        n,
        dt,
        rise_median: median(cycles.iter().map(|c| c.0).collect()),
        up_median: median(cycles.iter().map(|c| c.1).collect()),
        cycles,
        spilled: sim.totals().spilled / total,
        airborne: if air.1 > 0 { air.0 / air.1 as f64 } else { 0.0 },
        spread_growth: of(&|t| t.spread_growth()),
        landing_offset: of(&|t| t.landing_offset()),
    })
}

/// What spills of one motion against the step.
#[derive(Debug, Clone, Serialize)]
pub struct SpillAgainstStep {
    /// The motion: a bundled recording, or `wok toss` (driven straight in).
    pub motion: String,
    /// Cells across.
    pub n: usize,
    /// (step in Hz, share of the rice spilled by the end): the median over
    /// [`SPILL_SEEDS`] seeds.
    pub spilled: Vec<(f64, f64)>,
    /// Per step, the least and the most spilled over those seeds.
    pub range: Vec<(f64, f64)>,
}

/// Seeds each recording's spill is measured with against the step: whether
/// a throw's last grains clear the rim can turn on the emission's draws, so
/// one seed can land on either side (chef at 1/1920 s: 69 or 80–82 %).
pub const SPILL_SEEDS: u64 = 3;

impl SpillAgainstStep {
    /// Whether the share at 1/240 s is within max(1 point, 5 %) of the one at
    /// the finest step (issue 22's measure), when both were run.
    pub fn converged(&self) -> Option<bool> {
        let at = |hz: f64| self.spilled.iter().find(|s| s.0 == hz).map(|s| s.1);
        let (coarse, fine) = (at(240.0)?, self.spilled.iter().map(|s| s.1).next_back()?);
        Some((coarse - fine).abs() <= 0.01f64.max(0.05 * fine))
    }
}

/// How a toss mixes a tracer: the rice on the hand's half of the wok
/// (x < 0) marked at the end of the rest, its share's volume-weighted
/// variance read at the start of every cycle.
#[derive(Debug, Clone, Serialize)]
pub struct Mixing {
    /// Tosses per second (Hz).
    pub hz: f64,
    /// The rock's lag behind the slide (rad).
    pub lag: f64,
    /// Per cycle, the variance over its value at the start of the cycle.
    pub ratios: Vec<f64>,
    /// The geometric mean of the ratios over the full cycles after the
    /// fade-in: the variance's decay per toss (1: no mixing).
    pub per_toss: f64,
    /// The variance at the end of the tossing over that at its start.
    pub overall: f64,
    /// Tracer gained or lost over the run, over the tracer marked.
    pub tracer_error: f64,
}

/// Runs `toss` in `scene` with a tracer and measures its mixing.
pub fn run_mixing(scene: Scene, toss: &WokToss, seed: u64) -> anyhow::Result<Mixing> {
    let dt = scene.dt;
    let mut sim = Simulator::new(scene, seed)?;
    let period = 1.0 / toss.hz;
    let whole = (toss.seconds / period).floor() as usize;
    let step_of = |t: f64| (t / dt).round() as usize;
    let marks: Vec<usize> = (0..=whole).map(|c| step_of(toss.rest + c as f64 * period)).collect();
    let mut variances = Vec::with_capacity(marks.len());
    let mut marked = 0.0;
    for k in 1..=marks[whole] {
        sim.step(&toss.pose(k as f64 * dt));
        if k == marks[0] {
            sim.mark_tracer(|m| m.x < 0.0);
            marked = sim.tracer_total().unwrap_or(0.0);
        }
        if marks.contains(&k) {
            variances.push(sim.tracer_variance().unwrap_or(f64::NAN));
        }
    }
    let ratios: Vec<f64> = variances.windows(2).map(|w| w[1] / w[0]).collect();
    // the full cycles after the fade-in, before the fade-out
    let full = variances.get(1..variances.len().saturating_sub(1)).unwrap_or(&[]);
    let per_toss = match full {
        [first, .., last] => (last / first).powf(1.0 / (full.len() - 1) as f64),
        _ => f64::NAN,
    };
    let overall = variances.last().zip(variances.first()).map_or(f64::NAN, |(b, a)| b / a);
    let tracer_error = sim.tracer_total().map_or(f64::NAN, |t| (t - marked) / marked);
    Ok(Mixing { hz: toss.hz, lag: toss.lag, ratios, per_toss, overall, tracer_error })
}

/// The tosses' mixing at `n²` and `dt`: 2.5, 2.7 and 3.0 Hz (outer) against
/// lags of 0.5, 1.0 and 1.5 rad (inner), the chef's toss otherwise.
///
/// At 41² and 1/240 s the variance falls per toss by ×0.32, 0.42, 0.64
/// (2.5 Hz), ×0.21, 0.25, 0.42 (2.7 Hz) and ×0.12, 0.14, 0.27 (3.0 Hz) at
/// lags 0.5, 1.0, 1.5 rad. Faster tosses mix faster, as Ko & Hu find; but
/// the smallest lag mixes best here, where they find the chefs' lag (about
/// 1 rad) near the best. The group in the air carries one share (it is
/// mixed whole each time it is thrown), so the model's mixing follows what
/// each toss throws rather than how the rice turns over in flight.
pub fn mixing_table(n: usize, dt: f64, seed: u64) -> anyhow::Result<Vec<Mixing>> {
    let mut out = Vec::new();
    for (hz, lag) in mixing_settings() {
        let toss = WokToss { hz, lag, ..WokToss::default() };
        out.push(run_mixing(wok_scene(n, dt), &toss, seed)?);
    }
    Ok(out)
}

/// The mixing table's tosses: (tosses a second, lag in rad), row by row.
pub fn mixing_settings() -> impl Iterator<Item = (f64, f64)> {
    [2.5, 2.7, 3.0].into_iter().flat_map(|hz| [0.5, 1.0, 1.5].into_iter().map(move |lag| (hz, lag)))
}

#[cfg(test)]
mod tests {
    use super::SpillAgainstStep;

    #[test]
    fn the_spill_is_converged_within_a_point_or_five_percent_of_the_finest_step() {
        let at = |spilled: Vec<(f64, f64)>| {
            SpillAgainstStep { motion: "m".into(), n: 21, range: Vec::new(), spilled }.converged()
        };
        assert_eq!(at(vec![(240.0, 0.015), (1920.0, 0.02)]), Some(true));
        assert_eq!(at(vec![(240.0, 0.744), (480.0, 0.246), (1920.0, 0.085)]), Some(false));
        assert_eq!(at(vec![(240.0, 0.50), (1920.0, 0.52)]), Some(true));
        assert_eq!(at(vec![(240.0, 0.40), (1920.0, 0.52)]), Some(false));
        assert_eq!(at(vec![(480.0, 0.1), (1920.0, 0.1)]), None);
    }
}
