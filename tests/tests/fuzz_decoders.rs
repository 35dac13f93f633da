//! Seeded fuzzing of every decoder that takes bytes from outside: radio frames, the base
//! station's byte stream, compiled model blobs, recordings, FIRASim datagrams (vision to
//! `coach run`, commands to `coach sim-server`) and VSSReferee calls.
//!
//! Each target feeds [`inputs`] inputs: half random bytes, half valid encodings damaged by a few
//! flips, cuts, insertions or splices, from a fixed seed, so a failure replays exactly. Every
//! target checks that nothing panics and that what is accepted is sound. Wherever a format has
//! one encoding of a value, what is accepted must re-encode to the same bytes (radio frames,
//! replies); for protobuf, which allows many, decoding its re-encoding must give the same value.
//!
//! `COACH_FUZZ_INPUTS` sets the inputs per target: 20 000 by default, 1 000 000 in `.ci/run`.

use coach_core::formation::Formation;
use coach_core::mlp::Mlp;
use coach_core::observation::{OBS_DIM, Observation};
use coach_core::policy::Policy;
use coach_core::robot::WheelSpeeds;
use coach_core::wire::{self, CommandFrame, ReplyFrame, WireMessage};
use coach_host::model::spec::{Mapping, MlpSpec, standard_activations};
use coach_host::net::fira::{Ball, Command, Commands, Environment, Frame, Packet, Robot};
use coach_host::net::referee::RefereeCall;
use coach_host::net::vision::VisionDecoder;
use coach_host::net::vssref::{Color, Foul, VssRefCommand};
use coach_host::recording::{Clock, FrameRecord, Header, Recording, RecordingWriter};
use firmware_sim::{BaseStation, StationConfig};
use prost::Message;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

/// Inputs per target.
fn inputs() -> usize {
    std::env::var("COACH_FUZZ_INPUTS").ok().and_then(|v| v.parse().ok()).unwrap_or(20_000)
}

/// Random bytes, or one of `seeds` damaged a little.
fn input(rng: &mut Pcg64Mcg, seeds: &[Vec<u8>], max_random: usize) -> Vec<u8> {
    if seeds.is_empty() || rng.random_bool(0.5) {
        let len = rng.random_range(0..=max_random);
        return (0..len).map(|_| rng.random()).collect();
    }
    let mut bytes = seeds[rng.random_range(0..seeds.len())].clone();
    for _ in 0..rng.random_range(1..=4) {
        let at = rng.random_range(0..=bytes.len());
        match rng.random_range(0..5) {
            0 if at < bytes.len() => bytes[at] ^= 1 << rng.random_range(0..8),
            1 if at < bytes.len() => bytes[at] = rng.random(),
            2 => bytes.truncate(at),
            3 => bytes.insert(at, rng.random()),
            _ => {
                let other = &seeds[rng.random_range(0..seeds.len())];
                let from = rng.random_range(0..=other.len());
                bytes.splice(at.., other[from..].iter().copied());
            }
        }
    }
    bytes
}

fn wheels(rng: &mut Pcg64Mcg) -> [WheelSpeeds; 3] {
    std::array::from_fn(|_| WheelSpeeds {
        left: rng.random_range(-300.0..300.0),
        right: rng.random_range(-300.0..300.0),
    })
}

fn without_delimiter(mut framed: heapless::Vec<u8, { wire::MAX_FRAME_LEN }>) -> Vec<u8> {
    framed.pop();
    framed.to_vec()
}

#[test]
fn radio_frames_are_decoded_only_from_their_one_encoding() {
    let mut rng = Pcg64Mcg::seed_from_u64(1);
    let mut seeds = Vec::new();
    for _ in 0..64 {
        let command = CommandFrame::from_wheel_speeds(rng.random(), &wheels(&mut rng), rng.random_range(0..2));
        seeds.push(without_delimiter(command.encode_vec()));
        let reply = ReplyFrame {
            ack_seq: rng.random(),
            status: rng.random_range(0..4),
            battery_mv: rng.random(),
            rx_errors: rng.random(),
        };
        seeds.push(without_delimiter(reply.encode_vec()));
    }
    for seed in &seeds {
        let again = match (wire::decode_command(seed), wire::decode_reply(seed)) {
            (Ok(frame), _) => without_delimiter(frame.encode_vec()),
            (_, Ok(frame)) => without_delimiter(frame.encode_vec()),
            _ => panic!("an intact frame is refused: {seed:02x?}"),
        };
        assert_eq!(&again, seed);
    }
    for _ in 0..inputs() {
        let bytes = input(&mut rng, &seeds, 40);
        if let Ok(frame) = wire::decode_command(&bytes) {
            assert_eq!(without_delimiter(frame.encode_vec()), bytes, "a command frame with a second encoding");
        }
        if let Ok(frame) = wire::decode_reply(&bytes) {
            assert_eq!(without_delimiter(frame.encode_vec()), bytes, "a reply frame with a second encoding");
        }
    }
}

#[test]
fn the_base_station_applies_only_whole_frames_and_answers_with_valid_replies() {
    let mut rng = Pcg64Mcg::seed_from_u64(2);
    let seeds: Vec<Vec<u8>> = (0..64)
        .map(|_| CommandFrame::from_wheel_speeds(rng.random(), &wheels(&mut rng), 0).encode_vec().to_vec())
        .collect();
    let mut station = BaseStation::new(StationConfig::default());
    let mut now_us = 0u64;
    let mut replies = 0u64;
    let mut clock = Pcg64Mcg::seed_from_u64(20);
    // The intact frames first, then damaged and random bytes.
    let damaged = std::iter::repeat_with(|| input(&mut rng, &seeds, 48)).take(inputs());
    for bytes in seeds.clone().into_iter().chain(damaged) {
        now_us += clock.random_range(0..20_000);
        station.receive(now_us, &bytes, &mut |reply: &[u8]| {
            let (last, body) = reply.split_last().expect("a reply is never empty");
            assert_eq!(*last, 0, "a reply ends with its delimiter");
            let decoded = wire::decode_reply(body).expect("the station's replies decode");
            assert_eq!(decoded.encode_vec().as_slice(), reply);
            replies += 1;
        });
        for w in station.poll(now_us) {
            assert!(w.left.is_finite() && w.right.is_finite() && w.left.abs() <= 328.0 && w.right.abs() <= 328.0);
        }
    }
    let stats = station.stats();
    assert_eq!(u64::from(stats.frames_applied), replies, "one reply for each frame applied");
    assert!(stats.frames_applied >= 64, "every intact frame applied: {stats:?}");
    assert!(inputs() < 100 || stats.rejected() > 0, "damaged frames are refused: {stats:?}");
}

#[test]
fn model_blobs_open_only_when_whole_and_then_run() {
    let mut rng = Pcg64Mcg::seed_from_u64(3);
    let seeds: Vec<Vec<u8>> = [Mapping::QValues, Mapping::Ddpg]
        .iter()
        .enumerate()
        .map(|(i, &m)| {
            let spec =
                MlpSpec::random(&[OBS_DIM, 6, m.output_count()], &standard_activations(2, m), m, i as u64).unwrap();
            spec.to_blob().unwrap()
        })
        .collect();
    let obs: Observation = std::array::from_fn(|i| ((i % 7) as f32 - 3.0) / 3.0);
    let mut buffer = vec![0.0f32; 4096];
    for seed in &seeds {
        let mut net = Mlp::open(seed, &mut buffer).expect("an intact blob opens");
        assert!(net.decide(&obs).is_ok());
    }
    for _ in 0..inputs() {
        let blob = input(&mut rng, &seeds, 256);
        if let Ok(mut net) = Mlp::open(&blob, &mut buffer) {
            match net.decide(&obs) {
                Ok(d) => assert!(Formation::from_index(d.formation.index()).is_some()),
                Err(e) => assert!(!e.to_string().is_empty()),
            }
        }
    }
}

fn recording_seed(frames: u64) -> Vec<u8> {
    let header = Header::new("fuzz", Clock::Simulated, None, Vec::new());
    let mut w = RecordingWriter::new(Vec::new(), &header).unwrap();
    for n in 0..frames {
        let f = FrameRecord { frame: n, time_us: n * 16_667, raw: Default::default(), events: vec![], teams: vec![] };
        w.write_frame(&f).unwrap();
    }
    w.into_inner()
}

#[test]
fn recordings_read_back_at_most_their_frames_and_always_end() {
    let mut rng = Pcg64Mcg::seed_from_u64(4);
    let seeds = vec![recording_seed(1), recording_seed(6)];
    let (_, whole, _) = Recording::from_reader(&seeds[1][..]).unwrap().read_all().unwrap();
    assert_eq!(whole.len(), 6, "an intact recording reads whole");
    for _ in 0..inputs() {
        let bytes = input(&mut rng, &seeds, 96);
        let Ok(recording) = Recording::from_reader(&bytes[..]) else { continue };
        let (_, frames, _, damage) = recording.read_all_with_damage().expect("reading from memory never fails");
        // Splices may repeat whole records, but nothing read may differ from a record written.
        for f in &frames {
            assert!(f.frame < 6 && f.time_us == f.frame * 16_667 && f.teams.is_empty(), "{f:?}");
        }
        assert!(damage.skipped_bytes <= bytes.len() as u64);
    }
}

fn robot(rng: &mut Pcg64Mcg, id: u32) -> Robot {
    Robot {
        robot_id: id,
        x: rng.random_range(-0.8..0.8),
        y: rng.random_range(-0.7..0.7),
        orientation: rng.random_range(-3.2..3.2),
        ..Default::default()
    }
}

#[test]
fn firasim_datagrams_never_panic_and_re_encode_to_the_same_value() {
    let mut rng = Pcg64Mcg::seed_from_u64(5);
    let mut seeds = Vec::new();
    for step in 0..32u32 {
        let frame = Frame {
            ball: Some(Ball { x: rng.random_range(-0.8..0.8), y: rng.random_range(-0.6..0.6), ..Default::default() }),
            robots_yellow: (0..3).map(|i| robot(&mut rng, i)).collect(),
            robots_blue: (0..3).map(|i| robot(&mut rng, i)).collect(),
        };
        seeds.push(Environment { step: step * 16, frame: Some(frame), ..Default::default() }.encode_to_vec());
        let cmd = Command { id: step % 3, yellowteam: step % 2 == 0, wheel_left: 3.0, wheel_right: -2.0 };
        seeds.push(Packet { cmd: Some(Commands { robot_commands: vec![cmd] }), replace: None }.encode_to_vec());
    }
    let mut fresh = VisionDecoder::new();
    for seed in seeds.iter().step_by(2) {
        let frame = fresh.decode(seed).expect("an intact vision datagram decodes");
        fresh.accept(frame.step);
    }
    let mut vision = VisionDecoder::new();
    for _ in 0..inputs() {
        let bytes = input(&mut rng, &seeds, 200);
        if let Ok(frame) = vision.decode(&bytes) {
            assert!(frame.raw.yellow.len() <= 8 && frame.raw.blue.len() <= 8);
            vision.accept(frame.step);
        }
        // Compared as bytes: a NaN read from the wire is not equal to itself.
        if let Ok(env) = Environment::decode(bytes.as_slice()) {
            let once = env.encode_to_vec();
            let again = Environment::decode(once.as_slice()).expect("its own encoding decodes");
            assert_eq!(again.encode_to_vec(), once);
        }
        if let Ok(packet) = Packet::decode(bytes.as_slice()) {
            let once = packet.encode_to_vec();
            let again = Packet::decode(once.as_slice()).expect("its own encoding decodes");
            assert_eq!(again.encode_to_vec(), once);
        }
    }
}

#[test]
fn vssreferee_calls_never_panic_and_re_encode_to_the_same_call() {
    let mut rng = Pcg64Mcg::seed_from_u64(6);
    let fouls = [
        Foul::FreeKick,
        Foul::PenaltyKick,
        Foul::GoalKick,
        Foul::FreeBall,
        Foul::Kickoff,
        Foul::Stop,
        Foul::GameOn,
        Foul::Halt,
    ];
    let seeds: Vec<Vec<u8>> = fouls
        .iter()
        .enumerate()
        .map(|(i, f)| {
            let color = if i % 2 == 0 { Color::Blue } else { Color::Yellow };
            VssRefCommand {
                foul: *f as i32,
                teamcolor: color as i32,
                foul_quadrant: (i % 5) as i32,
                timestamp: i as f64,
                ..Default::default()
            }
            .encode_to_vec()
        })
        .collect();
    for seed in &seeds {
        RefereeCall::decode(seed).expect("an intact referee call decodes");
    }
    for _ in 0..inputs() {
        let bytes = input(&mut rng, &seeds, 64);
        if let Ok(call) = RefereeCall::decode(&bytes) {
            let again = RefereeCall::decode(&call.to_message().encode_to_vec()).expect("a call's own message decodes");
            assert_eq!((again.kind, again.half), (call.kind, call.half));
            assert!(again.timestamp == call.timestamp || (again.timestamp.is_nan() && call.timestamp.is_nan()));
        }
    }
}
