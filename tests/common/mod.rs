//! Shared pieces of the integration tests.
#![allow(dead_code)]

pub mod examples;
pub mod snapshot;
