//! Freestanding link: our own `_start`, and libc only for `memcpy`/`memset`/`memcmp`.
fn main() {
    println!("cargo:rustc-link-arg-bins=-nostartfiles");
    println!("cargo:rustc-link-arg-bins=-lc");
}
