//! firmware-sim: the logic of the radio base station, the board between the strategy computer's
//! USB serial line and the robots' radio link, written as it runs on the microcontroller.
//!
//! [`BaseStation`] takes the bytes arriving on the serial line, decodes the command frames of
//! [`coach_core::wire`] in them, acknowledges each with a reply frame, and tells the robots which
//! wheel speeds to run; a watchdog stops every robot when the commands stop coming.
//!
//! This library promises what the firmware needs: no `std`, no `alloc`, no `unsafe`, no panic on
//! any input bytes or any sequence of calls, and no hidden state: time is an argument, never
//! read, so a simulated clock drives it exactly as a hardware timer would.
//!
//! The `harness` feature (std) adds the `harness` module: the station behind a pseudo-terminal, with a clock
//! and event listeners, and the `firmware-sim --pty PATH` binary. Without it the crate is no_std.
//!
//! ```
//! use coach_core::robot::WheelSpeeds;
//! use coach_core::wire::{self, CommandFrame, WireMessage};
//! use firmware_sim::{BaseStation, StationConfig};
//! let mut station = BaseStation::new(StationConfig::default());
//! let speeds = [WheelSpeeds { left: 1.0, right: -1.0 }; 3];
//! let frame = CommandFrame::from_wheel_speeds(7, &speeds, 0).encode_vec();
//! let mut ack = None;
//! station.receive(0, &frame, &mut |reply: &[u8]| ack = wire::decode_reply(&reply[..reply.len() - 1]).ok());
//! assert_eq!(ack.map(|r| r.ack_seq), Some(7));
//! assert_eq!(station.poll(50_000), speeds);
//! assert_eq!(station.poll(150_000), [WheelSpeeds::STOP; 3]);
//! ```
#![no_std]
#![forbid(unsafe_code)]
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::indexing_slicing)]
#![warn(missing_docs)]

#[cfg(feature = "harness")]
extern crate std;

#[cfg(feature = "harness")]
pub mod harness;
mod station;

pub use station::{BaseStation, StationConfig, StationStats, WATCHDOG_TIMEOUT_US};
