//! The serial radio as a [`CommandOutput`]: `coach run --radio serial:PATH[@BAUD]` hands each
//! frame's wheel commands to [`RadioLink`] (coach-core's wire format to the base station), through
//! the radio module's public API only. Sending never blocks: the link queues and writes on its own
//! thread, reconnecting a lost port by itself; its state shows in the status line. Dropping the
//! output closes the link, which sends a final stop frame.

use coach_core::robot::WheelSpeeds;
use coach_core::world::ROBOTS_PER_TEAM;

use crate::net::command::{CommandOutput, OutputError};
use crate::radio::{LinkConfig, LinkState, RadioAddress, RadioLink};

/// Commands out over the serial radio.
pub struct RadioOutput {
    link: RadioLink,
}

impl RadioOutput {
    /// Opens the port at `address` with the link's default settings.
    pub fn open(address: &RadioAddress) -> Result<RadioOutput, crate::radio::LinkError> {
        Ok(RadioOutput { link: RadioLink::open(address, LinkConfig::default())? })
    }
}

impl CommandOutput for RadioOutput {
    fn send(&mut self, wheels: &[WheelSpeeds; ROBOTS_PER_TEAM]) -> Result<(), OutputError> {
        self.link.send(wheels);
        match self.link.stats().state {
            LinkState::Connected => Ok(()),
            state => Err(OutputError::Down(state.name().to_string())),
        }
    }

    fn stop(&mut self) -> Result<(), OutputError> {
        self.link.stop();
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
