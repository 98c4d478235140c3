//! The scenarios, one file per kind of scenario file ([`crate::spec::Kind`]): each `run` is a
//! short sequence of named calls into the library crates, giving [`crate::Outputs`].

pub mod accommodation;
pub mod detection;
pub mod fmea;
pub mod free_fall;
pub mod operating_point;
pub mod pipeline;
pub mod workspace;
