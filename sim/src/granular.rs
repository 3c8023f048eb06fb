//! The granular model inside the pan ([`Model::Granular`](crate::Model::Granular)):
//! the rice flows ([`flow`](crate::flow)) under the pan's translation and
//! rotation; a flat pan's rim lets what stands above it over
//! ([`rim`](super::rim)), a wok's lip lets the rice that reaches it leave.

use nalgebra::{Matrix2, Vector2, Vector3};

use crate::flow::{FlowStep, FrameMotion, LipOutflow};
use crate::heightfield::Heightfield;
use crate::pan::{Pan, PanPose};
use crate::params::Params;
use crate::repose::{Repose, SlopeLimits};
use crate::rim::{Rim, Spill};
use crate::tracer::{self, Outflow};

pub use crate::flow::Flow;

/// The granular rules for one pan and grid, and the flow's state.
#[derive(Debug, Clone, PartialEq)]
pub struct Granular {
    flow: Flow,
    /// A flat pan's rim (`None` in a wok).
    rim: Option<Rim>,
    /// The neighbour pairs the rest shape is measured on.
    repose: Repose,
    /// Per cell, the bed under its centre.
    bed: Vec<CellBed>,
    /// The pan's angular velocity at the last step (rad/s, world).
    omega: Option<Vector3<f64>>,
    /// Per cell, the bed's normal load at the last step (m/s²; NaN before
    /// the first): where it has just turned negative, the rice left the bed
    /// within the step, at the instant found by interpolation.
    load: Vec<f64>,
}

/// The bed under a cell's centre.
#[derive(Debug, Clone, PartialEq)]
struct CellBed {
    /// Its gradient.
    grad: Vector2<f64>,
    /// Its Hessian (1/m).
    hess: Matrix2<f64>,
    /// `√(1 + |∇b|²)`.
    root: f64,
    /// Its unit normal.
    normal: Vector3<f64>,
}

impl CellBed {
    fn new(grad: Vector2<f64>, hess: Matrix2<f64>) -> Self {
        let root = (1.0 + grad.norm_squared()).sqrt();
        Self { grad, hess, root, normal: Vector3::new(-grad.x, -grad.y, 1.0) / root }
    }
}

/// The rice the bed no longer holds ([`Granular::lifting`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Lifting {
    /// The cells.
    pub cells: Vec<usize>,
    /// How long ago (s) their rice left the bed, weighted by depth: the
    /// instant the normal load crossed zero, interpolated over the step
    /// (0 where the load was negative already or not known).
    pub since: f64,
}

/// What one granular step did inside the pan.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GranularStep {
    /// The flow's sub-steps.
    pub flow: FlowStep,
    /// Rice over a flat pan's rim.
    pub spills: Vec<Spill>,
    /// Rice over a wok's lip.
    pub lip: Vec<LipOutflow>,
    /// The tracer (and rice) that left over the rim or the lip.
    pub tracer_out: Outflow,
}

impl Granular {
    /// The rules for this pan and grid, the rice at rest.
    pub fn new(pan: &Pan, hf: &Heightfield) -> Self {
        let bed = hf.centres.iter().map(|&m| CellBed::new(pan.bed_gradient(m), pan.bed_hessian(m))).collect();
        Self {
            flow: Flow::new(pan, hf),
            rim: pan.bowl().is_none().then(|| Rim::new(pan, hf)),
            repose: Repose::new(hf),
            bed,
            omega: None,
            load: vec![f64::NAN; hf.heights.len()],
        }
    }

    /// The flow's state.
    pub fn flow(&self) -> &Flow {
        &self.flow
    }

    /// The pan's motion as the rice feels it at `pose`, in the pan's frame:
    /// `force` (gravity less the translation's acceleration), the angular
    /// velocity the samples measured less its part about the pan's normal
    /// (the pose has no yaw: a round pan turning about its axis is not drawn
    /// turning, so its rice does not feel it either), and its change since
    /// the last step. A pose without an angular velocity is not felt turning
    /// (the thesis's rule, 3.6.2): a pose set anew, tilted at once, moves the
    /// rice as a slow tilt would. Remembers this step's.
    pub fn motion(&mut self, force: Vector3<f64>, pose: &PanPose, dt: f64) -> FrameMotion {
        let Some(omega) = pose.angular_velocity else {
            self.omega = None;
            return FrameMotion { force, ..FrameMotion::default() };
        };
        let normal = pose.rotation * Vector3::z();
        let omega = omega - normal * omega.dot(&normal);
        let alpha = self.omega.map_or(Vector3::zeros(), |w| (omega - w) / dt);
        self.omega = Some(omega);
        let to_pan = |v: Vector3<f64>| pose.rotation.inverse_transform_vector(&v);
        FrameMotion { force, omega: to_pan(omega), alpha: to_pan(alpha) }
    }

    /// One step of `dt`: the flow, then the rice over the rim; a passive
    /// `tracer` (m³ per cell) goes with the rice.
    pub fn step(
        &mut self,
        hf: &mut Heightfield,
        motion: &FrameMotion,
        dt: f64,
        p: &Params,
        mut tracer: Option<&mut [f64]>,
    ) -> GranularStep {
        let (flow, lip, lip_tracer) = self.flow.step_carrying(hf, motion, dt, p, tracer.as_deref_mut());
        let l2 = hf.l * hf.l;
        let held = |hf: &Heightfield| -> Vec<f64> { hf.heights.iter().map(|h| h * l2).collect() };
        let before = tracer.as_ref().map(|_| held(hf));
        let spills = self.rim.as_ref().map_or_else(Vec::new, |rim| rim.overflow(hf, motion.force, dt, p.grain));
        let mut tracer_out = Outflow { tracer: lip_tracer, volume: lip.iter().map(|o| o.volume).sum() };
        if let (Some(t), Some(before)) = (tracer, before) {
            let rim = tracer::take_lost(t, &before, &held(hf));
            tracer_out = Outflow { tracer: tracer_out.tracer + rim.tracer, volume: tracer_out.volume + rim.volume };
        }
        GranularStep { flow, spills, lip, tracer_out }
    }

    /// What a scene put above a flat pan's wall, taken out before the first step.
    pub fn spill_at_start(&self, hf: &mut Heightfield) -> Vec<Spill> {
        self.rim.as_ref().map_or_else(Vec::new, |rim| rim.spill_above_wall(hf))
    }

    /// The cells holding rice that the bottom no longer holds under `motion`:
    /// the bed's normal load `N = −F·n_b + uᵀ∇∇b u/√(1+|∇b|²)` is negative
    /// there (rice at rest and moving with its cell's velocity). In a flat
    /// pan that does not turn this is every cell at once when `F_z > 0` (3.7.3).
    /// Remembers every cell's load for the next step's interpolation.
    pub fn lifting(&mut self, hf: &Heightfield, motion: &FrameMotion, dt: f64) -> Lifting {
        let mut out = Lifting::default();
        let mut depth = 0.0;
        // the rice lying still in the pan: no bend, no Coriolis force
        let still = self.flow.is_still();
        for &c in hf.inside_cells() {
            if hf.heights[c] <= 0.0 {
                self.load[c] = f64::NAN;
                continue;
            }
            let (before, now) = (self.load[c], self.normal_load(hf, c, motion, still));
            self.load[c] = now;
            if now < 0.0 {
                // the load fell linearly from `before` ≥ 0 to `now` < 0
                let since = if before >= 0.0 { dt * -now / (before - now) } else { 0.0 };
                out.cells.push(c);
                out.since += since * hf.heights[c];
                depth += hf.heights[c];
            }
        }
        if depth > 0.0 {
            out.since /= depth;
        }
        out
    }

    /// The bed's normal load (m/s²) on cell `c`'s rice under `motion`
    /// (`still`: no rice in the pan moves).
    fn normal_load(&self, hf: &Heightfield, c: usize, motion: &FrameMotion, still: bool) -> f64 {
        let bed = &self.bed[c];
        let m = hf.centres[c];
        let at = Vector3::new(m.x, m.y, hf.bed[c] + 0.5 * hf.heights[c]);
        if still {
            return -motion.at_rest(at).dot(&bed.normal);
        }
        let u = self.flow.cell_velocity(c);
        let force = motion.at(at, Vector3::new(u.x, u.y, bed.grad.dot(&u)));
        -force.dot(&bed.normal) + (u.transpose() * bed.hess * u)[(0, 0)] / bed.root
    }

    /// Cell `c`'s rice's velocity along the bed (m/s, pan frame).
    pub fn velocity_3d(&self, c: usize) -> Vector3<f64> {
        let u = self.flow.cell_velocity(c);
        Vector3::new(u.x, u.y, self.bed[c].grad.dot(&u))
    }

    /// Rice of `volume` arriving in cell `c` (holding `before`) with
    /// horizontal velocity `v` (pan frame).
    pub fn absorb(&mut self, c: usize, before: f64, volume: f64, v: Vector2<f64>) {
        self.flow.absorb(c, before, volume, v);
    }

    /// The pan emptied: nothing flows.
    pub fn stop(&mut self) {
        self.flow.stop();
    }

    /// The largest slope excess (m) over the repose limits under `force`
    /// between neighbouring columns' tops: 0 when the surface stands within
    /// the angle of repose everywhere.
    pub fn slope_excess(&self, hf: &Heightfield, force: Vector3<f64>, params: &Params) -> f64 {
        SlopeLimits::new(force, params.repose_deg.to_radians(), hf.l)
            .map_or(0.0, |lim| self.repose.largest_excess(&hf.heights, &hf.bed, &lim))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pan::GRAVITY;

    #[test]
    fn rice_leaves_a_flat_pan_at_the_instant_its_load_crosses_zero() {
        let pan = Pan::thesis();
        let mut hf = Heightfield::new(&pan, 21);
        hf.fill_flat(1e-3);
        let mut g = Granular::new(&pan, &hf);
        let dt = 0.01;
        let pressed = |fz: f64| FrameMotion { force: Vector3::new(0.0, 0.0, fz), ..FrameMotion::default() };
        // pressed onto the bottom at g, then pulled off at g/3: the load went
        // from g to −g/3 within the step, so the rice left a quarter step ago
        assert!(g.lifting(&hf, &pressed(-GRAVITY), dt).cells.is_empty());
        let off = g.lifting(&hf, &pressed(GRAVITY / 3.0), dt);
        assert_eq!(off.cells.len(), hf.inside_cells().iter().filter(|&&c| hf.heights[c] > 0.0).count());
        assert!((off.since - 0.25 * dt).abs() < 1e-12, "{}", off.since);
        // still off the bottom a step later: it had left before this step
        assert_eq!(g.lifting(&hf, &pressed(GRAVITY), dt).since, 0.0);
    }
}
