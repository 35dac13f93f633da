//! The simulator server's placements as VSSReferee checks them (colliding ones refused, others
//! kept), the frames it publishes without the objects a simulated camera lost, and frames
//! published late.

use super::*;
use crate::net::vssref::{Frame, Robot};
use coach_core::field::Vec2;

fn server() -> SimServer {
    let loopback = |port| SocketAddrV4::new(Ipv4Addr::LOCALHOST, port);
    SimServer::bind(SimServerSettings {
        vision: loopback(9),
        commands: loopback(0),
        referee: loopback(9),
        placements: loopback(0),
        iface: Ipv4Addr::LOCALHOST,
        speed: 1.0,
        referee_config: RefereeConfig::default(),
        command_timeout_frames: 6,
        placement_frames: 0,
        vision_dropout: Dropout::OFF,
        dropout_seed: 0,
        vision_latency_frames: 0,
    })
    .unwrap()
}

fn placement(color: super::super::vssref::Color, robots: &[(u32, f64, f64)]) -> VssRefPlacement {
    let robots = robots.iter().map(|&(robot_id, x, y)| Robot { robot_id, x, y, orientation: 0.0 }).collect();
    VssRefPlacement { world: Some(Frame { team_color: color as i32, robots }) }
}

#[test]
fn colliding_placements_are_refused_for_vssreferee_s_defaults() {
    use super::super::vssref::Color;
    let mut s = server();
    let restart = sim_referee::Restart { kicker: Some(TeamColor::Yellow), situation: Situation::KickOff };
    let yellow = placement(Color::Yellow, &[(0, -0.30, 0.0), (1, -0.25, 0.02), (2, -0.6, 0.0)]);
    let pause = Pause { restart, frames_left: 0, placed: [Some(yellow), None] };
    s.place(&pause);
    let positions = s.physics.robots().map(|r| r.pos);
    assert_eq!(coach_core::placement::first_collision(&positions), None, "{positions:?}");
    assert_eq!(s.result.placements_refused, 1);
    assert!(s.referee.events().iter().any(|e| matches!(
        e.kind,
        sim_referee::EventKind::PlacementRefused { team_a: TeamColor::Yellow, id_a: 0, id_b: 1, .. }
    )));
    assert!((positions[0] - Vec2::new(-0.675, 0.0)).norm() < 1e-6, "yellow's goalkeeper (robot 0) in goal");
}

#[test]
fn placements_apart_are_kept() {
    use super::super::vssref::Color;
    let mut s = server();
    let restart = sim_referee::Restart { kicker: Some(TeamColor::Yellow), situation: Situation::KickOff };
    let yellow = placement(Color::Yellow, &[(0, -0.30, 0.0), (1, -0.30, 0.2), (2, -0.6, 0.0)]);
    s.place(&Pause { restart, frames_left: 0, placed: [Some(yellow), None] });
    assert_eq!(s.result.placements_refused, 0);
    assert!((s.physics.robots()[1].pos - Vec2::new(-0.30, 0.2)).norm() < 1e-6);
}

#[test]
fn a_lost_object_is_left_out_of_the_published_frame() {
    let s = server();
    let whole = s.environment(&[false; crate::sim::dropout::OBJECTS]).frame.unwrap();
    assert!(whole.ball.is_some());
    assert_eq!((whole.robots_yellow.len(), whole.robots_blue.len()), (3, 3));
    let mut missing = [false; crate::sim::dropout::OBJECTS];
    missing[0] = true;
    missing[1 + 4] = true;
    let gaps = s.environment(&missing).frame.unwrap();
    assert!(gaps.ball.is_none());
    assert_eq!(gaps.robots_yellow, whole.robots_yellow);
    let blue_ids: Vec<u32> = gaps.robots_blue.iter().map(|r| r.robot_id).collect();
    assert_eq!(blue_ids, [0, 2], "blue's robot 1 (slot 4) is left out");
}

#[test]
fn a_late_server_publishes_each_frame_the_latency_after_it_was_taken() {
    let listener = UdpSocket::bind(SocketAddrV4::new(Ipv4Addr::LOCALHOST, 0)).unwrap();
    listener.set_read_timeout(Some(Duration::from_millis(200))).unwrap();
    let std::net::SocketAddr::V4(vision) = listener.local_addr().unwrap() else { unreachable!() };
    let mut s = server();
    s.settings.vision = vision;
    s.settings.vision_latency_frames = 3;
    let mut published = Vec::new();
    let mut buf = [0u8; MAX_DATAGRAM];
    for frame in 0..8 {
        s.frame = frame;
        s.publish_vision().unwrap();
        match listener.recv(&mut buf) {
            Ok(n) => {
                let environment = crate::net::fira::Environment::decode(&buf[..n]).unwrap();
                published.push((frame, environment.step));
            }
            Err(e) => assert!(frame < 3, "frame {frame}: {e}"),
        }
    }
    let step = |frame: u64| (frame as f64 * 1000.0 / 60.0).round() as u32;
    assert_eq!(published, (3..8).map(|f| (f, step(f - 3))).collect::<Vec<_>>(), "each frame 3 frames late");
}
