//! The no_std proof: a freestanding x86_64 Linux binary with no std, no alloc and no allocator,
//! that validates a vision frame into a world state, builds a stacked observation, runs the role
//! skills, encodes the wheel commands as a radio frame and feeds it to the firmware's base
//! station, and checks that every step holds what was put in. It prints one line and exits 0 when every check passes,
//! 1 otherwise (101 on a panic).
//!
//! Its existence is the proof: it only links when nothing in the dependency graphs of coach-core
//! and firmware-sim needs std or alloc. The `unsafe` here (entry point and raw system calls) is the
//! harness's own, allowed item by item under a crate-wide deny; coach-core and firmware-sim forbid
//! `unsafe`.
#![no_std]
#![no_main]
#![deny(unsafe_code)]

use coach_core::field::Side;
use coach_core::formation::Formation;
use coach_core::observation::{self, FRAME_DIM, MatchInfo, OBS_DIM, ObservationStack};
use coach_core::skills::TeamSkills;
use coach_core::wire::{CommandFrame, WireMessage, decode_reply};
use coach_core::world::{RawBall, RawFrame, RawRobot, TeamColor, World};
use firmware_sim::{BaseStation, StationConfig};

#[allow(unsafe_code)]
fn write_stdout(bytes: &[u8]) {
    // SAFETY: write(2) on fd 1 with a valid pointer and length.
    unsafe {
        core::arch::asm!("syscall", inlateout("rax") 1isize => _, in("rdi") 1, in("rsi") bytes.as_ptr(),
            in("rdx") bytes.len(), lateout("rcx") _, lateout("r11") _, options(nostack));
    }
}

#[allow(unsafe_code)]
fn exit(code: i32) -> ! {
    // SAFETY: exit_group(2) does not return.
    unsafe { core::arch::asm!("syscall", in("rax") 231, in("rdi") code, options(noreturn, nostack)) }
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    write_stdout(b"nostd-proof: panic\n");
    exit(101)
}

/// Needed by non-LTO builds even with `panic = "abort"`; never called.
#[allow(unsafe_code)]
#[unsafe(no_mangle)]
pub extern "C" fn rust_eh_personality() {}

#[allow(unsafe_code)]
#[unsafe(naked)]
#[unsafe(no_mangle)]
pub extern "C" fn _start() -> ! {
    core::arch::naked_asm!("xor ebp, ebp", "and rsp, -16", "call {main}", "ud2", main = sym main)
}

extern "C" fn main() -> ! {
    let failures = check_observation() + check_radio();
    if failures == 0 {
        write_stdout(b"nostd-proof: ok (coach-core and firmware-sim linked without std or alloc)\n");
        exit(0)
    }
    write_stdout(b"nostd-proof: FAILED\n");
    exit(1)
}

fn check_observation() -> u32 {
    let mut failures = 0;
    let mut raw = RawFrame { ball: Some(RawBall { x: 0.425, y: 0.0, vx: 0.0, vy: 0.0 }), ..RawFrame::default() };
    let robot = RawRobot { id: 2, x: -0.6, ..RawRobot::default() };
    if raw.blue.push(robot).is_err() {
        failures += 1;
    }
    let Ok(world) = World::from_raw(&raw, TeamColor::Blue, Side::Right) else {
        return failures + 1;
    };
    let mut stack = ObservationStack::new([0.0; FRAME_DIM]);
    for _ in 0..60 {
        stack.push(observation::frame_features(&world, &MatchInfo::KICK_OFF, Formation::BALANCED));
    }
    match observation::stacked(&stack) {
        Some(obs) if obs.len() == OBS_DIM && obs[0] == -0.5 && obs[OBS_DIM - FRAME_DIM + 24] == 1.0 => {}
        _ => failures += 1,
    }
    if World::from_raw(&RawFrame::default(), TeamColor::Blue, Side::Right).is_ok() {
        failures += 1;
    }
    failures
}

fn check_radio() -> u32 {
    let mut raw = RawFrame { ball: Some(RawBall { x: 0.2, y: 0.1, vx: 0.0, vy: 0.0 }), ..RawFrame::default() };
    for id in 0..3 {
        let robot = RawRobot { id, x: -0.4, y: 0.2 * id as f32 - 0.2, ..RawRobot::default() };
        if raw.yellow.push(robot).is_err() {
            return 1;
        }
    }
    let Ok(world) = World::from_raw(&raw, TeamColor::Yellow, Side::Left) else {
        return 1;
    };
    let wheels = TeamSkills::default().commands(&world, Formation::BALANCED);
    let frame = CommandFrame::from_wheel_speeds(41, &wheels, 0);
    let mut bytes = [0u8; 32];
    let Ok(len) = frame.encode(&mut bytes) else {
        return 1;
    };
    let mut station = BaseStation::new(StationConfig::default());
    let mut acked = None;
    station.receive(0, bytes.get(..len).unwrap_or(&[]), &mut |reply: &[u8]| {
        acked = reply.split_last().and_then(|(_, body)| decode_reply(body).ok()).map(|r| r.ack_seq);
    });
    let applied = station.poll(10_000);
    let mut failures = 0;
    if acked != Some(41) {
        failures += 1;
    }
    if applied != frame.wheel_speeds() || applied.iter().all(|w| w.left == 0.0 && w.right == 0.0) {
        failures += 1;
    }
    if station.poll(200_000).iter().any(|w| w.left != 0.0 || w.right != 0.0) {
        failures += 1;
    }
    failures
}
