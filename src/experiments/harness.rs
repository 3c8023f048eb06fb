//! A recording replayed at one grid and step, timed, with what the
//! experiments compare: the CoM trajectory, the final heights, the drift.

use anyhow::Result;
use nalgebra::{Vector2, Vector3};

use crate::fusion::FusionParams;
use crate::pipeline::{Pipeline, Profile, TraceRow};
use crate::recording::{self, Recording};
use crate::sim::params::Model;
use crate::sim::{Scene, Simulator};

/// One replay's measurements.
pub struct Replayed {
    /// The rice's centre of mass at 120 Hz (world, m).
    pub com: Vec<Vector3<f64>>,
    /// The final heightfield (m).
    pub heights: Vec<f64>,
    /// The heightfield's cells per side and cell size (m).
    pub grid: (usize, f64),
    /// Spilled at the end (m³).
    pub spilled: f64,
    /// Largest |Σ volumes − total| / total over the run.
    pub drift: f64,
    /// Wall times of every step and fusion update.
    pub profile: Profile,
    /// Simulated time (s).
    pub sim_seconds: f64,
    /// At 120 Hz: time (s), inner volume (m³), centre of mass (m).
    pub rows: Vec<(f64, f64, Vector3<f64>)>,
    /// Per step: rice in the field or in flight.
    pub air: Vec<bool>,
    /// Particles made from the field over the run.
    pub made: u64,
    /// The most the field's cells took on the heap over the run (bytes).
    pub field_bytes: usize,
}

/// The bundled recording `name` (`recordings/NAME.jsonl`).
pub fn bundled(name: &str) -> Result<Recording> {
    Ok(recording::read(&super::plan::root().join("recordings").join(format!("{name}.jsonl")))?)
}

/// The default scene on `n²` heightfield cells and `n + 2` field layers at
/// step `dt`, without the texture (the report's grid runs).
pub fn grid_scene(n: usize, dt: f64) -> Scene {
    Scene { heightfield_cells: n, field_layers: n + 2, dt, texture_sliding: false, ..Scene::default() }
}

/// Replays `rec` in its own scene (the header's: the wok's pan for `wok`)
/// with `n²` heightfield cells, `n + 2` field layers, `dt` and `model`,
/// timed; `observe` sees the simulator after every step.
pub fn replay(
    rec: &Recording,
    n: usize,
    dt: f64,
    model: Model,
    observe: Option<&mut dyn FnMut(&Simulator)>,
) -> Result<Replayed> {
    let own = crate::replay::scene_for(rec, None, std::path::Path::new("the recording"))?.sim;
    let grid = grid_scene(n, dt);
    let scene =
        Scene { heightfield_cells: n, field_layers: grid.field_layers, dt, texture_sliding: false, model, ..own };
    replay_with(rec, scene, observe)
}

/// Replays `rec` in `scene` (the default fusion), timed, sampling the CoM at 120 Hz.
pub fn replay_scene(rec: &Recording, scene: Scene) -> Result<Replayed> {
    replay_with(rec, scene, None)
}

/// [`replay_scene`], `observe` seeing the simulator after every step.
fn replay_with(rec: &Recording, scene: Scene, mut observe: Option<&mut dyn FnMut(&Simulator)>) -> Result<Replayed> {
    let (total, dt) = (scene.rice_volume, scene.dt);
    let mut pipeline = Pipeline::new(Simulator::new(scene, rec.header.seed)?, FusionParams::default(), None);
    pipeline.set_profiling();
    let (samples, _) = recording::decode_samples(rec);
    let every = ((1.0 / 120.0) / dt).round().max(1.0) as u64;
    let mut com = Vec::new();
    let mut rows = Vec::new();
    let mut drift: f64 = 0.0;
    let mut k = 0u64;
    let mut on_step = |r: &TraceRow| {
        k += 1;
        let sum = r.inner + r.upper + r.outer + r.spilled;
        drift = drift.max((sum - total).abs() / total);
        if k % every == 0 {
            let c = Vector3::from(r.com);
            com.push(c);
            rows.push((r.t, r.inner, c));
        }
    };
    for s in &samples {
        while pipeline.step_before(s.t, &mut on_step) {
            if let Some(o) = observe.as_mut() {
                o(pipeline.sim());
            }
        }
        pipeline.push(s, &mut on_step);
    }
    let before = pipeline.sim().steps();
    pipeline.finish(&mut on_step);
    if let Some(o) = observe.as_mut().filter(|_| pipeline.sim().steps() > before) {
        o(pipeline.sim());
    }
    let profile = pipeline.take_profile().unwrap_or_default();
    let sim = pipeline.sim();
    Ok(Replayed {
        heights: sim.heightfield().heights().to_vec(),
        grid: (sim.heightfield().n(), sim.heightfield().l()),
        spilled: sim.totals().spilled,
        sim_seconds: sim.time(),
        air: profile.air.clone(),
        made: sim.conversions().upper_to_outer,
        field_bytes: sim.field().map_or(0, |f| f.peak_heap_bytes()),
        profile,
        com,
        drift,
        rows,
    })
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
pub fn heightfield_l1(a: &Replayed, reference: &Replayed, total: f64) -> f64 {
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

/// The root-mean-square distance (m) between two trajectories, over their common length.
pub fn rmse(a: &[Vector3<f64>], b: &[Vector3<f64>]) -> f64 {
    let n = a.len().min(b.len());
    if n == 0 {
        return 0.0;
    }
    ((0..n).map(|i| (a[i] - b[i]).norm_squared()).sum::<f64>() / n as f64).sqrt()
}

/// Replays `rec` in `scene` (the default fusion), calling `observe` with
/// the simulator after every step.
pub fn replay_observed(rec: &Recording, scene: Scene, observe: &mut dyn FnMut(&Simulator)) -> Result<()> {
    replay_with(rec, scene, Some(observe)).map(|_| ())
}
