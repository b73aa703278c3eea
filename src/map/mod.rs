//! Occupancy grids and the `map_server` map format: YAML metadata plus a PGM/PNG image, loaded
//! and saved exactly as ROS 1 `map_server` and `map_saver` do.

mod error;
mod image;
mod load;
mod save;
mod yaml;

pub use error::MapError;
pub use load::{convert_pixels, load_map, LoadedMap};
pub use save::{save_map, SaveThresholds};
pub use yaml::{MapMetadata, MapMode};

pub use self::image::{decode_image, decode_image_bytes, Pixels, MAX_IMAGE_FILE_BYTES, MAX_MAP_CELLS};

use crate::geometry::Pose2;

/// `nav_msgs/MapMetaData` without the load time: size, resolution and origin of a grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapInfo {
    /// Cells along x.
    pub width: u32,
    /// Cells along y.
    pub height: u32,
    /// Metres per cell. float32 on the wire (0.05 becomes 0.05000000074505806), so it is kept as
    /// float32 here and everything downstream derives from that value, as costmap_2d does.
    pub resolution: f32,
    /// Pose of cell (0, 0)'s outer corner in the map frame.
    pub origin: Pose2,
}

/// A `nav_msgs/OccupancyGrid`: row-major from cell (0, 0); 0 free, 100 occupied, −1 unknown
/// (values in between in `scale` mode, anything in `raw` mode).
#[derive(Debug, Clone, PartialEq)]
pub struct OccupancyGrid {
    /// Size, resolution and origin.
    pub info: MapInfo,
    /// One value per cell, `width * height` of them.
    pub data: Vec<i8>,
}

/// Cell counts of an occupancy grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct CellCounts {
    /// Cells with value 0.
    pub free: usize,
    /// Cells with value 100.
    pub occupied: usize,
    /// Cells with value −1.
    pub unknown: usize,
    /// Every other value (scale or raw modes).
    pub other: usize,
}

impl OccupancyGrid {
    /// Counts free, occupied, unknown and other cells.
    pub fn counts(&self) -> CellCounts {
        let mut hist = [0usize; 256];
        for &v in &self.data {
            hist[v as u8 as usize] += 1;
        }
        let free = hist[0];
        let occupied = hist[100];
        let unknown = hist[255];
        CellCounts { free, occupied, unknown, other: self.data.len() - free - occupied - unknown }
    }

    /// The value of cell (x, y), if it is on the grid.
    pub fn get(&self, x: u32, y: u32) -> Option<i8> {
        (x < self.info.width && y < self.info.height)
            .then(|| self.data[y as usize * self.info.width as usize + x as usize])
    }
}
