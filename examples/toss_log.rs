//! Every toss of a bundled recording, as the report's flight table scores
//! it: `cargo run --release --example toss_log -- NAME [N] [DT] [SCATTER]` prints per
//! throw its volume, height, spread at launch and apex, what landed (and of the
//! group itself), and the group's landing offset.

use chahan::experiments::{TossLog, bundled, grid_scene, replay_observed};

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "tosses".into());
    let n: usize = args.next().map_or(Ok(21), |a| a.parse())?;
    let dt: f64 = args.next().map_or(Ok(1.0 / 240.0), |a| a.parse())?;
    let rec = bundled(&name)?;
    let mut scene = grid_scene(n, dt);
    if let Some(k) = args.next() {
        scene.params.launch_scatter = k.parse()?;
    }
    let mut log = TossLog::default();
    let mut end = None;
    replay_observed(&rec, scene, &mut |sim| {
        log.observe(sim);
        end = Some((sim.conversions(), sim.time(), sim.totals()));
    })?;
    for t in &log.tosses {
        let apex = t.apex.map_or("-".into(), |(at, z, s)| format!("{:.3} s z {:.3} spread {:.2} cm", at, z, s * 100.0));
        println!(
            "t {:.3} thrown {:.0} cm³ rise {:.1} cm spread {:.2} cm apex {} growth {} landed {:.0} cm³ (from the group {:.0} cm³) offset {}",
            t.launch_t,
            t.thrown * 1e6,
            t.rise() * 100.0,
            t.launch_spread * 100.0,
            apex,
            t.spread_growth().map_or("-".into(), |g| format!("{g:.2}")),
            t.landed.volume * 1e6,
            t.group_landed.volume * 1e6,
            t.landing_offset().map_or("-".into(), |o| format!("{:.1} cm", o * 100.0)),
        );
    }
    if let Some((c, t, v)) = end {
        println!("{:.1} particles/s; {c:?}; {v:?}", c.upper_to_outer as f64 / t);
    }
    Ok(())
}
