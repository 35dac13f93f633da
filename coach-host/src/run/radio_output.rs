//! The serial radio as a [`CommandOutput`]: `coach run --radio serial:PATH[@BAUD]` hands each
//! frame's wheel commands to [`RadioLink`] (coach-core's wire format to the base station), through
//! the radio module's public API only. Sending never blocks: the link queues and writes on its own
//! thread, reconnecting a lost port by itself; its state shows in the status line. Dropping the
//! output closes the link, which sends a final stop frame.
//!
//! With a [`SentLog`] ([`RadioOutput::log`], what `--record` uses) the output notes, for the
//! last frame it handed the link, the sequence number the link gave it ([`RadioLink::send`] and
//! [`RadioLink::stop`] return it) and the frame's bytes: the command frame with that number, the
//! wheel speeds and flags given, encoded by coach-core, delimiter included. The link writes
//! exactly these bytes after a leading 0x00 delimiter of its own.

use std::sync::{Arc, Mutex, PoisonError};

use coach_core::robot::WheelSpeeds;
use coach_core::wire::{CommandFrame, FLAG_STOP, WireMessage};
use coach_core::world::ROBOTS_PER_TEAM;

use crate::net::command::{CommandOutput, OutputError};
use crate::radio::{LinkConfig, LinkState, RadioAddress, RadioLink};

/// One frame handed to the link: the number it got and its bytes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SentFrame {
    /// The sequence number the link gave it.
    pub seq: u16,
    /// Its flags ([`FLAG_STOP`] for a stop frame).
    pub flags: u8,
    /// The encoded frame, delimiter included.
    pub bytes: Vec<u8>,
}

/// The last frame a [`RadioOutput`] handed its link, shared with whoever records it; each frame
/// is taken once.
#[derive(Clone, Debug, Default)]
pub struct SentLog(Arc<Mutex<Option<SentFrame>>>);

impl SentLog {
    fn put(&self, frame: SentFrame) {
        *self.0.lock().unwrap_or_else(PoisonError::into_inner) = Some(frame);
    }

    /// The frame sent since the last take, if any.
    pub fn take(&self) -> Option<SentFrame> {
        self.0.lock().unwrap_or_else(PoisonError::into_inner).take()
    }
}

/// Commands out over the serial radio.
pub struct RadioOutput {
    link: RadioLink,
    log: Option<SentLog>,
}

impl RadioOutput {
    /// Opens the port at `address` with the link's default settings.
    pub fn open(address: &RadioAddress) -> Result<RadioOutput, crate::radio::LinkError> {
        Ok(RadioOutput { link: RadioLink::open(address, LinkConfig::default())?, log: None })
    }

    /// From now on, notes each frame handed to the link in the log returned.
    pub fn log(&mut self) -> SentLog {
        self.log.get_or_insert_with(SentLog::default).clone()
    }

    fn note(&self, seq: u16, wheels: &[WheelSpeeds; ROBOTS_PER_TEAM], flags: u8) {
        if let Some(log) = &self.log {
            let bytes = CommandFrame::from_wheel_speeds(seq, wheels, flags).encode_vec().to_vec();
            log.put(SentFrame { seq, flags, bytes });
        }
    }
}

impl CommandOutput for RadioOutput {
    fn send(&mut self, wheels: &[WheelSpeeds; ROBOTS_PER_TEAM]) -> Result<(), OutputError> {
        let seq = self.link.send(wheels);
        self.note(seq, wheels, 0);
        match self.link.stats().state {
            LinkState::Connected => Ok(()),
            state => Err(OutputError::Down(state.name().to_string())),
        }
    }

    fn stop(&mut self) -> Result<(), OutputError> {
        let seq = self.link.stop();
        self.note(seq, &[WheelSpeeds::STOP; ROBOTS_PER_TEAM], FLAG_STOP);
        Ok(())
    }

    fn link_state(&self) -> String {
        let s = self.link.stats();
        format!("radio {} {} sent {} lost {}", self.link.address(), s.state.name(), s.frames_sent, s.frames_lost)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read;
    use std::time::{Duration, Instant};

    #[test]
    fn commands_reach_the_serial_port() {
        let (mut master, slave) = serialport::TTYPort::pair().expect("a pseudo-terminal pair");
        let path = serialport::SerialPort::name(&slave).expect("the pty has a name");
        let mut out = RadioOutput::open(&RadioAddress::new(path, 115_200)).unwrap();
        serialport::SerialPort::set_timeout(&mut master, Duration::from_millis(50)).unwrap();
        out.send(&[WheelSpeeds { left: 3.0, right: -3.0 }; ROBOTS_PER_TEAM]).unwrap();
        out.stop().unwrap();
        let (start, mut got) = (Instant::now(), 0usize);
        let mut buf = [0u8; 256];
        while got == 0 && start.elapsed() < Duration::from_secs(3) {
            got += master.read(&mut buf).unwrap_or(0);
        }
        assert!(got > 0, "bytes on the wire");
        assert!(out.link_state().starts_with("radio "));
    }
}
