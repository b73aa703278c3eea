//! A picture of a run: the global costmap in rviz's colours, the last plan (green), the driven
//! path (red), the people (blue) and the robot (yellow), top row = the map's last row.

use crate::costmap::{render_rgb, Costmap};
use crate::geometry::{Point2, Pose2};

fn put(img: &mut [u8], c: &Costmap, x: f64, y: f64, rgb: [u8; 3]) {
    if let Some((mx, my)) = c.world_to_map(x, y) {
        let (w, h) = (c.size_x() as usize, c.size_y() as usize);
        let i = ((h - 1 - my as usize) * w + mx as usize) * 3;
        img[i..i + 3].copy_from_slice(&rgb);
    }
}

fn disk(img: &mut [u8], c: &Costmap, centre: Point2, r: f64, rgb: [u8; 3]) {
    let res = c.resolution();
    let n = (r / res).ceil() as i64;
    for dy in -n..=n {
        for dx in -n..=n {
            let (x, y) = (centre.x + dx as f64 * res, centre.y + dy as f64 * res);
            if (x - centre.x).hypot(y - centre.y) <= r {
                put(img, c, x, y, rgb);
            }
        }
    }
}

/// RGB bytes of the picture.
pub fn render_run(
    c: &Costmap,
    plan: &[Pose2],
    driven: &[Pose2],
    people: &[(Point2, f64)],
    robot: Pose2,
    radius: f64,
) -> Vec<u8> {
    let mut img = render_rgb(c);
    for p in plan {
        put(&mut img, c, p.x, p.y, [0, 200, 0]);
    }
    for p in driven {
        put(&mut img, c, p.x, p.y, [230, 40, 40]);
    }
    for &(p, r) in people {
        disk(&mut img, c, p, r, [60, 120, 255]);
    }
    disk(&mut img, c, Point2::new(robot.x, robot.y), radius, [255, 220, 0]);
    img
}

/// RGB bytes of a map made by SLAM over the true world: free white, unknown grey, occupied black;
/// true walls (the truth's solid cells seen through `align`, the map's frame into the truth's) in
/// red where the map has no wall, dark red where it agrees; the true path green, the estimated
/// keyframe poses blue. Same size as `map`, top row = the map's last row.
pub fn render_slam(
    map: &crate::map::OccupancyGrid,
    truth: &super::Truth,
    align: Pose2,
    true_path: &[Pose2],
    estimate: &[Pose2],
) -> Vec<u8> {
    let (w, h) = (map.info.width as usize, map.info.height as usize);
    let res = f64::from(map.info.resolution);
    let (ox, oy) = (map.info.origin.x, map.info.origin.y);
    let mut img = vec![0u8; w * h * 3];
    for y in 0..h {
        for x in 0..w {
            let v = map.data[y * w + x];
            let c = align.transform_point(Point2::new(ox + (x as f64 + 0.5) * res, oy + (y as f64 + 0.5) * res));
            let solid = truth.solid_at(c.x, c.y);
            let rgb = match (v, solid) {
                (v, true) if v >= 50 => [120, 0, 0],
                (_, true) => [255, 60, 60],
                (v, false) if v >= 50 => [0, 0, 0],
                (0..=49, false) => [255, 255, 255],
                _ => [180, 180, 180],
            };
            let i = ((h - 1 - y) * w + x) * 3;
            img[i..i + 3].copy_from_slice(&rgb);
        }
    }
    let inv = align.inverse();
    let mut dot = |p: Pose2, rgb: [u8; 3], in_truth: bool| {
        let q = if in_truth { inv.transform_point(Point2::new(p.x, p.y)) } else { Point2::new(p.x, p.y) };
        let (fx, fy) = ((q.x - ox) / res, (q.y - oy) / res);
        if fx >= 0.0 && fy >= 0.0 && (fx as usize) < w && (fy as usize) < h {
            let i = ((h - 1 - fy as usize) * w + fx as usize) * 3;
            img[i..i + 3].copy_from_slice(&rgb);
        }
    };
    for &p in true_path {
        dot(p, [0, 170, 0], true);
    }
    for &p in estimate {
        dot(p, [30, 90, 255], false);
    }
    img
}
