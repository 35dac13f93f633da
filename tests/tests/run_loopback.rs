//! `coach run`'s loop in process, over loopback: a fake vision sender and a fake referee on one
//! side, a command receiver and a placement receiver on the other. Every socket is on
//! 127.0.0.1 with a port the system picks, so the tests run in parallel.

use std::net::{SocketAddr, UdpSocket};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use coach_core::field::Side;
use coach_core::formation::Formation;
use coach_core::placement::{self, Situation};
use coach_core::world::TeamColor;
use coach_host::net::command::FiraSimOutput;
use coach_host::net::fira::{Environment, Packet};
use coach_host::net::referee::{CallKind, RefereeCall, Restart, RestartKind};
use coach_host::net::vssref::{Color, Half, VssRefCommand, VssRefPlacement};
use coach_host::run::bench::fake_environment;
use coach_host::run::runner::{EXIT_STOPS, RunError, RunSettings, RunStats, Runner};
use coach_host::team::TeamSpec;
use prost::Message;

type Wheels = [(f64, f64); 3];

struct Harness {
    stop: Arc<AtomicBool>,
    handle: Option<JoinHandle<Result<RunStats, RunError>>>,
    vision: SocketAddr,
    referee: SocketAddr,
    tx: UdpSocket,
    commands: UdpSocket,
    placements: UdpSocket,
    step: u32,
}

impl Harness {
    fn start() -> Harness {
        Harness::start_with(false)
    }

    fn start_with(swap_at_half: bool) -> Harness {
        Harness::start_with_settings(|s| s.swap_at_half = swap_at_half)
    }

    fn start_with_settings(adjust: impl FnOnce(&mut RunSettings)) -> Harness {
        let commands = UdpSocket::bind("127.0.0.1:0").unwrap();
        commands.set_read_timeout(Some(Duration::from_secs(3))).unwrap();
        let placements = UdpSocket::bind("127.0.0.1:0").unwrap();
        placements.set_read_timeout(Some(Duration::from_secs(3))).unwrap();
        let SocketAddr::V4(placement_addr) = placements.local_addr().unwrap() else { unreachable!() };
        let mut settings = RunSettings {
            team: TeamColor::Yellow,
            first_half_side: Side::Left,
            vision: "127.0.0.1:0".parse().unwrap(),
            iface: std::net::Ipv4Addr::LOCALHOST,
            referee: Some("127.0.0.1:0".parse().unwrap()),
            placements: placement_addr,
            half_secs: 300.0,
            swap_at_half: false,
            side_from_referee: true,
            duration: Some(Duration::from_secs(60)),
            status_every: None,
        };
        adjust(&mut settings);
        let output = FiraSimOutput::new(commands.local_addr().unwrap(), TeamColor::Yellow).unwrap();
        let mut runner =
            Runner::bind(settings, TeamSpec::Fixed(Formation::BALANCED).build(), Box::new(output)).unwrap();
        let (vision, referee) = (runner.vision_addr().unwrap(), runner.referee_addr().unwrap());
        let stop = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&stop);
        let handle = std::thread::spawn(move || runner.run(&flag));
        let tx = UdpSocket::bind("127.0.0.1:0").unwrap();
        Harness { stop, handle: Some(handle), vision, referee, tx, commands, placements, step: 0 }
    }

    fn next_frame(&mut self) -> Environment {
        self.step += 1;
        fake_environment(self.step)
    }

    fn send_vision(&self, bytes: &[u8]) {
        self.tx.send_to(bytes, self.vision).unwrap();
    }

    /// Sends a frame with the ball resting at `(x, y)` (absolute).
    fn send_frame_with_ball(&mut self, x: f64, y: f64) {
        let mut env = self.next_frame();
        if let Some(ball) = env.frame.as_mut().and_then(|f| f.ball.as_mut()) {
            (ball.x, ball.y, ball.vx, ball.vy) = (x, y, 0.0, 0.0);
        }
        self.send_vision(&env.encode_to_vec());
    }

    fn send_frame(&mut self) -> Instant {
        let env = self.next_frame();
        self.send_vision(&env.encode_to_vec());
        Instant::now()
    }

    fn call(&self, kind: CallKind, half: Half) {
        let call = RefereeCall { kind, half: Some(half), timestamp: 1.0 };
        self.tx.send_to(&call.to_message().encode_to_vec(), self.referee).unwrap();
    }

    fn recv_command(&self) -> Wheels {
        let mut buf = [0u8; 512];
        let n = self.commands.recv(&mut buf).expect("a command within 3 s");
        let cmds = Packet::decode(&buf[..n]).unwrap().cmd.unwrap().robot_commands;
        assert_eq!(cmds.iter().map(|c| (c.id, c.yellowteam)).collect::<Vec<_>>(), [(0, true), (1, true), (2, true)]);
        [0, 1, 2].map(|i| (cmds[i].wheel_left, cmds[i].wheel_right))
    }

    /// Sends frames, one per command received, until a command moves a robot.
    fn play_until_moving(&mut self) {
        for _ in 0..100 {
            self.send_frame();
            if moving(&self.recv_command()) {
                return;
            }
        }
        panic!("no frame made the robots move");
    }

    fn finish(mut self) -> (RunStats, Harness) {
        self.stop.store(true, Ordering::Relaxed);
        let stats = self.handle.take().unwrap().join().unwrap().unwrap();
        (stats, self)
    }
}

fn moving(w: &Wheels) -> bool {
    w.iter().any(|&(l, r)| l != 0.0 || r != 0.0)
}

#[test]
fn commands_follow_frames_stop_on_vision_loss_and_resume() {
    let mut h = Harness::start();
    h.play_until_moving();
    for _ in 0..20 {
        h.send_frame();
        assert!(moving(&h.recv_command()), "one moving command for each frame");
    }
    let last_frame = h.send_frame();
    assert!(moving(&h.recv_command()));
    let stopped = loop {
        if !moving(&h.recv_command()) {
            break last_frame.elapsed();
        }
    };
    assert!(
        stopped >= Duration::from_millis(90),
        "stopped {stopped:?} after the last frame, before the 100 ms timeout"
    );
    h.play_until_moving();
    let (stats, _) = h.finish();
    assert_eq!(stats.vision_losses, 1);
    assert_eq!(stats.skipped.total(), 0);
}

#[test]
fn no_vision_loss_is_counted_before_the_first_frame_but_the_robots_are_held() {
    let h = Harness::start();
    std::thread::sleep(Duration::from_millis(300));
    assert!(!moving(&h.recv_command()), "stops are sent while vision has not started");
    let (stats, _) = h.finish();
    assert_eq!(stats.vision_losses, 0, "nothing was lost: vision never started");
    assert!(stats.stops > 0);
}

#[test]
fn halt_stops_the_robots_and_game_on_resumes() {
    let mut h = Harness::start();
    h.play_until_moving();
    h.call(CallKind::Halt, Half::FirstHalf);
    assert!(!moving(&h.recv_command()), "HALT stops at once");
    for _ in 0..10 {
        h.send_frame();
        assert!(!moving(&h.recv_command()), "frames under HALT give stops");
    }
    h.call(CallKind::GameOn, Half::FirstHalf);
    h.play_until_moving();
    h.call(CallKind::Stop, Half::FirstHalf);
    assert!(!moving(&h.recv_command()), "STOP stops too");
    let (stats, _) = h.finish();
    assert_eq!(stats.referee_calls, 3);
}

fn recv_placement(h: &Harness) -> VssRefPlacement {
    let mut buf = [0u8; 1024];
    let n = h.placements.recv(&mut buf).expect("a placement within 3 s");
    VssRefPlacement::decode(&buf[..n]).unwrap()
}

fn assert_placed(p: &VssRefPlacement, situation: Situation, kicking: bool, side: Side) {
    let frame = p.world.as_ref().unwrap();
    assert_eq!(frame.team_color, Color::Yellow as i32);
    let expected = placement::place(situation, kicking, Formation::BALANCED);
    assert_eq!(frame.robots.len(), 3);
    for (r, pose) in frame.robots.iter().zip(expected.robots) {
        let abs = side.to_absolute(pose.pos);
        assert!((r.x - f64::from(abs.x)).abs() < 1e-6 && (r.y - f64::from(abs.y)).abs() < 1e-6, "{r:?} v {abs:?}");
    }
}

#[test]
fn restarts_get_coach_core_placements_in_the_absolute_frame() {
    let mut h = Harness::start_with(true);
    h.play_until_moving();
    let penalty = Restart { kind: RestartKind::PenaltyKick, kicker: Some(TeamColor::Yellow) };
    h.call(CallKind::Restart(penalty), Half::FirstHalf);
    assert_placed(&recv_placement(&h), Situation::PenaltyKick, true, Side::Left);
    let kickoff = Restart { kind: RestartKind::KickOff, kicker: Some(TeamColor::Blue) };
    h.call(CallKind::Restart(kickoff), Half::SecondHalf);
    assert_placed(&recv_placement(&h), Situation::KickOff, false, Side::Right);
    let goal_kick = Restart { kind: RestartKind::GoalKick, kicker: Some(TeamColor::Yellow) };
    h.call(CallKind::Restart(goal_kick), Half::SecondHalf);
    assert_placed(&recv_placement(&h), Situation::GoalKick, true, Side::Right);
    h.send_frame();
    for _ in 0..4 {
        assert!(!moving(&h.recv_command()), "a stop for each restart, and frames give stops until GAME_ON");
    }
    let (stats, _) = h.finish();
    assert_eq!(stats.placements, 3);
}

#[test]
fn sides_stay_in_the_second_half_unless_told_to_swap_as_vssreferee_never_swaps() {
    let mut h = Harness::start();
    h.play_until_moving();
    let kickoff = Restart { kind: RestartKind::KickOff, kicker: Some(TeamColor::Blue) };
    h.call(CallKind::Restart(kickoff), Half::SecondHalf);
    assert_placed(&recv_placement(&h), Situation::KickOff, false, Side::Left);
    h.finish();
}

#[test]
fn a_goal_kick_ball_placed_in_the_other_half_changes_our_side_and_the_placement_follows() {
    let mut h = Harness::start();
    h.play_until_moving();
    let goal_kick = Restart { kind: RestartKind::GoalKick, kicker: Some(TeamColor::Yellow) };
    h.call(CallKind::Restart(goal_kick), Half::FirstHalf);
    assert_placed(&recv_placement(&h), Situation::GoalKick, true, Side::Left);
    h.call(CallKind::Stop, Half::FirstHalf);
    // VSSReferee put our goal kick's ball in the right-hand goal area: we defend the right.
    for _ in 0..3 {
        h.send_frame_with_ball(0.60, -0.3535);
    }
    assert_placed(&recv_placement(&h), Situation::GoalKick, true, Side::Right);
    let kickoff = Restart { kind: RestartKind::KickOff, kicker: Some(TeamColor::Blue) };
    h.call(CallKind::Restart(kickoff), Half::FirstHalf);
    assert_placed(&recv_placement(&h), Situation::KickOff, false, Side::Right);
    let (stats, _) = h.finish();
    assert_eq!((stats.side_changes, stats.placements), (1, 3));
}

#[test]
fn a_penalty_ball_on_the_spot_we_expect_changes_nothing() {
    let mut h = Harness::start();
    h.play_until_moving();
    let penalty = Restart { kind: RestartKind::PenaltyKick, kicker: Some(TeamColor::Blue) };
    h.call(CallKind::Restart(penalty), Half::FirstHalf);
    assert_placed(&recv_placement(&h), Situation::PenaltyKick, false, Side::Left);
    // Blue kicks at our goal (left): the ball on the mark in front of it.
    for _ in 0..5 {
        h.send_frame_with_ball(-0.375, 0.0);
    }
    let kickoff = Restart { kind: RestartKind::KickOff, kicker: Some(TeamColor::Yellow) };
    h.call(CallKind::Restart(kickoff), Half::FirstHalf);
    assert_placed(&recv_placement(&h), Situation::KickOff, true, Side::Left);
    let (stats, _) = h.finish();
    assert_eq!((stats.side_changes, stats.placements), (0, 2));
}

#[test]
fn keep_side_ignores_the_ball_placement() {
    let mut h = Harness::start_with_settings(|s| s.side_from_referee = false);
    h.play_until_moving();
    let goal_kick = Restart { kind: RestartKind::GoalKick, kicker: Some(TeamColor::Yellow) };
    h.call(CallKind::Restart(goal_kick), Half::FirstHalf);
    assert_placed(&recv_placement(&h), Situation::GoalKick, true, Side::Left);
    for _ in 0..5 {
        h.send_frame_with_ball(0.60, 0.3535);
    }
    let kickoff = Restart { kind: RestartKind::KickOff, kicker: Some(TeamColor::Blue) };
    h.call(CallKind::Restart(kickoff), Half::FirstHalf);
    assert_placed(&recv_placement(&h), Situation::KickOff, false, Side::Left);
    let (stats, _) = h.finish();
    assert_eq!(stats.side_changes, 0);
}

#[test]
fn malformed_datagrams_are_skipped_and_counted() {
    let mut h = Harness::start();
    h.play_until_moving();
    let good = h.next_frame();
    let mut nan = h.next_frame();
    nan.frame.as_mut().unwrap().ball.as_mut().unwrap().x = f64::NAN;
    let mut bad_id = h.next_frame();
    bad_id.frame.as_mut().unwrap().robots_blue[1].robot_id = 7;
    let referee = VssRefCommand { foul: 6, teamcolor: 1, timestamp: 3.0, ..VssRefCommand::default() };
    let good_bytes = good.encode_to_vec();
    h.send_vision(&good_bytes);
    assert!(moving(&h.recv_command()));
    let frames_before = h.step;
    let bad: Vec<Vec<u8>> = vec![
        vec![],
        good_bytes[..good_bytes.len() / 2].to_vec(),
        vec![0xff, 0xfe, 0xfd, 0x00, 0x13, 0x77],
        referee.encode_to_vec(),
        nan.encode_to_vec(),
        bad_id.encode_to_vec(),
        fake_environment(1).encode_to_vec(),
    ];
    for b in &bad {
        h.send_vision(b);
    }
    h.send_frame();
    assert!(moving(&h.recv_command()), "the next good frame is obeyed; the bad ones sent nothing");
    let (stats, _) = h.finish();
    let s = stats.skipped;
    assert_eq!((s.invalid, s.stale), (2, 1), "{s:?}");
    assert_eq!(s.malformed + s.foreign, 4, "{s:?}");
    assert!(s.malformed >= 2 && s.foreign >= 1, "{s:?}");
    assert_eq!(stats.frames, u64::from(frames_before) - 2 + 1, "only good frames became commands: {stats:?}");
}

#[test]
fn a_frame_without_the_ball_is_played_on_the_ball_last_seen() {
    let mut h = Harness::start();
    h.play_until_moving();
    let mut covered = h.next_frame();
    covered.frame.as_mut().unwrap().ball = None;
    h.send_vision(&covered.encode_to_vec());
    assert!(moving(&h.recv_command()), "the ball of the frame before stands in for the covered one");
    h.send_frame();
    assert!(moving(&h.recv_command()));
    let (stats, _) = h.finish();
    assert_eq!(stats.held_frames, 1);
    assert_eq!(stats.skipped.total(), 0, "{:?}", stats.skipped);
}

/// Regression (hardening issue, defect 2): the vision decoder took a datagram's step before
/// coach-core validated the frame, so one refused frame stamped 4.9 s ahead made every genuine
/// frame after it look stale, and the robots stood still for up to 5 s. Steps are now taken only
/// from frames that became commands.
#[test]
fn a_refused_frame_from_the_future_does_not_lock_out_vision() {
    let mut h = Harness::start();
    h.play_until_moving();
    let mut future = fake_environment(h.step + 4_900);
    future.frame.as_mut().unwrap().ball.as_mut().unwrap().x = f64::NAN;
    h.send_vision(&future.encode_to_vec());
    for _ in 0..10 {
        h.send_frame();
        assert!(moving(&h.recv_command()), "genuine frames after the refused one are obeyed");
    }
    let (stats, _) = h.finish();
    assert_eq!((stats.skipped.invalid, stats.skipped.stale), (1, 0), "{:?}", stats.skipped);
}

#[test]
fn shutdown_sends_stop() {
    let mut h = Harness::start();
    h.play_until_moving();
    let (stats, h) = h.finish();
    h.commands.set_nonblocking(true).unwrap();
    let mut received = Vec::new();
    let mut buf = [0u8; 512];
    while let Ok(n) = h.commands.recv(&mut buf) {
        let cmds = Packet::decode(&buf[..n]).unwrap().cmd.unwrap().robot_commands;
        received.push(cmds.iter().any(|c| c.wheel_left != 0.0 || c.wheel_right != 0.0));
    }
    assert!(received.len() >= EXIT_STOPS, "{received:?}");
    assert!(received[received.len() - EXIT_STOPS..].iter().all(|m| !m), "the last commands stop: {received:?}");
    assert!(stats.stops >= EXIT_STOPS as u64);
}
