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

mod flight;
mod fusion;
pub mod grid;
mod harness;
pub mod output;
mod peer;
mod plan;
mod run;
mod upper_cost;
mod work_precision;

pub use flight::{Ballistic, MIN_TOSS_HEIGHT, Toss, TossLog, flight};
pub use fusion::{
    FusionRun, SESSION_SEEDS, ScriptFusionRun, fusion_runs, read_truth, score_recording, score_session,
    script_fusion_runs,
};
pub use harness::{Replayed, bundled, grid_scene, replay_observed, replay_scene};
pub use peer::{PeerRun, read_peer};
pub use plan::{GRIDS, GridPlan, Machine, Plan, STEPS_HZ, THESIS_FPS, root};
pub use run::{Report, command, run};
pub use upper_cost::{UpperCost, bench_toss, upper_cost};
pub use work_precision::{DtSlope, GridRun, StageMedians, dt_slopes, grid_runs};
