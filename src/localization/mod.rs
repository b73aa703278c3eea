//! AMCL: a particle filter over the map with KLD-sampling, the likelihood-field laser model on an
//! exact distance transform, amcl's odometry motion models, recovery by random particles
//! (alpha_slow / alpha_fast), global localisation and a seeded RNG.

mod amcl;
mod field;
mod motion;

pub use amcl::{hypotheses, Amcl, AmclConfig, Hypothesis, PoseEstimate};
pub use field::LikelihoodField;
pub use motion::{sample as sample_motion, MotionModel};
