//! chahan-sim: fried rice in a pan, in real time. The solid-group model of
//! a 2011 master's thesis (Nagoya Institute of Technology; equation numbers
//! in the docs are the thesis's), in f64 and SI units, with a granular model
//! inside the pan (angle of repose, spilling over the rim) as the default
//! and the thesis's printed behaviour behind [`Model::Thesis`].
//!
//! Three regions (table 3.1): the [`heightfield`] inside the pan, the
//! [`probability_field`] above it moved by [`hypersurface`]s, and free
//! [`particles`] outside, with the four conversions between them. Build a
//! [`Simulator`] from a [`Scene`] and call [`Simulator::step`] with the
//! pan's [`PanPose`] once per `dt`:
//!
//! ```
//! use chahan_sim::{PanPose, Scene, Simulator};
//! let mut sim = Simulator::new(Scene::default(), 1).unwrap();
//! let tilted = PanPose::tilted(0.0, 20f64.to_radians());
//! for _ in 0..240 {
//!     sim.step(&tilted);
//! }
//! let t = sim.totals();
//! assert!((t.sum() - Scene::default().rice_volume).abs() < 1e-12);
//! ```
//!
//! The state is read through views ([`Simulator::heightfield`],
//! [`Simulator::field`], [`Simulator::particles`], …) and changed only by the
//! step and a few writers that keep its sums true. The feature `render`
//! (default) adds what only drawing needs: [`Simulator::snapshot`].

mod contact;
mod conversion;
mod convex_hull;
mod counters;
pub mod flow;
mod granular;
pub mod heightfield;
pub mod hypersurface;
mod invariants;
mod outputs;
pub mod pan;
pub mod params;
pub mod particles;
pub mod probability_field;
#[cfg(feature = "render")]
pub mod render;
mod repose;
mod rim;
mod scene;
mod simulator;
mod spreading;
pub mod state;
pub mod table;
pub mod tracer;

pub use counters::StageTimes;
pub use invariants::Violation;
pub use outputs::{AirRice, ConversionCounts, Landed, StepInfo, Totals};
pub use pan::{GRAVITY, Pan, PanPose};
pub use params::{Model, ParamError, Params, WOK_BED_FRICTION_DEG};
#[cfg(feature = "render")]
pub use render::Snapshot;
pub use scene::{KO_HU_WOK, PanShape, PanSpec, Regions, Scene, SceneError};
pub use simulator::{CONTENTS_LAG, Simulator, UpperMotion};
