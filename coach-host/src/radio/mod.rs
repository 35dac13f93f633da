//! The serial radio link: wheel commands from the control loop to the USB-serial radio base
//! station, and its replies back, in coach-core's wire format ([`coach_core::wire`]).
//!
//! | module | what it is |
//! |---|---|
//! | [`address`] | `serial:PATH[@BAUD]` addresses (8N1, 115200 by default) |
//! | [`link`] | [`RadioLink`]: the port, its I/O thread, reconnection |
//! | [`stats`] | [`LinkStats`] and [`LinkState`]: sequence numbers, round trips, losses, quality |
//! | [`fault`] | seeded fault injection: bit flips, dropped and duplicated bytes, split writes |
//! | [`bench`](mod@bench) | `coach bench radio`: frame-to-applied latency through firmware-sim on a pseudo-terminal |
//! | [`replay`] | `coach replay FILE --radio serial:PATH`: a recording in real time through the link |
//!
//! The API the control loop uses:
//!
//! - [`RadioLink::open`]`(&address, LinkConfig::default())` opens the port (an error if it cannot
//!   be opened now) and starts the I/O thread.
//! - [`RadioLink::send`]`(&[WheelSpeeds; 3])` queues one command per tick and returns its
//!   sequence number; [`RadioLink::send_frame`] queues a ready-made [`CommandFrame`] with its
//!   own sequence number. Neither ever blocks: a full
//!   channel drops its oldest command and counts it ([`LinkStats::dropped_full`]).
//! - [`RadioLink::stats`] is a snapshot: [`LinkState`] (connected, disconnected, reconnecting),
//!   frames sent, acknowledged and lost, round-trip times, reply decoder errors, link quality.
//!   State changes are logged through `tracing` too.
//! - [`RadioLink::stop`] queues a stop frame (`FLAG_STOP`: all motors off until the next command);
//!   [`RadioLink::close`] sends one, writes what is queued and closes the port. Dropping the link
//!   does the same.
//!
//! A lost port (unplugged radio) never stops the caller: the link reports it and reopens the same
//! path with exponential backoff, 50 ms doubling to 1 s.
//!
//! ```no_run
//! use coach_core::robot::WheelSpeeds;
//! use coach_host::radio::{LinkConfig, LinkState, RadioAddress, RadioLink};
//! let address: RadioAddress = "serial:/dev/ttyUSB0@115200".parse()?;
//! let link = RadioLink::open(&address, LinkConfig::default())?;
//! let seq = link.send(&[WheelSpeeds { left: 5.0, right: 5.0 }; 3]);
//! let stats = link.stats();
//! if stats.state != LinkState::Connected {
//!     eprintln!("radio {}: {} frames lost", stats.state.name(), stats.frames_lost);
//! }
//! let stats = link.close()?;
//! # let _ = (seq, stats);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! [`CommandFrame`]: coach_core::wire::CommandFrame

pub mod address;
pub mod bench;
pub mod fault;
pub mod link;
pub mod replay;
pub mod run_error;
pub mod stats;

pub use address::{AddressError, DEFAULT_BAUD, RadioAddress};
pub use link::{LinkConfig, LinkError, RadioLink};
pub use run_error::RadioRunError;
pub use stats::{LinkState, LinkStats};
