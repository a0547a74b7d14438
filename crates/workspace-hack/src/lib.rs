//! workspace-hack: no code; its dependencies make every build of the workspace ask for the same
//! features of the crates that the adl binary and the Python bindings share (see Cargo.toml).
