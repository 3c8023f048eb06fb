//! The report's plots: error against run time per recording, the step's
//! cost against the cells, the tilt error over time. Ticks at decades (or
//! 1-2-5) written as people write numbers; legends beside the data.

use std::path::Path;

use anyhow::Result;
use plotters::coord::Shift;
use plotters::coord::combinators::{BindKeyPoints, WithKeyPoints};
use plotters::prelude::*;

use crate::experiments::{GridRun, Report, StepCost, THESIS_FPS};
use crate::stats::log_slope;

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;
type LogAxis = WithKeyPoints<LogCoord<f64>>;
type LogChart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<LogAxis, LogAxis>>;
const FONT: &str = "sans-serif";

/// The i-th of six distinct colours.
pub fn series_color(i: usize) -> RGBColor {
    [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
    ][i % 6]
}

/// A plotting error as an `anyhow` error.
pub fn plot_err<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow::anyhow!("plot: {e}")
}

/// The decades within `lo..hi`; with 2 and 5 between when fewer than two.
fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let decades = |steps: &[f64]| -> Vec<f64> {
        (lo.log10().floor() as i32..=hi.log10().ceil() as i32)
            .flat_map(|e| steps.iter().map(move |s| s * 10f64.powi(e)))
            .filter(|v| (lo..=hi).contains(v))
            .collect()
    };
    let one = decades(&[1.0]);
    if one.len() >= 2 { one } else { decades(&[1.0, 2.0, 5.0]) }
}

/// A number as people write it: 0.001, 0.5, 20, 3000, 40k, 4M.
fn tidy(v: f64) -> String {
    let trim = |s: String| if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s };
    match v.abs() {
        a if a >= 1e6 => format!("{}M", trim(format!("{:.1}", v / 1e6))),
        a if a >= 1e4 => format!("{}k", trim(format!("{:.1}", v / 1e3))),
        a if a >= 1.0 || a == 0.0 => trim(format!("{v:.1}")),
        a => trim(format!("{v:.*}", (-a.log10()).ceil() as usize + 1)),
    }
}

/// A time in µs as people write it: 20 µs, 1 ms, 100 ms.
fn micros(v: f64) -> String {
    if v >= 1000.0 { format!("{} ms", tidy(v / 1000.0)) } else { format!("{} µs", tidy(v)) }
}

/// The smallest and largest positive of `values`, widened by `pad` either side.
fn span(values: impl Iterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| *v > 0.0 && v.is_finite())
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if hi > 0.0 { (lo / pad, hi * pad) } else { (1e-3, 1.0) }
}

/// A log axis over `lo..hi` with [`ticks`].
fn log_axis((lo, hi): (f64, f64)) -> LogAxis {
    (lo..hi).log_scale().with_key_points(ticks(lo, hi))
}

/// Text at a pixel of `area`.
fn text(area: &Area, s: &str, at: (i32, i32), size: u32) -> Result<()> {
    area.draw(&Text::new(s.to_string(), at, (FONT, size))).map_err(plot_err)
}

/// A short line swatch of `c` at a pixel of `area`.
fn swatch(area: &Area, at: (i32, i32), c: ShapeStyle) -> Result<()> {
    swatch_len(area, at, 22, c)
}

/// The `k`-th marker (filled circle, triangle, square, cross) at each of `points`.
fn markers(chart: &mut LogChart, k: usize, points: &[(f64, f64)], c: RGBColor) -> Result<()> {
    let (fill, at) = (c.filled(), points.iter().map(|&p| EmptyElement::at(p)));
    match k % 4 {
        0 => chart.draw_series(at.map(|e| e + Circle::new((0, 0), 4, fill))),
        1 => chart.draw_series(at.map(|e| e + TriangleMarker::new((0, 0), 6, fill))),
        2 => chart.draw_series(at.map(|e| e + Rectangle::new([(-4, -4), (4, 4)], fill))),
        _ => chart.draw_series(at.map(|e| e + Cross::new((0, 0), 5, c.stroke_width(2)))),
    }
    .map(|_| ())
    .map_err(plot_err)
}

/// The `k`-th marker at a pixel of `area` (a legend's).
fn legend_marker(area: &Area, k: usize, at: (i32, i32), c: RGBColor) -> Result<()> {
    let (fill, e) = (c.filled(), EmptyElement::at(at));
    match k % 4 {
        0 => area.draw(&(e + Circle::new((0, 0), 4, fill))),
        1 => area.draw(&(e + TriangleMarker::new((0, 0), 6, fill))),
        2 => area.draw(&(e + Rectangle::new([(-4, -4), (4, 4)], fill))),
        _ => area.draw(&(e + Cross::new((0, 0), 5, c.stroke_width(2)))),
    }
    .map_err(plot_err)
}

/// A dashed line swatch of `c` at a pixel of `area`.
fn dashes(area: &Area, at: (i32, i32), c: RGBColor) -> Result<()> {
    (0..3).try_for_each(|k| swatch_len(area, (at.0 + 9 * k, at.1), 5, c.stroke_width(2)))
}

fn swatch_len(area: &Area, at: (i32, i32), len: i32, c: ShapeStyle) -> Result<()> {
    area.draw(&PathElement::new(vec![at, (at.0 + len, at.1)], c)).map_err(plot_err)
}

/// The distinct names, sorted.
fn unique(items: impl Iterator<Item = String>) -> Vec<String> {
    let mut v: Vec<String> = items.collect();
    v.sort();
    v.dedup();
    v
}

/// Writes the three plots as SVG beside their names in `dir`.
pub fn draw_all(report: &Report, dir: &Path) -> Result<Vec<std::path::PathBuf>> {
    let mut out = Vec::new();
    for (name, draw) in [
        ("work_precision", work_precision as fn(&Report, &Path) -> Result<()>),
        ("cost_per_cells", cost_per_cells),
        ("tilt_error", tilt_error),
    ] {
        let svg = dir.join(format!("{name}.svg"));
        draw(report, &svg)?;
        out.push(svg);
    }
    Ok(out)
}

/// The steps of the work-precision runs, coarsest first.
fn steps_hz(runs: &[&GridRun]) -> Vec<f64> {
    let mut hz: Vec<f64> = runs.iter().map(|g| (1.0 / g.dt_s).round()).collect();
    hz.sort_by(f64::total_cmp);
    hz.dedup();
    hz
}

/// The grids (cells per side) of `runs`, coarsest first.
fn grids(runs: &[&GridRun]) -> Vec<usize> {
    let mut g: Vec<usize> = runs.iter().map(|r| r.heightfield_cells.isqrt()).collect();
    g.sort_unstable();
    g.dedup();
    g
}

/// The thesis's whole frame at a grid of table 4.1, in CPU s per simulated s
/// (one frame per `frame_time` of simulated time).
fn thesis_cost(fps: f64) -> f64 {
    1.0 / fps / crate::sim::params::Params::default().frame_time
}

/// The work-precision diagram: a panel per recording, the error against
/// the reference over CPU seconds per simulated second, a line per grid, a
/// marker per step, real time and the thesis's frames marked.
fn work_precision(r: &Report, path: &Path) -> Result<()> {
    let root = SVGBackend::new(path, (1100, 940)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let runs: Vec<&GridRun> = r.grid_runs.iter().filter(|g| !g.reference).collect();
    let reference = r.grid_runs.iter().find(|g| g.reference);
    let (Some(reference), false) = (reference, runs.is_empty()) else { return root.present().map_err(plot_err) };
    let n = reference.heightfield_cells.isqrt();
    let title = format!(
        "Error against run time: the rice's centre of mass against the {n}²/{}³ run at 1/{:.0} s, per recording",
        n + 2,
        1.0 / reference.dt_s
    );
    let (top, rest) = root.split_vertically(40);
    text(&top, &title, (20, 12), 20)?;
    let (panels, legend) = rest.split_vertically(720);
    let thesis: Vec<f64> = THESIS_FPS.iter().map(|(_, f)| thesis_cost(*f)).collect();
    let x = span(runs.iter().map(|g| g.cpu_s_per_sim_s).chain(thesis.iter().copied()).chain([1.0]), 1.4);
    let y = span(runs.iter().map(|g| g.com_rmse_m * 100.0), 1.6);
    let names = unique(runs.iter().map(|g| g.recording.clone()));
    let cols = if names.len() > 1 { 2 } else { 1 };
    let areas = panels.split_evenly((names.len().div_ceil(cols), cols));
    let mut grids = grids(&runs);
    grids.extend(THESIS_FPS.iter().map(|g| g.0));
    grids.sort_unstable();
    grids.dedup();
    let steps = steps_hz(&runs);
    for (area, name) in areas.iter().zip(&names) {
        let own: Vec<&GridRun> = runs.iter().copied().filter(|g| &g.recording == name).collect();
        panel(area, name, &own, (x, y), (&grids, &steps), &thesis)?;
    }
    let costs: Vec<String> = r
        .grid_runs
        .iter()
        .filter(|g| g.reference)
        .map(|g| format!("{} {}", g.recording, tidy(g.cpu_s_per_sim_s)))
        .collect();
    work_precision_legend(&legend, &grids, &steps, reference, &costs.join(", "))?;
    root.present().map_err(plot_err)
}

/// One recording's panel of the work-precision diagram.
fn panel(
    area: &Area,
    name: &str,
    runs: &[&GridRun],
    (x, y): ((f64, f64), (f64, f64)),
    (grids, steps): (&[usize], &[f64]),
    thesis: &[f64],
) -> Result<()> {
    let mut chart = ChartBuilder::on(area)
        .caption(name, (FONT, 18))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(58)
        .build_cartesian_2d(log_axis(x), log_axis(y))
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_desc("CPU seconds per simulated second")
        .y_desc("CoM RMSE (cm)")
        .x_label_formatter(&|v| tidy(*v))
        .y_label_formatter(&|v| tidy(*v))
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 14))
        .draw()
        .map_err(plot_err)?;
    chart.draw_series(LineSeries::new([(1.0, y.0), (1.0, y.1)], BLACK.stroke_width(2))).map_err(plot_err)?;
    for (i, cost) in thesis.iter().enumerate() {
        let c = series_color(grids.iter().position(|&g| g == THESIS_FPS[i].0).unwrap_or(0));
        chart
            .draw_series(DashedLineSeries::new([(*cost, y.0), (*cost, y.1)], 6, 4, c.stroke_width(2)))
            .map_err(plot_err)?;
    }
    for (i, &g) in grids.iter().enumerate() {
        let c = series_color(i);
        let mut line: Vec<(f64, f64, usize)> = runs
            .iter()
            .filter(|r| r.heightfield_cells == g * g && r.com_rmse_m > 0.0)
            .map(|r| {
                let k = steps.iter().position(|&h| h == (1.0 / r.dt_s).round()).unwrap_or(0);
                (r.cpu_s_per_sim_s, r.com_rmse_m * 100.0, k)
            })
            .collect();
        line.sort_by_key(|p| p.2);
        chart.draw_series(LineSeries::new(line.iter().map(|p| (p.0, p.1)), c.stroke_width(2))).map_err(plot_err)?;
        for k in 0..steps.len() {
            let at: Vec<(f64, f64)> = line.iter().filter(|p| p.2 == k).map(|p| (p.0, p.1)).collect();
            markers(&mut chart, k, &at, c)?;
        }
    }
    Ok(())
}

/// The diagram's legend, below the panels; `costs`: the reference's per recording.
fn work_precision_legend(area: &Area, grids: &[usize], steps: &[f64], reference: &GridRun, costs: &str) -> Result<()> {
    let rows = [16, 44, 72, 96, 126];
    text(area, "grid (line):", (20, rows[0] - 8), 15)?;
    for (i, g) in grids.iter().enumerate() {
        let x = 150 + 90 * i as i32;
        swatch(area, (x, rows[0]), series_color(i).stroke_width(3))?;
        text(area, &format!("{g}²"), (x + 28, rows[0] - 8), 15)?;
    }
    text(area, "step (marker):", (20, rows[1] - 8), 15)?;
    for (k, hz) in steps.iter().enumerate() {
        let x = 161 + 110 * k as i32;
        legend_marker(area, k, (x, rows[1]), BLACK)?;
        text(area, &format!("1/{hz:.0} s"), (x + 12, rows[1] - 8), 15)?;
    }
    swatch(area, (20, rows[2]), BLACK.stroke_width(2))?;
    text(area, "real time: 1 CPU s per simulated s", (50, rows[2] - 8), 15)?;
    dashes(area, (330, rows[2]), series_color(0))?;
    let fps: Vec<String> = THESIS_FPS.iter().map(|(g, f)| format!("{f:.0} FPS at {g}²")).collect();
    let thesis = "the thesis's whole frame, in its grid's colour, one per 1/300 s of simulated time";
    text(area, thesis, (362, rows[2] - 8), 15)?;
    text(
        area,
        &format!("(table 4.1, with rendering, on a 2.5 GHz Core 2 E5200: {})", fps.join(", ")),
        (362, rows[3] - 8),
        14,
    )?;
    let n = reference.heightfield_cells.isqrt();
    let note = format!(
        "reference: {n}²/{}³ cells at 1/{:.0} s, granular model (CPU s per simulated s: {costs}); steps finer than its own carry its step error",
        n + 2,
        1.0 / reference.dt_s,
    );
    text(area, &note, (20, rows[4] - 8), 14)
}

/// One recording's cost at one grid.
struct CostPoint {
    recording: String,
    n: usize,
    cost: StepCost,
}

/// Every recording's step cost at each grid at the default step: the grid
/// runs at 1/240 s and the grid table's granular points, once each.
fn cost_points(r: &Report) -> Vec<CostPoint> {
    let dt = crate::sim::Scene::default().dt;
    let mut out: Vec<CostPoint> = r
        .grid_runs
        .iter()
        .filter(|g| (g.dt_s - dt).abs() < 1e-12)
        .map(|g| CostPoint { recording: g.recording.clone(), n: g.heightfield_cells.isqrt(), cost: g.cost })
        .collect();
    for p in r.grid_convergence.points.iter().filter(|p| p.model == crate::sim::params::Model::Granular) {
        if !out.iter().any(|o| o.recording == p.recording && o.n == p.n) {
            out.push(CostPoint { recording: p.recording.clone(), n: p.n, cost: p.cost });
        }
    }
    out.sort_by(|a, b| a.recording.cmp(&b.recording).then(a.n.cmp(&b.n)));
    out
}

/// The step's cost against the field's cells, log–log: per recording the
/// median step with rice in the air, and the median with all of it in the
/// pan; each series' fitted slope in the legend.
fn cost_per_cells(r: &Report, path: &Path) -> Result<()> {
    let root = SVGBackend::new(path, (1000, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let points = cost_points(r);
    if points.is_empty() {
        return root.present().map_err(plot_err);
    }
    let cells = |n: usize| ((n + 2) as f64).powi(3);
    let (plot, legend) = root.split_horizontally(680);
    let budget = crate::sim::Scene::default().dt * 1e6;
    let x = span(points.iter().map(|p| cells(p.n)), 1.3);
    let mut grids: Vec<usize> = points.iter().map(|p| p.n).collect();
    grids.sort_unstable();
    grids.dedup();
    let mut pan: Vec<(f64, f64)> = Vec::new();
    for &n in &grids {
        let v: Vec<f64> =
            points.iter().filter(|p| p.n == n && p.cost.pan_median_us > 0.0).map(|p| p.cost.pan_median_us).collect();
        if !v.is_empty() {
            pan.push((cells(n), crate::stats::median(&v)));
        }
    }
    let air = points.iter().map(|p| p.cost.air_median_us);
    let y = span(air.chain(pan.iter().map(|p| p.1)).chain([budget]), 1.6);
    // the grid table's grids labelled (table 4.1's lie too close together to)
    let table: Vec<usize> = r.grid_convergence.points.iter().map(|p| p.n).collect();
    let labelled: Vec<f64> =
        grids.iter().filter(|n| table.is_empty() || table.contains(n)).map(|&n| cells(n)).collect();
    let mut chart = ChartBuilder::on(&plot)
        .caption(format!("A step's cost against the cells (dt = 1/{:.0} s, this machine)", 1e6 / budget), (FONT, 18))
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(70)
        .build_cartesian_2d((x.0..x.1).log_scale().with_key_points(labelled), log_axis(y))
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_desc("grid: heightfield n², field (n+2)³ cells (axis: field cells)")
        .y_desc("median step")
        .x_label_formatter(&|v| format!("{}²", (v.cbrt().round() as usize).saturating_sub(2)))
        .y_label_formatter(&|v| micros(*v))
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 14))
        .draw()
        .map_err(plot_err)?;
    chart.draw_series(DashedLineSeries::new([(x.0, budget), (x.1, budget)], 8, 5, BLACK.into())).map_err(plot_err)?;
    let mut entries = Vec::new();
    let names = unique(points.iter().map(|p| p.recording.clone()));
    for (i, name) in names.iter().enumerate() {
        let line: Vec<(f64, f64)> = points
            .iter()
            .filter(|p| &p.recording == name && p.cost.air_median_us > 0.0)
            .map(|p| (cells(p.n), p.cost.air_median_us))
            .collect();
        if line.is_empty() {
            entries.push((format!("{name}: no rice in the air"), None));
            continue;
        }
        let c = series_color(i);
        draw_log_series(&mut chart, &line, c, i)?;
        entries.push((format!("{name}: slope {}", slope_text(&line)), Some((c, i))));
    }
    draw_log_series(&mut chart, &pan, BLACK, 0)?;
    entries.push((format!("all in the pan: slope {}", slope_text(&pan)), Some((BLACK, 0))));
    text(&legend, "median step with rice in the air,", (10, 40), 15)?;
    text(&legend, "per recording (slope of log cost", (10, 60), 15)?;
    text(&legend, "over log field cells):", (10, 80), 15)?;
    for (k, (label, style)) in entries.iter().enumerate() {
        let yk = 115 + 28 * k as i32;
        if let Some((c, m)) = style {
            swatch(&legend, (10, yk), c.stroke_width(2))?;
            legend_marker(&legend, *m, (21, yk), *c)?;
        }
        text(&legend, label, (40, yk - 8), 15)?;
    }
    let yk = 115 + 28 * entries.len() as i32 + 10;
    dashes(&legend, (10, yk), BLACK)?;
    text(&legend, &format!("real time: {} a step", micros(budget)), (40, yk - 8), 15)?;
    text(&legend, "black: the recordings' median", (10, yk + 30), 13)?;
    text(&legend, "with all the rice in the pan", (10, yk + 48), 13)?;
    root.present().map_err(plot_err)
}

/// The fitted slope of `line` (log–log), or "–".
fn slope_text(line: &[(f64, f64)]) -> String {
    log_slope(line).map_or("–".into(), |s| format!("{s:.2}"))
}

/// A line through `line` with the `m`-th marker at each point.
fn draw_log_series(chart: &mut LogChart, line: &[(f64, f64)], c: RGBColor, m: usize) -> Result<()> {
    chart.draw_series(LineSeries::new(line.iter().copied(), c.stroke_width(2))).map_err(plot_err)?;
    markers(chart, m, line, c)
}

/// The tilt error over time on the session the default filter scores worst,
/// every filter the report ran on it; the legend to the right.
fn tilt_error(r: &Report, path: &Path) -> Result<()> {
    let root = SVGBackend::new(path, (1000, 480)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let default = crate::fusion::Filter::default().name();
    let worst = r
        .script_fusion_runs
        .iter()
        .filter(|s| s.filter == default)
        .max_by(|a, b| a.rmse_deg.total_cmp(&b.rmse_deg))
        .map(|s| s.script.clone());
    let Some(worst) = worst else { return root.present().map_err(plot_err) };
    let runs: Vec<_> = r.script_fusion_runs.iter().filter(|s| s.script == worst && !s.errors.is_empty()).collect();
    let t_end = runs.iter().flat_map(|s| s.errors.iter().map(|e| e.0)).fold(0.0, f64::max).max(1.0);
    // the scale follows the filters that stay near the truth; the others run off its top
    const CLIP: f64 = 30.0;
    let largest = runs.iter().flat_map(|s| s.errors.iter().map(|e| e.1)).fold(1.0, f64::max);
    let top = largest.min(CLIP) * 1.05;
    let clipped = if largest > CLIP { format!(", clipped at {CLIP:.0}°") } else { String::new() };
    let (plot, legend) = root.split_horizontally(740);
    let mut chart = ChartBuilder::on(&plot)
        .caption(format!("Tilt error over time, session {worst} (each 0.1 s: its largest{clipped})"), (FONT, 17))
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(56)
        .build_cartesian_2d(0.0..t_end, 0.0..top)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc("tilt error (°)")
        .x_label_formatter(&|x| format!("{x:.0}"))
        .y_label_formatter(&|y| if top < 5.0 { format!("{y:.1}") } else { format!("{y:.0}") })
        .draw()
        .map_err(plot_err)?;
    text(&legend, "filter (RMSE over the session)", (10, 40), 15)?;
    for (i, s) in runs.iter().enumerate() {
        let c = series_color(i);
        let line: Vec<(f64, f64)> = s.errors.iter().map(|&(t, e)| (t, e.min(top))).collect();
        chart.draw_series(LineSeries::new(line, c.stroke_width(2))).map_err(plot_err)?;
        let yk = 75 + 28 * i as i32;
        swatch(&legend, (10, yk), c.stroke_width(3))?;
        text(&legend, &format!("{} ({:.2}°)", s.filter, s.rmse_deg), (40, yk - 8), 15)?;
    }
    root.present().map_err(plot_err)
}

#[cfg(test)]
mod tests {
    use super::{micros, ticks, tidy};

    #[test]
    fn ticks_are_decades_or_one_two_five_and_read_as_people_write_them() {
        let labels = |lo, hi| ticks(lo, hi).into_iter().map(tidy).collect::<Vec<_>>();
        assert_eq!(labels(0.004, 0.5), ["0.01", "0.1"]);
        assert_eq!(labels(0.0005, 20.0), ["0.001", "0.01", "0.1", "1", "10"]);
        assert_eq!(labels(0.006, 0.03), ["0.01", "0.02"]);
        assert_eq!(labels(3000.0, 900000.0), ["10k", "100k"]);
        assert_eq!([tidy(80000.0), tidy(1e6), tidy(2.0), tidy(0.005)], ["80k", "1M", "2", "0.005"]);
        assert_eq!([micros(20.0), micros(4166.7), micros(100000.0)], ["20 µs", "4.2 ms", "100 ms"]);
    }
}
