//! The last seconds of the figures the panel plots, in a bounded ring.

use std::collections::VecDeque;

use crate::session::Status;

/// One frame's figures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    /// Simulation time (s).
    pub t: f64,
    /// The step's median wall time (ms).
    pub step_ms: f64,
    /// Its real-time budget, `dt` (ms).
    pub budget_ms: f64,
    /// Pitch and roll (degrees), once known.
    pub tilt_deg: Option<(f64, f64)>,
    /// Inner, upper, outer and spilled volumes (cm³).
    pub volumes: [f64; 4],
}

/// The figures of the last [`History::SPAN_S`] seconds of simulation time,
/// at most [`History::CAP`] of them.
#[derive(Debug, Clone, Default)]
pub struct History {
    points: VecDeque<Point>,
}

impl History {
    /// Seconds kept.
    pub const SPAN_S: f64 = 10.0;
    /// Points kept at most (a frame a published snapshot: 10 s at 100 a second, twice over).
    pub const CAP: usize = 2000;

    /// Adds a frame's figures; time going back (a restart) starts afresh,
    /// the same time again (paused) is not kept twice.
    pub fn push(&mut self, s: &Status) {
        match self.points.back() {
            Some(last) if s.t < last.t => self.points.clear(),
            Some(last) if s.t == last.t => return,
            _ => {}
        }
        let t = &s.totals;
        self.points.push_back(Point {
            t: s.t,
            step_ms: s.step_median_s * 1e3,
            budget_ms: s.step_budget_s * 1e3,
            tilt_deg: s.tilt.map(|(p, r)| (p.to_degrees(), r.to_degrees())),
            volumes: [t.inner, t.upper, t.outer, t.spilled].map(|v| v * 1e6),
        });
        while self.points.len() > Self::CAP || self.points.back().is_some_and(|b| b.t - self.points[0].t > Self::SPAN_S)
        {
            self.points.pop_front();
        }
    }

    /// The points kept, oldest first.
    pub fn points(&self) -> impl Iterator<Item = &Point> {
        self.points.iter()
    }

    /// `(t, f(point))` for every point where `f` has a value.
    pub fn series(&self, f: impl Fn(&Point) -> Option<f64>) -> Vec<[f64; 2]> {
        self.points.iter().filter_map(|p| f(p).map(|y| [p.t, y])).collect()
    }

    /// The latest time, if any.
    pub fn last_t(&self) -> Option<f64> {
        self.points.back().map(|p| p.t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(t: f64) -> Status {
        Status { t, step_median_s: 1e-3, step_budget_s: 1.0 / 240.0, tilt: Some((0.1, -0.2)), ..Status::default() }
    }

    #[test]
    fn the_history_keeps_ten_seconds_and_at_most_its_cap() {
        let mut h = History::default();
        for k in 0..3000 {
            h.push(&at(f64::from(k) * 0.01));
        }
        let ts: Vec<f64> = h.points().map(|p| p.t).collect();
        assert!(ts.len() <= History::CAP && ts.len() >= 999, "{}", ts.len());
        assert!(ts[ts.len() - 1] - ts[0] <= History::SPAN_S + 1e-9);
        for k in 0..5000 {
            h.push(&at(30.0 + f64::from(k) * 1e-4));
        }
        assert_eq!(h.points().count(), History::CAP, "bounded however fast frames come");
        let tilt = h.series(|p| p.tilt_deg.map(|t| t.0));
        assert!((tilt[0][1] - 0.1f64.to_degrees()).abs() < 1e-9);
    }

    #[test]
    fn a_restart_starts_the_history_afresh_and_a_pause_adds_nothing() {
        let mut h = History::default();
        for k in 0..100 {
            h.push(&at(f64::from(k) * 0.01));
        }
        h.push(&at(0.99));
        assert_eq!(h.points().count(), 100);
        h.push(&at(0.0));
        assert_eq!((h.points().count(), h.last_t()), (1, Some(0.0)));
    }
}
