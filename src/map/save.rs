//! Saving as ROS 1 `map_saver` does: a P5 PGM (254 free, 0 occupied, 205 unknown, top row last)
//! and a YAML with `negate: 0`, `occupied_thresh: 0.65`, `free_thresh: 0.196`.

use super::{MapError, OccupancyGrid};
use crate::geometry::quaternion_to_yaw;
use crate::geometry::yaw_to_quaternion;
use std::io::Write;
use std::path::{Path, PathBuf};

/// map_saver's `--occ` / `--free` thresholds on the 0..100 occupancy scale.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SaveThresholds {
    /// Values ≥ this are written occupied (black). (default: 65)
    pub occupied: i8,
    /// Values in 0..=this are written free (254). (default: 25)
    pub free: i8,
}

impl Default for SaveThresholds {
    fn default() -> Self {
        Self { occupied: 65, free: 25 }
    }
}

/// Writes `<base>.pgm` and `<base>.yaml`; returns both paths. The YAML's `image` is the PGM's file
/// name, which map_server resolves relative to the YAML (map_saver writes the `-f` argument as
/// given, which is the same whenever that argument has no folder in it).
pub fn save_map(grid: &OccupancyGrid, base: &Path, t: SaveThresholds) -> Result<(PathBuf, PathBuf), MapError> {
    let pgm = base.with_extension("pgm");
    let yaml = base.with_extension("yaml");
    let (w, h) = (grid.info.width as usize, grid.info.height as usize);
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| MapError::Io { path, source }
    };

    let mut bytes =
        format!("P5\n# CREATOR: map_saver.cpp {:.3} m/pix\n{} {}\n255\n", grid.info.resolution, w, h).into_bytes();
    bytes.reserve(w * h);
    for y in 0..h {
        let row = &grid.data[(h - 1 - y) * w..(h - y) * w];
        bytes.extend(row.iter().map(|&v| {
            if v >= 0 && v <= t.free {
                254u8
            } else if v >= t.occupied {
                0
            } else {
                205
            }
        }));
    }
    std::fs::File::create(&pgm).and_then(|mut f| f.write_all(&bytes)).map_err(io(&pgm))?;

    // The yaw goes through a quaternion and back, as map_saver reads it from the message.
    let yaw = quaternion_to_yaw(yaw_to_quaternion(grid.info.origin.yaw));
    let image = pgm.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let text = format!(
        "image: {image}\nresolution: {:.6}\norigin: [{:.6}, {:.6}, {:.6}]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n\n",
        grid.info.resolution, grid.info.origin.x, grid.info.origin.y, yaw
    );
    std::fs::write(&yaml, text).map_err(io(&yaml))?;
    Ok((pgm, yaml))
}
