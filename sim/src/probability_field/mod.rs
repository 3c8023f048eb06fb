//! The upper region: the existence probability field (3.3).
//!
//! A 3D grid fixed to the pan with the heightfield's spacing `l`, its XY
//! cells aligned with the heightfield's (one cell of margin on every side),
//! the pan bottom on the boundary between layers 0 and 1, and the rest of
//! the layers above as headroom `L_up`. The outer layer of cells on each of
//! the six faces is a conversion region `B_1..B_6` (3.15).
//!
//! Each cell stores its expected volume `E = E_up·f` (3.6) directly, so
//! `f = E/E_up` and `E_up = ΣE` (3.7). The cells are stored in bricks that
//! exist only where rice is or a hypersurface reaches ([`bricks`]), and the
//! labels by column ([`labels`]): memory and work follow the occupied cells,
//! not the grid. A step's relaxation passes over those cells once (decay,
//! targets, dust, sums) in flat index order: the count `N_e` (3.17) and the
//! centroid `G_E` (3.8) are kept up to date as cells change, not counted again.

mod bricks;
mod columns;
#[cfg(test)]
mod dense_reference;
mod labels;
mod relax;

use nalgebra::Vector3;

use self::bricks::Bricks;
use self::labels::{ColumnLabels, label_of};
use super::heightfield::Heightfield;
use super::pan::Pan;

/// Cell labels (3.26): where a cell lies relative to the pan.
pub mod label {
    /// Over the bottom, inside the pan's cylinder, below the rim.
    pub const INSIDE: u8 = 0;
    /// Over the bottom, above the rim.
    pub const ABOVE: u8 = 1;
    /// Outside the bottom polygon in XY.
    pub const OUTSIDE: u8 = 2;
    /// Over the bottom polygon in XY, below the bottom.
    pub const BELOW: u8 = 3;
}

/// An axis-aligned box of cell indices, inclusive.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CellBox {
    /// Lowest indices.
    pub lo: [usize; 3],
    /// Highest indices.
    pub hi: [usize; 3],
}

impl CellBox {
    /// The smallest box holding both.
    pub fn union(self, o: Self) -> Self {
        Self { lo: [0, 1, 2].map(|i| self.lo[i].min(o.lo[i])), hi: [0, 1, 2].map(|i| self.hi[i].max(o.hi[i])) }
    }

    fn grow(b: Option<Self>, i: [usize; 3]) -> Self {
        match b {
            None => Self { lo: i, hi: i },
            Some(b) => b.union(Self { lo: i, hi: i }),
        }
    }
}

/// The existence probability field. `E_up`, the occupied box and the sums
/// over the cells holding rice are kept true by its own methods only.
#[derive(Debug, Clone)]
pub struct ProbabilityField {
    /// Cells along x, y, z.
    pub(crate) dims: [usize; 3],
    /// Spacing (m).
    pub(crate) l: f64,
    /// Centre of cell (0, 0, 0) in the pan frame.
    pub(crate) origin: Vector3<f64>,
    /// Expected volume per cell (m³ × δ), 0 outside its bricks.
    e: Bricks,
    /// Labels per column (see [`label`]).
    labels: ColumnLabels,
    /// `E_up`, kept exact: what the cells must hold.
    e_up: f64,
    /// Holds every cell with `E > 0` (after a [`ProbabilityField::take`] it
    /// may be larger than the smallest such box until the next settle).
    occupied: Option<CellBox>,
    /// What the cells hold: `N_e`, `ΣE` and `ΣE·M`.
    sums: Sums,
}

/// Running sums over the cells with `E > 0`.
#[derive(Debug, Clone, Copy, Default)]
struct Sums {
    /// `N_e` (3.17).
    count: usize,
    /// `ΣE` (equal to `E_up` but for rounding).
    held: f64,
    /// `ΣE·M_IJK`, for the centroid (3.8).
    moment: Vector3<f64>,
}

/// The six conversion regions: (axis, at the high end?). Inward normals
/// (3.15) are `+axis` for the low faces and `−axis` for the high ones.
pub const FACES: [(usize, bool); 6] = [(0, false), (0, true), (1, false), (1, true), (2, false), (2, true)];

impl ProbabilityField {
    /// A field of `nz` layers over the heightfield `hf` (its XY has
    /// `hf.n + 2` cells).
    pub fn new(pan: &Pan, hf: &Heightfield, nz: usize) -> Self {
        let n = hf.n + 2;
        let dims = [n, n, nz.max(3)];
        let l = hf.l;
        let half = (n as f64 - 1.0) / 2.0;
        let origin = Vector3::new(-half * l, -half * l, -0.5 * l);
        Self {
            dims,
            l,
            origin,
            e: Bricks::new(dims),
            labels: ColumnLabels::new(pan, dims, l, origin),
            e_up: 0.0,
            occupied: None,
            sums: Sums::default(),
        }
    }

    /// Cells along x, y, z.
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    /// Cell spacing (m).
    pub fn l(&self) -> f64 {
        self.l
    }

    /// Centre of cell (0, 0, 0), pan frame (m).
    pub fn origin(&self) -> Vector3<f64> {
        self.origin
    }

    /// `E_up` (3.7): the expected volume the field holds (m³ × δ).
    pub fn e_up(&self) -> f64 {
        self.e_up
    }

    /// The bytes the field's cells and labels take on the heap.
    pub fn heap_bytes(&self) -> usize {
        self.e.bytes() + self.labels.bytes()
    }

    /// The most [`ProbabilityField::heap_bytes`] has been.
    pub fn peak_heap_bytes(&self) -> usize {
        self.e.peak_bytes() + self.labels.bytes()
    }

    /// The number of cells, `dims` multiplied.
    pub fn cell_count(&self) -> usize {
        self.dims.iter().product()
    }

    /// The expected volume `E` of cell `c` (m³ × δ).
    pub fn expected(&self, c: usize) -> f64 {
        self.e.get(self.ijk(c))
    }

    /// The label of cell `c` (see [`label`]).
    pub fn label(&self, c: usize) -> u8 {
        let [i, j, k] = self.ijk(c);
        self.labels.at(i, j, k)
    }

    /// The label of cell (i, j, k) (see [`label`]).
    pub fn label_ijk(&self, i: usize, j: usize, k: usize) -> u8 {
        self.labels.at(i, j, k)
    }

    /// The cells holding rice and what each holds (m³ × δ), in index order.
    pub fn occupied_cells(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        let mut out = Vec::with_capacity(self.sums.count);
        if let Some(b) = self.occupied {
            self.e.runs(b, |run, cells| {
                let first = self.index(run.i, run.j, run.k);
                out.extend(cells.iter().enumerate().filter(|c| *c.1 > 0.0).map(|(d, &e)| (first + d, e)));
            });
        }
        out.into_iter()
    }

    /// Every cell the field stores (those outside hold 0) and its value,
    /// in no particular order: for checks over all the cells.
    pub fn stored_cells(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        self.e.stored().map(|([i, j, k], e)| (self.index(i, j, k), e))
    }

    /// Bricks of cells the field stores now.
    pub fn stored_bricks(&self) -> usize {
        self.e.live()
    }

    /// The flat index of cell (i, j, k).
    pub fn index(&self, i: usize, j: usize, k: usize) -> usize {
        (k * self.dims[1] + j) * self.dims[0] + i
    }

    /// The (i, j, k) of a flat index.
    pub fn ijk(&self, c: usize) -> [usize; 3] {
        let [nx, ny, _] = self.dims;
        [c % nx, (c / nx) % ny, c / (nx * ny)]
    }

    /// Centre `M_IJK` of a cell, pan frame.
    pub fn centre(&self, c: usize) -> Vector3<f64> {
        let [i, j, k] = self.ijk(c);
        self.origin + Vector3::new(i as f64, j as f64, k as f64) * self.l
    }

    /// The cell holding point `p` (pan frame), if inside the field.
    pub fn cell_at(&self, p: Vector3<f64>) -> Option<[usize; 3]> {
        let rel = (p - self.origin) / self.l;
        let mut out = [0; 3];
        for a in 0..3 {
            let v = (rel[a] + 0.5).floor();
            if !(v >= 0.0 && v < self.dims[a] as f64) {
                return None;
            }
            out[a] = v as usize;
        }
        Some(out)
    }

    /// Whether `p` lies in the field's interior (not in a conversion region).
    pub fn in_interior(&self, p: Vector3<f64>) -> bool {
        self.cell_at(p).is_some_and(|c| (0..3).all(|a| c[a] > 0 && c[a] + 1 < self.dims[a]))
    }

    /// Whether `p` lies anywhere in the field (conversion regions included).
    pub fn contains(&self, p: Vector3<f64>) -> bool {
        self.cell_at(p).is_some()
    }

    /// The label of the point `p` (3.26), for the hypersurface's centre.
    pub fn label_at(&self, pan: &Pan, p: Vector3<f64>) -> u8 {
        label_of(pan, p)
    }

    /// The conversion region a cell belongs to (the first face of [`FACES`]
    /// it lies on), or `None` for interior cells.
    pub fn region_of(&self, c: usize) -> Option<usize> {
        let ijk = self.ijk(c);
        FACES.iter().position(|&(a, high)| if high { ijk[a] + 1 == self.dims[a] } else { ijk[a] == 0 })
    }

    /// The box of cells holding rice, if any.
    pub fn occupied(&self) -> Option<CellBox> {
        self.occupied
    }

    /// Whether the field holds nothing.
    pub fn is_empty(&self) -> bool {
        self.occupied.is_none()
    }

    /// Iterates the flat indices of a box.
    pub fn cells_in(&self, b: CellBox) -> impl Iterator<Item = usize> + '_ {
        (b.lo[2]..=b.hi[2]).flat_map(move |k| {
            (b.lo[1]..=b.hi[1]).flat_map(move |j| (b.lo[0]..=b.hi[0]).map(move |i| self.index(i, j, k)))
        })
    }

    /// The distance (m) from the pan's origin to the farthest corner of the
    /// occupied box (0 when empty): how far the rice is from the axis of
    /// any turn of the pan at most.
    pub fn reach(&self) -> f64 {
        let Some(b) = self.occupied else { return 0.0 };
        let corner = |a: usize| {
            let at = |i: usize| (self.origin[a] + i as f64 * self.l).abs() + 0.5 * self.l;
            at(b.lo[a]).max(at(b.hi[a]))
        };
        Vector3::new(corner(0), corner(1), corner(2)).norm()
    }

    /// `N_e` (3.17): cells with `E > 0`.
    pub fn occupied_count(&self) -> usize {
        self.sums.count
    }

    /// The centroid `G_E` (3.8), pan frame.
    pub fn centroid(&self) -> Option<Vector3<f64>> {
        (self.occupied.is_some() && self.sums.held > 0.0).then(|| self.sums.moment / self.sums.held)
    }

    /// Adds `amount` to cell `c`.
    pub fn add(&mut self, c: usize, amount: f64) {
        if amount > 0.0 {
            let ijk = self.ijk(c);
            let e = self.e.get_mut(ijk);
            if *e > 0.0 {
                self.sums.count -= 1;
            }
            *e += amount;
            self.e_up += amount;
            self.sums.held += amount;
            self.sums.count += 1;
            self.sums.moment += self.centre(c) * amount;
            self.occupied = Some(CellBox::grow(self.occupied, ijk));
        }
    }

    /// Removes everything in cells `cells`, returning what they held.
    /// The other cells keep their values (they hold `E_up` less what was
    /// taken); the box shrinks at the next settle.
    pub fn take(&mut self, cells: &[usize]) -> f64 {
        let mut taken = 0.0;
        for &c in cells {
            let v = self.e.take(self.ijk(c));
            if v > 0.0 {
                taken += v;
                self.sums.count -= 1;
                self.sums.moment -= self.centre(c) * v;
            }
        }
        if taken > 0.0 {
            self.e_up = (self.e_up - taken).max(0.0);
            self.sums.held -= taken;
            if self.sums.count == 0 {
                self.clear();
            }
        }
        taken
    }

    /// Removes `fraction` (at most 1) of what each of cells `cells` holds,
    /// returning it.
    pub fn take_part(&mut self, cells: &[usize], fraction: f64) -> f64 {
        if fraction >= 1.0 {
            return self.take(cells);
        }
        let mut taken = 0.0;
        let mut emptied = Vec::new();
        for &c in cells {
            let ijk = self.ijk(c);
            let e = self.e.get(ijk);
            let v = e * fraction.max(0.0);
            if v > 0.0 && e - v <= 0.0 {
                // all of it, to rounding: taken as a whole cell
                emptied.push(c);
            } else if v > 0.0 {
                *self.e.get_mut(ijk) -= v;
                taken += v;
                self.sums.moment -= self.centre(c) * v;
            }
        }
        if taken > 0.0 {
            self.e_up = (self.e_up - taken).max(0.0);
            self.sums.held -= taken;
        }
        taken + self.take(&emptied)
    }

    /// Empties the field, returning what it held.
    pub fn take_all(&mut self) -> f64 {
        let e_up = self.e_up;
        self.clear();
        e_up
    }

    /// Occupied cells of conversion region `face`.
    pub fn region_cells(&self, face: usize) -> Vec<usize> {
        let Some(b) = self.occupied else { return Vec::new() };
        let (axis, high) = FACES[face];
        let layer = if high { self.dims[axis] - 1 } else { 0 };
        if b.lo[axis] > layer || b.hi[axis] < layer {
            return Vec::new();
        }
        let mut slab = b;
        slab.lo[axis] = layer;
        slab.hi[axis] = layer;
        let mut out = Vec::new();
        self.e.runs(slab, |run, cells| {
            let first = self.index(run.i, run.j, run.k);
            out.extend((first..first + cells.len()).zip(cells).filter(|c| *c.1 > 0.0).map(|c| c.0));
        });
        out.retain(|&c| self.region_of(c) == Some(face));
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The thesis pan at 21² with a 23³ field: the field tests' fixture.
    pub(super) fn field() -> (Pan, Heightfield, ProbabilityField) {
        let pan = Pan::thesis();
        let hf = Heightfield::new(&pan, 21);
        let f = ProbabilityField::new(&pan, &hf, 23);
        (pan, hf, f)
    }

    #[test]
    fn taking_part_of_some_cells_keeps_the_sums_and_the_rest() {
        let (_, _, mut f) = field();
        let (a, b) = (f.index(5, 5, 2), f.index(8, 5, 2));
        f.add(a, 3.0);
        f.add(b, 1.0);
        f.e_up = 4.0;
        let taken = f.take_part(&[a], 0.25);
        assert!((taken - 0.75).abs() < 1e-15 && (f.expected(a) - 2.25).abs() < 1e-15 && f.expected(b) == 1.0);
        assert!((f.e_up - 3.25).abs() < 1e-15 && f.occupied_count() == 2);
        // the centroid moved toward the cell that kept all of its rice
        let g = f.centroid().unwrap();
        let want = (f.centre(a) * 2.25 + f.centre(b)) / 3.25;
        assert!((g - want).norm() < 1e-12, "{g:?} vs {want:?}");
        // all of it is `take`
        assert!((f.take_part(&[b], 1.0) - 1.0).abs() < 1e-15 && f.occupied_count() == 1);
    }

    #[test]
    fn layout_aligns_with_the_heightfield_and_the_bottom() {
        let (_, hf, f) = field();
        assert_eq!(f.dims, [23, 23, 23]);
        // heightfield cell (0, 0) sits over field column (1, 1)
        let c = f.index(1, 1, 1);
        assert!((f.centre(c).xy() - hf.centres[0]).norm() < 1e-12);
        // layer 1 spans [0, l] above the bottom; layer 0 is below it
        assert!((f.centre(c).z - 0.5 * f.l).abs() < 1e-12);
        assert!(f.centre(f.index(1, 1, 0)).z < 0.0);
        assert_eq!(f.cell_at(Vector3::new(0.0, 0.0, 1e-6)), Some([11, 11, 1]));
        assert!(f.in_interior(Vector3::new(0.0, 0.0, 0.1)));
        assert!(!f.in_interior(Vector3::new(0.0, 0.0, -0.001)));
        assert!(f.contains(Vector3::new(0.0, 0.0, -0.001)));
    }

    #[test]
    fn labels_follow_the_pan() {
        let (pan, _, f) = field();
        let at = |x: f64, y: f64, z: f64| f.label_at(&pan, Vector3::new(x, y, z));
        assert_eq!(at(0.0, 0.0, 0.03), label::INSIDE);
        assert_eq!(at(0.0, 0.0, 0.1), label::ABOVE);
        assert_eq!(at(0.17, 0.0, 0.03), label::OUTSIDE);
        assert_eq!(at(0.0, 0.0, -0.005), label::BELOW);
        // no interior cell is outside the pan's XY except the margin ring
        let c = f.index(0, 11, 5);
        assert_eq!(f.label(c), label::OUTSIDE);
    }

    #[test]
    fn regions_and_inward_normals() {
        let (_, _, f) = field();
        assert_eq!(f.region_of(f.index(0, 5, 5)), Some(0));
        assert_eq!(f.region_of(f.index(22, 5, 5)), Some(1));
        assert_eq!(f.region_of(f.index(5, 5, 0)), Some(4));
        assert_eq!(f.region_of(f.index(5, 5, 22)), Some(5));
        assert_eq!(f.region_of(f.index(0, 0, 0)), Some(0)); // edges go to the first face
        assert_eq!(f.region_of(f.index(5, 5, 5)), None);
    }
}
