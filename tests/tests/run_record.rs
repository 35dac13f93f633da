//! `coach run --record` in process, over loopback: a fake vision sender drives the loop with the
//! shipped DDPG model (so decisions happen), in lockstep (one command received per frame sent),
//! and the recording must replay identically through `coach replay --check`, with a HALT, a
//! change of sides and a restart in the middle too, and read back whole records when cut short.

use std::net::{SocketAddr, UdpSocket};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

use coach_core::field::Side;
use coach_core::robot::WheelSpeeds;
use coach_core::world::TeamColor;
use coach_host::net::command::FiraSimOutput;
use coach_host::net::fira::Packet;
use coach_host::net::referee::{CallKind, RefereeCall, Restart, RestartKind};
use coach_host::net::vssref::Half;
use coach_host::recording::{self, CheckOutcome, CheckSummary, Clock, FrameRecord, Recording, RecordingWriter};
use coach_host::run::bench::fake_environment;
use coach_host::run::record::{RUN_SOURCE, RunEvent, RunRecorder};
use coach_host::run::runner::{EXIT_STOPS, RunSettings, RunStats, Runner};
use coach_tests::shipped_ddpg;
use prost::Message;

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("run_record");
    std::fs::create_dir_all(&dir).expect("scratch directory");
    dir.join(name)
}

struct Session {
    stop: Arc<AtomicBool>,
    handle: Option<JoinHandle<RunStats>>,
    vision: SocketAddr,
    referee: SocketAddr,
    tx: UdpSocket,
    commands: UdpSocket,
    step: u32,
}

impl Session {
    fn start(path: &Path) -> Session {
        let commands = UdpSocket::bind("127.0.0.1:0").unwrap();
        commands.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        let placements = UdpSocket::bind("127.0.0.1:0").unwrap();
        let SocketAddr::V4(placement_addr) = placements.local_addr().unwrap() else { unreachable!() };
        let settings = RunSettings {
            team: TeamColor::Yellow,
            first_half_side: Side::Left,
            vision: "127.0.0.1:0".parse().unwrap(),
            iface: std::net::Ipv4Addr::LOCALHOST,
            referee: Some("127.0.0.1:0".parse().unwrap()),
            placements: placement_addr,
            half_secs: 300.0,
            swap_at_half: true,
            side_from_referee: true,
            duration: Some(Duration::from_secs(60)),
            status_every: None,
        };
        let spec = shipped_ddpg();
        let output = FiraSimOutput::new(commands.local_addr().unwrap(), TeamColor::Yellow).unwrap();
        let mut runner = Runner::bind(settings, spec.build(), Box::new(output)).unwrap();
        runner
            .set_recorder(Box::new(RunRecorder::create(path, TeamColor::Yellow, &spec, 0).expect("recording created")));
        let (vision, referee) = (runner.vision_addr().unwrap(), runner.referee_addr().unwrap());
        let stop = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&stop);
        let handle = std::thread::spawn(move || runner.run(&flag).expect("the loop ends cleanly"));
        Session {
            stop,
            handle: Some(handle),
            vision,
            referee,
            tx: UdpSocket::bind("127.0.0.1:0").unwrap(),
            commands,
            step: 0,
        }
    }

    fn recv_command(&self) -> bool {
        let mut buf = [0u8; 512];
        let n = self.commands.recv(&mut buf).expect("a command within 5 s");
        let cmds = Packet::decode(&buf[..n]).unwrap().cmd.unwrap().robot_commands;
        cmds.iter().any(|c| c.wheel_left != 0.0 || c.wheel_right != 0.0)
    }

    /// Sends `n` frames, each answered by one command; returns how many of them moved a robot.
    fn frames(&mut self, n: usize) -> usize {
        (0..n)
            .filter(|_| {
                self.step += 1;
                self.tx.send_to(&fake_environment(self.step).encode_to_vec(), self.vision).unwrap();
                self.recv_command()
            })
            .count()
    }

    /// Sends `n` frames with the ball resting at `(x, y)` (absolute); returns how many moved a robot.
    fn frames_with_ball(&mut self, n: usize, x: f64, y: f64) -> usize {
        (0..n)
            .filter(|_| {
                self.step += 1;
                let mut env = fake_environment(self.step);
                if let Some(ball) = env.frame.as_mut().and_then(|f| f.ball.as_mut()) {
                    (ball.x, ball.y, ball.vx, ball.vy) = (x, y, 0.0, 0.0);
                }
                self.tx.send_to(&env.encode_to_vec(), self.vision).unwrap();
                self.recv_command()
            })
            .count()
    }

    /// A referee call; those that hold play are answered by a stop at once.
    fn call(&self, kind: CallKind, half: Half) {
        let call = RefereeCall { kind, half: Some(half), timestamp: 1.0 };
        self.tx.send_to(&call.to_message().encode_to_vec(), self.referee).unwrap();
        if kind != CallKind::GameOn {
            assert!(!self.recv_command(), "{kind:?} stops the robots at once");
        }
    }

    fn finish(mut self) -> RunStats {
        self.stop.store(true, Ordering::Relaxed);
        self.handle.take().unwrap().join().unwrap()
    }
}

fn identical(path: &Path) -> CheckSummary {
    match recording::check_file(path).expect("the recording can be checked") {
        CheckOutcome::Identical(summary) => summary,
        CheckOutcome::Differs(d, _) => panic!("the replay differs: {d}"),
        CheckOutcome::Damaged(s) => panic!("the recording is damaged: {s:?}"),
    }
}

fn events(frame: &FrameRecord) -> Vec<RunEvent> {
    frame.events.iter().map(|e| serde_json::from_str(&e.json).expect("a run event")).collect()
}

#[test]
fn a_recorded_run_with_the_learned_policy_replays_identically() {
    let path = scratch("plain.rec");
    let mut session = Session::start(&path);
    assert!(session.frames(140) > 100, "the learned team moves");
    let stats = session.finish();
    let recording = Recording::open(&path).unwrap();
    let header = recording.header().clone();
    assert_eq!((header.source.as_str(), header.clock), (RUN_SOURCE, Clock::Wall));
    assert_eq!(header.teams.len(), 1);
    assert!(header.teams[0].coached && header.teams[0].model.is_some() && header.teams[0].spec.starts_with("onnx:"));
    let (_, frames, tail) = recording.read_all().unwrap();
    assert_eq!(tail, None);
    assert_eq!(frames.len() as u64, stats.frames + 1, "one record a frame, and the exit stops");
    let times: Vec<u64> = frames.iter().map(|f| f.time_us).collect();
    assert!(times.windows(2).all(|w| w[0] <= w[1]), "wall-clock times never go back");
    for (i, f) in frames[..140].iter().enumerate() {
        let team = &f.teams[0];
        assert_eq!((f.frame, team.seq, team.color), (i as u64, i as u16, TeamColor::Yellow));
        assert_eq!(team.decision.is_some(), i % 60 == 0, "a decision on frames 0, 60, 120");
    }
    let last = frames.last().unwrap();
    assert!(last.teams.is_empty());
    let exit: Vec<RunEvent> = events(last);
    assert_eq!(exit.len(), EXIT_STOPS);
    assert!(matches!(&exit[0], RunEvent::Stop { cause, seq: 140, flags: 1, .. } if cause == "exit"), "{exit:?}");

    let summary = identical(&path);
    assert_eq!((summary.frames, summary.answers, summary.decisions), (141, 140, 3));
    assert_eq!((summary.stops_between_frames, summary.held_frames), (EXIT_STOPS as u64, 0));
}

#[test]
fn a_halt_a_change_of_sides_and_a_restart_still_replay_identically() {
    let path = scratch("halt.rec");
    let mut session = Session::start(&path);
    assert!(session.frames(70) > 0);
    session.call(CallKind::Halt, Half::FirstHalf);
    assert_eq!(session.frames(20), 0, "frames under HALT give stops");
    let kickoff = Restart { kind: RestartKind::KickOff, kicker: Some(TeamColor::Blue) };
    session.call(CallKind::Restart(kickoff), Half::SecondHalf);
    assert_eq!(session.frames(10), 0, "frames while placing give stops");
    session.call(CallKind::GameOn, Half::SecondHalf);
    assert!(session.frames(70) > 0, "play resumes");
    session.finish();

    let (_, frames, _) = Recording::open(&path).unwrap().read_all().unwrap();
    let halt = events(&frames[70]);
    assert!(matches!(&halt[0], RunEvent::Referee { command, reset: false, .. } if command == "HALT"), "{halt:?}");
    assert!(matches!(&halt[1], RunEvent::Stop { cause, seq: 70, .. } if cause == "halt"), "{halt:?}");
    assert!(matches!(&halt[2], RunEvent::Held { .. }), "{halt:?}");
    assert_eq!(frames[70].teams[0].seq, 71, "the stop between frames took number 70");
    assert_eq!(frames[70].teams[0].wheels, [WheelSpeeds::STOP; 3], "stops were sent under HALT");
    let restart = events(&frames[90]);
    assert!(
        matches!(&restart[0], RunEvent::Referee { command, reset: true, side: Side::Right, placement: Some(_), .. } if command == "KICKOFF"),
        "{restart:?}"
    );
    assert_eq!(frames[90].teams[0].side, Side::Right);
    assert!(frames[90].teams[0].decision.is_some(), "the reset coach decides again at once");

    let summary = identical(&path);
    assert_eq!((summary.answers, summary.held_frames, summary.resets, summary.unchecked_placements), (170, 30, 1, 1));
    assert_eq!(summary.stops_between_frames, 2 + EXIT_STOPS as u64);

    let mut header = Recording::open(&path).unwrap().header().clone();
    let mut tampered = frames.clone();
    let Some(RunEvent::Held { coach_wheel_bits, .. }) = events(&tampered[75]).pop() else { panic!("a held frame") };
    let mut bits = coach_wheel_bits;
    bits[1][0] ^= 1;
    let event = RunEvent::Held { play: "Halted".into(), coach_wheels: [[0.0; 2]; 3], coach_wheel_bits: bits };
    tampered[75].events =
        vec![recording::RefereeEventRecord { time_s: 0.0, json: serde_json::to_string(&event).unwrap() }];
    header.source = "tampered".into();
    let mut writer = RecordingWriter::new(Vec::new(), &header).unwrap();
    for f in &tampered {
        writer.write_frame(f).unwrap();
    }
    match recording::check(Recording::from_reader(&writer.into_inner()[..]).unwrap()).unwrap() {
        CheckOutcome::Differs(d, _) => {
            assert_eq!(d.frame, 75);
            assert!(d.what.contains("robot 1 (play held)"), "{d}");
        }
        other => panic!("a changed held command must be found: {other:?}"),
    }
}

#[test]
fn a_change_of_sides_shown_by_the_referee_ball_placement_replays_identically() {
    let path = scratch("side-shown.rec");
    let mut session = Session::start(&path);
    assert!(session.frames(70) > 0);
    let penalty = Restart { kind: RestartKind::PenaltyKick, kicker: Some(TeamColor::Yellow) };
    session.call(CallKind::Restart(penalty), Half::FirstHalf);
    // Our penalty's ball on the mark in front of the left goal: we attack it, so we defend the right.
    assert_eq!(session.frames_with_ball(10, -0.375, 0.0), 0, "frames while placing give stops");
    session.call(CallKind::GameOn, Half::FirstHalf);
    assert!(session.frames(70) > 0, "play resumes");
    let stats = session.finish();
    assert_eq!(stats.side_changes, 1);

    let (_, frames, _) = Recording::open(&path).unwrap().read_all().unwrap();
    let shown = events(&frames[72]);
    assert!(
        matches!(
            &shown[..],
            [RunEvent::SideShown { side: Side::Right, we_kick: true, placement: Some(_), .. }, RunEvent::Held { .. }]
        ),
        "{shown:?}"
    );
    assert_eq!((frames[71].teams[0].side, frames[72].teams[0].side), (Side::Left, Side::Right));
    assert!(frames[72].teams[0].decision.is_some(), "the coach started over at the change");
    let summary = identical(&path);
    assert_eq!((summary.answers, summary.resets, summary.unchecked_placements), (150, 1, 2));
}

/// Offsets of the end of every record after the preamble: the header's first.
fn record_ends(bytes: &[u8]) -> Vec<usize> {
    let (mut at, mut ends) = (10, Vec::new());
    while at + 8 <= bytes.len() {
        let len = u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
        at += 8 + len;
        ends.push(at);
    }
    assert_eq!(at, bytes.len());
    ends
}

#[test]
fn a_run_recording_cut_anywhere_reads_back_its_whole_records_and_still_checks() {
    let path = scratch("cut.rec");
    let mut session = Session::start(&path);
    session.frames(30);
    session.call(CallKind::Halt, Half::FirstHalf);
    session.frames(5);
    session.finish();
    let bytes = std::fs::read(&path).unwrap();
    let ends = record_ends(&bytes);
    let (_, all, _) = Recording::from_reader(&bytes[..]).unwrap().read_all().unwrap();
    assert_eq!(all.len(), ends.len() - 1);
    let cuts =
        (0..bytes.len()).step_by(7).chain(ends.iter().flat_map(|&e| [e - 1, e, e + 1])).filter(|&c| c <= bytes.len());
    for cut in cuts {
        let Ok(recording) = Recording::from_reader(&bytes[..cut]) else {
            assert!(cut < ends[0], "only a cut header is refused (cut at {cut})");
            continue;
        };
        let (_, frames, tail) = recording.read_all().unwrap();
        let whole = ends[1..].iter().filter(|&&e| e <= cut).count();
        assert_eq!(frames.len(), whole, "cut at {cut}");
        assert_eq!(frames[..], all[..whole], "cut at {cut}");
        assert_eq!(tail.map_or(0, |t| t.ignored_bytes as usize), cut - ends[whole], "cut at {cut}");
    }
    for cut in [ends[5] + 3, ends[33] - 1, bytes.len() - 1] {
        let summary = match recording::check(Recording::from_reader(&bytes[..cut]).unwrap()).unwrap() {
            CheckOutcome::Identical(s) => s,
            CheckOutcome::Differs(d, _) => panic!("cut at {cut}: {d}"),
            CheckOutcome::Damaged(s) => panic!("cut at {cut}: damaged {s:?}"),
        };
        assert!(summary.tail.is_some());
    }
}
