//! Parsers of command-line values that several commands share, so that no command's module
//! depends on another's for them.

/// A number of seconds, finite and more than 0.
pub fn positive_seconds(s: &str) -> Result<f32, String> {
    let v: f32 = s.parse().map_err(|_| format!("'{s}' is not a number of seconds"))?;
    if v.is_finite() && v > 0.0 { Ok(v) } else { Err(format!("the duration must be more than 0 seconds, not {s}")) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_positive_finite_seconds_pass() {
        assert_eq!(positive_seconds("2.5"), Ok(2.5));
        for bad in ["0", "-1", "nan", "inf", "soon"] {
            assert!(positive_seconds(bad).is_err(), "{bad}");
        }
    }
}
