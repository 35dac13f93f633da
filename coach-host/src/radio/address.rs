//! Radio addresses: `serial:PATH[@BAUD]`, e.g. `serial:/dev/ttyUSB0@115200`.
//!
//! The port is always 8N1 with no flow control; BAUD defaults to [`DEFAULT_BAUD`]. The text after
//! the last `@` is the baud rate, so a path may not contain `@` unless a baud rate follows it.
//! Parsing never panics; every malformed address gets its own [`AddressError`].
//!
//! ```
//! use coach_host::radio::RadioAddress;
//! let a: RadioAddress = "serial:/dev/ttyUSB0@1000000".parse().unwrap();
//! assert_eq!((a.path.to_str(), a.baud), (Some("/dev/ttyUSB0"), 1_000_000));
//! assert_eq!("serial:/dev/ttyACM0".parse::<RadioAddress>().unwrap().baud, 115_200);
//! assert!("serial:/x@0".parse::<RadioAddress>().is_err());
//! ```

use std::fmt;
use std::path::PathBuf;
use std::str::FromStr;

/// The baud rate of an address that names none: the base station's rate.
pub const DEFAULT_BAUD: u32 = 115_200;
/// The highest baud rate accepted (USB-serial bridges top out around 12 Mbaud).
pub const MAX_BAUD: u32 = 12_000_000;

/// A serial port to reach the radio base station through, 8N1.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RadioAddress {
    /// The device, e.g. `/dev/ttyUSB0`, or a symlink to one.
    pub path: PathBuf,
    /// Bits per second.
    pub baud: u32,
}

impl RadioAddress {
    /// The address of `path` at `baud`.
    pub fn new(path: impl Into<PathBuf>, baud: u32) -> Self {
        RadioAddress { path: path.into(), baud }
    }

    /// How long `bytes` take on the wire at this rate, 8N1 (10 bits a byte), µs.
    pub fn wire_time_us(&self, bytes: f64) -> f64 {
        bytes * 10.0 * 1e6 / f64::from(self.baud.max(1))
    }
}

/// Why a radio address does not parse.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum AddressError {
    /// No `scheme:` prefix at all.
    #[error("'{0}' is not a radio address: expected serial:PATH[@BAUD], e.g. serial:/dev/ttyUSB0@115200")]
    MissingScheme(String),
    /// A scheme other than `serial`.
    #[error("unsupported radio scheme '{0}:' (only serial:PATH[@BAUD])")]
    UnsupportedScheme(String),
    /// `serial:` with nothing, or only a baud rate, after it.
    #[error("the serial address names no device: expected serial:PATH[@BAUD]")]
    EmptyPath,
    /// The baud rate is not a whole number.
    #[error("'{0}' is not a baud rate")]
    BadBaud(String),
    /// The baud rate is 0 or above [`MAX_BAUD`].
    #[error("baud rate {0} is out of range (1 to {MAX_BAUD})")]
    BaudOutOfRange(u64),
}

impl FromStr for RadioAddress {
    type Err = AddressError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let (scheme, rest) = s.split_once(':').ok_or_else(|| AddressError::MissingScheme(s.to_owned()))?;
        if scheme != "serial" {
            return Err(AddressError::UnsupportedScheme(scheme.to_owned()));
        }
        let (path, baud) = match rest.rsplit_once('@') {
            Some((path, baud)) => (path, parse_baud(baud)?),
            None => (rest, DEFAULT_BAUD),
        };
        if path.is_empty() {
            return Err(AddressError::EmptyPath);
        }
        Ok(RadioAddress::new(path, baud))
    }
}

fn parse_baud(s: &str) -> Result<u32, AddressError> {
    if s.is_empty() || !s.bytes().all(|b| b.is_ascii_digit()) {
        return Err(AddressError::BadBaud(s.to_owned()));
    }
    let baud: u64 = s.parse().map_err(|_| AddressError::BaudOutOfRange(u64::MAX))?;
    u32::try_from(baud).ok().filter(|b| (1..=MAX_BAUD).contains(b)).ok_or(AddressError::BaudOutOfRange(baud))
}

impl fmt::Display for RadioAddress {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "serial:{}@{}", self.path.display(), self.baud)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn good_addresses_parse_and_print_back() {
        let a: RadioAddress = "serial:/dev/ttyUSB0@115200".parse().unwrap();
        assert_eq!(a, RadioAddress::new("/dev/ttyUSB0", 115_200));
        assert_eq!(a.to_string(), "serial:/dev/ttyUSB0@115200");
        assert_eq!("serial:/tmp/radio".parse::<RadioAddress>().unwrap().baud, DEFAULT_BAUD);
        assert_eq!("serial:rel/path@12000000".parse::<RadioAddress>().unwrap().baud, MAX_BAUD);
    }

    #[test]
    fn bad_addresses_get_their_own_errors() {
        let err = |s: &str| s.parse::<RadioAddress>().unwrap_err();
        assert_eq!(err("serial:"), AddressError::EmptyPath);
        assert_eq!(err("serial:@9600"), AddressError::EmptyPath);
        assert_eq!(err("serial:/x@0"), AddressError::BaudOutOfRange(0));
        assert_eq!(err("serial:/x@99999999999999999999999"), AddressError::BaudOutOfRange(u64::MAX));
        assert_eq!(err("serial:/x@12000001"), AddressError::BaudOutOfRange(12_000_001));
        assert_eq!(err("serial:/x@fast"), AddressError::BadBaud("fast".into()));
        assert_eq!(err("serial:/x@"), AddressError::BadBaud(String::new()));
        assert_eq!(err("serial:/x@-5"), AddressError::BadBaud("-5".into()));
        assert_eq!(err("tcp:127.0.0.1:5000"), AddressError::UnsupportedScheme("tcp".into()));
        assert_eq!(err("/dev/ttyUSB0"), AddressError::MissingScheme("/dev/ttyUSB0".into()));
        assert!(err("tcp:x").to_string().contains("only serial:PATH"));
    }

    #[test]
    fn wire_time_counts_ten_bits_a_byte() {
        let a = RadioAddress::new("/x", 115_200);
        assert!((a.wire_time_us(18.0) - 1562.5).abs() < 1e-9);
    }
}
