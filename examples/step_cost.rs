//! What a simulator step costs on a bundled recording at one grid:
//! `cargo run --release --example step_cost -- NAME N [DT] [THREADS]` replays
//! `recordings/NAME.jsonl` with `N²` heightfield cells and `N+2` field
//! layers and prints the median and p99 of the steps with rice in the pan
//! only and with rice in the air, the field stage's in the air, the
//! stage medians in the air, what the field costs to make and hold, and a
//! hash of the results (an optimisation must leave it the same).

use chahan::experiments::StepCost;
use chahan::experiments::{bundled, grid_scene, replay_scene};
use chahan::sim::{Simulator, StageTimes};
use chahan::stats::percentile;

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "tosses".into());
    let n: usize = args.next().map_or(Ok(21), |a| a.parse())?;
    let dt: f64 = args.next().map_or(Ok(1.0 / 240.0), |a| a.parse())?;
    let threads: usize = args.next().map_or(Ok(1), |a| a.parse())?;
    let scene = || {
        let mut s = grid_scene(n, dt);
        s.params.threads = threads;
        s
    };
    let made = std::time::Instant::now();
    let sim = Simulator::new(scene(), 0)?;
    let (new_ms, bytes) = (made.elapsed().as_secs_f64() * 1e3, sim.field().map_or(0, |f| f.heap_bytes()));
    let r = replay_scene(&bundled(&name)?, scene())?;
    let cost = StepCost::of(&r.profile);
    println!(
        "{name} {n}²: rice in the pan: median {:.1} µs; in the air: median {:.1} µs, p99 {:.1} µs",
        cost.pan_median_us, cost.air_median_us, cost.air_p99_us
    );
    let air: Vec<_> = r.profile.stages.iter().zip(&r.air).filter(|(_, a)| **a).map(|(s, _)| *s).collect();
    let q = |f: fn(&StageTimes) -> f64, p: f64| percentile(&air.iter().map(f).collect::<Vec<_>>(), p) * 1e6;
    println!(
        "air stages (median µs): inner {:.1} field {:.1} particles {:.1} conversions {:.1}; field p99 {:.1}",
        q(|s| s.inner, 0.5),
        q(|s| s.field, 0.5),
        q(|s| s.particles, 0.5),
        q(|s| s.conversions, 0.5),
        q(|s| s.field, 0.99)
    );
    // the run's results bit for bit (the CoM and volumes at 120 Hz, the final heights):
    // an optimisation must leave this the same
    let bits = r.rows.iter().flat_map(|(t, v, c)| [*t, *v, c.x, c.y, c.z]).chain(r.heights.iter().copied());
    let hash = bits.fold(0xcbf2_9ce4_8422_2325u64, |h, x| (h ^ x.to_bits()).wrapping_mul(0x0100_0000_01b3));
    println!("results: {hash:016x} ({} particles made, {:.6e} m³ spilled)", r.made, r.spilled);
    let field_bytes = r.field_bytes.max(bytes);
    println!("field: made in {new_ms:.2} ms, {bytes} bytes at the start, at most {field_bytes} bytes");
    let mut slow: Vec<_> = air.iter().collect();
    let total = |s: &&StageTimes| s.inner + s.field + s.particles + s.conversions;
    slow.sort_by(|a, b| total(b).total_cmp(&total(a)));
    for s in slow.iter().take(std::env::var("SLOWEST").map_or(0, |v| v.parse().unwrap_or(0))) {
        println!(
            "slow: inner {:.0} field {:.0} particles {:.0} conversions {:.0} µs",
            s.inner * 1e6,
            s.field * 1e6,
            s.particles * 1e6,
            s.conversions * 1e6
        );
    }
    Ok(())
}
