//! The deployment loop of `coach run`: FIRASim vision and VSSReferee calls in, wheel commands out.
//!
//! One thread does everything, in the order a frame needs it: read a vision datagram (waiting at
//! most [`POLL`]), validate it into coach-core's [`World`] in the team frame, tick coach-core's
//! coach loop, and send the commands at once. Before each vision datagram is handled, and while
//! none comes, it drains the referee socket (so a call that came first applies to the frame), and
//! it ticks the coach's idle path so that 100 ms without valid vision stops the robots.
//!
//! Promises:
//! - a datagram that is not a usable frame (garbage, truncated, another message, NaN, ids out of
//!   range, older than the last frame) is counted and skipped: no command goes out for it;
//! - no valid vision for [`coach_core::coach::VISION_TIMEOUT_US`] → a stop command (repeated
//!   every [`STOP_REPEAT`]) and one log line; commands resume with the next valid frame. Before
//!   the first valid frame the robots are sent the same stops, but no loss is counted or logged;
//! - HALT and STOP stop the robots, a restart stops them and sends the team's placement
//!   (coach-core's [`placement::place`](coach_core::placement::place), made absolute), GAME_ON
//!   resumes;
//! - under a referee, the policy sees the score VSSReferee confirms and its clock of play
//!   ([`super::match_clock`]), not FIRASim's counters, which stay 0 and run through stoppages;
//! - our side is a setting, kept all match as VSSReferee keeps the teams' sides; with
//!   [`RunSettings::swap_at_half`] it changes when the referee reports the second half, and with
//!   [`RunSettings::side_from_referee`] (the default) it follows what the referee's ball placement
//!   for a goal kick or a penalty shows ([`coach_core::side_witness`]), re-sending that placement for
//!   the side shown; either change starts the coach over (frame stack and formation);
//! - however [`Runner::run`] ends (the stop flag, the duration, an error) it sends a stop command
//!   [`EXIT_STOPS`] times before returning.
//!
//! Each [`FrameSink`] (the recorder of `coach run --record`, the viewer of `coach run --view`)
//! sees every frame that became commands, every referee call obeyed, and every stop sent outside
//! a frame's answer. Every command handed
//! to the output takes the next sequence number, from 0, wrapping: the numbers the serial radio
//! link gives its frames ([`crate::radio::RadioLink::send`] and [`crate::radio::RadioLink::stop`]
//! each take one), so a sink knows the number of each command without asking the output.

mod referee_calls;

use std::io::{self, IsTerminal, Write};
use std::net::{Ipv4Addr, SocketAddr, SocketAddrV4, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use coach_core::coach::StopReason;
use coach_core::field::Side;
use coach_core::observation::MatchInfo;
use coach_core::robot::WheelSpeeds;
use coach_core::side_witness::SideWitness;
use coach_core::world::{ROBOTS_PER_TEAM, TeamColor, World};
use tracing::{debug, info, warn};

use super::frame_sink::{FrameSink, LoopFrame, StopCause, StopSent};
use super::status::StatusWindow;
use crate::net::command::CommandOutput;
use crate::net::socket::{self, MAX_DATAGRAM};
use crate::net::vision::{SkipCounts, VisionDecoder, VisionFrame};
use crate::team::Team;

/// Longest wait for a vision datagram before the loop looks at the referee and the clock.
pub const POLL: Duration = Duration::from_millis(2);
/// How often a stop is repeated while the robots are kept stopped with no frames coming.
pub const STOP_REPEAT: Duration = Duration::from_millis(100);
/// Stop commands sent when the loop ends (UDP may lose one).
pub const EXIT_STOPS: usize = 3;
/// How often the idle path runs when no valid frame comes.
const IDLE_EVERY: Duration = Duration::from_millis(5);

/// What `coach run` is told to do (the command line and config file, resolved).
#[derive(Clone, Debug, PartialEq)]
pub struct RunSettings {
    /// Our colour.
    pub team: TeamColor,
    /// The side we defend in the first half.
    pub first_half_side: Side,
    /// Where vision arrives: a multicast group, or a unicast address (port 0: any free port).
    pub vision: SocketAddrV4,
    /// The interface multicast groups are joined on and sent from.
    pub iface: Ipv4Addr,
    /// Where referee calls arrive, if a referee is used.
    pub referee: Option<SocketAddrV4>,
    /// Where placements go.
    pub placements: SocketAddrV4,
    /// Length of a half, seconds (for the time left the policy sees).
    pub half_secs: f32,
    /// Whether to change sides when the referee reports the second half. VSSReferee never swaps
    /// the teams' sides, so by default the side stays `first_half_side` all match.
    pub swap_at_half: bool,
    /// Whether to follow the side the referee's ball placements show
    /// ([`coach_core::side_witness`]) when it is not the side we expect.
    pub side_from_referee: bool,
    /// Stop after this long.
    pub duration: Option<Duration>,
    /// How often the status line is printed; `None` for never.
    pub status_every: Option<Duration>,
}

/// Whether play runs, as the referee says.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlayState {
    /// Play runs (also before any referee call).
    Running,
    /// HALT.
    Halted,
    /// STOP.
    Stopped,
    /// A restart was called; waiting for GAME_ON.
    Placing,
}

/// Counts of what the loop did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RunStats {
    /// Vision frames that became commands.
    pub frames: u64,
    /// Vision datagrams skipped, by reason.
    pub skipped: SkipCounts,
    /// Command sends that failed.
    pub send_errors: u64,
    /// Stop commands sent (vision loss, referee, exit).
    pub stops: u64,
    /// Times vision was lost for longer than the timeout.
    pub vision_losses: u64,
    /// Referee calls obeyed.
    pub referee_calls: u64,
    /// Referee datagrams skipped.
    pub referee_skipped: u64,
    /// Placements sent.
    pub placements: u64,
    /// Changes of side the referee's ball placements showed.
    pub side_changes: u64,
}
/// Why the loop could not start or went on no longer.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// A socket could not be opened.
    #[error("opening {what} on {addr}: {cause}")]
    Bind {
        /// Which socket.
        what: &'static str,
        /// Its address.
        addr: SocketAddrV4,
        /// Why.
        cause: io::Error,
    },
    /// Reading a socket failed.
    #[error("reading {what}: {cause}")]
    Read {
        /// Which socket.
        what: &'static str,
        /// Why.
        cause: io::Error,
    },
    /// The stop command could not be sent at exit.
    #[error("sending the final stop command: {0}")]
    FinalStop(crate::net::command::OutputError),
}

/// The loop, its sockets and its state.
pub struct Runner {
    settings: RunSettings,
    coach: Team,
    output: Box<dyn CommandOutput>,
    vision: UdpSocket,
    referee: Option<UdpSocket>,
    placement_tx: Option<UdpSocket>,
    decoder: VisionDecoder,
    frame: VisionFrame,
    side: Side,
    side_witness: SideWitness,
    /// Whether the half the referee last named is one played on the other sides than the first.
    half_swapped: bool,
    play: PlayState,
    /// The score and time left under a referee (FIRASim's own counters are not kept).
    clock: super::match_clock::MatchClock,
    started: Instant,
    last_tick: Instant,
    vision_lost: bool,
    /// Whether a valid vision frame has arrived yet: before one, no loss is counted.
    vision_seen: bool,
    last_stop: Option<Instant>,
    stats: RunStats,
    window: StatusWindow,
    sinks: Vec<Box<dyn FrameSink>>,
    latencies_ns: Option<Vec<u32>>,
    next_seq: u16,
}

fn bind(what: &'static str, addr: SocketAddrV4, iface: Ipv4Addr) -> Result<UdpSocket, RunError> {
    socket::receiver(addr, iface).map_err(|cause| RunError::Bind { what, addr, cause })
}

fn is_timeout(e: &io::Error) -> bool {
    matches!(e.kind(), io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut | io::ErrorKind::Interrupted)
}

impl Runner {
    /// Opens the sockets; nothing is sent yet.
    pub fn bind(settings: RunSettings, coach: Team, output: Box<dyn CommandOutput>) -> Result<Runner, RunError> {
        let vision = bind("the vision socket", settings.vision, settings.iface)?;
        vision.set_read_timeout(Some(POLL)).map_err(|cause| RunError::Read { what: "vision", cause })?;
        let (referee, placement_tx) = match settings.referee {
            Some(addr) => {
                let rx = bind("the referee socket", addr, settings.iface)?;
                rx.set_nonblocking(true).map_err(|cause| RunError::Read { what: "referee", cause })?;
                let tx = socket::sender(settings.iface).map_err(|cause| RunError::Bind {
                    what: "the placement socket",
                    addr: settings.placements,
                    cause,
                })?;
                (Some(rx), Some(tx))
            }
            None => (None, None),
        };
        let now = Instant::now();
        Ok(Runner {
            side: settings.first_half_side,
            side_witness: SideWitness::new(),
            half_swapped: false,
            clock: super::match_clock::MatchClock::new(settings.team, settings.half_secs),
            settings,
            coach,
            output,
            vision,
            referee,
            placement_tx,
            decoder: VisionDecoder::new(),
            frame: VisionFrame::default(),
            play: PlayState::Running,
            started: now,
            last_tick: now,
            vision_lost: false,
            vision_seen: false,
            last_stop: None,
            stats: RunStats::default(),
            window: StatusWindow::new(now),
            sinks: Vec::new(),
            latencies_ns: None,
            next_seq: 0,
        })
    }

    /// The local address vision is read on (to learn a port picked by the system).
    pub fn vision_addr(&self) -> io::Result<SocketAddr> {
        self.vision.local_addr()
    }

    /// The local address referee calls are read on.
    pub fn referee_addr(&self) -> Option<SocketAddr> {
        self.referee.as_ref().and_then(|s| s.local_addr().ok())
    }

    /// Plugs a recorder in: it gets every frame that became commands (the same as
    /// [`add_sink`](Self::add_sink)).
    pub fn set_recorder(&mut self, recorder: Box<dyn FrameSink>) {
        self.add_sink(recorder);
    }

    /// Plugs another sink in (a recorder, the viewer); sinks are called in the order added.
    pub fn add_sink(&mut self, sink: Box<dyn FrameSink>) {
        self.sinks.push(sink);
    }

    /// Keeps every frame's latency (ns), for a benchmark.
    pub fn keep_latencies(&mut self) {
        self.latencies_ns = Some(Vec::with_capacity(1 << 16));
    }

    /// Every frame's latency so far, ns, if kept.
    pub fn latencies_ns(&self) -> &[u32] {
        self.latencies_ns.as_deref().unwrap_or(&[])
    }

    /// What the loop has done.
    pub fn stats(&self) -> RunStats {
        self.stats
    }

    /// The side we defend now.
    pub fn side(&self) -> Side {
        self.side
    }

    /// Runs until `stop` is set, the duration is over, or a socket fails; then stops the robots.
    pub fn run(&mut self, stop: &AtomicBool) -> Result<RunStats, RunError> {
        self.started = Instant::now();
        self.last_tick = self.started;
        let outcome = self.run_until(stop);
        let mut last = Ok(());
        for _ in 0..EXIT_STOPS {
            last = self.output.stop();
            self.stats.stops += 1;
            let seq = self.take_seq();
            let now_us = self.now_us(Instant::now());
            let flags = coach_core::wire::FLAG_STOP;
            self.report_stop(StopSent { now_us, cause: StopCause::Exit, seq, flags });
        }
        let now_us = self.now_us(Instant::now());
        for sink in &mut self.sinks {
            sink.finish(now_us);
        }
        if self.settings.status_every.is_some() && io::stderr().is_terminal() {
            eprintln!();
        }
        info!(frames = self.stats.frames, skipped = self.stats.skipped.total(), "coach run ended: robots stopped");
        outcome?;
        last.map_err(RunError::FinalStop)?;
        Ok(self.stats)
    }

    fn run_until(&mut self, stop: &AtomicBool) -> Result<(), RunError> {
        let mut buf = [0u8; MAX_DATAGRAM];
        let mut call_buf = [0u8; MAX_DATAGRAM];
        loop {
            if stop.load(Ordering::Relaxed) {
                info!("stop requested");
                return Ok(());
            }
            if self.settings.duration.is_some_and(|d| self.started.elapsed() >= d) {
                info!("duration elapsed");
                return Ok(());
            }
            self.poll_referee(&mut call_buf)?;
            match self.vision.recv(&mut buf) {
                Ok(n) => {
                    let received = Instant::now();
                    // A call that came while we waited for this frame applies to it.
                    self.poll_referee(&mut call_buf)?;
                    if let Some(bytes) = buf.get(..n) {
                        self.on_vision(bytes, received);
                    }
                }
                Err(e) if is_timeout(&e) => {}
                Err(cause) => return Err(RunError::Read { what: "vision", cause }),
            }
            self.check_idle();
            self.print_status();
        }
    }

    fn now_us(&self, at: Instant) -> u64 {
        u64::try_from(at.saturating_duration_since(self.started).as_micros()).unwrap_or(u64::MAX)
    }

    fn match_info(&self) -> MatchInfo {
        if self.settings.referee.is_some() {
            let (goals_for, goals_against) = self.clock.score();
            return MatchInfo { goals_for, goals_against, time_left: self.clock.time_left() };
        }
        let (ours, theirs) = match self.settings.team {
            TeamColor::Yellow => (self.frame.goals_yellow, self.frame.goals_blue),
            TeamColor::Blue => (self.frame.goals_blue, self.frame.goals_yellow),
        };
        let match_ms = 2.0 * f64::from(self.settings.half_secs.max(1.0)) * 1000.0;
        let time_left = (1.0 - f64::from(self.frame.step) / match_ms).clamp(0.0, 1.0) as f32;
        let goals = |g: u32| u16::try_from(g).unwrap_or(u16::MAX);
        MatchInfo { goals_for: goals(ours), goals_against: goals(theirs), time_left }
    }

    fn on_vision(&mut self, bytes: &[u8], received: Instant) {
        if let Err(skip) = self.decoder.decode_into(bytes, &mut self.frame) {
            debug!(?skip, len = bytes.len(), "vision datagram skipped");
            self.stats.skipped.count(skip);
            return;
        }
        let world = match World::from_raw(&self.frame.raw, self.settings.team, self.side) {
            Ok(w) => w,
            Err(e) => {
                debug!(error = %e, "vision frame refused");
                self.stats.skipped.invalid += 1;
                return;
            }
        };
        self.decoder.accept(self.frame.step);
        let ball = self.frame.raw.ball.map(|b| coach_core::field::Vec2::new(b.x, b.y));
        let now_us = self.now_us(received);
        let world = match self.side_witness.frame(ball).filter(|_| self.settings.side_from_referee) {
            Some(shown) if shown.side != self.side => match self.follow_side_shown(shown, now_us) {
                Some(world) => world,
                None => return,
            },
            Some(shown) => {
                info!(side = ?shown.side, situation = ?shown.situation, "the referee's ball placement confirms our side");
                world
            }
            None => world,
        };
        self.clock.on_frame(self.frame.step, ball, self.side, self.play == PlayState::Running);
        let info = self.match_info();
        let tick = self.coach.tick(now_us, Ok(&world), &info);
        self.last_tick = received;
        self.vision_seen = true;
        if self.vision_lost {
            self.vision_lost = false;
            info!("vision is back: the robots resume");
        }
        let sent = if self.play == PlayState::Running && tick.stopped.is_none() {
            tick.wheels
        } else {
            [WheelSpeeds::STOP; ROBOTS_PER_TEAM]
        };
        let seq = self.send(&sent);
        self.stats.frames += 1;
        let latency = received.elapsed();
        self.window.record(latency);
        if let Some(all) = self.latencies_ns.as_mut() {
            all.push(u32::try_from(latency.as_nanos()).unwrap_or(u32::MAX));
        }
        // The sinks' place in the loop: every frame that became commands, after sending.
        if !self.sinks.is_empty() {
            let record = LoopFrame {
                now_us,
                step: self.frame.step,
                raw: &self.frame.raw,
                world: &world,
                info: &info,
                tick: &tick,
                sent: &sent,
                play: self.play,
                side: self.side,
                seq,
            };
            for sink in &mut self.sinks {
                sink.frame(&record);
            }
        }
    }

    fn take_seq(&mut self) -> u16 {
        let seq = self.next_seq;
        self.next_seq = seq.wrapping_add(1);
        seq
    }

    /// Hands `wheels` to the output; returns the command's sequence number.
    fn send(&mut self, wheels: &[WheelSpeeds; ROBOTS_PER_TEAM]) -> u16 {
        if let Err(e) = self.output.send(wheels) {
            self.stats.send_errors += 1;
            if self.stats.send_errors.is_power_of_two() {
                warn!(error = %e, count = self.stats.send_errors, "commands not delivered");
            }
        }
        self.take_seq()
    }

    fn report_stop(&mut self, stop: StopSent) {
        for sink in &mut self.sinks {
            sink.stop(&stop);
        }
    }

    fn send_stop(&mut self, now: Instant, cause: StopCause) {
        let seq = self.send(&[WheelSpeeds::STOP; ROBOTS_PER_TEAM]);
        self.stats.stops += 1;
        self.last_stop = Some(now);
        self.report_stop(StopSent { now_us: self.now_us(now), cause, seq, flags: 0 });
    }

    fn check_idle(&mut self) {
        let now = Instant::now();
        if now.saturating_duration_since(self.last_tick) < IDLE_EVERY {
            return;
        }
        self.last_tick = now;
        let out = self.coach.idle(self.now_us(now));
        if out.stopped != Some(StopReason::VisionLost) {
            return;
        }
        if !self.vision_seen {
            // Vision has not started yet: nothing was lost, but the robots are still held.
            if self.last_stop.is_none_or(|t| now.saturating_duration_since(t) >= STOP_REPEAT) {
                self.send_stop(now, StopCause::VisionLost);
            }
            return;
        }
        if !self.vision_lost {
            self.vision_lost = true;
            self.stats.vision_losses += 1;
            warn!("no valid vision for 100 ms: the robots are stopped");
            self.send_stop(now, StopCause::VisionLost);
        } else if self.last_stop.is_none_or(|t| now.saturating_duration_since(t) >= STOP_REPEAT) {
            self.send_stop(now, StopCause::VisionLost);
        }
    }

    fn print_status(&mut self) {
        let Some(every) = self.settings.status_every else { return };
        let now = Instant::now();
        if !self.window.due(now, every) {
            return;
        }
        let f = self.window.take(now);
        let s = self.stats.skipped;
        let line = format!(
            "{:5.1} frames/s | latency p50 {} µs p99 {} µs max {} µs | {} {} | {:?}{} | {} | skipped {} (malformed {}, foreign {}, invalid {}, stale {})",
            f.fps,
            f.p50_us,
            f.p99_us,
            f.max_us,
            self.coach.name(),
            self.coach.formation(),
            self.play,
            if self.vision_lost { " | VISION LOST" } else { "" },
            self.output.link_state(),
            s.total(),
            s.malformed,
            s.foreign,
            s.invalid,
            s.stale,
        );
        let mut err = io::stderr().lock();
        let _ = if err.is_terminal() { write!(err, "\r{line}\x1b[K") } else { writeln!(err, "{line}") };
    }
}
