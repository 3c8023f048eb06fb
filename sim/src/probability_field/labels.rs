//! Cell labels (3.26) by column: a column of the field is either outside
//! the bottom polygon or over it, and then its layers run below the bed,
//! inside the pan, above the rim, in that order, so two layer numbers per
//! column give every cell's label without storing one per cell.

use nalgebra::{Vector2, Vector3};

use super::label;
use crate::pan::Pan;

/// The label of point `p` (pan frame) against the pan (3.26).
pub(super) fn label_of(pan: &Pan, p: Vector3<f64>) -> u8 {
    if !pan.contains(Vector2::new(p.x, p.y)) {
        label::OUTSIDE
    } else if p.z < pan.bed(p.xy()) {
        label::BELOW
    } else if p.z < pan.height {
        label::INSIDE
    } else {
        label::ABOVE
    }
}

/// Per column (x fastest): [`Column::OUTSIDE`], or the first layer whose
/// centre is not below the bed and the first not below the rim.
#[derive(Debug, Clone)]
pub(super) struct ColumnLabels {
    nx: usize,
    columns: Vec<Column>,
}

#[derive(Debug, Clone, Copy)]
struct Column {
    bed: u32,
    rim: u32,
}

impl Column {
    /// A column outside the bottom polygon.
    const OUTSIDE: Self = Self { bed: u32::MAX, rim: u32::MAX };
}

impl ColumnLabels {
    /// The labels of a field of `dims` cells of side `l` with cell
    /// (0, 0, 0) centred at `origin`: what [`label_of`] gives at each
    /// cell's centre, found per column by bisection on its layers.
    pub fn new(pan: &Pan, dims: [usize; 3], l: f64, origin: Vector3<f64>) -> Self {
        let z = |k: usize| origin.z + k as f64 * l;
        // the centres' heights rise with k, so each test holds on a prefix of layers
        let first_not = |below: &dyn Fn(f64) -> bool| {
            let (mut lo, mut hi) = (0, dims[2]);
            while lo < hi {
                let mid = (lo + hi) / 2;
                if below(z(mid)) { lo = mid + 1 } else { hi = mid }
            }
            lo as u32
        };
        let mut columns = Vec::with_capacity(dims[0] * dims[1]);
        for j in 0..dims[1] {
            for i in 0..dims[0] {
                let xy = Vector2::new(origin.x + i as f64 * l, origin.y + j as f64 * l);
                columns.push(if pan.contains(xy) {
                    let bed = pan.bed(xy);
                    Column { bed: first_not(&|z| z < bed), rim: first_not(&|z| z < pan.height) }
                } else {
                    Column::OUTSIDE
                });
            }
        }
        Self { nx: dims[0], columns }
    }

    /// The label of cell (i, j, k).
    pub fn at(&self, i: usize, j: usize, k: usize) -> u8 {
        let c = self.columns[j * self.nx + i];
        let k = k as u32;
        if c.bed == u32::MAX {
            label::OUTSIDE
        } else if k < c.bed {
            label::BELOW
        } else if k < c.rim {
            label::INSIDE
        } else {
            label::ABOVE
        }
    }

    /// The bytes the table takes on the heap.
    pub fn bytes(&self) -> usize {
        self.columns.capacity() * std::mem::size_of::<Column>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::heightfield::Heightfield;
    use crate::probability_field::ProbabilityField;

    #[test]
    fn column_labels_are_the_labels_of_every_cell_centre() {
        let wok = || Pan::wok(0.39, 0.13, 64).unwrap();
        for (pan, n, nz) in [(Pan::thesis(), 21, 23), (Pan::thesis(), 30, 9), (wok(), 25, 27), (wok(), 40, 20)] {
            let hf = Heightfield::new(&pan, n);
            let f = ProbabilityField::new(&pan, &hf, nz);
            let mut seen = [0; 4];
            for c in 0..f.cell_count() {
                assert_eq!(f.label(c), label_of(&pan, f.centre(c)), "cell {:?}", f.ijk(c));
                seen[f.label(c) as usize] += 1;
            }
            assert!(seen.iter().all(|&s| s > 0), "every label occurs: {seen:?}");
        }
    }
}
