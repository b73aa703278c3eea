//! Tabletop segmentation: the object a match box points at, cut out of the depth image as the
//! points standing on a support surface.
//!
//! MACK's boxes come from a coarse feature grid (stride 32 on a 448-pixel input, twice as fine
//! with crop-then-match), so for a small object they often sit beside it, or include much of the
//! table: the paper's median depth of the box (§3.4, eq. 5) then measures the table or the wall
//! behind. Here the box is grown about its centre, every depth pixel registered into it is
//! carried to the map frame (the full camera → base → map transform of [`super::projection`]),
//! the dominant horizontal surface (the mode of the heights: a table top or the floor) is found,
//! the points a little above it and over it are clustered on a grid, and the cluster the match
//! box covers most is the object: its centroid is the target, its extent in the colour image a
//! tight box for a closer look. Where there is no such cluster the caller falls back to the
//! paper's median ([`super::projection::project_target`]).

use super::projection::{
    check_config, map_from_base, CameraIntrinsics, CameraMount, DepthImage, DepthToColor, ProjectionConfig,
    ProjectionError,
};
use nalgebra::{Isometry3, Point3};
use std::collections::HashMap;

/// Smallest spread (standard deviation across its main direction) of a support surface's points, metres.
const MIN_SUPPORT_SPREAD_M: f64 = 0.02;
/// An object's lowest point lies at most this far above `support + min_height`, metres.
const TOUCH_M: f64 = 0.03;

/// Standard deviation of points across their main direction (the smaller principal axis).
fn minor_sd(p: &[(f64, f64)]) -> f64 {
    if p.len() < 2 {
        return 0.0;
    }
    let n = p.len() as f64;
    let (mx, my) = p.iter().fold((0.0, 0.0), |a, q| (a.0 + q.0 / n, a.1 + q.1 / n));
    let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
    for &(x, y) in p {
        sxx += (x - mx) * (x - mx) / n;
        syy += (y - my) * (y - my) / n;
        sxy += (x - mx) * (y - my) / n;
    }
    let tr = 0.5 * (sxx + syy);
    let det = sxx * syy - sxy * sxy;
    (tr - (tr * tr - det).max(0.0).sqrt()).max(0.0).sqrt()
}

/// Settings of [`segment_object`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentConfig {
    /// The match box is grown by this factor about its centre before searching.
    pub search_scale: f64,
    /// Height histogram bin for the support surface, metres.
    pub bin: f64,
    /// Points at least this far above the support belong to objects, metres.
    pub min_height: f64,
    /// ... and at most this far, metres.
    pub max_height: f64,
    /// Clustering grid cell (map x-y), metres.
    pub cell: f64,
    /// Fewest depth points of an object.
    pub min_points: usize,
    /// Largest object extent along map x or y, metres.
    pub max_size: f64,
}

impl Default for SegmentConfig {
    fn default() -> Self {
        Self {
            search_scale: 2.0,
            bin: 0.01,
            min_height: 0.015,
            max_height: 0.5,
            cell: 0.02,
            min_points: 12,
            max_size: 0.5,
        }
    }
}

/// The object found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectSegment {
    /// Centroid of the object's points, map frame (x, y), metres.
    pub map_xy: (f64, f64),
    /// Centroid height above the floor, metres.
    pub z: f64,
    /// Height of the support surface, metres.
    pub support_z: f64,
    /// Depth points of the object.
    pub points: usize,
    /// Median depth of the object's points, metres.
    pub depth_m: f64,
    /// The object's extent in the colour image `[x0, y0, x1, y1]`, pixels.
    pub color_box: [f64; 4],
}

/// Why no object was cut out.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SegmentError {
    /// The inputs themselves are unusable.
    #[error(transparent)]
    Projection(#[from] ProjectionError),
    /// A setting is unusable.
    #[error("invalid segmentation config: {0}")]
    InvalidConfig(&'static str),
    /// No horizontal surface with enough points around the box.
    #[error("no support surface around the box ({points} depth points, the largest height bin holds {mode})")]
    NoSupport {
        /// In-range depth points around the box.
        points: usize,
        /// Points in the fullest height bin.
        mode: usize,
    },
    /// Nothing object-sized stands on the support.
    #[error("nothing object-sized stands on the surface at z {support_z:.2} m around the box ({candidates} points above it)")]
    NoObject {
        /// Height of the support found.
        support_z: f64,
        /// Points above the support.
        candidates: usize,
    },
}

fn check(cfg: &SegmentConfig) -> Result<(), SegmentError> {
    let pos = |v: f64| v.is_finite() && v > 0.0;
    if !(pos(cfg.search_scale) && cfg.search_scale >= 1.0) {
        return Err(SegmentError::InvalidConfig("search_scale must be finite and at least 1"));
    }
    if !(pos(cfg.bin) && pos(cfg.cell) && pos(cfg.max_size)) {
        return Err(SegmentError::InvalidConfig("bin, cell and max_size must be positive"));
    }
    if !(cfg.min_height.is_finite()
        && cfg.min_height >= 0.0
        && cfg.max_height.is_finite()
        && cfg.max_height > cfg.min_height)
    {
        return Err(SegmentError::InvalidConfig("heights must satisfy 0 <= min_height < max_height"));
    }
    if cfg.min_points == 0 {
        return Err(SegmentError::InvalidConfig("min_points must be at least 1"));
    }
    Ok(())
}

/// Cuts out the object that the colour box `color_box` points at (see the module docs).
#[allow(clippy::too_many_arguments)]
pub fn segment_object(
    color_box: [f64; 4],
    depth: &DepthImage,
    depth_intr: &CameraIntrinsics,
    color_intr: &CameraIntrinsics,
    depth_to_color: &Isometry3<f64>,
    depth_mount: &CameraMount,
    robot_pose_in_map: (f64, f64, f64),
    proj: &ProjectionConfig,
    cfg: &SegmentConfig,
) -> Result<ObjectSegment, SegmentError> {
    check_config(proj)?;
    check(cfg)?;
    let (px, py, pyaw) = robot_pose_in_map;
    if !(depth_mount.is_finite() && px.is_finite() && py.is_finite() && pyaw.is_finite()) {
        return Err(ProjectionError::NonFinite { what: "robot pose or depth camera mount" }.into());
    }
    if color_box.iter().any(|v| !v.is_finite()) {
        return Err(ProjectionError::NonFinite { what: "colour box" }.into());
    }
    let [x0, y0, x1, y1] = color_box;
    if x1 <= x0 || y1 <= y0 {
        return Err(ProjectionError::EmptyBox { bbox: color_box }.into());
    }
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let (hw, hh) = (0.5 * (x1 - x0) * cfg.search_scale, 0.5 * (y1 - y0) * cfg.search_scale);
    let grown = [cx - hw, cy - hh, cx + hw, cy + hh];

    // The window searched, clipped to the image, and about one depth pixel in colour pixels.
    let (w, h) = (color_intr.width as f64, color_intr.height as f64);
    let win = [grown[0].max(0.0), grown[1].max(0.0), grown[2].min(w), grown[3].min(h)];
    let pad = (color_intr.fx / depth_intr.fx).max(1.0);
    let reg = DepthToColor::new(*depth_intr, *color_intr, *depth_to_color);
    let to_map = map_from_base(robot_pose_in_map) * depth_mount.base_from_optical();
    struct Pt {
        p: Point3<f64>,
        depth: f64,
        uv: (f64, f64),
    }
    let pts: Vec<Pt> = reg
        .registered_in_box(depth, grown)?
        .into_iter()
        .filter(|(s, _)| s.depth >= proj.min_depth && s.depth <= proj.max_depth)
        .map(|(s, uv)| Pt { p: to_map * depth_intr.back_project(s.u as f64, s.v as f64, s.depth), depth: s.depth, uv })
        .filter(|q| q.p.coords.iter().all(|v| v.is_finite()))
        .collect();
    if pts.len() < cfg.min_points {
        return Err(ProjectionError::TooFewDepthPixels { valid: pts.len(), needed: cfg.min_points }.into());
    }

    // The support: the fullest height bin (a horizontal surface puts many points at one height).
    let mut bins: HashMap<i64, usize> = HashMap::new();
    for q in &pts {
        *bins.entry((q.p.z / cfg.bin).floor() as i64).or_default() += 1;
    }
    let (mode_bin, mode) =
        bins.iter().max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(a.0))).map(|(&b, &n)| (b, n)).unwrap_or((0, 0));
    if mode < cfg.min_points {
        return Err(SegmentError::NoSupport { points: pts.len(), mode });
    }
    let centre = (mode_bin as f64 + 0.5) * cfg.bin;
    let mut zs: Vec<f64> = pts.iter().map(|q| q.p.z).filter(|z| (z - centre).abs() <= cfg.bin).collect();
    zs.sort_by(f64::total_cmp);
    let support_z = zs[zs.len() / 2];
    let (mut sx0, mut sy0, mut sx1, mut sy1) = (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
    let support: Vec<(f64, f64)> =
        pts.iter().filter(|q| (q.p.z - support_z).abs() <= cfg.bin).map(|q| (q.p.x, q.p.y)).collect();
    for &(x, y) in &support {
        sx0 = sx0.min(x);
        sy0 = sy0.min(y);
        sx1 = sx1.max(x);
        sy1 = sy1.max(y);
    }
    // A surface, not a line: the points of one height on a wall lie along it.
    let spread = minor_sd(&support);
    if spread < MIN_SUPPORT_SPREAD_M {
        return Err(SegmentError::NoSupport { points: pts.len(), mode });
    }
    // Over the support (with one cell of slack for the object's front at the occlusion edge):
    // the wall behind a table and the floor beside it are not on it.
    let m = cfg.cell;
    let above: Vec<usize> = (0..pts.len())
        .filter(|&i| {
            let p = pts[i].p;
            p.z >= support_z + cfg.min_height
                && p.z <= support_z + cfg.max_height
                && p.x >= sx0 - m
                && p.x <= sx1 + m
                && p.y >= sy0 - m
                && p.y <= sy1 + m
        })
        .collect();

    // 8-connected clusters on the x-y grid.
    let key = |p: &Point3<f64>| ((p.x / cfg.cell).floor() as i64, (p.y / cfg.cell).floor() as i64);
    let mut grid: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    for &i in &above {
        grid.entry(key(&pts[i].p)).or_default().push(i);
    }
    let mut seen: HashMap<(i64, i64), bool> = HashMap::new();
    let mut best: Option<(usize, f64, Vec<usize>)> = None;
    let mut cells: Vec<(i64, i64)> = grid.keys().copied().collect();
    cells.sort_unstable();
    for start in cells {
        if seen.contains_key(&start) {
            continue;
        }
        let mut stack = vec![start];
        seen.insert(start, true);
        let mut members: Vec<usize> = Vec::new();
        while let Some(c) = stack.pop() {
            members.extend(&grid[&c]);
            for dx in -1..=1 {
                for dy in -1..=1 {
                    let n = (c.0 + dx, c.1 + dy);
                    if grid.contains_key(&n) && !seen.contains_key(&n) {
                        seen.insert(n, true);
                        stack.push(n);
                    }
                }
            }
        }
        if members.len() < cfg.min_points {
            continue;
        }
        let ext = |f: &dyn Fn(&Pt) -> f64| {
            let (lo, hi) = members
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &i| (lo.min(f(&pts[i])), hi.max(f(&pts[i]))));
            hi - lo
        };
        if ext(&|q| q.p.x) > cfg.max_size || ext(&|q| q.p.y) > cfg.max_size {
            continue;
        }
        // It stands on the support ...
        let lowest = members.iter().map(|&i| pts[i].p.z).fold(f64::INFINITY, f64::min);
        if lowest > support_z + cfg.min_height + TOUCH_M {
            continue;
        }
        // ... below the height limit (one cut by it is the side of something taller) ...
        let highest = members.iter().map(|&i| pts[i].p.z).fold(f64::NEG_INFINITY, f64::max);
        if highest > support_z + cfg.max_height - TOUCH_M {
            continue;
        }
        // ... and lies wholly inside the window searched: a cluster cut by its edge is part of
        // something larger (the side of a table, a chair) or only partly in view.
        let edge = members.iter().any(|&i| {
            let (u, v) = pts[i].uv;
            u <= win[0] + pad || u >= win[2] - pad || v <= win[1] + pad || v >= win[3] - pad
        });
        if edge {
            continue;
        }
        // The cluster the match box covers most; ties (and no cover) to the one nearest its centre.
        let inside = members
            .iter()
            .filter(|&&i| {
                let (u, v) = pts[i].uv;
                u >= x0 && u < x1 && v >= y0 && v < y1
            })
            .count();
        let n = members.len() as f64;
        let (mu, mv) = members.iter().fold((0.0, 0.0), |a, &i| (a.0 + pts[i].uv.0 / n, a.1 + pts[i].uv.1 / n));
        let off = (mu - cx).hypot(mv - cy);
        let better = match &best {
            None => true,
            Some((bi, bo, _)) => inside > *bi || (inside == *bi && off < *bo),
        };
        if better {
            best = Some((inside, off, members));
        }
    }
    let Some((_, _, members)) = best else {
        return Err(SegmentError::NoObject { support_z, candidates: above.len() });
    };
    let n = members.len() as f64;
    let c = members.iter().fold(Point3::origin(), |a: Point3<f64>, &i| a + pts[i].p.coords / n);
    let mut ds: Vec<f64> = members.iter().map(|&i| pts[i].depth).collect();
    ds.sort_by(f64::total_cmp);
    let (mut bx0, mut by0, mut bx1, mut by1) = (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
    for &i in &members {
        let (u, v) = pts[i].uv;
        bx0 = bx0.min(u);
        by0 = by0.min(v);
        bx1 = bx1.max(u);
        by1 = by1.max(v);
    }
    // Depth pixels are sparser than colour pixels: pad the box by about one depth pixel.
    let color_box = [(bx0 - pad).max(0.0), (by0 - pad).max(0.0), (bx1 + pad).min(w), (by1 + pad).min(h)];
    Ok(ObjectSegment {
        map_xy: (c.x, c.y),
        z: c.z,
        support_z,
        points: members.len(),
        depth_m: ds[ds.len() / 2],
        color_box,
    })
}
