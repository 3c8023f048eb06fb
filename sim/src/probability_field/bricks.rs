//! Sparse storage of the field's cells: bricks of `SIDE` cells, long along
//! x so a row's run in a brick is whole cache lines, allocated when a cell
//! of theirs is first written and released once they hold nothing, found
//! through a table of brick slots (one `u32` per brick). Memory grows with
//! the bricks holding rice.

use super::CellBox;

/// Cells per brick along x, y, z.
pub(super) const SIDE: [usize; 3] = [4, 4, 4];
/// Cells per brick.
const CELLS: usize = SIDE[0] * SIDE[1] * SIDE[2];
/// No brick.
const NONE: u32 = u32::MAX;

/// Cells of a 3D grid stored brick by brick; every cell outside an
/// allocated brick holds 0.
#[derive(Debug, Clone)]
pub(super) struct Bricks {
    /// Where each brick is.
    index: Index,
    /// `CELLS` values per slot, x fastest within the brick.
    values: Vec<f64>,
    /// Per slot, the brick it holds (`usize::MAX` when free).
    owners: Vec<usize>,
    /// Free slots.
    free: Vec<u32>,
    /// Bricks allocated now.
    live: usize,
    /// The most bytes the storage has taken.
    peak: usize,
}

/// The table of brick slots.
#[derive(Debug, Clone)]
struct Index {
    /// Bricks along x, y, z.
    across: [usize; 3],
    /// Per brick (x fastest), its slot or [`NONE`].
    slots: Vec<u32>,
}

/// One run of a row's cells inside one brick: the row (`j`, `k`), the
/// first cell's `i`, and the brick's slot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Run {
    pub j: usize,
    pub k: usize,
    pub i: usize,
    pub slot: usize,
}

impl Bricks {
    /// An empty grid of `dims` cells.
    pub fn new(dims: [usize; 3]) -> Self {
        let across = [0, 1, 2].map(|a| dims[a].div_ceil(SIDE[a]));
        let mut b = Self {
            index: Index { across, slots: vec![NONE; across.iter().product()] },
            values: Vec::new(),
            owners: Vec::new(),
            free: Vec::new(),
            live: 0,
            peak: 0,
        };
        b.peak = b.bytes();
        b
    }

    /// The bytes the storage takes on the heap.
    pub fn bytes(&self) -> usize {
        self.index.slots.capacity() * 4
            + self.values.capacity() * 8
            + self.owners.capacity() * std::mem::size_of::<usize>()
            + self.free.capacity() * 4
    }

    /// The most [`Bricks::bytes`] has been.
    pub fn peak_bytes(&self) -> usize {
        self.peak
    }

    /// Bricks allocated.
    pub fn live(&self) -> usize {
        self.live
    }

    fn brick_of(&self, ijk: [usize; 3]) -> usize {
        let [bx, by, bz] = [0, 1, 2].map(|a| ijk[a] / SIDE[a]);
        (bz * self.index.across[1] + by) * self.index.across[0] + bx
    }

    fn offset(ijk: [usize; 3]) -> usize {
        ((ijk[2] % SIDE[2]) * SIDE[1] + ijk[1] % SIDE[1]) * SIDE[0] + ijk[0] % SIDE[0]
    }

    /// The value of cell `ijk` (0 outside the bricks).
    pub fn get(&self, ijk: [usize; 3]) -> f64 {
        match self.index.slots[self.brick_of(ijk)] {
            NONE => 0.0,
            s => self.values[s as usize * CELLS + Self::offset(ijk)],
        }
    }

    /// Sets cell `ijk` to 0, returning what it held (allocating nothing).
    pub fn take(&mut self, ijk: [usize; 3]) -> f64 {
        match self.index.slots[self.brick_of(ijk)] {
            NONE => 0.0,
            s => std::mem::take(&mut self.values[s as usize * CELLS + Self::offset(ijk)]),
        }
    }

    /// Cell `ijk`, its brick allocated (all zero) if it had none.
    #[inline]
    pub fn get_mut(&mut self, ijk: [usize; 3]) -> &mut f64 {
        let slot = self.slot_for(self.brick_of(ijk));
        &mut self.values[slot * CELLS + Self::offset(ijk)]
    }

    /// [`Bricks::get_mut`] through `last`, the (brick, slot) of an earlier
    /// call: a run of writes to a few bricks finds each one once.
    #[inline]
    pub fn get_mut_near(&mut self, ijk: [usize; 3], last: &mut (usize, usize)) -> &mut f64 {
        let brick = self.brick_of(ijk);
        if brick != last.0 {
            *last = (brick, self.slot_for(brick));
        }
        &mut self.values[last.1 * CELLS + Self::offset(ijk)]
    }

    /// Allocates the brick holding cell `ijk` if it has none.
    pub fn touch(&mut self, ijk: [usize; 3]) {
        self.slot_for(self.brick_of(ijk));
    }

    #[inline]
    fn slot_for(&mut self, brick: usize) -> usize {
        match self.index.slots[brick] {
            NONE => self.allocate(brick),
            s => s as usize,
        }
    }

    #[cold]
    fn allocate(&mut self, brick: usize) -> usize {
        let slot = match self.free.pop() {
            Some(s) => s as usize,
            None => {
                self.values.resize(self.values.len() + CELLS, 0.0);
                self.owners.push(usize::MAX);
                self.owners.len() - 1
            }
        };
        self.index.slots[brick] = slot as u32;
        self.owners[slot] = brick;
        self.live += 1;
        self.peak = self.peak.max(self.bytes());
        slot
    }

    /// Slots allocated so far (live or free): the bound of a slot index.
    pub fn slot_count(&self) -> usize {
        self.owners.len()
    }

    /// Calls `f` on every run of allocated cells of box `b` in increasing
    /// flat order (`k`, then `j`, then `i`), with the run's cells.
    pub fn runs_mut(&mut self, b: CellBox, mut f: impl FnMut(Run, &mut [f64])) {
        let values = &mut self.values;
        self.index.visit(b, |run, cells| f(run, &mut values[cells]));
    }

    /// [`Bricks::runs_mut`], reading.
    pub fn runs(&self, b: CellBox, mut f: impl FnMut(Run, &[f64])) {
        self.index.visit(b, |run, cells| f(run, &self.values[cells]));
    }

    /// Releases every brick whose slot `keep` is false for (its cells must
    /// all be 0), zeroing nothing.
    pub fn release_unless(&mut self, keep: impl Fn(usize) -> bool) {
        for slot in 0..self.owners.len() {
            let brick = self.owners[slot];
            if brick != usize::MAX && !keep(slot) {
                debug_assert!(self.values[slot * CELLS..(slot + 1) * CELLS].iter().all(|&v| v == 0.0));
                self.index.slots[brick] = NONE;
                self.owners[slot] = usize::MAX;
                self.free.push(slot as u32);
                self.live -= 1;
            }
        }
        self.peak = self.peak.max(self.bytes());
    }

    /// Every cell 0, every brick released.
    pub fn clear(&mut self) {
        for slot in 0..self.owners.len() {
            let brick = self.owners[slot];
            if brick != usize::MAX {
                self.values[slot * CELLS..(slot + 1) * CELLS].fill(0.0);
                self.index.slots[brick] = NONE;
                self.owners[slot] = usize::MAX;
                self.free.push(slot as u32);
            }
        }
        self.live = 0;
    }

    /// Every stored cell (0 included) and its value, in no particular order.
    pub fn stored(&self) -> impl Iterator<Item = ([usize; 3], f64)> + '_ {
        let [ax, ay, _] = self.index.across;
        self.owners.iter().enumerate().filter(|(_, o)| **o != usize::MAX).flat_map(move |(s, &o)| {
            let corner = [o % ax, (o / ax) % ay, o / (ax * ay)];
            let corner = [0, 1, 2].map(|a| corner[a] * SIDE[a]);
            (0..CELLS).map(move |d| {
                let (x, y) = (d % SIDE[0], (d / SIDE[0]) % SIDE[1]);
                let ijk = [corner[0] + x, corner[1] + y, corner[2] + d / (SIDE[0] * SIDE[1])];
                (ijk, self.values[s * CELLS + d])
            })
        })
    }
}

impl Index {
    /// Calls `f` on every run of allocated cells of box `b` in increasing
    /// flat order with the run and its cells' range in the values.
    fn visit(&self, b: CellBox, mut f: impl FnMut(Run, std::ops::Range<usize>)) {
        let lo = [0, 1, 2].map(|a| b.lo[a] / SIDE[a]);
        let hi = [0, 1, 2].map(|a| b.hi[a] / SIDE[a]);
        let span = |a: usize, n: usize| (n * SIDE[a]).max(b.lo[a])..=(n * SIDE[a] + SIDE[a] - 1).min(b.hi[a]);
        // per layer of bricks: the allocated bricks of each of its rows
        let (mut bricks, mut rows) = (Vec::new(), Vec::new());
        for bz in lo[2]..=hi[2] {
            bricks.clear();
            rows.clear();
            for by in lo[1]..=hi[1] {
                let first = (bz * self.across[1] + by) * self.across[0];
                let from = bricks.len();
                bricks.extend((lo[0]..=hi[0]).filter_map(|bx| match self.slots[first + bx] {
                    NONE => None,
                    s => Some((bx, s as usize)),
                }));
                if bricks.len() > from {
                    rows.push((by, from..bricks.len()));
                }
            }
            for k in span(2, bz) {
                for (by, in_row) in &rows {
                    for j in span(1, *by) {
                        for &(bx, slot) in &bricks[in_row.clone()] {
                            let (from, to) = span(0, bx).into_inner();
                            let start = slot * CELLS + Bricks::offset([from, j, k]);
                            f(Run { j, k, i: from, slot }, start..start + (to - from) + 1);
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// A dense reference of the same cells.
    struct Dense {
        dims: [usize; 3],
        v: Vec<f64>,
    }

    impl Dense {
        fn at(&mut self, ijk: [usize; 3]) -> &mut f64 {
            &mut self.v[(ijk[2] * self.dims[1] + ijk[1]) * self.dims[0] + ijk[0]]
        }
    }

    fn cell(dims: [usize; 3]) -> impl Strategy<Value = [usize; 3]> {
        (0..dims[0], 0..dims[1], 0..dims[2]).prop_map(|(i, j, k)| [i, j, k])
    }

    proptest! {
        /// Writes, runs over random boxes and releases give what a dense
        /// grid holds, the runs in increasing flat order.
        #[test]
        fn bricks_hold_what_a_dense_grid_holds(
            writes in prop::collection::vec((cell([11, 9, 7]), -1.0f64..2.0), 0..60),
            boxes in prop::collection::vec((cell([11, 9, 7]), cell([11, 9, 7])), 1..4),
        ) {
            let dims = [11, 9, 7];
            let (mut b, mut d) = (Bricks::new(dims), Dense { dims, v: vec![0.0; 11 * 9 * 7] });
            for &(ijk, v) in &writes {
                let v = v.max(0.0);
                *b.get_mut(ijk) += v;
                *d.at(ijk) += v;
            }
            for (a, c) in boxes {
                let bx = CellBox { lo: [0, 1, 2].map(|x| a[x].min(c[x])), hi: [0, 1, 2].map(|x| a[x].max(c[x])) };
                let (mut last, mut sum) = (None, 0.0);
                b.runs_mut(bx, |r, cells| {
                    for (di, e) in cells.iter_mut().enumerate() {
                        let flat = (r.k * dims[1] + r.j) * dims[0] + r.i + di;
                        assert!(last < Some(flat), "in order");
                        last = Some(flat);
                        for x in 0..3 {
                            let at = [r.i + di, r.j, r.k][x];
                            assert!(bx.lo[x] <= at && at <= bx.hi[x], "in the box");
                        }
                        sum += *e;
                        *e *= 0.5;
                    }
                });
                let mut want = 0.0;
                for k in bx.lo[2]..=bx.hi[2] {
                    for j in bx.lo[1]..=bx.hi[1] {
                        for i in bx.lo[0]..=bx.hi[0] {
                            want += *d.at([i, j, k]);
                            *d.at([i, j, k]) *= 0.5;
                        }
                    }
                }
                prop_assert_eq!(sum, want);
            }
            for k in 0..dims[2] {
                for j in 0..dims[1] {
                    for i in 0..dims[0] {
                        prop_assert_eq!(b.get([i, j, k]), *d.at([i, j, k]));
                    }
                }
            }
            // zero every cell, release the bricks: nothing stored, all still 0
            let all = CellBox { lo: [0; 3], hi: [10, 8, 6] };
            b.runs_mut(all, |_, cells| cells.fill(0.0));
            b.release_unless(|_| false);
            prop_assert_eq!(b.live(), 0);
            prop_assert_eq!(b.stored().count(), 0);
            prop_assert!(b.get([3, 3, 3]) == 0.0 && b.peak_bytes() >= b.bytes());
        }
    }

    #[test]
    fn memory_follows_the_bricks_written() {
        let mut b = Bricks::new([163, 163, 163]);
        let table = b.bytes();
        assert!(table < 300_000, "the table is 4 bytes per brick: {table}");
        *b.get_mut([80, 80, 3]) = 1.0;
        *b.get_mut([81, 81, 2]) = 1.0; // same brick
        assert_eq!(b.live(), 1);
        *b.get_mut([0, 0, 0]) = 1.0;
        assert_eq!(b.live(), 2);
        b.clear();
        assert_eq!((b.live(), b.get([80, 80, 3])), (0, 0.0));
        *b.get_mut([5, 5, 5]) = 2.0;
        assert_eq!(b.slot_count(), 2, "freed slots are reused");
    }
}
