//! All of this crate's integration tests in one binary: one link, and each generic instance
//! compiled once rather than once per file (the CI's build time; cargo's own advice for large
//! suites). A test that needs its own process (a `#[global_allocator]`) stays a file of
//! `tests/` by itself.
mod closed_loop;
mod derived_poles;
mod design;
mod eigen;
mod integral_default;
mod linearise;
mod lqr;
mod lti;
