//! Simulation: one trial of a protocol, over whichever engine ([`crate::engine`]) runs it.

pub mod trial;
