//! All of this crate's integration tests in one binary: one link, and each generic instance
//! compiled once rather than once per file (the CI's build time; cargo's own advice for large
//! suites). A test that needs its own process (a `#[global_allocator]`) stays a file of
//! `tests/` by itself.
mod closing_loop;
mod consistent;
mod estimate;
mod fit;
mod gaz_panda;
mod mujoco_recovery;
mod pipeline;
mod regressor;
mod signal;
