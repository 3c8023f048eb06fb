//! Every constant of the model in one struct, with its default and why.
//!
//! The thesis gives its rules per frame and calls most constants
//! "empirical". Each per-frame amount here is turned into a rate by
//! dividing by [`Params::frame_time`], the frame time the thesis's system
//! ran at, so the same parameters mean the same motion at any step size.

use serde::{Deserialize, Serialize};

/// Model parameters (SI units). A scene file overrides any of them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    /// The frame time the thesis's per-frame rules are converted from (s).
    /// Default 1/300 s: its system ran at 297 FPS at 21²/23³ cells (table 4.1).
    pub frame_time: f64,

    // ---- inner region, the lattice model (2.2–2.13) ----
    /// `T` (2.4): the largest semi-axis `a` of the deformation cylinder (m).
    /// 8 cm, about five cells: rice moves as a broad front, not cell by cell.
    pub t: f64,
    /// `T'_1` (2.6): wall reaction per volume of rice at the wall (m per m³).
    /// With 300, `a` falls below a cell when about 0.2 L presses on the wall
    /// the force points at: two servings on a 20° tilt pile against the low
    /// side within a second and stop there (the pile can rise above the rim:
    /// the model has no spilling over it, the thesis's future work).
    pub t1: f64,
    /// `T'_2` (2.9): height of the cylinder per unit of force above kinetic
    /// friction and per √volume, per frame (m per (m/s²·m^1.5)). 0.02 moves
    /// two servings across the pan in about half a second on a 20° tilt.
    pub t2: f64,
    /// `μ` (2.9): static friction, the in-plane force (m/s²) below which the
    /// rice does not move. 1.2 m/s²: about a 7° tilt, as cooked rice on steel.
    pub mu: f64,
    /// `μ'` (2.9): kinetic friction subtracted from the in-plane force (m/s²).
    /// Below `μ` so that rice, once moving, keeps moving a little longer.
    pub mu_kinetic: f64,
    /// `ν` (2.2): how far ahead of the centroid, in units of `a`, the cylinder
    /// sits. 0.8: just inside the front of the moving rice.
    pub nu: f64,
    /// `α` (2.14–2.16): the smallest height drawn; thinner cells are drawn
    /// as 0 or `α` at random with `P = f/α`. 3 mm, about one grain.
    pub alpha: f64,
    /// `h_b` (2.6.1): height of the transition plate (m), below `α` so the plate
    /// is drawn as scattered grains. 1.5 mm.
    pub h_b: f64,
    /// Tilt rate (rad/s) above which a tilt counts as sudden and the transition
    /// plate is laid (2.6.1 gives no number). 2 rad/s.
    pub plate_tilt_rate: f64,
    /// `λ` (3.3): per-frame decay of the texture sliding velocity, 0 < λ < 1.
    /// 0.95 per 1/300 s: the texture coasts for about 0.07 s.
    pub lambda: f64,
    /// Gain from the height changes (3.4, m²) to the texture velocity (m per
    /// frame), 1/m. 10: a 1 cm change at a corner slides the texture ~1 mm a frame.
    pub texture_gain: f64,

    // ---- upper region, the existence probability field (3.3, 3.6) ----
    /// `β` (3.16): scale of the ellipsoid's step. 1: the centre moves
    /// ballistically with the group's velocity, as free particles do.
    pub beta: f64,
    /// `γ` (3.22–3.25): how far off a pan surface the centre is put after a
    /// collision (m). 4 mm, a quarter cell.
    pub gamma: f64,
    /// `ε` (3.58, 3.69, 3.91): scale of the fitted ellipsoid's `a`. 1.
    pub epsilon: f64,
    /// `ζ` (3.59, 3.70, 3.92): scale of the fitted ellipsoid's `b`. 1.
    pub zeta: f64,
    /// `η` (3.7.3): heights above this (m) count when the rice's outline is
    /// fitted; `η < l`. 3 mm: the outline of the rice, not of stray grains.
    pub eta: f64,
    /// `δ` (3.46, 3.84): conversion rate between particle volume and expected
    /// volume. 1, as in the thesis's experiment.
    pub delta: f64,
    /// `D` (3.12): particle-volume detail, `α' = V_max / D`. 6, as in the thesis.
    pub detail: u32,
    /// Most particles made per conversion region per frame (3.7.2). 12, as in
    /// the thesis. The thesis model draws it per step; the granular model per
    /// frame of [`Params::frame_time`], as a rate.
    pub max_particles_per_region: u32,
    /// Radius of an outer particle's clump (m) (3.7.2: a constant). 1 cm.
    pub particle_radius: f64,
    /// Height over base radius of the partial-sphere deposit (3.7.4: `h_c ≤ r_c`). 0.5.
    pub deposit_height_ratio: f64,
    /// Smallest base radius of the deposit (m). 2 cm.
    pub deposit_min_radius: f64,
    /// When the field holds less than this fraction of the scene's rice, the
    /// rest lands (or leaves as one particle) at once. The exponential
    /// relaxation never reaches zero by itself, and the next toss can only
    /// start from an empty field (3.109). 1e-4: 0.12 cm³ of two servings,
    /// a few grains.
    pub dust_fraction: f64,
    /// World height (m, relative to the pan's rest centre) of the table or
    /// stove top under the pan: an outer particle that comes down through it
    /// lies on it ([`Table`](crate::table::Table)) and is spilled. Unset: the
    /// model's own, [`Model::floor_z`].
    pub floor_z: Option<f64>,

    // ---- the granular model (not in the thesis; see [`Model::Granular`]) ----
    /// Angle of repose φ (degrees): the free surface never stands steeper than
    /// this against the force in the pan frame (gravity plus the pan's inertial
    /// force). 30°: the low end of the 30–45° measured for cooked rice and
    /// grains; fried rice is coated in oil and flows more easily than sticky
    /// rice.
    pub repose_deg: f64,
    /// The bed's friction angle δ (degrees): a layer of rice at rest on the
    /// pan's bottom starts to slide once the bottom tilts past it (the flow's
    /// Coulomb friction, `μ = tan δ`); at most φ. Unset: the pan's, see
    /// [`Params::bed_friction_in`]: in a wok [`WOK_BED_FRICTION_DEG`], in a
    /// flat pan φ (the earth pressure is then hydrostatic, `k = tan δ / tan φ
    /// = 1`).
    pub bed_friction_deg: Option<f64>,
    /// The size of one grain (m): a head of rice above a rim lower than this
    /// falls over at once instead of draining as over a weir (default: 0.003).
    pub grain: f64,
    /// Speed (m/s) at which rice flowing over the rim leaves it, outward from
    /// the wall, on top of the pan's own velocity. 0.3 m/s: a grain sliding
    /// a few centimetres down a 60° slope.
    pub spill_speed: f64,
    /// Smallest volume (m³) a conversion region makes a particle of, in the
    /// granular model: rice trickling into a region waits there until a
    /// clump's worth has gathered (or it is the field's last rice), so a
    /// trickle makes as many particles per second at any step. 0.6 cm³: the
    /// outer particle of the thesis's table 4.2.
    pub min_clump_volume: f64,
    /// Side (m) of the square patches whose rice becomes one particle when a
    /// group still in the air is released (granular model: 3.109 relaxed).
    /// 2 cm: about the size of the clumps a chef's toss throws, and at most a
    /// few hundred particles for the thesis pan on any grid.
    pub release_patch: f64,
    /// How much the vertical velocities of thrown rice scatter (m/s,
    /// standard deviation; granular model: the thesis's group keeps the
    /// shape it was fitted with). Grains leave a real pan at different
    /// speeds — the wok's curved wall turns the ones riding up it, grains
    /// collide as the layer is pushed — which a flat pan and a continuum
    /// cannot resolve. The scale of grains' velocity fluctuations under a
    /// push `a` is `√(a·d)` for grains of size `d`: 0.2 m/s for rice grains
    /// (4 mm) pushed at 1 g, 0.14–0.28 m/s at 0.5–2 g. 0.2 m/s: a toss 3 cm
    /// high spreads by 1.6 cm by its apex, one 20 cm high by 4 cm.
    pub launch_scatter: f64,
    /// Threads the granular flow's pass over its faces may use (a grid of
    /// at least 4000 faces, about 45² cells); the results are the same bit
    /// for bit on any number. 1.
    pub threads: usize,
}

/// Which model moves the rice inside the pan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Model {
    /// The thesis's lattice model (2.1–2.16) with an angle of repose against
    /// the force, thresholds in metres, and rice spilling over the rim as outer
    /// particles: the behaviour the thesis leaves to future work.
    #[default]
    Granular,
    /// The thesis's lattice model as printed (the earlier behaviour, bit for
    /// bit): no slope limit, no spilling from the pan, the cylinder's width
    /// and the wall band counted in cells.
    Thesis,
}

impl Model {
    /// The table's height when a scene does not set `floor_z` (m, world):
    /// −0.1 m, the pan held a hand's breadth over it (where the viewer draws
    /// it); the thesis's model keeps the −0.8 m its traces were made with
    /// (rice falls past the turned-over pan's field before it lies).
    pub fn floor_z(self) -> f64 {
        match self {
            Model::Granular => -0.1,
            Model::Thesis => -0.8,
        }
    }
}

impl Default for Params {
    fn default() -> Self {
        Self {
            frame_time: 1.0 / 300.0,
            t: 0.08,
            t1: 300.0,
            t2: 0.02,
            mu: 1.2,
            mu_kinetic: 0.9,
            nu: 0.8,
            alpha: 0.003,
            h_b: 0.0015,
            plate_tilt_rate: 2.0,
            lambda: 0.95,
            texture_gain: 10.0,
            beta: 1.0,
            gamma: 0.004,
            epsilon: 1.0,
            zeta: 1.0,
            eta: 0.003,
            delta: 1.0,
            detail: 6,
            max_particles_per_region: 12,
            particle_radius: 0.01,
            deposit_height_ratio: 0.5,
            deposit_min_radius: 0.02,
            dust_fraction: 1e-4,
            floor_z: None,
            repose_deg: 30.0,
            bed_friction_deg: None,
            grain: 0.003,
            spill_speed: 0.3,
            min_clump_volume: 0.6e-6,
            release_patch: 0.02,
            launch_scatter: 0.2,
            threads: 1,
        }
    }
}

/// A parameter outside its documented range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("parameter {name} = {value} is out of range: {range}")]
pub struct ParamError {
    /// The key.
    pub name: &'static str,
    /// The value given.
    pub value: f64,
    /// The documented range.
    pub range: &'static str,
}

/// The bed's friction angle δ (degrees) in a wok unless a scene sets it:
/// 21°, rice on a smooth surface (a static friction of 0.38, broken rice on
/// acrylic), as on a wok's seasoned steel.
pub const WOK_BED_FRICTION_DEG: f64 = 21.0;

impl Params {
    /// The bed's friction angle δ (degrees) in a wok (`bowl`) or a flat pan:
    /// [`Params::bed_friction_deg`] if set, else [`WOK_BED_FRICTION_DEG`] in
    /// a wok and φ in a flat pan, never above φ.
    pub fn bed_friction_in(&self, bowl: bool) -> f64 {
        let pan = if bowl { WOK_BED_FRICTION_DEG.min(self.repose_deg) } else { self.repose_deg };
        self.bed_friction_deg.map_or(pan, |d| d.min(self.repose_deg))
    }

    /// Checks every documented range.
    pub fn validate(&self) -> Result<(), ParamError> {
        let checks: [(&'static str, f64, bool, &'static str); 30] = [
            ("frame_time", self.frame_time, self.frame_time > 0.0, "> 0"),
            ("t", self.t, self.t >= 0.0, ">= 0"),
            ("t1", self.t1, self.t1 >= 0.0, ">= 0"),
            ("t2", self.t2, self.t2 >= 0.0, ">= 0"),
            ("mu", self.mu, self.mu >= 0.0, ">= 0"),
            ("mu_kinetic", self.mu_kinetic, self.mu_kinetic >= 0.0, ">= 0"),
            ("nu", self.nu, self.nu >= 0.0, ">= 0"),
            ("alpha", self.alpha, self.alpha > 0.0, "> 0"),
            ("h_b", self.h_b, self.h_b >= 0.0 && self.h_b < self.alpha, "0 <= h_b < alpha"),
            ("plate_tilt_rate", self.plate_tilt_rate, self.plate_tilt_rate >= 0.0, ">= 0"),
            ("lambda", self.lambda, self.lambda > 0.0 && self.lambda < 1.0, "0 < lambda < 1"),
            ("texture_gain", self.texture_gain, self.texture_gain >= 0.0, ">= 0"),
            ("beta", self.beta, self.beta >= 0.0 && self.beta <= 4.0, "0 to 4"),
            ("gamma", self.gamma, self.gamma > 0.0, "> 0"),
            ("epsilon", self.epsilon, self.epsilon > 0.0, "> 0"),
            ("zeta", self.zeta, self.zeta > 0.0, "> 0"),
            ("eta", self.eta, self.eta >= 0.0, ">= 0 (and below the cell size)"),
            ("delta", self.delta, self.delta > 0.0, "> 0"),
            ("particle_radius", self.particle_radius, self.particle_radius > 0.0, "> 0"),
            (
                "deposit_height_ratio",
                self.deposit_height_ratio,
                self.deposit_height_ratio > 0.0 && self.deposit_height_ratio <= 1.0,
                "0 < ratio <= 1",
            ),
            ("deposit_min_radius", self.deposit_min_radius, self.deposit_min_radius > 0.0, "> 0"),
            ("dust_fraction", self.dust_fraction, (0.0..0.1).contains(&self.dust_fraction), "0 to 0.1"),
            ("repose_deg", self.repose_deg, self.repose_deg > 0.0 && self.repose_deg < 90.0, "0 < repose_deg < 90"),
            ("grain", self.grain, self.grain > 0.0 && self.grain <= 0.05, "0 < grain <= 0.05 m"),
            (
                "bed_friction_deg",
                self.bed_friction_deg.unwrap_or(self.repose_deg),
                self.bed_friction_deg.is_none_or(|d| d > 0.0 && d <= self.repose_deg),
                "0 < bed_friction_deg <= repose_deg",
            ),
            ("spill_speed", self.spill_speed, (0.0..=10.0).contains(&self.spill_speed), "0 to 10 m/s"),
            ("min_clump_volume", self.min_clump_volume, (0.0..=1e-4).contains(&self.min_clump_volume), "0 to 1e-4 m³"),
            (
                "release_patch",
                self.release_patch,
                self.release_patch > 0.0 && self.release_patch <= 0.5,
                "0 < release_patch <= 0.5 m",
            ),
            (
                "launch_scatter",
                self.launch_scatter,
                (0.0..=2.0).contains(&self.launch_scatter),
                "0 <= launch_scatter <= 2 m/s",
            ),
            ("threads", self.threads as f64, (1..=64).contains(&self.threads), "1 to 64"),
        ];
        for (name, value, ok, range) in checks {
            if !ok || !value.is_finite() {
                return Err(ParamError { name, value, range });
            }
        }
        if self.detail == 0 || self.detail > 1000 {
            return Err(ParamError { name: "detail", value: f64::from(self.detail), range: "1 to 1000" });
        }
        if self.max_particles_per_region == 0 {
            return Err(ParamError { name: "max_particles_per_region", value: 0.0, range: ">= 1" });
        }
        if let Some(z) = self.floor_z.filter(|z| !z.is_finite() || *z >= 0.0) {
            return Err(ParamError { name: "floor_z", value: z, range: "< 0" });
        }
        Ok(())
    }

    /// A per-frame decay factor turned into the factor for a step of `dt`.
    pub fn per_frame_decay(&self, per_frame: f64, dt: f64) -> f64 {
        per_frame.powf(dt / self.frame_time)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_ranges_are_checked() {
        assert_eq!(Params::default().validate(), Ok(()));
        let bad = Params { lambda: 1.0, ..Params::default() };
        assert_eq!(bad.validate().unwrap_err().name, "lambda");
        let bad = Params { h_b: 0.004, ..Params::default() };
        assert_eq!(bad.validate().unwrap_err().name, "h_b");
        let bad = Params { detail: 0, ..Params::default() };
        assert_eq!(bad.validate().unwrap_err().name, "detail");
        let bad = Params { gamma: f64::NAN, ..Params::default() };
        assert_eq!(bad.validate().unwrap_err().name, "gamma");
        for (bad, name) in [
            (Params { repose_deg: 90.0, ..Params::default() }, "repose_deg"),
            (Params { repose_deg: 0.0, ..Params::default() }, "repose_deg"),
            (Params { spill_speed: -1.0, ..Params::default() }, "spill_speed"),
        ] {
            assert_eq!(bad.validate().unwrap_err().name, name);
        }
    }

    #[test]
    fn decay_per_frame_composes_over_steps() {
        let p = Params::default();
        let one = p.per_frame_decay(0.9, p.frame_time);
        let halves = p.per_frame_decay(0.9, p.frame_time / 2.0).powi(2);
        assert!((one - 0.9).abs() < 1e-12 && (halves - 0.9).abs() < 1e-12);
    }
}
