//! The command line's policy, as a library: what `src/main.rs` parses is decided here, so
//! unit tests reach it without starting the binary.

pub mod overrides;
