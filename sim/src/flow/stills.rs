//! The faces found at rest while other rice moves: a pass passes over
//! them while the force changed by less than their margin and nothing they
//! read changed, as [`super::Rest`] does for the whole bed at rest (which
//! asks for the depths bit for bit; here a depth may move by rounding,
//! [`SAME_DEPTH`]). A face passed over gives zero, as its evaluation would:
//! the results are the same bit for bit.

use super::faces::{Face, NONE};
use super::{Change, FrameMotion};
use crate::heightfield::Heightfield;

/// How many steps a face found at rest may be passed over before it is
/// evaluated again.
pub(super) const STILL_STEPS: u64 = 64;

/// A depth that changed by less than this fraction (rounding, as the
/// volume's restoring scale leaves it) leaves a face's margin at rest as it
/// was: the margins keep a slop of 1e-9 of the force.
const SAME_DEPTH: f64 = 1e-13;

/// A pass while rice moves passes over the faces found at rest when at
/// least one face in this many was at rest in the last pass.
const WORTH: usize = 4;

/// A face found at rest in a pass while other rice moves. It stays at rest
/// in a later sub-step whose inputs are the same but the motion (its
/// velocity and those across it zero, the depths it reads unchanged since
/// `tick`) while the force changed by less than its margin since `step`;
/// the margin of a whole step covers any shorter sub-step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(super) struct Still {
    /// The step and the sub-step it was found in.
    pub step: u64,
    pub tick: u64,
    /// Its margin then (m/s²), and how far its rice is from the pan's origin (m).
    pub slack: f64,
    pub reach: f64,
}

/// The faces found at rest and what tells whether they still are.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Stills {
    /// Per face.
    faces: Vec<Still>,
    /// Per cell, the sub-step its depth last changed, and its depth then.
    stamps: Vec<u64>,
    seen: Vec<f64>,
    /// Sub-steps and steps taken so far.
    tick: u64,
    step: u64,
    /// The first sub-step of this step that passed over them (0: none yet).
    began: u64,
    /// Whether the last pass found enough faces at rest to pass over them.
    worth: bool,
    /// Whether the depths' changes are stamped (the passes pass over the
    /// faces at rest); the faces found before `valid_from` are stale.
    live: bool,
    valid_from: u64,
    /// Per step of the last [`STILL_STEPS`] (by `step % STILL_STEPS`): its
    /// motion, and the force's change from it to this step's motion.
    motions: Vec<Option<FrameMotion>>,
    change: Vec<Option<Change>>,
    /// The step and friction the faces were found with.
    settings: (f64, (f64, f64)),
    /// Faces passed over so far.
    pub passed: u64,
    /// Off: every pass evaluates every face (to compare).
    pub enabled: bool,
}

/// What a pass while rice moves reads to pass over the faces found at rest.
pub(super) struct StillsView<'a> {
    stamps: &'a [u64],
    /// Per cell, the cells its depth's slope is taken over (−x, +x, −y, +y).
    slope_cells: &'a [[u32; 4]],
    /// This sub-step, and the first whose faces found at rest hold.
    pub tick: u64,
    valid_from: u64,
    /// This step, and per step of the last [`STILL_STEPS`] the force's change since.
    pub step: u64,
    change: &'a [Option<Change>],
}

impl Stills {
    pub fn new(faces: &[Face], hf: &Heightfield) -> Self {
        let k = STILL_STEPS as usize;
        Self {
            faces: vec![Still::default(); faces.len()],
            stamps: vec![0; hf.heights.len()],
            seen: vec![0.0; hf.heights.len()],
            tick: 0,
            step: 0,
            began: 0,
            worth: true,
            live: false,
            valid_from: 1,
            motions: vec![None; k],
            change: vec![None; k],
            settings: (0.0, (0.0, 0.0)),
            passed: 0,
            enabled: true,
        }
    }

    /// A new step.
    pub fn new_step(&mut self) {
        self.step += 1;
    }

    /// After the sub-step's transport (`moved`: the volume through each
    /// face): the depths of the cells beside a face rice went through changed.
    pub fn stamp(&mut self, faces: &[Face], moved: &[f64]) {
        if !self.live {
            return;
        }
        for (face, &v) in faces.iter().zip(moved) {
            if v != 0.0 {
                for c in [face.lo, face.hi] {
                    if c != NONE {
                        self.stamps[c as usize] = self.tick;
                    }
                }
            }
        }
    }

    /// Before a pass (sub-step `tick` taken): whether it passes over the
    /// faces at rest — one while rice moves (`moving`) after a pass that
    /// found enough at rest. The first such pass in a step takes the
    /// force's change under `motion` from each recent step's, and stamps
    /// the depths that changed since they were last seen (the rice that
    /// landed or was thrown, or more than rounding). A pass that does not
    /// leaves the depths' changes unstamped, so every face found before it
    /// is stale.
    pub fn before_pass(
        &mut self,
        hf: &Heightfield,
        motion: &FrameMotion,
        settings: (f64, (f64, f64)),
        moving: bool,
    ) -> bool {
        self.tick += 1;
        let on = moving && self.worth && self.enabled;
        if on && self.began == 0 {
            self.began = self.tick;
            if settings != self.settings {
                self.settings = settings;
                self.motions.iter_mut().for_each(|m| *m = None);
            }
            self.motions[(self.step % STILL_STEPS) as usize] = Some(*motion);
            for (m, c) in self.motions.iter().zip(&mut self.change) {
                *c = m.as_ref().map(|m| Change::between(m, motion));
            }
            for (c, &h) in hf.heights.iter().enumerate() {
                let was = self.seen[c];
                if (h - was).abs() > SAME_DEPTH * was.abs() || (was == 0.0) != (h == 0.0) {
                    (self.stamps[c], self.seen[c]) = (self.tick - 1, h);
                }
            }
        }
        if !on && self.live {
            // the depths this pass's transport changes go unstamped: what was
            // found is stale, and the next pass that passes over looks afresh
            self.valid_from = self.tick + 1;
            self.end(hf);
        }
        self.live = on;
        on
    }

    /// What a pass reads, and the faces it finds at rest.
    pub fn parts<'a>(&'a mut self, slope_cells: &'a [[u32; 4]]) -> (StillsView<'a>, &'a mut [Still]) {
        let view = StillsView {
            stamps: &self.stamps,
            slope_cells,
            tick: self.tick,
            valid_from: self.valid_from,
            step: self.step,
            change: &self.change,
        };
        (view, &mut self.faces)
    }

    /// After a pass over `faces` faces that found `resting` at rest (or
    /// passed over `passed` of them): whether the next is worth passing over them.
    pub fn after_pass(&mut self, faces: usize, resting: usize, passed: usize) {
        self.worth = resting * WORTH >= faces;
        self.passed += passed as u64;
    }

    /// The step's end: the depths the flow changed since they were passed
    /// over, as they are now.
    pub fn end(&mut self, hf: &Heightfield) {
        if self.began == 0 {
            return;
        }
        for (c, &h) in hf.heights.iter().enumerate() {
            if self.stamps[c] >= self.began {
                self.seen[c] = h;
            }
        }
        self.began = 0;
    }
}

impl StillsView<'_> {
    /// Whether `face`, found at rest in `still`, stays so now: the force
    /// changed by less than its margin, its velocity and those across it
    /// (in `velocity`) are zero and the depths it reads (its cells, and
    /// those their slopes across it take) are unchanged since.
    pub fn stays(&self, velocity: &[f64], face: &Face, still: &Still) -> bool {
        if velocity[face.index as usize] != 0.0 || still.tick < self.valid_from || still.step + STILL_STEPS <= self.step
        {
            return false;
        }
        match self.change[(still.step % STILL_STEPS) as usize] {
            Some(c) if c.bound(still.reach) < still.slack => {}
            _ => return false,
        }
        if face.cross.iter().any(|&f| f != NONE && velocity[f as usize] != 0.0) {
            return false;
        }
        let across = 1 - face.axis;
        let unchanged = |c: u32| c == NONE || self.stamps[c as usize] < still.tick;
        [face.lo, face.hi].iter().all(|&c| {
            unchanged(c)
                && (c == NONE || {
                    let nb = self.slope_cells[c as usize];
                    unchanged(nb[2 * across]) && unchanged(nb[2 * across + 1])
                })
        })
    }
}
