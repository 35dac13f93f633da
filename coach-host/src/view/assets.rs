//! The page's files, embedded in the binary: plain HTML, CSS and JavaScript, no build step.

/// One embedded file.
#[derive(Debug, PartialEq, Eq)]
pub struct Asset {
    /// The path the server answers it on.
    pub path: &'static str,
    /// Its `Content-Type`.
    pub content_type: &'static str,
    /// Its bytes.
    pub bytes: &'static [u8],
}

/// The page.
pub const INDEX_HTML: &str = include_str!("assets/index.html");
/// The page's style sheet.
pub const VIEWER_CSS: &str = include_str!("assets/viewer.css");
/// The page's script.
pub const VIEWER_JS: &str = include_str!("assets/viewer.js");

/// Every file the server serves, by path (`/` is the page too).
pub const ASSETS: [Asset; 4] = [
    Asset { path: "/", content_type: "text/html; charset=utf-8", bytes: INDEX_HTML.as_bytes() },
    Asset { path: "/index.html", content_type: "text/html; charset=utf-8", bytes: INDEX_HTML.as_bytes() },
    Asset { path: "/viewer.css", content_type: "text/css; charset=utf-8", bytes: VIEWER_CSS.as_bytes() },
    Asset { path: "/viewer.js", content_type: "text/javascript; charset=utf-8", bytes: VIEWER_JS.as_bytes() },
];

/// The embedded file served on `path`, if any.
pub fn find(path: &str) -> Option<&'static Asset> {
    ASSETS.iter().find(|a| a.path == path)
}
