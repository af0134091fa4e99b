//! Test helpers shared by the integration tests of this crate.

pub mod bad_scenes;
