//! The serial loop end to end over pseudo-terminal pairs: coach-host's `RadioLink` on one side,
//! firmware-sim's harness (the base station firmware logic) on the other.
//!
//! Waits are on channels with generous deadlines, never fixed sleeps; the watchdog runs on a
//! manual clock.

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::mpsc::{self, Receiver};
use std::time::{Duration, Instant};

use coach_core::robot::WheelSpeeds;
use coach_core::wire::{CommandFrame, WireMessage};
use coach_host::radio::fault::FaultConfig;
use coach_host::radio::{LinkConfig, LinkState, RadioAddress, RadioLink};
use firmware_sim::StationConfig;
use firmware_sim::harness::{
    self, AppliedCommand, Harness, HarnessEvent, HarnessHandle, ManualClock, MonotonicClock, PtyEndpoint,
};

/// Long enough never to trip on a loaded 2-core machine.
const PATIENCE: Duration = Duration::from_secs(10);

fn wheels(k: u16) -> [WheelSpeeds; 3] {
    let v = f32::from(k % 600) / 20.0;
    [WheelSpeeds { left: v, right: -v }, WheelSpeeds { left: 0.5, right: v }, WheelSpeeds { left: -v, right: 1.25 }]
}

/// What the firmware should apply for `wheels`: the fixed-point round trip.
fn on_the_wire(wheels: &[WheelSpeeds; 3]) -> [WheelSpeeds; 3] {
    CommandFrame::from_wheel_speeds(0, wheels, 0).wheel_speeds()
}

/// A harness on a fresh pseudo-terminal, its events on a channel.
fn serve(
    clock: impl harness::Clock + 'static,
    publish_at: Option<&PathBuf>,
) -> (HarnessHandle, Receiver<HarnessEvent>) {
    let mut endpoint = PtyEndpoint::open().expect("a pseudo-terminal pair");
    if let Some(path) = publish_at {
        endpoint.publish(path).expect("publish the pty");
    }
    let mut harness = Harness::new(StationConfig::default(), clock);
    let (tx, rx) = mpsc::channel();
    harness.on_event(move |e| {
        let _ = tx.send(*e);
    });
    (harness::spawn(endpoint, harness).expect("serve the harness"), rx)
}

fn next_applied(events: &Receiver<HarnessEvent>, deadline: Instant) -> Option<AppliedCommand> {
    loop {
        match events.recv_timeout(deadline.saturating_duration_since(Instant::now())) {
            Ok(HarnessEvent::Applied(a)) => return Some(a),
            Ok(HarnessEvent::WatchdogTripped { .. }) => {}
            Err(_) => return None,
        }
    }
}

fn wait_for(link: &RadioLink, what: &str, cond: impl Fn(&coach_host::radio::LinkStats) -> bool) {
    let deadline = Instant::now() + PATIENCE;
    while !cond(&link.stats()) {
        assert!(Instant::now() < deadline, "timed out waiting for {what}: {:?}", link.stats());
        std::thread::yield_now();
    }
}

fn scratch_dir(name: &str) -> PathBuf {
    // Under the target directory, not /tmp: the tests leave their pseudo-terminal links there.
    let dir =
        std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("serial-loop-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

#[test]
fn commands_arrive_in_order_with_their_wheel_speeds_and_are_acknowledged() {
    let (served, events) = serve(MonotonicClock::new(), None);
    let address = RadioAddress::new(served.device(), 115_200);
    let link = RadioLink::open(&address, LinkConfig { channel_capacity: 512, ..LinkConfig::default() }).unwrap();
    // A burst, all in flight at once: fewer than MAX_IN_FLIGHT, or the oldest count as lost.
    const N: u16 = 200;
    for k in 0..N {
        assert_eq!(link.send(&wheels(k)), k);
    }
    let deadline = Instant::now() + PATIENCE;
    for k in 0..N {
        let a = next_applied(&events, deadline).unwrap_or_else(|| panic!("command {k} never applied"));
        assert_eq!((a.seq, a.wheels, a.stop), (k, on_the_wire(&wheels(k)), false));
    }
    wait_for(&link, "every acknowledgement", |s| s.frames_acked == u64::from(N));
    let stats = link.stats();
    assert_eq!((stats.last_ack, stats.frames_lost, stats.dropped_full), (Some(N - 1), 0, 0));
    assert_eq!((stats.state, stats.quality, stats.battery_mv), (LinkState::Connected, 1.0, Some(7400)));
    assert!(stats.rtt_mean_us.is_some_and(|rtt| rtt > 0.0));
    let stop_seq = link.stop();
    let a = next_applied(&events, Instant::now() + PATIENCE).expect("the stop frame");
    assert_eq!((a.seq, a.stop, a.wheels), (stop_seq, true, [WheelSpeeds::STOP; 3]));
    let closed = link.close().unwrap();
    assert_eq!(closed.state, LinkState::Closed);
    let a = next_applied(&events, Instant::now() + PATIENCE).expect("close sends a stop frame");
    assert_eq!((a.seq, a.stop), (stop_seq + 1, true));
    let station = served.close().unwrap();
    assert_eq!((station.frames_applied, station.seq_gaps, station.rejected()), (u32::from(N) + 2, 0, 0));
}

#[test]
fn injected_faults_are_rejected_never_applied_and_no_clean_frame_is_lost() {
    let (served, events) = serve(MonotonicClock::new(), None);
    let address = RadioAddress::new(served.device(), 115_200);
    let noisy = |seed| FaultConfig { seed, bit_flip: 0.01, drop: 0.01, duplicate: 0.01, max_chunk: 7 };
    let config = LinkConfig {
        channel_capacity: 1024,
        write_faults: Some(noisy(11)),
        read_faults: Some(noisy(12)),
        ..LinkConfig::default()
    };
    let link = RadioLink::open(&address, config).unwrap();
    const N: u16 = 800;
    for k in 0..N {
        link.send(&wheels(k));
    }
    wait_for(&link, "every frame written", |s| s.frames_sent == u64::from(N));
    let faulted = link.faulted_seqs();
    let clean: Vec<u16> = (0..N).filter(|k| !faulted.contains(k)).collect();
    assert!(faulted.len() > 50 && clean.len() > 300, "{} faulted of {N}", faulted.len());
    let mut applied: HashMap<u16, u32> = HashMap::new();
    let deadline = Instant::now() + PATIENCE;
    while !clean.iter().all(|k| applied.contains_key(k)) {
        let a = next_applied(&events, deadline).expect("a clean frame was lost");
        assert!(a.seq < N, "applied a frame never sent: {a:?}");
        assert_eq!(a.wheels, on_the_wire(&wheels(a.seq)), "applied a corrupted frame");
        *applied.entry(a.seq).or_default() += 1;
    }
    assert!(applied.values().all(|&n| n == 1), "a frame was applied twice");
    let stats = link.close().unwrap();
    let station = served.close().unwrap();
    // Some altered frames still arrive whole (a dropped or doubled leading delimiter).
    let damaged = u32::from(N) - applied.len() as u32;
    assert!(damaged > 30, "only {damaged} frames damaged");
    assert!(station.rejected() >= damaged / 2, "{} rejected for {damaged} damaged frames", station.rejected());
    assert_eq!(stats.frames_faulted, faulted.len() as u64);
    assert!(stats.reply_errors() > 0 && stats.frames_lost > 0, "reply faults not counted: {stats:?}");
}

#[test]
fn the_watchdog_stops_the_motors_100_ms_after_the_last_frame() {
    let clock = ManualClock::default();
    let (served, events) = serve(clock.clone(), None);
    let link = RadioLink::open(&RadioAddress::new(served.device(), 1_000_000), LinkConfig::default()).unwrap();
    let mut last_us = 0;
    for k in 0..6u16 {
        clock.set_us(u64::from(k) * 16_667);
        link.send(&wheels(k + 100));
        let a = next_applied(&events, Instant::now() + PATIENCE).expect("applied");
        assert_eq!(a.seq, k);
        last_us = a.at_us;
    }
    assert_eq!(last_us, 5 * 16_667);
    clock.set_us(last_us + 100_000);
    clock.set_us(last_us + 100_001);
    let tripped = match events.recv_timeout(PATIENCE).expect("the watchdog must trip") {
        HarnessEvent::WatchdogTripped { at_us } => at_us,
        other => panic!("unexpected {other:?}"),
    };
    assert_eq!(tripped, last_us + 100_001, "the motors stop 100 ms after the last frame, no later");
    let closed = link.close().unwrap();
    let station = served.close().unwrap();
    assert_eq!((station.watchdog_trips, closed.state), (1, LinkState::Closed));

    // The station's own clock-driven view, with no pty: running at 100 ms, stopped just after.
    let clock = ManualClock::default();
    let mut harness = Harness::new(StationConfig::default(), clock.clone());
    let mut replies = Vec::new();
    harness.receive(&CommandFrame::from_wheel_speeds(1, &wheels(7), 0).encode_vec(), &mut replies);
    clock.set_us(100_000);
    assert_eq!(harness.poll(), on_the_wire(&wheels(7)));
    clock.set_us(100_001);
    assert_eq!(harness.poll(), [WheelSpeeds::STOP; 3]);
}

#[test]
fn unplugging_the_radio_keeps_the_sender_going_and_it_reconnects_at_the_same_path() {
    let dir = scratch_dir("unplug");
    let path = dir.join("radio");
    let (first, events) = serve(MonotonicClock::new(), Some(&path));
    let config = LinkConfig {
        backoff_initial: Duration::from_millis(5),
        backoff_max: Duration::from_millis(40),
        ..LinkConfig::default()
    };
    let link = RadioLink::open(&RadioAddress::new(&path, 115_200), config).unwrap();
    link.send(&wheels(1));
    assert!(next_applied(&events, Instant::now() + PATIENCE).is_some());
    first.close().unwrap();

    let deadline = Instant::now() + PATIENCE;
    let mut slowest_send = Duration::ZERO;
    while link.stats().state == LinkState::Connected {
        assert!(Instant::now() < deadline, "the link never noticed the unplug");
        let t = Instant::now();
        link.send(&wheels(2));
        slowest_send = slowest_send.max(t.elapsed());
        std::thread::yield_now();
    }
    let stats = link.stats();
    assert!(matches!(stats.state, LinkState::Disconnected | LinkState::Reconnecting), "{stats:?}");
    assert_eq!(stats.disconnects, 1);

    let (second, events) = serve(MonotonicClock::new(), Some(&path));
    let mut flowing = Vec::new();
    let deadline = Instant::now() + PATIENCE;
    while flowing.len() < 5 {
        assert!(Instant::now() < deadline, "no command after the radio came back: {:?}", link.stats());
        let t = Instant::now();
        let seq = link.send(&wheels(3));
        slowest_send = slowest_send.max(t.elapsed());
        if let Ok(HarnessEvent::Applied(a)) = events.recv_timeout(Duration::from_millis(2)) {
            assert_eq!(a.wheels, on_the_wire(&wheels(3)));
            assert!(a.seq <= seq);
            flowing.push(a.seq);
        }
    }
    assert!(flowing.windows(2).all(|w| w[0] < w[1]), "{flowing:?}");
    let stats = link.close().unwrap();
    assert_eq!((stats.disconnects, stats.reconnects), (1, 1));
    assert!(stats.dropped_disconnected > 0);
    assert!(slowest_send < Duration::from_millis(100), "send blocked for {slowest_send:?}");
    drop(second);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_stuck_port_fills_the_channel_which_drops_the_oldest_and_counts_it() {
    // Nobody reads the pseudo-terminal: once its buffer is full, every write times out.
    let endpoint = PtyEndpoint::open().unwrap();
    let address = RadioAddress::new(endpoint.device(), 115_200);
    let link = RadioLink::open(&address, LinkConfig::default()).unwrap();
    let deadline = Instant::now() + PATIENCE;
    let mut slowest_send = Duration::ZERO;
    let mut sent = 0u64;
    let mut send = |k: u64| {
        let t = Instant::now();
        link.send(&wheels(k as u16));
        slowest_send = slowest_send.max(t.elapsed());
        sent += 1;
    };
    let mut k = 0;
    while link.stats().write_timeouts == 0 {
        assert!(Instant::now() < deadline, "the pty never filled: {:?}", link.stats());
        send(k);
        k += 1;
        std::thread::yield_now();
    }
    let before = link.stats().dropped_full;
    for k in 0..2_000 {
        send(k);
    }
    assert!(slowest_send < Duration::from_millis(100), "send blocked for {slowest_send:?}");
    let stats = link.close().unwrap();
    assert!(stats.dropped_full > before + 1_000, "{before} then {stats:?}");
    // Every command (close's stop frame included) was written, timed out, or dropped and counted.
    assert_eq!(stats.commands_queued, sent + 1);
    assert_eq!(stats.frames_sent + stats.dropped_full + stats.dropped_disconnected, sent + 1);
    assert!(stats.write_timeouts > 0 && stats.frames_acked == 0);
    drop(endpoint);
}

#[test]
fn bad_addresses_and_missing_ports_are_clear_errors() {
    for (address, expected) in [
        ("serial:", "names no device"),
        ("serial:/x@0", "baud rate 0 is out of range"),
        ("serial:/x@fast", "'fast' is not a baud rate"),
        ("tcp:127.0.0.1:9000", "unsupported radio scheme 'tcp:'"),
        ("/dev/ttyUSB0", "expected serial:PATH[@BAUD]"),
    ] {
        let err = address.parse::<RadioAddress>().expect_err(address).to_string();
        assert!(err.contains(expected), "{address}: {err}");
    }
    let missing = scratch_dir("missing").join("no-radio-here");
    let err = RadioLink::open(&RadioAddress::new(&missing, 115_200), LinkConfig::default()).err().unwrap();
    assert!(err.to_string().contains("cannot open the radio port serial:"), "{err}");
}
