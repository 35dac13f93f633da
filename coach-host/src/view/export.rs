//! `coach view FILE --export match.html`: the page, its style, its script and the timeline in one
//! HTML file that plays offline, opened straight from disk.
//!
//! The page loads its style and script from two fixed tags; the export puts their text in their
//! place, and the timeline's JSON in a `<script type="application/json" id="timeline">` element
//! the page reads before it would fetch `/timeline.json`. The JSON's `<` are written as `\u003c`,
//! so no team name can close the element early.

use std::path::Path;

use super::ViewError;
use super::assets::{INDEX_HTML, VIEWER_CSS, VIEWER_JS};
use super::timeline::Timeline;

/// The page's tag that loads its style sheet.
const STYLE_TAG: &str = r#"<link rel="stylesheet" href="viewer.css">"#;
/// The page's tag that loads its script.
const SCRIPT_TAG: &str = r#"<script src="viewer.js"></script>"#;

/// The self-contained page for `timeline`.
pub fn export_html(timeline: &Timeline) -> Result<String, ViewError> {
    let mut timeline = timeline.clone();
    timeline.live = false;
    let json = serde_json::to_string(&timeline)?.replace('<', "\\u003c");
    if !INDEX_HTML.contains(STYLE_TAG) || !INDEX_HTML.contains(SCRIPT_TAG) {
        return Err(ViewError::Template("index.html lost its style or script tag"));
    }
    if VIEWER_JS.contains("</script") || VIEWER_CSS.contains("</style") {
        return Err(ViewError::Template("the script or style sheet would end its own element"));
    }
    let style = format!("<style>\n{VIEWER_CSS}</style>");
    let script =
        format!("<script type=\"application/json\" id=\"timeline\">{json}</script>\n<script>\n{VIEWER_JS}</script>");
    Ok(INDEX_HTML.replacen(STYLE_TAG, &style, 1).replacen(SCRIPT_TAG, &script, 1))
}

/// Writes the self-contained page for `timeline` to `path`.
pub fn export_to(timeline: &Timeline, path: &Path) -> Result<(), ViewError> {
    let html = export_html(timeline)?;
    std::fs::write(path, html).map_err(|cause| ViewError::Write { path: path.to_path_buf(), cause })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::view::timeline::TeamNames;

    #[test]
    fn the_export_inlines_everything_and_escapes_the_json() {
        let teams = TeamNames { yellow: "</script><script>alert(1)</script>".into(), blue: "b".into() };
        let html = export_html(&Timeline::new(teams, 1.0 / 60.0, 300.0)).unwrap();
        assert!(!html.contains("src=\"viewer.js\"") && !html.contains("href=\"viewer.css\""));
        assert!(!html.contains("alert(1)</script>"), "a team name closed the JSON element");
        assert!(html.contains("\\u003c/script>"));
        assert_eq!(html.matches("</script>").count(), 2, "the JSON element and the script");
        let json_start = html.find("id=\"timeline\">").unwrap() + "id=\"timeline\">".len();
        let json_end = json_start + html[json_start..].find("</script>").unwrap();
        let back: Timeline = serde_json::from_str(&html[json_start..json_end]).unwrap();
        assert_eq!(back.teams.yellow, "</script><script>alert(1)</script>");
    }
}
