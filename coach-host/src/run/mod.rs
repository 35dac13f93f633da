//! `coach run`: the team at a competition or against the league's simulator. FIRASim vision and
//! VSSReferee calls in, wheel commands out (FIRASim packets or the serial radio), in real time,
//! with the team's policy running in coach-core's coach loop.
//!
//! | module | what it is |
//! |---|---|
//! | [`config`] | flags over a TOML file over defaults |
//! | [`runner`] | the loop: sockets, safety, referee, placements, the recorder's hook |
//! | [`status`] | the live status line |
//! | [`radio_output`] | the serial radio as a command output |
//! | [`record`] | `--record FILE`: the loop's frames, calls and commands as a recording |
//! | [`view`] | `--view [--port P]`: the running match streamed to the browser viewer |
//! | [`bench`](mod@bench) | `coach bench run`: vision datagram in → command datagram out, over loopback |
//!
//! Ctrl-C and SIGTERM end the loop cleanly: the robots get a stop command before the process
//! exits.

pub mod bench;
pub mod config;
pub mod frame_sink;
pub mod match_clock;
pub mod radio_output;
pub mod record;
pub mod runner;
pub mod status;
pub mod view;

use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{Context, Result};
use tracing::warn;

pub use config::{RunArgs, UsageError};

use crate::net::command::{CommandOutput, FiraSimOutput};
use config::OutputSpec;
use runner::Runner;

/// How long a stopped run keeps its viewer up for pages to receive the end of the stream.
const VIEW_GRACE: std::time::Duration = std::time::Duration::from_millis(300);

/// A flag set by Ctrl-C or SIGTERM (installed once a process; later calls share it).
pub fn stop_flag() -> Arc<AtomicBool> {
    static FLAG: std::sync::OnceLock<Arc<AtomicBool>> = std::sync::OnceLock::new();
    FLAG.get_or_init(|| {
        let flag = Arc::new(AtomicBool::new(false));
        let setter = Arc::clone(&flag);
        if let Err(e) = ctrlc::set_handler(move || setter.store(true, Ordering::Relaxed)) {
            warn!(error = %e, "no Ctrl-C handler: stop with --duration");
        }
        flag
    })
    .clone()
}

/// Starts logging to standard error (`RUST_LOG` filters; info by default), once.
pub fn init_logging() {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    let ansi = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let _ = tracing_subscriber::fmt().with_env_filter(filter).with_writer(std::io::stderr).with_ansi(ansi).try_init();
}

/// The command output a plan names.
pub fn open_output(spec: &OutputSpec, team: coach_core::world::TeamColor) -> Result<Box<dyn CommandOutput>> {
    open_logged_output(spec, team, false).map(|(out, _)| out)
}

/// The command output a plan names and, for the serial radio when `log` is set, the log of the
/// frames it hands the link (for the recorder).
pub fn open_logged_output(
    spec: &OutputSpec,
    team: coach_core::world::TeamColor,
    log: bool,
) -> Result<(Box<dyn CommandOutput>, Option<radio_output::SentLog>)> {
    match spec {
        OutputSpec::FiraSim(addr) => {
            let out = FiraSimOutput::new(SocketAddr::V4(*addr), team)
                .with_context(|| format!("opening the command socket for {addr}"))?;
            Ok((Box::new(out), None))
        }
        OutputSpec::Serial(address) => {
            let mut out = radio_output::RadioOutput::open(address)
                .map_err(|e| anyhow::Error::new(UsageError(format!("cannot open the radio {address}: {e}"))))?;
            let sent = log.then(|| out.log());
            Ok((Box::new(out), sent))
        }
    }
}

/// `coach run`.
pub fn command(args: &RunArgs) -> Result<()> {
    let plan = config::resolve(args)?;
    init_logging();
    let (output, sent) = open_logged_output(&plan.output, plan.settings.team, plan.record.is_some())?;
    let mut coach = plan.policy.build();
    coach.set_vision_lead_us(plan.vision_lead_us);
    tracing::info!(team = ?plan.settings.team, side = ?plan.settings.first_half_side, policy = %plan.policy,
        vision = %plan.settings.vision, referee = ?plan.settings.referee, vision_lead_us = plan.vision_lead_us,
        "coach run starting");
    let (team, first_half_side, half_secs) =
        (plan.settings.team, plan.settings.first_half_side, plan.settings.half_secs);
    let mut runner = Runner::bind(plan.settings, coach, output)?;
    let recording = match &plan.record {
        Some(path) => {
            let mut recorder = record::RunRecorder::create(path, team, &plan.policy, plan.vision_lead_us)
                .map_err(|e| anyhow::Error::new(UsageError(format!("cannot record to {}: {e}", path.display()))))?;
            if let Some(sent) = sent {
                recorder.set_sent_log(sent);
            }
            let status = recorder.status();
            runner.set_recorder(Box::new(recorder));
            Some((path, status))
        }
        None => None,
    };
    let mut viewer = match plan.view {
        Some(port) => {
            let settings = view::ViewSettings {
                port,
                team,
                first_half_side,
                name: plan.policy.to_string(),
                half_secs,
                capacity: view::CHANNEL_CAPACITY,
            };
            let (viewer, sink) = view::RunViewer::start(&settings)
                .map_err(|e| anyhow::Error::new(UsageError(format!("cannot serve the viewer: {e}"))))?;
            runner.add_sink(Box::new(sink));
            eprintln!("coach run: watch the match at {}", viewer.url());
            Some(viewer)
        }
        None => None,
    };
    let stop = stop_flag();
    let stats = runner.run(&stop)?;
    if let Some((path, status)) = recording {
        let status = status.lock().unwrap_or_else(std::sync::PoisonError::into_inner).clone();
        if let Some(e) = status.error {
            anyhow::bail!("recording to {} failed after {} records: {e}", path.display(), status.records);
        }
        eprintln!("recorded {} records ({} bytes) to {}", status.records, status.bytes, path.display());
    }
    eprintln!(
        "coach run: {} frames, {} skipped, {} referee calls, {} placements, {} vision losses, {} changes of side shown by the referee, {} frames with a missing ball or robot stood in for",
        stats.frames,
        stats.skipped.total(),
        stats.referee_calls,
        stats.placements,
        stats.vision_losses,
        stats.side_changes,
        stats.held_frames
    );
    if let Some(viewer) = viewer.as_mut() {
        viewer.finish();
        eprintln!("coach run: the viewer showed {} frames, dropped {}", viewer.frames(), viewer.dropped());
        if stop.load(Ordering::Relaxed) {
            // Pages still sending the last frames get a moment to send them and the end.
            std::thread::sleep(VIEW_GRACE);
        } else {
            eprintln!("coach run: the viewer stays at {} until Ctrl-C", viewer.url());
            while !stop.load(Ordering::Relaxed) {
                std::thread::sleep(std::time::Duration::from_millis(100));
            }
        }
    }
    Ok(())
}
