//! The simulator: its state and [`Simulator::step`], the thesis's
//! algorithm stage by stage.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::counters::{Counters, Stage, StageTimes};
use super::granular::Granular;
use super::heightfield::{Heightfield, InnerStep};
use super::hypersurface::{Ellipsoid, Prism};
use super::outputs::{ConversionCounts, Snapshot, StepInfo, Totals};
use super::pan::{self, Pan, PanPose};
use super::particles::{Particle, Particles};
use super::probability_field::ProbabilityField;
use super::rim::Spill;
use super::scene::{Scene, SceneError};
use super::{conversion, hypersurface, probability_field};

/// The upper group's motion state.
#[derive(Debug, Clone, PartialEq)]
pub struct UpperMotion {
    /// The ellipsoidal hypersurface.
    pub ellipsoid: Ellipsoid,
    /// The group's velocity relative to the pan, pan frame, counter-rotated
    /// with the pan so it keeps its world direction (3.21).
    ///
    /// The thesis estimates this from the centroid's step `G_E(t) − G_E(t−1)`
    /// while the ellipsoid is inside and integrates `v_up += F` only once a
    /// prism exists (3.82–3.83). Integrated from the start it has a limit as
    /// `dt → 0` (the centroid estimate does not: the `F/2` term vanishes with
    /// the step) and gives the free-flight parabola; see the report.
    pub velocity: Vector3<f64>,
    /// Prisms laid once the centre left the field (kept until the field is empty).
    pub prisms: Vec<Prism>,
}

/// The simulator.
#[derive(Clone)]
pub struct Simulator {
    scene: Scene,
    pan: Pan,
    /// The inner region.
    pub inner: Heightfield,
    /// The upper region, if the scene has one.
    pub field: Option<ProbabilityField>,
    /// The outer region, if the scene has one.
    pub particles: Option<Particles>,
    /// The upper group's motion, while the field holds rice.
    pub upper: Option<UpperMotion>,
    spilled: f64,
    overflow: f64,
    granular: Option<Granular>,
    rng: ChaCha8Rng,
    seed: u64,
    steps: u64,
    pose: PanPose,
    last_rotation: Option<UnitQuaternion<f64>>,
    counts: ConversionCounts,
    counters: Counters,
    rejected_poses: u64,
}

impl Simulator {
    /// A simulator for a scene with the rice spread flat in the pan.
    pub fn new(scene: Scene, seed: u64) -> Result<Self, SceneError> {
        let pan = scene.validate()?;
        let mut inner = Heightfield::new(&pan, scene.heightfield_cells, scene.texture_sliding);
        inner.fill_flat(scene.rice_volume);
        let field = scene.regions.upper.then(|| ProbabilityField::new(&pan, &inner, scene.field_layers));
        let particles = (scene.regions.upper && scene.regions.outer).then(Particles::default);
        let granular = Granular::for_model(scene.model, &pan, &inner, &scene.params);
        let mut sim = Self {
            scene,
            pan,
            inner,
            field,
            particles,
            upper: None,
            spilled: 0.0,
            overflow: 0.0,
            granular,
            rng: ChaCha8Rng::seed_from_u64(seed),
            seed,
            steps: 0,
            pose: PanPose::default(),
            last_rotation: None,
            counts: ConversionCounts::default(),
            counters: Counters::default(),
            rejected_poses: 0,
        };
        sim.overflow_at_start();
        Ok(sim)
    }

    /// The scene.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The pan.
    pub fn pan(&self) -> &Pan {
        &self.pan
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

    /// Adds outer particles (a scene or test dropping rice from above).
    pub fn add_particles(&mut self, list: impl IntoIterator<Item = Particle>) {
        if let Some(ps) = self.particles.as_mut() {
            ps.list.extend(list);
        }
    }

    /// Volumes per region.
    pub fn totals(&self) -> Totals {
        Totals {
            inner: self.inner.volume,
            upper: self.field.as_ref().map_or(0.0, |f| f.e_up / self.scene.params.delta),
            outer: self.particles.as_ref().map_or(0.0, Particles::volume) + 0.0, // never -0.0
            spilled: self.spilled,
            overflow: self.overflow,
        }
    }

    /// The centre of mass of the rice still in play, world frame.
    pub fn centre_of_mass(&self) -> Option<Vector3<f64>> {
        let r = self.pose.rotation;
        let origin = self.pose.position;
        // the heightfield's moment in the pan frame, turned into the world once
        let (mut w, mut moment) = (0.0, Vector3::zeros());
        let l2 = self.inner.l * self.inner.l;
        for &c in self.inner.inside_cells() {
            let f = self.inner.heights[c];
            if f > 0.0 {
                let m = self.inner.centres[c];
                w += f * l2;
                moment += Vector3::new(m.x, m.y, f / 2.0) * (f * l2);
            }
        }
        let mut s = if w > 0.0 { r * moment + origin * w } else { Vector3::zeros() };
        if let (Some(field), Some(g)) = (&self.field, self.field.as_ref().and_then(ProbabilityField::centroid)) {
            let v = field.e_up / self.scene.params.delta;
            w += v;
            s += (r * g + origin) * v;
        }
        for p in self.particles.iter().flat_map(|ps| ps.list.iter()) {
            w += p.volume;
            s += p.position * p.volume;
        }
        (w > 0.0).then(|| s / w)
    }

    /// Advances one step of `dt` with the pan at `pose`. A pose that is not
    /// finite is rejected and the last good one held.
    pub fn step(&mut self, pose: &PanPose) -> StepInfo {
        let pose_rejected = !pose.is_finite();
        if pose_rejected {
            self.rejected_poses += 1;
        } else {
            self.pose = *pose;
        }
        let pose = self.pose;
        let dt = self.scene.dt;
        let force = pan::force_in_pan(&pose);
        // R(−Δθ): a vector fixed in the world, from the last pan frame to this one.
        let counter_rotation = match self.last_rotation {
            Some(last) => (pose.rotation.inverse() * last).to_rotation_matrix().into_inner(),
            None => Matrix3::identity(),
        };
        let tilt_rate = self.last_rotation.map_or(0.0, |last| last.angle_to(&pose.rotation) / dt);
        self.last_rotation = Some(pose.rotation);
        let mut info = StepInfo { force, pose_rejected, ..StepInfo::default() };

        self.counters.begin();
        let thrown = self.throw_up_if_leaving(force, dt);
        self.counters.lap(Stage::Conversions);
        if !thrown && self.inner.volume > 0.0 {
            info.inner = match self.granular {
                Some(_) => self.step_granular(force, tilt_rate, &pose),
                None => self.inner.step(force.xy(), tilt_rate, dt, &self.scene.params),
            };
        }
        self.counters.lap(Stage::Inner);
        self.move_upper(&counter_rotation, force, dt);
        self.counters.lap(Stage::Field);
        self.emit_from_regions(&pose);
        if force.z <= 0.0 {
            self.land();
        }
        self.flush_dust(force, &pose);
        self.counters.lap(Stage::Conversions);
        if let Some(ps) = self.particles.as_mut() {
            self.spilled += ps.step(dt, self.scene.params.floor_z);
        }
        self.counters.lap(Stage::Particles);
        self.absorb_particles(&pose);
        self.counters.lap(Stage::Conversions);
        self.counters.end();
        self.steps += 1;
        info
    }

    /// Inner → upper (3.7.3, 3.85–3.99): when the field is empty and the
    /// force points away from the bottom, all of `V_c` is written into the
    /// field and an ellipsoid fitted to it.
    fn throw_up_if_leaving(&mut self, force: Vector3<f64>, dt: f64) -> bool {
        let Some(field) = self.field.as_mut() else { return false };
        if !(field.is_empty() && force.z > 0.0 && self.inner.volume > 0.0) {
            return false;
        }
        let p = &self.scene.params;
        let (heights, volume) = self.inner.take_all();
        field.write_columns(&self.inner, &heights, p.delta);
        // exactly V_c·δ moves up
        field.e_up = volume * p.delta;
        field.settle();
        let g = field.centroid().unwrap_or_else(Vector3::zeros);
        let ellipsoid = conversion::fit_heightfield(&self.inner, &heights, g, force, dt, p);
        self.upper = Some(UpperMotion { ellipsoid, velocity: Vector3::zeros(), prisms: Vec::new() });
        self.counts.inner_to_upper += 1;
        true
    }

    /// The upper motion (3.16–3.26): counter-rotate the velocity and the
    /// ellipsoid's basis, advance the centre ballistically (`β` scaled),
    /// resolve collisions with the pan, lay prisms once outside the field,
    /// and relax the field toward the hypersurfaces' cells.
    fn move_upper(&mut self, counter_rotation: &Matrix3<f64>, force: Vector3<f64>, dt: f64) {
        let (Some(field), Some(up)) = (self.field.as_mut(), self.upper.as_mut()) else { return };
        if field.is_empty() {
            self.upper = None;
            return;
        }
        let p = &self.scene.params;
        up.velocity = counter_rotation * up.velocity;
        up.ellipsoid.rotate_basis(counter_rotation);
        let from = up.ellipsoid.centre;
        let to = from + (up.velocity * dt + force * (0.5 * dt * dt)) * p.beta;
        up.velocity += force * dt;
        let (to, contact) = hypersurface::collide(&self.pan, from, to, p.gamma);
        for n in contact.normals.iter().flatten() {
            let into = up.velocity.dot(n);
            if into < 0.0 {
                up.velocity -= n * into;
            }
        }
        up.ellipsoid.centre = to;
        if up.prisms.is_empty() && !field.contains(to) {
            let dir = if (to - from).norm() > 0.0 { to - from } else { up.velocity };
            up.prisms = hypersurface::prisms_for(field, &up.ellipsoid, dir);
        }
        let mut targets = up.ellipsoid.target_cells(field, &self.pan);
        for prism in &up.prisms {
            targets.extend_from_slice(&prism.cells);
        }
        if targets.is_empty() {
            if let Some([i, j, k]) = field.cell_at(to) {
                targets.push(field.index(i, j, k));
            }
        }
        targets.sort_unstable();
        targets.dedup();
        field.relax_toward(&targets, dt, p.frame_time);
    }

    /// Upper → outer (3.7.2, 3.81–3.84): each conversion region's rice
    /// becomes particles moving with the group's velocity plus the pan's.
    fn emit_from_regions(&mut self, pose: &PanPose) {
        let (Some(field), Some(up)) = (self.field.as_mut(), self.upper.as_ref()) else { return };
        let p = &self.scene.params;
        let r = pose.rotation.to_rotation_matrix().into_inner();
        let velocity = r * up.velocity + pose.velocity;
        for face in 0..probability_field::FACES.len() {
            let cells = field.region_cells(face);
            if cells.is_empty() {
                continue;
            }
            let centres: Vec<Vector3<f64>> = cells.iter().map(|&c| field.centre(c)).collect();
            let taken = field.take(&cells);
            match self.particles.as_mut() {
                Some(ps) => {
                    let parts = conversion::split_region(taken, &centres, &mut self.rng, p);
                    self.counts.upper_to_outer += parts.len() as u64;
                    ps.list.extend(parts.into_iter().map(|(at, volume)| {
                        conversion::to_world(at, velocity, volume, p.particle_radius, (&r, pose.position))
                    }));
                }
                None => self.spilled += taken / p.delta,
            }
        }
        if field.is_empty() {
            self.upper = None;
        }
    }

    /// Upper → inner (3.7.4, 3.100–3.106): the expectation at or below the
    /// heightfield's surface lands as a partial-sphere deposit.
    fn land(&mut self) {
        let Some(field) = self.field.as_mut() else { return };
        if field.is_empty() {
            return;
        }
        let p = &self.scene.params;
        if let Some(landing) = conversion::take_landing(field, &self.inner) {
            let r_c = (2.0 * landing.spread).max(p.deposit_min_radius);
            self.inner.deposit(landing.taken / p.delta, landing.centre, r_c, p.deposit_height_ratio);
            self.counts.upper_to_inner += 1;
        }
        if field.is_empty() {
            self.upper = None;
        }
    }

    /// The field's last dust (below [`Params::dust_fraction`] of all the rice) would decay
    /// forever under the exponential relaxation: it lands if the force points
    /// into the pan, else leaves as one last particle (or is spilled).
    fn flush_dust(&mut self, force: Vector3<f64>, pose: &PanPose) {
        let Some(field) = self.field.as_mut() else { return };
        let p = &self.scene.params;
        let total = self.inner.volume
            + field.e_up / p.delta
            + self.particles.as_ref().map_or(0.0, Particles::volume)
            + self.spilled;
        if field.is_empty() || field.e_up / p.delta >= p.dust_fraction * total {
            return;
        }
        let at = field.centroid().unwrap_or_else(Vector3::zeros);
        let dust = field.take_all() / p.delta;
        let velocity = self.upper.take().map_or(Vector3::zeros(), |u| u.velocity);
        if force.z <= 0.0 && !self.inner.inside_cells().is_empty() {
            let centre = self.inner.centroid().unwrap_or(at.xy());
            self.inner.deposit(dust, centre, p.deposit_min_radius, p.deposit_height_ratio);
        } else if let Some(ps) = self.particles.as_mut() {
            let r = pose.rotation.to_rotation_matrix().into_inner();
            ps.list.push(conversion::to_world(
                at,
                r * velocity + pose.velocity,
                dust,
                p.particle_radius,
                (&r, pose.position),
            ));
        } else {
            self.spilled += dust;
        }
    }

    /// Outer → upper (3.7.1, 3.37–3.80): particles inside the field's
    /// interior join the upper rice. Into an empty field they make a fitted
    /// ellipsoid moving with their mean velocity (3.80). Into a field that
    /// already holds rice (the thesis leaves them flying, so they would fall
    /// through the pan) they are added where they are, and the group's
    /// velocity becomes the mass-weighted mean.
    fn absorb_particles(&mut self, pose: &PanPose) {
        let (Some(field), Some(ps)) = (self.field.as_mut(), self.particles.as_mut()) else { return };
        let r = pose.rotation;
        let to_pan = |x: Vector3<f64>| r.inverse_transform_vector(&(x - pose.position));
        // granular: rice beside the pan (spilled over its rim) is caught only over the bottom
        let caught = |q: &Particle| {
            let at = to_pan(q.position);
            field.in_interior(at) && (self.granular.is_none() || self.pan.contains(at.xy()))
        };
        let (entering, flying): (Vec<Particle>, Vec<Particle>) = ps.list.drain(..).partition(caught);
        ps.list = flying;
        if entering.is_empty() {
            return;
        }
        let p = &self.scene.params;
        let centres: Vec<Vector3<f64>> = entering.iter().map(|q| to_pan(q.position)).collect();
        let velocities: Vec<Vector3<f64>> =
            entering.iter().map(|q| r.inverse_transform_vector(&(q.velocity - pose.velocity))).collect();
        let amount: f64 = entering.iter().map(|q| q.volume * p.delta).sum();
        let mean_v = velocities.iter().zip(&entering).map(|(v, q)| v * q.volume).sum::<Vector3<f64>>()
            / entering.iter().map(|q| q.volume).sum::<f64>();
        self.counts.outer_to_upper += entering.len() as u64;
        match self.upper.as_mut().filter(|_| !field.is_empty()) {
            Some(up) => {
                let before = field.e_up;
                for (c, q) in centres.iter().zip(&entering) {
                    if let Some([i, j, k]) = field.cell_at(*c) {
                        field.add(field.index(i, j, k), q.volume * p.delta);
                    }
                }
                up.velocity = (up.velocity * before + mean_v * amount) / (before + amount);
            }
            None => {
                let radii: Vec<f64> = entering.iter().map(|q| q.radius).collect();
                let up_dir = r.inverse_transform_vector(&Vector3::z());
                let ellipsoid = conversion::fit_particles(&centres, &radii, up_dir, p, field.l);
                let mut cells = ellipsoid.target_cells(field, &self.pan);
                if cells.is_empty() {
                    cells = centres
                        .iter()
                        .filter_map(|c| field.cell_at(*c))
                        .map(|[i, j, k]| field.index(i, j, k))
                        .collect();
                }
                let each = amount / cells.len().max(1) as f64;
                for c in cells {
                    field.add(c, each);
                }
                self.upper = Some(UpperMotion { ellipsoid, velocity: mean_v, prisms: Vec::new() });
            }
        }
    }

    /// The probability field, for the debug layers (the viewer asks for it
    /// only while one is shown: it is a copy).
    pub fn field(&self) -> Option<&ProbabilityField> {
        self.field.as_ref()
    }

    /// What the viewer draws now. Random draws for the drawn heights and
    /// volumes come from a generator seeded by the seed and the step, so
    /// taking snapshots never changes the simulation.
    pub fn snapshot(&self) -> Snapshot {
        let p = &self.scene.params;
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed ^ self.steps.wrapping_mul(0x9E37_79B9_7F4A_7C15));
        let drawn_heights = self.inner.drawn_heights(&mut rng, p.alpha);
        let field_cells = self.field.as_ref().map_or_else(Vec::new, |f| {
            f.drawn_volumes(&mut rng, p.detail, p.delta).into_iter().map(|(c, v)| (f.centre(c), v)).collect()
        });
        Snapshot {
            step: self.steps,
            t: self.time(),
            pose: self.pose,
            pan: (self.pan.polygon.clone(), self.pan.height),
            grid: (self.inner.n, self.inner.l),
            heights: self.inner.heights.clone(),
            drawn_heights,
            inside: self.inner.inside.clone(),
            texture_offsets: self.inner.texture.as_ref().map(|t| t.offsets.clone()),
            field_cells,
            particles: self.particles.as_ref().map_or_else(Vec::new, |ps| ps.list.clone()),
            totals: self.totals(),
            ellipsoid: self.upper.as_ref().map(|u| u.ellipsoid),
            prisms: self.upper.as_ref().map_or_else(Vec::new, |u| u.prisms.clone()),
        }
    }
}

/// The granular model's steps (see [`granular`]).
impl Simulator {
    /// The rice a scene puts in beyond what the pan holds (no column above
    /// the wall) leaves before the first step, counted as spilled and as
    /// [`Totals::overflow`].
    fn overflow_at_start(&mut self) {
        let Some(g) = self.granular.as_ref() else { return };
        let spilled: f64 = g.spill(&mut self.inner, None).iter().map(|s| s.volume).sum();
        self.spilled += spilled;
        self.overflow += spilled;
    }

    /// One granular step inside the pan: the lattice model in metres, the
    /// angle of repose, then the rice over the rim leaves as particles.
    fn step_granular(&mut self, force: Vector3<f64>, tilt_rate: f64, pose: &PanPose) -> InnerStep {
        let Some(g) = self.granular.as_mut() else { return InnerStep::default() };
        let (info, spills) = g.step(&mut self.inner, force, tilt_rate, self.scene.dt, &self.scene.params);
        self.release(&spills, pose);
        info
    }

    /// Spilled rice becomes outer particles just outside the rim, moving
    /// with the pan plus the spill speed outward; without an outer region it
    /// counts as spilled at once.
    fn release(&mut self, spills: &[Spill], pose: &PanPose) {
        let p = &self.scene.params;
        let Some(ps) = self.particles.as_mut() else {
            self.spilled += spills.iter().map(|s| s.volume).sum::<f64>();
            return;
        };
        let r = pose.rotation.to_rotation_matrix().into_inner();
        for s in spills {
            // the clump's centre one radius beyond the wall and above the rim
            let at = s.at + s.outward * p.particle_radius + Vector3::new(0.0, 0.0, p.particle_radius);
            let velocity = r * (s.outward * p.spill_speed) + pose.velocity;
            let q: Particle = conversion::to_world(at, velocity, s.volume, p.particle_radius, (&r, pose.position));
            ps.list.push(q);
        }
    }
}
