//! The grid-convergence table: for each recording and each model, the rice's
//! centre-of-mass trajectory and final heightfield on coarser grids against a
//! fine reference grid, and the observed order of convergence in the cell
//! size.

use std::fmt::Write as _;

use anyhow::Result;
use nalgebra::{Vector2, Vector3};
use serde::Serialize;

use crate::recording::{self, Recording};
use crate::runtime::Pipeline;
use crate::sim::params::Model;
use crate::sim::{Scene, Simulator};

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
    /// This is the reference grid.
    pub reference: bool,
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

/// What to run.
#[derive(Debug, Clone)]
pub struct GridPlan {
    /// Recordings (bundled).
    pub recordings: Vec<&'static str>,
    /// Grids compared (cells per side).
    pub grids: Vec<usize>,
    /// The reference grid.
    pub reference: usize,
}

impl GridPlan {
    /// The full plan (every bundled recording, 21² to 81² against 161²), or
    /// the reduced one for `--quick` (one recording, 11²/21² against 41²).
    pub fn new(quick: bool) -> Self {
        if quick {
            Self { recordings: vec!["slide"], grids: vec![11, 21], reference: 41 }
        } else {
            Self {
                recordings: vec!["slide", "tosses", "throw-out", "flip", "shake", "spin"],
                grids: vec![21, 41, 81],
                reference: 161,
            }
        }
    }

    /// Work units, for the progress bar.
    pub fn units(&self) -> u64 {
        (self.recordings.len() * 2 * (self.grids.len() + 1)) as u64
    }
}

/// One run's trajectory and end state.
struct Run {
    com: Vec<Vector3<f64>>,
    heights: Vec<f64>,
    grid: (usize, f64),
    spilled: f64,
}

/// Replays `rec` on `n²` cells under `model`, sampling the CoM at 120 Hz.
fn run(rec: &Recording, n: usize, model: Model) -> Result<Run> {
    let scene = Scene { heightfield_cells: n, field_layers: n + 2, texture_sliding: false, model, ..Scene::default() };
    let every = ((1.0 / 120.0) / scene.dt).round().max(1.0) as u64;
    let fusion = scene.fusion.clone();
    let mut pipeline = Pipeline::new(Simulator::new(scene, rec.header.seed)?, fusion, None);
    let (samples, _) = recording::decode_samples(rec);
    let (mut k, mut com) = (0u64, Vec::new());
    let mut on_step = |r: &crate::runtime::TraceRow| {
        k += 1;
        if k % every == 0 {
            com.push(Vector3::from(r.com));
        }
    };
    for s in &samples {
        pipeline.push(s, &mut on_step);
    }
    pipeline.finish(&mut on_step);
    let sim = pipeline.sim();
    Ok(Run { com, heights: sim.inner.heights.clone(), grid: (sim.inner.n, sim.inner.l), spilled: sim.totals().spilled })
}

/// L1 difference of two final heightfields on the reference's cells, over `total`.
fn l1(a: &Run, reference: &Run, total: f64) -> f64 {
    let (n, l) = reference.grid;
    let half = (n as f64 - 1.0) / 2.0;
    let mut sum = 0.0;
    for j in 0..n {
        for i in 0..n {
            let p = Vector2::new((i as f64 - half) * l, (j as f64 - half) * l);
            sum += (super::height_at(&a.heights, a.grid, p) - reference.heights[j * n + i]).abs() * l * l;
        }
    }
    sum / total
}

/// Least-squares slope of `ln y` over `ln x`.
pub fn log_slope(points: &[(f64, f64)]) -> Option<f64> {
    let pts: Vec<(f64, f64)> = points.iter().filter(|p| p.0 > 0.0 && p.1 > 0.0).map(|p| (p.0.ln(), p.1.ln())).collect();
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let (mx, my) = (pts.iter().map(|p| p.0).sum::<f64>() / n, pts.iter().map(|p| p.1).sum::<f64>() / n);
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// Runs the plan for both models.
pub fn grid_table(plan: &GridPlan, tick: &mut dyn FnMut()) -> Result<GridTable> {
    let mut table = GridTable::default();
    let total = Scene::default().rice_volume;
    for name in &plan.recordings {
        let rec = recording::read(&super::root().join("recordings").join(format!("{name}.jsonl")))?;
        for model in [Model::Granular, Model::Thesis] {
            let reference = run(&rec, plan.reference, model)?;
            tick();
            let mut errors = Vec::new();
            for &n in plan.grids.iter().chain(std::iter::once(&plan.reference)) {
                let is_ref = n == plan.reference;
                let own;
                let r = if is_ref {
                    &reference
                } else {
                    own = run(&rec, n, model)?;
                    tick();
                    &own
                };
                let point = GridPoint {
                    recording: name.to_string(),
                    model,
                    n,
                    cell_m: r.grid.1,
                    com_rmse_m: super::rmse(&r.com, &reference.com),
                    heightfield_l1: l1(r, &reference, total),
                    end_com_z_m: r.com.last().map_or(0.0, |c| c.z),
                    spilled_m3: r.spilled,
                    reference: is_ref,
                };
                if !is_ref {
                    errors.push((point.cell_m, point.com_rmse_m));
                }
                table.points.push(point);
            }
            table.orders.push(GridOrder { recording: name.to_string(), model, order: log_slope(&errors) });
        }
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
        "| recording | model | n | cell (cm) | CoM RMSE (cm) | heightfield L1 | CoM height at the end (cm) | spilled (cm³) |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    for p in &t.points {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.2} | {} | {} | {:.2} | {:.1} |",
            p.recording,
            model_name(p.model),
            p.n,
            p.cell_m * 100.0,
            if p.reference { "reference".into() } else { format!("{:.3}", p.com_rmse_m * 100.0) },
            if p.reference { "-".into() } else { format!("{:.3}", p.heightfield_l1) },
            p.end_com_z_m * 100.0,
            p.spilled_m3 * 1e6,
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_order_of_a_power_law_is_its_exponent() {
        let pts: Vec<(f64, f64)> = [0.01, 0.005, 0.0025].iter().map(|&h: &f64| (h, 3.0 * h * h)).collect();
        assert!((log_slope(&pts).unwrap() - 2.0).abs() < 1e-12);
        assert_eq!(log_slope(&pts[..1]), None);
    }
}
