//! The field's relaxation toward the hypersurfaces' cells (3.16–3.17 as a
//! rate) and the passes that keep its sums true.

use nalgebra::Vector3;

use super::{CellBox, ProbabilityField, Sums, bricks};

impl ProbabilityField {
    /// Relaxes the field toward a uniform density over `targets` for `dt`
    /// (3.16–3.17 as a rate, like the lattice model): `dE/dt = λ(E_up/N_t − E)`
    /// on the targets and `−λE` elsewhere, with `λ = (N_t/N_e)/frame_time`
    /// (the thesis's per-frame density `w = E_up/N_e` over `N_t` cells).
    ///
    /// Targets in a conversion region are sinks: what reaches them leaves
    /// the group's motion (3.84) and waits there, neither relaxed nor decayed,
    /// until it is emitted. Solved exactly over `dt`: with `N_s` sinks the
    /// moving rice `E_0` decays at `μ = λ N_s/N_t`, the sinks gain
    /// `E_0 (1 − e^{−μdt})/N_s` each, the other targets
    /// `E_0 (e^{−μdt} − e^{−λdt})/(N_t − N_s)`, and everything else keeps
    /// `e^{−λdt}` of itself. (Relaxing and then taking the sinks' content, a
    /// split of the two, drains too slowly by a factor up to `(1−e^{−λdt})/(λdt)`:
    /// a third as much rice left the field per second at 1/120 s as at 1/960 s.)
    /// Without sinks (`drain` false: the thesis's order, relax then emit what
    /// the regions hold) it is `E ← e^{−λdt}E + (1 − e^{−λdt})·E_up/N_t` on the targets.
    ///
    /// One pass over the box: the decay also corrects what the cells hold
    /// to `E_up` (rounding, and what [`ProbabilityField::take`] left), the
    /// targets (in increasing order) are set as the pass reaches them, and
    /// the dust is flushed and the sums taken as in [`ProbabilityField::settle`].
    pub fn relax_toward(&mut self, targets: &[usize], dt: f64, frame_time: f64, drain: bool) {
        let (Some(occ), false) = (self.occupied, targets.is_empty()) else { return };
        let mut sorted = Vec::new();
        let targets = if targets.windows(2).all(|w| w[0] < w[1]) {
            targets
        } else {
            sorted.extend_from_slice(targets);
            sorted.sort_unstable();
            sorted.dedup();
            &sorted
        };
        let n_e = self.occupied_count().max(1) as f64;
        let n_t = targets.len() as f64;
        let lambda_dt = ((n_t / n_e) * dt / frame_time).min(700.0);
        let (bbox, sinks) = self.store_targets(targets, occ, drain);
        let n_s = sinks.len() as f64;
        let held: f64 = sinks.iter().sum();
        let keep = (-lambda_dt).exp();
        let keep_moving = (-lambda_dt * n_s / n_t).exp();
        // what the cells hold, corrected to E_up in the same pass
        let k = if self.sums.held > 0.0 { self.e_up / self.sums.held } else { 1.0 };
        let moving = (self.e_up - held * k).max(0.0);
        let to_target = if n_t > n_s { moving * (keep_moving - keep) / (n_t - n_s) } else { 0.0 };
        let to_sink = if n_s > 0.0 { moving * (1.0 - keep_moving) / n_s } else { 0.0 };
        let dims = self.dims;
        let on_face = |ijk: [usize; 3]| (0..3).any(|a| ijk[a] == 0 || ijk[a] + 1 == dims[a]);
        let mut next = targets.iter().copied().peekable();
        self.sweep(bbox, |c, ijk, e| match next.next_if(|&t| t == c) {
            Some(_) if drain && on_face(ijk) => *e = *e * k + to_sink,
            Some(_) => *e = *e * k * keep + to_target,
            None => *e *= k * keep,
        });
    }

    /// One pass over the targets (increasing): stores each one's brick, so
    /// the pass over the stored cells meets it, and returns the box holding
    /// `occ` and the targets, and what each sink holds (the targets in a
    /// conversion region, when `drain`), in order.
    fn store_targets(&mut self, targets: &[usize], occ: CellBox, drain: bool) -> (CellBox, Vec<f64>) {
        let [nx, ny, _] = self.dims;
        let (mut b, mut sinks) = (occ, Vec::new());
        // the row (j, k) of the last target, from flat index `row` to `row + nx`
        let (mut row, mut j, mut k, mut brick) = (0, 0, 0, usize::MAX);
        for &t in targets {
            if t < row || t >= row + nx || brick == usize::MAX {
                (row, j, k, brick) = (t - t % nx, (t / nx) % ny, t / (nx * ny), usize::MAX - 1);
            }
            let ijk = [t - row, j, k];
            for a in 0..3 {
                (b.lo[a], b.hi[a]) = (b.lo[a].min(ijk[a]), b.hi[a].max(ijk[a]));
            }
            if ijk[0] / bricks::SIDE[0] != brick {
                self.e.touch(ijk);
                brick = ijk[0] / bricks::SIDE[0];
            }
            if drain && (0..3).any(|a| ijk[a] == 0 || ijk[a] + 1 == self.dims[a]) {
                sinks.push(self.e.get(ijk));
            }
        }
        (b, sinks)
    }

    /// After a change inside the occupied box: flushes values below 1e-7
    /// of `E_up` into the largest cell (so `N_e`, and with it the relaxation
    /// rate, does not count dust), shrinks the box to the cells holding
    /// rice, sums them afresh and rescales them to hold exactly `E_up`.
    pub fn settle(&mut self) {
        let Some(b) = self.occupied else { return self.clear() };
        self.sweep(b, |_, _, _| {});
        self.rescale();
    }

    /// One pass over the stored cells of box `b` in increasing cell order
    /// (the others hold 0 and stay so): `update` changes each cell (given
    /// its flat index and (i, j, k)), then values below 1e-7 of `E_up` become dust for
    /// the largest cell, the box and the sums are taken afresh from what is
    /// left, row by row, and the bricks left empty are released.
    fn sweep(&mut self, b: CellBox, mut update: impl FnMut(usize, [usize; 3], &mut f64)) {
        let floor = self.e_up * 1e-7;
        let (origin, l, dims) = (self.origin, self.l, self.dims);
        let (mut dust, mut largest, mut bbox, mut sums) = (0.0, (0.0, 0), None::<CellBox>, Sums::default());
        let mut kept = vec![false; self.e.slot_count()];
        // the row being summed: (j, k), ΣE, ΣE·(i − lo), cells, first and last i − lo
        let mut row = Row::default();
        let mut close = |row: &Row| {
            if row.count > 0 {
                let start = origin + Vector3::new(b.lo[0] as f64, row.j as f64, row.k as f64) * l;
                sums.count += row.count;
                sums.held += row.held;
                sums.moment += start * row.held + Vector3::new(row.along * l, 0.0, 0.0);
                let row_box =
                    CellBox { lo: [b.lo[0] + row.first, row.j, row.k], hi: [b.lo[0] + row.last, row.j, row.k] };
                bbox = Some(bbox.map_or(row_box, |x| x.union(row_box)));
            }
        };
        self.e.runs_mut(b, |run, cells| {
            if (run.j, run.k) != (row.j, row.k) {
                close(&row);
                row = Row { j: run.j, k: run.k, ..Row::default() };
            }
            let base = (run.k * dims[1] + run.j) * dims[0] + run.i;
            let d0 = run.i - b.lo[0];
            // the run's sums in locals (registers), continuing the row's and the pass's
            let (mut held, mut along, mut count, mut first, mut last) =
                (row.held, row.along, row.count, row.first, row.last);
            let (mut d_sum, mut top) = (dust, largest);
            for (d, e) in cells.iter_mut().enumerate() {
                update(base + d, [run.i + d, run.j, run.k], e);
                let v = *e;
                if v <= 0.0 || v < floor {
                    d_sum += v.max(0.0);
                    *e = 0.0;
                    continue;
                }
                if v > top.0 {
                    top = (v, base + d);
                }
                let di = d0 + d;
                (held, along, count) = (held + v, along + v * di as f64, count + 1);
                first = first.min(di);
                last = di;
            }
            kept[run.slot] |= count > row.count;
            (row.held, row.along, row.count, row.first, row.last) = (held, along, count, first, last);
            (dust, largest) = (d_sum, top);
        });
        close(&row);
        self.e.release_unless(|slot| kept[slot]);
        if largest.0 <= 0.0 {
            return self.clear();
        }
        let c = largest.1;
        *self.e.get_mut(self.ijk(c)) += dust;
        sums.held += dust;
        sums.moment += self.centre(c) * dust;
        (self.occupied, self.sums) = (bbox, sums);
    }

    /// Rescales the cells to hold exactly `E_up`.
    fn rescale(&mut self) {
        let Some(b) = self.occupied else { return self.clear() };
        if self.sums.held <= 0.0 {
            return self.clear();
        }
        let k = self.e_up / self.sums.held;
        if k != 1.0 {
            self.e.runs_mut(b, |_, cells| cells.iter_mut().for_each(|e| *e *= k));
            self.sums.moment *= k;
            self.sums.held = self.e_up;
        }
    }

    /// Nothing left: every cell of the box zero, `E_up = 0`.
    pub(super) fn clear(&mut self) {
        self.occupied = None;
        self.e.clear();
        (self.e_up, self.sums) = (0.0, Sums::default());
    }
}

/// A row's sums in [`ProbabilityField::sweep`].
struct Row {
    j: usize,
    k: usize,
    held: f64,
    along: f64,
    count: usize,
    first: usize,
    last: usize,
}

impl Default for Row {
    fn default() -> Self {
        Self { j: usize::MAX, k: usize::MAX, held: 0.0, along: 0.0, count: 0, first: usize::MAX, last: 0 }
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::field;

    #[test]
    fn relaxing_moves_mass_and_conserves_it() {
        let (_, _, mut f) = field();
        let a = f.index(5, 5, 5);
        let b = f.index(10, 10, 10);
        f.add(a, 1e-4);
        for _ in 0..200 {
            f.relax_toward(&[b], 1.0 / 240.0, 1.0 / 300.0, false);
        }
        assert!((f.e_up - 1e-4).abs() < 1e-20);
        assert!(f.expected(b) > 0.999e-4);
        let g = f.centroid().unwrap();
        assert!((g - f.centre(b)).norm() < 1e-3);
    }
}
