//! Error against run time: each grid of table 4.1 at each step, and the
//! grid table's finer grids, against one reference run of the same
//! recording (the grid table's 161²), and the observed order in the step.

use anyhow::Result;
use serde::Serialize;

use super::flight::{Ballistic, flight};
use super::grid::StepCost;
use super::harness::{heightfield_l1, rmse};
use super::plan::{GRIDS, Plan};
use super::runs::{RunKey, Runs};
use crate::sim::Scene;
use crate::stats::{log_slope, percentile};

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
    /// The step's cost with the rice in the pan and in the air.
    pub cost: StepCost,
    /// Medians per stage (µs).
    pub stages: StageMedians,
    /// CPU seconds per simulated second.
    pub cpu_s_per_sim_s: f64,
    /// RMSE of the centre-of-mass trajectory against the reference (m).
    pub com_rmse_m: f64,
    /// RMSE of the centre-of-mass trajectory against the same grid at the finest step run on it (m).
    pub step_error_m: f64,
    /// L1 difference of the final heightfield against the reference, over the total volume.
    pub heightfield_l1: f64,
    /// Spilled volume difference against the reference (m³).
    pub spilled_diff_m3: f64,
    /// Largest |Σ volumes − total| / total over the run.
    pub mass_drift: f64,
    /// This run is the reference.
    pub reference: bool,
}

/// The work-precision diagram's reference: the grid table's reference grid
/// at the default step (the finest step the report runs it at), granular.
pub fn reference(name: &'static str, plan: &Plan) -> RunKey {
    RunKey::granular(name, plan.grid.reference, 1.0 / Scene::default().dt)
}

/// What the work-precision runs: table 4.1's grids at each step, then the
/// grid table's grids and its reference at the default step.
pub fn settings(plan: &Plan) -> Vec<(usize, f64)> {
    let hz = 1.0 / Scene::default().dt;
    let mut out = plan.settings.clone();
    for g in plan.grid.grids.iter().chain(std::iter::once(&plan.grid.reference)) {
        if !out.iter().any(|&(n, h)| n == *g && h == hz) {
            out.push((*g, hz));
        }
    }
    out
}

/// The grid runs of one recording (each against [`reference`] and against
/// its own grid at the finest step), and its flights at 21² and 1/240 s.
pub fn grid_runs(name: &'static str, plan: &Plan, runs: &Runs) -> Result<(Vec<GridRun>, Option<Ballistic>)> {
    let total = Scene::default().rice_volume;
    let key = reference(name, plan);
    let reference = runs.replay(key)?;
    let settings = settings(plan);
    let mut out = Vec::new();
    for &(g, hz) in &settings {
        let r = runs.replay(RunKey::granular(name, g, hz))?;
        let finest = settings.iter().filter(|s| s.0 == g).map(|s| s.1).fold(hz, f64::max);
        let own_finest = runs.replay(RunKey::granular(name, g, finest))?;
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
            air_step_median_us: StepCost::of(&r.profile).air_median_us,
            cost: StepCost::of(&r.profile),
            stages: StageMedians {
                fusion: percentile(&r.profile.fusion, 0.5) * 1e6,
                inner: med(&|s| s.inner),
                field: med(&|s| s.field),
                particles: med(&|s| s.particles),
                conversions: med(&|s| s.conversions),
            },
            cpu_s_per_sim_s: step_total / r.sim_seconds.max(1e-9),
            com_rmse_m: rmse(&r.com, &reference.com),
            step_error_m: rmse(&r.com, &own_finest.com),
            heightfield_l1: heightfield_l1(r, reference, total),
            spilled_diff_m3: (r.spilled - reference.spilled).abs(),
            mass_drift: r.drift,
            reference: RunKey::granular(name, g, hz) == key,
        });
    }
    let ballistic = flight(name, runs.replay(RunKey::granular(name, 21, 240.0))?);
    Ok((out, ballistic))
}

/// The convergence order in the step at one grid.
#[derive(Debug, Clone, Serialize)]
pub struct DtSlope {
    /// The recording.
    pub recording: String,
    /// Heightfield cells per side.
    pub grid: usize,
    /// Slope of log(CoM difference to the same grid at the finest step) over log(dt) (1: first order).
    pub slope: f64,
}

/// Least-squares slope of log(CoM difference to the finest step) over log(dt), per recording and grid.
pub fn dt_slopes(runs: &[GridRun]) -> Vec<DtSlope> {
    let mut out = Vec::new();
    let mut names: Vec<&str> = runs.iter().map(|r| r.recording.as_str()).collect();
    names.dedup();
    for (name, g) in names.iter().flat_map(|n| GRIDS.iter().map(move |g| (*n, *g))) {
        let pts: Vec<(f64, f64)> = runs
            .iter()
            .filter(|r| r.recording == name && r.heightfield_cells == g * g && r.step_error_m > 0.0)
            .map(|r| (r.dt_s, r.step_error_m))
            .collect();
        if let Some(slope) = log_slope(&pts) {
            out.push(DtSlope { recording: name.to_string(), grid: g, slope });
        }
    }
    out
}
