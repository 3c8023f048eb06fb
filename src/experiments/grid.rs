//! The grid-convergence table: for each recording and each model, the rice's
//! centre-of-mass trajectory and final heightfield on coarser grids against a
//! fine reference grid, and the observed order of convergence in the cell
//! size.

use std::fmt::Write as _;

use anyhow::Result;
use serde::Serialize;

use super::harness::{heightfield_l1, rmse};
use super::plan::GridPlan;
use super::runs::{RunKey, Runs};
use crate::pipeline::Profile;
use crate::sim::Scene;
use crate::sim::params::Model;
use crate::stats::{log_slope, percentile};

/// One grid of one recording under one model.
#[derive(Debug, Clone, Serialize)]
pub struct GridPoint {
    /// The recording.
    pub recording: String,
    /// `"granular"` or `"thesis"`.
    pub model: Model,
    /// Heightfield cells per side (the field has `n + 2` per side and layers).
    pub n: usize,
    /// Cell size (m).
    pub cell_m: f64,
    /// RMSE of the centre-of-mass trajectory against the reference (m).
    pub com_rmse_m: f64,
    /// L1 difference of the final heightfield against the reference, over the total volume.
    pub heightfield_l1: f64,
    /// Height of the centre of mass at the end (m, world).
    pub end_com_z_m: f64,
    /// Spilled at the end (m³).
    pub spilled_m3: f64,
    /// The step's cost on this grid (µs).
    pub cost: StepCost,
    /// This is the reference grid.
    pub reference: bool,
}

/// What a step costs (µs): medians with the rice all in the pan and with
/// some of it in the air (in the field or flying), and the p99 of the latter.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct StepCost {
    /// Median step with all the rice in the pan (µs; 0 if none).
    pub pan_median_us: f64,
    /// Median step with rice in the air (µs; 0 if none).
    pub air_median_us: f64,
    /// 99th percentile of the steps with rice in the air (µs; 0 if none).
    pub air_p99_us: f64,
}

impl StepCost {
    /// From a replay's profile (its step times and "rice in the air" flags).
    pub fn of(profile: &Profile) -> Self {
        let q = |air: bool, q: f64| percentile(&profile.steps_us(Some(air)), q);
        Self { pan_median_us: q(false, 0.5), air_median_us: q(true, 0.5), air_p99_us: q(true, 0.99) }
    }
}

/// The observed order: slope of log(CoM RMSE) over log(cell size).
#[derive(Debug, Clone, Serialize)]
pub struct GridOrder {
    /// The recording.
    pub recording: String,
    /// The model.
    pub model: Model,
    /// The slope (1: first order); `None` with fewer than two grids with an error.
    pub order: Option<f64>,
}

/// The whole table.
#[derive(Debug, Clone, Default, Serialize)]
pub struct GridTable {
    /// Every grid, the reference included.
    pub points: Vec<GridPoint>,
    /// The orders per recording and model.
    pub orders: Vec<GridOrder>,
}

/// The runs of the grid table: every recording, model and grid at the default step.
pub fn grid_keys(plan: &GridPlan) -> impl Iterator<Item = RunKey> + '_ {
    let hz = (1.0 / Scene::default().dt).round() as u32;
    plan.recordings.iter().flat_map(move |&recording| {
        [Model::Granular, Model::Thesis].into_iter().flat_map(move |model| {
            plan.grids.iter().chain(std::iter::once(&plan.reference)).map(move |&n| RunKey {
                recording,
                n,
                hz,
                model,
                seed: 0,
            })
        })
    })
}

/// The table for both models, from the runs of [`grid_keys`].
pub fn grid_table(plan: &GridPlan, runs: &Runs) -> Result<GridTable> {
    let mut table = GridTable::default();
    let total = Scene::default().rice_volume;
    let mut errors = Vec::new();
    for key in grid_keys(plan) {
        let is_ref = key.n == plan.reference;
        let r = runs.replay(key)?;
        let reference = runs.replay(RunKey { n: plan.reference, ..key })?;
        let point = GridPoint {
            recording: key.recording.to_string(),
            model: key.model,
            n: key.n,
            cell_m: r.grid.1,
            com_rmse_m: rmse(&r.com, &reference.com),
            heightfield_l1: heightfield_l1(r, reference, total),
            end_com_z_m: r.com.last().map_or(0.0, |c| c.z),
            spilled_m3: r.spilled,
            cost: StepCost::of(&r.profile),
            reference: is_ref,
        };
        if is_ref {
            let order = log_slope(&std::mem::take(&mut errors));
            table.orders.push(GridOrder { recording: key.recording.to_string(), model: key.model, order });
        } else {
            errors.push((point.cell_m, point.com_rmse_m));
        }
        table.points.push(point);
    }
    Ok(table)
}

/// The table as a Markdown section.
pub fn markdown(t: &GridTable) -> String {
    let mut s = String::new();
    if t.points.is_empty() {
        return s;
    }
    let reference = t.points.iter().find(|p| p.reference).map_or(0, |p| p.n);
    let _ = writeln!(s, "## Grid convergence (heightfield n², field (n+2)³, dt 1/240 s)\n");
    let _ = writeln!(
        s,
        "Against the {reference}² reference of the same recording and model: RMSE of the rice's centre-of-mass trajectory (sampled at 120 Hz) and the L1 difference of the final heightfield over the total volume. `granular` is the default model; `thesis` the lattice model as printed.\n"
    );
    let _ = writeln!(
        s,
        "| recording | model | n | cell (cm) | CoM RMSE (cm) | heightfield L1 | CoM height at the end (cm) | spilled (cm³) | step, rice in the pan: median (µs) | rice in the air: median / p99 (µs) |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
    for p in &t.points {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.2} | {} | {} | {:.2} | {:.1} | {:.1} | {:.0} / {:.0} |",
            p.recording,
            model_name(p.model),
            p.n,
            p.cell_m * 100.0,
            if p.reference { "reference".into() } else { format!("{:.3}", p.com_rmse_m * 100.0) },
            if p.reference { "-".into() } else { format!("{:.3}", p.heightfield_l1) },
            p.end_com_z_m * 100.0,
            p.spilled_m3 * 1e6,
            p.cost.pan_median_us,
            p.cost.air_median_us,
            p.cost.air_p99_us,
        );
    }
    let orders: Vec<String> = t
        .orders
        .iter()
        .map(|o| {
            format!("{} {}: {}", o.recording, model_name(o.model), o.order.map_or("-".into(), |v| format!("{v:.2}")))
        })
        .collect();
    let _ = writeln!(s, "\nObserved order (slope of log CoM RMSE over log cell size): {}\n", orders.join(", "));
    s
}

fn model_name(m: Model) -> &'static str {
    match m {
        Model::Granular => "granular",
        Model::Thesis => "thesis",
    }
}
