//! All of this crate's integration tests in one binary: one link, and each generic instance
//! compiled once rather than once per file (the CI's build time; cargo's own advice for large
//! suites). A test that needs its own process (a `#[global_allocator]`) stays a file of
//! `tests/` by itself.
mod adaptive;
mod any_arm;
mod calibrate;
mod campaign;
#[path = "../common/mod.rs"]
mod common;
mod decision;
mod default_scales;
mod detection;
mod momentum;
mod monitored_loop;
mod mujoco_detection;
mod observer;
mod observers_compared;
mod real_panda_log;
mod runner;
mod shard;
mod stats;
mod sweep;
mod task;
mod uncertainty;
