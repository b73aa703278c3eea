//! AMCL: a particle filter over the map with KLD-sampling, amcl's three laser models (beam,
//! likelihood field and likelihood_field_prob with beam skipping; the fields on an exact distance
//! transform), amcl's odometry motion models, recovery by random particles
//! (alpha_slow / alpha_fast), global localisation and a seeded RNG.

mod amcl;
mod beam;
mod field;
mod motion;

pub use amcl::{hypotheses, Amcl, AmclConfig, Hypothesis, LaserModel, PoseEstimate};
pub use beam::map_range;
pub use field::LikelihoodField;
pub use motion::{sample as sample_motion, MotionModel};
