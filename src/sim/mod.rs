//! Simulation: the physics settings, protocols as data, the compiled world and one trial.

pub mod trial;
pub mod world;
