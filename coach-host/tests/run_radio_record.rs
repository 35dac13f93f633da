//! `coach run --radio serial:PTY --record FILE` as a process, with firmware-sim's base station on
//! the other end of the pseudo-terminal and a fake FIRASim vision sender on loopback: the frames
//! the station decodes and applies are, in order, the radio frames the recording holds (frame
//! commands and stops between frames alike), and `coach replay FILE --check` passes on it.
//!
//! Each frame is sent once the station has applied a frame since the last one (lockstep on the
//! station's events, no sleeps), so the link's queue never overflows.

use std::net::UdpSocket;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{self, Receiver};
use std::time::{Duration, Instant};

use coach_core::wire::{CommandFrame, FLAG_STOP, FrameDecoder, WireMessage};
use coach_host::recording::{FrameRecord, Recording};
use coach_host::run::bench::fake_environment;
use coach_host::run::record::RunEvent;
use firmware_sim::StationConfig;
use firmware_sim::harness::{self, AppliedCommand, Harness, HarnessEvent, MonotonicClock, PtyEndpoint};
use prost::Message;

const COACH: &str = env!("CARGO_BIN_EXE_coach");
const FRAMES: u32 = 30;
/// Long enough never to trip on a loaded 2-core machine.
const PATIENCE: Duration = Duration::from_secs(10);

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("run_radio_record");
    std::fs::create_dir_all(&dir).expect("scratch directory");
    dir.join(name)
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

/// The one command frame `bytes` (delimiter included) hold, read as a station reads the wire.
fn decode(bytes: &[u8]) -> CommandFrame {
    let mut frames = Vec::new();
    FrameDecoder::<64>::new().feed::<CommandFrame>(bytes, |f| frames.push(f.expect("recorded bytes decode")));
    assert_eq!(frames.len(), 1, "one frame in {bytes:02x?}");
    frames[0]
}

fn wait(child: &mut Child, limit: Duration) -> std::process::ExitStatus {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            panic!("coach run ran on for more than {limit:?} after SIGTERM");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Every radio frame a recording holds, in the order the loop sent them: the stops sent between
/// frames (events on the next record), then the record's own command.
fn recorded_radio(frames: &[FrameRecord]) -> Vec<Vec<u8>> {
    let mut radio = Vec::new();
    for f in frames {
        for e in &f.events {
            if let Ok(RunEvent::Stop { radio: bytes, .. }) = serde_json::from_str::<RunEvent>(&e.json) {
                radio.push(bytes);
            }
        }
        for t in &f.teams {
            let rebuilt = CommandFrame::from_wheel_speeds(t.seq, &t.wheels, 0).encode_vec().to_vec();
            assert_eq!(t.radio, rebuilt, "frame {}: the bytes are the command's own", f.frame);
            radio.push(t.radio.clone());
        }
    }
    radio
}

#[test]
fn the_station_applies_exactly_the_recorded_radio_frames_and_the_recording_checks() {
    let endpoint = PtyEndpoint::open().expect("a pseudo-terminal pair");
    let device = endpoint.device().display().to_string();
    let mut station = Harness::new(StationConfig::default(), MonotonicClock::new());
    let (tx, events) = mpsc::channel();
    station.on_event(move |e| {
        let _ = tx.send(*e);
    });
    let station = harness::spawn(endpoint, station).expect("serve the station");

    let vision = UdpSocket::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
    let path = scratch("run.rec");
    let _ = std::fs::remove_file(&path);
    let mut child = Command::new(COACH)
        .args(["run", "--vision", &format!("firasim://127.0.0.1:{vision}"), "--radio", &format!("serial:{device}")])
        .args(["--record", &path.display().to_string()])
        .args(["--team", "blue", "--policy", "balanced", "--duration", "60", "--quiet"])
        .env("RUST_LOG", "warn")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the coach binary runs");

    let mut applied = Vec::new();
    // Before vision comes the loop stops the robots (vision lost): its socket is bound by then.
    applied.push(next_applied(&events, Instant::now() + PATIENCE * 2).expect("a first stop on the radio"));
    let sender = UdpSocket::bind("127.0.0.1:0").unwrap();
    for i in 1..=FRAMES {
        sender.send_to(&fake_environment(i).encode_to_vec(), ("127.0.0.1", vision)).unwrap();
        applied.push(next_applied(&events, Instant::now() + PATIENCE).expect("the station applies a frame"));
    }
    Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap();
    let status = wait(&mut child, PATIENCE);
    let mut stderr = String::new();
    std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut stderr).unwrap();
    assert!(status.success(), "{status:?}: {stderr}");
    assert!(stderr.contains(&format!("coach run: {FRAMES} frames, 0 skipped")), "{stderr}");

    let (_, frames, _) = Recording::open(&path).unwrap().read_all().unwrap();
    let radio = recorded_radio(&frames);
    let deadline = Instant::now() + PATIENCE;
    // The link's own close sends one more stop, after the recording has ended.
    while applied.len() < radio.len() + 1 {
        let Some(a) = next_applied(&events, deadline) else { break };
        applied.push(a);
    }
    let stats = station.close().expect("the station closes");
    assert_eq!((stats.rejected(), stats.seq_gaps), (0, 0), "{stats:?}");

    assert!(radio.len() > FRAMES as usize, "{FRAMES} commands and the stops around them: {}", radio.len());
    assert_eq!(applied.len(), radio.len() + 1, "every recorded frame reached the station, and the close's stop");
    for (k, (bytes, got)) in radio.iter().zip(&applied).enumerate() {
        let frame = decode(bytes);
        let want = (frame.seq, frame.wheel_speeds(), frame.flags & FLAG_STOP != 0);
        assert_eq!((got.seq, got.wheels, got.stop), want, "radio frame {k}");
    }
    let seqs: Vec<u16> = applied.iter().map(|a| a.seq).collect();
    assert!(seqs.windows(2).all(|w| w[1] == w[0].wrapping_add(1)), "the link numbers every frame: {seqs:?}");
    assert!(radio.iter().rev().take(3).all(|b| decode(b).flags & FLAG_STOP != 0), "the run ends with stop frames");
    assert!(applied.last().unwrap().stop, "the link's close stops the robots");

    let check = Command::new(COACH).args(["replay", &path.display().to_string(), "--check"]).output().unwrap();
    assert!(
        check.status.success(),
        "coach replay --check: {}{}",
        String::from_utf8_lossy(&check.stdout),
        String::from_utf8_lossy(&check.stderr)
    );
}
