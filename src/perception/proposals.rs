//! Object proposals from one RGB-D frame: objects that can be fetched stand on a support. The
//! depth image (every `stride`-th pixel) is carried to the map frame; support planes are fitted
//! to it ([`fit_supports`]); the points standing a little above a support and over it are
//! clustered on a horizontal grid; each cluster within object size limits becomes a proposal —
//! its box in the colour image (the cluster's points projected through the depth → colour
//! extrinsic), its 3-D centroid and extent. What depth misses (glass, thin or far objects) is left
//! to an image-only proposer.

use super::planes::{fit_supports, Plane, PlaneConfig};
use super::projection::map_from_base;
use super::RgbdCapture;
use nalgebra::Point3;
use std::collections::HashMap;

/// Settings of the RGB-D proposer.
#[derive(Debug, Clone, PartialEq)]
pub struct ProposalConfig {
    /// Depth pixels sampled every this many in both directions (default: 2).
    pub stride: usize,
    /// Depth readings farther than this are left out, metres (default: 4.5; the noise of the
    /// Kinect v2 is 3 cm there, a small object's height).
    pub max_range_m: f64,
    /// The support plane search.
    pub planes: PlaneConfig,
    /// Points count as standing on a support from this height above it, metres (default: 0.012).
    pub min_above_m: f64,
    /// … up to this height (default: 0.5).
    pub max_above_m: f64,
    /// Grid cell of the clustering, metres (default: 0.02).
    pub cell_m: f64,
    /// Cells apart that still join one cluster (default: 2).
    pub join_cells: i64,
    /// Cells of the support's footprint grid, metres (default: 0.05).
    pub support_cell_m: f64,
    /// Footprint cells an object may stand beyond the support's seen points (it hides the support
    /// behind it; default: 3).
    pub support_dilate: i64,
    /// Fewest points of an object (default: 12).
    pub min_points: usize,
    /// Object size limits: smallest top height above the support, metres (default: 0.03) …
    pub min_height_m: f64,
    /// … largest (default: 0.4; chairs, walls and table sides are taller) …
    pub max_height_m: f64,
    /// … and largest horizontal extent (default: 0.35).
    pub max_width_m: f64,
    /// Pixels added around a cluster's projected points (default: 3).
    pub pad_px: f32,
    /// Smallest box side kept, pixels (default: 6).
    pub min_box_px: f32,
}

impl Default for ProposalConfig {
    fn default() -> Self {
        Self {
            stride: 2,
            max_range_m: 4.5,
            planes: PlaneConfig::default(),
            min_above_m: 0.012,
            max_above_m: 0.5,
            cell_m: 0.02,
            join_cells: 2,
            support_cell_m: 0.05,
            support_dilate: 3,
            min_points: 12,
            min_height_m: 0.03,
            max_height_m: 0.4,
            max_width_m: 0.35,
            pad_px: 3.0,
            min_box_px: 6.0,
        }
    }
}

/// Why a frame could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ProposalError {
    /// The depth image does not have its intrinsics' size.
    #[error("depth image {width}×{height} does not match its intrinsics' {iw}×{ih}")]
    DepthSize {
        /// Image width.
        width: usize,
        /// Image height.
        height: usize,
        /// Intrinsics width.
        iw: usize,
        /// Intrinsics height.
        ih: usize,
    },
    /// A setting is unusable.
    #[error("bad proposal setting: {0}")]
    BadConfig(&'static str),
}

/// A support surface found in the frame.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Support {
    /// The centroid of its points, map frame.
    pub centroid: [f64; 3],
    /// Its height at that centroid, metres (map frame).
    pub z_m: f64,
    /// Depth points on it.
    pub points: usize,
}

/// One object proposal.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ObjectProposal {
    /// Box in the colour image, pixels `[x0, y0, x1, y1]`, inside the image.
    pub bbox: [f32; 4],
    /// Centroid of its points, map frame.
    pub centroid: [f64; 3],
    /// Extent: horizontal x, y and height of its top above the support, metres.
    pub extent_m: [f64; 3],
    /// Depth points in it.
    pub points: usize,
    /// Index into [`RgbdProposals::supports`] of what it stands on.
    pub support: usize,
}

/// What the proposer found in one frame.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize)]
pub struct RgbdProposals {
    /// Support planes, most points first.
    pub supports: Vec<Support>,
    /// Objects standing on them.
    pub objects: Vec<ObjectProposal>,
}

/// A depth point: map frame, and where it lands in the colour image.
struct CloudPoint {
    map: Point3<f64>,
    px: Option<(f32, f32)>,
}

fn cloud(cap: &RgbdCapture, stride: usize, max_range: f64) -> Vec<CloudPoint> {
    let di = &cap.depth_intrinsics;
    let p = cap.robot_pose;
    let map_from_depth = map_from_base((p.x, p.y, p.yaw)) * cap.depth_mount.base_from_optical();
    let mut out = Vec::with_capacity(cap.depth.data.len() / (stride * stride));
    for v in (0..cap.depth.height).step_by(stride) {
        for u in (0..cap.depth.width).step_by(stride) {
            let Some(d) = cap.depth.get(u, v).filter(|d| *d <= max_range) else { continue };
            let p_d = di.back_project(u as f64, v as f64, d);
            let px = cap.color_intrinsics.project(&(cap.depth_to_color * p_d)).map(|(x, y)| (x as f32, y as f32));
            out.push(CloudPoint { map: map_from_depth * p_d, px });
        }
    }
    out
}

fn cell(x: f64, y: f64, size: f64) -> (i64, i64) {
    ((x / size).floor() as i64, (y / size).floor() as i64)
}

/// The object proposals of a frame ([`ProposalConfig`]); never a box outside the colour image.
pub fn propose_objects(cap: &RgbdCapture, cfg: &ProposalConfig) -> Result<RgbdProposals, ProposalError> {
    let di = &cap.depth_intrinsics;
    if cap.depth.width != di.width || cap.depth.height != di.height || cap.depth.data.len() != di.width * di.height {
        return Err(ProposalError::DepthSize {
            width: cap.depth.width,
            height: cap.depth.height,
            iw: di.width,
            ih: di.height,
        });
    }
    let positive = |v: f64| v.is_finite() && v > 0.0;
    let usable = cfg.stride > 0
        && positive(cfg.cell_m)
        && positive(cfg.max_range_m)
        && positive(cfg.support_cell_m)
        && cfg.min_above_m.is_finite()
        && cfg.max_above_m.is_finite()
        && cfg.min_above_m < cfg.max_above_m
        && cfg.pad_px.is_finite()
        && cfg.min_box_px.is_finite();
    if !usable {
        return Err(ProposalError::BadConfig("stride, cells and the height band must be positive and ordered"));
    }
    let pts = cloud(cap, cfg.stride, cfg.max_range_m);
    let map_pts: Vec<Point3<f64>> = pts.iter().map(|p| p.map).collect();
    let planes = fit_supports(&map_pts, &cfg.planes);
    let mut on_plane = vec![false; pts.len()];
    let footprints: Vec<std::collections::HashSet<(i64, i64)>> = planes
        .iter()
        .map(|pl| {
            pl.inliers
                .iter()
                .map(|&i| {
                    on_plane[i] = true;
                    cell(map_pts[i].x, map_pts[i].y, cfg.support_cell_m)
                })
                .collect()
        })
        .collect();
    let over = |s: usize, p: &Point3<f64>, r: i64| {
        let (cx, cy) = cell(p.x, p.y, cfg.support_cell_m);
        (-r..=r).any(|dx| (-r..=r).any(|dy| footprints[s].contains(&(cx + dx, cy + dy))))
    };
    // Each remaining point to the nearest support below it (within the band) that it stands over.
    let mut by_support: Vec<HashMap<(i64, i64), Vec<usize>>> = vec![HashMap::new(); planes.len()];
    for (i, p) in map_pts.iter().enumerate() {
        if on_plane[i] {
            continue;
        }
        let mut best: Option<(usize, f64)> = None;
        for (s, pl) in planes.iter().enumerate() {
            let h = pl.height(p);
            if h >= cfg.min_above_m
                && h <= cfg.max_above_m
                && best.map_or(true, |b| h < b.1)
                && over(s, p, cfg.support_dilate)
            {
                best = Some((s, h));
            }
        }
        if let Some((s, _)) = best {
            by_support[s].entry(cell(p.x, p.y, cfg.cell_m)).or_default().push(i);
        }
    }
    let (w, h) = (cap.color.width() as f32, cap.color.height() as f32);
    let mut objects = Vec::new();
    for (s, cells) in by_support.iter().enumerate() {
        for members in clusters(cells, cfg.join_cells) {
            if let Some(o) = object(&planes[s], s, &members, &pts, cfg, w, h) {
                // It stands on the support: the table is seen right around where it stands (the
                // dilated footprint alone would take in the edge of a higher table beside a chair).
                if over(s, &Point3::new(o.centroid[0], o.centroid[1], 0.0), 1) {
                    objects.push(o);
                }
            }
        }
    }
    objects.sort_by_key(|o| std::cmp::Reverse(o.points));
    let supports = planes
        .iter()
        .map(|pl| {
            let n = pl.inliers.len().max(1) as f64;
            let c = pl.inliers.iter().fold([0.0; 3], |a, &i| {
                let p = map_pts[i];
                [a[0] + p.x / n, a[1] + p.y / n, a[2] + p.z / n]
            });
            Support { centroid: c, z_m: pl.z_at(c[0], c[1]), points: pl.inliers.len() }
        })
        .collect();
    Ok(RgbdProposals { supports, objects })
}

/// Connected groups of occupied cells (cells at most `join` apart in x and y are neighbours):
/// the point indices of each.
fn clusters(cells: &HashMap<(i64, i64), Vec<usize>>, join: i64) -> Vec<Vec<usize>> {
    let mut keys: Vec<(i64, i64)> = cells.keys().copied().collect();
    keys.sort_unstable();
    let mut seen: std::collections::HashSet<(i64, i64)> = Default::default();
    let mut out = Vec::new();
    for &k in &keys {
        if !seen.insert(k) {
            continue;
        }
        let mut stack = vec![k];
        let mut members = Vec::new();
        while let Some(c) = stack.pop() {
            members.extend_from_slice(&cells[&c]);
            for dx in -join..=join {
                for dy in -join..=join {
                    let n = (c.0 + dx, c.1 + dy);
                    if cells.contains_key(&n) && seen.insert(n) {
                        stack.push(n);
                    }
                }
            }
        }
        out.push(members);
    }
    out
}

/// A cluster as a proposal, if it is object-sized and shows in the colour image.
fn object(
    plane: &Plane,
    support: usize,
    members: &[usize],
    pts: &[CloudPoint],
    cfg: &ProposalConfig,
    w: f32,
    h: f32,
) -> Option<ObjectProposal> {
    if members.len() < cfg.min_points {
        return None;
    }
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    let mut top = f64::NEG_INFINITY;
    let mut sum = [0.0f64; 3];
    let mut b = [f32::INFINITY, f32::INFINITY, f32::NEG_INFINITY, f32::NEG_INFINITY];
    for &i in members {
        let p = pts[i].map;
        lo = [lo[0].min(p.x), lo[1].min(p.y)];
        hi = [hi[0].max(p.x), hi[1].max(p.y)];
        top = top.max(plane.height(&p));
        sum = [sum[0] + p.x, sum[1] + p.y, sum[2] + p.z];
        if let Some((x, y)) = pts[i].px {
            b = [b[0].min(x), b[1].min(y), b[2].max(x), b[3].max(y)];
        }
    }
    let (ex, ey) = (hi[0] - lo[0], hi[1] - lo[1]);
    if top < cfg.min_height_m || top > cfg.max_height_m || ex.hypot(ey) > cfg.max_width_m {
        return None;
    }
    let pad = cfg.pad_px;
    let bbox = [(b[0] - pad).max(0.0), (b[1] - pad).max(0.0), (b[2] + pad).min(w), (b[3] + pad).min(h)];
    if !bbox.iter().all(|v| v.is_finite()) || bbox[2] - bbox[0] < cfg.min_box_px || bbox[3] - bbox[1] < cfg.min_box_px {
        return None;
    }
    let n = members.len() as f64;
    Some(ObjectProposal {
        bbox,
        centroid: [sum[0] / n, sum[1] / n, sum[2] / n],
        extent_m: [ex, ey, top],
        points: members.len(),
        support,
    })
}
