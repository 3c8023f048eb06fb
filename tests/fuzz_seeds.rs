//! The fuzz targets' seed corpora (`fuzz/seeds/`) and random mutations of
//! them, run as ordinary property tests: the same parsers of outside data
//! never panic. To fuzz further (new inputs go to the ignored first folder):
//! `RUSTC_BOOTSTRAP=1 cargo fuzz run TARGET fuzz/corpus/TARGET fuzz/seeds/TARGET`
//! from `fuzz/` (targets: input_report, recording, scene).

use std::path::Path;

use proptest::prelude::*;

fn seeds(target: &str) -> Vec<Vec<u8>> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/seeds").join(target);
    let mut out: Vec<Vec<u8>> =
        std::fs::read_dir(dir).unwrap().map(|e| std::fs::read(e.unwrap().path()).unwrap()).collect();
    out.sort();
    assert!(!out.is_empty());
    out
}

fn input_report(data: &[u8]) {
    let _ = wiimote::protocol::decode_input(data);
    let (block, reports) = data.split_at(data.len().min(32));
    let mut d = wiimote::Decoder::new(block, Some(block), None);
    for (i, chunk) in reports.chunks(22).enumerate() {
        let _ = d.feed(i as f64 * 0.01, chunk);
    }
}

fn recording(data: &[u8]) {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(rec) = chahan::recording::parse(Path::new("fuzz.jsonl"), text) {
            let _ = chahan::recording::decode_samples(&rec);
        }
    }
}

fn scene(data: &[u8]) {
    if let Ok(scene) = serde_json::from_slice::<chahan::scene::SceneFile>(data) {
        if scene.sim.heightfield_cells <= 40 && scene.sim.field_layers <= 40 {
            if let Ok(mut sim) = chahan::sim::Simulator::new(scene.sim, 1) {
                sim.step(&chahan::sim::pan::PanPose::default());
            }
        }
    }
}

/// A seed with some bytes overwritten, some cut off.
fn mutated(target: &'static str) -> impl Strategy<Value = Vec<u8>> {
    let s = seeds(target);
    (0..s.len(), proptest::collection::vec((any::<usize>(), any::<u8>()), 0..8), any::<usize>()).prop_map(
        move |(i, edits, cut)| {
            let mut d = s[i].clone();
            for (at, b) in edits {
                if !d.is_empty() {
                    let n = d.len();
                    d[at % n] = b;
                }
            }
            let keep = if d.is_empty() { 0 } else { cut % (d.len() + 1) };
            d.truncate(keep.max(d.len() / 2));
            d
        },
    )
}

#[test]
fn the_seeds_themselves() {
    seeds("input_report").iter().for_each(|d| input_report(d));
    seeds("recording").iter().for_each(|d| recording(d));
    seeds("scene").iter().for_each(|d| scene(d));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]
    #[test]
    fn mutated_input_reports(d in mutated("input_report")) { input_report(&d); }
    #[test]
    fn mutated_recordings(d in mutated("recording")) { recording(&d); }
    #[test]
    fn mutated_scenes(d in mutated("scene")) { scene(&d); }
}
