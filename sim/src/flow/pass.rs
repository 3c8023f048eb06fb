//! One pass of the faces' velocities over a sub-step (Jacobi: every face
//! from the same state), cut into contiguous ranges of faces that may run
//! on rayon's threads (the `parallel` feature). A face's result depends on
//! the state alone and the tallies combine by max, sum and or, so the pass
//! is the same bit for bit on any number of threads.

use nalgebra::{Vector2, Vector3};

use super::faces::{Face, FaceKind, NONE};
use super::stills::{Still, StillsView};
use super::{DRY, FrameMotion, REST, advection, starting, yielding};

/// Below this many faces a pass runs on one thread whatever it may use:
/// handing work to a thread costs more than the faces (81² has about 13 000).
pub(super) const THREADED_FACES: usize = 4000;

/// Rice sliding on the bed slower than this (m/s) may still fail within
/// itself ([`Pass::within`]): a creeping layer, a grain moving its size in
/// a third of a second.
const CREEP: f64 = 0.01;

/// What a pass reads: the state at the sub-step's start and the settings.
pub(super) struct Pass<'a> {
    pub faces: &'a [Face],
    pub velocity: &'a [f64],
    pub slopes: &'a [[f64; 2]],
    pub heights: &'a [f64],
    /// Per cell, the bed under its centre (m).
    pub beds: &'a [f64],
    pub l: f64,
    pub motion: &'a FrameMotion,
    /// Earth pressure `k` and bed friction `μ`.
    pub pressure: f64,
    pub mu: f64,
    /// With a bed weaker than the rice (δ < φ): where it fails within
    /// itself ([`Pass::within`]).
    pub failing: Option<Failing>,
    /// The sub-step and the whole step (for the margins at rest).
    pub dt: f64,
    pub step: f64,
    /// How much the force changed since the bed was found at rest, when it was.
    pub change: Option<f64>,
    /// In a pass while rice moves: the faces found at rest ([`super::stills`]).
    pub stills: Option<StillsView<'a>>,
}

/// The rice's own strength, for a bed weaker than it.
#[derive(Debug, Clone, Copy)]
pub(super) struct Failing {
    /// The rise of the surface (m) allowed from a cell to its neighbour along
    /// +x and +y under the force, past which it stands steeper than φ.
    pub rise: [(f64, f64); 2],
    /// `tan φ`: the friction within the rice.
    pub mu: f64,
}

/// What a pass writes for a range of faces: the next velocities, and (when
/// given) each face's margin at rest found from zero velocities and the
/// margins kept from the last rest.
pub(super) struct Out<'a> {
    pub next: &'a mut [f64],
    pub found: Option<&'a mut [f64]>,
    pub slack: Option<&'a mut [f64]>,
    /// In a pass while rice moves: the faces found at rest ([`Still`]).
    pub still: Option<&'a mut [Still]>,
}

/// A range's tallies.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Tally {
    /// The farthest a face's rice at rest is from the origin (m).
    pub reach: f64,
    /// Faces evaluated against the kept margins.
    pub evaluated: usize,
    pub moving: bool,
    /// The fastest face (m/s).
    pub fastest: f64,
    /// Faces at rest with a margin, or passed over as found at rest, and
    /// those passed over.
    pub resting: usize,
    pub passed: usize,
}

impl Tally {
    fn and(self, o: Tally) -> Tally {
        Tally {
            reach: self.reach.max(o.reach),
            evaluated: self.evaluated + o.evaluated,
            moving: self.moving || o.moving,
            fastest: self.fastest.max(o.fastest),
            resting: self.resting + o.resting,
            passed: self.passed + o.passed,
        }
    }
}

/// `s` cut into pieces of `size` (as many `None`s without it), of `n` in all.
fn chunks<T>(s: Option<&mut [T]>, size: usize, n: usize) -> Vec<Option<&mut [T]>> {
    match s {
        Some(s) => s.chunks_mut(size).map(Some).collect(),
        None => (0..n.div_ceil(size)).map(|_| None).collect(),
    }
}

impl Pass<'_> {
    /// The pass over every face, on up to `threads` threads.
    pub fn run(&self, threads: usize, out: Out<'_>) -> Tally {
        let n = self.faces.len();
        // a pass against the margins at rest evaluates few faces: one thread
        let threads = if n < THREADED_FACES || self.change.is_some() { 1 } else { threads.clamp(1, 64) };
        if threads == 1 {
            return self.range(0, out);
        }
        let size = n.div_ceil(threads);
        let parts: Vec<Out<'_>> = out
            .next
            .chunks_mut(size)
            .zip(chunks(out.found, size, n))
            .zip(chunks(out.slack, size, n))
            .zip(chunks(out.still, size, n))
            .map(|(((next, found), slack), still)| Out { next, found, slack, still })
            .collect();
        Self::spread(parts, |i, o| self.range(i * size, o))
    }

    /// Runs `each` on every part, on rayon's threads, and combines the
    /// tallies in the parts' order.
    #[cfg(feature = "parallel")]
    fn spread(parts: Vec<Out<'_>>, each: impl Fn(usize, Out<'_>) -> Tally + Sync) -> Tally {
        use rayon::prelude::*;
        let tallies: Vec<Tally> = parts.into_par_iter().enumerate().map(|(i, o)| each(i, o)).collect();
        tallies.into_iter().fold(Tally::default(), Tally::and)
    }

    /// Without the `parallel` feature: one part after another.
    #[cfg(not(feature = "parallel"))]
    fn spread(parts: Vec<Out<'_>>, each: impl Fn(usize, Out<'_>) -> Tally) -> Tally {
        parts.into_iter().enumerate().map(|(i, o)| each(i, o)).fold(Tally::default(), Tally::and)
    }

    /// The faces from `start` on, as many as `out.next` holds.
    fn range(&self, start: usize, mut out: Out<'_>) -> Tally {
        let mut t = Tally::default();
        for i in 0..out.next.len() {
            let k = start + i;
            let slack = out.slack.as_deref_mut().map(|s| &mut s[i]);
            if let (Some(s), Some(c)) = (slack.as_deref(), self.change) {
                if *s > c {
                    out.next[i] = 0.0;
                    t.resting += 1;
                    continue;
                }
            }
            let face = &self.faces[k];
            let mut still = None;
            if let (Some(s), Some(v)) = (out.still.as_deref_mut(), self.stills.as_ref()) {
                if v.stays(self.velocity, face, &s[i]) {
                    out.next[i] = 0.0;
                    t.resting += 1;
                    t.passed += 1;
                    continue;
                }
                still = Some(&mut s[i]);
            }
            let found = out.found.as_deref_mut().map(|f| &mut f[i]);
            let n_along = self.face(k, face, slack, found, still, &mut t);
            out.next[i] = n_along;
            t.moving |= n_along != 0.0;
            t.fastest = t.fastest.max(n_along.abs());
        }
        t
    }

    /// Face `k`'s velocity after the sub-step.
    fn face(
        &self,
        k: usize,
        face: &Face,
        slack: Option<&mut f64>,
        found: Option<&mut f64>,
        still: Option<&mut Still>,
        t: &mut Tally,
    ) -> f64 {
        if !face.kind.moves() {
            return 0.0;
        }
        let depth = |c: u32| if c == NONE { 0.0 } else { self.heights[c as usize] };
        let cross_slope = |c: u32, axis: usize| if c == NONE { 0.0 } else { self.slopes[c as usize][axis] };
        let (ha, hb) = (depth(face.lo), depth(face.hi));
        if ha <= DRY && hb <= DRY {
            return 0.0;
        }
        let (along, across) = (face.axis, 1 - face.axis);
        let u = self.velocity[k];
        let (mut sum, mut count) = (0.0, 0usize);
        for &f in &face.cross {
            if f != NONE {
                sum += self.velocity[f as usize];
                count += 1;
            }
        }
        let w = if count > 0 { sum / count as f64 } else { 0.0 };
        // the depth's gradient at the face, and the bed's
        let mut depth_slope = Vector2::zeros();
        depth_slope[along] = (hb - ha) / self.l;
        depth_slope[across] = 0.5 * (cross_slope(face.lo, across) + cross_slope(face.hi, across));
        let at = Vector3::new(face.at.x, face.at.y, face.bed + 0.25 * (ha + hb));
        let k = self.pressure;
        let next = if u == 0.0 && w == 0.0 {
            // rice at rest here: no advection, no bend, no Coriolis force
            let (mut next, margin) = starting(self.motion, face, at, depth_slope, k, self.mu, self.dt);
            let mut left = margin.slack(self.step);
            let keeps = found.is_some() || (slack.is_some() && self.change.is_some()) || still.is_some();
            let fails = next[along].abs() < CREEP && self.steeper(face, ha, hb);
            if let Some((plane, mu)) = (keeps || fails).then(|| self.within(face, ha, hb, depth_slope)).flatten() {
                // it stays only while neither the bed nor the rice within gives
                let (inner, margin) = starting(self.motion, &plane, at, Vector2::zeros(), 0.0, mu, self.dt);
                left = left.min(margin.slack(self.step));
                if fails && inner[along].abs() > next[along].abs() {
                    next = inner;
                }
            }
            t.resting += usize::from(left > 0.0);
            if let Some(f) = found {
                *f = left;
                t.reach = t.reach.max(at.norm());
            }
            if let (Some(s), Some(st), true) = (still, self.stills.as_ref(), left > 0.0) {
                *s = Still { step: st.step, tick: st.tick, slack: left, reach: at.norm() };
            }
            if let (Some(s), Some(c)) = (slack, self.change) {
                // what it has left against the motion the rest was found at
                *s = left - c;
                t.evaluated += 1;
            }
            next
        } else {
            if let Some(f) = found {
                *f = f64::NEG_INFINITY;
            }
            let mut vel = Vector2::zeros();
            vel[along] = u;
            vel[across] = w;
            let advect = advection(self.velocity, face, vel, self.l);
            let next = yielding(self.motion, face, at, vel, depth_slope, k, self.mu, advect, self.dt);
            // the bed holds it (or all but), but the rice within may not
            let fails = next[along].abs() < CREEP && self.steeper(face, ha, hb);
            match fails.then(|| self.within(face, ha, hb, depth_slope)).flatten() {
                Some((plane, mu)) => {
                    let inner = yielding(self.motion, &plane, at, vel, Vector2::zeros(), 0.0, mu, advect, self.dt);
                    if inner[along].abs() > next[along].abs() { inner } else { next }
                }
                None => next,
            }
        };
        let mut n_along = next[along];
        // no velocity out of a dry cell (there is no rice there to carry it), none below rest
        if (n_along > 0.0 && ha <= DRY) || (n_along < 0.0 && hb <= DRY) || n_along.abs() < REST {
            n_along = 0.0;
        }
        if let FaceKind::Lip { inside_low, .. } = face.kind {
            // nothing flows in over the lip
            if (inside_low && n_along < 0.0) || (!inside_low && n_along > 0.0) {
                n_along = 0.0;
            }
        }
        n_along
    }

    /// With a bed weaker than the rice ([`Pass::failing`]), the face with
    /// the free surface in place of the bed (no curvature): the plane along
    /// which the rice fails within itself, and the rice's friction `tan φ`
    /// on it; no earth pressure (the depth's gradient is in the surface). A
    /// layer held by a bed of friction δ < φ with `k = tan δ / tan φ` could
    /// stand steeper than φ on a sloping bed (up to `tan θ (1/k − 1)` on a
    /// bed at θ); where its surface does, it slides down the surface as a
    /// layer on a slope steeper than φ, and comes to rest at φ. It does so
    /// where the bed holds it or all but ([`CREEP`]); a layer sliding on its
    /// bed faster keeps the bed's friction.
    fn within(&self, face: &Face, ha: f64, hb: f64, depth_slope: Vector2<f64>) -> Option<(Face, f64)> {
        let mu = self.failing?.mu;
        let rise = self.surface_rise(face, ha, hb)?;
        let mut plane = face.clone();
        let mut surface = face.bed_gradient + depth_slope;
        surface[face.axis] = rise / self.l;
        plane.set_gradient(surface);
        plane.hessian = nalgebra::Matrix2::zeros();
        Some((plane, mu))
    }

    /// Whether the surface across `face` stands steeper than φ against the
    /// force ([`Failing::rise`]), with rice in its higher cell to fall.
    fn steeper(&self, face: &Face, ha: f64, hb: f64) -> bool {
        let (Some(f), Some(rise)) = (self.failing, self.surface_rise(face, ha, hb)) else { return false };
        let (lowest, highest) = f.rise[face.axis];
        (rise > highest && hb > DRY) || (rise < lowest && ha > DRY)
    }

    /// How much higher the free surface stands (m) in `face`'s high cell
    /// than in its low one (depths `ha`, `hb`); none at a lip.
    fn surface_rise(&self, face: &Face, ha: f64, hb: f64) -> Option<f64> {
        let (lo, hi) = (face.lo, face.hi);
        (lo != NONE && hi != NONE).then(|| (self.beds[hi as usize] + hb) - (self.beds[lo as usize] + ha))
    }
}
