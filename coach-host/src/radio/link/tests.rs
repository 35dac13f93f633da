//! The link's own checks: a port that is not there is a clear error.

use super::*;

#[test]
fn a_missing_port_is_a_clear_error() {
    let address = RadioAddress::new("/nonexistent/radio", 115_200);
    let err = RadioLink::open(&address, LinkConfig::default()).err().expect("no such device");
    assert!(err.to_string().starts_with("cannot open the radio port serial:/nonexistent/radio@115200"), "{err}");
}
