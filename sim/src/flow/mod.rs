//! The rice in the pan as a depth-averaged granular flow (granular model):
//! the depth `h` of each heightfield cell and the depth-averaged velocity on
//! the faces between cells (a staggered grid), after Savage & Hutter (J.
//! Fluid Mech. 199, 1989) with the bed's curvature after Gray, Wieland &
//! Hutter (Proc. R. Soc. A 455, 1999). The thesis's lattice model has no
//! velocity of its own; this replaces it (and the angle-of-repose rule) in
//! the granular model.
//!
//! Per face, the rice moves along the bed `b` (normal `n`) under the force
//! per unit mass in the pan's frame `F` (gravity, the pan's inertial force,
//! and its rotation's: Euler, centrifugal, Coriolis):
//! - the bed's normal load `N = −F·n + c`, with `c = uᵀ∇∇b u/√(1+|∇b|²)`
//!   the push the curved bed gives rice moving along it;
//! - the horizontal acceleration `F_t,xy − c ∇b/√(1+|∇b|²) − k N ∇h/(1+|∇b|²)`,
//!   `F_t` the part of `F` along the bed, the last term the earth pressure of
//!   the depth `h` with `k = tan δ / tan φ`, so that a pile at rest stands at
//!   the angle of repose φ; on a bed weaker than the rice (δ < φ), where
//!   the surface stands steeper than φ the rice also fails within itself,
//!   sliding down its surface against the friction `tan φ`, so no rest
//!   state on a sloping bed stands steeper than φ between neighbours along
//!   the axes (the force's pan-frame part: not its turn's);
//! - Coulomb friction at the bed, `μ = tan δ` (the bed's friction angle),
//!   taking up to `μ N dt` of the speed along the bed and never reversing it:
//!   a layer at rest on a slope below δ stays exactly, one on a slope
//!   steeper than δ accelerates at `g(sin θ − tan δ cos θ)`;
//! - upwind advection of the velocity;
//! - mass moved by upwind fluxes, limited so that no cell gives more than it
//!   holds: the volume is conserved to rounding and no depth is negative.
//!
//! Explicit, so a step is cut into sub-steps under a CFL bound (`|u| + √(N h)`).

mod faces;
mod pass;
mod stills;

use nalgebra::{Vector2, Vector3};

use crate::heightfield::Heightfield;
use crate::pan::Pan;
use crate::params::Params;
use crate::repose::SlopeLimits;
use faces::{Face, FaceKind, NONE, build};
use stills::Stills;

/// Depths at or below this (m) count as dry: no velocity is kept there.
const DRY: f64 = 1e-12;

/// Speeds below this (m/s) count as rest: a grain would take half a minute
/// to move its own size (0.1 mm/s).
const REST: f64 = 1e-4;

/// The CFL number of a sub-step: `dt_sub (|u| + √(N h)) / l` at most this.
const CFL: f64 = 0.45;

/// The most sub-steps one step takes; past it the last sub-step is longer
/// than the CFL bound (counted in [`FlowStep::capped`]).
const MAX_SUBSTEPS: usize = 400;

/// The pan's motion as the rice feels it, in the pan's frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FrameMotion {
    /// Gravity less the pan's translational acceleration (m/s², pan frame).
    pub force: Vector3<f64>,
    /// The pan's angular velocity (rad/s, pan frame).
    pub omega: Vector3<f64>,
    /// The pan's angular acceleration (rad/s², pan frame).
    pub alpha: Vector3<f64>,
}

impl FrameMotion {
    /// The force per unit mass (m/s²) on rice at `r` moving at `v` (pan
    /// frame): `F − α×r − ω×(ω×r) − 2ω×v`.
    pub fn at(&self, r: Vector3<f64>, v: Vector3<f64>) -> Vector3<f64> {
        let w = self.omega;
        self.force - self.alpha.cross(&r) - w.cross(&w.cross(&r)) - 2.0 * w.cross(&v)
    }

    /// [`FrameMotion::at`] for rice at rest at `r`: `F − α×r − ω×(ω×r)`.
    pub fn at_rest(&self, r: Vector3<f64>) -> Vector3<f64> {
        let w = self.omega;
        self.force - self.alpha.cross(&r) - w.cross(&w.cross(&r))
    }
}

/// Rice leaving over a wok's lip in one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LipOutflow {
    /// Where it leaves (pan frame, m): at the lip, the rice's mid-depth.
    pub at: Vector3<f64>,
    /// Its velocity relative to the pan (pan frame, m/s), along the bowl.
    pub velocity: Vector3<f64>,
    /// Volume (m³).
    pub volume: f64,
}

/// What one step of the flow did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FlowStep {
    /// Sub-steps taken.
    pub substeps: usize,
    /// The step needed more than [`MAX_SUBSTEPS`] sub-steps.
    pub capped: bool,
    /// The fastest rice (m/s, horizontal).
    pub max_speed: f64,
}

/// The flow's state over one heightfield: the velocities on its faces.
#[derive(Debug, Clone, PartialEq)]
pub struct Flow {
    faces: Vec<Face>,
    /// Face velocity along its axis (m/s, pan frame, horizontal).
    velocity: Vec<f64>,
    /// Per cell, its faces: −x, +x, −y, +y (`NONE` where there is none).
    cell_faces: Vec<[u32; 4]>,
    l: f64,
    /// Whether the bed is a wok's bowl (its friction, [`Params::bed_friction_in`]).
    bowl: bool,
    /// Scratch: the next velocities, the volumes through the faces, per-cell outflow.
    next: Vec<f64>,
    moved: Vec<f64>,
    out: Vec<f64>,
    /// Scratch: per cell, the depth's slope along x and y (central differences).
    slopes: Vec<[f64; 2]>,
    /// Scratch: per cell, its tracer's share at the sub-step's start.
    share: Vec<f64>,
    /// Per cell, the cells its depth's slope is taken over (−x, +x, −y, +y).
    slope_cells: Vec<[u32; 4]>,
    /// Whether the last step ended with every face at rest.
    at_rest: bool,
    /// The fastest face (m/s) after the last [`Flow::accelerate`], while
    /// nothing else changed the velocities.
    fastest: Option<f64>,
    /// While the rice lies still: how far each face is from starting to move.
    rest: Option<Rest>,
    /// While some of it moves: the faces found at rest.
    stills: Stills,
}

/// How much the force on rice at rest changes from one motion to another,
/// at a distance `r` from the pan's origin at most
/// `|ΔF| + (|Δα| + |Δω| (|ω| + |ω'|)) r`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Change {
    /// `|ΔF|` (m/s²).
    force: f64,
    /// `|Δα| + |Δω| (|ω| + |ω'|)` (1/s²).
    per_metre: f64,
}

impl Change {
    /// From motion `o` to `m`.
    fn between(o: &FrameMotion, m: &FrameMotion) -> Self {
        let turn = (m.omega - o.omega).norm() * (m.omega.norm() + o.omega.norm());
        Self { force: (m.force - o.force).norm(), per_metre: (m.alpha - o.alpha).norm() + turn }
    }

    /// A bound (m/s²) on the change for rice within `reach` (m) of the origin, rounded up.
    fn bound(self, reach: f64) -> f64 {
        (self.force + self.per_metre * reach) * (1.0 + 1e-9) + 1e-12
    }
}

/// The bed at rest, found by a pass over every face from velocities all
/// zero under the motion `motion`: per face, how much the force on its rice
/// (m/s²) may change from `motion`'s before it could move at all. While the
/// heights stay the same bit for bit and the velocities zero, a later pass
/// evaluates only the faces whose margin the motion's change may have used
/// up; every other face would give exactly zero, as it did.
#[derive(Debug, Clone, PartialEq)]
struct Rest {
    motion: FrameMotion,
    /// The step and the friction it was found with.
    dt: f64,
    friction: (f64, f64),
    /// The heights it was found at.
    heights: Vec<f64>,
    /// Per face, the change of force (m/s²) it stays at rest under.
    slack: Vec<f64>,
    /// The farthest a face's rice is from the pan's origin (m).
    reach: f64,
}

impl Rest {
    /// Whether it still holds for `hf` at step `dt` with `friction`.
    fn holds(&self, hf: &Heightfield, dt: f64, friction: (f64, f64)) -> bool {
        self.dt == dt
            && self.friction == friction
            && self.heights.len() == hf.heights.len()
            && self.heights.iter().zip(&hf.heights).all(|(a, b)| a.to_bits() == b.to_bits())
    }

    /// A bound (m/s²) on how much the force on rice at rest within
    /// [`Rest::reach`] of the origin changed from this motion's to `m`'s ([`Change`]).
    fn change(&self, m: &FrameMotion) -> f64 {
        Change::between(&self.motion, m).bound(self.reach)
    }
}

/// What a face at rest gives in the pass that finds [`Rest`]: how much the
/// force may change before it could move.
#[derive(Debug, Clone, Copy)]
struct Margin {
    /// The speed along the bed one sub-step of the force would give, over
    /// the sub-step (m/s²), friction aside.
    push: f64,
    /// `μ N` (m/s², 0 without a load).
    hold: f64,
    /// The normal load `N` (m/s²).
    load: f64,
    /// How fast `push − hold` can grow with the force: `√(1+|∇b|²)(1 + k|∇h|) + μ`.
    rate: f64,
}

impl Margin {
    /// The change of force (m/s²) under which the face stays at rest in
    /// steps of `dt`: the speed it gets stays below [`REST`] (friction
    /// holds, or what it leaves is less).
    fn slack(&self, dt: f64) -> f64 {
        let limit = REST / dt * (1.0 - 1e-6);
        let slop = 1e-9 * (self.push + self.hold + 1.0);
        let free = (limit - slop - self.push) / self.rate;
        if self.load > 0.0 {
            let held = ((limit - slop - (self.push - self.hold)) / self.rate).min(self.load);
            held.max(free)
        } else {
            free
        }
    }
}

/// Sectors the lip's outflow is gathered into per step.
pub const LIP_SECTORS: usize = 16;

impl Flow {
    /// At rest, over `hf`'s cells in `pan`.
    pub fn new(pan: &Pan, hf: &Heightfield) -> Self {
        let (faces, cell_faces) = build(pan, hf);
        let count = faces.len();
        let stills = Stills::new(&faces, hf);
        let slope_cells = faces::slope_neighbours(&faces, &cell_faces);
        Self {
            faces,
            velocity: vec![0.0; count],
            cell_faces,
            l: hf.l,
            bowl: pan.bowl().is_some(),
            next: vec![0.0; count],
            moved: vec![0.0; count],
            out: vec![0.0; hf.heights.len()],
            slopes: vec![[0.0; 2]; hf.heights.len()],
            share: Vec::new(),
            slope_cells,
            at_rest: true,
            fastest: Some(0.0),
            rest: None,
            stills,
        }
    }

    /// The depth-averaged velocity of cell `c` (m/s, pan frame, horizontal):
    /// the mean of its faces'.
    pub fn cell_velocity(&self, c: usize) -> Vector2<f64> {
        let f = self.cell_faces[c];
        let v = |k: usize| if f[k] == NONE { 0.0 } else { self.velocity[f[k] as usize] };
        Vector2::new(0.5 * (v(0) + v(1)), 0.5 * (v(2) + v(3)))
    }

    /// Whether every face is at rest (no velocity anywhere).
    pub fn is_still(&self) -> bool {
        self.at_rest
    }

    /// Stops all motion (the rice left the pan, or a new pile is laid).
    pub fn stop(&mut self) {
        self.velocity.iter_mut().for_each(|v| *v = 0.0);
        self.at_rest = true;
        self.fastest = Some(0.0);
        self.rest = None;
    }

    /// Rice of `volume` (m³) arriving in cell `c` with horizontal velocity
    /// `v` (pan frame) after the cell held `before` (m³): its faces take the
    /// mass-weighted mean of their velocity and `v`'s part along them.
    pub fn absorb(&mut self, c: usize, before: f64, volume: f64, v: Vector2<f64>) {
        if volume.is_nan() || volume <= 0.0 || c >= self.cell_faces.len() {
            return;
        }
        let w = volume / (before.max(0.0) + volume);
        for (k, &f) in self.cell_faces[c].iter().enumerate() {
            if f != NONE && self.faces[f as usize].kind.moves() {
                let along = if k < 2 { v.x } else { v.y };
                let u = &mut self.velocity[f as usize];
                *u += (along - *u) * w;
            }
        }
        self.at_rest = false;
        self.fastest = None;
        self.rest = None;
    }

    /// One step of `dt` (s): the heights of `hf` flow under `motion`; what
    /// leaves over a wok's lip is taken out of `hf` and returned.
    pub fn step(
        &mut self,
        hf: &mut Heightfield,
        motion: &FrameMotion,
        dt: f64,
        p: &Params,
    ) -> (FlowStep, Vec<LipOutflow>) {
        let (info, lip, _) = self.step_carrying(hf, motion, dt, p, None);
        (info, lip)
    }

    /// [`Flow::step`], carrying a passive `tracer` (m³ per cell) with the
    /// rice's fluxes; also returns the tracer that left over the lip (m³).
    pub fn step_carrying(
        &mut self,
        hf: &mut Heightfield,
        motion: &FrameMotion,
        dt: f64,
        p: &Params,
        mut tracer: Option<&mut [f64]>,
    ) -> (FlowStep, Vec<LipOutflow>, f64) {
        let mut lip_tracer = 0.0;
        let mut info = FlowStep::default();
        let mut lip = [(0.0, Vector3::zeros(), Vector3::zeros()); LIP_SECTORS];
        if hf.volume <= 0.0 {
            self.stop();
            return (info, Vec::new(), 0.0);
        }
        let friction = (p.bed_friction_in(self.bowl).to_radians().tan(), p.repose_deg.to_radians().tan());
        let mut left = dt;
        let mut moved = false;
        self.stills.new_step();
        while left > 0.0 {
            let bound = self.stable_step(hf, motion);
            let sub = if info.substeps + 1 >= MAX_SUBSTEPS { left } else { left.min(bound) };
            // take the last bit whole rather than leave a sliver
            let sub = if left - sub < 1e-9 * dt { left } else { sub };
            info.capped |= sub > bound * (1.0 + 1e-9);
            let moving = self.accelerate(hf, motion, sub, dt, friction, p.threads);
            if !moving && self.at_rest {
                // nothing moves, and nothing would start to: the rest of the step is the same
                break;
            }
            self.at_rest = !moving;
            moved |= moving;
            lip_tracer += self.transport(hf, sub, &mut lip, tracer.as_deref_mut());
            info.substeps += 1;
            left -= sub;
        }
        self.stills.end(hf);
        info.max_speed = self.fastest();
        let outflow: Vec<LipOutflow> = lip
            .iter()
            .filter(|s| s.0 > 0.0)
            .map(|&(v, at, vel)| LipOutflow { at: at / v, velocity: vel / v, volume: v })
            .collect();
        let gone: f64 = outflow.iter().map(|o| o.volume).sum();
        if gone > 0.0 {
            hf.remove_volume(gone);
        } else if moved {
            hf.restore_volume();
        }
        if let Some(t) = tracer {
            let l2 = hf.l * hf.l;
            let held: Vec<f64> = hf.heights.iter().map(|h| h * l2).collect();
            crate::tracer::bound(t, &held);
        }
        (info, outflow, lip_tracer)
    }

    /// The longest sub-step (s) the CFL bound allows now.
    fn stable_step(&self, hf: &Heightfield, motion: &FrameMotion) -> f64 {
        let load = motion.force.norm() + motion.omega.norm_squared() * 0.5 + motion.alpha.norm() * 0.5;
        let deepest = hf.heights.iter().copied().fold(0.0, f64::max);
        let speed = self.fastest() + (load * deepest).sqrt() + 1e-9;
        CFL * self.l / speed
    }

    /// The fastest face (m/s).
    fn fastest(&self) -> f64 {
        self.fastest.unwrap_or_else(|| self.velocity.iter().fold(0.0f64, |m, v| m.max(v.abs())))
    }

    /// The faces' velocities after `dt` (Jacobi: every face from the same
    /// state); returns whether any face moves. While the rice lies still as
    /// at the last pass ([`Rest`]), only the faces whose margin the motion's
    /// change may have used up are evaluated: the others give zero, as a
    /// full pass would. `step` is the whole step, for the margins.
    #[allow(clippy::too_many_arguments)]
    fn accelerate(
        &mut self,
        hf: &Heightfield,
        motion: &FrameMotion,
        dt: f64,
        step: f64,
        friction: (f64, f64),
        threads: usize,
    ) -> bool {
        let (mu, mu_repose) = friction;
        // k = tan δ / tan φ: a pile on a level bed stands at the angle of repose
        let pressure = mu / mu_repose;
        let mut rest = self.rest.take().filter(|r| self.at_rest && r.holds(hf, step, friction));
        let change = rest.as_ref().map(|r| r.change(motion));
        if rest.is_none() {
            // the heights may have changed since the slopes were taken
            self.depth_slopes(&hf.heights);
        }
        // a pass from velocities all zero finds every face's margin
        let mut found = (self.at_rest && rest.is_none()).then(|| vec![f64::INFINITY; self.faces.len()]);
        // while rice moves, the faces found at rest are passed over while they stay so
        let stills = self.stills.before_pass(hf, motion, (step, friction), found.is_none() && rest.is_none());
        let (view, still_faces) = self.stills.parts(&self.slope_cells);
        // a bed weaker than the rice: where the rice fails within itself
        // (with the force off the bottom no surface is steeper, but the
        // margins at rest still take both ways of moving)
        let failing = (mu < mu_repose).then(|| {
            let free = (f64::NEG_INFINITY, f64::INFINITY);
            let rise = SlopeLimits::new(motion.force, mu_repose.atan(), self.l)
                .map_or([free; 2], |lim| [lim.rise[0], lim.rise[1]]);
            pass::Failing { rise, mu: mu_repose }
        });
        let pass = pass::Pass {
            faces: &self.faces,
            velocity: &self.velocity,
            slopes: &self.slopes,
            heights: &hf.heights,
            beds: &hf.bed,
            l: self.l,
            motion,
            pressure,
            mu,
            failing,
            dt,
            step,
            change,
            stills: stills.then_some(view),
        };
        let out = pass::Out {
            next: &mut self.next,
            found: found.as_deref_mut(),
            slack: rest.as_mut().map(|r| &mut r.slack[..]),
            still: stills.then_some(still_faces),
        };
        let pass::Tally { reach, evaluated, moving, fastest, resting, passed } = pass.run(threads, out);
        self.stills.after_pass(self.faces.len(), resting, passed);
        std::mem::swap(&mut self.velocity, &mut self.next);
        self.fastest = Some(fastest);
        if moving {
            return true;
        }
        if let Some(slack) = found {
            // a pass from rest that found it at rest: the margins hold from now on
            let mut r = rest.unwrap_or_else(|| Rest {
                motion: *motion,
                dt: step,
                friction,
                heights: Vec::new(),
                slack: Vec::new(),
                reach: 0.0,
            });
            r.heights.clear();
            r.heights.extend_from_slice(&hf.heights);
            (r.motion, r.dt, r.friction, r.slack, r.reach) = (*motion, step, friction, slack, reach);
            self.rest = Some(r);
        } else if rest.is_some() && evaluated * 8 <= self.faces.len() {
            // still few faces near moving: keep the margins
            self.rest = rest;
        }
        false
    }

    /// Each cell's depth slope along x and y: the central difference over
    /// its neighbours across open faces (one-sided beside a wall, 0 alone).
    fn depth_slopes(&mut self, h: &[f64]) {
        let l = self.l;
        for (c, nb) in self.slope_cells.iter().enumerate() {
            for axis in 0..2 {
                let (a, b) = (nb[2 * axis], nb[2 * axis + 1]);
                self.slopes[c][axis] = match (a != NONE, b != NONE) {
                    (true, true) => (h[b as usize] - h[a as usize]) / (2.0 * l),
                    (true, false) => (h[c] - h[a as usize]) / l,
                    (false, true) => (h[b as usize] - h[c]) / l,
                    (false, false) => 0.0,
                };
            }
        }
    }

    /// Moves the rice through the faces over `dt`: upwind volumes, each
    /// cell's outflow limited to what it holds; a lip's outflow is gathered
    /// by sector; `tracer` goes with the rice at its upwind cell's share.
    /// Returns the tracer that left over the lip (m³).
    fn transport(
        &mut self,
        hf: &mut Heightfield,
        dt: f64,
        lip: &mut [(f64, Vector3<f64>, Vector3<f64>); LIP_SECTORS],
        mut tracer: Option<&mut [f64]>,
    ) -> f64 {
        let l = self.l;
        let h = &mut hf.heights;
        self.out.iter_mut().for_each(|o| *o = 0.0);
        for (k, face) in self.faces.iter().enumerate() {
            let u = self.velocity[k];
            let (from, to) = if u > 0.0 { (face.lo, face.hi) } else { (face.hi, face.lo) };
            if u == 0.0 || from == NONE {
                self.moved[k] = 0.0;
                continue;
            }
            // the depth at the face: the upwind cell's, with its slope limited
            // (minmod) toward the face (second order where the depth is smooth)
            let hf_up = h[from as usize];
            let behind = face.behind[if u > 0.0 { 0 } else { 1 }];
            let depth = if behind != NONE && to != NONE {
                hf_up + 0.5 * minmod(hf_up - h[behind as usize], h[to as usize] - hf_up)
            } else {
                hf_up
            };
            let v = u.abs() * depth.max(0.0) * l * dt;
            self.moved[k] = v;
            self.out[from as usize] += v;
        }
        // no cell gives more than it holds
        for (c, o) in self.out.iter_mut().enumerate() {
            let held = h[c] * l * l;
            *o = if *o > held { held / *o } else { 1.0 };
        }
        if let Some(t) = tracer.as_deref() {
            crate::tracer::shares(t, h.iter().map(|d| d * l * l), &mut self.share);
        }
        let mut lip_tracer = 0.0;
        for (k, face) in self.faces.iter().enumerate() {
            let v = self.moved[k];
            if v == 0.0 {
                continue;
            }
            let u = self.velocity[k];
            let (from, to) = if u > 0.0 { (face.lo, face.hi) } else { (face.hi, face.lo) };
            let v = v * self.out[from as usize];
            if let Some(t) = tracer.as_deref_mut() {
                lip_tracer +=
                    crate::tracer::carry(t, &self.share, from as usize, (to != NONE).then_some(to as usize), v);
            }
            h[from as usize] = (h[from as usize] - v / (l * l)).max(0.0);
            if to != NONE {
                h[to as usize] += v / (l * l);
            } else if let FaceKind::Lip { sector, .. } = face.kind {
                let s = &mut lip[usize::from(sector)];
                let mut vel = Vector2::zeros();
                vel[face.axis] = u;
                let climb = face.bed_gradient.dot(&vel);
                s.0 += v;
                s.1 += Vector3::new(face.at.x, face.at.y, face.bed) * v;
                s.2 += Vector3::new(vel.x, vel.y, climb) * v;
            }
        }
        self.stills.stamp(&self.faces, &self.moved);
        lip_tracer
    }
}

/// The velocity after `dt` of the rice at face `face` (at `at`, moving at
/// `vel`, its depth's gradient `depth_slope`) sliding on the bed with
/// friction `mu` and earth pressure `k`.
#[allow(clippy::too_many_arguments)]
fn yielding(
    motion: &FrameMotion,
    face: &Face,
    at: Vector3<f64>,
    vel: Vector2<f64>,
    depth_slope: Vector2<f64>,
    k: f64,
    mu: f64,
    advect: Vector2<f64>,
    dt: f64,
) -> Vector2<f64> {
    let slope = face.bed_gradient;
    let (root, normal) = (face.root, face.normal);
    let force = motion.at(at, Vector3::new(vel.x, vel.y, slope.dot(&vel)));
    let f_n = force.dot(&normal);
    let tangential = force - normal * f_n;
    // the push the curved bed gives rice moving along it (0 over `root` is itself)
    let bend = (vel.transpose() * face.hessian * vel)[(0, 0)];
    let bend = if bend == 0.0 { bend } else { bend / root };
    let load = -f_n + bend;
    let mut accel = tangential.xy() - slope * (if bend == 0.0 { bend } else { bend / root }) + advect;
    if load > 0.0 {
        // the earth pressure: the depth's gradient pressed by the normal load
        accel -= depth_slope * (k * load / face.one_s2);
    }
    let next = vel + accel * dt;
    if load > 0.0 {
        let speed = (next.norm_squared() + slope.dot(&next).powi(2)).sqrt();
        return friction(next, speed, mu * load * dt);
    }
    next
}

/// [`yielding`] for rice at rest at the face (no velocity there or around
/// it: no advection, no bend, no Coriolis force), with the face's margin.
fn starting(
    motion: &FrameMotion,
    face: &Face,
    at: Vector3<f64>,
    depth_slope: Vector2<f64>,
    k: f64,
    mu: f64,
    dt: f64,
) -> (Vector2<f64>, Margin) {
    let slope = face.bed_gradient;
    let normal = face.normal;
    let force = motion.at_rest(at);
    let f_n = force.dot(&normal);
    let tangential = force - normal * f_n;
    let load = -f_n;
    let mut accel = tangential.xy();
    if load > 0.0 {
        accel -= depth_slope * (k * load / face.one_s2);
    }
    let next = accel * dt;
    let speed = (next.norm_squared() + slope.dot(&next).powi(2)).sqrt();
    let hold = if load > 0.0 { mu * load } else { 0.0 };
    let rate = face.root * (1.0 + k * depth_slope.norm()) + mu;
    let margin = Margin { push: speed / dt, hold, load, rate };
    (if load > 0.0 { friction(next, speed, mu * load * dt) } else { next }, margin)
}

/// Coulomb friction along the motion on the bed, taking up to `held` (m/s)
/// of the velocity `next` (its speed along the bed `speed`), never reversing it.
fn friction(next: Vector2<f64>, speed: f64, held: f64) -> Vector2<f64> {
    if speed > 0.0 && held < speed {
        next * (1.0 - held / speed).max(0.0)
    } else {
        // held ≥ speed: all of it (the quotient is at least 1)
        next * 0.0
    }
}

/// `minmod(a, b)`: the smaller slope when both have one sign, else 0.
fn minmod(a: f64, b: f64) -> f64 {
    if a * b <= 0.0 {
        0.0
    } else if a.abs() < b.abs() {
        a
    } else {
        b
    }
}

/// The upwind advection `−(u·∇)u` of face `face`'s velocity along its axis,
/// from the faces beside it that carry rice; a missing or closed neighbour
/// counts as the same velocity (no gradient from a wall or a dry cell).
fn advection(velocity: &[f64], face: &Face, vel: Vector2<f64>, l: f64) -> Vector2<f64> {
    let (along, across) = (face.axis, 1 - face.axis);
    let u = velocity[face.index as usize];
    let neighbour = |f: u32| if f == NONE { u } else { velocity[f as usize] };
    let d_along = if vel[along] > 0.0 { u - neighbour(face.along[0]) } else { neighbour(face.along[1]) - u };
    let d_across = if vel[across] > 0.0 { u - neighbour(face.side[0]) } else { neighbour(face.side[1]) - u };
    let mut a = Vector2::zeros();
    let rate = -(vel[along] * d_along + vel[across] * d_across);
    // 0 over `l` is itself
    a[along] = if rate == 0.0 { rate } else { rate / l };
    a
}

#[cfg(test)]
mod tests;
