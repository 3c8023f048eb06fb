//! The simulator: its state, read through views, and [`Simulator::step`],
//! the thesis's algorithm stage by stage. Each stage is a file of its own:
//! [`throw`](self::throw) (inner → upper), [`inner`](self::inner) (the rice
//! in the pan), [`flight`](self::flight) (the group in the field),
//! [`emission`](self::emission) (upper → outer), [`landing`](self::landing)
//! (upper → inner), [`outer`](self::outer) (the particles, outer → upper and
//! outer → inner) and [`measure`](self::measure) (what a caller reads off).

mod emission;
mod flight;
mod inner;
mod landing;
mod measure;
mod outer;
mod rules;
#[cfg(feature = "render")]
mod snapshot;
mod throw;
mod tracing;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

pub use flight::{CONTENTS_LAG, UpperMotion};
pub(crate) use rules::Rules;

use crate::counters::{Counters, Stage, StageTimes};
use crate::flow::FrameMotion;
use crate::granular::Granular;
use crate::heightfield::Heightfield;
use crate::outputs::{ConversionCounts, StepInfo};
use crate::pan::{self, Pan, PanPose};
use crate::particles::{Particle, Particles};
use crate::probability_field::ProbabilityField;
#[cfg(feature = "render")]
use crate::render::TextureSliding;
use crate::scene::{Scene, SceneError};
use crate::table::Table;
use crate::tracer::Tracer;

/// The simulator: a scene's rice in the pan, in the field above it and in
/// flight, advanced by [`Simulator::step`]. Deterministic for a seed, and
/// `Clone` (a clone steps exactly as the original would).
#[derive(Clone)]
pub struct Simulator {
    scene: Scene,
    pan: Pan,
    rules: Rules,
    inner: Heightfield,
    field: Option<ProbabilityField>,
    particles: Option<Particles>,
    upper: Option<UpperMotion>,
    granular: Option<Granular>,
    /// The passive tracer, once marked ([`Simulator::mark_tracer`]).
    tracer: Option<Tracer>,
    #[cfg(feature = "render")]
    texture: Option<TextureSliding>,
    spilled: f64,
    /// Of the spilled rice, what fell onto the table.
    table: Table,
    overflow: f64,
    /// Rice added after the start ([`Simulator::add_particles`], [`Simulator::add_to_pan`]), m³.
    added: f64,
    rng: ChaCha8Rng,
    seed: u64,
    steps: u64,
    pose: PanPose,
    last_pose: Option<PanPose>,
    last_info: StepInfo,
    /// Per conversion region, the fraction of a particle its last steps left over.
    emission_carry: [f64; 6],
    counts: ConversionCounts,
    counters: Counters,
    rejected_poses: u64,
    /// The first particle id made since the last throw (`u64::MAX` before any).
    toss_first_id: u64,
}

impl Simulator {
    /// A simulator for a scene with the rice spread flat in the pan.
    pub fn new(scene: Scene, seed: u64) -> Result<Self, SceneError> {
        let pan = scene.validate()?;
        let rules = Rules::of(scene.model);
        let mut inner = Heightfield::new(&pan, scene.heightfield_cells);
        inner.fill_flat(scene.rice_volume);
        let field = scene.regions.upper.then(|| ProbabilityField::new(&pan, &inner, scene.field_layers));
        let particles = (scene.regions.upper && scene.regions.outer).then(Particles::default);
        let granular = rules.granular_inner.then(|| Granular::new(&pan, &inner));
        let table = Table::new(scene.params.repose_deg);
        let mut sim = Self {
            #[cfg(feature = "render")]
            texture: scene.texture_sliding.then(|| TextureSliding::new(inner.n())),
            scene,
            pan,
            rules,
            inner,
            field,
            particles,
            upper: None,
            granular,
            tracer: None,
            spilled: 0.0,
            table,
            overflow: 0.0,
            added: 0.0,
            rng: ChaCha8Rng::seed_from_u64(seed),
            seed,
            steps: 0,
            pose: PanPose::default(),
            last_pose: None,
            last_info: StepInfo::default(),
            emission_carry: [0.0; 6],
            counts: ConversionCounts::default(),
            counters: Counters::default(),
            rejected_poses: 0,
            toss_first_id: u64::MAX,
        };
        sim.overflow_at_start();
        Ok(sim)
    }

    /// Advances one step of the scene's `dt` with the pan at `pose`. A pose
    /// that is not finite is rejected and the last good one held.
    pub fn step(&mut self, pose: &PanPose) -> StepInfo {
        let pose_rejected = !pose.is_finite();
        if pose_rejected {
            self.rejected_poses += 1;
        } else {
            self.pose = *pose;
        }
        let pose = self.pose;
        let last = self.last_pose.unwrap_or(pose);
        let dt = self.scene.dt;
        let force = pan::force_in_pan(&pose);
        // R(−Δθ): a vector fixed in the world, from the last pan frame to this one
        let counter_rotation = (pose.rotation.inverse() * last.rotation).to_rotation_matrix().into_inner();
        let turned = last.rotation.angle_to(&pose.rotation) > flight::MIN_TURN;
        let tilt_rate = self.tilt_rate(&pose, dt);
        self.last_pose = Some(pose);
        let fresh_after = self.last_particle_id();
        let mut info = StepInfo { force, pose_rejected, ..StepInfo::default() };

        let motion = match self.granular.as_mut() {
            Some(g) => g.motion(force, &pose, dt),
            None => FrameMotion { force, ..FrameMotion::default() },
        };

        self.counters.begin();
        // inner → upper (3.7.3)
        self.traced(|s| s.throw_up_if_leaving(&motion, dt, &pose, &mut info.rethrown));
        self.counters.lap(Stage::Conversions);
        // the rice in the pan (2.2–2.13; the granular model's flow and rim)
        if self.inner.volume() > 0.0 {
            info.inner = self.step_inner(&motion, tilt_rate, &pose);
        }
        self.counters.lap(Stage::Inner);
        // the group in the field (3.16–3.26)
        self.traced(|s| s.move_upper(turned.then_some(&counter_rotation), &pose, force, dt));
        self.counters.lap(Stage::Field);
        // upper → outer (3.7.2), upper → inner (3.7.4)
        self.traced(|s| {
            info.emitted = s.emit_from_regions(&pose);
            if force.z <= 0.0 && !s.rising() {
                s.land(&mut info.landed_from_field);
                info.landed = info.landed_from_field;
            }
            s.flush_dust(force, &pose, &mut info.landed);
        });
        self.counters.lap(Stage::Conversions);
        // the outer particles' flight (3.4–3.5)
        self.traced(|s| s.move_particles(&last, &pose, fresh_after));
        self.counters.lap(Stage::Particles);
        // outer → upper (3.7.1), and onto the rice in the pan
        self.traced(|s| s.absorb_particles(&pose, fresh_after, &mut info.landed));
        self.counters.lap(Stage::Conversions);
        self.counters.end();
        self.steps += 1;
        self.last_info = info;
        info
    }

    /// The scene.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The pan.
    pub fn pan(&self) -> &Pan {
        &self.pan
    }

    /// The rice in the pan (the inner region).
    pub fn heightfield(&self) -> &Heightfield {
        &self.inner
    }

    /// The probability field above the pan, if the scene has one.
    pub fn field(&self) -> Option<&ProbabilityField> {
        self.field.as_ref()
    }

    /// The outer particles in flight (empty without an outer region).
    pub fn particles(&self) -> &[Particle] {
        self.particles.as_ref().map_or(&[], Particles::list)
    }

    /// The spilled rice that fell onto the table at `floor_z`: all of
    /// `spilled` but what a too-full scene overflowed before the first step
    /// and rice spilled where no particle carried it (no outer region, or
    /// a release whose patches held nothing), which is not tracked.
    pub fn table(&self) -> &Table {
        &self.table
    }

    /// Whether the scene has an outer region.
    pub fn has_outer(&self) -> bool {
        self.particles.is_some()
    }

    /// The depth-averaged velocity (m/s, pan frame, horizontal) of the rice in
    /// heightfield cell `c` relative to the pan (granular model; 0 in the
    /// thesis's, whose rice has no velocity of its own).
    pub fn rice_velocity(&self, c: usize) -> nalgebra::Vector2<f64> {
        self.granular.as_ref().map_or(nalgebra::Vector2::zeros(), |g| g.flow().cell_velocity(c))
    }

    /// The group in the field and its motion, while the field holds rice.
    pub fn upper(&self) -> Option<&UpperMotion> {
        self.upper.as_ref()
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Simulation time (s).
    pub fn time(&self) -> f64 {
        self.steps as f64 * self.scene.dt
    }

    /// Conversion counts so far.
    pub fn conversions(&self) -> ConversionCounts {
        self.counts
    }

    /// Poses rejected for not being finite.
    pub fn rejected_poses(&self) -> u64 {
        self.rejected_poses
    }

    /// Turns per-stage timing on or off.
    pub fn set_profiling(&mut self, on: bool) {
        self.counters.set_enabled(on);
    }

    /// The last step's stage times, when profiling.
    pub fn stage_times(&self) -> Option<StageTimes> {
        self.counters.last()
    }

    /// The pan's pose at the last step.
    pub fn pose(&self) -> &PanPose {
        &self.pose
    }

    /// What the last step did.
    pub fn last_step(&self) -> StepInfo {
        self.last_info
    }

    /// The id of the first particle made since the last throw (`u64::MAX`
    /// before any throw).
    pub fn toss_first_particle(&self) -> u64 {
        self.toss_first_id
    }

    /// The id of the last outer particle made (0 before any).
    pub fn last_particle_id(&self) -> u64 {
        self.particles.as_ref().map_or(0, Particles::last_id)
    }

    /// Adds outer particles (rice dropped in from above); nothing without an
    /// outer region.
    pub fn add_particles(&mut self, list: impl IntoIterator<Item = Particle>) {
        self.traced(|s| {
            if let Some(ps) = s.particles.as_mut() {
                for q in list {
                    s.added += q.volume;
                    ps.add(q);
                }
            }
        });
    }

    /// The rice put into the scene (m³): its `rice_volume` and what was
    /// added since. The regions and the spilled rice always hold this.
    pub fn rice_in_scene(&self) -> f64 {
        self.scene.rice_volume + self.added
    }

    /// The largest slope excess (m) of the rice in the pan over the angle
    /// of repose under `force` (pan frame, m/s²) that could still move: 0
    /// when its surface is at rest (always 0 for the thesis's model).
    pub fn slope_excess(&self, force: nalgebra::Vector3<f64>) -> f64 {
        self.granular.as_ref().map_or(0.0, |g| g.slope_excess(&self.inner, force, &self.scene.params))
    }

    /// Gathers all the rice in the pan into one mound at `centre` (pan
    /// frame, m): a partial sphere of base radius `radius` and height
    /// `ratio·radius` (3.103–3.106), holding what the pan held.
    pub fn gather_pan_rice(&mut self, centre: nalgebra::Vector2<f64>, radius: f64, ratio: f64) {
        self.traced(|s| {
            let (_, volume) = s.inner.take_all();
            s.inner.deposit(volume, centre, radius, ratio);
        });
    }

    /// Puts all the pan's rice into the one heightfield cell `cell` (a
    /// column for stability tests); nothing if that cell is not over the bottom.
    pub fn pile_pan_rice_in(&mut self, cell: usize) {
        self.traced(|s| {
            let volume = s.inner.volume();
            s.inner.fill_cell(cell, volume);
        });
    }

    /// Adds `volume` (m³) of rice to the pan as a mound at `centre` (pan
    /// frame) of base radius `radius` and height `ratio·radius`.
    pub fn add_to_pan(&mut self, volume: f64, centre: nalgebra::Vector2<f64>, radius: f64, ratio: f64) {
        self.traced(|s| {
            let before = s.inner.volume();
            s.inner.deposit(volume, centre, radius.max(f64::MIN_POSITIVE), ratio.clamp(f64::MIN_POSITIVE, 1.0));
            s.added += s.inner.volume() - before;
        });
    }
}
