//! What a report runs: the recordings, the grid and step settings, the filters; and the machine it runs on.

use std::path::PathBuf;

use serde::Serialize;

use crate::fusion::Filter;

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
    /// The grid-convergence table.
    pub grid: GridPlan,
    /// Recordings for the flight table, and its steps (Hz).
    pub flight: (Vec<&'static str>, Vec<f64>),
    /// The wok toss's (grid, step Hz) settings.
    pub wok: Vec<(usize, f64)>,
    /// Recordings whose spill is measured against the step (and the wok
    /// toss), and those steps (Hz).
    pub spill: (Vec<&'static str>, Vec<f64>),
    /// The grid and step (Hz) of the wok toss's mixing table, if run.
    pub mixing: Option<(usize, f64)>,
}

impl Plan {
    /// The full plan, or the reduced one for CI.
    pub fn new(quick: bool) -> Self {
        if quick {
            Self {
                recordings: vec!["tosses"],
                settings: vec![(21, 240.0), (39, 240.0)],
                filters: vec![Filter::GatedVqf],
                upper_steps: 200,
                grid: GridPlan::new(true),
                flight: (vec!["tosses"], vec![120.0, 960.0]),
                wok: vec![(21, 240.0)],
                spill: (vec![], vec![]),
                mixing: None,
            }
        } else {
            let settings = GRIDS.iter().flat_map(|&g| STEPS_HZ.iter().map(move |&h| (g, h))).collect();
            Self {
                recordings: vec!["tosses", "throw-out", "slide", "flip"],
                settings,
                filters: vec![Filter::GatedVqf, Filter::ClippedVqf, Filter::Chahan, Filter::Vqf, Filter::Madgwick],
                upper_steps: 1000,
                grid: GridPlan::new(false),
                flight: (vec!["tosses", "chef", "wok", "throw-out", "flip"], STEPS_HZ.to_vec()),
                wok: vec![(21, 240.0), (41, 240.0), (81, 240.0), (41, 960.0)],
                spill: (vec!["chef", "shake"], vec![240.0, 480.0, 960.0, 1920.0]),
                mixing: Some((41, 240.0)),
            }
        }
    }
}

/// The repository's root (where `recordings/` and `tests/data/` are).
pub fn root() -> PathBuf {
    let here = PathBuf::from(".");
    if here.join("recordings").is_dir() { here } else { PathBuf::from(env!("CARGO_MANIFEST_DIR")) }
}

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

/// What the grid-convergence table runs.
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
}
