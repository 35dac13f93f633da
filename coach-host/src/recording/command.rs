//! `coach replay FILE [--check | --csv OUT]`: describe a recording, check that it replays
//! identically, or write its frames as CSV.
//!
//! Exit codes: 0 when the recording replays identically (or, without `--check`, was read);
//! 1 when a replayed decision, wheel command or radio byte differs (the first difference is
//! named), or when `--check` had to skip damaged records (what was lost is said); 2 when the recording cannot be read or the teams cannot be rebuilt as recorded (a
//! missing or changed model file, another observation or wire version).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use super::check::{CheckOutcome, CheckSummary, check_file};
use super::format::Header;
use super::reader::{Damage, Recording, Tail};

/// Arguments of `coach replay`.
#[derive(Debug, clap::Args)]
pub struct ReplayArgs {
    /// The recording (written by `coach play --record FILE` or `coach run --record FILE`).
    pub file: PathBuf,
    /// Feed the recorded frames through fresh controllers and compare every decision, wheel
    /// command and radio byte with the recording.
    #[arg(long, conflicts_with = "csv")]
    pub check: bool,
    /// Write the frames as CSV to OUT (`-`: standard output), one line each: ball, robots, score,
    /// sides, formations, whether the referee held play, and the frame's events.
    #[arg(long, value_name = "OUT")]
    pub csv: Option<PathBuf>,
}

fn describe_tail(tail: Option<Tail>) -> String {
    match tail {
        Some(t) => format!("; {} trailing bytes ignored ({} at byte {})", t.ignored_bytes, t.reason, t.offset),
        None => String::new(),
    }
}

fn describe_damage(damage: Damage) -> String {
    match damage.first {
        Some((offset, reason)) if damage.any() => format!(
            "; {} damaged stretch(es) skipped, the first at byte {offset} ({reason}): {} bytes, {} frames lost",
            damage.stretches, damage.skipped_bytes, damage.frames_lost
        ),
        _ => String::new(),
    }
}

fn describe_header(h: &Header) -> String {
    let team = |t: &crate::recording::TeamHeader| match t.vision_lead_us {
        0 => format!("{:?} {}", t.color, t.spec),
        lead => format!("{:?} {} (leading vision by {:.1} ms)", t.color, t.spec, lead as f64 / 1000.0),
    };
    let teams: Vec<String> = h.teams.iter().map(team).collect();
    let seed = h.sim.as_ref().map(|s| format!(", seed {}", s.seed)).unwrap_or_default();
    format!("{} ({:?} clock{seed}): {}", h.source, h.clock, teams.join(" v "))
}

fn summary_line(path: &Path, s: &CheckSummary) -> String {
    format!(
        "replay check of {}: identical: {} frames, {} team answers, {} decisions, {} wheel commands, {} radio bytes{}{}{}",
        path.display(),
        s.frames,
        s.answers,
        s.decisions,
        s.wheel_commands,
        s.radio_bytes,
        describe_live(s),
        describe_damage(s.damage),
        describe_tail(s.tail)
    )
}

fn describe_live(s: &CheckSummary) -> String {
    if s.held_frames + s.stops_between_frames + s.resets + s.unchecked_placements == 0 {
        return String::new();
    }
    format!(
        "; live run: {} frames held by the referee (stops sent, the coach's own commands compared), {} stops between frames, {} coach resets, {} placements recorded but not checked",
        s.held_frames, s.stops_between_frames, s.resets, s.unchecked_placements
    )
}

fn describe(path: &Path) -> anyhow::Result<String> {
    let recording = Recording::open(path)?;
    let header = describe_header(recording.header());
    let (_, frames, tail, damage) = recording.read_all_with_damage()?;
    let seconds = frames.last().map_or(0.0, |f| f.time_us as f64 / 1e6);
    Ok(format!(
        "{}: {header}; {} frames, {seconds:.2} s{}{}",
        path.display(),
        frames.len(),
        describe_damage(damage),
        describe_tail(tail)
    ))
}

fn write_csv(path: &Path, to: &Path) -> anyhow::Result<u64> {
    let mut recording = Recording::open(path)?;
    let mut out: Box<dyn Write> = if to == Path::new("-") {
        Box::new(std::io::BufWriter::new(std::io::stdout().lock()))
    } else {
        let file = std::fs::File::create(to).map_err(|e| anyhow::anyhow!("cannot create {}: {e}", to.display()))?;
        Box::new(std::io::BufWriter::new(file))
    };
    writeln!(out, "{}", super::frames_csv::HEADER)?;
    let mut frames = 0;
    for frame in &mut recording {
        super::frames_csv::write_frame(&mut out, &frame?)?;
        frames += 1;
    }
    out.flush()?;
    Ok(frames)
}

/// Runs `coach replay`; the exit code follows the outcome (see the module doc).
pub fn run(args: &ReplayArgs) -> ExitCode {
    if let Some(to) = &args.csv {
        return match write_csv(&args.file, to) {
            Ok(frames) => {
                eprintln!("wrote {frames} frames of {} to {}", args.file.display(), to.display());
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("coach: {}: {e:#}", args.file.display());
                ExitCode::from(2)
            }
        };
    }
    let mut out = std::io::stdout().lock();
    if !args.check {
        return match describe(&args.file) {
            Ok(text) => {
                let _ = writeln!(out, "{text}");
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("coach: {}: {e:#}", args.file.display());
                ExitCode::from(2)
            }
        };
    }
    match check_file(&args.file) {
        Ok(CheckOutcome::Identical(summary)) => {
            let _ = writeln!(out, "{}", summary_line(&args.file, &summary));
            match summary.damaged() {
                Some(why) => {
                    eprintln!("coach: {} is damaged: {why}", args.file.display());
                    ExitCode::FAILURE
                }
                None => ExitCode::SUCCESS,
            }
        }
        Ok(CheckOutcome::Damaged(summary)) => {
            let why = summary.damaged().unwrap_or_default();
            eprintln!(
                "coach: {} is damaged after {} frames that replayed identically: {why}",
                args.file.display(),
                summary.frames
            );
            ExitCode::FAILURE
        }
        Ok(CheckOutcome::Differs(difference, summary)) => {
            eprintln!(
                "coach: replay of {} differs after {} identical frames: {difference}",
                args.file.display(),
                summary.frames
            );
            ExitCode::FAILURE
        }
        Err(e) => {
            eprintln!("coach: {}: {e}", args.file.display());
            ExitCode::from(2)
        }
    }
}

/// Plays and records one match of `coach play --record PATH` (one of `matches`), telling on
/// standard error where it went.
pub fn record_match(
    path: &Path,
    matches: u32,
    config: crate::sim::game::MatchConfig,
    yellow: &crate::team::TeamSpec,
    blue: &crate::team::TeamSpec,
) -> anyhow::Result<crate::sim::game::MatchResult> {
    let path = super::match_path(path, matches, config.seed);
    let recorded = super::play_recorded(&path, config, yellow, blue)
        .map_err(|e| anyhow::anyhow!("recording to {}: {e}", path.display()))?;
    eprintln!("recorded {} frames ({} bytes) to {}", recorded.frames, recorded.bytes, path.display());
    Ok(recorded.result)
}
