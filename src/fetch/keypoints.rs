//! Key-point screening after Yuan et al. §3.2 / Fig. 2: random waypoints over the free area are
//! filtered to navigable cells, then (optionally) pulled onto features derived from the map itself
//! — junctions and doorways of the free-space skeleton and visually cluttered places — merged to
//! the minimum spacing, and given a heading.
//!
//! The skeleton is a Zhang–Suen thinning of the navigable cells; clearance comes from an exact
//! Euclidean distance transform to non-navigable cells (the map border counts as an obstacle).

use crate::costmap::cost::{INSCRIBED_INFLATED_OBSTACLE, NO_INFORMATION};
use crate::costmap::Costmap;
use crate::geometry::point_in_polygon;
use crate::geometry::Pose2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::VecDeque;

/// Skeleton cells whose clutter count is strictly above this quantile of all skeleton cells' counts
/// are clutter candidates.
pub const CLUTTER_PERCENTILE: f64 = 0.9;

/// Settings of the key-point screening.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KeypointConfig {
    /// Smallest spacing between key-points, metres per point.
    pub density_min: f64,
    /// Largest spacing drawn for a waypoint, metres per point.
    pub density_max: f64,
    /// Whether to pull waypoints onto map features and merge them (step 3).
    pub optimize: bool,
    /// Seed of the ChaCha8 generator; the result is a pure function of map, region, config.
    pub seed: u64,
    /// A waypoint this close to a feature (metres) snaps onto the nearest one.
    pub junction_radius: f64,
    /// A skeleton cell narrower than this (twice its clearance, metres) may be a doorway.
    pub doorway_max_width: f64,
    /// Radius (metres, a square window of that half-size) in which obstacle-boundary cells are counted.
    pub clutter_radius: f64,
}

impl Default for KeypointConfig {
    fn default() -> Self {
        Self {
            density_min: 3.5,
            density_max: 4.5,
            optimize: true,
            seed: 0,
            junction_radius: 1.0,
            doorway_max_width: 1.2,
            clutter_radius: 1.0,
        }
    }
}

/// What makes a place a feature.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum FeatureKind {
    /// A narrow passage of the skeleton joining two wider regions.
    Doorway,
    /// A skeleton cell where three or more branches meet (an intersection).
    Junction,
    /// A place with many obstacle-boundary cells around it ("visually complex").
    Clutter,
}

impl FeatureKind {
    fn priority(self) -> u8 {
        match self {
            FeatureKind::Doorway => 3,
            FeatureKind::Junction => 2,
            FeatureKind::Clutter => 1,
        }
    }
}

/// A feature found in the map, at the centre of a navigable skeleton cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Feature {
    /// Its kind.
    pub kind: FeatureKind,
    /// World x, metres.
    pub x: f64,
    /// World y, metres.
    pub y: f64,
}

/// The result of the screening.
#[derive(Debug, Clone, PartialEq)]
pub struct Keypoints {
    /// The random waypoints after the navigability filter (steps 1–2), with headings.
    pub before: Vec<Pose2>,
    /// The final key-points (equal to `before` when `optimize` is false).
    pub after: Vec<Pose2>,
    /// Features derived from the map (empty when `optimize` is false), inside the region if given.
    pub features: Vec<Feature>,
}

/// Why the screening was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KeypointError {
    /// The costmap has no cells.
    #[error("empty costmap")]
    EmptyMap,
    /// No navigable cell (in the region, if given).
    #[error("no free cells to place key-points in")]
    NoFreeCells,
    /// The region polygon covers no cell of the map.
    #[error("region lies outside the map")]
    RegionOutsideMap,
    /// The settings or the region polygon are unusable.
    #[error("bad key-point config: {0}")]
    BadConfig(String),
}

/// Whether a cost lets the robot's centre stand there.
fn navigable_cost(c: u8) -> bool {
    c < INSCRIBED_INFLATED_OBSTACLE && c != NO_INFORMATION
}

/// Whether a world point lies on a navigable cell.
pub fn is_navigable(costmap: &Costmap, x: f64, y: f64) -> bool {
    costmap.world_to_map(x, y).and_then(|(mx, my)| costmap.cost(mx, my)).is_some_and(navigable_cost)
}

fn polygon_centroid(poly: &[(f64, f64)]) -> (f64, f64) {
    let (mut a, mut cx, mut cy) = (0.0, 0.0, 0.0);
    for i in 0..poly.len() {
        let (x0, y0) = poly[i];
        let (x1, y1) = poly[(i + 1) % poly.len()];
        let cr = x0 * y1 - x1 * y0;
        a += cr;
        cx += (x0 + x1) * cr;
        cy += (y0 + y1) * cr;
    }
    if a.abs() < 1e-12 {
        let n = poly.len() as f64;
        (poly.iter().map(|p| p.0).sum::<f64>() / n, poly.iter().map(|p| p.1).sum::<f64>() / n)
    } else {
        (cx / (3.0 * a), cy / (3.0 * a))
    }
}

fn validate(cfg: &KeypointConfig, region: Option<&[(f64, f64)]>) -> Result<(), KeypointError> {
    let bad = |m: &str| Err(KeypointError::BadConfig(m.into()));
    let finite = [cfg.density_min, cfg.density_max, cfg.junction_radius, cfg.doorway_max_width, cfg.clutter_radius];
    if finite.iter().any(|v| !v.is_finite()) {
        return bad("all distances must be finite");
    }
    if cfg.density_min <= 0.0 {
        return bad("density_min must be > 0");
    }
    if cfg.density_min > cfg.density_max {
        return bad("density_min must be <= density_max");
    }
    if cfg.junction_radius < 0.0 || cfg.clutter_radius < 0.0 || cfg.doorway_max_width <= 0.0 {
        return bad("junction_radius, clutter_radius must be >= 0 and doorway_max_width > 0");
    }
    if let Some(r) = region {
        if r.len() < 3 || r.iter().any(|p| !(p.0.is_finite() && p.1.is_finite())) {
            return bad("region must have at least 3 finite vertices");
        }
    }
    Ok(())
}

/// Screens key-points on `costmap` (restricted to the `region` polygon if given); see the module
/// documentation for the steps.
pub fn screen_keypoints(
    costmap: &Costmap,
    region: Option<&[(f64, f64)]>,
    cfg: &KeypointConfig,
) -> Result<Keypoints, KeypointError> {
    validate(cfg, region)?;
    let (w, h) = (costmap.size_x() as usize, costmap.size_y() as usize);
    if w == 0 || h == 0 || costmap.data().is_empty() {
        return Err(KeypointError::EmptyMap);
    }
    let data = costmap.data();
    let in_region = |x: f64, y: f64| region.map_or(true, |p| point_in_polygon(p, x, y));
    let ok = |x: f64, y: f64| is_navigable(costmap, x, y) && in_region(x, y);

    // Cells of the area: in the region (by centre); free ones are candidates.
    let mut any_in_region = false;
    let mut free: Vec<usize> = Vec::new();
    for my in 0..h {
        for mx in 0..w {
            let (x, y) = costmap.map_to_world(mx as u32, my as u32);
            if in_region(x, y) {
                any_in_region = true;
                if navigable_cost(data[my * w + mx]) {
                    free.push(my * w + mx);
                }
            }
        }
    }
    if !any_in_region {
        return Err(KeypointError::RegionOutsideMap);
    }
    if free.is_empty() {
        return Err(KeypointError::NoFreeCells);
    }

    // Step 1: dart throwing with a per-point radius in [density_min, density_max].
    let res = costmap.resolution();
    let (ox, oy) = costmap.origin();
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
    let area = free.len() as f64 * res * res;
    let attempts = (60.0 * (area / (cfg.density_min * cfg.density_min)).ceil() + 200.0).min(2.0e6) as usize;
    let mut darts: Vec<(f64, f64, f64)> = Vec::new();
    for _ in 0..attempts {
        let cell = free[rng.gen_range(0..free.len())];
        let x = ox + ((cell % w) as f64 + rng.gen::<f64>()) * res;
        let y = oy + ((cell / w) as f64 + rng.gen::<f64>()) * res;
        let r = if cfg.density_max > cfg.density_min {
            rng.gen_range(cfg.density_min..=cfg.density_max)
        } else {
            cfg.density_min
        };
        if darts.iter().all(|&(px, py, pr)| (px - x).hypot(py - y) >= r.max(pr)) {
            darts.push((x, y, r));
        }
    }
    // Step 2: drop anything not navigable (or outside the region).
    darts.retain(|&(x, y, _)| ok(x, y));

    let origin_heading = |x: f64, y: f64| -> f64 {
        if let Some(p) = region {
            let (cx, cy) = polygon_centroid(p);
            if (cx - x).hypot(cy - y) > 1e-9 {
                return (cy - y).atan2(cx - x);
            }
        }
        most_open_heading(costmap, x, y)
    };
    let before: Vec<Pose2> = darts.iter().map(|&(x, y, _)| Pose2::new(x, y, origin_heading(x, y))).collect();
    if !cfg.optimize {
        return Ok(Keypoints { after: before.clone(), before, features: Vec::new() });
    }

    // Step 3: features, snapping, merging.
    let features: Vec<Feature> = find_features(costmap, cfg).into_iter().filter(|f| in_region(f.x, f.y)).collect();
    // Each point: position, spacing radius, feature priority (0 = none).
    let mut pts: Vec<(f64, f64, f64, u8)> = darts.iter().map(|&(x, y, r)| (x, y, r, 0)).collect();
    let mut assigned = vec![false; pts.len()];
    // Phase A: each doorway / junction takes the nearest free waypoint within that waypoint's spacing.
    for f in features.iter().filter(|f| f.kind != FeatureKind::Clutter) {
        let best = (0..pts.len())
            .filter(|&i| !assigned[i])
            .map(|i| (i, (pts[i].0 - f.x).hypot(pts[i].1 - f.y)))
            .filter(|&(i, d)| d <= pts[i].2.max(cfg.junction_radius))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((i, _)) = best {
            pts[i] = (f.x, f.y, pts[i].2, f.kind.priority());
            assigned[i] = true;
        }
    }
    // Phase B: remaining waypoints snap onto the nearest feature within junction_radius.
    for i in 0..pts.len() {
        if assigned[i] {
            continue;
        }
        let best = features
            .iter()
            .map(|f| (f, (pts[i].0 - f.x).hypot(pts[i].1 - f.y)))
            .filter(|&(_, d)| d <= cfg.junction_radius)
            .min_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((f, _)) = best {
            pts[i] = (f.x, f.y, pts[i].2, f.kind.priority());
        }
    }
    pts.retain(|p| ok(p.0, p.1));
    // Merge: closest pair below density_min until none remains.
    loop {
        let mut closest: Option<(usize, usize, f64)> = None;
        for i in 0..pts.len() {
            for j in i + 1..pts.len() {
                let d = (pts[i].0 - pts[j].0).hypot(pts[i].1 - pts[j].1);
                if d < cfg.density_min && closest.map_or(true, |c| d < c.2) {
                    closest = Some((i, j, d));
                }
            }
        }
        let Some((i, j, _)) = closest else { break };
        let (a, b) = (pts[i], pts[j]);
        let (mx, my) = ((a.0 + b.0) / 2.0, (a.1 + b.1) / 2.0);
        pts[i] = if a.3 == 0 && b.3 == 0 && ok(mx, my) {
            (mx, my, a.2.max(b.2), 0)
        } else if b.3 > a.3 {
            b
        } else {
            a
        };
        pts.remove(j);
    }
    // Step 4: headings.
    let after = pts.iter().map(|&(x, y, _, _)| Pose2::new(x, y, origin_heading(x, y))).collect();
    Ok(Keypoints { before, after, features })
}

/// The heading (one of 16) whose free ray from (x, y) through navigable cells is longest.
pub fn most_open_heading(costmap: &Costmap, x: f64, y: f64) -> f64 {
    let res = costmap.resolution();
    let (sx, sy) = costmap.size_in_meters();
    let max_range = sx.hypot(sy);
    let step = res / 2.0;
    let mut best = (0.0, f64::NEG_INFINITY);
    for k in 0..16 {
        let a = k as f64 * std::f64::consts::TAU / 16.0 - std::f64::consts::PI;
        let (s, c) = a.sin_cos();
        let mut len = 0.0;
        while len < max_range && is_navigable(costmap, x + c * (len + step), y + s * (len + step)) {
            len += step;
        }
        if len > best.1 {
            best = (a, len);
        }
    }
    best.0
}

/// Clearance in cells of every cell to the nearest non-navigable cell or the map border.
fn clearance(nav: &[bool], w: usize, h: usize) -> Vec<f64> {
    let (pw, ph) = (w + 2, h + 2);
    let big = ((pw + ph) * (pw + ph)) as f64;
    let mut g = vec![0.0; pw * ph];
    for y in 0..h {
        for x in 0..w {
            if nav[y * w + x] {
                g[(y + 1) * pw + x + 1] = big;
            }
        }
    }
    let n = pw.max(ph);
    let (mut f, mut out, mut v, mut z) = (vec![0.0; n], vec![0.0; n], vec![0usize; n], vec![0.0; n + 1]);
    for x in 0..pw {
        for y in 0..ph {
            f[y] = g[y * pw + x];
        }
        crate::geometry::edt_1d(&f[..ph], &mut out[..ph], &mut v, &mut z);
        for y in 0..ph {
            g[y * pw + x] = out[y];
        }
    }
    for y in 0..ph {
        f[..pw].copy_from_slice(&g[y * pw..(y + 1) * pw]);
        crate::geometry::edt_1d(&f[..pw], &mut out[..pw], &mut v, &mut z);
        g[y * pw..(y + 1) * pw].copy_from_slice(&out[..pw]);
    }
    let mut d = vec![0.0; w * h];
    for y in 0..h {
        for x in 0..w {
            d[y * w + x] = g[(y + 1) * pw + x + 1].sqrt();
        }
    }
    d
}

/// The 8 neighbours P2..P9 (N, NE, E, SE, S, SW, W, NW) of a cell; off-grid counts as false.
fn neighbours(img: &[bool], w: usize, h: usize, x: usize, y: usize) -> [bool; 8] {
    const D: [(i64, i64); 8] = [(0, -1), (1, -1), (1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1)];
    let mut out = [false; 8];
    for (o, (dx, dy)) in out.iter_mut().zip(D) {
        let (nx, ny) = (x as i64 + dx, y as i64 + dy);
        *o = nx >= 0 && ny >= 0 && (nx as usize) < w && (ny as usize) < h && img[ny as usize * w + nx as usize];
    }
    out
}

/// Zhang–Suen thinning of the navigable cells.
fn skeleton(nav: &[bool], w: usize, h: usize) -> Vec<bool> {
    let mut img = nav.to_vec();
    loop {
        let mut changed = false;
        for step in 0..2 {
            let mut del = Vec::new();
            for y in 0..h {
                for x in 0..w {
                    if !img[y * w + x] {
                        continue;
                    }
                    let p = neighbours(&img, w, h, x, y);
                    let b = p.iter().filter(|&&v| v).count();
                    let a = (0..8).filter(|&i| !p[i] && p[(i + 1) % 8]).count();
                    let (p2, p4, p6, p8) = (p[0], p[2], p[4], p[6]);
                    let cond = if step == 0 { !(p4 && p6 && (p2 || p8)) } else { !(p2 && p8 && (p4 || p6)) };
                    if (2..=6).contains(&b) && a == 1 && cond {
                        del.push(y * w + x);
                    }
                }
            }
            changed |= !del.is_empty();
            for i in del {
                img[i] = false;
            }
        }
        if !changed {
            return img;
        }
    }
}

/// Groups cells (flat indices) within `reach` cells (Chebyshev) of each other; each group is
/// represented by its member nearest to the group's mean.
fn cluster(cells: &[usize], w: usize, h: usize, reach: usize) -> Vec<usize> {
    let mut mark = vec![usize::MAX; w * h];
    for (k, &c) in cells.iter().enumerate() {
        mark[c] = k;
    }
    let mut seen = vec![false; cells.len()];
    let mut reps = Vec::new();
    for start in 0..cells.len() {
        if seen[start] {
            continue;
        }
        seen[start] = true;
        let mut group = vec![cells[start]];
        let mut queue = VecDeque::from([cells[start]]);
        while let Some(c) = queue.pop_front() {
            let (cx, cy) = (c % w, c / w);
            for y in cy.saturating_sub(reach)..(cy + reach + 1).min(h) {
                for x in cx.saturating_sub(reach)..(cx + reach + 1).min(w) {
                    let k = mark[y * w + x];
                    if k != usize::MAX && !seen[k] {
                        seen[k] = true;
                        group.push(cells[k]);
                        queue.push_back(cells[k]);
                    }
                }
            }
        }
        let n = group.len() as f64;
        let mx = group.iter().map(|c| (c % w) as f64).sum::<f64>() / n;
        let my = group.iter().map(|c| (c / w) as f64).sum::<f64>() / n;
        let d = |c: &usize| ((c % w) as f64 - mx).hypot((c / w) as f64 - my);
        reps.push(*group.iter().min_by(|a, b| d(a).total_cmp(&d(b))).expect("non-empty group"));
    }
    reps
}

/// Junctions, doorways and clutter derived from the costmap (whole map), in that order.
pub fn find_features(costmap: &Costmap, cfg: &KeypointConfig) -> Vec<Feature> {
    let (w, h) = (costmap.size_x() as usize, costmap.size_y() as usize);
    let res = costmap.resolution();
    let nav: Vec<bool> = costmap.data().iter().map(|&c| navigable_cost(c)).collect();
    let dist = clearance(&nav, w, h);
    let skel = skeleton(&nav, w, h);
    let skel_cells: Vec<usize> = (0..w * h).filter(|&i| skel[i]).collect();
    let at = |c: usize, kind| {
        let (x, y) = costmap.map_to_world((c % w) as u32, (c / w) as u32);
        Feature { kind, x, y }
    };
    let mut out = Vec::new();

    // Doorways: narrow skeleton cells with wider skeleton cells on opposite sides nearby.
    let width = |c: usize| 2.0 * dist[c] * res;
    let wide_min = 1.5 * cfg.doorway_max_width;
    let reach = ((2.0 * cfg.doorway_max_width + 0.5) / res).ceil() as i64;
    let mut door_cells = Vec::new();
    for &c in &skel_cells {
        if width(c) >= cfg.doorway_max_width {
            continue;
        }
        let (cx, cy) = ((c % w) as i64, (c / w) as i64);
        let mut dirs: Vec<(f64, f64)> = Vec::new();
        for y in (cy - reach).max(0)..(cy + reach + 1).min(h as i64) {
            for x in (cx - reach).max(0)..(cx + reach + 1).min(w as i64) {
                let o = y as usize * w + x as usize;
                let (dx, dy) = ((x - cx) as f64, (y - cy) as f64);
                if skel[o] && width(o) >= wide_min && dx.hypot(dy) <= reach as f64 {
                    let n = dx.hypot(dy);
                    dirs.push((dx / n, dy / n));
                }
            }
        }
        let opposite = dirs.iter().any(|a| dirs.iter().any(|b| a.0 * b.0 + a.1 * b.1 < -0.5));
        if opposite {
            door_cells.push(c);
        }
    }
    let merge = ((0.5 / res).ceil() as usize).max(2);
    out.extend(cluster(&door_cells, w, h, merge).into_iter().map(|c| at(c, FeatureKind::Doorway)));

    // Junctions: skeleton cells whose 5×5 ring is crossed by three or more skeleton branches.
    let mut junction_cells = Vec::new();
    const RING: [(i64, i64); 16] = [
        (-2, -2),
        (-1, -2),
        (0, -2),
        (1, -2),
        (2, -2),
        (2, -1),
        (2, 0),
        (2, 1),
        (2, 2),
        (1, 2),
        (0, 2),
        (-1, 2),
        (-2, 2),
        (-2, 1),
        (-2, 0),
        (-2, -1),
    ];
    for &c in &skel_cells {
        let (cx, cy) = ((c % w) as i64, (c / w) as i64);
        let r: Vec<bool> = RING
            .iter()
            .map(|&(dx, dy)| {
                let (x, y) = (cx + dx, cy + dy);
                x >= 0 && y >= 0 && (x as usize) < w && (y as usize) < h && skel[y as usize * w + x as usize]
            })
            .collect();
        let branches = (0..16).filter(|&i| !r[i] && r[(i + 1) % 16]).count();
        let near = neighbours(&skel, w, h, c % w, c / w).iter().filter(|&&v| v).count();
        if branches >= 3 && near >= 3 {
            junction_cells.push(c);
        }
    }
    out.extend(cluster(&junction_cells, w, h, merge).into_iter().map(|c| at(c, FeatureKind::Junction)));

    // Clutter: obstacle-boundary cells counted in a square window (summed-area table).
    let mut sat = vec![0u32; (w + 1) * (h + 1)];
    for y in 0..h {
        for x in 0..w {
            let boundary = !nav[y * w + x]
                && [(0i64, -1i64), (1, 0), (0, 1), (-1, 0)].iter().any(|&(dx, dy)| {
                    let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                    nx >= 0 && ny >= 0 && (nx as usize) < w && (ny as usize) < h && nav[ny as usize * w + nx as usize]
                });
            sat[(y + 1) * (w + 1) + x + 1] =
                boundary as u32 + sat[y * (w + 1) + x + 1] + sat[(y + 1) * (w + 1) + x] - sat[y * (w + 1) + x];
        }
    }
    let rc = costmap.cell_distance(cfg.clutter_radius) as usize;
    let count = |c: usize| {
        let (cx, cy) = (c % w, c / w);
        let (x0, y0, x1, y1) =
            (cx.saturating_sub(rc), cy.saturating_sub(rc), (cx + rc + 1).min(w), (cy + rc + 1).min(h));
        sat[y1 * (w + 1) + x1] + sat[y0 * (w + 1) + x0] - sat[y0 * (w + 1) + x1] - sat[y1 * (w + 1) + x0]
    };
    let counts: Vec<u32> = skel_cells.iter().map(|&c| count(c)).collect();
    if !counts.is_empty() {
        let mut sorted = counts.clone();
        sorted.sort_unstable();
        let thr = sorted[((sorted.len() - 1) as f64 * CLUTTER_PERCENTILE).round() as usize];
        let clutter: Vec<usize> =
            skel_cells.iter().zip(&counts).filter(|&(_, &n)| n > thr && n > 0).map(|(&c, _)| c).collect();
        out.extend(cluster(&clutter, w, h, merge).into_iter().map(|c| at(c, FeatureKind::Clutter)));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::costmap::cost::{FREE_SPACE, LETHAL_OBSTACLE};
    use crate::costmap::GridGeometry;

    /// Sets cells whose centres lie in [x0, x1) × [y0, y1) to `v`.
    fn fill(cm: &mut Costmap, x0: f64, y0: f64, x1: f64, y1: f64, v: u8) {
        for my in 0..cm.size_y() {
            for mx in 0..cm.size_x() {
                let (x, y) = cm.map_to_world(mx, my);
                if x >= x0 && x < x1 && y >= y0 && y < y1 {
                    cm.set_cost(mx, my, v);
                }
            }
        }
    }

    /// Room A [1, 9]×[1, 9] and room B [9.3, 17]×[1, 9] joined by a 1 m door at x 9–9.3,
    /// y 4.5–5.5; a 2 m corridor y 12–14, x 2–28, with a stem x 20–22 up to y 19 (T at (21, 13)).
    fn test_map() -> Costmap {
        let geo = GridGeometry { size_x: 300, size_y: 200, resolution: 0.1, origin_x: 0.0, origin_y: 0.0 };
        let mut cm = Costmap::new(geo, LETHAL_OBSTACLE).unwrap();
        fill(&mut cm, 1.0, 1.0, 9.0, 9.0, FREE_SPACE);
        fill(&mut cm, 9.3, 1.0, 17.0, 9.0, FREE_SPACE);
        fill(&mut cm, 9.0, 4.5, 9.3, 5.5, FREE_SPACE);
        fill(&mut cm, 2.0, 12.0, 28.0, 14.0, FREE_SPACE);
        fill(&mut cm, 20.0, 14.0, 22.0, 19.0, FREE_SPACE);
        // A thin inscribed band along room A's south wall: navigable nowhere.
        fill(&mut cm, 1.0, 1.0, 9.0, 1.3, INSCRIBED_INFLATED_OBSTACLE);
        cm
    }

    fn cfg(seed: u64) -> KeypointConfig {
        KeypointConfig { seed, ..KeypointConfig::default() }
    }

    #[test]
    fn optimised_points_are_navigable_and_spaced() {
        let cm = test_map();
        for seed in 0..4 {
            let k = screen_keypoints(&cm, None, &cfg(seed)).unwrap();
            assert!(!k.after.is_empty());
            for (i, a) in k.after.iter().enumerate() {
                assert!(is_navigable(&cm, a.x, a.y), "seed {seed}: {a:?} not navigable");
                for b in &k.after[i + 1..] {
                    assert!((a.x - b.x).hypot(a.y - b.y) >= 3.5, "seed {seed}: {a:?} {b:?} too close");
                }
            }
        }
    }

    #[test]
    fn finds_doorway_in_door_and_junction_at_t() {
        let cm = test_map();
        let f = find_features(&cm, &cfg(0));
        let door = f.iter().filter(|f| f.kind == FeatureKind::Doorway).collect::<Vec<_>>();
        assert!(!door.is_empty(), "{f:?}");
        assert!(door.iter().all(|d| (d.x - 9.15).abs() < 0.6 && (d.y - 5.0).abs() < 0.6), "{door:?}");
        assert!(f.iter().any(|j| j.kind == FeatureKind::Junction && (j.x - 21.0).hypot(j.y - 13.0) < 1.0), "{f:?}");
    }

    #[test]
    fn a_keypoint_moves_onto_the_doorway() {
        let cm = test_map();
        for seed in 0..4 {
            let k = screen_keypoints(&cm, None, &cfg(seed)).unwrap();
            let door = k.features.iter().find(|f| f.kind == FeatureKind::Doorway).unwrap();
            assert!(k.after.iter().any(|p| p.x == door.x && p.y == door.y), "seed {seed}");
            assert!(!k.before.iter().any(|p| p.x == door.x && p.y == door.y));
        }
    }

    #[test]
    fn deterministic_per_seed() {
        let cm = test_map();
        let a = screen_keypoints(&cm, None, &cfg(7)).unwrap();
        let b = screen_keypoints(&cm, None, &cfg(7)).unwrap();
        let c = screen_keypoints(&cm, None, &cfg(8)).unwrap();
        assert_eq!(a, b);
        assert_ne!(a.before, c.before);
        assert_ne!(a.after, c.after);
    }

    #[test]
    fn region_keeps_points_inside_and_faces_centroid() {
        let cm = test_map();
        let room_b = [(9.3, 1.0), (17.0, 1.0), (17.0, 9.0), (9.3, 9.0)];
        for seed in 0..3 {
            let k = screen_keypoints(&cm, Some(&room_b), &cfg(seed)).unwrap();
            assert!(!k.after.is_empty());
            for p in k.before.iter().chain(&k.after) {
                assert!(point_in_polygon(&room_b, p.x, p.y), "{p:?}");
                let want = (5.0 - p.y).atan2(13.15 - p.x);
                assert!((p.yaw - want).abs() < 1e-9);
            }
            assert!(k.features.iter().all(|f| point_in_polygon(&room_b, f.x, f.y)));
        }
    }

    #[test]
    fn unoptimised_gives_filtered_random_points() {
        let cm = test_map();
        let k = screen_keypoints(&cm, None, &KeypointConfig { optimize: false, ..cfg(3) }).unwrap();
        assert_eq!(k.before, k.after);
        assert!(k.features.is_empty());
        assert!(k.after.len() > 5);
        for (i, a) in k.after.iter().enumerate() {
            assert!(is_navigable(&cm, a.x, a.y));
            for b in &k.after[i + 1..] {
                assert!((a.x - b.x).hypot(a.y - b.y) >= 3.5);
            }
        }
        // Open-view headings: along the corridor, the longest ray is horizontal-ish or vertical.
        assert!(k.after.iter().all(|p| p.yaw.is_finite()));
    }

    #[test]
    fn errors_are_typed() {
        let cm = test_map();
        let bad = |c: KeypointConfig| matches!(screen_keypoints(&cm, None, &c), Err(KeypointError::BadConfig(_)));
        assert!(bad(KeypointConfig { density_min: 5.0, density_max: 4.0, ..cfg(0) }));
        assert!(bad(KeypointConfig { density_min: 0.0, density_max: 4.0, ..cfg(0) }));
        assert!(bad(KeypointConfig { density_min: -1.0, density_max: 4.0, ..cfg(0) }));
        let far = [(100.0, 100.0), (110.0, 100.0), (110.0, 110.0)];
        assert_eq!(screen_keypoints(&cm, Some(&far), &cfg(0)), Err(KeypointError::RegionOutsideMap));
        let wall = [(17.5, 1.0), (19.0, 1.0), (19.0, 9.0), (17.5, 9.0)];
        assert_eq!(screen_keypoints(&cm, Some(&wall), &cfg(0)), Err(KeypointError::NoFreeCells));
        let geo = GridGeometry { size_x: 10, size_y: 10, resolution: 0.1, origin_x: 0.0, origin_y: 0.0 };
        let blocked = Costmap::new(geo, NO_INFORMATION).unwrap();
        assert_eq!(screen_keypoints(&blocked, None, &cfg(0)), Err(KeypointError::NoFreeCells));
    }
}
