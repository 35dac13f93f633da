//! `coach run --view --port 0` as a process: a fake FIRASim vision sender on loopback drives the
//! loop in lockstep (one command datagram received per frame sent), and a plain HTTP client reads
//! the viewer's server-sent event stream, whose frames must carry the sent positions, in order.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpStream, UdpSocket};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use coach_host::net::fira::Environment;
use coach_host::run::bench::fake_environment;
use prost::Message;

const COACH: &str = env!("CARGO_BIN_EXE_coach");
const FRAMES: u32 = 40;

/// A port free a moment ago (the child binds it right after).
fn free_udp_port() -> u16 {
    UdpSocket::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

/// Reads one chunked HTTP body, chunk by chunk, into server-sent events (`event`, `data`).
struct EventStream {
    reader: BufReader<TcpStream>,
    text: String,
}

impl EventStream {
    fn open(addr: &str, path: &str) -> EventStream {
        let mut stream = TcpStream::connect(addr).expect("the viewer accepts connections");
        stream.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
        write!(stream, "GET {path} HTTP/1.1\r\nHost: {addr}\r\nAccept: text/event-stream\r\n\r\n").unwrap();
        let mut reader = BufReader::new(stream);
        let mut head = String::new();
        loop {
            let mut line = String::new();
            assert!(reader.read_line(&mut line).unwrap() > 0, "the response ended in its head: {head}");
            if line == "\r\n" {
                break;
            }
            head.push_str(&line);
        }
        assert!(head.starts_with("HTTP/1.1 200"), "{head}");
        assert!(head.contains("text/event-stream"), "{head}");
        assert!(head.to_ascii_lowercase().contains("transfer-encoding: chunked"), "{head}");
        EventStream { reader, text: String::new() }
    }

    /// Reads one chunk; false once the body or the connection has ended.
    fn read_chunk(&mut self) -> bool {
        let mut size = String::new();
        if self.reader.read_line(&mut size).unwrap_or(0) == 0 {
            return false;
        }
        let size = usize::from_str_radix(size.trim(), 16).expect("a chunk size");
        let mut body = vec![0u8; size + 2];
        if size == 0 || self.reader.read_exact(&mut body).is_err() {
            return false;
        }
        self.text.push_str(std::str::from_utf8(&body[..size]).unwrap());
        true
    }

    /// The next event that is not a comment.
    fn next(&mut self) -> (String, String) {
        self.try_next().unwrap_or_else(|| panic!("the stream ended early: {}", self.text))
    }

    /// The next event that is not a comment, if the stream goes on.
    fn try_next(&mut self) -> Option<(String, String)> {
        loop {
            if let Some(end) = self.text.find("\n\n") {
                let block: String = self.text.drain(..end + 2).collect();
                let field =
                    |name: &str| block.lines().find_map(|l| l.strip_prefix(name).map(|v| v.trim_start().to_string()));
                if let Some(event) = field("event:") {
                    return Some((event, field("data:").unwrap_or_default()));
                }
                continue;
            }
            if !self.read_chunk() {
                return None;
            }
        }
    }
}

fn spawn_run(vision: u16, commands: u16) -> Child {
    Command::new(COACH)
        .args(["run", "--vision", &format!("firasim://127.0.0.1:{vision}")])
        .args(["--commands", &format!("firasim://127.0.0.1:{commands}")])
        .args(["--team", "yellow", "--policy", "balanced", "--duration", "60", "--quiet", "--view", "--port", "0"])
        .env("RUST_LOG", "warn")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the coach binary runs")
}

fn wait(child: &mut Child, limit: Duration) -> std::process::ExitStatus {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            panic!("coach run ran on for more than {limit:?} after SIGTERM");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn near(got: &serde_json::Value, want: f64) -> bool {
    got.as_f64().is_some_and(|g| (g - want).abs() <= 0.0011)
}

#[test]
fn the_viewer_streams_each_processed_frame_in_order() {
    let commands = UdpSocket::bind("127.0.0.1:0").unwrap();
    commands.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let vision = free_udp_port();
    let mut child = spawn_run(vision, commands.local_addr().unwrap().port());
    let (lines_tx, lines) = mpsc::channel();
    let stderr = BufReader::new(child.stderr.take().unwrap());
    std::thread::spawn(move || {
        for line in stderr.lines().map_while(Result::ok) {
            let _ = lines_tx.send(line);
        }
    });
    let mut log = Vec::new();
    let url = loop {
        let line = lines.recv_timeout(Duration::from_secs(20)).unwrap_or_else(|_| panic!("no viewer URL: {log:?}"));
        if let Some(url) = line.strip_prefix("coach run: watch the match at ") {
            break url.to_string();
        }
        log.push(line);
    };
    let addr = url.strip_prefix("http://").and_then(|u| u.strip_suffix('/')).expect("http://ADDR/").to_string();
    assert!(addr.starts_with("127.0.0.1:") && !addr.ends_with(":0"), "{addr}");
    let mut stream = EventStream::open(&addr, "/live?from=0");

    let tx = UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut sent: Vec<Environment> = Vec::new();
    let mut buf = [0u8; 512];
    for i in 1..=FRAMES {
        let env = fake_environment(i);
        tx.send_to(&env.encode_to_vec(), ("127.0.0.1", vision)).unwrap();
        commands.recv(&mut buf).expect("a command answers each frame within 5 s");
        sent.push(env);
    }

    for (index, env) in sent.iter().enumerate() {
        let (event, data) = stream.next();
        assert_eq!(event, "frame", "{data}");
        let frame: serde_json::Value = serde_json::from_str(&data).unwrap();
        assert_eq!(frame["index"], index as u64, "frames come in order, none dropped");
        let vision = env.frame.as_ref().unwrap();
        let ball = vision.ball.as_ref().unwrap();
        let got = &frame["ball"];
        assert!(near(&got[0], ball.x) && near(&got[1], ball.y), "frame {index}: ball {got} against {ball:?}");
        assert!(near(&frame["time"], f64::from(env.step) / 1000.0), "frame {index}: time {}", frame["time"]);
        let robots = frame["robots"].as_array().unwrap();
        assert_eq!(robots.len(), 6);
        for (team, sent) in [("Yellow", &vision.robots_yellow), ("Blue", &vision.robots_blue)] {
            for r in sent {
                let got = robots.iter().find(|g| g["team"] == team && g["id"] == r.robot_id).expect("each robot sent");
                assert!(near(&got["x"], r.x) && near(&got["y"], r.y), "frame {index}: {got} against {r:?}");
                assert_eq!(got["role"].is_string(), team == "Yellow", "roles for our team only: {got}");
            }
        }
        assert_eq!(frame["formations"]["yellow"], "GDA");
        assert_eq!(frame["formations"]["blue"], serde_json::Value::Null);
    }

    Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap();
    let status = wait(&mut child, Duration::from_secs(10));
    let after: Vec<String> = std::iter::from_fn(|| stream.try_next()).map(|(event, _)| event).collect();
    assert!(after.iter().all(|e| e == "end"), "no frame beyond those sent: {after:?}");
    let rest: Vec<String> = lines.try_iter().collect();
    assert!(status.success(), "{status:?}: {log:?} {rest:?}");
    let summary = format!("the viewer showed {FRAMES} frames, dropped 0");
    assert!(rest.iter().any(|l| l.contains(&summary)), "{rest:?}");
}
