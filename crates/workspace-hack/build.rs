//! Empty build script: it exists so that the `[build-dependencies]` of this crate (syn with the
//! features pyo3's macros ask for) join the host-side feature resolution of every build.

fn main() {}
