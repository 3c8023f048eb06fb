//! The simulation thread behind the viewer: pacing, pause, single steps,
//! speed and restart change when steps run, never what they compute.

use std::path::Path;
use std::time::{Duration, Instant};

use chahan::replay::{Prepared, ReplayOptions};
use chahan::session::{Control, Frame, Mailbox, run_replay};

fn prepared(name: &str) -> Prepared {
    let path = Path::new("recordings").join(format!("{name}.jsonl"));
    let rec = chahan::recording::read(&path).unwrap();
    Prepared::new(&rec, &path, &ReplayOptions::default(), false).unwrap()
}

/// Waits (at most 20 s) for a published frame that satisfies `want`.
fn wait_for(mailbox: &Mailbox, want: impl Fn(&Frame) -> bool) -> Frame {
    let start = Instant::now();
    loop {
        if let Some(f) = mailbox.take().filter(|f| want(f)) {
            return f;
        }
        assert!(start.elapsed() < Duration::from_secs(20), "no such frame came");
        std::thread::sleep(Duration::from_millis(2));
    }
}

fn headless_trace(name: &str, out: &Path) -> Vec<u8> {
    let opts = ReplayOptions { trace: Some(out.to_path_buf()), trace_every: 1, ..ReplayOptions::default() };
    chahan::replay::replay(&Path::new("recordings").join(format!("{name}.jsonl")), &opts).unwrap();
    std::fs::read(out).unwrap()
}

#[test]
fn single_steps_pauses_and_speed_leave_the_trace_as_a_headless_replay() {
    let dir = tempdir("steps");
    let p = prepared("tosses");
    let mailbox = Mailbox::default();
    let (tx, rx) = crossbeam_channel::unbounded();
    let trace = dir.join("viewer.jsonl");
    std::thread::scope(|scope| {
        let run = scope.spawn(|| run_replay(&p, 1.0 / 64.0, Some(&trace), &mailbox, &rx));
        for _ in 0..5 {
            tx.send(Control::Step).unwrap();
        }
        let f = wait_for(&mailbox, |f| f.snapshot.step == 5);
        assert!(f.status.paused);
        // paused: nothing moves
        std::thread::sleep(Duration::from_millis(100));
        assert!(mailbox.take().is_none_or(|f| f.snapshot.step == 5));
        tx.send(Control::Speed(4096.0)).unwrap();
        tx.send(Control::TogglePause).unwrap();
        let end = wait_for(&mailbox, |f| f.status.ended.is_some());
        assert_eq!(end.status.speed, Some(64.0), "speed clamped to the viewer's range");
        tx.send(Control::Restart).unwrap();
        tx.send(Control::TogglePause).unwrap();
        let again = wait_for(&mailbox, |f| f.status.ended.is_none());
        assert!(again.snapshot.t < end.snapshot.t);
        tx.send(Control::Quit).unwrap();
        let summary = run.join().unwrap().unwrap();
        assert!(summary.run.steps < end.snapshot.step, "the summary is of the pass after the restart");
    });
    assert_eq!(std::fs::read(&trace).unwrap(), headless_trace("tosses", &dir.join("headless.jsonl")));
}

#[test]
fn a_closed_viewer_ends_the_replay_and_published_frames_follow_the_simulation() {
    let p = prepared("slide");
    let mailbox = Mailbox::default();
    mailbox.want_field.store(true, std::sync::atomic::Ordering::Relaxed);
    let (tx, rx) = crossbeam_channel::unbounded();
    std::thread::scope(|scope| {
        let run = scope.spawn(|| run_replay(&p, 64.0, None, &mailbox, &rx));
        let f = wait_for(&mailbox, |f| f.snapshot.step > 100);
        assert!(f.field.is_some(), "the debug layers asked for the field");
        assert!((f.status.totals.sum() - f.snapshot.totals.sum()).abs() < 1e-12);
        drop(tx);
        let summary = run.join().unwrap().unwrap();
        assert!(summary.run.steps >= 100);
    });
}

fn tempdir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("chahan-session-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}
