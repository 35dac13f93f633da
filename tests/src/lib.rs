//! Cross-crate integration tests live in `tests/tests/`; this library holds what several of them
//! share.

use std::path::Path;

use coach_host::team::TeamSpec;

/// The shipped DDPG model (`models/ddpg.onnx`) as a team.
///
/// # Panics
///
/// If the shipped model does not load: every test that plays it would fail anyway.
pub fn shipped_ddpg() -> TeamSpec {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/ddpg.onnx");
    format!("onnx:{}", path.display()).parse().expect("the shipped model loads")
}
