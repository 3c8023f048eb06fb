//! Writing the report: `report.json`, `report.md` and SVG plots.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result};

use crate::experiments::{FlightFigures, Report, THESIS_FPS, grid};

/// Writes the three outputs into `dir`.
pub fn write(report: &Report, dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let json = serde_json::to_string_pretty(report)?;
    std::fs::write(dir.join("report.json"), json + "\n").with_context(|| format!("cannot write {}", dir.display()))?;
    std::fs::write(dir.join("report.md"), markdown(report))
        .with_context(|| format!("cannot write {}", dir.display()))?;
    for svg in super::plots::draw_all(report, dir)? {
        to_png(&svg, &svg.with_extension("png"))?;
    }
    Ok(())
}

/// The font the PNG plots' text is drawn with (bundled: see assets/fonts).
/// Rasterises an SVG plot to PNG (resvg, with the bundled font).
pub fn to_png(svg: &Path, png: &Path) -> Result<()> {
    use resvg::{tiny_skia, usvg};
    let text = std::fs::read_to_string(svg).with_context(|| format!("cannot read {}", svg.display()))?;
    let opt = crate::fonts::svg_options();
    let tree = usvg::Tree::from_str(&text, &opt).map_err(|e| anyhow::anyhow!("{}: {e}", svg.display()))?;
    let size = tree.size().to_int_size();
    let mut pixmap = tiny_skia::Pixmap::new(size.width(), size.height()).context("empty plot")?;
    pixmap.fill(tiny_skia::Color::WHITE);
    resvg::render(&tree, tiny_skia::Transform::default(), &mut pixmap.as_mut());
    pixmap.save_png(png).map_err(|e| anyhow::anyhow!("cannot write {}: {e}", png.display()))
}

fn thesis_fps(cells: usize) -> Option<f64> {
    THESIS_FPS.iter().find(|(g, _)| g * g == cells).map(|(_, f)| *f)
}

/// The Markdown report.
pub fn markdown(r: &Report) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# chahan report{}\n", if r.quick { " (--quick)" } else { "" });
    let _ = writeln!(
        s,
        "Machine: {} ({} logical cores); {} run(s) at a time, each on one core; medians of one run.\n",
        r.machine.cpu, r.machine.cores, r.threads
    );
    let _ = writeln!(s, "## Step cost and error per grid and step (table 4.1)\n");
    if let Some(g) = r.grid_runs.iter().find(|g| g.reference) {
        let n = g.heightfield_cells.isqrt();
        let _ = writeln!(
            s,
            "Every error is against one reference per recording: the {n}²/{}³ run at 1/{:.0} s (granular; the grid table's reference, the finest step the report runs that grid at). The column \"vs own finest step\" is the CoM RMSE against the same grid at the finest step run on it.\n",
            n + 2,
            1.0 / g.dt_s
        );
    }
    let _ = writeln!(
        s,
        "The thesis's FPS are whole frames with rendering on a 2.5 GHz Core 2 (E5200); here a step is the simulation alone, so the ratio (thesis frame over the median step with rice in the air) is an upper bound on the speed-up of the model.\n"
    );
    let _ = writeln!(
        s,
        "| recording | cells (heightfield / field) | dt (s) | step median (µs) | p99 (µs) | rice in the air: median (µs) | inner / field / particles / conversions (µs) | CPU s per sim s | CoM RMSE (m) | vs own finest step (m) | heightfield L1 | spilled diff (cm³) | mass drift | thesis frame (µs) | ratio |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for g in &r.grid_runs {
        let thesis = thesis_fps(g.heightfield_cells).map(|f| 1e6 / f);
        let _ = writeln!(
            s,
            "| {} | {} / {} | 1/{:.0} | {:.1} | {:.1} | {:.1} | {:.1} / {:.1} / {:.1} / {:.1} | {:.4} | {} | {:.2e} | {} | {:.2} | {:.1e} | {} | {} |",
            g.recording,
            g.heightfield_cells,
            g.field_cells,
            1.0 / g.dt_s,
            g.step_median_us,
            g.step_p99_us,
            g.air_step_median_us,
            g.stages.inner,
            g.stages.field,
            g.stages.particles,
            g.stages.conversions,
            g.cpu_s_per_sim_s,
            if g.reference { "reference".into() } else { format!("{:.2e}", g.com_rmse_m) },
            g.step_error_m,
            if g.reference { "-".into() } else { format!("{:.3}", g.heightfield_l1) },
            g.spilled_diff_m3 * 1e6,
            g.mass_drift,
            thesis.map_or("-".into(), |t| format!("{t:.0}")),
            thesis.map_or("-".into(), |t| format!(
                "{:.0}×",
                t / if g.air_step_median_us > 0.0 { g.air_step_median_us } else { g.step_median_us.max(1e-9) }
            )),
        );
    }
    if !r.dt_slopes.is_empty() {
        let _ = writeln!(
            s,
            "\nConvergence in the step: slope of log(CoM RMSE against the same grid at the finest step) over log(dt), per recording and grid (1 = first order): {}\n",
            r.dt_slopes
                .iter()
                .map(|d| format!("{} {}²: {:.2}", d.recording, d.grid, d.slope))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    let _ = writeln!(
        s,
        "\nPlots: `work_precision` (a panel per recording: the error against the reference over CPU seconds per simulated second, a line per grid, a marker per step, real time and the thesis's frames marked), `cost_per_cells` (the step's median with rice in the air per recording, and with all of it in the pan, against the cells, log–log, with fitted slopes).\n"
    );
    s.push_str(&grid::markdown(&r.grid_convergence));
    let _ = writeln!(s, "## The upper rice as free particles or as the probability field (table 4.2)\n");
    let _ = writeln!(
        s,
        "| servings | particles | free particles (s/step) | probability field (s/step) | thesis: particles | thesis: field |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for u in &r.upper_cost {
        let _ = writeln!(
            s,
            "| {} | {} | {:.2e} | {:.2e} | {:.1e} | {:.1e} |",
            u.servings, u.particles, u.particles_s, u.field_s, u.thesis_s.0, u.thesis_s.1
        );
    }
    let _ = writeln!(s, "\n## Rice in flight against free fall\n");
    let _ = writeln!(
        s,
        "| recording | flights | CoM RMSE to the parabola (m) | max (m) | time within 1 cm of the apex: model (s) | parabola (s) |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for b in &r.ballistic {
        let _ = writeln!(
            s,
            "| {} | {} | {:.4} | {:.4} | {:.3} | {:.3} |",
            b.recording, b.flights, b.rmse_m, b.max_m, b.model_near_apex_s, b.parabola_near_apex_s
        );
    }
    flight_table(&mut s, &r.flight);
    wok_tables(&mut s, r);
    let _ = writeln!(s, "\n## Fusion on the bundled BROAD trials\n");
    let _ = writeln!(s, "| filter | trials | mean RMSE (°) | worst (°) | ns per update |");
    let _ = writeln!(s, "|---|---|---|---|---|");
    for f in &r.fusion_runs {
        let _ = writeln!(
            s,
            "| {} | {} | {:.2} | {:.2} | {:.0} |",
            f.filter, f.trials, f.mean_deg, f.worst_deg, f.ns_per_update
        );
    }
    let _ = writeln!(
        s,
        "\n`vqf` and `madgwick` are the reference filters (the `vqf-rs` port of VQF and the `ahrs` crate's Madgwick filter, β = {}), fed the gyro minus a zero-rate from the first {} s, through the same decoding and scoring. `gated_vqf` (the default) is VQF's core with the accelerometer weighed by how far the remote is from measuring gravity alone, the gyro integrated to second order over the samples' own times, and the bias learnt from a quarter second of stillness (or guessed in the hand); `clipped_vqf`, the former default, is VQF's core behind chahan's clipping handling.",
        crate::fusion::MADGWICK_BETA,
        crate::fusion::REFERENCE_ZERO_RATE_S
    );
    let _ = writeln!(
        s,
        "\nOn whole scored sessions, from the first sample to the last with nothing excluded (the emulated remote with noise, quantisation, clipping, a gyro up to ±5 °/s per axis off its block and the reports its link loses): the project's own (`project/seed`) and sessions of other shapes (a shake right after pick-up, rolls that turn the up vector over, fast faces, a wok toss, stirring, tosses separated by stillness whose acceleration starts at its peak (`tosses`) or rises from zero as a hand's does (`smooth-tosses`), ten minutes mixed; every third seed starts in the hand). Tilt: the inclination error's RMSE and largest value. Translation, each filter with its own (`clipped_vqf` the spring, the others zero-velocity updates), against the remote's true displacement: the largest error while the hand moves and 0.1 s after each stop (targets 2 and 0.5 cm on tosses separated by stillness), and the acceleration's RMS error in the 1–5 Hz band beside the true acceleration's RMS there.\n"
    );
    let _ = writeln!(
        s,
        "| filter | session | RMSE (°) | max (°) | moving, largest (cm) | 0.1 s after stops (cm) | 1–5 Hz acceleration error / RMS (m/s²) |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    for f in &r.script_fusion_runs {
        let t = &f.translation;
        let after =
            if t.stops > 0 { format!("{:.2} ({} stops)", t.after_stop_max_m * 100.0, t.stops) } else { "–".into() };
        let _ = writeln!(
            s,
            "| {} | {} | {:.2} | {:.2} | {:.2} | {after} | {:.2} / {:.2} |",
            f.filter,
            f.script,
            f.rmse_deg,
            f.max_deg,
            t.moving_max_m * 100.0,
            t.band_acc_rmse,
            t.band_acc_rms
        );
    }
    let _ = writeln!(s, "\n## Rigid-body peer\n");
    if r.peer_runs.is_empty() {
        let _ = writeln!(
            s,
            "Not in this report: run `cargo run --release -p chahan-peer --features rapier -- --out peer.json` (minutes per run), then `chahan report --peer peer.json`."
        );
    } else {
        let _ = writeln!(
            s,
            "The `tosses` pan motion with the rice as rapier3d balls of 0.6 cm³ (CCD on), against this model on the same motion (21²/23³ cells, the recording's two servings, at the same step where the report ran it). This model's cost hardly depends on the amount of rice (table 4.2: the field costs the same at two and four servings), so the 4000-grain rows compare with the same figure.\n"
        );
        let _ = writeln!(
            s,
            "| engine | grains | dt (s) | CPU s per simulated s | grains tunnelled | this model, CPU s per simulated s | ratio |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|---|");
        for p in &r.peer_runs {
            let ours = r
                .grid_runs
                .iter()
                .find(|g| g.recording == "tosses" && g.heightfield_cells == 441 && (g.dt_s - p.dt_s).abs() < 1e-9)
                .or_else(|| r.grid_runs.iter().find(|g| g.recording == "tosses" && g.heightfield_cells == 441));
            let (mine, ratio) = ours.map_or(("-".to_string(), "-".to_string()), |g| {
                (
                    format!("{:.4}", g.cpu_s_per_sim_s),
                    format!("{:.0}×", p.cpu_s_per_sim_s / g.cpu_s_per_sim_s.max(1e-12)),
                )
            });
            let _ = writeln!(
                s,
                "| {} | {} | 1/{:.0} | {:.2} | {} | {} | {} |",
                p.engine,
                p.grains,
                1.0 / p.dt_s,
                p.cpu_s_per_sim_s,
                p.tunnelled,
                mine,
                ratio
            );
        }
    }
    let _ = writeln!(
        s,
        "\n## Run time of this report\n\nThe timed small sections ran alone first (wall time); then every replay and toss the other sections ask for ran once, {} at a time, the longest first (per section: its runs' CPU time summed, a run two sections share counted in the first).\n\n| section | runs | seconds |\n|---|---|---|",
        r.threads
    );
    for x in &r.sections {
        let runs = if x.runs > 0 { x.runs.to_string() } else { "–".into() };
        let _ = writeln!(s, "| {} | {runs} | {:.1} |", x.name, x.seconds);
    }
    let longest: Vec<String> = r.runs.iter().take(6).map(|(what, _, t)| format!("{what} ({t:.1} s)")).collect();
    if !longest.is_empty() {
        let _ = writeln!(s, "\nThe longest runs (CPU): {}.", longest.join(", "));
    }
    s
}

/// The flight table: per recording, the tosses' apex time against free
/// fall, spread growth and landing offset, and particles per second per step.
fn flight_table(s: &mut String, rows: &[FlightFigures]) {
    let Some(first) = rows.first() else { return };
    let steps: Vec<String> = first.particles_per_s.iter().map(|(dt, _)| format!("1/{:.0} s", 1.0 / dt)).collect();
    let _ = writeln!(
        s,
        "\n## Tosses (21², 1/240 s): apex time, spread, landing; particles per simulated second per step\n"
    );
    let _ = writeln!(
        s,
        "| recording | tosses | time within 1 cm of the apex: model / free fall (s) | spread growth, launch → apex: median / least | landing offset (cm): median / largest | particles/s at {} |",
        steps.join(", ")
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    let pair =
        |p: Option<(f64, f64)>, k: f64| p.map_or("–".to_string(), |(a, b)| format!("{:.2} / {:.2}", a * k, b * k));
    for f in rows {
        let apex = f
            .ballistic
            .as_ref()
            .map_or("–".to_string(), |b| format!("{:.3} / {:.3}", b.model_near_apex_s, b.parabola_near_apex_s));
        let per_s: Vec<String> = f.particles_per_s.iter().map(|(_, q)| format!("{q:.1}")).collect();
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} |",
            f.recording,
            f.tosses,
            apex,
            pair(f.spread_growth, 1.0),
            pair(f.landing_offset_m, 100.0),
            per_s.join(", ")
        );
    }
}

/// The chef's toss in the wok per grid and step, and what spills against the step.
fn wok_tables(s: &mut String, r: &Report) {
    let _ = writeln!(s, "\n## The chef's toss in a wok (Ko & Hu's wok, 2.7 Hz, 3 cm slide, 11.5° rock 1 rad behind)\n");
    let _ = writeln!(
        s,
        "| grid | step | rise of the CoM per cycle (cm, median) | time ≥ 2 cm up (s, median) | in the air (mean share) | spread growth (median) | landing offset (cm) | spilled in 7 s |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    let opt = |v: Option<f64>, k: f64| v.map_or("–".to_string(), |x| format!("{:.2}", x * k));
    for f in &r.wok {
        let _ = writeln!(
            s,
            "| {}² | 1/{:.0} s | {:.1} | {:.3} | {:.0} % | {} | {} | {:.2} % |",
            f.n,
            1.0 / f.dt,
            f.rise_median * 100.0,
            f.up_median,
            f.airborne * 100.0,
            opt(f.spread_growth, 1.0),
            opt(f.landing_offset, 100.0),
            f.spilled * 100.0
        );
    }
    if !r.mixing.is_empty() {
        let _ = writeln!(
            s,
            "\n## Mixing: a tracer on the hand's half, its variance's decay per toss (41², 1/240 s; lower mixes more)\n"
        );
        let _ = writeln!(s, "| tosses a second | lag 0.5 rad | lag 1.0 rad | lag 1.5 rad |\n|---|---|---|---|");
        for row in r.mixing.chunks(3) {
            let cells: Vec<String> = row.iter().map(|m| format!("×{:.3}", m.per_toss)).collect();
            let _ = writeln!(s, "| {:.1} Hz | {} |", row[0].hz, cells.join(" | "));
        }
    }
    let Some(first) = r.spill.first() else { return };
    let steps: Vec<String> = first.spilled.iter().map(|(hz, _)| format!("1/{hz:.0} s")).collect();
    let _ = writeln!(s, "\n## What spills against the step\n");
    let _ = writeln!(
        s,
        "Median over the seeds (least–most in brackets). Converged: the share at 1/240 s within max(1 point, 5 %) of the finest step's.\n\n| motion | grid | {} | converged |",
        steps.join(" | ")
    );
    let _ = writeln!(s, "|---|---|{}---|", "---|".repeat(steps.len()));
    for m in &r.spill {
        let shares: Vec<String> = (m.spilled.iter().zip(&m.range))
            .map(|((_, v), (lo, hi))| match lo < hi {
                true => format!("{:.1} % ({:.1}–{:.1})", v * 100.0, lo * 100.0, hi * 100.0),
                false => format!("{:.1} %", v * 100.0),
            })
            .collect();
        let ok = m.converged().map_or("–", |c| if c { "yes" } else { "no" });
        let _ = writeln!(s, "| {} | {}² | {} | {ok} |", m.motion, m.n, shares.join(" | "));
    }
}
