//! `map_msgs`: partial occupancy-grid updates.

use super::std_msgs::Header;

message! {
    /// `map_msgs/OccupancyGridUpdate`: a `width × height` patch of a grid at cell (`x`, `y`).
    #[derive(Debug, Clone, PartialEq, Eq, Default)]
    pub struct OccupancyGridUpdate = "map_msgs/OccupancyGridUpdate" {
        /// Frame and time.
        pub header: Header,
        /// Column of the patch's first cell.
        pub x: i32,
        /// Row of the patch's first cell.
        pub y: i32,
        /// Patch width in cells.
        pub width: u32,
        /// Patch height in cells.
        pub height: u32,
        /// `width × height` cells, row-major.
        pub data: Vec<i8>,
    }
}
