//! All of this crate's integration tests in one binary: one link, and each generic instance
//! compiled once rather than once per file (the CI's build time; cargo's own advice for large
//! suites). A test that needs its own process (a `#[global_allocator]`) stays a file of
//! `tests/` by itself.
mod locks;
mod paper_case;
mod reconfigure;
mod redundant;
mod supervisor;
mod trajectory;
mod workspace;
