//! The match viewer in the browser: `coach view FILE`, `coach view FILE --export match.html` and
//! `coach play --view`.
//!
//! A match becomes a [`Timeline`] (field geometry, then per frame the ball, the six robots with
//! their roles, the formations, score, clock and referee calls); a small server on 127.0.0.1
//! ([`server`]) serves the page embedded in the binary ([`assets`]) and the timeline as JSON, and
//! in live mode ([`live`]) streams each new frame as a server-sent event. [`export`] writes the
//! page and the timeline as one HTML file that plays offline.
//!
//! | module | what it is |
//! |---|---|
//! | [`timeline`] | the model the page is sent, built from a live [`Match`] |
//! | [`recording`] | a match recording (`coach play --record`) as a timeline |
//! | [`server`] | the HTTP server: fixed paths, refusals, the live stream |
//! | [`live`] | a match played at real time into a growing timeline, and its event stream |
//! | [`export`] | the self-contained HTML file |
//! | [`assets`] | the page's HTML, CSS and JavaScript |

pub mod assets;
pub mod export;
pub mod live;
pub mod recording;
pub mod server;
pub mod timeline;

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, Result};

use self::live::LiveTimeline;
use self::server::{Source, ViewServer};
pub use self::timeline::Timeline;
use crate::sim::game::{Match, MatchConfig, MatchResult};
use crate::team::Team;

/// The port the viewer listens on unless told otherwise.
pub const DEFAULT_PORT: u16 = 8091;

/// What can go wrong in the viewer.
#[derive(Debug, thiserror::Error)]
pub enum ViewError {
    /// The server could not listen on its address.
    #[error("cannot listen on {addr}: {reason}")]
    Bind {
        /// The address.
        addr: SocketAddr,
        /// Why not.
        reason: String,
    },
    /// A file could not be read.
    #[error("cannot read {}: {cause}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why not.
        cause: std::io::Error,
    },
    /// A file could not be written.
    #[error("cannot write {}: {cause}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// Why not.
        cause: std::io::Error,
    },
    /// A file is neither a recording nor a timeline.
    #[error("{} is not a match recording or a viewer timeline: {reason}", path.display())]
    NotATimeline {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// A recording could not be read.
    #[error("cannot read the recording {}: {cause}", path.display())]
    Recording {
        /// The file.
        path: PathBuf,
        /// Why not.
        cause: crate::recording::RecordingError,
    },
    /// A timeline did not serialise.
    #[error("the timeline did not serialise: {0}")]
    Json(serde_json::Error),
    /// The embedded page is not what the export expects.
    #[error("the embedded page is broken: {0}")]
    Template(&'static str),
    /// Another I/O failure (starting a thread).
    #[error("{0}")]
    Io(std::io::Error),
}

impl From<serde_json::Error> for ViewError {
    fn from(e: serde_json::Error) -> ViewError {
        ViewError::Json(e)
    }
}

impl From<std::io::Error> for ViewError {
    fn from(e: std::io::Error) -> ViewError {
        ViewError::Io(e)
    }
}

/// `coach view`.
#[derive(Debug, clap::Args)]
pub struct ViewArgs {
    /// A match recording (`coach play --record FILE`) or a viewer timeline (JSON) to play back.
    #[arg(value_parser = existing_file)]
    file: PathBuf,
    /// Port on 127.0.0.1 (0: any free port).
    #[arg(long, default_value_t = DEFAULT_PORT)]
    port: u16,
    /// Write one self-contained HTML file that plays offline, instead of serving.
    #[arg(long, value_name = "HTML")]
    export: Option<PathBuf>,
}

/// `coach play --view`: watch the match in the browser while it is played.
#[derive(Debug, Clone, clap::Args)]
pub struct LiveArgs {
    /// Watch the match in the browser while it is played (one match, at real time; not
    /// recorded).
    #[arg(long, conflicts_with_all = ["matches", "record"])]
    pub view: bool,
    /// Port of the viewer on 127.0.0.1, with --view (0: any free port).
    #[arg(long, requires = "view", default_value_t = DEFAULT_PORT)]
    pub port: u16,
    /// With --view: how many times real time the match is played.
    #[arg(long, requires = "view", default_value_t = 1.0, value_parser = positive_speed)]
    pub view_speed: f64,
}

fn existing_file(s: &str) -> Result<PathBuf, String> {
    let path = PathBuf::from(s);
    match std::fs::metadata(&path) {
        Ok(meta) if meta.is_file() => Ok(path),
        Ok(meta) if meta.is_dir() => Err(format!("{s} is a directory, not a recording")),
        Ok(_) => Err(format!("{s} is not a regular file (a recording is one)")),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Err(format!("no such file: {s}")),
        Err(e) => Err(format!("cannot read {s}: {e}")),
    }
}

fn positive_speed(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|_| format!("'{s}' is not a number"))?;
    if v.is_finite() && (0.01..=1000.0).contains(&v) {
        Ok(v)
    } else {
        Err(format!("the speed must be between 0.01 and 1000 times real time, not {s}"))
    }
}

/// Reads the timeline a file holds: a match recording, or a timeline's JSON.
pub fn load_timeline(path: &Path) -> Result<Timeline, ViewError> {
    let mut magic = [0u8; crate::recording::MAGIC.len()];
    let read = std::fs::File::open(path).and_then(|mut f| std::io::Read::read(&mut f, &mut magic));
    if read.map_err(|cause| ViewError::Read { path: path.to_path_buf(), cause })? == magic.len()
        && magic == crate::recording::MAGIC
    {
        return Timeline::from_recording_file(path);
    }
    let bytes = std::fs::read(path).map_err(|cause| ViewError::Read { path: path.to_path_buf(), cause })?;
    let not = |reason: String| ViewError::NotATimeline { path: path.to_path_buf(), reason };
    let timeline: Timeline = serde_json::from_slice(&bytes).map_err(|e| not(e.to_string()))?;
    if timeline.version != timeline::TIMELINE_VERSION {
        return Err(not(format!("version {}, this viewer reads {}", timeline.version, timeline::TIMELINE_VERSION)));
    }
    Ok(timeline)
}

/// Runs `coach view`.
pub fn run(args: &ViewArgs) -> Result<()> {
    let timeline = load_timeline(&args.file)?;
    if let Some(out) = &args.export {
        export::export_to(&timeline, out)?;
        println!("coach view: wrote {} ({} frames)", out.display(), timeline.frames.len());
        return Ok(());
    }
    let json = serde_json::to_vec(&timeline).context("the timeline did not serialise")?;
    let server = ViewServer::start(args.port, Source::Replay(Arc::new(json)))?;
    println!("coach view: {} frames at {} (Ctrl-C to stop)", timeline.frames.len(), server.url());
    server.wait();
    Ok(())
}

/// A live match: its result once played, and the server that keeps showing it.
pub struct LiveMatch {
    /// How the match went.
    pub result: MatchResult,
    /// The server, still serving the whole match.
    pub server: ViewServer,
}

/// Runs `coach play --view`: serves the viewer, plays one match at `args.view_speed` times real
/// time into it, and returns when full time is called (the server goes on serving).
pub fn play_live(config: MatchConfig, yellow: Team, blue: Team, args: &LiveArgs) -> Result<LiveMatch, ViewError> {
    let mut m = Match::new(config, yellow, blue);
    let live = Arc::new(LiveTimeline::new(Timeline::for_match(&mut m)));
    let server = ViewServer::start(args.port, Source::Live(Arc::clone(&live)))?;
    eprintln!("coach play: watch the match at {}", server.url());
    live::play_into(&mut m, &live, args.view_speed);
    eprintln!("coach play: full time; the viewer stays at {} until Ctrl-C", server.url());
    Ok(LiveMatch { result: m.result(), server })
}

/// Regression (hardening issue, defect 10): `coach view DIR` and `coach view /dev/zero` said
/// "no such file" about paths that exist; each kind of path now gets its own message.
#[cfg(test)]
mod recording_path_messages {
    use super::existing_file;

    #[test]
    fn a_directory_a_device_and_a_missing_file_are_told_apart() {
        let dir = std::env::temp_dir();
        let dir_text = dir.to_str().unwrap();
        assert_eq!(existing_file(dir_text).unwrap_err(), format!("{dir_text} is a directory, not a recording"));
        if std::path::Path::new("/dev/zero").exists() {
            assert_eq!(existing_file("/dev/zero").unwrap_err(), "/dev/zero is not a regular file (a recording is one)");
        }
        let missing = dir.join(format!("coach-no-such-recording-{}", std::process::id()));
        let missing = missing.to_str().unwrap();
        assert_eq!(existing_file(missing).unwrap_err(), format!("no such file: {missing}"));
        let file = dir.join(format!("coach-view-path-{}.rec", std::process::id()));
        std::fs::write(&file, b"x").unwrap();
        assert_eq!(existing_file(file.to_str().unwrap()).unwrap(), file);
        std::fs::remove_file(&file).ok();
    }
}
