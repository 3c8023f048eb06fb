//! The whole report's experiments: every one of the plan, in one value.

use anyhow::Result;
use serde::Serialize;

use super::flight::{Ballistic, FlightFigures, Toss, flight, median_and};
use super::fusion::{FusionRun, ScriptFusionRun, fusion_runs, script_fusion_runs};
use super::grid::{GridTable, grid_keys, grid_table};
use super::peer::PeerRun;
use super::plan::{Machine, Plan};
use super::runs::{Job, RunKey, Runs};
use super::upper_cost::{UpperCost, upper_cost};
use super::wok::{Mixing, SpillAgainstStep, TossFigures, mixing_settings};
use super::work_precision::{DtSlope, GridRun, dt_slopes, grid_runs, settings};

/// Everything `report.json` holds.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// The machine.
    pub machine: Machine,
    /// `--quick`.
    pub quick: bool,
    /// Runs at a time, each on one thread.
    pub threads: usize,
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
    /// The flight table: tosses, spread, landing, particles per second against the step.
    pub flight: Vec<FlightFigures>,
    /// Slope of log(CoM error) over log(dt) per recording and grid (the convergence order).
    pub dt_slopes: Vec<DtSlope>,
    /// Grid convergence of both models against a fine reference grid.
    pub grid_convergence: GridTable,
    /// The chef's toss in the wok per grid and step.
    pub wok: Vec<TossFigures>,
    /// What spills against the step.
    pub spill: Vec<SpillAgainstStep>,
    /// How the wok toss mixes a tracer against frequency and lag.
    pub mixing: Vec<Mixing>,
    /// What each section of this run cost.
    pub sections: Vec<Section>,
    /// Every replay and toss: what, the section that asked first, its CPU seconds; the longest first.
    pub runs: Vec<(String, String, f64)>,
}

/// The time one section of the report took.
#[derive(Debug, Clone, Serialize)]
pub struct Section {
    /// What it ran.
    pub name: String,
    /// Runs of its own (a run two sections share counts in the first; 0: not in the pool).
    pub runs: usize,
    /// Seconds: its own runs' CPU time summed, or its wall time (the pool's and those run alone).
    pub seconds: f64,
}

const WORK_PRECISION: &str = "grid and step runs";
const FLIGHT: &str = "rice in flight";
const WOK: &str = "wok toss";
const SPILL: &str = "spill against step";
const MIXING: &str = "mixing";
const GRID: &str = "grid convergence";

/// Work units of `plan`, for the progress bar: the filters, table 4.2, each distinct run.
pub fn units(plan: &Plan) -> u64 {
    (plan.filters.len() + 1 + super::runs::distinct(&needs(plan)).len()) as u64
}

/// Every run the plan's sections ask for, each named by its section.
pub fn needs(plan: &Plan) -> Vec<(&'static str, Job)> {
    let replay = |section, name, n, hz: f64| (section, Job::Replay(RunKey::granular(name, n, hz), false));
    let hz = |h: f64| h.round() as u32;
    let mut out = Vec::new();
    for &name in &plan.recordings {
        out.extend(settings(plan).into_iter().map(|(n, h)| replay(WORK_PRECISION, name, n, h)));
        out.push(replay(WORK_PRECISION, name, 21, 240.0));
    }
    for &name in &plan.flight.0 {
        out.push((FLIGHT, Job::Replay(RunKey::granular(name, 21, 240.0), true)));
        out.extend(plan.flight.1.iter().map(|&h| replay(FLIGHT, name, 21, h)));
    }
    out.extend(plan.wok.iter().map(|&(n, h)| (WOK, Job::Toss(n, hz(h)))));
    for &name in &plan.spill.0 {
        for k in 0..super::wok::SPILL_SEEDS {
            out.extend(
                plan.spill.1.iter().map(|&h| (SPILL, Job::Replay(RunKey::granular(name, 21, h).seeded(k), false))),
            );
        }
    }
    out.extend(plan.spill.1.iter().map(|&h| (SPILL, Job::Toss(41, hz(h)))));
    if let Some((n, h)) = plan.mixing {
        out.extend(mixing_settings().map(|(toss, lag)| (MIXING, Job::Mixing(n, hz(h), toss, lag))));
    }
    out.extend(grid_keys(&plan.grid).map(|k| (GRID, Job::Replay(k, false))));
    out
}

/// Runs the whole plan on `threads` threads: the timed small sections
/// alone first, then every run once, longest first; `progress` with a
/// section's name, or "" after each unit of work.
pub fn run(quick: bool, threads: usize, progress: &(dyn Fn(&str) + Sync)) -> Result<Report> {
    let plan = Plan::new(quick);
    let mut sections = Vec::new();
    let mut timed = |name: &str, f: &mut dyn FnMut() -> Result<()>| {
        progress(name);
        let start = std::time::Instant::now();
        f()?;
        sections.push(Section { name: name.into(), runs: 0, seconds: start.elapsed().as_secs_f64() });
        anyhow::Ok(())
    };
    let (mut fusion, mut scripted, mut upper) = (Vec::new(), Vec::new(), Vec::new());
    timed("fusion, BROAD trials", &mut || {
        fusion = fusion_runs(&plan.filters, &mut || progress(""))?;
        Ok(())
    })?;
    timed("fusion, scripted sessions", &mut || {
        scripted = script_fusion_runs(&plan.filters, quick)?;
        Ok(())
    })?;
    timed("table 4.2", &mut || {
        upper = vec![upper_cost(2, plan.upper_steps)?, upper_cost(4, plan.upper_steps)?];
        Ok(())
    })?;
    progress(&format!("replays and tosses on {threads} threads"));
    let start = std::time::Instant::now();
    let runs = Runs::execute(&needs(&plan), threads, &|| progress(""))?;
    let pool_s = start.elapsed().as_secs_f64();
    sections.extend(runs.per_section().into_iter().map(|(name, runs, seconds)| Section {
        name: name.into(),
        runs,
        seconds,
    }));
    sections.push(Section {
        name: format!("all the runs, wall time on {threads} threads"),
        runs: runs.len(),
        seconds: pool_s,
    });
    let (mut grid, mut ballistic) = (Vec::new(), Vec::new());
    for &name in &plan.recordings {
        let (g, b) = grid_runs(name, &plan, &runs)?;
        grid.extend(g);
        ballistic.extend(b);
    }
    let flight =
        plan.flight.0.iter().map(|&name| flight_figures(name, &plan.flight.1, &runs)).collect::<Result<_>>()?;
    let spill =
        if plan.spill.1.is_empty() { Vec::new() } else { spill_against_step(&plan.spill.0, &plan.spill.1, &runs)? };
    let mixing = match plan.mixing {
        Some((n, hz)) => {
            mixing_settings().map(|(toss, lag)| runs.mixing(n, hz, toss, lag).cloned()).collect::<Result<_>>()?
        }
        None => Vec::new(),
    };
    Ok(Report {
        machine: Machine::here(),
        quick,
        threads,
        dt_slopes: dt_slopes(&grid),
        grid_runs: grid,
        fusion_runs: fusion,
        script_fusion_runs: scripted,
        peer_runs: Vec::new(),
        upper_cost: upper,
        ballistic,
        flight,
        grid_convergence: grid_table(&plan.grid, &runs)?,
        wok: toss_table(&plan.wok, &runs)?,
        spill,
        mixing,
        sections,
        runs: runs.times().into_iter().map(|(what, section, s)| (what, section.to_string(), s)).collect(),
    })
}

/// The flight figures of recording `name` (in its own scene) from its runs
/// at 21²: at 1/240 s with its tosses followed, and at each of `steps_hz`.
pub fn flight_figures(name: &'static str, steps_hz: &[f64], runs: &Runs) -> anyhow::Result<FlightFigures> {
    let key = |hz: f64| RunKey::granular(name, 21, hz);
    let total = crate::sim::Scene::default().rice_volume;
    let scored: Vec<&Toss> = runs.tosses(key(240.0))?.scored(total, 0.25).collect();
    let growth: Vec<f64> = scored.iter().filter_map(|t| t.spread_growth()).collect();
    let offsets: Vec<f64> = scored.iter().filter_map(|t| t.landing_offset()).collect();
    let mut particles_per_s = Vec::new();
    for &hz in steps_hz {
        let r = runs.replay(key(hz))?;
        particles_per_s.push((1.0 / hz, r.made as f64 / r.sim_seconds.max(1e-9)));
    }
    Ok(FlightFigures {
        recording: name.into(),
        ballistic: flight(name, runs.replay(key(240.0))?),
        tosses: scored.len(),
        spread_growth: median_and(&growth, f64::min),
        landing_offset_m: median_and(&offsets, f64::max),
        particles_per_s,
    })
}

/// The wok toss at each (grid, step Hz) of `settings`, from `runs`.
pub fn toss_table(settings: &[(usize, f64)], runs: &Runs) -> anyhow::Result<Vec<TossFigures>> {
    settings.iter().map(|&(n, hz)| runs.toss(n, hz).cloned()).collect()
}

/// What spills against the step: the bundled `recordings` replayed at 21²
/// (their own scenes), and the wok toss at 41², from `runs`.
pub fn spill_against_step(
    recordings: &[&'static str],
    steps_hz: &[f64],
    runs: &Runs,
) -> anyhow::Result<Vec<SpillAgainstStep>> {
    let total = crate::sim::Scene::default().rice_volume;
    let mut out = Vec::new();
    for &name in recordings {
        let (mut spilled, mut range) = (Vec::new(), Vec::new());
        for &hz in steps_hz {
            let shares = (0..super::wok::SPILL_SEEDS)
                .map(|k| Ok(runs.replay(RunKey::granular(name, 21, hz).seeded(k))?.spilled / total))
                .collect::<anyhow::Result<Vec<f64>>>()?;
            spilled.push((hz, crate::stats::median(&shares)));
            range.push(shares.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &s| (lo.min(s), hi.max(s))));
        }
        out.push(SpillAgainstStep { motion: name.to_string(), n: 21, spilled, range });
    }
    // the toss is driven straight in, and the same for any seed
    let spilled: Vec<(f64, f64)> =
        steps_hz.iter().map(|&hz| Ok((hz, runs.toss(41, hz)?.spilled))).collect::<anyhow::Result<_>>()?;
    let range = spilled.iter().map(|s| (s.1, s.1)).collect();
    out.push(SpillAgainstStep { motion: "wok toss".into(), n: 41, spilled, range });
    Ok(out)
}
