//! The report's runs, each once: every replay (a bundled recording at a
//! grid, a step and a model) and every wok toss its sections ask for, run
//! on several threads, the longest first, and kept for every section to
//! read. Each run is deterministic, so the figures are bit for bit those of
//! a serial run; only the timings feel the other threads.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, PoisonError};
use std::time::Instant;

use anyhow::{Result, anyhow};

use super::flight::TossLog;
use super::harness::{Replayed, bundled, replay};
use super::wok::{Mixing, TossFigures, WokToss, run_mixing, run_toss, wok_scene};
use crate::recording::Recording;
use crate::sim::params::Model;

/// A bundled recording in its own scene at `n²` cells, `hz` steps a second and `model`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunKey {
    /// The recording (`recordings/NAME.jsonl`).
    pub recording: &'static str,
    /// Heightfield cells per side.
    pub n: usize,
    /// Steps per second.
    pub hz: u32,
    /// The model.
    pub model: Model,
    /// Added to the recording's own seed (0: its own).
    pub seed: u64,
}

impl RunKey {
    /// The granular model's run.
    pub fn granular(recording: &'static str, n: usize, hz: f64) -> Self {
        Self { recording, n, hz: hz.round() as u32, model: Model::Granular, seed: 0 }
    }

    /// The same run with `k` added to the recording's seed.
    pub fn seeded(self, k: u64) -> Self {
        Self { seed: k, ..self }
    }
}

/// One run a section asks for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Job {
    /// A replay, its tosses followed ([`TossLog`]) when `.1`.
    Replay(RunKey, bool),
    /// Ko & Hu's toss in the wok at `n²` and `hz` (seed 1).
    Toss(usize, u32),
    /// The toss's mixing at `n²` and `hz`, tossing at `.2` Hz with the rock `.3` rad behind.
    Mixing(usize, u32, f64, f64),
}

impl Job {
    /// The same run (a replay with its tosses followed serves one without).
    fn serves(&self, other: &Job) -> bool {
        match (self, other) {
            (Job::Replay(a, t), Job::Replay(b, u)) => a == b && (*t || !*u),
            _ => self == other,
        }
    }

    /// A rough cost, to start the longest runs first.
    fn cost(&self, seconds: f64) -> f64 {
        let cells = |n: usize, field: f64| (n * n) as f64 + field * ((n + 2) as f64).powi(3);
        match *self {
            Job::Replay(k, _) if k.model == Model::Thesis => seconds * f64::from(k.hz) * cells(k.n, 0.002) * 0.1,
            Job::Replay(k, _) => seconds * f64::from(k.hz) * cells(k.n, 0.003),
            Job::Toss(n, hz) | Job::Mixing(n, hz, ..) => WokToss::default().length() * f64::from(hz) * cells(n, 0.003),
        }
    }
}

/// What a run gave.
enum Done {
    Replay(Box<Replayed>, Option<TossLog>),
    Toss(TossFigures),
    Mixing(Mixing),
}

/// Every run of a report, done.
pub struct Runs {
    jobs: Vec<(&'static str, Job)>,
    done: Vec<(Done, f64)>,
    /// Threads it ran on.
    pub threads: usize,
}

impl Runs {
    /// Runs each distinct job of `needs` (each named by the section that
    /// asks for it) once, on `threads` threads; `tick` after each.
    pub fn execute(needs: &[(&'static str, Job)], threads: usize, tick: &(dyn Fn() + Sync)) -> Result<Self> {
        let jobs = distinct(needs);
        let mut recordings: Vec<(&'static str, Recording)> = Vec::new();
        for (_, job) in &jobs {
            let Job::Replay(k, _) = job else { continue };
            if !recordings.iter().any(|(r, _)| *r == k.recording) {
                recordings.push((k.recording, bundled(k.recording)?));
            }
        }
        let rec = |name: &str| &recordings.iter().find(|(r, _)| *r == name).expect("loaded above").1;
        let seconds = |job: &Job| match job {
            Job::Replay(k, _) => rec(k.recording).entries.len() as f64 / 100.0,
            _ => 0.0,
        };
        let mut order: Vec<usize> = (0..jobs.len()).collect();
        order.sort_by(|&a, &b| jobs[b].1.cost(seconds(&jobs[b].1)).total_cmp(&jobs[a].1.cost(seconds(&jobs[a].1))));
        let done = pool(&order, threads, &|i| {
            let (start, cpu) = (Instant::now(), thread_cpu_s());
            let done = match jobs[i].1 {
                Job::Replay(k, follow) => {
                    let mut log = follow.then(TossLog::default);
                    let mut observe = |sim: &crate::sim::Simulator| log.as_mut().map_or((), |l| l.observe(sim));
                    let seeded = (k.seed > 0).then(|| {
                        let mut r = rec(k.recording).clone();
                        r.header.seed = r.header.seed.wrapping_add(k.seed);
                        r
                    });
                    let recording = seeded.as_ref().unwrap_or_else(|| rec(k.recording));
                    let r = replay(recording, k.n, 1.0 / f64::from(k.hz), k.model, Some(&mut observe))?;
                    Done::Replay(Box::new(r), log)
                }
                Job::Toss(n, hz) => Done::Toss(run_toss(wok_scene(n, 1.0 / f64::from(hz)), &WokToss::default(), 1)?),
                Job::Mixing(n, hz, toss_hz, lag) => {
                    let toss = WokToss { hz: toss_hz, lag, ..WokToss::default() };
                    Done::Mixing(run_mixing(wok_scene(n, 1.0 / f64::from(hz)), &toss, 1)?)
                }
            };
            tick();
            let wall = start.elapsed().as_secs_f64();
            Ok((done, thread_cpu_s().zip(cpu).map_or(wall, |(b, a)| b - a)))
        })?;
        Ok(Self { jobs, done, threads })
    }

    fn find(&self, job: Job) -> Result<&Done> {
        let i = self.jobs.iter().position(|(_, j)| j.serves(&job)).ok_or_else(|| anyhow!("not run: {job:?}"))?;
        Ok(&self.done[i].0)
    }

    /// The replay of `key`.
    pub fn replay(&self, key: RunKey) -> Result<&Replayed> {
        match self.find(Job::Replay(key, false))? {
            Done::Replay(r, _) => Ok(r),
            _ => unreachable!("a replay's job gives a replay"),
        }
    }

    /// The tosses of the replay of `key`, followed.
    pub fn tosses(&self, key: RunKey) -> Result<&TossLog> {
        match self.find(Job::Replay(key, true))? {
            Done::Replay(_, Some(log)) => Ok(log),
            _ => unreachable!("a replay asked with its tosses has them"),
        }
    }

    /// The wok toss at `n²` and `hz`.
    pub fn toss(&self, n: usize, hz: f64) -> Result<&TossFigures> {
        match self.find(Job::Toss(n, hz.round() as u32))? {
            Done::Toss(t) => Ok(t),
            _ => unreachable!("a toss's job gives a toss"),
        }
    }

    /// The mixing at `n²` and `hz`, tossing at `toss_hz` with `lag`.
    pub fn mixing(&self, n: usize, hz: f64, toss_hz: f64, lag: f64) -> Result<&Mixing> {
        match self.find(Job::Mixing(n, hz.round() as u32, toss_hz, lag))? {
            Done::Mixing(m) => Ok(m),
            _ => unreachable!("a mixing job gives a mixing"),
        }
    }

    /// Per section, in the order first asked: its runs and their CPU
    /// seconds summed (a run two sections share counts in the first).
    pub fn per_section(&self) -> Vec<(&'static str, usize, f64)> {
        let mut out: Vec<(&'static str, usize, f64)> = Vec::new();
        for ((section, _), (_, seconds)) in self.jobs.iter().zip(&self.done) {
            match out.iter_mut().find(|s| s.0 == *section) {
                Some(s) => (s.1, s.2) = (s.1 + 1, s.2 + seconds),
                None => out.push((section, 1, *seconds)),
            }
        }
        out
    }

    /// Every run, its section and its CPU seconds, the longest first.
    pub fn times(&self) -> Vec<(String, &'static str, f64)> {
        let mut out: Vec<_> = self.jobs.iter().zip(&self.done).map(|((s, j), (_, t))| (describe(j), *s, *t)).collect();
        out.sort_by(|a, b| b.2.total_cmp(&a.2));
        out
    }

    /// How many distinct runs.
    pub fn len(&self) -> usize {
        self.jobs.len()
    }

    /// No runs.
    pub fn is_empty(&self) -> bool {
        self.jobs.is_empty()
    }
}

/// A run in words: `shake 161² 1/240 s granular`, `wok toss 41² 1/960 s`.
fn describe(job: &Job) -> String {
    match *job {
        Job::Replay(k, _) => {
            let model = if k.model == Model::Thesis { "thesis" } else { "granular" };
            format!("{} {}² 1/{} s {model}", k.recording, k.n, k.hz)
        }
        Job::Toss(n, hz) => format!("wok toss {n}² 1/{hz} s"),
        Job::Mixing(n, hz, toss, lag) => format!("mixing {n}² 1/{hz} s, {toss} Hz, lag {lag} rad"),
    }
}

/// The calling thread's CPU time (s), where the system tells it (Linux).
fn thread_cpu_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/thread-self/stat").ok()?;
    let mut fields = stat.rsplit_once(')')?.1.split_whitespace().skip(11);
    let (user, system): (f64, f64) = (fields.next()?.parse().ok()?, fields.next()?.parse().ok()?);
    Some((user + system) / 100.0)
}

/// The distinct runs of `needs`, each named by the first section asking for it.
pub fn distinct(needs: &[(&'static str, Job)]) -> Vec<(&'static str, Job)> {
    let mut jobs: Vec<(&'static str, Job)> = Vec::new();
    for &(section, job) in needs {
        match jobs.iter_mut().find(|(_, j)| j.serves(&job) || job.serves(j)) {
            Some((_, j)) => *j = if j.serves(&job) { *j } else { job },
            None => jobs.push((section, job)),
        }
    }
    jobs
}

/// Runs `work` on every index of `order`, in that order, on `threads`
/// threads (the calling one alone for 1); the results by index. The first
/// error stops the rest.
fn pool<T: Send>(order: &[usize], threads: usize, work: &(dyn Fn(usize) -> Result<T> + Sync)) -> Result<Vec<T>> {
    let next = AtomicUsize::new(0);
    let slots: Mutex<Vec<Option<Result<T>>>> = Mutex::new(order.iter().map(|_| None).collect());
    let worker = || {
        while let Some(&i) = order.get(next.fetch_add(1, Ordering::Relaxed)) {
            let r = work(i);
            if r.is_err() {
                next.store(order.len(), Ordering::Relaxed);
            }
            slots.lock().unwrap_or_else(PoisonError::into_inner)[i] = Some(r);
        }
    };
    if threads <= 1 {
        worker();
    } else {
        std::thread::scope(|s| {
            let spawned: Vec<_> = (0..threads.min(order.len()))
                .map(|_| std::thread::Builder::new().stack_size(32 << 20).spawn_scoped(s, worker))
                .collect::<std::io::Result<_>>()?;
            spawned.into_iter().try_for_each(|h| h.join().map_err(|_| anyhow!("a report run panicked")))
        })?;
    }
    let (mut out, mut missing) = (Vec::with_capacity(order.len()), false);
    for slot in slots.into_inner().unwrap_or_else(PoisonError::into_inner) {
        match slot {
            Some(r) => out.push(r?),
            None => missing = true,
        }
    }
    if missing { Err(anyhow!("a report run did not run")) } else { Ok(out) }
}
