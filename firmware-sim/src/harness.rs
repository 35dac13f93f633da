//! The host harness (feature `harness`, std): the [`BaseStation`] behind a pseudo-terminal, so that
//! `coach` talks to it exactly as to a real USB-serial radio.
//!
//! - [`Harness`] is the logic: bytes in, reply bytes out, and a [`HarnessEvent`] for every command
//!   applied and every watchdog trip, handed to the listeners registered with
//!   [`Harness::on_event`] (a simulator can drive its robots from them). Time comes from a
//!   [`Clock`]: [`MonotonicClock`] for real runs, [`ManualClock`] for tests that never sleep.
//! - [`PtyEndpoint`] is a pseudo-terminal pair: the harness keeps the master side, the radio link
//!   opens the slave device, which [`PtyEndpoint::publish`] can make reachable at a fixed path
//!   (a symlink, re-pointed atomically, so a test can "plug the radio back in" at the same path).
//! - [`spawn`] serves a harness on an endpoint in its own thread; [`HarnessHandle::close`] stops
//!   it and closes the pseudo-terminal, which to the link looks like the radio being unplugged.
//!
//! Every frame is fed to the station one byte at a time, so each applied command is reported with
//! its own sequence number and wheel speeds even when several frames arrive in one read.
//!
//! ```
//! use firmware_sim::harness::{Harness, HarnessEvent, ManualClock};
//! use coach_core::robot::WheelSpeeds;
//! use coach_core::wire::{CommandFrame, WireMessage};
//! let clock = ManualClock::default();
//! let mut harness = Harness::new(Default::default(), clock.clone());
//! let (tx, rx) = std::sync::mpsc::channel();
//! harness.on_event(move |e| { let _ = tx.send(*e); });
//! let speeds = [WheelSpeeds { left: 2.0, right: -2.0 }; 3];
//! let mut replies = Vec::new();
//! harness.receive(&CommandFrame::from_wheel_speeds(9, &speeds, 0).encode_vec(), &mut replies);
//! assert!(matches!(rx.try_recv(), Ok(HarnessEvent::Applied(a)) if a.seq == 9 && a.wheels == speeds));
//! clock.advance_us(150_000);
//! assert_eq!(harness.poll(), [WheelSpeeds::STOP; 3]);
//! assert!(matches!(rx.try_recv(), Ok(HarnessEvent::WatchdogTripped { at_us: 150_000 })));
//! ```

use std::boxed::Box;
use std::io::{self, Read, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};
use std::vec::Vec;

use coach_core::robot::WheelSpeeds;
use serialport::{SerialPort, TTYPort};

use crate::{BaseStation, StationConfig, StationStats};

/// Where the harness reads the time, µs from any origin.
pub trait Clock: Send {
    /// The time now, µs.
    fn now_us(&self) -> u64;
}

/// The real monotonic clock, µs since it was made.
#[derive(Clone, Copy, Debug)]
pub struct MonotonicClock {
    origin: Instant,
}

impl MonotonicClock {
    /// A clock reading 0 now.
    pub fn new() -> Self {
        MonotonicClock { origin: Instant::now() }
    }
}

impl Default for MonotonicClock {
    fn default() -> Self {
        Self::new()
    }
}

impl Clock for MonotonicClock {
    fn now_us(&self) -> u64 {
        u64::try_from(self.origin.elapsed().as_micros()).unwrap_or(u64::MAX)
    }
}

/// A clock moved by hand; clones share one time, so a test keeps one and gives one to the harness.
#[derive(Clone, Debug, Default)]
pub struct ManualClock(Arc<AtomicU64>);

impl ManualClock {
    /// Sets the time, µs.
    pub fn set_us(&self, now_us: u64) {
        self.0.store(now_us, Ordering::SeqCst);
    }

    /// Moves the time forward by `us`.
    pub fn advance_us(&self, us: u64) {
        self.0.fetch_add(us, Ordering::SeqCst);
    }
}

impl Clock for ManualClock {
    fn now_us(&self) -> u64 {
        self.0.load(Ordering::SeqCst)
    }
}

/// A command frame the station applied.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AppliedCommand {
    /// The frame's sequence number.
    pub seq: u16,
    /// The wheel speeds robots 0, 1 and 2 now run (zeros for a stop frame).
    pub wheels: [WheelSpeeds; 3],
    /// The frame carried `FLAG_STOP`.
    pub stop: bool,
    /// When it was applied, by the harness clock, µs.
    pub at_us: u64,
}

/// What the harness reports to its listeners.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum HarnessEvent {
    /// A valid command frame was applied and acknowledged.
    Applied(AppliedCommand),
    /// No valid frame arrived for longer than the watchdog timeout: the motors stopped.
    WatchdogTripped {
        /// When the trip was seen, by the harness clock, µs.
        at_us: u64,
    },
}

type Listener = Box<dyn FnMut(&HarnessEvent) + Send>;

/// The base station with a clock and event listeners: see the [module docs](self).
pub struct Harness {
    station: BaseStation,
    clock: Box<dyn Clock>,
    listeners: Vec<Listener>,
    trips_reported: u32,
    stops_reported: u32,
}

impl Harness {
    /// A harness over a fresh station, reading time from `clock`.
    pub fn new(config: StationConfig, clock: impl Clock + 'static) -> Self {
        Harness {
            station: BaseStation::new(config),
            clock: Box::new(clock),
            listeners: Vec::new(),
            trips_reported: 0,
            stops_reported: 0,
        }
    }

    /// Calls `listener` with every event from now on, in order, on the thread serving the harness.
    pub fn on_event(&mut self, listener: impl FnMut(&HarnessEvent) + Send + 'static) {
        self.listeners.push(Box::new(listener));
    }

    /// Takes bytes received on the serial line and appends the reply bytes to send back.
    pub fn receive(&mut self, bytes: &[u8], replies: &mut Vec<u8>) {
        let now_us = self.clock.now_us();
        for byte in bytes {
            let mut applied = false;
            self.station.receive(now_us, core::slice::from_ref(byte), &mut |reply: &[u8]| {
                replies.extend_from_slice(reply);
                applied = true;
            });
            if !applied {
                continue;
            }
            // A frame arriving after a long silence trips the watchdog and clears it at once.
            self.report_trips(now_us);
            let stats = self.station.stats();
            let Some(seq) = stats.last_seq else { continue };
            let wheels = self.station.poll(now_us);
            let stop = stats.stops > self.stops_reported;
            self.stops_reported = stats.stops;
            self.emit(HarnessEvent::Applied(AppliedCommand { seq, wheels, stop, at_us: now_us }));
        }
    }

    /// The wheel speeds to run now (zeros once the watchdog has tripped); reports a new trip.
    pub fn poll(&mut self) -> [WheelSpeeds; 3] {
        let now_us = self.clock.now_us();
        let wheels = self.station.poll(now_us);
        self.report_trips(now_us);
        wheels
    }

    /// The station's counters.
    pub fn stats(&self) -> StationStats {
        self.station.stats()
    }

    fn report_trips(&mut self, now_us: u64) {
        let trips = self.station.stats().watchdog_trips;
        while self.trips_reported < trips {
            self.trips_reported += 1;
            self.emit(HarnessEvent::WatchdogTripped { at_us: now_us });
        }
    }

    fn emit(&mut self, event: HarnessEvent) {
        for listener in &mut self.listeners {
            listener(&event);
        }
    }
}

/// Why the harness could not serve.
#[derive(Debug, thiserror::Error)]
pub enum HarnessError {
    /// The pseudo-terminal pair could not be made or set up.
    #[error("pseudo-terminal: {0}")]
    Pty(serialport::Error),
    /// The slave device could not be published at the path.
    #[error("cannot publish the pseudo-terminal at {path}: {cause}")]
    Publish {
        /// Where the symlink was to go.
        path: PathBuf,
        /// What the file system said.
        cause: io::Error,
    },
    /// Reading or writing the pseudo-terminal failed.
    #[error("pseudo-terminal I/O: {0}")]
    Io(io::Error),
}

impl From<serialport::Error> for HarnessError {
    fn from(e: serialport::Error) -> HarnessError {
        HarnessError::Pty(e)
    }
}

impl From<io::Error> for HarnessError {
    fn from(e: io::Error) -> HarnessError {
        HarnessError::Io(e)
    }
}

/// How long a read of the pseudo-terminal waits for bytes: the watchdog's resolution.
const READ_WAIT: Duration = Duration::from_millis(1);
/// How long writing replies may wait for a link that does not read them before they are dropped.
const WRITE_WAIT: Duration = Duration::from_millis(5);

/// A pseudo-terminal pair: the harness's side (master) and the device the radio link opens.
///
/// It keeps the slave side open too, so that a link closing and reopening the device never makes
/// the master side hang up. Dropping it closes both: the link sees its port vanish.
pub struct PtyEndpoint {
    master: TTYPort,
    _slave: TTYPort,
    device: PathBuf,
    published: Option<PathBuf>,
}

impl PtyEndpoint {
    /// A new pseudo-terminal pair in raw mode.
    pub fn open() -> Result<Self, HarnessError> {
        let (master, slave) = TTYPort::pair()?;
        set_nonblocking(&master)?;
        let device = slave.name().map(PathBuf::from).ok_or_else(|| {
            HarnessError::Pty(serialport::Error::new(serialport::ErrorKind::NoDevice, "pty slave has no name"))
        })?;
        Ok(PtyEndpoint { master, _slave: slave, device, published: None })
    }

    /// The device the link opens, e.g. `/dev/pts/3`.
    pub fn device(&self) -> &Path {
        &self.device
    }

    /// Makes the device reachable at `path` too: a symlink, replacing whatever is there at once
    /// (a link opening `path` meanwhile sees the old target or the new one, never nothing).
    pub fn publish(&mut self, path: &Path) -> Result<(), HarnessError> {
        let publish_error = |cause| HarnessError::Publish { path: path.to_path_buf(), cause };
        let name = path.file_name().ok_or_else(|| publish_error(io::Error::other("the path has no file name")))?;
        let mut tmp_name = std::ffi::OsString::from(".");
        tmp_name.push(name);
        tmp_name.push(std::format!(".{}.tmp", std::process::id()));
        let tmp = path.with_file_name(tmp_name);
        let _ = std::fs::remove_file(&tmp);
        std::os::unix::fs::symlink(&self.device, &tmp).map_err(publish_error)?;
        std::fs::rename(&tmp, path).map_err(publish_error)?;
        self.published = Some(path.to_path_buf());
        Ok(())
    }
}

impl Drop for PtyEndpoint {
    fn drop(&mut self) {
        // Only our own symlink: another endpoint may have re-pointed it since.
        if let Some(path) = &self.published
            && std::fs::read_link(path).is_ok_and(|target| target == self.device)
        {
            let _ = std::fs::remove_file(path);
        }
    }
}

/// Serves `harness` on the endpoint's master side until `stop` is set or `until` passes:
/// received bytes in, replies out, and a watchdog check at least every millisecond.
///
/// Replies the link does not read within a few milliseconds are dropped, as a radio would.
pub fn serve(
    endpoint: &mut PtyEndpoint,
    harness: &mut Harness,
    stop: &AtomicBool,
    until: Option<Instant>,
) -> Result<(), HarnessError> {
    let mut buf = [0u8; 512];
    let mut replies = Vec::with_capacity(64);
    while !stop.load(Ordering::Relaxed) && until.is_none_or(|t| Instant::now() < t) {
        endpoint.master.set_timeout(READ_WAIT)?;
        match endpoint.master.read(&mut buf) {
            Ok(n) => harness.receive(buf.get(..n).unwrap_or_default(), &mut replies),
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::TimedOut | io::ErrorKind::WouldBlock | io::ErrorKind::Interrupted
                ) => {}
            Err(e) => return Err(HarnessError::Io(e)),
        }
        if !replies.is_empty() {
            write_within(&mut endpoint.master, &replies, WRITE_WAIT)?;
            replies.clear();
        }
        harness.poll();
    }
    Ok(())
}

/// Puts the master side in non-blocking mode, so that replies to a link that stops reading them
/// are dropped after [`WRITE_WAIT`] instead of blocking the harness (and its watchdog) for ever.
fn set_nonblocking(port: &TTYPort) -> io::Result<()> {
    use nix::fcntl::{FcntlArg, OFlag, fcntl};
    use std::os::fd::AsRawFd;
    let fd = port.as_raw_fd();
    let flags = fcntl(fd, FcntlArg::F_GETFL)?;
    fcntl(fd, FcntlArg::F_SETFL(OFlag::from_bits_truncate(flags) | OFlag::O_NONBLOCK))?;
    Ok(())
}

/// Writes `bytes` within `limit`; what does not go out in time is dropped, as a radio would.
fn write_within(port: &mut TTYPort, mut bytes: &[u8], limit: Duration) -> Result<(), HarnessError> {
    let deadline = Instant::now() + limit;
    while !bytes.is_empty() {
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return Ok(());
        }
        port.set_timeout(left)?;
        match port.write(bytes) {
            Ok(0) => return Ok(()),
            Ok(n) => bytes = bytes.get(n..).unwrap_or_default(),
            Err(e) if matches!(e.kind(), io::ErrorKind::TimedOut) => return Ok(()),
            Err(e) if matches!(e.kind(), io::ErrorKind::WouldBlock | io::ErrorKind::Interrupted) => {
                std::thread::yield_now();
            }
            Err(e) => return Err(HarnessError::Io(e)),
        }
    }
    Ok(())
}

/// A harness served in its own thread; see [`spawn`].
pub struct HarnessHandle {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<Result<StationStats, HarnessError>>>,
    device: PathBuf,
}

/// Serves `harness` on `endpoint` in a new thread until the handle is closed or dropped.
pub fn spawn(mut endpoint: PtyEndpoint, mut harness: Harness) -> io::Result<HarnessHandle> {
    let stop = Arc::new(AtomicBool::new(false));
    let device = endpoint.device().to_path_buf();
    let flag = Arc::clone(&stop);
    let thread = std::thread::Builder::new().name("firmware-sim".into()).spawn(move || {
        serve(&mut endpoint, &mut harness, &flag, None)?;
        Ok(harness.stats())
    })?;
    Ok(HarnessHandle { stop, thread: Some(thread), device })
}

impl HarnessHandle {
    /// The device the link opens.
    pub fn device(&self) -> &Path {
        &self.device
    }

    /// Stops serving and closes the pseudo-terminal (to the link, the radio is unplugged);
    /// returns the station's final counters.
    pub fn close(mut self) -> Result<StationStats, HarnessError> {
        self.stop.store(true, Ordering::Relaxed);
        match self.thread.take().map(JoinHandle::join) {
            Some(Ok(result)) => result,
            Some(Err(_)) => Err(HarnessError::Io(io::Error::other("the harness thread panicked"))),
            None => Err(HarnessError::Io(io::Error::other("the harness was already closed"))),
        }
    }
}

impl Drop for HarnessHandle {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}
