//! Perception: the RGB-D frame every consumer takes ([`RgbdCapture`]), camera models and
//! depth-to-map projection (`projection`, Yuan et al. §3.4), tabletop segmentation of one matched
//! box (`segment`), and object proposals from RGB-D (`proposals`: support planes fitted to the depth
//! cloud, clusters of points standing on them, each a colour-image box with its 3-D centroid and
//! extent), and people tracking from the 2D laser (`people`: clusters, leg / torso classification,
//! a constant-velocity tracker), and learned traversability (`traversability`: per-cell CNN and
//! depth features, a trained ensemble head, projection to the map for the learned costmap layer). Nothing here knows about robots' missions or ROS.

mod capture;
pub mod people;
mod planes;
pub mod projection;
mod proposals;
pub mod segment;
pub mod traversability;

pub use capture::RgbdCapture;
pub use planes::{fit_supports, Plane, PlaneConfig};
pub use proposals::{propose_objects, ObjectProposal, ProposalConfig, ProposalError, RgbdProposals, Support};
