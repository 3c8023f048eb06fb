//! A dense reference for the sparse field (tests only): every cell in one
//! array, each pass over the whole occupied box in flat order, as the field
//! was stored before its bricks. The field must agree with it bit for bit.

use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;

use super::tests::field;
use super::{CellBox, ProbabilityField};

/// The cells, `E_up`, the box and the sums, dense.
struct Dense {
    e: Vec<f64>,
    e_up: f64,
    occupied: Option<CellBox>,
    count: usize,
    held: f64,
    moment: Vector3<f64>,
}

impl Dense {
    fn new(f: &ProbabilityField) -> Self {
        Self { e: vec![0.0; f.cell_count()], e_up: 0.0, occupied: None, count: 0, held: 0.0, moment: Vector3::zeros() }
    }

    fn add(&mut self, f: &ProbabilityField, c: usize, amount: f64) {
        if amount > 0.0 {
            self.count -= usize::from(self.e[c] > 0.0);
            self.e[c] += amount;
            (self.e_up, self.held, self.count) = (self.e_up + amount, self.held + amount, self.count + 1);
            self.moment += f.centre(c) * amount;
            self.occupied = Some(CellBox::grow(self.occupied, f.ijk(c)));
        }
    }

    fn take(&mut self, f: &ProbabilityField, cells: &[usize]) {
        let mut taken = 0.0;
        for &c in cells {
            let v = std::mem::take(&mut self.e[c]);
            if v > 0.0 {
                (taken, self.count) = (taken + v, self.count - 1);
                self.moment -= f.centre(c) * v;
            }
        }
        if taken > 0.0 {
            self.e_up = (self.e_up - taken).max(0.0);
            self.held -= taken;
            if self.count == 0 {
                self.clear();
            }
        }
    }

    fn clear(&mut self) {
        self.e.fill(0.0);
        (self.e_up, self.occupied, self.count, self.held, self.moment) = (0.0, None, 0, 0.0, Vector3::zeros());
    }

    fn relax(&mut self, f: &ProbabilityField, targets: &[usize], lambda_dt: f64, drain: bool) {
        let Some(occ) = self.occupied else { return };
        let sinks: Vec<bool> = targets.iter().map(|&t| drain && f.region_of(t).is_some()).collect();
        let n_s = sinks.iter().filter(|&&s| s).count() as f64;
        let n_t = targets.len() as f64;
        let held: f64 = targets.iter().zip(&sinks).filter(|p| *p.1).map(|(&t, _)| self.e[t]).sum();
        let (keep, keep_moving) = ((-lambda_dt).exp(), (-lambda_dt * n_s / n_t).exp());
        let k = if self.held > 0.0 { self.e_up / self.held } else { 1.0 };
        let moving = (self.e_up - held * k).max(0.0);
        let to_target = if n_t > n_s { moving * (keep_moving - keep) / (n_t - n_s) } else { 0.0 };
        let to_sink = if n_s > 0.0 { moving * (1.0 - keep_moving) / n_s } else { 0.0 };
        let b = targets.iter().fold(occ, |b, &t| b.union(CellBox { lo: f.ijk(t), hi: f.ijk(t) }));
        let mut next = targets.iter().copied().zip(sinks.iter().copied()).peekable();
        self.sweep(f, b, |c, e| match next.next_if(|&(t, _)| t == c) {
            Some((_, true)) => *e = *e * k + to_sink,
            Some((_, false)) => *e = *e * k * keep + to_target,
            None => *e *= k * keep,
        });
    }

    fn sweep(&mut self, f: &ProbabilityField, b: CellBox, mut update: impl FnMut(usize, &mut f64)) {
        let floor = self.e_up * 1e-7;
        let (mut dust, mut largest, mut bbox) = (0.0, (0.0, 0), None::<CellBox>);
        let (mut count, mut sum, mut moment) = (0, 0.0, Vector3::zeros());
        for k in b.lo[2]..=b.hi[2] {
            for j in b.lo[1]..=b.hi[1] {
                let (mut held, mut along, mut n, mut first, mut last) = (0.0, 0.0, 0, usize::MAX, 0);
                for i in b.lo[0]..=b.hi[0] {
                    let (c, di) = (f.index(i, j, k), i - b.lo[0]);
                    update(c, &mut self.e[c]);
                    let v = self.e[c];
                    if v <= 0.0 || v < floor {
                        dust += v.max(0.0);
                        self.e[c] = 0.0;
                        continue;
                    }
                    if v > largest.0 {
                        largest = (v, c);
                    }
                    (held, along, n, first, last) = (held + v, along + v * di as f64, n + 1, first.min(di), di);
                }
                if n > 0 {
                    let start = f.origin + Vector3::new(b.lo[0] as f64, j as f64, k as f64) * f.l;
                    (count, sum) = (count + n, sum + held);
                    moment += start * held + Vector3::new(along * f.l, 0.0, 0.0);
                    let row = CellBox { lo: [b.lo[0] + first, j, k], hi: [b.lo[0] + last, j, k] };
                    bbox = Some(bbox.map_or(row, |x| x.union(row)));
                }
            }
        }
        if largest.0 <= 0.0 {
            return self.clear();
        }
        self.e[largest.1] += dust;
        (self.count, self.held, self.moment) = (count, sum + dust, moment + f.centre(largest.1) * dust);
        self.occupied = bbox;
    }

    fn settle(&mut self, f: &ProbabilityField) {
        let Some(b) = self.occupied else { return self.clear() };
        self.sweep(f, b, |_, _| {});
        let k = self.e_up / self.held;
        if self.occupied.is_some() && self.held > 0.0 && k != 1.0 {
            self.e.iter_mut().for_each(|e| *e *= k);
            (self.moment, self.held) = (self.moment * k, self.e_up);
        }
    }

    fn rotate(&mut self, f: &ProbabilityField, r: &Matrix3<f64>) {
        let Some(b) = self.occupied else { return };
        let cells: Vec<usize> = f.cells_in(b).filter(|&c| self.e[c] > 0.0).collect();
        let held: Vec<(usize, f64)> = cells.into_iter().map(|c| (c, std::mem::take(&mut self.e[c]))).collect();
        let (at0, steps) = (r * f.origin, [r.column(0) * f.l, r.column(1) * f.l, r.column(2) * f.l]);
        let (mut lo, mut hi) = ([usize::MAX; 3], [0; 3]);
        for (from, amount) in held {
            let ijk = f.ijk(from);
            let at = at0 + steps[0] * ijk[0] as f64 + steps[1] * ijk[1] as f64 + steps[2] * ijk[2] as f64;
            let s = i16::from(f.label(from));
            let mut corners = f.trilinear(at);
            for (c, w) in corners.iter_mut() {
                if (i16::from(f.label(f.index(c[0], c[1], c[2]))) - s).abs() > 1 {
                    *w = 0.0;
                }
            }
            let reach: f64 = corners.iter().map(|c| c.1).sum();
            let (corners, share) =
                if reach > 0.0 { (&corners[..], amount / reach) } else { (&[(ijk, 1.0)][..], amount) };
            for (c, w) in corners.iter().filter(|c| c.1 > 0.0) {
                self.e[f.index(c[0], c[1], c[2])] += share * w;
                for a in 0..3 {
                    (lo[a], hi[a]) = (lo[a].min(c[a]), hi[a].max(c[a]));
                }
            }
        }
        self.occupied = (lo[0] != usize::MAX).then_some(CellBox { lo, hi });
        self.settle(f);
    }

    /// Whether `f` holds exactly what this holds.
    fn agrees(&self, f: &ProbabilityField) -> Result<(), TestCaseError> {
        for (c, &e) in self.e.iter().enumerate() {
            prop_assert_eq!(f.expected(c).to_bits(), e.to_bits(), "cell {:?}", f.ijk(c));
        }
        prop_assert_eq!((f.e_up, f.occupied, f.sums.count), (self.e_up, self.occupied, self.count));
        prop_assert_eq!((f.sums.held.to_bits(), f.sums.moment), (self.held.to_bits(), self.moment));
        let stored = f.stored_cells().filter(|c| c.1 != 0.0).count();
        prop_assert_eq!(stored, self.count, "the bricks hold no other rice");
        Ok(())
    }
}

/// An operation on the field.
#[derive(Debug, Clone)]
enum Op {
    Add([usize; 3], f64),
    Take(Vec<[usize; 3]>),
    Relax(Vec<[usize; 3]>, bool),
    Rotate(f64, f64),
    Settle,
}

fn op() -> impl Strategy<Value = Op> {
    let cell = || (0..23usize, 0..23usize, 0..23usize).prop_map(|(i, j, k)| [i, j, k]);
    prop_oneof![
        4 => (cell(), 1e-9..1e-6f64).prop_map(|(c, v)| Op::Add(c, v)),
        1 => prop::collection::vec(cell(), 1..20).prop_map(Op::Take),
        3 => (prop::collection::vec(cell(), 1..200), any::<bool>()).prop_map(|(t, d)| Op::Relax(t, d)),
        2 => (-0.3..0.3f64, -0.3..0.3f64).prop_map(|(a, b)| Op::Rotate(a, b)),
        1 => Just(Op::Settle),
    ]
}

proptest! {
    /// Random adds, takes, relaxations, turns and settles leave the sparse
    /// field and the dense reference with the same cells, bit for bit.
    #[test]
    fn the_sparse_field_is_the_dense_field(ops in prop::collection::vec(op(), 1..40)) {
        let (_, _, mut f) = field();
        let mut d = Dense::new(&f);
        for op in ops {
            match op {
                Op::Add([i, j, k], v) => {
                    let c = f.index(i, j, k);
                    f.add(c, v);
                    d.add(&f, c, v);
                }
                Op::Take(cells) => {
                    let cells: Vec<usize> = cells.iter().map(|c| f.index(c[0], c[1], c[2])).collect();
                    f.take(&cells);
                    d.take(&f, &cells);
                }
                Op::Relax(cells, drain) => {
                    let mut t: Vec<usize> = cells.iter().map(|c| f.index(c[0], c[1], c[2])).collect();
                    t.sort_unstable();
                    t.dedup();
                    let n_e = f.occupied_count().max(1) as f64;
                    let lambda_dt = ((t.len() as f64 / n_e) * (1.0 / 240.0) / (1.0 / 300.0)).min(700.0);
                    f.relax_toward(&t, 1.0 / 240.0, 1.0 / 300.0, drain);
                    d.relax(&f, &t, lambda_dt, drain);
                }
                Op::Rotate(a, b) => {
                    let r = nalgebra::Rotation3::from_euler_angles(a, b, 0.0).into_inner();
                    f.rotate_contents(&r);
                    d.rotate(&f, &r);
                }
                Op::Settle => {
                    f.settle();
                    d.settle(&f);
                }
            }
            d.agrees(&f)?;
        }
    }
}
