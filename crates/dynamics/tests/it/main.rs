//! All of this crate's integration tests in one binary: one link, and each generic instance
//! compiled once rather than once per file (the CI's build time; cargo's own advice for large
//! suites). A test that needs its own process (a `#[global_allocator]`) stays a file of
//! `tests/` by itself.
mod aba;
#[path = "../common/mod.rs"]
mod common;
mod faults;
mod general_n;
mod hostile_input;
mod instances;
mod momentum;
mod real_robots;
mod rigid_body;
mod rnea_rows;
mod simulation;
