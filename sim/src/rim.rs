//! Spilling over a flat pan's rim (granular model; the thesis leaves it to
//! future work, 5).
//!
//! In a cell at the wall, rice whose top lies above the rim point next to
//! it, measured against the force (gravity plus the pan's inertial force,
//! the "up" of the rice), flows over that rim. The cap of a wall cell at `m`
//! with its rim point `p` (on the wall, height `h`) is
//! `h + (p − m)·u_xy / u_z`, `u = −F/|F|`: the wall's height on a level pan,
//! lower on the low side of a tilted one, 0 when the pan is held vertical.
//! What stands above the cap leaves as over a broad-crested weir (Bélanger's
//! law, `q = C √|F| e^{3/2}` per metre of rim for a head `e` above it), taken
//! exactly over the step; before the first step, what a scene put above the
//! wall's height leaves at once.
//!
//! What leaves is grouped per step into at most [`SECTORS`] clumps around
//! the rim, which the simulator turns into outer particles (3.4) just outside
//! the wall, moving with the pan plus
//! [`Params::spill_speed`](super::params::Params::spill_speed) outward.

use nalgebra::{Vector2, Vector3};

use super::heightfield::Heightfield;
use super::pan::Pan;

/// Clumps per step around the rim (by the outward direction's angle).
pub const SECTORS: usize = 8;

/// The weir's coefficient `C` in `q = C √N e^{3/2}`: `(2/3)^{3/2}`, a
/// broad-crested weir's free overflow.
const WEIR: f64 = 0.5443;

/// The nearest point of a convex polygon's boundary to `p`, and the outward
/// normal of the edge it lies on.
fn nearest_rim(polygon: &[Vector2<f64>], p: Vector2<f64>) -> (Vector2<f64>, Vector2<f64>) {
    let n = polygon.len();
    let mut best = (f64::INFINITY, polygon[0], Vector2::x());
    for i in 0..n {
        let (a, b) = (polygon[i], polygon[(i + 1) % n]);
        let e = b - a;
        let s = ((p - a).dot(&e) / e.norm_squared().max(1e-300)).clamp(0.0, 1.0);
        let q = a + e * s;
        let d = (q - p).norm_squared();
        if d < best.0 {
            best = (d, q, Vector2::new(e.y, -e.x) / e.norm().max(1e-300));
        }
    }
    (best.1, best.2)
}

/// A cell over the bottom and where its rice leaves the pan.
#[derive(Debug, Clone, Copy, PartialEq)]
struct RimCell {
    cell: usize,
    /// The nearest rim point (pan frame, on the bottom's outline).
    rim: Vector2<f64>,
    /// The wall's outward normal there.
    normal: Vector2<f64>,
    /// The cell touches the wall (one of its eight neighbours is outside).
    at_wall: bool,
}

/// Rice leaving over one part of the rim in one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spill {
    /// Where it leaves: the volume-weighted rim point, pan frame, at the top of the wall.
    pub at: Vector3<f64>,
    /// The outward direction there (pan frame, unit, in the bottom plane).
    pub outward: Vector3<f64>,
    /// Volume (m³).
    pub volume: f64,
}

/// The rim seen from each cell of one heightfield.
#[derive(Debug, Clone, PartialEq)]
pub struct Rim {
    cells: Vec<RimCell>,
    /// The indices in `cells` of those at the wall.
    walls: Vec<usize>,
    height: f64,
}

impl Rim {
    /// The rim points of every cell over the bottom.
    pub fn new(pan: &Pan, hf: &Heightfield) -> Self {
        let cells = hf
            .inside_cells()
            .iter()
            .map(|&c| {
                let (rim, normal) = nearest_rim(&pan.polygon, hf.centres[c]);
                RimCell { cell: c, rim, normal, at_wall: hf.wall[c] }
            })
            .collect::<Vec<RimCell>>();
        let walls = (0..cells.len()).filter(|&k| cells[k].at_wall).collect();
        Self { cells, walls, height: pan.height }
    }

    /// Takes what stands above the wall's height out of `hf` (its books
    /// included) and returns it per sector: a scene's rice beyond what the
    /// pan holds, before the first step.
    pub fn spill_above_wall(&self, hf: &mut Heightfield) -> Vec<Spill> {
        self.take(hf, false, |_, _, f| (f - self.height).max(0.0))
    }

    /// Over `dt` (s) under the force `force` (pan frame): the rice above each
    /// wall cell's cap that leaves over the rim as over a weir,
    /// `de/dt = −(C √|F| / l) e^{3/2}` for the head `e` over the cap (measured
    /// against the force), solved exactly: `e(dt) = e₀ / (1 + ½ C √|F| √e₀ dt / l)²`.
    /// A head left under `grain` (m), less than a grain, falls over at once.
    pub fn overflow(&self, hf: &mut Heightfield, force: Vector3<f64>, dt: f64, grain: f64) -> Vec<Spill> {
        let n = force.norm();
        if !(n > 0.0 && n.is_finite()) {
            return Vec::new();
        }
        let up = -force / n;
        // the head is measured against the force, which drives the overflow
        let k = WEIR * n.sqrt() / hf.l;
        // only the wall's cells can let rice over
        self.take(hf, true, |rc, m, f| {
            let e = f - self.low_rim_cap(rc, m, Some(up));
            if e <= 0.0 {
                return 0.0;
            }
            let left = e / (1.0 + 0.5 * k * e.sqrt() * dt).powi(2);
            if left < grain { e } else { e - left }
        })
    }

    /// Takes `leaves(cell, centre, height)` (m of height) out of each cell
    /// over the bottom (each at the wall, when `walls`) and returns it per sector.
    fn take(
        &self,
        hf: &mut Heightfield,
        walls: bool,
        leaves: impl Fn(&RimCell, Vector2<f64>, f64) -> f64,
    ) -> Vec<Spill> {
        let l2 = hf.l * hf.l;
        let mut sectors = [(0.0, Vector2::zeros(), Vector2::zeros()); SECTORS];
        let mut total = 0.0;
        let at_wall = walls.then_some(&self.walls);
        let cells = (0..at_wall.map_or(self.cells.len(), Vec::len)).map(|k| at_wall.map_or(k, |w| w[k]));
        for rc in cells.map(|k| &self.cells[k]) {
            let f = &mut hf.heights[rc.cell];
            let gone = leaves(rc, hf.centres[rc.cell], *f).min(*f);
            if gone > 0.0 {
                let v = gone * l2;
                *f -= gone;
                let k = sector_of(rc.normal);
                sectors[k].0 += v;
                sectors[k].1 += rc.rim * v;
                sectors[k].2 += rc.normal * v;
                total += v;
            }
        }
        if total <= 0.0 {
            return Vec::new();
        }
        hf.remove_volume(total);
        sectors
            .iter()
            .filter(|s| s.0 > 0.0)
            .map(|&(v, rim, normal)| {
                let at = rim / v;
                let outward =
                    normal.try_normalize(1e-12).unwrap_or_else(|| at.try_normalize(1e-12).unwrap_or(Vector2::x()));
                Spill {
                    at: Vector3::new(at.x, at.y, self.height),
                    outward: Vector3::new(outward.x, outward.y, 0.0),
                    volume: v,
                }
            })
            .collect()
    }

    /// The cap of a wall cell: the wall's height, lowered to the level of the
    /// rim point beside it (against the force) where that is lower.
    fn low_rim_cap(&self, rc: &RimCell, centre: Vector2<f64>, up: Option<Vector3<f64>>) -> f64 {
        let Some(u) = up else { return self.height };
        if u.z < -1e-9 {
            // pressed away from the bottom: the rice is not held by it (the
            // upper region takes it when the scene has one)
            return self.height;
        }
        let uz = u.z.max(1e-12);
        let cap = self.height + (rc.rim - centre).dot(&u.xy()) / uz;
        cap.clamp(0.0, self.height)
    }
}

/// The sector of an outward direction.
fn sector_of(normal: Vector2<f64>) -> usize {
    let a = normal.y.atan2(normal.x).rem_euclid(std::f64::consts::TAU);
    ((a / std::f64::consts::TAU * SECTORS as f64) as usize).min(SECTORS - 1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pan::{GRAVITY, wall_distance};

    #[test]
    fn distances_and_rim_points_of_a_square() {
        let v = |x, y| Vector2::new(x, y);
        let sq = [v(-1.0, -1.0), v(1.0, -1.0), v(1.0, 1.0), v(-1.0, 1.0)];
        assert!((wall_distance(&sq, v(0.5, 0.0)) - 0.5).abs() < 1e-12);
        assert!((wall_distance(&sq, v(2.0, 0.0)) + 1.0).abs() < 1e-12);
        let (p, n) = nearest_rim(&sq, v(0.2, 0.9));
        assert!((p - v(0.2, 1.0)).norm() < 1e-12 && (n - v(0.0, 1.0)).norm() < 1e-12);
    }

    #[test]
    fn a_level_pan_spills_what_stands_above_the_wall() {
        let pan = Pan::thesis();
        let mut hf = Heightfield::new(&pan, 21);
        let capacity = hf.inside_cells().len() as f64 * hf.l * hf.l * pan.height;
        hf.fill_flat(capacity + 1e-3);
        let rim = Rim::new(&pan, &hf);
        let out = rim.spill_above_wall(&mut hf);
        let spilled: f64 = out.iter().map(|s| s.volume).sum();
        assert!((spilled - 1e-3).abs() < 1e-12, "{spilled}");
        assert!((hf.volume - capacity).abs() < 1e-12 && (hf.height_volume() - capacity).abs() < 1e-12);
        assert!(hf.heights.iter().all(|&f| f <= pan.height + 1e-15));
        assert!(out.len() <= SECTORS);
    }

    #[test]
    fn a_vertical_pan_drains_its_low_wall_cells_within_a_second() {
        let pan = Pan::thesis();
        let mut hf = Heightfield::new(&pan, 21);
        hf.fill_flat(1.2e-3);
        let rim = Rim::new(&pan, &hf);
        // force along −y in the bottom plane: the weir drains a 2 cm head to below a grain in under 1 s
        let force = Vector3::new(0.0, -GRAVITY, 0.0);
        let first = rim.overflow(&mut hf, force, 1.0 / 240.0, 0.003);
        assert!(first.iter().all(|s| s.outward.y < 0.5), "{first:?}");
        assert!(!first.is_empty());
        for _ in 1..240 {
            rim.overflow(&mut hf, force, 1.0 / 240.0, 0.003);
        }
        let low = hf.inside_cells().iter().filter(|&&c| hf.wall[c] && hf.centres[c].y < -0.1);
        assert!(low.clone().count() > 0);
        assert!(low.into_iter().all(|&c| hf.heights[c] == 0.0));
    }

    #[test]
    fn the_weir_drains_the_same_over_a_second_at_any_step() {
        let pan = Pan::thesis();
        let mut hf = Heightfield::new(&pan, 21);
        let capacity = hf.inside_cells().len() as f64 * hf.l * hf.l * pan.height;
        hf.fill_flat(capacity + 2e-4);
        let rim = Rim::new(&pan, &hf);
        let level = Vector3::new(0.0, 0.0, -GRAVITY);
        let drained = |steps: usize| {
            let mut h = hf.clone();
            let gone: f64 =
                (0..steps).flat_map(|_| rim.overflow(&mut h, level, 0.1 / steps as f64, 0.0)).map(|s| s.volume).sum();
            (gone, h)
        };
        let (one, h1) = drained(1);
        let (many, h100) = drained(100);
        assert!(one > 0.0 && (one - many).abs() < 1e-12 * one, "{one} vs {many}");
        assert!((h1.volume - h100.volume).abs() < 1e-15);
        // a head of a few millimetres drains over a tenth of a second, not at once
        let head = 2e-4 / (hf.inside_cells().len() as f64 * hf.l * hf.l);
        let wall_cells = hf.inside_cells().iter().filter(|&&c| hf.wall[c]).count() as f64;
        assert!(one < wall_cells * head * hf.l * hf.l, "{one}");
    }
}
