//! All of this crate's integration tests in one binary: one link, and each generic instance
//! compiled once rather than once per file (the CI's build time; cargo's own advice for large
//! suites). A test that needs its own process (a `#[global_allocator]`) stays a file of
//! `tests/` by itself.
#[path = "../common/mod.rs"]
mod common;
mod control_cli;
mod dyn_cli;
mod fdi_cli;
mod fmea_cli;
mod fmeca_cli;
mod fta_cli;
mod hostile_input;
mod ident_cli;
mod kin_cli;
mod monitor_cli;
mod real_robots_cli;
mod scenario_cli;
