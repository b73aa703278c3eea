//! Pixels to occupancy values, by map_server's rule, and the whole YAML + image load.

use super::image::{decode_image, Pixels};
use super::{MapError, MapInfo, MapMetadata, MapMode, OccupancyGrid};
use crate::geometry::Pose2;
use std::path::Path;

/// A map as map_server serves it, with the metadata it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadedMap {
    /// The validated YAML.
    pub metadata: MapMetadata,
    /// The grid as map_server would publish it.
    pub grid: OccupancyGrid,
}

/// Loads a map YAML and its image.
pub fn load_map(yaml: &Path) -> Result<LoadedMap, MapError> {
    let metadata = MapMetadata::from_file(yaml)?;
    let pixels = decode_image(&metadata.image)?;
    let data = convert_pixels(&pixels, &metadata);
    let info = MapInfo {
        width: pixels.width,
        height: pixels.height,
        resolution: metadata.resolution as f32,
        origin: Pose2::new(metadata.origin[0], metadata.origin[1], metadata.origin[2]),
    };
    Ok(LoadedMap { metadata, grid: OccupancyGrid { info, data } })
}

/// Occupancy value of one pixel, as map_server's `loadMapFromFile` computes it: the mean of the
/// averaged channels (alpha is averaged in too in trinary mode), negated if asked, then
/// p = (255 − mean)/255 against the thresholds. In scale mode a pixel whose last channel is 0 is
/// unknown — for RGB images map_server reads the blue channel there, and so does this.
fn pixel_value(sum: u32, avg_channels: u32, last_channel_zero: bool, m: &MapMetadata) -> i8 {
    let mut avg = sum as f64 / avg_channels as f64;
    if m.negate {
        avg = 255.0 - avg;
    }
    if m.mode == MapMode::Raw {
        // map_server assigns the double to an int, then to int8: truncation, then wrap-around.
        return avg as i32 as i8;
    }
    let occ = (255.0 - avg) / 255.0;
    if occ > m.occupied_thresh {
        100
    } else if occ < m.free_thresh {
        0
    } else if m.mode == MapMode::Trinary || last_channel_zero {
        -1
    } else {
        let ratio = (occ - m.free_thresh) / (m.occupied_thresh - m.free_thresh);
        (1.0 + 98.0 * ratio) as i32 as i8
    }
}

/// Converts decoded pixels into OccupancyGrid data (row-major from the bottom-left pixel).
/// The rule depends only on (channel sum, last channel zero), so it is tabulated once.
pub fn convert_pixels(px: &Pixels, m: &MapMetadata) -> Vec<i8> {
    let n = px.channels as usize;
    let (w, h) = (px.width as usize, px.height as usize);
    let avg = if m.mode == MapMode::Trinary || !px.has_alpha { n } else { n - 1 };
    let mut out = vec![0i8; w * h];
    if n == 1 {
        let lut: Vec<i8> = (0..256u32).map(|v| pixel_value(v, 1, false, m)).collect();
        for (j, row) in px.data.chunks_exact(w).enumerate() {
            let dst = &mut out[(h - 1 - j) * w..(h - j) * w];
            for (d, &v) in dst.iter_mut().zip(row) {
                *d = lut[v as usize];
            }
        }
        return out;
    }
    let max_sum = 255 * avg;
    let lut: Vec<[i8; 2]> = (0..=max_sum as u32)
        .map(|s| [pixel_value(s, avg as u32, false, m), pixel_value(s, avg as u32, true, m)])
        .collect();
    for (j, row) in px.data.chunks_exact(w * n).enumerate() {
        let dst = &mut out[(h - 1 - j) * w..(h - j) * w];
        for (d, p) in dst.iter_mut().zip(row.chunks_exact(n)) {
            let sum: u32 = p[..avg].iter().map(|&c| c as u32).sum();
            *d = lut[sum as usize][(p[n - 1] == 0) as usize];
        }
    }
    out
}
