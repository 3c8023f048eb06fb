//! `chahan report`: how accurate each setting is and what it costs, in one
//! run on this machine, beside the thesis's published figures. The
//! experiments are the library's ([`crate::experiments`]); this command
//! runs them with a progress bar and writes `report.md`, `report.json` and
//! the plots.

pub mod output;
pub mod plots;

use std::path::Path;

use anyhow::Result;

use crate::experiments::{Plan, read_peer, run};

/// `chahan report`: runs the plan with a progress bar, adds the peer's
/// figures if given, and writes the report into `out`; `threads` runs at
/// a time (default: the logical cores).
pub fn command(quick: bool, out: &Path, peer: Option<&Path>, threads: Option<usize>) -> Result<()> {
    let plan = Plan::new(quick);
    let threads = threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, usize::from));
    let bar = indicatif::ProgressBar::new(crate::experiments::report::units(&plan));
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let mut report = run(quick, threads, &|msg| {
        if msg.is_empty() {
            bar.inc(1);
        } else {
            bar.set_message(msg.to_string());
        }
    })?;
    bar.finish_and_clear();
    if let Some(p) = peer {
        report.peer_runs = read_peer(p)?;
    }
    output::write(&report, out)?;
    super::say(format_args!("wrote {}/report.md, report.json and the plots (SVG and PNG)", out.display()))
}
