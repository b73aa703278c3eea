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
