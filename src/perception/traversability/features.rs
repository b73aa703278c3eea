//! Per-cell features of one RGB-D frame: the colour image is cut into square cells
//! (`cell_px`, 16 px by default: 1.75° on the default camera, 9 cm at 3 m, so a 20 cm hazard
//! covers two cells); each cell gets
//! - the frozen CNN's features at stride 8 and 16 of the image at half resolution (one stride-8
//!   cell per image cell; the stride-16 map is interpolated),
//! - its colour (mean RGB, luminance spread),
//! - geometric channels from the depth points landing in it, in the base frame: height above the
//!   floor (mean, max, min; the fractions above and below the floor), the measured range against
//!   the range at which the cell's ray meets the floor (shorter: something stands there; longer or
//!   none: a drop, or glass seen through), the share of depth rays with no return where the floor
//!   would be in range, and where the ray meets the floor.

use super::TraversabilityError;
use crate::perception::projection::CameraIntrinsics;
use crate::perception::RgbdCapture;
use crate::vision::efficientnet::{preprocess, EfficientNetLite0};
use crate::vision::ops::FeatureMap;
use nalgebra::{Isometry3, Point3, Vector3};

/// The CNN blocks tapped: stride 8 (40 channels) and stride 16 (112 channels).
pub const TAPS: [usize; 2] = [4, 10];
/// CNN channels per cell.
pub const CNN_DIM: usize = 40 + 112;
/// Names of the geometric and colour channels, in order.
pub const GEO_NAMES: [&str; 15] = [
    "depth_valid",
    "h_mean",
    "h_max",
    "h_min",
    "frac_above",
    "frac_below",
    "log_range_ratio",
    "floor_in_range",
    "no_return_floor",
    "floor_distance",
    "row",
    "r",
    "g",
    "b",
    "luma_std",
];
/// Geometric and colour channels per cell.
pub const GEO_DIM: usize = GEO_NAMES.len();
/// Channels per cell.
pub const FEATURE_DIM: usize = CNN_DIM + GEO_DIM;

/// Height above (below) the floor from which a depth point is "above" ("below"), metres.
pub const FLOOR_BAND: f64 = 0.03;

/// Settings of the feature extraction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeatureConfig {
    /// Cell side, colour pixels (default: 16).
    pub cell_px: usize,
    /// Farthest range the depth camera reads, metres (default: 4.5).
    pub max_depth: f64,
    /// Every `depth_step`-th depth pixel in each direction is used (default: 2).
    pub depth_step: usize,
    /// Whether the CNN channels are computed (default: true; off, they are zero).
    pub cnn: bool,
}

impl Default for FeatureConfig {
    fn default() -> Self {
        Self { cell_px: 16, max_depth: 4.5, depth_step: 2, cnn: true }
    }
}

/// What one cell's depth points say, kept for the projection.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CellGeometry {
    /// Depth points in the cell.
    pub points: u32,
    /// Their mean map-frame position (the cell's measured place), when there are any.
    pub mean_xy: Option<(f64, f64)>,
    /// Mean of those standing above the floor band, when there are any.
    pub above_xy: Option<(f64, f64)>,
    /// Where the cell's centre ray meets the floor, map frame, when it does within `max_depth`.
    pub floor_xy: Option<(f64, f64)>,
    /// Mean height above the floor of the cell's points, metres.
    pub h_mean: f64,
}

/// The cells of one frame.
#[derive(Debug, Clone)]
pub struct FrameFeatures {
    /// Cells across.
    pub cols: usize,
    /// Cells down.
    pub rows: usize,
    /// `cols · rows · FEATURE_DIM` values, row-major by cell.
    pub values: Vec<f32>,
    /// One per cell, row-major.
    pub geometry: Vec<CellGeometry>,
    /// The colour camera's map-frame position.
    pub camera_xy: (f64, f64),
    /// Time of the frame.
    pub stamp: f64,
}

impl FrameFeatures {
    /// The feature vector of cell (`col`, `row`).
    pub fn cell(&self, col: usize, row: usize) -> &[f32] {
        let i = (row * self.cols + col) * FEATURE_DIM;
        &self.values[i..i + FEATURE_DIM]
    }
}

#[derive(Debug, Clone, Copy, Default)]
struct Acc {
    rays: u32,
    n: u32,
    h_sum: f64,
    h_max: f64,
    h_min: f64,
    above: u32,
    below: u32,
    lrr_sum: f64,
    xy: (f64, f64),
    above_n: u32,
    above_xy: (f64, f64),
}

fn check_capture(c: &RgbdCapture, cfg: &FeatureConfig) -> Result<(usize, usize), TraversabilityError> {
    let (w, h) = (c.color.width() as usize, c.color.height() as usize);
    if cfg.cell_px < 4 || cfg.cell_px > 64 {
        return Err(TraversabilityError::Config(format!("cell_px {} is not in 4..=64", cfg.cell_px)));
    }
    if w != c.color_intrinsics.width || h != c.color_intrinsics.height {
        return Err(TraversabilityError::Capture(format!(
            "colour image {w}×{h} but intrinsics {}×{}",
            c.color_intrinsics.width, c.color_intrinsics.height
        )));
    }
    if c.depth.width != c.depth_intrinsics.width || c.depth.height != c.depth_intrinsics.height {
        return Err(TraversabilityError::Capture(format!(
            "depth image {}×{} but intrinsics {}×{}",
            c.depth.width, c.depth.height, c.depth_intrinsics.width, c.depth_intrinsics.height
        )));
    }
    let p = c.robot_pose;
    let finite = [p.x, p.y, p.yaw, c.stamp].iter().all(|v| v.is_finite())
        && c.color_mount.is_finite()
        && c.depth_mount.is_finite();
    if !finite {
        return Err(TraversabilityError::Capture("pose, mounts or stamp not finite".into()));
    }
    let (cols, rows) = (w / cfg.cell_px, h / cfg.cell_px);
    if cols < 2 || rows < 2 {
        return Err(TraversabilityError::Capture(format!("colour image {w}×{h} is smaller than 2×2 cells")));
    }
    Ok((cols, rows))
}

/// The features of one frame. `net` may be `None` only when `cfg.cnn` is off.
pub fn frame_features(
    c: &RgbdCapture,
    net: Option<&EfficientNetLite0>,
    cfg: &FeatureConfig,
) -> Result<FrameFeatures, TraversabilityError> {
    let (cols, rows) = check_capture(c, cfg)?;
    let pose = c.robot_pose;
    let map_from_base = crate::perception::projection::map_from_base((pose.x, pose.y, pose.yaw));
    let base_from_color = c.color_mount.base_from_optical();
    let base_from_depth = c.depth_mount.base_from_optical();
    let color_from_depth = c.depth_to_color;
    let ci = c.color_intrinsics;

    let mut acc = vec![Acc { h_max: f64::NEG_INFINITY, h_min: f64::INFINITY, ..Acc::default() }; cols * rows];
    let floor_range = floor_ranges(&ci, &base_from_color, cols, rows, cfg);
    let step = cfg.depth_step.max(1);
    let cam = base_from_color.translation.vector;
    for v in (0..c.depth.height).step_by(step) {
        for u in (0..c.depth.width).step_by(step) {
            let d = c.depth.get(u, v);
            // Where this depth ray lands in the colour image (at the reading, or at 2 m without one).
            let p_d = c.depth_intrinsics.back_project(u as f64, v as f64, d.unwrap_or(2.0));
            let Some((x, y)) = ci.project(&(color_from_depth * p_d)) else { continue };
            let (cx, cy) = ((x / cfg.cell_px as f64).floor(), (y / cfg.cell_px as f64).floor());
            if cx < 0.0 || cy < 0.0 || cx >= cols as f64 || cy >= rows as f64 {
                continue;
            }
            let i = cy as usize * cols + cx as usize;
            let a = &mut acc[i];
            a.rays += 1;
            let Some(_) = d else { continue };
            let b = base_from_depth * p_d;
            let h = b.z;
            a.n += 1;
            a.h_sum += h;
            a.h_max = a.h_max.max(h);
            a.h_min = a.h_min.min(h);
            if h > FLOOR_BAND {
                a.above += 1;
            } else if h < -FLOOR_BAND {
                a.below += 1;
            }
            let m = map_from_base * b;
            a.xy.0 += m.x;
            a.xy.1 += m.y;
            if h > FLOOR_BAND {
                a.above_n += 1;
                a.above_xy.0 += m.x;
                a.above_xy.1 += m.y;
            }
            if let Some(fr) = floor_range[i] {
                let r = (Vector3::new(b.x, b.y, b.z) - cam).norm();
                a.lrr_sum += (r / fr).max(1e-3).ln().clamp(-1.0, 1.0);
            }
        }
    }

    let cnn = if cfg.cnn {
        let net = net.ok_or_else(|| TraversabilityError::Config("the CNN channels need the encoder".into()))?;
        Some(cnn_cells(net, &c.color, cols, rows, cfg.cell_px))
    } else {
        None
    };

    let mut values = vec![0f32; cols * rows * FEATURE_DIM];
    let mut geometry = Vec::with_capacity(cols * rows);
    for row in 0..rows {
        for col in 0..cols {
            let i = row * cols + col;
            let a = acc[i];
            let out = &mut values[i * FEATURE_DIM..(i + 1) * FEATURE_DIM];
            if let Some(f) = &cnn {
                out[..CNN_DIM].copy_from_slice(&f[i * CNN_DIM..(i + 1) * CNN_DIM]);
            }
            let g = &mut out[CNN_DIM..];
            let n = a.n.max(1) as f64;
            let valid = if a.rays > 0 { a.n as f64 / a.rays as f64 } else { 0.0 };
            let fr = floor_range[i];
            let floor_in = fr.is_some_and(|r| r <= cfg.max_depth);
            let floor_hit = floor_hit(&ci, &base_from_color, col, row, cfg);
            g[0] = valid as f32;
            if a.n > 0 {
                g[1] = (a.h_sum / n).clamp(-1.0, 1.5) as f32;
                g[2] = a.h_max.clamp(-1.0, 1.5) as f32;
                g[3] = a.h_min.clamp(-1.0, 1.5) as f32;
                g[4] = (a.above as f64 / n) as f32;
                g[5] = (a.below as f64 / n) as f32;
                g[6] = (a.lrr_sum / n) as f32;
            }
            g[7] = f32::from(u8::from(floor_in));
            g[8] = if floor_in { (1.0 - valid) as f32 } else { 0.0 };
            g[9] = fr.map_or(1.5, |r| (r / cfg.max_depth).min(1.5)) as f32;
            g[10] = (row as f64 + 0.5) as f32 / rows as f32;
            let (rgb, luma_std) = colour_stats(&c.color, col, row, cfg.cell_px);
            g[11..14].copy_from_slice(&rgb);
            g[14] = luma_std;
            let mean_xy = (a.n > 0).then(|| (a.xy.0 / n, a.xy.1 / n));
            let above_xy = (a.above_n > 0).then(|| (a.above_xy.0 / a.above_n as f64, a.above_xy.1 / a.above_n as f64));
            let floor_xy = floor_hit.filter(|_| floor_in).map(|b| {
                let m = map_from_base * b;
                (m.x, m.y)
            });
            geometry.push(CellGeometry { points: a.n, mean_xy, above_xy, floor_xy, h_mean: a.h_sum / n });
        }
    }
    let cam_map = map_from_base * Point3::from(cam);
    Ok(FrameFeatures { cols, rows, values, geometry, camera_xy: (cam_map.x, cam_map.y), stamp: c.stamp })
}

/// Base-frame point where the ray through the centre of cell (`col`, `row`) meets the floor.
fn floor_hit(
    ci: &CameraIntrinsics,
    base_from_color: &Isometry3<f64>,
    col: usize,
    row: usize,
    cfg: &FeatureConfig,
) -> Option<Point3<f64>> {
    let (u, v) = ((col as f64 + 0.5) * cfg.cell_px as f64 - 0.5, (row as f64 + 0.5) * cfg.cell_px as f64 - 0.5);
    let dir = base_from_color.rotation * ci.back_project(u, v, 1.0).coords;
    let o = base_from_color.translation.vector;
    (dir.z < -1e-6).then(|| {
        let t = -o.z / dir.z;
        Point3::from(o + dir * t)
    })
}

/// Per cell, the distance from the colour camera at which its centre ray meets the floor.
fn floor_ranges(
    ci: &CameraIntrinsics,
    base_from_color: &Isometry3<f64>,
    cols: usize,
    rows: usize,
    cfg: &FeatureConfig,
) -> Vec<Option<f64>> {
    let o = base_from_color.translation.vector;
    (0..rows)
        .flat_map(|row| (0..cols).map(move |col| (col, row)))
        .map(|(col, row)| floor_hit(ci, base_from_color, col, row, cfg).map(|p| (p.coords - o).norm()))
        .collect()
}

fn colour_stats(img: &image::RgbImage, col: usize, row: usize, cell: usize) -> ([f32; 3], f32) {
    let (mut s, mut l, mut l2, mut n) = ([0f64; 3], 0f64, 0f64, 0f64);
    for y in (row * cell..(row + 1) * cell).step_by(2) {
        for x in (col * cell..(col + 1) * cell).step_by(2) {
            let p = img.get_pixel(x as u32, y as u32).0;
            let luma = 0.299 * p[0] as f64 + 0.587 * p[1] as f64 + 0.114 * p[2] as f64;
            for k in 0..3 {
                s[k] += p[k] as f64;
            }
            l += luma;
            l2 += luma * luma;
            n += 1.0;
        }
    }
    let n = n.max(1.0);
    let var = (l2 / n - (l / n).powi(2)).max(0.0);
    ([(s[0] / n / 255.0) as f32, (s[1] / n / 255.0) as f32, (s[2] / n / 255.0) as f32], (var.sqrt() / 255.0) as f32)
}

/// The CNN channels of every cell: the image at `cols·8 × rows·8` (one stride-8 cell per image
/// cell), block 4 as is, block 10 (stride 16) interpolated bilinearly.
fn cnn_cells(net: &EfficientNetLite0, img: &image::RgbImage, cols: usize, rows: usize, cell_px: usize) -> Vec<f32> {
    let crop = image::imageops::crop_imm(img, 0, 0, (cols * cell_px) as u32, (rows * cell_px) as u32).to_image();
    let x = preprocess(&crop, (cols * 8) as u32, (rows * 8) as u32);
    let maps = net.block_outputs(&x, &TAPS);
    let (s8, s16) = (&maps[0], &maps[1]);
    let mut out = vec![0f32; cols * rows * CNN_DIM];
    for row in 0..rows {
        for col in 0..cols {
            let o = &mut out[(row * cols + col) * CNN_DIM..(row * cols + col + 1) * CNN_DIM];
            let (y8, x8) = (row.min(s8.h - 1), col.min(s8.w - 1));
            o[..s8.c.min(40)].copy_from_slice(&s8.at(y8, x8)[..s8.c.min(40)]);
            sample_bilinear(s16, (col as f64 + 0.5) / 2.0 - 0.5, (row as f64 + 0.5) / 2.0 - 0.5, &mut o[40..]);
        }
    }
    out
}

fn sample_bilinear(f: &FeatureMap, x: f64, y: f64, out: &mut [f32]) {
    let x = x.clamp(0.0, (f.w - 1) as f64);
    let y = y.clamp(0.0, (f.h - 1) as f64);
    let (x0, y0) = (x.floor() as usize, y.floor() as usize);
    let (x1, y1) = ((x0 + 1).min(f.w - 1), (y0 + 1).min(f.h - 1));
    let (fx, fy) = ((x - x0 as f64) as f32, (y - y0 as f64) as f32);
    let n = out.len().min(f.c);
    let (a, b, c, d) = (f.at(y0, x0), f.at(y0, x1), f.at(y1, x0), f.at(y1, x1));
    for k in 0..n {
        out[k] = (a[k] * (1.0 - fx) + b[k] * fx) * (1.0 - fy) + (c[k] * (1.0 - fx) + d[k] * fx) * fy;
    }
}
