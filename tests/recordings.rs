//! The bundled recordings as fixtures: deterministic replays, golden
//! summaries, the generator, and the program's answers to bad files.

use std::path::{Path, PathBuf};
use std::process::Command;

use chahan::replay::{ReplayOptions, replay};

const ALL: [&str; 8] = ["slide", "tosses", "throw-out", "flip", "shake", "spin", "chef", "wok"];

fn bundled(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings").join(format!("{name}.jsonl"))
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("chahan-tests-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn chahan(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_chahan")).args(args).output().unwrap()
}

#[test]
fn every_bundled_recording_replays_to_a_byte_identical_trace() {
    for name in ALL {
        let traces: Vec<Vec<u8>> = (0..2)
            .map(|k| {
                let t = temp(&format!("{name}-{k}.trace.jsonl"));
                replay(
                    &bundled(name),
                    &ReplayOptions { trace: Some(t.clone()), trace_every: 1, ..ReplayOptions::default() },
                )
                .unwrap();
                std::fs::read(t).unwrap()
            })
            .collect();
        assert!(!traces[0].is_empty());
        assert_eq!(traces[0], traces[1], "{name}");
    }
}

/// (name, inner, spilled at the end in cm³, inner→upper conversions, particles made at least),
/// under the default (granular) model and the default fusion.
const GOLDEN: [(&str, f64, f64, u64, u64); 8] = [
    // the rice slides with the tilt (below the bed's friction angle it stays);
    // the bias is learnt from the resting start without a jolt, so nothing is thrown
    ("slide", 1200.0, 0.0, 0, 0),
    // three tosses, each throws the rice
    ("tosses", 1200.0, 0.0, 3, 0),
    // the pan's 20 cm jerk, followed by the pan (zero-velocity updates), pulls
    // the bottom from under the rice in the air: part of it falls beyond the rim
    ("throw-out", 1103.6, 96.4, 1, 100),
    // turned over: all of it pours out and lies on the table 10 cm below
    ("flip", 0.0, 1200.0, 13, 400),
    // 3.5 g sideways at 6 Hz: only the rice near the wall reaches it within
    // a half-cycle, and a little goes over
    ("shake", 1194.8, 5.2, 2, 0),
    ("spin", 1200.0, 0.0, 75, 0),
    // a chef's toss in the flat pan, three cycles a second for 5 s: a throw
    // every cycle; the thrown groups carry the rice's and the pan's turn and
    // most lands beyond the rim at this step (not converged in the step:
    // the report's spill against the step, the README's open points)
    ("chef", 359.4, 840.6, 52, 600),
    // the chef's toss in Ko & Hu's wok (the header's scene), at the default 21²
    ("wok", 1157.4, 42.6, 39, 20),
];

/// FNV-1a (64 bit) and length of each recording's full trace under
/// `"model": "thesis"`: the thesis's printed behaviour, kept bit for bit.
const THESIS_TRACES: [(&str, u64, usize); 7] = [
    ("slide", 0x3f3d1f2d2f6e57e1, 1402406),
    ("tosses", 0xe3953229dfa41d2e, 944955),
    ("throw-out", 0xfea0caa8bbd1d6e7, 620434),
    ("flip", 0xfc4a05a96b2510e0, 669741),
    ("shake", 0x117a1d94c013dd25, 698853),
    ("spin", 0x338d730567f03a71, 698445),
    ("chef", 0x4459168718fe1292, 825862),
];

fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3))
}

#[test]
fn the_thesis_model_replays_every_recording_as_before() {
    let scene = temp("thesis-scene.json");
    std::fs::write(&scene, r#"{"model": "thesis"}"#).unwrap();
    for (name, hash, len) in THESIS_TRACES {
        let t = temp(&format!("{name}-thesis.trace.jsonl"));
        let options = ReplayOptions {
            scene: Some(scene.clone()),
            trace: Some(t.clone()),
            trace_every: 1,
            ..ReplayOptions::default()
        };
        replay(&bundled(name), &options).unwrap();
        let bytes = std::fs::read(t).unwrap();
        assert_eq!((fnv1a(&bytes), bytes.len()), (hash, len), "{name}");
    }
}

#[test]
fn golden_summaries() {
    for (name, inner, spilled, thrown, particles) in GOLDEN {
        let s = replay(&bundled(name), &ReplayOptions::default()).unwrap();
        let e = s.run.end;
        assert!((e.inner * 1e6 - inner).abs() < 0.5, "{name}: inner {} cm³", e.inner * 1e6);
        assert!((e.spilled * 1e6 - spilled).abs() < 0.5, "{name}: spilled {} cm³", e.spilled * 1e6);
        assert!(((e.inner + e.upper + e.outer + e.spilled) - 1.2e-3).abs() < 1.2e-12, "{name}: volume drift");
        assert_eq!(s.run.conversions.inner_to_upper, thrown, "{name}");
        assert!(s.run.conversions.upper_to_outer >= particles, "{name}: {:?}", s.run.conversions);
        assert_eq!((s.decode_warnings, s.run.dropouts), (0, 0), "{name}");
    }
}

#[test]
fn the_generator_recreates_each_bundled_recording_byte_for_byte() {
    for name in ALL {
        let out = temp(&format!("{name}.jsonl"));
        let o = chahan(&["record", out.to_str().unwrap(), "--emulate", "--script", name]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert_eq!(std::fs::read(&out).unwrap(), std::fs::read(bundled(name)).unwrap(), "{name}");
    }
}

#[test]
fn a_live_play_and_its_replay_give_the_same_trace() {
    let (rec, live, again) = (temp("live.jsonl"), temp("live.trace.jsonl"), temp("again.trace.jsonl"));
    let s = |p: &PathBuf| p.to_str().unwrap().to_string();
    let o = chahan(&[
        "play",
        "--emulate",
        "--script",
        "throw-out",
        "--headless",
        "--record",
        &s(&rec),
        "--trace",
        &s(&live),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = chahan(&["replay", &s(&rec), "--headless", "--trace", &s(&again)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (a, b) = (std::fs::read(live).unwrap(), std::fs::read(again).unwrap());
    assert!(a.len() > 10_000);
    assert_eq!(a, b);
}

#[test]
fn ctrl_c_during_play_leaves_a_readable_recording() {
    let rec = temp("interrupted.jsonl");
    let mut child = Command::new(env!("CARGO_BIN_EXE_chahan"))
        .args(["play", "--emulate", "--headless", "--record", rec.to_str().unwrap()])
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let killed = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(killed.success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(0), "Ctrl-C ends play cleanly");
    let r = chahan::recording::read(&rec).unwrap();
    assert!(r.warnings.is_empty());
    let (samples, _) = chahan::recording::decode_samples(&r);
    assert!(samples.len() > 50, "{} samples recorded", samples.len());
}

#[test]
fn bad_recordings_get_one_sentence_naming_file_and_line() {
    let good = std::fs::read_to_string(bundled("tosses")).unwrap();
    let lines: Vec<&str> = good.lines().collect();
    let cases: Vec<(&str, String, &str)> = vec![
        ("not.jsonl", "hello there\n".into(), "is not a chahan recording"),
        ("version.jsonl", good.replacen("\"version\":1", "\"version\":2", 1), "is a recording of version 2"),
        ("line.jsonl", format!("{}\n{}\n{{oops\n{}\n", lines[0], lines[1], lines[2]), ":3: not a JSON object"),
        ("hex.jsonl", format!("{}\n{{\"t\": 0.1, \"report\": \"35zz\"}}\n", lines[0]), ":2: `35zz` is not hex bytes"),
        (
            "back.jsonl",
            format!("{}\n{}\n{{\"t\": 0.0, \"report\": \"3000\"}}\n", lines[0], lines[5]),
            ":3: time 0 goes back",
        ),
    ];
    for (file, text, want) in cases {
        let p = temp(file);
        std::fs::write(&p, text).unwrap();
        let o = chahan(&["replay", p.to_str().unwrap(), "--headless"]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{file}: {err}");
        assert_eq!(err.lines().count(), 1, "{file}: {err}");
        assert!(err.contains(file) && err.contains(want), "{file}: {err}");
    }
}

#[test]
fn a_cut_off_last_line_is_replayed_with_a_warning() {
    let good = std::fs::read_to_string(bundled("tosses")).unwrap();
    let p = temp("cut.jsonl");
    std::fs::write(&p, &good[..good.len() - 20]).unwrap();
    let o = chahan(&["replay", p.to_str().unwrap(), "--headless"]);
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stdout).contains("the last line is cut off"));
}

#[test]
fn an_unwritable_output_fails_before_play_starts() {
    let o = chahan(&["play", "--emulate", "--script", "tosses", "--headless", "--record", "/proc/nope/x.jsonl"]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("cannot create the folder /proc/nope"), "{err}");
    assert!(o.stdout.is_empty(), "nothing was played");
}

#[test]
fn the_default_job_replays_the_toss_recording() {
    let o = chahan(&[]);
    assert!(o.status.success());
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("recordings/tosses.jsonl") && out.contains("inner→upper 3"), "{out}");
}

#[test]
fn decode_prints_every_data_report() {
    let o = chahan(&["decode", bundled("spin").to_str().unwrap()]);
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    let rows: Vec<serde_json::Value> = text.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert!(rows.len() > 500);
    assert!(rows.iter().any(|r| r["gyro_fast"][2] == true), "the spin uses the fast range");
    for key in ["t", "buttons", "accel", "gyro", "gyro_fast"] {
        assert!(rows[0].get(key).is_some(), "{key}");
    }
}

#[test]
fn a_play_with_a_calibration_file_stores_it_and_replays_identically() {
    let (cal, rec, live, again) =
        (temp("cal.json"), temp("cal-play.jsonl"), temp("cal-live.trace.jsonl"), temp("cal-again.trace.jsonl"));
    let s = |p: &PathBuf| p.to_str().unwrap().to_string();
    assert!(chahan(&["calibrate", "--emulate", "--out", &s(&cal)]).status.success());
    let o = chahan(&[
        "play",
        "--emulate",
        "--script",
        "tosses",
        "--headless",
        "--calibration",
        &s(&cal),
        "--record",
        &s(&rec),
        "--trace",
        &s(&live),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let header = chahan::recording::read(&rec).unwrap().header;
    let stored = header.user_calibration.expect("the calibration is in the header");
    assert!(stored.gyro_bias.is_some() && stored.accel().is_some());
    assert!(chahan(&["replay", &s(&rec), "--headless", "--trace", &s(&again)]).status.success());
    assert_eq!(std::fs::read(live).unwrap(), std::fs::read(again).unwrap());
}

#[test]
fn the_state_at_a_time_is_written_as_one_json_object() {
    let out = temp("slide-state.json");
    let o = chahan(&[
        "replay",
        bundled("slide").to_str().unwrap(),
        "--headless",
        "--state-at",
        "6.5",
        "--state",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let t = j["t"].as_f64().unwrap();
    assert!((6.5..6.55).contains(&t), "{t}");
    let hf = &j["heightfield"];
    let n = hf["n"].as_u64().unwrap() as usize;
    let l = hf["cell_m"].as_f64().unwrap();
    let heights: Vec<f64> = hf["heights_m"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    let inside: Vec<bool> = hf["inside"].as_array().unwrap().iter().map(|v| v.as_bool().unwrap()).collect();
    assert_eq!((heights.len(), inside.len()), (n * n, n * n));
    assert!(heights.iter().zip(&inside).all(|(h, i)| *h >= 0.0 && (*i || *h == 0.0)));
    let wall = j["wall_height_m"].as_f64().unwrap();
    assert!((wall - 0.066).abs() < 1e-12 && heights.iter().all(|&h| h <= wall));
    let inner = j["totals"]["inner"].as_f64().unwrap();
    assert!((heights.iter().sum::<f64>() * l * l - inner).abs() < 1e-12 * inner.max(1e-9));
    for key in ["upper", "outer", "spilled"] {
        assert!(j["totals"][key].is_number(), "{key}");
    }
    assert_eq!(j["pose"]["up"].as_array().unwrap().len(), 3);
    assert_eq!(j["pose"]["pos"].as_array().unwrap().len(), 3);
    // after the end of the replay: refused, and nothing written
    let late = temp("late-state.json");
    let o = chahan(&["replay", bundled("slide").to_str().unwrap(), "--headless", "--state-at", "999", "--state"]);
    assert!(!o.status.success());
    let o = chahan(&[
        "replay",
        bundled("slide").to_str().unwrap(),
        "--headless",
        "--state-at",
        "999",
        "--state",
        late.to_str().unwrap(),
    ]);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("before that"));
    assert!(!late.exists());
}

/// A chef's toss keeps part of the rice in the air most of the time: over the
/// tossing (from the second cycle to the last) some rice is in the air in
/// nearly every step and on average half of it; part of it is thrown while
/// another part is still flying (3.109 relaxed: the group still in the air
/// flies on as particles and lands on the rice in the pan), and the pan
/// keeps it all.
#[test]
fn the_chefs_toss_keeps_rice_in_the_air_most_of_the_time() {
    let t = temp("chef.trace.jsonl");
    let summary =
        replay(&bundled("chef"), &ReplayOptions { trace: Some(t.clone()), trace_every: 1, ..ReplayOptions::default() })
            .unwrap();
    let rows: Vec<serde_json::Value> =
        std::fs::read_to_string(t).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    let tossing: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| (2.3..6.7).contains(&r["t"].as_f64().unwrap()))
        .map(|r| (r["upper"].as_f64().unwrap(), r["outer"].as_f64().unwrap()))
        .collect();
    let share = |f: &dyn Fn(&(f64, f64)) -> bool| tossing.iter().filter(|r| f(r)).count() as f64 / tossing.len() as f64;
    let in_air = share(&|r| r.0 + r.1 > 1e-9);
    let two_groups = share(&|r| r.0 > 1e-9 && r.1 > 1e-9);
    let mean = tossing.iter().map(|r| r.0 + r.1).sum::<f64>() / tossing.len() as f64 / 1.2e-3;
    println!(
        "rice in the air in {:.0} % of the steps, {:.0} % of it on average; two groups in {:.0} %",
        in_air * 100.0,
        mean * 100.0,
        two_groups * 100.0
    );
    assert!(in_air > 0.75 && mean > 0.3, "in the air {in_air:.2} of the time, {mean:.2} of the rice");
    assert!(two_groups > 0.05 && summary.run.conversions.outer_to_inner > 0, "{two_groups} {:?}", summary.run);
    // what a chef loses in the flat pan is not converged in the step yet
    // (the report's dt table): it is not asserted here
}
