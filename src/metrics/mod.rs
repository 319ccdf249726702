//! Grasp analytics on the contacts a trial ends up with: the grasp matrix and its singular
//! values ([`grasp_matrix`]), force closure and the Ferrari–Canny ε ([`closure`]), combined per
//! grasp by [`quality`]. Everything here is plain geometry on [`contact::Contact`]s, independent
//! of MuJoCo, so it can be checked against other implementations (tests/grasp_quality.rs).

pub mod closure;
pub mod contact;
pub mod emd;
pub mod grasp_matrix;
pub mod hull;
pub mod quality;
