//! The viewer's HTTP server: the page's embedded files, the timeline JSON and the live stream, on
//! 127.0.0.1 only.
//!
//! The server knows a fixed table of paths and nothing else: it never touches the file system,
//! so no request can reach a file outside its own. A path that tries to (`..`, its percent
//! encodings, backslashes, absolute-form targets, NUL bytes) is refused with 400, any other
//! unknown path with 404, any method but GET and HEAD with 405. Requests are answered by a pool
//! of [`WORKERS`] threads, so a client that asks for the whole timeline and never reads it holds
//! one worker, never the others; with every worker busy and [`QUEUED`] requests waiting, a new
//! one is answered 503 at once. The live stream gets a thread of its own. Malformed requests
//! never panic it: tiny_http answers what it cannot parse with 400 itself, and every response
//! here is built without `unwrap`.

use std::io::{self, Cursor, Write};
use std::net::{Ipv4Addr, SocketAddr, SocketAddrV4};
use std::sync::mpsc::{self, Receiver, SyncSender, TrySendError};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

use tiny_http::{Header, Method, Request, Response, Server, StatusCode};

use super::ViewError;
use super::assets;
use super::live::{self, LiveTimeline};

/// Threads answering requests (the live stream aside).
pub const WORKERS: usize = 4;
/// Requests that may wait for a worker before new ones are turned away with 503.
pub const QUEUED: usize = 32;

/// What a server shows.
#[derive(Clone)]
pub enum Source {
    /// A finished match: the timeline's JSON, served as is.
    Replay(Arc<Vec<u8>>),
    /// A match being played: the frames so far, then the live stream.
    Live(Arc<LiveTimeline>),
}

/// A running viewer server; dropping it stops it.
pub struct ViewServer {
    server: Arc<Server>,
    addr: SocketAddr,
    source: Source,
    thread: Option<JoinHandle<()>>,
}

impl ViewServer {
    /// Binds 127.0.0.1:`port` (0: any free port) and serves `source` on a background thread.
    pub fn start(port: u16, source: Source) -> Result<ViewServer, ViewError> {
        let wanted = SocketAddr::V4(SocketAddrV4::new(Ipv4Addr::LOCALHOST, port));
        let server = Server::http(wanted).map_err(|e| ViewError::Bind { addr: wanted, reason: e.to_string() })?;
        let addr = server.server_addr().to_ip().unwrap_or(wanted);
        let server = Arc::new(server);
        let thread = {
            let (server, source) = (Arc::clone(&server), source.clone());
            std::thread::Builder::new().name("coach-view".into()).spawn(move || serve(&server, &source))?
        };
        Ok(ViewServer { server, addr, source, thread: Some(thread) })
    }

    /// The address it listens on.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// The page's address.
    pub fn url(&self) -> String {
        format!("http://{}/", self.addr)
    }

    /// Serves until the process ends.
    pub fn wait(mut self) {
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for ViewServer {
    fn drop(&mut self) {
        if let Source::Live(live) = &self.source {
            live.close();
        }
        self.server.unblock();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// Starts the workers; the returned sender hands them requests, and dropping it stops them.
type Pool = (SyncSender<(Request, Route)>, Vec<JoinHandle<()>>);

fn start_workers(source: &Source) -> io::Result<Pool> {
    let (send, receive) = mpsc::sync_channel::<(Request, Route)>(QUEUED);
    let receive = Arc::new(Mutex::new(receive));
    let mut workers = Vec::with_capacity(WORKERS);
    for i in 0..WORKERS {
        let (receive, source) = (Arc::clone(&receive), source.clone());
        workers
            .push(std::thread::Builder::new().name(format!("coach-view-{i}")).spawn(move || work(&receive, &source))?);
    }
    Ok((send, workers))
}

fn work(requests: &Mutex<Receiver<(Request, Route)>>, source: &Source) {
    loop {
        // The lock is held only to take one request; a poisoned lock means a worker panicked.
        let next = match requests.lock() {
            Ok(receiver) => receiver.recv(),
            Err(_) => return,
        };
        let Ok((request, route)) = next else { return };
        if let Err(e) = answer(request, route, source) {
            tracing::debug!("viewer: a client went away: {e}");
        }
    }
}

fn serve(server: &Server, source: &Source) {
    let (workers, handles) = match start_workers(source) {
        Ok(pool) => pool,
        Err(e) => {
            tracing::warn!("viewer: no threads to answer requests: {e}");
            return;
        }
    };
    for request in server.incoming_requests() {
        let route = route(request.method(), request.url());
        match (route, source) {
            (Route::Live { from }, Source::Live(live)) => {
                let from = last_event_id(&request).map_or(from, |id| id + 1);
                let live = Arc::clone(live);
                let spawned = std::thread::Builder::new()
                    .name("coach-view-live".into())
                    .spawn(move || stream(request, &live, from));
                if let Err(e) = spawned {
                    tracing::warn!("viewer: no thread for a live stream: {e}");
                }
            }
            (route, _) => match workers.try_send((request, route)) {
                Ok(()) => {}
                Err(TrySendError::Full((request, _)) | TrySendError::Disconnected((request, _))) => {
                    let busy = Response::from_data(b"the viewer is busy; try again\n".to_vec()).with_status_code(503);
                    if let Err(e) = request.respond(busy) {
                        tracing::debug!("viewer: a client went away: {e}");
                    }
                }
            },
        }
    }
    // Idle workers end when the sender goes; one still writing to a client that stopped reading
    // ends when that client goes, so the server does not wait for it.
    drop((workers, handles));
}

/// What a request asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Route {
    /// One of the page's files.
    Asset(&'static assets::Asset),
    /// The timeline as JSON.
    Timeline,
    /// The live stream, from frame `from` on.
    Live {
        /// The first frame the client wants.
        from: usize,
    },
    /// Not one of the server's paths.
    NotFound,
    /// A target that reaches outside the server's paths, or is not a path at all.
    BadRequest,
    /// A method other than GET or HEAD.
    MethodNotAllowed,
}

/// Decides what a request target asks for; pure, so every refusal is testable without a socket.
pub fn route(method: &Method, target: &str) -> Route {
    if !matches!(method, Method::Get | Method::Head) {
        return Route::MethodNotAllowed;
    }
    let (raw_path, query) = target.split_once('?').unwrap_or((target, ""));
    let Some(path) = percent_decode(raw_path) else {
        return Route::BadRequest;
    };
    if !path.starts_with('/')
        || path.starts_with("//")
        || path.contains("..")
        || path.contains('\\')
        || path.contains('\0')
        || path.contains(':')
    {
        return Route::BadRequest;
    }
    match path.as_str() {
        "/timeline.json" => Route::Timeline,
        "/live" => Route::Live { from: query_number(query, "from").unwrap_or(0) },
        other => assets::find(other).map_or(Route::NotFound, Route::Asset),
    }
}

/// Decodes `%XX` escapes; `None` for a bad escape or bytes that are not UTF-8.
fn percent_decode(s: &str) -> Option<String> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut rest = bytes;
    while let Some((&byte, tail)) = rest.split_first() {
        if byte == b'%' {
            let hex = tail.get(..2)?;
            if !hex.iter().all(u8::is_ascii_hexdigit) {
                return None;
            }
            out.push(u8::from_str_radix(std::str::from_utf8(hex).ok()?, 16).ok()?);
            rest = tail.get(2..)?;
        } else {
            out.push(byte);
            rest = tail;
        }
    }
    String::from_utf8(out).ok()
}

fn query_number(query: &str, key: &str) -> Option<usize> {
    query.split('&').find_map(|pair| pair.strip_prefix(key)?.strip_prefix('=')?.parse().ok())
}

fn last_event_id(request: &Request) -> Option<usize> {
    request.headers().iter().find(|h| h.field.equiv("Last-Event-ID")).and_then(|h| h.value.as_str().trim().parse().ok())
}

fn header(name: &str, value: &str) -> Option<Header> {
    Header::from_bytes(name.as_bytes(), value.as_bytes()).ok()
}

fn answer(request: Request, route: Route, source: &Source) -> io::Result<()> {
    let (status, content_type, body): (u16, &str, Body) = match (route, source) {
        (Route::Asset(a), _) => (200, a.content_type, Body::Static(a.bytes)),
        (Route::Timeline, Source::Replay(json)) => (200, "application/json", Body::Shared(Arc::clone(json))),
        (Route::Timeline, Source::Live(live)) => match live.snapshot_json() {
            Ok(json) => (200, "application/json", Body::Owned(json)),
            Err(e) => {
                (500, "text/plain; charset=utf-8", format!("the timeline did not serialise: {e}\n").into_bytes().into())
            }
        },
        (Route::Live { .. }, Source::Replay(_)) | (Route::NotFound, _) => {
            (404, "text/plain; charset=utf-8", Body::Static(b"not found\n"))
        }
        (Route::BadRequest, _) => (400, "text/plain; charset=utf-8", Body::Static(b"bad request\n")),
        (Route::MethodNotAllowed, _) => (405, "text/plain; charset=utf-8", Body::Static(b"only GET and HEAD\n")),
        (Route::Live { .. }, Source::Live(_)) => {
            (500, "text/plain; charset=utf-8", Body::Static(b"live stream misrouted\n"))
        }
    };
    let len = body.as_ref().len();
    let mut response = Response::new(StatusCode(status), Vec::new(), Cursor::new(body), Some(len), None);
    for h in [
        header("Content-Type", content_type),
        header("Cache-Control", "no-store"),
        header("X-Content-Type-Options", "nosniff"),
    ]
    .into_iter()
    .flatten()
    {
        response.add_header(h);
    }
    request.respond(response)
}

/// A response body, without copying what is shared or embedded.
enum Body {
    Static(&'static [u8]),
    Shared(Arc<Vec<u8>>),
    Owned(Vec<u8>),
}

impl From<Vec<u8>> for Body {
    fn from(v: Vec<u8>) -> Body {
        Body::Owned(v)
    }
}

impl AsRef<[u8]> for Body {
    fn as_ref(&self) -> &[u8] {
        match self {
            Body::Static(b) => b,
            Body::Shared(b) => b,
            Body::Owned(b) => b,
        }
    }
}

/// Answers a live-stream request by hand: tiny_http would buffer a streamed body, and server-sent
/// events must reach the page as each frame is played. The body is chunked, so it ends cleanly
/// on a connection the client may keep alive.
fn stream(request: Request, live: &LiveTimeline, from: usize) {
    let mut writer = Chunked { inner: request.into_writer(), buf: Vec::new() };
    let head = "HTTP/1.1 200 OK\r\nContent-Type: text/event-stream\r\nCache-Control: no-store\r\nTransfer-Encoding: chunked\r\n\r\n";
    let result = writer
        .inner
        .write_all(head.as_bytes())
        .and_then(|()| writer.inner.flush())
        .and_then(|()| live::stream_events(live, from, &mut writer))
        .and_then(|()| writer.finish());
    if let Err(e) = result {
        tracing::debug!("viewer: a live client went away: {e}");
    }
}

/// Chunked transfer encoding: what is written until a flush goes out as one chunk.
struct Chunked<W: Write> {
    inner: W,
    buf: Vec<u8>,
}

impl<W: Write> Chunked<W> {
    /// Sends what is left, then the last (empty) chunk.
    fn finish(&mut self) -> io::Result<()> {
        self.flush()?;
        self.inner.write_all(b"0\r\n\r\n")?;
        self.inner.flush()
    }
}

impl<W: Write> Write for Chunked<W> {
    fn write(&mut self, data: &[u8]) -> io::Result<usize> {
        self.buf.extend_from_slice(data);
        Ok(data.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        if !self.buf.is_empty() {
            write!(self.inner, "{:x}\r\n", self.buf.len())?;
            self.buf.extend_from_slice(b"\r\n");
            self.inner.write_all(&self.buf)?;
            self.buf.clear();
        }
        self.inner.flush()
    }
}

#[cfg(test)]
mod slow_client;
#[cfg(test)]
mod tests;
