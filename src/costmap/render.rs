//! Costmaps as pictures, in rviz's "costmap" colour scheme: free shows the rviz background,
//! 1..=252 a blue→red gradient, inscribed cyan, lethal purple, unknown grey-green. The top
//! image row is the map's last row, as in the map image.

use super::cost::to_occupancy;
use super::Costmap;
use std::path::Path;

/// rviz's costmap palette colour for an OccupancyGrid value (free drawn as the background).
fn palette(v: i8) -> [u8; 3] {
    match v {
        0 => [48, 48, 48],
        1..=98 => {
            let c = (255 * v as u32 / 100) as u8;
            [c, 0, 255 - c]
        }
        99 => [0, 255, 255],
        100 => [255, 0, 255],
        -1 => [0x70, 0x89, 0x86],
        101..=127 => [0, 255, 0],
        _ => [255, ((255 * (v as u8 as u32 - 128)) / 126) as u8, 0],
    }
}

/// The rviz colour of one cost.
pub fn cost_rgb(cost: u8) -> [u8; 3] {
    palette(to_occupancy(cost))
}

/// RGB bytes of the costmap, top row first.
pub fn render_rgb(c: &Costmap) -> Vec<u8> {
    let lut: Vec<[u8; 3]> = (0..=255u8).map(cost_rgb).collect();
    let (w, h) = (c.size_x() as usize, c.size_y() as usize);
    let mut out = Vec::with_capacity(w * h * 3);
    for y in (0..h).rev() {
        for &v in &c.data()[y * w..(y + 1) * w] {
            out.extend_from_slice(&lut[v as usize]);
        }
    }
    out
}

/// Writes the costmap as a PNG.
pub fn render_png(c: &Costmap, path: &Path) -> Result<(), image::ImageError> {
    let img = image::RgbImage::from_raw(c.size_x(), c.size_y(), render_rgb(c)).ok_or_else(|| {
        image::ImageError::Parameter(image::error::ParameterError::from_kind(
            image::error::ParameterErrorKind::DimensionMismatch,
        ))
    })?;
    img.save_with_format(path, image::ImageFormat::Png)
}
