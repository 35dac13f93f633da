//! The deployment loop of `coach run`: FIRASim vision and VSSReferee calls in, wheel commands out.
//!
//! One thread does everything, in the order a frame needs it: read a vision datagram (waiting at
//! most [`POLL`]), validate it into coach-core's [`World`](coach_core::world::World) in the team
//! frame (through coach-core's vision hold, which stands in for a ball or robot missing for up to
//! 100 ms), tick coach-core's coach loop, and send the commands at once. Before each vision datagram
//! is handled, and while none comes, it drains the referee socket (so a call that came first
//! applies to the frame), and it ticks the coach's idle path so that 100 ms without valid vision
//! stops the robots. Only a planning team's planning runs elsewhere: on a thread of its own,
//! started four frames before each decision ([`crate::team::planning`]).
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

mod output;
mod referee_calls;
mod vision_frame;

use std::io::{self, IsTerminal, Write};
use std::net::{Ipv4Addr, SocketAddr, SocketAddrV4, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use coach_core::field::Side;
use coach_core::side_witness::SideWitness;
use coach_core::vision_hold::VisionHold;
use coach_core::world::TeamColor;
use tracing::info;

use super::frame_sink::{FrameSink, StopCause, StopSent};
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
    /// Frames that became commands with a missing ball or robot stood in for by the vision hold.
    pub held_frames: u64,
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
    /// Stands in for a ball or robot missing from a frame, for a few frames.
    hold: VisionHold,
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

impl Runner {
    /// Opens the sockets; nothing is sent yet. A planning team plans on a thread of its own
    /// ([`Team::plan_in_background`], waiting at most [`crate::team::PLAN_WAIT`] for a plan).
    pub fn bind(settings: RunSettings, mut coach: Team, output: Box<dyn CommandOutput>) -> Result<Runner, RunError> {
        coach.plan_in_background(crate::team::PLAN_WAIT);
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
            hold: VisionHold::default(),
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
            match socket::recv_waiting(&self.vision, &mut buf) {
                Ok(Some(n)) => {
                    let received = Instant::now();
                    // A call that came while we waited for this frame applies to it.
                    self.poll_referee(&mut call_buf)?;
                    if let Some(bytes) = buf.get(..n) {
                        self.on_vision(bytes, received);
                    }
                }
                Ok(None) => {}
                Err(cause) => return Err(RunError::Read { what: "vision", cause }),
            }
            self.check_idle();
            self.print_status();
        }
    }

    fn now_us(&self, at: Instant) -> u64 {
        u64::try_from(at.saturating_duration_since(self.started).as_micros()).unwrap_or(u64::MAX)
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
