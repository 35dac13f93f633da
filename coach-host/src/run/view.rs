//! `coach run --view [--port P]`: the running match streamed to the browser viewer
//! ([`crate::view`]), the same page and live stream as `coach play --view`.
//!
//! [`ViewSink`] is one of the loop's [`FrameSink`]s. For each vision frame that became commands
//! it copies what the page draws (the raw frame, our formation, the score, FIRASim's clock, the
//! side we defend) into a bounded channel with `try_send`, and each referee call obeyed too; it
//! never waits. When the channel is full (the viewer thread fell behind) the frame is dropped and
//! counted ([`RunViewer::dropped`]), so the control loop is never slowed by the viewer. The
//! viewer's own thread turns what it receives into timeline [`Frame`]s and appends them to a
//! [`LiveTimeline`], which the server ([`ViewServer`], 127.0.0.1 only) streams to every page.
//!
//! What a run knows and the page shows: the ball and every robot from the raw frame (absolute
//! frame); roles for our team only (the opponent's formation is unknown); the score from the
//! vision packet; match time from FIRASim's step counter (milliseconds); the half from the side
//! we defend (the sides follow the referee's half); referee calls as events on the next frame.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

use coach_core::field::Side;
use coach_core::formation::Formation;
use coach_core::world::{RawFrame, TeamColor};
use crossbeam_channel::{Receiver, Sender, TrySendError};

use super::frame_sink::{CallApplied, FrameSink, LoopFrame};
use crate::net::referee::{CallKind, RestartKind};
use crate::view::ViewError;
use crate::view::live::LiveTimeline;
use crate::view::server::{Source, ViewServer};
use crate::view::timeline::{EventView, Formations, Frame, FrameParts, TeamNames, Timeline};

/// Frames the channel to the viewer thread holds before new ones are dropped (about 17 s of
/// FIRASim's 60 Hz vision).
pub const CHANNEL_CAPACITY: usize = 1024;
/// Seconds between FIRASim vision frames, as the page is told.
const FRAME_DT: f32 = 1.0 / 60.0;
/// How long the loop's end waits to queue the end of the stream behind the last frames.
const END_WAIT: Duration = Duration::from_millis(200);

/// What the loop hands the viewer thread.
#[derive(Clone, Debug)]
pub enum ViewMsg {
    /// One vision frame that became commands.
    Frame(Box<Sample>),
    /// A referee call obeyed: shown on the next frame.
    Call(EventView),
    /// The loop has ended.
    End,
}

/// What the page draws of one frame, as the loop knew it.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// FIRASim's step counter (milliseconds of match time).
    pub step: u32,
    /// The frame as it arrived, absolute coordinates.
    pub raw: RawFrame,
    /// Goals: yellow, blue.
    pub score: [u16; 2],
    /// Whether yellow defends −x.
    pub yellow_left: bool,
    /// The half: 1 or 2.
    pub half: u8,
    /// Our formation after the frame's tick.
    pub formation: Formation,
}

/// The loop's end of the viewer: hands frames and calls over without waiting.
pub struct ViewSink {
    tx: Sender<ViewMsg>,
    dropped: Arc<AtomicU64>,
    team: TeamColor,
    first_half_side: Side,
}

impl ViewSink {
    /// Queues `msg` if there is room, else drops it and counts it; never blocks.
    pub fn offer(&self, msg: ViewMsg) {
        if let Err(TrySendError::Full(_)) = self.tx.try_send(msg) {
            self.dropped.fetch_add(1, Ordering::Relaxed);
        }
    }

    /// What the page draws of `r`.
    pub fn sample(&self, r: &LoopFrame<'_>) -> Sample {
        let (ours, theirs) = (r.info.goals_for, r.info.goals_against);
        let score = match self.team {
            TeamColor::Yellow => [ours, theirs],
            TeamColor::Blue => [theirs, ours],
        };
        let yellow_left = (self.team == TeamColor::Yellow) == (r.side == Side::Left);
        let half = if r.side == self.first_half_side { 1 } else { 2 };
        Sample { step: r.step, raw: r.raw.clone(), score, yellow_left, half, formation: r.tick.formation }
    }
}

impl FrameSink for ViewSink {
    fn frame(&mut self, record: &LoopFrame<'_>) {
        let sample = self.sample(record);
        self.offer(ViewMsg::Frame(Box::new(sample)));
    }

    fn call(&mut self, call: &CallApplied<'_>) {
        self.offer(ViewMsg::Call(call_event(call)));
    }

    fn finish(&mut self, _now_us: u64) {
        // The loop is over: waiting a little here delays nothing that matters.
        if self.tx.send_timeout(ViewMsg::End, END_WAIT).is_err() {
            self.dropped.fetch_add(1, Ordering::Relaxed);
        }
    }
}

fn color_name(color: TeamColor) -> &'static str {
    match color {
        TeamColor::Yellow => "yellow",
        TeamColor::Blue => "blue",
    }
}

/// The page's view of a referee call the loop obeyed.
pub fn call_event(applied: &CallApplied<'_>) -> EventView {
    let time = (applied.now_us as f64 / 1e6) as f32;
    let (kind, team, text) = match applied.call.kind {
        CallKind::Halt => ("halt", None, "halt".to_string()),
        CallKind::Stop => ("stop", None, "stop".to_string()),
        CallKind::GameOn => ("game_on", None, "game on".to_string()),
        CallKind::Restart(r) => {
            let by = r.kicker.map(|k| format!(" for {}", color_name(k))).unwrap_or_default();
            match r.kind {
                RestartKind::KickOff => ("kick_off", r.kicker, format!("kick-off{by}")),
                RestartKind::PenaltyKick => ("penalty_kick", r.kicker, format!("penalty kick{by}")),
                RestartKind::GoalKick => ("goal_kick", r.kicker, format!("goal kick{by}")),
                RestartKind::FreeBall(q) => ("free_ball", r.kicker, format!("free ball, quadrant {q:?}")),
            }
        }
    };
    EventView { time: if time.is_finite() { time } else { 0.0 }, kind: kind.to_string(), team, text }
}

/// The viewer's thread: frames in, timeline out.
fn feed(rx: &Receiver<ViewMsg>, live: &LiveTimeline, team: TeamColor) {
    let mut index: u64 = 0;
    let mut events = Vec::new();
    while let Ok(msg) = rx.recv() {
        match msg {
            ViewMsg::Frame(s) => {
                let formations = match team {
                    TeamColor::Yellow => Formations { yellow: Some(s.formation), blue: None },
                    TeamColor::Blue => Formations { yellow: None, blue: Some(s.formation) },
                };
                let parts = FrameParts {
                    index,
                    time: s.step as f32 / 1000.0,
                    half: s.half,
                    score: s.score,
                    yellow_left: s.yellow_left,
                    vision: &s.raw,
                    formations,
                };
                live.push(Frame::new(parts, std::mem::take(&mut events)));
                index += 1;
            }
            ViewMsg::Call(event) => events.push(event),
            ViewMsg::End => break,
        }
    }
    live.finish();
}

/// The settings of a run's viewer.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewSettings {
    /// Port on 127.0.0.1 (0: any free port).
    pub port: u16,
    /// Our colour.
    pub team: TeamColor,
    /// The side we defend in the first half.
    pub first_half_side: Side,
    /// Our team's name for the page (its spec).
    pub name: String,
    /// Length of a half, seconds.
    pub half_secs: f32,
    /// Frames the channel holds before dropping (at least 1).
    pub capacity: usize,
}

/// The viewer of a run: its server, its thread, its drop count.
pub struct RunViewer {
    server: ViewServer,
    live: Arc<LiveTimeline>,
    dropped: Arc<AtomicU64>,
    thread: Option<JoinHandle<()>>,
}

impl RunViewer {
    /// Starts the server and the viewer thread; returns the viewer and the sink to plug into the
    /// loop.
    pub fn start(settings: &ViewSettings) -> Result<(RunViewer, ViewSink), ViewError> {
        let teams = match settings.team {
            TeamColor::Yellow => TeamNames { yellow: settings.name.clone(), blue: "opponent".into() },
            TeamColor::Blue => TeamNames { yellow: "opponent".into(), blue: settings.name.clone() },
        };
        let live = Arc::new(LiveTimeline::new(Timeline::new(teams, FRAME_DT, settings.half_secs)));
        let server = ViewServer::start(settings.port, Source::Live(Arc::clone(&live)))?;
        let (tx, rx) = crossbeam_channel::bounded(settings.capacity.max(1));
        let thread = {
            let (live, team) = (Arc::clone(&live), settings.team);
            std::thread::Builder::new().name("coach-run-view".into()).spawn(move || feed(&rx, &live, team))?
        };
        let dropped = Arc::new(AtomicU64::new(0));
        let sink = ViewSink {
            tx,
            dropped: Arc::clone(&dropped),
            team: settings.team,
            first_half_side: settings.first_half_side,
        };
        Ok((RunViewer { server, live, dropped, thread: Some(thread) }, sink))
    }

    /// The page's address.
    pub fn url(&self) -> String {
        self.server.url()
    }

    /// Frames (and calls) dropped because the viewer fell behind.
    pub fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }

    /// Frames in the timeline so far.
    pub fn frames(&self) -> usize {
        self.live.len()
    }

    /// Waits for the viewer thread to take the last frames (it ends once the sink is finished or
    /// dropped); the server goes on serving.
    pub fn finish(&mut self) {
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use coach_core::world::{RawBall, RawRobot};

    fn sink(capacity: usize) -> (ViewSink, Receiver<ViewMsg>) {
        let (tx, rx) = crossbeam_channel::bounded(capacity);
        let sink =
            ViewSink { tx, dropped: Arc::new(AtomicU64::new(0)), team: TeamColor::Blue, first_half_side: Side::Right };
        (sink, rx)
    }

    fn sample(step: u32, x: f32) -> Sample {
        let mut raw = RawFrame { ball: Some(RawBall { x, y: -0.2, ..RawBall::default() }), ..RawFrame::default() };
        let robot = RawRobot { id: 1, x: -x, y: 0.1, orientation: 0.5, ..RawRobot::default() };
        raw.blue.push(robot).unwrap();
        Sample { step, raw, score: [2, 1], yellow_left: true, half: 1, formation: Formation::BALANCED }
    }

    #[test]
    fn a_full_channel_drops_and_counts_without_waiting() {
        let (sink, rx) = sink(2);
        let start = std::time::Instant::now();
        for i in 0..10 {
            sink.offer(ViewMsg::Frame(Box::new(sample(i, 0.0))));
        }
        assert!(start.elapsed() < Duration::from_secs(1), "offering never waits");
        assert_eq!(sink.dropped.load(Ordering::Relaxed), 8);
        assert_eq!(rx.len(), 2);
    }

    #[test]
    fn the_thread_turns_samples_into_frames_with_calls_on_the_next_one() {
        let (sink, rx) = sink(8);
        let live = LiveTimeline::new(Timeline::new(
            TeamNames { yellow: "opponent".into(), blue: "balanced".into() },
            FRAME_DT,
            300.0,
        ));
        sink.offer(ViewMsg::Frame(Box::new(sample(16, 0.25))));
        sink.offer(ViewMsg::Call(EventView { time: 0.1, kind: "halt".into(), team: None, text: "halt".into() }));
        sink.offer(ViewMsg::Frame(Box::new(sample(32, 0.5))));
        sink.offer(ViewMsg::End);
        feed(&rx, &live, TeamColor::Blue);
        let json: serde_json::Value = serde_json::from_slice(&live.snapshot_json().unwrap()).unwrap();
        let frames = json["frames"].as_array().unwrap();
        assert_eq!(frames.len(), 2);
        assert_eq!(json["live"], false, "the end finishes the timeline");
        assert_eq!(frames[1]["ball"], serde_json::json!([0.5, -0.2]));
        assert_eq!(frames[1]["time"], 0.032);
        assert_eq!(frames[0]["events"].as_array().unwrap().len(), 0);
        assert_eq!(frames[1]["events"][0]["kind"], "halt");
        assert_eq!(frames[0]["formations"], serde_json::json!({"yellow": null, "blue": "GDA"}));
        let robot = &frames[0]["robots"][0];
        assert_eq!((robot["team"].as_str(), robot["x"].as_f64()), (Some("Blue"), Some(-0.25)));
        assert!(robot["role"].is_string(), "our robots get their roles: {robot}");
    }
}
