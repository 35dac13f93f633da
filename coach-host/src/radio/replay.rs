//! `coach replay FILE --radio serial:PATH[@BAUD]`: a match recording replayed in real time
//! through the serial link, to firmware-sim (`firmware-sim --pty PATH`) or a real radio.
//!
//! Each frame's radio bytes (the first coached team's command frame, as recorded) are decoded and
//! handed to the [`RadioLink`] at the frame's recorded time, keeping their recorded sequence
//! numbers. The report gives the frames acknowledged and lost, and the round-trip time from
//! writing a frame to reading its acknowledgement: the base station applies a frame and answers
//! it at once, so that is the frame-to-applied time seen from the coach's side, plus the reply's
//! way back. Recorded bytes that are not a valid command frame are counted, not sent.

use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::Result;
use coach_core::wire::decode_command;
use serde::Serialize;

use super::address::RadioAddress;
use super::link::{LinkConfig, RadioLink};
use super::run_error::RadioRunError;
use crate::recording::Recording;

/// What a replay through the radio link measured; times in µs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RadioReplayReport {
    /// Frames read from the recording.
    pub frames: u64,
    /// Command frames handed to the link.
    pub commands: u64,
    /// Recorded radio bytes that did not decode as a command frame.
    pub bad_radio_bytes: u64,
    /// Frames the base station acknowledged.
    pub acked: u64,
    /// Frames written and never acknowledged.
    pub lost: u64,
    /// Commands dropped before the port: channel full, or no port.
    pub dropped: u64,
    /// Times the port was lost.
    pub disconnects: u64,
    /// Mean write → acknowledgement time.
    pub rtt_mean_us: Option<f64>,
    /// Longest write → acknowledgement time.
    pub rtt_max_us: Option<f64>,
    /// Wall-clock length of the replay, s.
    pub seconds: f64,
}

/// Replays the recording at `path` through a link to `address`, in real time.
pub fn replay(path: &Path, address: &RadioAddress) -> Result<RadioReplayReport, RadioRunError> {
    let unreadable = |cause| RadioRunError::Recording { path: path.to_path_buf(), cause };
    let recording = Recording::open(path).map_err(unreadable)?;
    let link = RadioLink::open(address, LinkConfig::default())?;
    let start = Instant::now();
    let (mut frames, mut commands, mut bad) = (0u64, 0u64, 0u64);
    let mut first_us = None;
    for frame in recording {
        let frame = frame.map_err(unreadable)?;
        let origin = *first_us.get_or_insert(frame.time_us);
        let due = start + Duration::from_micros(frame.time_us.saturating_sub(origin));
        std::thread::sleep(due.saturating_duration_since(Instant::now()));
        frames += 1;
        let Some(team) = frame.teams.first() else { continue };
        match team.radio.split_last() {
            Some((0, body)) => match decode_command(body) {
                Ok(command) => {
                    link.send_frame(command);
                    commands += 1;
                }
                Err(_) => bad += 1,
            },
            _ => bad += 1,
        }
    }
    let seconds = start.elapsed().as_secs_f64();
    let stats = link.close()?;
    Ok(RadioReplayReport {
        frames,
        commands,
        bad_radio_bytes: bad,
        // close() adds a stop frame, acknowledged like the others.
        acked: stats.frames_acked.min(commands),
        lost: stats.frames_lost,
        dropped: stats.dropped_full + stats.dropped_disconnected,
        disconnects: stats.disconnects,
        rtt_mean_us: stats.rtt_mean_us,
        rtt_max_us: stats.rtt_max_us,
        seconds,
    })
}

/// `coach replay FILE --radio ADDRESS`: replays and prints the report.
pub fn run(path: &Path, address: &RadioAddress) -> Result<()> {
    let r = replay(path, address)?;
    let us = |v: Option<f64>| v.map_or("-".to_owned(), |v| format!("{v:.0} µs"));
    println!(
        "replay of {} through {address}: {} frames in {:.1} s, {} commands sent, {} acknowledged, {} lost, {} dropped, {} bad radio records, {} disconnects; write → acknowledgement mean {}, max {}",
        path.display(),
        r.frames,
        r.seconds,
        r.commands,
        r.acked,
        r.lost,
        r.dropped,
        r.bad_radio_bytes,
        r.disconnects,
        us(r.rtt_mean_us),
        us(r.rtt_max_us),
    );
    Ok(())
}
