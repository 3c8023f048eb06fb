//! `chahan report --quick` writes all three outputs, with the documented
//! keys and only finite numbers.

use std::process::Command;

fn all_finite(v: &serde_json::Value) -> bool {
    match v {
        serde_json::Value::Number(n) => n.as_f64().is_some_and(f64::is_finite),
        serde_json::Value::Array(a) => a.iter().all(all_finite),
        serde_json::Value::Object(o) => o.values().all(all_finite),
        _ => true,
    }
}

#[test]
fn the_quick_report_writes_markdown_json_and_plots() {
    let out = std::env::temp_dir().join(format!("chahan-report-{}", std::process::id()));
    let peer = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("peer/measured.json");
    let o = Command::new(env!("CARGO_BIN_EXE_chahan"))
        .args(["report", "--quick", "--out"])
        .arg(&out)
        .arg("--peer")
        .arg(&peer)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "report.md",
        "report.json",
        "work_precision.svg",
        "cost_per_cells.svg",
        "work_precision.png",
        "cost_per_cells.png",
        "tilt_error.svg",
        "tilt_error.png",
    ] {
        assert!(std::fs::metadata(out.join(f)).unwrap().len() > 200, "{f}");
    }
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    assert!(all_finite(&j));
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get()) as u64;
    assert!(j["machine"]["cpu"].is_string() && j["machine"]["cores"].as_u64() == Some(cores), "{}", j["machine"]);
    let runs = j["grid_runs"].as_array().unwrap();
    for key in [
        "recording",
        "heightfield_cells",
        "field_cells",
        "dt_s",
        "step_median_us",
        "step_p99_us",
        "com_rmse_m",
        "heightfield_l1",
        "mass_drift",
    ] {
        assert!(runs.iter().all(|r| r.get(key).is_some()), "grid_runs.{key}");
    }
    let cells: Vec<u64> = runs.iter().map(|r| r["heightfield_cells"].as_u64().unwrap()).collect();
    assert!(cells.contains(&441) && cells.contains(&1521), "{cells:?}");
    assert!(runs.iter().all(|r| r["mass_drift"].as_f64().unwrap() <= 1e-9));
    for key in ["filter", "mean_deg", "worst_deg", "ns_per_update"] {
        assert!(j["fusion_runs"].as_array().unwrap().iter().all(|r| r.get(key).is_some()), "fusion_runs.{key}");
    }
    // the peer's figures as given: every run of the file, its keys kept
    let given: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&peer).unwrap()).unwrap();
    let peer_runs = j["peer_runs"].as_array().unwrap();
    assert_eq!(peer_runs.len(), given.as_array().unwrap().len());
    assert!(peer_runs.iter().all(|r| r["cpu_s_per_sim_s"].as_f64().is_some_and(|c| c > 0.0)), "{peer_runs:?}");
    let scripted = j["script_fusion_runs"].as_array().unwrap();
    // the default filter and the plan's others, each on every quick session
    let sessions = chahan::experiments::scored_sessions(true).len();
    assert!(scripted.len() >= sessions && scripted.len() % sessions == 0, "every session: {}", scripted.len());
    assert!(scripted.iter().all(|r| r["rmse_deg"].as_f64().unwrap() < 1.5), "{scripted:?}");
    // the translation scored beside the tilt: the quick plan's tosses have stops
    let tosses: Vec<_> = scripted.iter().filter(|r| r["script"] == "tosses/1").collect();
    assert!(!tosses.is_empty() && tosses.iter().all(|r| r["translation"]["stops"].as_u64() >= Some(10)), "{tosses:?}");
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    let row = md.lines().find(|l| l.starts_with("| gated_vqf | tosses/1 |")).unwrap_or_default();
    assert_eq!(row.matches('|').count(), 8, "tilt and translation columns: {row}");
    assert!(row.contains("stops)"), "{row}");
    assert!(md.contains("table 4.1") && md.contains("table 4.2") && md.contains("E5200"));
    // the grid table: both models, coarser grids against a reference
    let grid = &j["grid_convergence"];
    let points = grid["points"].as_array().unwrap();
    for model in ["granular", "thesis"] {
        let own: Vec<_> = points.iter().filter(|p| p["model"] == model).collect();
        assert!(own.iter().filter(|p| p["reference"] == true).count() == 1, "{model}");
        assert!(own.iter().filter(|p| p["reference"] == false).all(|p| p["com_rmse_m"].as_f64().unwrap() > 0.0));
    }
    assert!(grid["orders"].as_array().unwrap().len() == 2);
    assert!(md.contains("Grid convergence") && md.contains("Observed order"));
    // the wok toss: the rice rises centimetres each cycle and little spills
    let wok = j["wok"].as_array().unwrap();
    assert!(!wok.is_empty() && md.contains("toss in a wok"));
    for w in wok {
        let (rise, spilled) = (w["rise_median"].as_f64().unwrap(), w["spilled"].as_f64().unwrap());
        assert!(rise > 0.02 && rise < 0.2 && (0.0..0.1).contains(&spilled), "{w}");
    }
    let png = std::fs::read(out.join("work_precision.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    std::fs::remove_dir_all(out).ok();
}

/// The report's runs on two threads give what one thread gives, bit for
/// bit (only the timings differ): replays of both models with and without
/// their tosses followed, a wok toss and its mixing.
#[test]
fn runs_on_two_threads_are_bit_identical_to_one() {
    use chahan::experiments::{Job, RunKey, Runs};
    use chahan::sim::params::Model;
    let (tosses, flip) = (RunKey::granular("tosses", 11, 240.0), RunKey::granular("flip", 11, 480.0));
    let thesis = RunKey { model: Model::Thesis, ..RunKey::granular("slide", 11, 240.0) };
    let needs = [
        ("a", Job::Replay(tosses, true)),
        ("a", Job::Replay(flip, false)),
        ("b", Job::Replay(thesis, false)),
        ("b", Job::Toss(11, 240)),
        ("b", Job::Mixing(11, 240, 2.7, 1.0)),
        ("c", Job::Replay(tosses, false)),
    ];
    let one = Runs::execute(&needs, 1, &|| {}).unwrap();
    let two = Runs::execute(&needs, 2, &|| {}).unwrap();
    assert_eq!((one.len(), two.len()), (5, 5), "the same run asked twice runs once");
    for key in [tosses, flip, thesis] {
        let (a, b) = (one.replay(key).unwrap(), two.replay(key).unwrap());
        assert!(a.com == b.com && a.heights == b.heights && a.rows == b.rows && a.air == b.air, "{key:?}");
        assert_eq!((a.spilled, a.drift, a.made, a.sim_seconds), (b.spilled, b.drift, b.made, b.sim_seconds));
    }
    assert_eq!(one.tosses(tosses).unwrap().tosses, two.tosses(tosses).unwrap().tosses);
    let (a, b) = (one.toss(11, 240.0).unwrap(), two.toss(11, 240.0).unwrap());
    assert_eq!(serde_json::to_string(a).unwrap(), serde_json::to_string(b).unwrap());
    let (a, b) = (one.mixing(11, 240.0, 2.7, 1.0).unwrap(), two.mixing(11, 240.0, 2.7, 1.0).unwrap());
    assert_eq!(serde_json::to_string(a).unwrap(), serde_json::to_string(b).unwrap());
}

/// Every report plot the README shows is this build's: docs/make-pictures.sh
/// copies it from a full `chahan report`, and the report writes it.
#[test]
fn the_readmes_report_plots_come_from_the_report() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let script = std::fs::read_to_string(root.join("docs/make-pictures.sh")).unwrap();
    let shown: Vec<&str> = ["work_precision", "cost_per_cells", "tilt_error"]
        .into_iter()
        .filter(|p| readme.contains(&format!("(docs/{p}.png)")))
        .collect();
    assert!(shown.contains(&"work_precision") && shown.contains(&"cost_per_cells"), "{shown:?}");
    assert!(script.contains("\"$chahan\" report --out \"$tmp/report\""), "the script runs the full report");
    for p in shown {
        assert!(script.contains(p) && script.contains("cp \"$tmp/report/$plot.png\" \"docs/$plot.png\""), "{p}");
    }
}
