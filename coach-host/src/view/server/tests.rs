//! The viewer's HTTP server: its files, refused paths, chunked framing and percent-decoding.

use super::*;

fn get(target: &str) -> Route {
    route(&Method::Get, target)
}

#[test]
fn the_page_and_the_timeline_are_served() {
    assert!(matches!(get("/"), Route::Asset(a) if a.content_type.starts_with("text/html")));
    assert!(matches!(get("/index.html?frame=12"), Route::Asset(_)));
    assert!(matches!(get("/viewer.js"), Route::Asset(a) if a.content_type.starts_with("text/javascript")));
    assert_eq!(get("/timeline.json"), Route::Timeline);
    assert_eq!(get("/live?from=42"), Route::Live { from: 42 });
    assert_eq!(get("/live?from=x"), Route::Live { from: 0 });
}

#[test]
fn paths_outside_its_files_are_refused() {
    for bad in [
        "/../Cargo.toml",
        "/%2e%2e/Cargo.toml",
        "/%2E%2E%2Fetc%2Fpasswd",
        "/assets/..%2f..%2fetc/passwd",
        "//etc/passwd",
        "/..\\Cargo.toml",
        "/%5c..%5cCargo.toml",
        "http://127.0.0.1/viewer.js",
        "C:/Windows",
        "/a%00b",
        "/%zz",
        "/%e9",
        "",
        "*",
    ] {
        assert_eq!(get(bad), Route::BadRequest, "{bad}");
    }
    for unknown in ["/etc/passwd", "/Cargo.toml", "/src/view/server.rs", "/assets/index.html", "/index.htm"] {
        assert_eq!(get(unknown), Route::NotFound, "{unknown}");
    }
    assert_eq!(route(&Method::Post, "/"), Route::MethodNotAllowed);
    assert_eq!(route(&Method::Put, "/../x"), Route::MethodNotAllowed);
}

#[test]
fn chunks_are_framed_at_each_flush_and_end_with_an_empty_one() {
    let mut c = Chunked { inner: Vec::new(), buf: Vec::new() };
    c.write_all(b"hello ").unwrap();
    c.write_all(b"world").unwrap();
    c.flush().unwrap();
    c.flush().unwrap();
    c.write_all(&[b'x'; 20]).unwrap();
    c.finish().unwrap();
    let want = format!("b\r\nhello world\r\n14\r\n{}\r\n0\r\n\r\n", "x".repeat(20));
    assert_eq!(String::from_utf8(c.inner).unwrap(), want);
}

#[test]
fn percent_decoding_handles_good_and_bad_escapes() {
    assert_eq!(percent_decode("/a%20b").as_deref(), Some("/a b"));
    assert_eq!(percent_decode("/%2e%2E").as_deref(), Some("/.."));
    assert_eq!(percent_decode("/%2"), None);
    assert_eq!(percent_decode("/%+1"), None);
}
