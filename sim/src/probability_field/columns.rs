//! The field's rice by columns and patches: the heightfield written in
//! (3.85–3.89), the cells below its surface (3.101), patches of rice, and
//! the contents following a turn of the pan.

use std::iter::StepBy;
use std::ops::RangeInclusive;

use nalgebra::{Matrix3, Vector3};

use super::{CellBox, ProbabilityField};
use crate::heightfield::Heightfield;

impl ProbabilityField {
    /// Moves the contents as rice fixed in the world appears in a pan that
    /// turned about its origin: each cell's expectation goes to where
    /// `r = R(−Δθ)` takes its centre, shared trilinearly among the eight
    /// cells around that point (which keeps the centroid exactly where `r`
    /// takes it, and the total), among those the no-crossing rule (3.26)
    /// lets it reach from its own cell's label: the pan that turns into the
    /// rice pushes it, rather than the rice going through the bottom or a
    /// wall. What would leave the field goes to its outermost cells, the
    /// conversion regions, and leaves from there. Not in the thesis, whose
    /// field turns with the pan (3.21).
    pub fn rotate_contents(&mut self, r: &Matrix3<f64>) {
        let Some(b) = self.occupied else { return };
        let mut held = Vec::with_capacity(self.sums.count);
        self.e.runs_mut(b, |run, cells| {
            for (di, e) in cells.iter_mut().enumerate().filter(|(_, e)| **e > 0.0) {
                held.push(([run.i + di, run.j, run.k], std::mem::take(e)));
            }
        });
        // where r takes cell (i, j, k)'s centre, as a sum of three steps
        let (at0, steps) = (r * self.origin, [r.column(0) * self.l, r.column(1) * self.l, r.column(2) * self.l]);
        let (mut lo, mut hi) = ([usize::MAX; 3], [0; 3]);
        // per corner, the brick it fell in last: the next cell's corner is most often in it too
        let mut near = [(usize::MAX, 0); 8];
        for (ijk, amount) in held {
            let at = at0 + steps[0] * ijk[0] as f64 + steps[1] * ijk[1] as f64 + steps[2] * ijk[2] as f64;
            let s = i16::from(self.labels.at(ijk[0], ijk[1], ijk[2]));
            let mut corners = self.trilinear(at);
            for (c, w) in corners.iter_mut() {
                if (i16::from(self.labels.at(c[0], c[1], c[2])) - s).abs() > 1 {
                    *w = 0.0;
                }
            }
            let reach: f64 = corners.iter().map(|c| c.1).sum();
            // no cell the rule lets it reach: the rice stays where it was
            let (corners, share) =
                if reach > 0.0 { (&corners[..], amount / reach) } else { (&[(ijk, 1.0)][..], amount) };
            for ((c, w), near) in corners.iter().zip(&mut near).filter(|c| c.0.1 > 0.0) {
                *self.e.get_mut_near(*c, near) += share * w;
                for a in 0..3 {
                    (lo[a], hi[a]) = (lo[a].min(c[a]), hi[a].max(c[a]));
                }
            }
        }
        self.occupied = (lo[0] != usize::MAX).then_some(CellBox { lo, hi });
        self.settle();
    }

    /// The eight cells around `p` (pan frame) with their trilinear weights,
    /// the indices clamped to the field.
    pub(super) fn trilinear(&self, p: Vector3<f64>) -> [([usize; 3], f64); 8] {
        let rel = (p - self.origin) / self.l;
        let mut base = [0usize; 3];
        let mut frac = [0.0; 3];
        for a in 0..3 {
            let top = self.dims[a] as f64 - 1.0;
            let x = rel[a].clamp(0.0, top);
            // x ≥ 0: truncation is the floor
            let lo = ((x as usize) as f64).min((top - 1.0).max(0.0));
            base[a] = lo as usize;
            frac[a] = (x - lo).min(1.0);
        }
        std::array::from_fn(|corner| {
            let mut ijk = base;
            let mut w = 1.0;
            for a in 0..3 {
                let high = corner >> a & 1 == 1;
                if high {
                    ijk[a] = (base[a] + 1).min(self.dims[a] - 1);
                }
                w *= if high { frac[a] } else { 1.0 - frac[a] };
            }
            (ijk, w)
        })
    }

    /// The rice in square patches of about `side` metres (whole columns,
    /// at least one): per patch holding rice, the centre of its rice (pan
    /// frame) and what it holds (`ΣE`).
    pub fn patches(&self, side: f64) -> Vec<(Vector3<f64>, f64)> {
        let Some(b) = self.occupied else { return Vec::new() };
        let per = (side / self.l).round().max(1.0) as usize;
        let across = |a: usize| (b.hi[a] - b.lo[a]) / per + 1;
        let mut sums = vec![(Vector3::zeros(), 0.0); across(0) * across(1)];
        self.e.runs(b, |run, cells| {
            let (j, k) = (run.j, run.k);
            for (i, &v) in (run.i..).zip(cells).filter(|c| *c.1 > 0.0) {
                let patch = &mut sums[(j - b.lo[1]) / per * across(0) + (i - b.lo[0]) / per];
                patch.0 += Vector3::new(i as f64, j as f64, k as f64) * v;
                patch.1 += v;
            }
        });
        sums.into_iter().filter(|p| p.1 > 0.0).map(|(m, e)| (self.origin + m / e * self.l, e)).collect()
    }

    /// The heightfield column (i+1, j+1) of heightfield cell `hc`.
    pub fn column_of(&self, hf: &Heightfield, hc: usize) -> (usize, usize) {
        (hc % hf.n + 1, hc / hf.n + 1)
    }

    /// The heights written into an empty field ([`ProbabilityField::write_columns`])
    /// holding exactly `total` (m³ × δ): the rice thrown up (3.85–3.89).
    pub fn fill_columns(&mut self, hf: &Heightfield, heights: &[f64], delta: f64, total: f64) {
        self.write_columns(hf, heights, delta);
        self.e_up = total;
        self.settle();
    }

    /// Writes the heights into the field column by column (3.85–3.89): per
    /// cell `k = ⌊f/l⌋` full cells of `l³` from the bottom up and one partial
    /// cell holding the rest, all scaled by `δ`. Rice taller than the field's
    /// headroom is stacked into its top interior layer.
    fn write_columns(&mut self, hf: &Heightfield, heights: &[f64], delta: f64) {
        let cells = self.l * self.l;
        let top = self.dims[2] - 2;
        for &hc in hf.inside_cells() {
            let f = heights[hc];
            if f <= 0.0 {
                continue;
            }
            let (i, j) = self.column_of(hf, hc);
            let bed = hf.bed[hc];
            if bed > 0.0 {
                self.write_column_over(i, j, bed, f, delta);
                continue;
            }
            let full = (f / self.l).floor();
            let mut left = f * cells;
            let mut n = 0usize;
            while left > 0.0 {
                let k = (1 + n).min(top);
                let put = if (n as f64) < full && k < top { self.l.powi(3).min(left) } else { left };
                let c = self.index(i, j, k);
                self.add(c, put * delta);
                left -= put;
                n += 1;
            }
        }
    }

    /// One column of rice from `bed` to `bed + f` (m) into column (i, j):
    /// each layer takes the part of it within its height; what rises past
    /// the top interior layer is stacked into it.
    fn write_column_over(&mut self, i: usize, j: usize, bed: f64, f: f64, delta: f64) {
        let (l, top) = (self.l, self.dims[2] - 2);
        let (from, to) = (bed, bed + f);
        let first = ((from / l).floor() as usize + 1).min(top);
        let mut k = first;
        let mut left = f * l * l;
        while left > 0.0 {
            let (lo, hi) = ((k - 1) as f64 * l, k as f64 * l);
            let put = if k >= top { left } else { ((hi.min(to) - lo.max(from)).max(0.0) * l * l).min(left) };
            if put > 0.0 {
                let c = self.index(i, j, k);
                self.add(c, put * delta);
                left -= put;
            }
            if k >= top {
                break;
            }
            k += 1;
        }
    }

    /// The cells of each heightfield column from the bottom up to the one
    /// holding the surface (`n = 0..=⌊f/l⌋`, 3.101), as far as they lie in
    /// the occupied box (the others hold nothing): per column its
    /// heightfield cell and the flat indices of those cells.
    pub fn cells_below_surface(&self, hf: &Heightfield) -> Vec<(usize, StepBy<RangeInclusive<usize>>)> {
        let Some(b) = self.occupied else { return Vec::new() };
        let (top, layer) = (self.dims[2] - 1, self.dims[0] * self.dims[1]);
        let mut out = Vec::new();
        for &hc in hf.inside_cells() {
            let (i, j) = self.column_of(hf, hc);
            let k_top = (1 + ((hf.bed[hc] + hf.heights[hc]) / self.l).floor() as usize).min(top).min(b.hi[2]);
            let k_low = b.lo[2].max(1);
            if (b.lo[0]..=b.hi[0]).contains(&i) && (b.lo[1]..=b.hi[1]).contains(&j) && k_low <= k_top {
                out.push((hc, (self.index(i, j, k_low)..=self.index(i, j, k_top)).step_by(layer)));
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::field;
    use super::*;

    #[test]
    fn patches_hold_the_field_s_rice_in_few_particles() {
        let (_, _, mut f) = field();
        for (i, j, k) in [(3, 3, 2), (4, 3, 5), (15, 16, 3), (16, 16, 4), (11, 11, 11)] {
            f.add(f.index(i, j, k), 1e-6 * (i + k) as f64);
        }
        let columns = f.patches(0.0);
        let patches = f.patches(0.03);
        assert_eq!(columns.len(), 5, "one per column");
        assert_eq!(patches.len(), 3, "two cells apart share a 3 cm patch");
        for list in [&columns, &patches] {
            assert!((list.iter().map(|p| p.1).sum::<f64>() - f.e_up).abs() < 1e-18);
            let moment: Vector3<f64> = list.iter().map(|p| p.0 * p.1).sum();
            assert!((moment / f.e_up - f.centroid().unwrap()).norm() < 1e-12);
        }
    }

    #[test]
    fn turning_the_contents_moves_their_centroid_with_the_turn() {
        let (_, _, mut f) = field();
        for (i, j, k) in [(10, 10, 5), (11, 10, 5), (10, 12, 6), (9, 9, 4)] {
            let c = f.index(i, j, k);
            f.add(c, 1e-6 * (i + j) as f64);
        }
        let before = f.centroid().unwrap();
        let r = *nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), 0.3).matrix();
        f.rotate_contents(&r);
        assert!((f.centroid().unwrap() - r * before).norm() < 1e-12);
        assert!((f.stored_cells().map(|c| c.1).sum::<f64>() - f.e_up).abs() < 1e-18);
    }

    #[test]
    fn columns_hold_the_heightfield_volume() {
        let (_, mut hf, mut f) = field();
        hf.fill_flat(1.2e-3);
        hf.heights[220] = 0.05; // a tall column: 3 full cells and a partial one
        hf.volume = hf.height_volume();
        let heights = hf.heights.clone();
        f.write_columns(&hf, &heights, 1.0);
        assert!((f.e_up - hf.volume).abs() < 1e-15);
        let (i, j) = f.column_of(&hf, 220);
        let l3 = f.l.powi(3);
        for k in 1..=3 {
            assert!((f.expected(f.index(i, j, k)) - l3).abs() < 1e-18);
        }
        let rest = 0.05 * f.l * f.l - 3.0 * l3;
        assert!((f.expected(f.index(i, j, 4)) - rest).abs() < 1e-18);
        assert_eq!(f.expected(f.index(i, j, 5)), 0.0);
    }
}
