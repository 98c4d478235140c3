#![allow(dead_code)]
pub mod cdr;
pub mod mutate;
