use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use chahan::cli::{Cli, Command};
use chahan::replay::{self, ReplayOptions, UsageError};
use chahan::{calibrate, devices, remote};
use clap::Parser;
use wiimote::emulator::{EmulatorConfig, Pacing};

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("chahan: {e:#}");
            ExitCode::from(if e.downcast_ref::<UsageError>().is_some() { 2 } else { 1 })
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        None => {
            // The demo: the built-in toss recording, in the viewer where there is a display.
            #[cfg(feature = "viewer")]
            {
                let view =
                    chahan::viewer::live::ViewOptions { interrupt: Some(interrupt_flag()?), ..Default::default() };
                match chahan::viewer::live::replay(replay::demo_prepared()?, 1.0, None, &view) {
                    Ok(summary) => return print_replay(&summary, false),
                    Err(e) if e.downcast_ref::<chahan::viewer::live::NoViewer>().is_some() => {
                        eprintln!("chahan: {e}: replaying headless");
                    }
                    Err(e) => return Err(e),
                }
            }
            println!("{}", replay::replay_demo(&ReplayOptions::default())?);
            println!("(run `chahan --help` for the commands)");
            Ok(())
        }
        Some(Command::Devices) => devices::run(),
        Some(Command::Calibrate { remote: which, out }) => run_calibrate(which.device.as_deref(), which.emulate, out),
        Some(Command::Replay {
            file,
            headless,
            speed,
            scene,
            seed,
            trace,
            trace_every,
            state_at,
            state,
            json,
            view,
        }) => {
            let (screenshot, screenshot_after) = (view.screenshot, view.screenshot_after);
            if let Some(t) = state_at.filter(|t| !(t.is_finite() && *t >= 0.0)) {
                return Err(UsageError(format!("--state-at must be a time of 0 s or more, not {t}")).into());
            }
            let state_at = state_at.zip(state);
            let opts = ReplayOptions { scene, seed, trace, trace_every, state_at };
            if !headless && opts.state_at.is_none() {
                if !(speed.is_finite() && speed > 0.0) {
                    return Err(UsageError(format!("--speed must be a positive number, not {speed}")).into());
                }
                #[cfg(feature = "viewer")]
                {
                    let rec = chahan::recording::read(&file)?;
                    let prepared = replay::Prepared::new(&rec, &file, &opts, true)?;
                    let mut view = view_options(screenshot, screenshot_after);
                    view.interrupt = Some(interrupt_flag()?);
                    match chahan::viewer::live::replay(prepared, speed, opts.trace.clone(), &view) {
                        Ok(summary) => return print_replay(&summary, json),
                        Err(e) if e.downcast_ref::<chahan::viewer::live::NoViewer>().is_some() => {
                            eprintln!("chahan: {e}: replaying headless");
                        }
                        Err(e) => return Err(e),
                    }
                }
                #[cfg(not(feature = "viewer"))]
                {
                    let _ = (screenshot, screenshot_after);
                    eprintln!("chahan: built without the viewer: replaying headless");
                }
            }
            print_replay(&replay::replay(&file, &opts)?, json)
        }
        Some(Command::Play {
            remote: which,
            script,
            record,
            calibration,
            scene,
            headless,
            trace,
            seconds,
            seed,
            json,
            view,
        }) => {
            let (screenshot, screenshot_after) = (view.screenshot, view.screenshot_after);
            let stop = interrupt_flag()?;
            let input = record_options(which, script, seconds, seed);
            let opts = chahan::play::PlayOptions { input, record, scene, trace, calibration, viewer: None };
            let summary = if headless {
                chahan::play::play(&opts, stop)?
            } else {
                play_in_viewer(opts, stop, screenshot, screenshot_after)?
            };
            print_play(&summary, json)
        }
        Some(Command::Record { file, remote: which, script, seconds, seed }) => {
            let stop = interrupt_flag()?;
            let opts = record_options(which, script, seconds, seed);
            let n = chahan::record::record(&file, &opts, &stop)?;
            println!("wrote {} ({n} data reports)", file.display());
            Ok(())
        }
        Some(Command::Report { quick, out, peer }) => {
            let plan = chahan::report::Plan::new(quick);
            let bar = indicatif::ProgressBar::new(plan.units());
            bar.set_style(
                indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} {msg}")
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            let report = chahan::report::run(quick, &mut |msg| {
                if msg.is_empty() {
                    bar.inc(1);
                } else {
                    bar.set_message(msg.to_string());
                }
            })?;
            bar.finish_and_clear();
            let mut report = report;
            if let Some(p) = peer {
                report.peer_runs = chahan::report::read_peer(&p)?;
            }
            chahan::report::output::write(&report, &out)?;
            println!("wrote {}/report.md, report.json and the plots (SVG and PNG)", out.display());
            Ok(())
        }
        #[cfg(feature = "viewer")]
        Some(Command::Render { file, out, fps, at, width, height, layers }) => {
            let layers = chahan::viewer::layers::Layers::from_names(&layers).map_err(UsageError)?;
            let frames = chahan::viewer::render_recording(
                &file,
                &out,
                &chahan::viewer::RenderOptions { fps, at, width: width.max(16), height: height.max(16), layers },
            )?;
            println!("wrote {} frame(s) into {}", frames.len(), out.display());
            Ok(())
        }
        Some(Command::Decode { file }) => {
            let stdout = std::io::stdout();
            let mut out = std::io::BufWriter::new(stdout.lock());
            match replay::decode(&file, &mut out).and_then(|()| out.flush().map_err(anyhow::Error::from)) {
                // the reader (`| head`) stopped reading: not an error
                Err(e)
                    if e.downcast_ref::<std::io::Error>()
                        .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe) =>
                {
                    Ok(())
                }
                other => other,
            }
        }
    }
}

#[cfg(feature = "viewer")]
fn view_options(screenshot: Option<PathBuf>, after_s: f64) -> chahan::viewer::live::ViewOptions {
    chahan::viewer::live::ViewOptions {
        screenshot: screenshot.map(|path| chahan::viewer::window::Screenshot { path, after_s }),
        interrupt: None,
    }
}

#[cfg(feature = "viewer")]
fn play_in_viewer(
    opts: chahan::play::PlayOptions,
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    screenshot: Option<PathBuf>,
    after_s: f64,
) -> Result<chahan::play::PlaySummary> {
    chahan::viewer::live::play(opts, stop, &view_options(screenshot, after_s))
}

#[cfg(not(feature = "viewer"))]
fn play_in_viewer(
    opts: chahan::play::PlayOptions,
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    _: Option<PathBuf>,
    _: f64,
) -> Result<chahan::play::PlaySummary> {
    eprintln!("chahan: built without the viewer: playing headless");
    chahan::play::play(&opts, stop)
}

fn print_replay(summary: &replay::ReplaySummary, json: bool) -> Result<()> {
    if json {
        println!("{}", serde_json::to_string(summary)?);
    } else {
        println!("{summary}");
    }
    Ok(())
}

fn print_play(summary: &chahan::play::PlaySummary, json: bool) -> Result<()> {
    if json {
        println!("{}", serde_json::to_string(summary)?);
    } else {
        println!(
            "played {:.2} s ({} steps), latency median {:.2} ms (p99 {:.2} ms); end: inner {:.1} cm³, spilled {:.1} cm³",
            summary.run.duration_s,
            summary.run.steps,
            summary.latency_median_ms,
            summary.latency_p99_ms,
            summary.run.end.inner * 1e6,
            summary.run.end.spilled * 1e6
        );
    }
    match &summary.lost {
        Some(why) => Err(anyhow::anyhow!(
            "{why}{}",
            summary.recording.as_ref().map(|r| format!("; the recording so far is in {r}")).unwrap_or_default()
        )),
        None => Ok(()),
    }
}

fn record_options(
    which: chahan::cli::RemoteArgs,
    script: Option<String>,
    seconds: Option<f64>,
    seed: u64,
) -> chahan::record::RecordOptions {
    chahan::record::RecordOptions { device: which.device, emulate: which.emulate, script, seconds, seed, hand: None }
}

/// A flag that Ctrl-C sets (the loops then end cleanly, files flushed).
fn interrupt_flag() -> Result<std::sync::Arc<std::sync::atomic::AtomicBool>> {
    // (one handler per process: every command that needs it asks once; a
    // second Ctrl-C, where nothing listened to the first, ends the process)
    let flag = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let f = flag.clone();
    ctrlc::set_handler(move || {
        if f.swap(true, std::sync::atomic::Ordering::Relaxed) {
            std::process::exit(130);
        }
    })
    .context("cannot install the Ctrl-C handler")?;
    Ok(flag)
}

fn run_calibrate(device: Option<&str>, emulate: bool, out: Option<PathBuf>) -> Result<()> {
    let mut open = if emulate {
        remote::open_emulator(
            EmulatorConfig::default(),
            calibrate::emulated_user(0.0),
            Pacing::Virtual,
            wiimote::Config::default(),
        )?
    } else {
        remote::open_device(device, wiimote::Config::default())?
    };
    let path = out.unwrap_or_else(|| PathBuf::from("calibration").join(format!("{}.json", open.label)));
    chahan::record::check_writable(&path)?;
    let cal = calibrate::run(&mut open.remote, &open.label, &calibrate::Settings::default(), &mut |m| println!("{m}"))?;
    let text = serde_json::to_string_pretty(&cal)?;
    std::fs::write(&path, text + "\n").with_context(|| format!("cannot write {}", path.display()))?;
    println!("wrote {}", path.display());
    Ok(())
}
