//! UDP endpoints: `scheme[://ADDR:PORT]` addresses and the sockets behind them.
//!
//! A receiving address in 224.0.0.0/4 is a multicast group, joined on a given interface with
//! `SO_REUSEADDR` (several programs on one machine can listen to one vision stream); any other
//! address is bound as it is (port 0 picks a free port, as tests do). Senders set their multicast
//! interface and keep loopback on, so a group sent to on 127.0.0.1 reaches local listeners only.
//!
//! ```
//! use coach_host::net::socket::parse_endpoint;
//! use std::net::SocketAddrV4;
//! let default: SocketAddrV4 = "224.0.0.1:10002".parse().unwrap();
//! assert_eq!(parse_endpoint("firasim", "firasim", default).unwrap(), default);
//! assert_eq!(parse_endpoint("firasim://127.0.0.1:4000", "firasim", default).unwrap().port(), 4000);
//! assert!(parse_endpoint("vssref://x", "firasim", default).is_err());
//! ```

use std::io;
use std::net::{Ipv4Addr, SocketAddrV4, UdpSocket};

use socket2::{Domain, Protocol, SockAddr, Socket, Type};

/// FIRASim's vision multicast group and port.
pub const FIRASIM_VISION: SocketAddrV4 = SocketAddrV4::new(Ipv4Addr::new(224, 0, 0, 1), 10002);
/// FIRASim's command port (on the simulator's machine).
pub const FIRASIM_COMMANDS: SocketAddrV4 = SocketAddrV4::new(Ipv4Addr::LOCALHOST, 20011);
/// VSSReferee's command multicast group and port.
pub const VSSREF_COMMANDS: SocketAddrV4 = SocketAddrV4::new(Ipv4Addr::new(224, 5, 23, 2), 10003);
/// VSSReferee's placement multicast group and port.
pub const VSSREF_PLACEMENTS: SocketAddrV4 = SocketAddrV4::new(Ipv4Addr::new(224, 5, 23, 2), 10004);

/// Largest datagram read; FIRASim's are a few hundred bytes.
pub const MAX_DATAGRAM: usize = 4096;

/// Why an endpoint was not understood.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum EndpointError {
    /// The text does not start with the expected scheme.
    #[error("'{text}' is not a {scheme} endpoint: use {scheme} or {scheme}://ADDR:PORT")]
    Scheme {
        /// The text given.
        text: String,
        /// The scheme expected.
        scheme: String,
    },
    /// The part after `://` is not an IPv4 address and port.
    #[error("'{0}' is not an IPv4 address and port such as 127.0.0.1:20011")]
    Address(String),
}

/// Parses `scheme` (the default address) or `scheme://ADDR:PORT`.
pub fn parse_endpoint(text: &str, scheme: &str, default: SocketAddrV4) -> Result<SocketAddrV4, EndpointError> {
    let scheme_error = || EndpointError::Scheme { text: text.to_string(), scheme: scheme.to_string() };
    let rest = text.strip_prefix(scheme).ok_or_else(scheme_error)?;
    if rest.is_empty() {
        return Ok(default);
    }
    let addr = rest.strip_prefix("://").ok_or_else(scheme_error)?;
    addr.parse().map_err(|_| EndpointError::Address(addr.to_string()))
}

/// A socket receiving datagrams sent to `addr`: a multicast group joined on `iface`, or a plain
/// address bound as it is.
pub fn receiver(addr: SocketAddrV4, iface: Ipv4Addr) -> io::Result<UdpSocket> {
    if !addr.ip().is_multicast() {
        return UdpSocket::bind(addr);
    }
    let socket = Socket::new(Domain::IPV4, Type::DGRAM, Some(Protocol::UDP))?;
    socket.set_reuse_address(true)?;
    socket.set_reuse_port(true)?;
    // Bound to the group itself, the socket gets only that group's datagrams on this port.
    socket.bind(&SockAddr::from(addr))?;
    socket.join_multicast_v4(addr.ip(), &iface)?;
    Ok(socket.into())
}

/// A socket for sending, from `iface`, with multicast leaving through `iface` and looped back to
/// local listeners.
pub fn sender(iface: Ipv4Addr) -> io::Result<UdpSocket> {
    let socket = Socket::new(Domain::IPV4, Type::DGRAM, Some(Protocol::UDP))?;
    socket.bind(&SockAddr::from(SocketAddrV4::new(iface, 0)))?;
    socket.set_multicast_if_v4(&iface)?;
    socket.set_multicast_loop_v4(true)?;
    socket.set_multicast_ttl_v4(1)?;
    Ok(socket.into())
}

/// The next datagram waiting on `socket`, its length in `buf`; `None` when nothing came in time
/// (a non-blocking socket with nothing waiting, a read timeout, a signal).
pub fn recv_waiting(socket: &UdpSocket, buf: &mut [u8]) -> io::Result<Option<usize>> {
    match socket.recv(buf) {
        Ok(n) => Ok(Some(n)),
        Err(e)
            if matches!(e.kind(), io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut | io::ErrorKind::Interrupted) =>
        {
            Ok(None)
        }
        Err(e) => Err(e),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn endpoints_parse_or_say_why_not() {
        assert_eq!(parse_endpoint("vssref", "vssref", VSSREF_COMMANDS), Ok(VSSREF_COMMANDS));
        assert!(matches!(
            parse_endpoint("firasim://nowhere", "firasim", FIRASIM_VISION),
            Err(EndpointError::Address(_))
        ));
        assert!(matches!(parse_endpoint("firasimx", "firasim", FIRASIM_VISION), Err(EndpointError::Scheme { .. })));
        assert!(matches!(parse_endpoint("", "firasim", FIRASIM_VISION), Err(EndpointError::Scheme { .. })));
    }

    #[test]
    fn multicast_on_loopback_reaches_every_local_listener() {
        let group = SocketAddrV4::new(Ipv4Addr::new(224, 5, 23, 2), 47_000 + (std::process::id() % 1000) as u16);
        let a = receiver(group, Ipv4Addr::LOCALHOST).unwrap();
        let b = receiver(group, Ipv4Addr::LOCALHOST).unwrap();
        let tx = sender(Ipv4Addr::LOCALHOST).unwrap();
        tx.send_to(b"hello", group).unwrap();
        for rx in [a, b] {
            rx.set_read_timeout(Some(Duration::from_secs(2))).unwrap();
            let mut buf = [0u8; 16];
            let (n, _) = rx.recv_from(&mut buf).unwrap();
            assert_eq!(&buf[..n], b"hello");
        }
    }

    #[test]
    fn nothing_waiting_is_none_and_a_datagram_its_length() {
        let rx = receiver(SocketAddrV4::new(Ipv4Addr::LOCALHOST, 0), Ipv4Addr::LOCALHOST).unwrap();
        rx.set_nonblocking(true).unwrap();
        let mut buf = [0u8; 16];
        assert_eq!(recv_waiting(&rx, &mut buf).unwrap(), None);
        let tx = sender(Ipv4Addr::LOCALHOST).unwrap();
        tx.send_to(b"frame", rx.local_addr().unwrap()).unwrap();
        rx.set_nonblocking(false).unwrap();
        rx.set_read_timeout(Some(Duration::from_secs(2))).unwrap();
        assert_eq!(recv_waiting(&rx, &mut buf).unwrap(), Some(5));
        assert_eq!(&buf[..5], b"frame");
        rx.set_read_timeout(Some(Duration::from_millis(20))).unwrap();
        assert_eq!(recv_waiting(&rx, &mut buf).unwrap(), None, "a read timeout is nothing waiting too");
    }
}
