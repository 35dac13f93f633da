//! The browser viewer end to end: a short simulated match served to headless Chromium (Debian's
//! `chromium`, which `.ci/run` installs), the robots drawn where the timeline says, `?frame=N`
//! moving them, a screenshot with the teams' colours where the robots are, the exported file
//! playing offline, the live stream, and the server's refusals.
//!
//! Screenshots and exports land in `target/view-test/`.

use std::io::{BufRead, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::{Arc, OnceLock};
use std::time::{Duration, Instant};

use coach_core::formation::Formation;
use coach_core::world::TeamColor;
use coach_host::recording::play_recorded;
use coach_host::sim::game::{Match, MatchConfig};
use coach_host::sim::referee::RefereeConfig;
use coach_host::team::TeamSpec;
use coach_host::view::Timeline;
use coach_host::view::live::{self, LiveTimeline};
use coach_host::view::server::{Source, ViewServer};
use serde_json::Value;

const CHROMIUM: &str = "/usr/bin/chromium";
/// Far more than Chromium needs to load and draw the page, even on a loaded 2-core machine.
const CHROMIUM_TIMEOUT: Duration = Duration::from_secs(90);
const YELLOW_RGB: [u8; 3] = [0xf2, 0xc4, 0x0f];
const BLUE_RGB: [u8; 3] = [0x1e, 0x6e, 0xff];

fn chromium() -> PathBuf {
    let path = std::env::var_os("CHROMIUM").map_or_else(|| PathBuf::from(CHROMIUM), PathBuf::from);
    assert!(
        path.is_file(),
        "headless Chromium is missing at {}: install it with `apt-get install -y chromium` (.ci/run does), or set CHROMIUM to its path",
        path.display()
    );
    path
}

fn out_dir() -> PathBuf {
    let tmp = Path::new(env!("CARGO_TARGET_TMPDIR"));
    let dir = tmp.parent().unwrap_or(tmp).join("view-test");
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs headless Chromium on `url` with `extra` flags and a fresh profile; returns its stdout.
fn run_chromium(url: &str, extra: &[String]) -> String {
    static RUN: AtomicU32 = AtomicU32::new(0);
    let profile = std::env::temp_dir().join(format!(
        "coach-view-chromium-{}-{}",
        std::process::id(),
        RUN.fetch_add(1, Ordering::Relaxed)
    ));
    let mut child = Command::new(chromium())
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
            "--hide-scrollbars",
            "--force-device-scale-factor=1",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(extra)
        .arg(url)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("chromium starts");
    let mut stdout = child.stdout.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = stdout.read_to_string(&mut s);
        s
    });
    let started = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if started.elapsed() > CHROMIUM_TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            panic!("chromium did not finish {url} within {CHROMIUM_TIMEOUT:?}");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let out = reader.join().unwrap();
    let _ = std::fs::remove_dir_all(&profile);
    assert!(status.success(), "chromium failed on {url}: {status}");
    out
}

fn dump_dom(url: &str) -> String {
    run_chromium(url, &["--dump-dom".into(), "--virtual-time-budget=10000".into()])
}

/// What the page says it drew, from `<pre id="drawn">` in a dumped DOM.
fn drawn(dom: &str) -> Value {
    let start = dom
        .find("id=\"drawn\"")
        .unwrap_or_else(|| panic!("no drawn element in the DOM:\n{}", &dom[..dom.len().min(2000)]));
    let open = start + dom[start..].find('>').unwrap() + 1;
    let close = open + dom[open..].find("</pre>").unwrap();
    let text = dom[open..close].replace("&lt;", "<").replace("&gt;", ">").replace("&amp;", "&");
    assert!(
        !text.is_empty(),
        "the page drew nothing; its error, if any: {:?}",
        dom.find("data-error").map(|i| &dom[i..(i + 200).min(dom.len())])
    );
    serde_json::from_str(&text).unwrap()
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// The match every test draws: three seconds of the ball-position coach against balanced.
/// The recording every test draws, written once: a match of 2 × 1.5 s (180 frames), the
/// ball-position coach against balanced, recorded as `coach play --record` records.
fn recording() -> &'static Path {
    static PATH: OnceLock<PathBuf> = OnceLock::new();
    PATH.get_or_init(|| {
        let path = out_dir().join("match.rec");
        let referee = RefereeConfig { half_secs: 1.5, ..RefereeConfig::default() };
        let config = MatchConfig { seed: 11, referee, ..MatchConfig::default() };
        let recorded =
            play_recorded(&path, config, &TeamSpec::BallCoach, &TeamSpec::Fixed(Formation::BALANCED)).unwrap();
        assert_eq!(recorded.frames, 180);
        path
    })
}

/// The timeline of [`recording`], as `coach view` reads it.
fn short_timeline() -> Timeline {
    let timeline = coach_host::view::load_timeline(recording()).unwrap();
    assert_eq!(timeline.frames.len(), 180);
    timeline
}

/// A `coach` process this test started, killed when dropped.
struct Coach(std::process::Child);

impl Drop for Coach {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Starts `coach view FILE --port 0` and returns it with the page's address it printed.
fn coach_view(file: &Path) -> (Coach, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_coach"))
        .arg("view")
        .arg(file)
        .args(["--port", "0"])
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap();
    let stdout = child.stdout.take().unwrap();
    let coach = Coach(child);
    let mut line = String::new();
    std::io::BufReader::new(stdout).read_line(&mut line).unwrap();
    let url = line
        .split_whitespace()
        .find(|w| w.starts_with("http://127.0.0.1:"))
        .unwrap_or_else(|| panic!("no address in {line:?}"));
    (coach, url.to_string())
}

fn serve(timeline: &Timeline) -> ViewServer {
    let server = ViewServer::start(0, Source::Replay(Arc::new(serde_json::to_vec(timeline).unwrap()))).unwrap();
    assert!(server.addr().ip().is_loopback(), "the viewer listens on loopback only");
    server
}

/// Checks that the page drew frame `n` of `timeline`, every robot and the ball where the
/// timeline puts them, mapped onto the field the page drew (to scale); returns the robots'
/// canvas pixels by (team, id).
fn check_drawn(timeline: &Timeline, n: usize, d: &Value) -> Vec<(String, u64, f64, f64)> {
    assert_eq!(d["frame"].as_u64(), Some(n as u64), "{d}");
    let frame = &timeline.frames[n];
    let g = &timeline.field;
    let rect: Vec<f64> = d["field_rect"].as_array().unwrap().iter().map(f).collect();
    let (w, h) = (rect[2] - rect[0], rect[3] - rect[1]);
    assert!(w > 300.0 && h > 200.0, "field drawn {w} × {h} px");
    assert!((w / h - f64::from(g.length / g.width)).abs() < 1e-3, "the field is not to scale: {w} × {h}");
    for goal in d["goals"].as_array().unwrap() {
        let r: Vec<f64> = goal.as_array().unwrap().iter().map(f).collect();
        assert!(((r[3] - r[1]) / h - f64::from(g.goal_width / g.width)).abs() < 1e-3, "goal width not to scale: {r:?}");
        assert!(
            ((r[2] - r[0]) / w - f64::from(g.goal_depth / g.length)).abs() < 1e-3,
            "goal depth not to scale: {r:?}"
        );
    }
    let to_px = |x: f32, y: f32| {
        (
            rect[0] + (f64::from(x) + f64::from(g.length) / 2.0) / f64::from(g.length) * w,
            rect[1] + (f64::from(g.width) / 2.0 - f64::from(y)) / f64::from(g.width) * h,
        )
    };
    let robots = d["robots"].as_array().unwrap();
    assert_eq!(robots.len(), frame.robots.len());
    assert_eq!(robots.len(), 6);
    let mut out = Vec::new();
    for r in &frame.robots {
        let team = format!("{:?}", r.team);
        let got = robots
            .iter()
            .find(|v| v["team"].as_str() == Some(team.as_str()) && v["id"].as_u64() == Some(u64::from(r.id)))
            .unwrap_or_else(|| panic!("{team} {} not drawn: {d}", r.id));
        let (ex, ey) = to_px(r.x, r.y);
        let (gx, gy) = (f(&got["px"]), f(&got["py"]));
        assert!(
            (gx - ex).abs() < 0.5 && (gy - ey).abs() < 0.5,
            "{team} {} drawn at ({gx}, {gy}), the timeline says ({ex}, {ey})",
            r.id
        );
        assert_eq!(got["role"].as_str().map(str::to_string), r.role.map(|role| format!("{role:?}")));
        out.push((team, u64::from(r.id), gx, gy));
    }
    let ball = frame.ball.unwrap();
    let (bx, by) = to_px(ball[0], ball[1]);
    assert!((f(&d["ball"][0]) - bx).abs() < 0.5 && (f(&d["ball"][1]) - by).abs() < 0.5, "ball: {d}");
    out
}

#[test]
fn the_page_draws_the_robots_where_the_timeline_says_and_scrubbing_moves_them() {
    let timeline = short_timeline();
    let (_coach, url) = coach_view(recording());
    let (a, b) = (20, 175);
    let at_a = check_drawn(&timeline, a, &drawn(&dump_dom(&format!("{url}?frame={a}"))));
    let shot = out_dir().join("frame175.png");
    let _ = std::fs::remove_file(&shot);
    let dom = run_chromium(
        &format!("{url}?frame={b}"),
        &[
            "--dump-dom".into(),
            "--virtual-time-budget=10000".into(),
            format!("--screenshot={}", shot.display()),
            "--window-size=1280,1000".into(),
        ],
    );
    let d = drawn(&dom);
    let at_b = check_drawn(&timeline, b, &d);
    let moved = at_a.iter().zip(&at_b).map(|(p, q)| (p.2 - q.2).hypot(p.3 - q.3)).fold(0.0, f64::max);
    assert!(moved > 10.0, "scrubbing from frame {a} to {b} moved no robot more than {moved:.1} px");
    check_screenshot(&shot, &timeline, b, &d, &at_b);
}

/// The screenshot exists, is a real picture, and shows each robot that stands clear of the
/// others and the ball in its team's colour.
fn check_screenshot(shot: &Path, timeline: &Timeline, n: usize, d: &Value, robots: &[(String, u64, f64, f64)]) {
    let bytes = std::fs::read(shot).unwrap_or_else(|e| panic!("no screenshot at {}: {e}", shot.display()));
    assert!(bytes.len() > 10_000, "a {} byte screenshot is too small to show a match", bytes.len());
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    assert!(channels >= 3, "{:?}", info.color_type);
    let pixel = |x: f64, y: f64| {
        let i = (y.round() as usize * info.width as usize + x.round() as usize) * channels;
        [buf[i], buf[i + 1], buf[i + 2]]
    };
    let canvas = &d["canvas"];
    let sx = f(&canvas["css_width"]) / f(&canvas["width"]);
    let sy = f(&canvas["css_height"]) / f(&canvas["height"]);
    let frame = &timeline.frames[n];
    let ball = frame.ball.unwrap();
    let mut checked = 0;
    for (team, id, x, y) in robots {
        let r = frame.robots.iter().find(|r| format!("{:?}", r.team) == *team && u64::from(r.id) == *id).unwrap();
        let clear_of_robots = frame.robots.iter().all(|o| std::ptr::eq(o, r) || (o.x - r.x).hypot(o.y - r.y) > 0.09);
        let clear_of_ball = (ball[0] - r.x).hypot(ball[1] - r.y) > 0.06;
        if !(clear_of_robots && clear_of_ball) {
            continue;
        }
        let (sx_px, sy_px) = (f(&canvas["left"]) + x * sx, f(&canvas["top"]) + y * sy);
        assert!(sx_px < f64::from(info.width) && sy_px < f64::from(info.height), "robot off the screenshot");
        let want = if r.team == TeamColor::Yellow { YELLOW_RGB } else { BLUE_RGB };
        let got = pixel(sx_px, sy_px);
        let close = got.iter().zip(want).all(|(g, w)| (i16::from(*g) - i16::from(w)).abs() <= 40);
        assert!(
            close,
            "{team} {id} at ({sx_px:.0}, {sy_px:.0}) in the screenshot is {got:?}, not its team's colour {want:?}"
        );
        checked += 1;
    }
    assert!(checked >= 2, "only {checked} robots stood clear enough to check their colour");
}

#[test]
fn the_exported_file_plays_offline_with_nothing_outside_it() {
    let timeline = short_timeline();
    let path = out_dir().join("match.html");
    let status = Command::new(env!("CARGO_BIN_EXE_coach"))
        .arg("view")
        .arg(recording())
        .arg("--export")
        .arg(&path)
        .stdout(Stdio::null())
        .status()
        .unwrap();
    assert!(status.success(), "coach view --export: {status}");
    let html = std::fs::read_to_string(&path).unwrap();
    for outside in ["http://", "https://", "src=", "href=", "url(", "@import"] {
        assert!(!html.contains(outside), "the exported file refers to something outside it: {outside}");
    }
    let n = 90;
    let d = drawn(&dump_dom(&format!("file://{}?frame={n}", path.display())));
    check_drawn(&timeline, n, &d);
}

/// Sends `request` raw and returns the status code of the answer (0 if the server closed the
/// connection without one).
fn status_of(addr: SocketAddr, request: &[u8]) -> u16 {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
    s.write_all(request).unwrap();
    // Nothing more is coming: a server waiting for the rest of a garbled request sees the end.
    let _ = s.shutdown(std::net::Shutdown::Write);
    let mut head = Vec::new();
    let mut byte = [0u8; 1];
    while !head.ends_with(b"\r\n") {
        match s.read(&mut byte) {
            Ok(1) => head.push(byte[0]),
            _ => break,
        }
    }
    let line = String::from_utf8_lossy(&head);
    line.split_whitespace().nth(1).and_then(|c| c.parse().ok()).unwrap_or(0)
}

fn get(addr: SocketAddr, target: &str) -> u16 {
    status_of(addr, format!("GET {target} HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n").as_bytes())
}

#[test]
fn the_server_refuses_paths_outside_its_files_and_survives_bad_requests() {
    let timeline = short_timeline();
    let server = serve(&timeline);
    let addr = server.addr();
    assert_eq!(get(addr, "/"), 200);
    assert_eq!(get(addr, "/viewer.js"), 200);
    assert_eq!(get(addr, "/timeline.json?x=1"), 200);
    for target in [
        "/../Cargo.toml",
        "/../../../../etc/passwd",
        "/%2e%2e/Cargo.toml",
        "/%2E%2E%2F%2E%2E%2Fetc%2Fpasswd",
        "/.%2e/src/lib.rs",
        "/..%5c..%5cCargo.toml",
        "//etc/passwd",
        "http://127.0.0.1/../Cargo.toml",
        "/%zz",
    ] {
        let code = get(addr, target);
        assert!(code == 400 || code == 404, "{target} got {code}");
    }
    for target in ["/etc/passwd", "/Cargo.toml", "/src/view/mod.rs", "/assets/viewer.js", "/live"] {
        assert_eq!(get(addr, target), 404, "{target}");
    }
    assert_eq!(status_of(addr, b"POST / HTTP/1.1\r\nHost: x\r\nContent-Length: 0\r\nConnection: close\r\n\r\n"), 405);
    for garbage in [&b"\x00\x01\x02 nonsense\r\n\r\n"[..], b"GET\r\n\r\n", b"GET / HTTP/9.9\r\n\r\n", &[0xff; 3000]] {
        let code = status_of(addr, garbage);
        assert!(code == 0 || (400..600).contains(&code), "garbage got {code}");
    }
    assert_eq!(get(addr, "/index.html"), 200, "the server still answers after bad requests");
}

/// A match of 2 × 0.5 s played live at real time, once a page has opened the live stream (at
/// once when `wait` is false).
fn live_server(wait: bool) -> (ViewServer, std::thread::JoinHandle<Timeline>) {
    let referee = RefereeConfig { half_secs: 0.5, ..RefereeConfig::default() };
    let mut m = Match::new(
        MatchConfig { seed: 2, referee, ..MatchConfig::default() },
        TeamSpec::BallCoach.build(),
        TeamSpec::BallCoach.build(),
    );
    let live = Arc::new(LiveTimeline::new(Timeline::for_match(&mut m)));
    let server = ViewServer::start(0, Source::Live(Arc::clone(&live))).unwrap();
    let player = std::thread::spawn(move || {
        if wait {
            assert!(live.wait_for_stream(CHROMIUM_TIMEOUT), "no page opened the live stream");
        }
        live::play_into(&mut m, &live, 1.0);
        serde_json::from_slice(&live.snapshot_json().unwrap()).unwrap()
    });
    (server, player)
}

/// The body of a chunked response, read until its last chunk.
fn read_chunked(s: &mut TcpStream) -> (String, String) {
    let mut raw = Vec::new();
    let mut buf = [0u8; 4096];
    while !raw.ends_with(b"\r\n0\r\n\r\n") {
        let n = s.read(&mut buf).unwrap();
        assert!(n > 0, "the stream closed before its last chunk");
        raw.extend_from_slice(&buf[..n]);
    }
    let text = String::from_utf8(raw).unwrap();
    let (head, mut rest) = text.split_once("\r\n\r\n").unwrap();
    let mut body = String::new();
    loop {
        let (size, after) = rest.split_once("\r\n").unwrap();
        let size = usize::from_str_radix(size, 16).unwrap();
        if size == 0 {
            break;
        }
        body.push_str(&after[..size]);
        rest = after[size..].strip_prefix("\r\n").unwrap();
    }
    (head.to_string(), body)
}

#[test]
fn the_live_stream_carries_every_frame_as_it_is_played() {
    let (server, player) = live_server(false);
    let mut s = TcpStream::connect(server.addr()).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(60))).unwrap();
    s.write_all(b"GET /live?from=0 HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n").unwrap();
    let (head, text) = read_chunked(&mut s);
    let timeline = player.join().unwrap();
    assert!(head.starts_with("HTTP/1.1 200"), "{head}");
    assert!(head.contains("Content-Type: text/event-stream"), "{head}");
    assert!(text.ends_with("event: end\ndata: {}\n\n"));
    let frames: Vec<Value> = text
        .lines()
        .zip(text.lines().skip(1))
        .filter(|(a, _)| *a == "event: frame")
        .map(|(_, d)| serde_json::from_str(d.strip_prefix("data: ").unwrap()).unwrap())
        .collect();
    assert_eq!(frames.len(), timeline.frames.len());
    assert_eq!(frames.len(), 61);
    assert!(!timeline.live);
    for (i, fr) in frames.iter().enumerate() {
        assert_eq!(fr["index"].as_u64(), Some(i as u64));
    }
    assert_eq!(get(server.addr(), "/"), 200, "the server still answers");
}

#[test]
fn a_page_opened_during_a_live_match_follows_it_to_the_end() {
    let (server, player) = live_server(true);
    let dom = dump_dom(&server.url());
    let timeline = player.join().unwrap();
    let last = timeline.frames.len() - 1;
    check_drawn(&timeline, last, &drawn(&dom));
    assert!(
        dom.contains(&format!("data-streamed=\"{}\"", timeline.frames.len())),
        "the page opened before kick-off, so every frame came over the live stream: {}",
        &dom[dom.find("<body").unwrap_or(0)..][..200]
    );
}

#[test]
fn bad_command_lines_exit_with_code_2() {
    let coach = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_coach"))
            .args(args)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .unwrap()
    };
    assert_eq!(coach(&["view", "/no/such/recording.rec"]).code(), Some(2));
    assert_eq!(coach(&["view", "--port", "99999", "x"]).code(), Some(2));
    assert_eq!(coach(&["play", "--view", "--matches", "2"]).code(), Some(2));
    assert_eq!(coach(&["play", "--view", "--view-speed", "0"]).code(), Some(2));
    assert_eq!(coach(&["play", "--port", "9000"]).code(), Some(2), "--port without --view");
    let not_a_recording = out_dir().join("not-a-recording.txt");
    std::fs::write(&not_a_recording, "hello").unwrap();
    let status = coach(&["view", not_a_recording.to_str().unwrap()]);
    assert!(!status.success(), "a file that is neither a recording nor a timeline is refused");
}
