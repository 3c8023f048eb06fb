//! The rice that fell off the pan and lies on the table (or the stove top)
//! at `floor_z`: spilled, out of play, kept where it came down so it can be
//! drawn and measured.

use std::collections::BTreeMap;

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
}

impl Table {
    /// Puts `volume` (m³) down where it came down, `at` (world x, y; m).
    /// A point that is not finite is put at the origin's patch.
    pub fn put(&mut self, at: Vector2<f64>, volume: f64) {
        let index = |x: f64| if x.is_finite() { (x / PATCH).floor().clamp(-1e9, 1e9) as i64 } else { 0 };
        *self.patches.entry((index(at.x), index(at.y))).or_insert(0.0) += volume;
    }

    /// The patches: centre (world x, y; m) and the volume lying there (m³),
    /// in a fixed order.
    pub fn patches(&self) -> Vec<(Vector2<f64>, f64)> {
        let centre = |i: i64| (i as f64 + 0.5) * PATCH;
        self.patches.iter().map(|(&(i, j), &v)| (Vector2::new(centre(i), centre(j)), v)).collect()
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
    fn a_point_that_is_not_finite_still_counts() {
        let mut t = Table::default();
        t.put(Vector2::new(f64::NAN, f64::INFINITY), 1e-6);
        assert_eq!(t.patches().len(), 1);
        assert_eq!(t.volume(), 1e-6);
    }
}
