//! Regression (hardening issue, defect 1): the server answered every request on its one thread,
//! so a client that asked for a full match's timeline (23 MB) and never read it made every other
//! request wait until it went away.

use super::*;
use std::io::Read;
use std::net::TcpStream;
use std::time::{Duration, Instant};

fn request(addr: SocketAddr, target: &str) -> TcpStream {
    let mut s = TcpStream::connect(addr).unwrap();
    write!(s, "GET {target} HTTP/1.1\r\nHost: localhost\r\nConnection: close\r\n\r\n").unwrap();
    s
}

#[test]
fn a_client_that_never_reads_does_not_hold_up_the_others() {
    let timeline = Arc::new(vec![b' '; 64 << 20]);
    let server = ViewServer::start(0, Source::Replay(timeline)).unwrap();
    let stuck: Vec<TcpStream> = (0..2).map(|_| request(server.addr(), "/timeline.json")).collect();
    std::thread::sleep(Duration::from_millis(200));
    let started = Instant::now();
    let mut page = request(server.addr(), "/");
    page.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
    let mut answer = String::new();
    page.read_to_string(&mut answer).unwrap();
    assert!(answer.starts_with("HTTP/1.1 200"), "{}", &answer[..answer.len().min(200)]);
    assert!(started.elapsed() < Duration::from_secs(10), "the page took {:?}", started.elapsed());
    drop(stuck);
}
