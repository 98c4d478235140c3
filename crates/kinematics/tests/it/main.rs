//! All of this crate's integration tests in one binary: one link, and each generic instance
//! compiled once rather than once per file (the CI's build time; cargo's own advice for large
//! suites). A test that needs its own process (a `#[global_allocator]`) stays a file of
//! `tests/` by itself.
#[path = "../common/mod.rs"]
mod common;
mod limits;
mod numeric_ik;
mod robot_file;
mod sirts5r;
mod urdf;
mod workspace;
