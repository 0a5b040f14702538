//! The agewalk motion core (glam only), compiled from the main crate's own sources so that the
//! fuzzer builds in a minute instead of compiling Bevy with coverage instrumentation.
#![allow(missing_docs, dead_code)]

#[path = "../../src/motion/mod.rs"]
pub mod motion;
