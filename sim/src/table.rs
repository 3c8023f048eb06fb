//! The rice that fell off the pan and lies on the table (or the stove top)
//! at `floor_z`: spilled, out of play, kept where it came down so it can be
//! drawn and measured.

use std::collections::{BTreeMap, VecDeque};

use nalgebra::Vector2;

/// The side of a patch of table the fallen rice is gathered in (m): 2 cm, a
/// few grains across, so a clump of 0.6 cm³ lies 1.5 mm deep.
pub const PATCH: f64 = 0.02;

/// Rice lying on the table, gathered in square patches of [`PATCH`] (world
/// frame, relative to the pan's rest centre).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Table {
    /// Volume (m³) per patch, keyed by the patch's indices along x and y.
    patches: BTreeMap<(i64, i64), f64>,
    /// The steepest the rice stands between neighbouring patches: `tan φ`
    /// of the angle of repose (`None`: it stays where it fell).
    slope: Option<f64>,
}

impl Table {
    /// A bare table whose rice stands no steeper than `repose_deg` (°).
    pub fn new(repose_deg: f64) -> Self {
        let slope = repose_deg.to_radians().tan();
        Self { patches: BTreeMap::new(), slope: (slope.is_finite() && slope > 0.0).then_some(slope) }
    }

    /// Puts `volume` (m³) down where it came down, `at` (world x, y; m);
    /// a heap steeper than the repose between patches slides down onto its
    /// neighbours. A point that is not finite is put at the origin's patch;
    /// a volume that is not finite and above zero is kept where it fell.
    pub fn put(&mut self, at: Vector2<f64>, volume: f64) {
        let index = |x: f64| if x.is_finite() { (x / PATCH).floor().clamp(-1e9, 1e9) as i64 } else { 0 };
        let key = (index(at.x), index(at.y));
        *self.patches.entry(key).or_insert(0.0) += volume;
        if let (Some(slope), true) = (self.slope, volume.is_finite() && volume > 0.0) {
            self.slide_from(key, slope);
        }
    }

    /// The rice of `start` and of every patch it reaches slides down to its
    /// lower neighbours until no step between patches is over `slope`·[`PATCH`]:
    /// a move brings one step down to the slope, and a patch that lost rice
    /// has its uphill neighbours looked at again. Rice only moves between
    /// patches, so the volume is kept.
    fn slide_from(&mut self, start: (i64, i64), slope: f64) {
        const AROUND: [(i64, i64); 4] = [(1, 0), (-1, 0), (0, 1), (0, -1)];
        let (area, allowed) = (PATCH * PATCH, slope * PATCH);
        let near = |k: (i64, i64), d: (i64, i64)| (k.0.saturating_add(d.0), k.1.saturating_add(d.1));
        let mut queue = VecDeque::from([start]);
        // every move lowers the heap; the bound only guards against rounding
        let mut moves = 0usize;
        while let Some(k) = queue.pop_front() {
            for d in AROUND {
                let n = near(k, d);
                let (here, there) =
                    (self.patches.get(&k).copied().unwrap_or(0.0), self.patches.get(&n).copied().unwrap_or(0.0));
                let excess = (here - there) / area - allowed;
                if excess.is_nan() || excess <= 1e-9 || moves > 1_000_000 {
                    continue;
                }
                let moved = 0.5 * excess * area;
                self.patches.insert(k, here - moved);
                *self.patches.entry(n).or_insert(0.0) += moved;
                moves += 1;
                queue.push_back(n);
                queue.extend(AROUND.map(|e| near(k, e)));
                queue.push_back(k);
            }
        }
    }

    /// The patches: centre (world x, y; m) and the volume lying there (m³),
    /// in a fixed order.
    pub fn patches(&self) -> Vec<(Vector2<f64>, f64)> {
        let centre = |i: i64| (i as f64 + 0.5) * PATCH;
        self.patches.iter().map(|(&(i, j), &v)| (Vector2::new(centre(i), centre(j)), v)).collect()
    }

    /// The steepest step between neighbouring patches (rise over run): at
    /// most `tan φ` of the angle of repose once the rice has slid.
    pub fn steepest(&self) -> f64 {
        let height = |k: &(i64, i64)| self.patches.get(k).copied().unwrap_or(0.0) / (PATCH * PATCH);
        let mut most = 0.0f64;
        for (&(i, j), &v) in &self.patches {
            let here = v / (PATCH * PATCH);
            for n in [(i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)] {
                most = most.max((here - height(&n)) / PATCH);
            }
        }
        most
    }

    /// All the rice on the table (m³).
    pub fn volume(&self) -> f64 {
        self.patches.values().sum()
    }

    /// The centre of the rice on the table (world x, y; m), `None` when bare.
    pub fn centre(&self) -> Option<Vector2<f64>> {
        let volume = self.volume();
        (volume > 0.0).then(|| self.patches().iter().map(|(c, v)| c * *v).sum::<Vector2<f64>>() / volume)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rice_lies_in_the_patch_it_fell_on_and_adds_up() {
        let mut t = Table::default();
        assert_eq!(t.centre(), None);
        t.put(Vector2::new(0.301, -0.099), 1e-6);
        t.put(Vector2::new(0.319, -0.081), 2e-6);
        t.put(Vector2::new(-0.301, 0.0), 1e-6);
        let p = t.patches();
        assert_eq!(p.len(), 2);
        assert!((t.volume() - 4e-6).abs() < 1e-18);
        // the two near (0.31, −0.09) share the patch [0.30, 0.32) × [−0.10, −0.08)
        let near = p.iter().find(|(c, _)| c.x > 0.0).map(|&(c, v)| (c, v));
        let Some((c, v)) = near else { panic!("no patch at +x: {p:?}") };
        assert!((c - Vector2::new(0.31, -0.09)).norm() < 1e-12 && (v - 3e-6).abs() < 1e-18);
        let centre = t.centre().unwrap_or_default();
        assert!((centre.x - (0.31 * 3.0 - 0.31) / 4.0).abs() < 1e-12, "{centre}");
    }

    #[test]
    fn a_heap_slides_down_to_the_angle_of_repose_and_keeps_its_volume() {
        let mut t = Table::new(30.0);
        // 200 cm³ poured on one spot, a clump at a time
        for _ in 0..200 {
            t.put(Vector2::new(0.001, 0.001), 1e-6);
        }
        assert!((t.volume() - 2e-4).abs() < 1e-15, "{}", t.volume());
        let heights: BTreeMap<(i64, i64), f64> = t.patches.iter().map(|(&k, &v)| (k, v / (PATCH * PATCH))).collect();
        assert!(t.steepest() <= 30f64.to_radians().tan() + 1e-6, "{}", t.steepest());
        assert!(heights.values().all(|&h| h >= 0.0));
        // a 30° cone of 200 cm³ is 6.9 cm in radius and 4.0 cm high, about
        // the patch it fell on
        let top = heights.values().copied().fold(0.0, f64::max);
        assert!(top > 0.03 && top < 0.07, "{top}");
        let centre = t.centre().unwrap_or_default();
        assert!((centre - Vector2::new(0.01, 0.01)).norm() < 0.002, "{centre}");
        // a heap poured next to another: the slopes between them hold too
        let mut two = Table::new(30.0);
        two.put(Vector2::new(0.09, 0.09), 1e-3);
        two.put(Vector2::new(0.07, -0.01), 3e-4);
        assert!(two.steepest() <= 30f64.to_radians().tan() + 1e-6, "{}", two.steepest());
        assert!((two.volume() - 1.3e-3).abs() < 1e-15);
        // without a repose it stays where it fell
        let mut heap = Table::default();
        heap.put(Vector2::new(0.001, 0.001), 2e-4);
        assert_eq!(heap.patches().len(), 1);
    }

    #[test]
    fn a_point_that_is_not_finite_still_counts() {
        let mut t = Table::default();
        t.put(Vector2::new(f64::NAN, f64::INFINITY), 1e-6);
        assert_eq!(t.patches().len(), 1);
        assert_eq!(t.volume(), 1e-6);
    }
}
