//! `chahan report`: how accurate each setting is and what it costs, in one
//! run on this machine, beside the thesis's published figures.
//!
//! For each bundled recording and each grid size of the thesis's table 4.1
//! and each step size, a headless replay measures the wall time of every
//! step (median, p99, per stage) and the error against a reference run of the
//! same recording (finest grid, smallest step). Then table 4.2 (the upper
//! rice as free particles against the probability field), the fusion's
//! accuracy and cost on the bundled BROAD trials, and how far the rice in
//! flight is from a free-fall parabola.

pub mod output;

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Result;
use nalgebra::{Vector2, Vector3};
use serde::Serialize;

use crate::fusion::score::{self, TrialScore, TruthRow};
use crate::fusion::{Filter, FusionParams};
use crate::recording::{self, Recording};
use crate::runtime::{Pipeline, Profile};
use crate::scripts::FusionSession;
use crate::sim::pan::{GRAVITY, PanPose};
use crate::sim::particles::{Particle, Particles};
use crate::sim::{Scene, Simulator};

/// The machine the figures come from.
#[derive(Debug, Clone, Serialize)]
pub struct Machine {
    /// CPU model.
    pub cpu: String,
    /// Logical cores.
    pub cores: usize,
}

impl Machine {
    /// This machine.
    pub fn here() -> Self {
        let cpu = std::fs::read_to_string("/proc/cpuinfo")
            .ok()
            .and_then(|t| {
                t.lines()
                    .find(|l| l.starts_with("model name"))
                    .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
            })
            .filter(|s| !s.is_empty())
            .unwrap_or_else(|| std::env::consts::ARCH.to_string());
        Self { cpu, cores: std::thread::available_parallelism().map_or(1, usize::from) }
    }
}

/// Median step time per stage (µs).
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct StageMedians {
    /// Fusion, per update.
    pub fusion: f64,
    /// The lattice model.
    pub inner: f64,
    /// The field's hypersurfaces.
    pub field: f64,
    /// The outer particles.
    pub particles: f64,
    /// The conversions.
    pub conversions: f64,
}

/// One grid/step setting replaying one recording.
#[derive(Debug, Clone, Serialize)]
pub struct GridRun {
    /// The recording.
    pub recording: String,
    /// Heightfield cells (n²).
    pub heightfield_cells: usize,
    /// Field cells ((n+2)³).
    pub field_cells: usize,
    /// Step (s).
    pub dt_s: f64,
    /// Median whole step (µs).
    pub step_median_us: f64,
    /// 99th percentile whole step (µs).
    pub step_p99_us: f64,
    /// Median whole step over the steps with rice in the air (µs; 0 if none).
    pub air_step_median_us: f64,
    /// Medians per stage (µs).
    pub stages: StageMedians,
    /// CPU seconds per simulated second.
    pub cpu_s_per_sim_s: f64,
    /// RMSE of the centre-of-mass trajectory against the reference (m).
    pub com_rmse_m: f64,
    /// L1 difference of the final heightfield against the reference, over the total volume.
    pub heightfield_l1: f64,
    /// Spilled volume difference against the reference (m³).
    pub spilled_diff_m3: f64,
    /// Largest |Σ volumes − total| / total over the run.
    pub mass_drift: f64,
    /// This run is the reference.
    pub reference: bool,
}

/// One filter setting on the BROAD trials.
#[derive(Debug, Clone, Serialize)]
pub struct FusionRun {
    /// Filter name.
    pub filter: String,
    /// Mean of the per-trial RMSE (degrees).
    pub mean_deg: f64,
    /// Worst trial RMSE (degrees).
    pub worst_deg: f64,
    /// Median cost of an update (ns).
    pub ns_per_update: f64,
    /// Trials scored.
    pub trials: usize,
}

/// One filter on whole scripted sessions, scored against their own truth.
#[derive(Debug, Clone, Serialize)]
pub struct ScriptFusionRun {
    /// Filter name.
    pub filter: String,
    /// The session (`session seed N`).
    pub script: String,
    /// Inclination RMSE over the whole session, nothing excluded (degrees).
    pub rmse_deg: f64,
    /// Largest inclination error (degrees).
    pub max_deg: f64,
}

/// The seeds of the scripted sessions the report and the tests score.
pub const SESSION_SEEDS: [u64; 5] = [1, 2, 3, 4, 5];

/// Runs a [`FusionSession`] through the emulated remote (noise, its gyro
/// offset, quantisation, clipping) and the driver into the fusion, and
/// scores the inclination against the session's own orientation at each
/// sample's time, from the first sample to the last. Returns the RMSE and
/// the largest error (degrees).
pub fn score_session(session: &FusionSession, params: &FusionParams) -> Result<(f64, f64)> {
    use wiimote::emulator::Emulator;
    let emu = Emulator::new(session.emulator_config(), session.motion());
    let mut w = wiimote::Wiimote::connect(emu, wiimote::Config::default())?;
    let mut fusion = crate::fusion::Fusion::new(params.clone(), None);
    let mut errors = Vec::new();
    while w.now() < session.seconds() {
        let Some(wiimote::Event::Sample(s)) = w.poll(std::time::Duration::from_millis(50))? else { continue };
        let Some(pose) = fusion.update(&s) else { continue };
        let truth = session.orientation_at(s.t).inverse_transform_vector(&Vector3::z());
        errors.push(score::angle_deg(pose.up, truth));
    }
    Ok(score::rmse_and_max(&errors))
}

/// Every filter on the scripted sessions of [`SESSION_SEEDS`], whole.
pub fn script_fusion_runs(filters: &[Filter]) -> Result<Vec<ScriptFusionRun>> {
    let mut out = Vec::new();
    for &filter in filters {
        for seed in SESSION_SEEDS {
            let (rmse_deg, max_deg) =
                score_session(&FusionSession::new(seed), &FusionParams { filter, ..FusionParams::default() })?;
            out.push(ScriptFusionRun {
                filter: filter.name().to_string(),
                script: format!("session seed {seed}"),
                rmse_deg,
                max_deg,
            });
        }
    }
    Ok(out)
}

/// Reads a BROAD truth file (`NAME.truth.jsonl`).
pub fn read_truth(path: &Path) -> Result<Vec<TruthRow>> {
    let text = std::fs::read_to_string(path).map_err(|e| anyhow::anyhow!("cannot read {}: {e}", path.display()))?;
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| serde_json::from_str(l).map_err(|e| anyhow::anyhow!("{}:{}: {e}", path.display(), i + 1)))
        .collect()
}

/// Decodes a recording, runs a filter over it (seeded with its header's
/// gyro bias) and scores it against `truth`.
pub fn score_recording(rec: &Recording, truth: &[TruthRow], params: &FusionParams) -> TrialScore {
    let (samples, _) = recording::decode_samples(rec);
    let bias = rec.header.user_calibration.as_ref().and_then(|u| u.gyro_bias);
    score::score(&samples, bias, truth, params)
}

/// A rigid-body engine measured the same way (see the peer crate).
#[derive(Debug, Clone, Serialize, serde::Deserialize)]
pub struct PeerRun {
    /// Engine.
    pub engine: String,
    /// Grains.
    pub grains: usize,
    /// Step (s).
    pub dt_s: f64,
    /// CPU seconds per simulated second.
    pub cpu_s_per_sim_s: f64,
    /// Grains that went through the pan's bottom.
    pub tunnelled: usize,
}

/// Reads the peer crate's output.
pub fn read_peer(path: &Path) -> Result<Vec<PeerRun>> {
    let text = std::fs::read_to_string(path).map_err(|e| anyhow::anyhow!("cannot read {}: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| anyhow::anyhow!("{} is not the peer's output: {e}", path.display()))
}

/// Table 4.2: the upper rice as free particles or as the probability field.
#[derive(Debug, Clone, Serialize)]
pub struct UpperCost {
    /// Servings (600 cm³ each).
    pub servings: u32,
    /// Particles of 0.6 cm³ it makes.
    pub particles: usize,
    /// Median time per step as free particles with pan contact tests (s).
    pub particles_s: f64,
    /// Median time per step as the probability field (s).
    pub field_s: f64,
    /// The thesis's figures (s): particles, field.
    pub thesis_s: (f64, f64),
}

/// The rice in flight against a free-fall parabola.
#[derive(Debug, Clone, Serialize)]
pub struct Ballistic {
    /// Recording.
    pub recording: String,
    /// Flights measured (all the rice off the pan's bottom).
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

/// Everything `report.json` holds.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// The machine.
    pub machine: Machine,
    /// `--quick`.
    pub quick: bool,
    /// Grid and step runs.
    pub grid_runs: Vec<GridRun>,
    /// Fusion settings on the bundled BROAD trials.
    pub fusion_runs: Vec<FusionRun>,
    /// Fusion settings on the scripted motions.
    pub script_fusion_runs: Vec<ScriptFusionRun>,
    /// Rigid-body peer (empty when the peer crate was not run).
    pub peer_runs: Vec<PeerRun>,
    /// Table 4.2.
    pub upper_cost: Vec<UpperCost>,
    /// Flight against the parabola.
    pub ballistic: Vec<Ballistic>,
    /// Slope of log(CoM error) over log(dt) per recording and grid (the convergence order).
    pub dt_slopes: Vec<DtSlope>,
}

/// The grids of table 4.1 (heightfield cells per side).
pub const GRIDS: [usize; 4] = [21, 27, 33, 39];
/// The steps.
pub const STEPS_HZ: [f64; 4] = [120.0, 240.0, 480.0, 960.0];
/// The thesis's FPS per grid (table 4.1: whole frames with rendering).
pub const THESIS_FPS: [(usize, f64); 4] = [(21, 297.0), (27, 173.0), (33, 108.0), (39, 71.0)];

/// What to run.
#[derive(Debug, Clone)]
pub struct Plan {
    /// Recordings (bundled).
    pub recordings: Vec<&'static str>,
    /// (grid, step Hz) settings.
    pub settings: Vec<(usize, f64)>,
    /// Filters.
    pub filters: Vec<Filter>,
    /// Steps timed for table 4.2.
    pub upper_steps: usize,
}

impl Plan {
    /// The full plan, or the reduced one for CI.
    pub fn new(quick: bool) -> Self {
        if quick {
            Self {
                recordings: vec!["tosses"],
                settings: vec![(21, 240.0), (39, 240.0)],
                filters: vec![Filter::ClippedVqf],
                upper_steps: 200,
            }
        } else {
            let settings = GRIDS.iter().flat_map(|&g| STEPS_HZ.iter().map(move |&h| (g, h))).collect();
            Self {
                recordings: vec!["tosses", "throw-out", "slide", "flip"],
                settings,
                filters: vec![Filter::ClippedVqf, Filter::Chahan, Filter::Vqf, Filter::Madgwick],
                upper_steps: 1000,
            }
        }
    }

    /// Work units, for the progress bar.
    pub fn units(&self) -> u64 {
        (self.recordings.len() * (self.settings.len() + 1) + self.filters.len() + 3) as u64
    }
}

/// The repository's root (where `recordings/` and `tests/data/` are).
pub fn root() -> PathBuf {
    let here = PathBuf::from(".");
    if here.join("recordings").is_dir() { here } else { PathBuf::from(env!("CARGO_MANIFEST_DIR")) }
}

/// One replay's measurements.
struct Replayed {
    com: Vec<Vector3<f64>>,
    heights: Vec<f64>,
    grid: (usize, f64),
    spilled: f64,
    drift: f64,
    profile: Profile,
    sim_seconds: f64,
    rows: Vec<(f64, f64, Vector3<f64>)>,
    air: Vec<bool>,
}

/// Replays `rec` with `n²` heightfield cells and `dt`, timed.
fn replay(rec: &Recording, n: usize, dt: f64) -> Result<Replayed> {
    let scene = Scene { heightfield_cells: n, field_layers: n + 2, dt, texture_sliding: false, ..Scene::default() };
    let total = scene.rice_volume;
    let fusion = scene.fusion.clone();
    let mut pipeline = Pipeline::new(Simulator::new(scene, rec.header.seed)?, fusion, None);
    pipeline.set_profiling();
    let (samples, _) = recording::decode_samples(rec);
    let every = ((1.0 / 120.0) / dt).round().max(1.0) as u64;
    let mut com = Vec::new();
    let mut rows = Vec::new();
    let mut drift: f64 = 0.0;
    let mut k = 0u64;
    let mut air = Vec::new();
    let mut on_step = |r: &crate::runtime::TraceRow| {
        k += 1;
        air.push(r.upper + r.outer > 0.0);
        let sum = r.inner + r.upper + r.outer + r.spilled;
        drift = drift.max((sum - total).abs() / total);
        if k % every == 0 {
            let c = Vector3::from(r.com);
            com.push(c);
            rows.push((r.t, r.inner, c));
        }
    };
    for s in &samples {
        pipeline.push(s, &mut on_step);
    }
    pipeline.finish(&mut on_step);
    let sim = pipeline.sim();
    Ok(Replayed {
        heights: sim.inner.heights.clone(),
        grid: (sim.inner.n, sim.inner.l),
        spilled: sim.totals().spilled,
        sim_seconds: sim.time(),
        profile: pipeline.take_profile().unwrap_or_default(),
        com,
        drift,
        rows,
        air,
    })
}

fn percentile(values: &[f64], q: f64) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// The heightfield's height at `p` (the cell holding it).
fn height_at(heights: &[f64], grid: (usize, f64), p: Vector2<f64>) -> f64 {
    let (n, l) = grid;
    let half = n as f64 * l / 2.0;
    let i = ((p.x + half) / l).floor();
    let j = ((p.y + half) / l).floor();
    if i < 0.0 || j < 0.0 || i >= n as f64 || j >= n as f64 {
        return 0.0;
    }
    heights[j as usize * n + i as usize]
}

/// L1 difference of two heightfields on the finer one's cells, over `total`.
fn heightfield_l1(a: &Replayed, reference: &Replayed, total: f64) -> f64 {
    let (n, l) = reference.grid;
    let half = (n as f64 - 1.0) / 2.0;
    let mut sum = 0.0;
    for j in 0..n {
        for i in 0..n {
            let p = Vector2::new((i as f64 - half) * l, (j as f64 - half) * l);
            sum += (height_at(&a.heights, a.grid, p) - reference.heights[j * n + i]).abs() * l * l;
        }
    }
    sum / total
}

fn rmse(a: &[Vector3<f64>], b: &[Vector3<f64>]) -> f64 {
    let n = a.len().min(b.len());
    if n == 0 {
        return 0.0;
    }
    ((0..n).map(|i| (a[i] - b[i]).norm_squared()).sum::<f64>() / n as f64).sqrt()
}

/// The grid runs of one recording, the reference (finest, smallest step) first.
pub fn grid_runs(name: &str, plan: &Plan, tick: &mut dyn FnMut()) -> Result<(Vec<GridRun>, Option<Ballistic>)> {
    let path = root().join("recordings").join(format!("{name}.jsonl"));
    let rec = recording::read(&path)?;
    let total = Scene::default().rice_volume;
    let reference = replay(&rec, 39, 1.0 / 960.0)?;
    tick();
    let mut out = Vec::new();
    let mut settings: Vec<(usize, f64, bool)> = plan.settings.iter().map(|&(g, h)| (g, h, false)).collect();
    if !settings.iter().any(|&(g, h, _)| g == 39 && h == 960.0) {
        settings.push((39, 960.0, true));
    }
    let mut ballistic = None;
    for (g, hz, extra) in settings {
        let is_reference = g == 39 && hz == 960.0;
        let own;
        let r = if is_reference {
            &reference
        } else {
            own = replay(&rec, g, 1.0 / hz)?;
            &own
        };
        if g == 21 && (hz - 240.0).abs() < 1e-9 {
            ballistic = flight(name, r);
        }
        let med = |f: &dyn Fn(&crate::sim::StageTimes) -> f64| {
            percentile(&r.profile.stages.iter().map(f).collect::<Vec<_>>(), 0.5) * 1e6
        };
        let step_total: f64 = r.profile.steps.iter().sum::<f64>() + r.profile.fusion.iter().sum::<f64>();
        out.push(GridRun {
            recording: name.to_string(),
            heightfield_cells: g * g,
            field_cells: (g + 2).pow(3),
            dt_s: 1.0 / hz,
            step_median_us: percentile(&r.profile.steps, 0.5) * 1e6,
            step_p99_us: percentile(&r.profile.steps, 0.99) * 1e6,
            air_step_median_us: percentile(
                &r.profile.steps.iter().zip(&r.air).filter(|(_, a)| **a).map(|(t, _)| *t).collect::<Vec<_>>(),
                0.5,
            ) * 1e6,
            stages: StageMedians {
                fusion: percentile(&r.profile.fusion, 0.5) * 1e6,
                inner: med(&|s| s.inner),
                field: med(&|s| s.field),
                particles: med(&|s| s.particles),
                conversions: med(&|s| s.conversions),
            },
            cpu_s_per_sim_s: step_total / r.sim_seconds.max(1e-9),
            com_rmse_m: rmse(&r.com, &reference.com),
            heightfield_l1: heightfield_l1(r, &reference, total),
            spilled_diff_m3: (r.spilled - reference.spilled).abs(),
            mass_drift: r.drift,
            reference: is_reference,
        });
        if !extra {
            tick();
        }
    }
    Ok((out, ballistic))
}

/// The flights in a run (all rice off the bottom) against free fall from
/// their release: position and velocity of the centre of mass at the first
/// two samples of the flight, then `p0 + v0 t − ½ g t²`.
fn flight(name: &str, r: &Replayed) -> Option<Ballistic> {
    let mut flights = Vec::new();
    let mut current: Vec<(f64, Vector3<f64>)> = Vec::new();
    for &(t, inner, com) in &r.rows {
        if inner == 0.0 {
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

/// The benchmarks' toss: up at 2 g for 0.1 s, braked at 3 g; from about
/// 0.2 s all the rice is in the air.
pub fn bench_toss(t: f64) -> PanPose {
    let (a, v) = if (0.0..0.1).contains(&t) {
        (2.0 * GRAVITY, 2.0 * GRAVITY * t)
    } else if (0.1..0.1667).contains(&t) {
        (-3.0 * GRAVITY, 2.0 * GRAVITY * 0.1 - 3.0 * GRAVITY * (t - 0.1))
    } else {
        (0.0, 0.0)
    };
    PanPose { acceleration: Vector3::new(0.0, 0.0, a), velocity: Vector3::new(0.0, 0.0, v), ..PanPose::default() }
}

/// Table 4.2: per step, the upper rice as `V/0.6 cm³` free particles with a
/// pan contact test each, against the probability field holding it.
pub fn upper_cost(servings: u32, steps: usize) -> Result<UpperCost> {
    let volume = 600e-6 * f64::from(servings);
    let scene = Scene { rice_volume: volume, texture_sliding: false, ..Scene::default() };
    let mut sim = Simulator::new(scene, 1)?;
    let dt = sim.scene().dt;
    for k in 0..(0.25 / dt) as usize {
        sim.step(&bench_toss(k as f64 * dt));
    }
    sim.set_profiling(true);
    let mut field = Vec::with_capacity(steps);
    for _ in 0..steps {
        let mut s = sim.clone();
        s.step(&bench_toss(0.25));
        field.push(s.stage_times().map_or(0.0, |t| t.field));
    }
    let count = (volume / 0.6e-6).round() as usize;
    let pan = sim.pan().clone();
    let list = (0..count)
        .map(|i| Particle {
            position: Vector3::new(
                0.12 * ((i as f64) * 0.618).sin(),
                0.12 * ((i as f64) * 0.377).cos(),
                0.05 + 0.0001 * i as f64,
            ),
            velocity: Vector3::new(0.0, 0.0, 1.0),
            volume: 0.6e-6,
            radius: 0.005,
        })
        .collect();
    let mut ps = Particles { list };
    let mut times = Vec::with_capacity(steps);
    let mut contacts = 0usize;
    for _ in 0..steps {
        let start = Instant::now();
        ps.step(dt, -10.0);
        for p in &mut ps.list {
            // the contact test the thesis counts: inside the pan's cylinder?
            if p.position.z < 0.0 && p.position.z > -pan.height && pan.contains(p.position.xy()) {
                p.position.z = 0.0;
                p.velocity.z = p.velocity.z.abs();
                contacts += 1;
            }
        }
        times.push(start.elapsed().as_secs_f64());
    }
    std::hint::black_box(contacts);
    let thesis = match servings {
        2 => (3.4e-4, 7.2e-4),
        _ => (7.3e-4, 7.2e-4),
    };
    Ok(UpperCost {
        servings,
        particles: count,
        particles_s: percentile(&times, 0.5),
        field_s: percentile(&field, 0.5),
        thesis_s: thesis,
    })
}

/// The fusion settings on the bundled BROAD trials.
pub fn fusion_runs(filters: &[Filter], tick: &mut dyn FnMut()) -> Result<Vec<FusionRun>> {
    let dir = root().join("tests/data/broad");
    let mut trials: Vec<PathBuf> = std::fs::read_dir(&dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.to_string_lossy().ends_with(".truth.jsonl"))
        .collect();
    trials.sort();
    let loaded: Vec<(Recording, Vec<TruthRow>)> = trials
        .iter()
        .map(|t| {
            let rec = recording::read(Path::new(&t.to_string_lossy().replace(".truth.jsonl", ".jsonl")))?;
            Ok((rec, read_truth(t)?))
        })
        .collect::<Result<_>>()?;
    let mut out = Vec::new();
    for &filter in filters {
        let params = FusionParams { filter, ..FusionParams::default() };
        let scores: Vec<_> = loaded.iter().map(|(r, t)| score_recording(r, t, &params)).collect();
        let rmses: Vec<f64> = scores.iter().map(|s| s.rmse_deg).collect();
        out.push(FusionRun {
            filter: filter.name().to_string(),
            mean_deg: rmses.iter().sum::<f64>() / rmses.len().max(1) as f64,
            worst_deg: rmses.iter().copied().fold(0.0, f64::max),
            ns_per_update: percentile(&scores.iter().map(|s| s.ns_per_update).collect::<Vec<_>>(), 0.5),
            trials: scores.len(),
        });
        tick();
    }
    Ok(out)
}

/// The convergence order in the step at one grid.
#[derive(Debug, Clone, Serialize)]
pub struct DtSlope {
    /// The recording.
    pub recording: String,
    /// Heightfield cells per side.
    pub grid: usize,
    /// Slope of log(CoM error) over log(dt) (1: first order).
    pub slope: f64,
}

/// Least-squares slope of log(error) over log(dt), per recording and grid.
pub fn dt_slopes(runs: &[GridRun]) -> Vec<DtSlope> {
    let mut out = Vec::new();
    let mut names: Vec<&str> = runs.iter().map(|r| r.recording.as_str()).collect();
    names.dedup();
    for (name, g) in names.iter().flat_map(|n| GRIDS.iter().map(move |g| (*n, *g))) {
        let pts: Vec<(f64, f64)> = runs
            .iter()
            .filter(|r| r.recording == name && r.heightfield_cells == g * g && !r.reference && r.com_rmse_m > 0.0)
            .map(|r| (r.dt_s.ln(), r.com_rmse_m.ln()))
            .collect();
        if pts.len() >= 2 {
            let n = pts.len() as f64;
            let (mx, my) = (pts.iter().map(|p| p.0).sum::<f64>() / n, pts.iter().map(|p| p.1).sum::<f64>() / n);
            let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
            let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
            if sxx > 0.0 {
                out.push(DtSlope { recording: name.to_string(), grid: g, slope: sxy / sxx });
            }
        }
    }
    out
}

/// Runs the whole plan, reporting progress.
pub fn run(quick: bool, progress: &mut dyn FnMut(&str)) -> Result<Report> {
    let plan = Plan::new(quick);
    let mut grid = Vec::new();
    let mut ballistic = Vec::new();
    for name in &plan.recordings {
        progress(&format!("replaying {name}"));
        let (runs, flight) = grid_runs(name, &plan, &mut || progress(""))?;
        grid.extend(runs);
        ballistic.extend(flight);
    }
    progress("fusion on the BROAD trials");
    let fusion = fusion_runs(&plan.filters, &mut || progress(""))?;
    let scripted = script_fusion_runs(&plan.filters)?;
    progress("table 4.2");
    let upper = vec![upper_cost(2, plan.upper_steps)?, upper_cost(4, plan.upper_steps)?];
    progress("");
    let slopes = dt_slopes(&grid);
    Ok(Report {
        machine: Machine::here(),
        quick,
        grid_runs: grid,
        fusion_runs: fusion,
        script_fusion_runs: scripted,
        peer_runs: Vec::new(),
        upper_cost: upper,
        ballistic,
        dt_slopes: slopes,
    })
}
