//! The experiments the report runs, in the library so that the report,
//! the tests, the benches and the examples measure the same way: a
//! recording replayed at a grid and step ([`harness`]), the step's cost
//! against the grid and the step ([`work_precision`], [`grid`]), tosses
//! followed from launch to landing ([`flight`]), table 4.2 ([`upper_cost`]),
//! the fusion scored against truth ([`fusion`]), the chef's toss in a wok
//! ([`wok`]), every run of them once ([`runs`]), and the plan of it all
//! ([`plan`], [`report`]).

pub mod flight;
pub mod fusion;
pub mod grid;
pub mod harness;
pub mod peer;
pub mod plan;
pub mod report;
pub mod runs;
pub mod upper_cost;
pub mod wok;
pub mod work_precision;

pub use flight::{Ballistic, FlightFigures, MIN_TOSS_HEIGHT, Toss, TossLog, flight};
pub use fusion::{
    ERROR_BIN_S, FusionRun, SESSION_SEEDS, ScriptFusionRun, fusion_runs, read_truth, run_session, score_recording,
    score_session, scored_sessions, script_fusion_runs,
};
pub use grid::StepCost;
pub use harness::{Replayed, bundled, grid_scene, replay_observed, replay_scene};
pub use peer::{PeerRun, read_peer};
pub use plan::{GRIDS, GridPlan, Machine, Plan, STEPS_HZ, THESIS_FPS, root};
pub use report::{Report, Section, needs, run, spill_against_step, toss_table};
pub use runs::{Job, RunKey, Runs};
pub use upper_cost::{UpperCost, bench_toss, upper_cost};
pub use wok::{
    Mixing, SpillAgainstStep, TossFigures, WokToss, mixing_settings, mixing_table, run_mixing, run_toss, wok_scene,
};
pub use work_precision::{DtSlope, GridRun, StageMedians, dt_slopes, grid_runs};
