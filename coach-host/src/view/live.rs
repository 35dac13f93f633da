//! Live mode: a match played at real time (or a multiple of it) and streamed to the page.
//!
//! The match thread appends each frame to a [`LiveTimeline`]; every page that connects gets the
//! frames so far from `/timeline.json`, then opens `/live?from=N` and receives each further frame
//! as a server-sent event (`id: N`, `event: frame`, the frame's JSON), and `event: end` after the
//! last one. Each stream keeps its own cursor into the shared timeline, so a slow or late page
//! never holds the match up and never misses a frame; a reconnecting page resumes from its
//! `Last-Event-ID`.

use std::io::{self, Write};
use std::sync::{Condvar, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use super::timeline::{Frame, MatchSampler, Timeline};
use crate::sim::game::Match;

/// Frames sent to a stream in one go, at most.
const BATCH: usize = 600;
/// A stream with nothing new sends a comment this often, to notice a page that went away.
const KEEPALIVE: Duration = Duration::from_secs(10);

/// A timeline that grows while a match is played, shared by the match and every live stream.
pub struct LiveTimeline {
    state: Mutex<LiveState>,
    changed: Condvar,
}

struct LiveState {
    timeline: Timeline,
    finished: bool,
    closed: bool,
    streams: u32,
}

/// What a stream waiting for frames got.
enum Next {
    Frames(Vec<Frame>),
    End,
    Closed,
    Nothing,
}

impl LiveTimeline {
    /// A live timeline starting from `header` (its frames, if any, come first).
    pub fn new(mut header: Timeline) -> LiveTimeline {
        header.live = true;
        LiveTimeline {
            state: Mutex::new(LiveState { timeline: header, finished: false, closed: false, streams: 0 }),
            changed: Condvar::new(),
        }
    }

    fn lock(&self) -> MutexGuard<'_, LiveState> {
        // A panicking holder cannot leave the timeline half-written: every change is one push.
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Appends a frame and wakes every stream.
    pub fn push(&self, frame: Frame) {
        self.lock().timeline.frames.push(frame);
        self.changed.notify_all();
    }

    /// Marks the match over: streams send `end` once they have sent every frame.
    pub fn finish(&self) {
        let mut s = self.lock();
        s.finished = true;
        s.timeline.live = false;
        drop(s);
        self.changed.notify_all();
    }

    /// Ends every stream now (the server is stopping).
    pub fn close(&self) {
        self.lock().closed = true;
        self.changed.notify_all();
    }

    /// Waits until a live stream has been opened, up to `timeout`; returns whether one was.
    pub fn wait_for_stream(&self, timeout: Duration) -> bool {
        let deadline = Instant::now() + timeout;
        let mut s = self.lock();
        while s.streams == 0 && !s.closed {
            let Some(left) = deadline.checked_duration_since(Instant::now()) else {
                return false;
            };
            s = self.changed.wait_timeout(s, left).unwrap_or_else(|e| e.into_inner()).0;
        }
        s.streams > 0
    }

    fn opened(&self) {
        let mut s = self.lock();
        s.streams = s.streams.saturating_add(1);
        drop(s);
        self.changed.notify_all();
    }

    /// Frames so far.
    pub fn len(&self) -> usize {
        self.lock().timeline.frames.len()
    }

    /// Whether no frame has been played yet.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The timeline so far, as JSON (`live` is true while the match goes on).
    pub fn snapshot_json(&self) -> serde_json::Result<Vec<u8>> {
        serde_json::to_vec(&self.lock().timeline)
    }

    fn next(&self, from: usize, wait: Duration) -> Next {
        let mut s = self.lock();
        let deadline = Instant::now() + wait;
        loop {
            if s.closed {
                return Next::Closed;
            }
            let frames = &s.timeline.frames;
            if let Some(batch) =
                frames.get(from..frames.len().min(from.saturating_add(BATCH))).filter(|b| !b.is_empty())
            {
                return Next::Frames(batch.to_vec());
            }
            if s.finished {
                return Next::End;
            }
            let now = Instant::now();
            if now >= deadline {
                return Next::Nothing;
            }
            s = self.changed.wait_timeout(s, deadline - now).unwrap_or_else(|e| e.into_inner()).0;
        }
    }
}

/// Writes the live stream from frame `from` to `out` until the match ends, the server closes or
/// the page goes away (a write error).
pub fn stream_events(live: &LiveTimeline, from: usize, out: &mut dyn Write) -> io::Result<()> {
    let mut next = from;
    live.opened();
    loop {
        match live.next(next, KEEPALIVE) {
            Next::Frames(frames) => {
                for f in &frames {
                    let json = serde_json::to_string(f).map_err(io::Error::other)?;
                    write!(out, "id: {}\nevent: frame\ndata: {json}\n\n", next)?;
                    next += 1;
                }
                out.flush()?;
            }
            Next::End => {
                out.write_all(b"event: end\ndata: {}\n\n")?;
                return out.flush();
            }
            Next::Closed => return Ok(()),
            Next::Nothing => {
                out.write_all(b": keepalive\n\n")?;
                out.flush()?;
            }
        }
    }
}

/// Plays `m` to full time into `live`, one frame every `frame_dt / speed` seconds of wall time
/// (`speed` is clamped to at least 0.01), then marks the timeline finished.
pub fn play_into(m: &mut Match, live: &LiveTimeline, speed: f64) {
    let mut sampler = MatchSampler::new();
    live.push(sampler.sample(m));
    let period = Duration::from_secs_f64(f64::from(m.referee().config().frame_dt) / speed.max(0.01));
    let start = Instant::now();
    let mut played: u32 = 0;
    while !m.finished() {
        m.step();
        live.push(sampler.sample(m));
        played = played.saturating_add(1);
        // Pacing against the start, not the last frame, so sleeping late never accumulates.
        let due = start + period.saturating_mul(played);
        if let Some(wait) = due.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
    }
    live.finish();
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::game::MatchConfig;
    use crate::sim::referee::RefereeConfig;
    use crate::team::TeamSpec;
    use coach_core::formation::Formation;

    fn tiny_match() -> Match {
        let referee = RefereeConfig { half_secs: 0.25, ..RefereeConfig::default() };
        Match::new(
            MatchConfig { seed: 1, referee, ..MatchConfig::default() },
            TeamSpec::BallCoach.build(),
            TeamSpec::Fixed(Formation::BALANCED).build(),
        )
    }

    #[test]
    fn a_stream_carries_every_frame_once_then_ends() {
        let mut m = tiny_match();
        let live = LiveTimeline::new(Timeline::for_match(&mut m));
        play_into(&mut m, &live, 1000.0);
        let mut out = Vec::new();
        stream_events(&live, 0, &mut out).unwrap();
        let text = String::from_utf8(out).unwrap();
        let frames = text.matches("event: frame\n").count();
        assert_eq!(frames, live.len());
        assert_eq!(frames, 31, "a 2 × 0.25 s match is 30 frames after the kick-off one");
        assert!(text.ends_with("event: end\ndata: {}\n\n"));
        let mut out = Vec::new();
        stream_events(&live, 25, &mut out).unwrap();
        let text = String::from_utf8(out).unwrap();
        assert!(text.starts_with("id: 25\n"), "{}", &text[..40]);
        assert_eq!(text.matches("event: frame\n").count(), 6);
    }

    #[test]
    fn a_closed_timeline_ends_a_waiting_stream() {
        let mut m = tiny_match();
        let live = std::sync::Arc::new(LiveTimeline::new(Timeline::for_match(&mut m)));
        let waiting = {
            let live = std::sync::Arc::clone(&live);
            std::thread::spawn(move || {
                let mut out = Vec::new();
                stream_events(&live, 0, &mut out).map(|()| out)
            })
        };
        live.close();
        let out = waiting.join().unwrap().unwrap();
        assert!(!String::from_utf8(out).unwrap().contains("event: end"));
    }
}
