//! Simulation: the physics settings, protocols as data, the compiled world and one trial.

pub mod physics;
pub mod protocol;
pub mod trial;
pub mod world;
