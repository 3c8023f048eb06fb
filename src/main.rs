//! The `chahan` binary: parses the command line and dispatches to the
//! commands in [`chahan::app`].

use std::io::Write;
use std::process::ExitCode;

use chahan::app;
use chahan::app::cli::{Cli, Command};
use clap::Parser;

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        // the reader of stdout stopped reading (`| head`): nothing to say
        Err(e) if app::closed_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            // (not eprintln!: a closed stderr is no reason to panic either)
            let _ = writeln!(std::io::stderr(), "chahan: {}", app::describe(&e));
            ExitCode::from(app::exit_status(&e))
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        None => app::replay::demo(),
        Some(Command::Devices) => app::devices::run(),
        Some(Command::Calibrate { remote, out }) => app::calibrate::command(&remote, out),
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
            let state_at = app::replay::state_request(state_at, state)?;
            let opts = chahan::replay::ReplayOptions { scene, seed, trace, trace_every, state_at };
            let windowed = !headless && opts.state_at.is_none();
            app::replay::command(&file, &opts, windowed.then_some(speed), view, json)
        }
        Some(Command::Play {
            remote,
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
            let input = app::record::RecordOptions::new(remote, script, seconds, seed);
            let opts = app::play::PlayOptions { input, record, scene, trace, calibration, viewer: None };
            app::play::command(opts, (!headless).then_some(view), json)
        }
        Some(Command::Record { file, remote, script, seconds, seed }) => {
            app::record::command(&file, &app::record::RecordOptions::new(remote, script, seconds, seed))
        }
        Some(Command::Report { quick, out, peer, threads }) => {
            app::report::command(quick, &out, peer.as_deref(), threads.map(usize::from))
        }
        #[cfg(feature = "viewer")]
        Some(Command::Render { file, out, fps, at, width, height, layers, scene }) => {
            let opts = chahan::render::RenderOptions {
                fps: f64::from(fps),
                at,
                width,
                height,
                layers: Default::default(),
                scene,
            };
            app::render::command(&file, &out, opts, &layers)
        }
        Some(Command::Decode { file }) => app::decode::command(&file),
        Some(Command::Doctor { remote, emulate_fault }) => app::doctor::command(&remote, emulate_fault),
    }
}
