//! End-to-end tests of the `adl` binary live in `tests/e2e_*.rs`; this library is empty.
