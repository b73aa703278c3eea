//! The true world the simulator checks against: the map's occupied cells plus the extra
//! obstacles and the tables, the hazards, and the people where they are at a given time. Laser
//! rays are cast against it (low obstacles and drops lie below the laser plane; glass passes a ray
//! with its `laser_pass` probability) and footprints collide with it (walls, low obstacles, glass,
//! people: the first touching point is the bumper's contact); the navigation stack never sees it
//! directly. Ground-truth queries for labels are in `ground.rs`.

use super::ground::segment_distance;
use super::hazards::{FloorMaterial, FloorSpec, HazardSpec, SlowMaterial};
use super::world::{PersonSpec, TableSpec, World};
use crate::geometry::point_in_polygon;
use crate::geometry::{Point2, Pose2};
use crate::map::OccupancyGrid;
use rand::Rng;
use serde::Serialize;

/// Solid cells, hazards and walking people.
#[derive(Debug, Clone)]
pub struct Truth {
    solid: Vec<bool>,
    w: usize,
    h: usize,
    res: f64,
    ox: f64,
    oy: f64,
    people: Vec<PersonSpec>,
    pub(super) hazards: Vec<HazardSpec>,
    /// Per hazard, its outline's bounds [x0, y0, x1, y1].
    pub(super) hazard_bounds: Vec<[f64; 4]>,
    pub(super) floor: FloorMaterial,
    pub(super) floor_areas: Vec<FloorSpec>,
    pub(super) tables: Vec<TableSpec>,
    pub(super) obstacles: Vec<Vec<[f64; 2]>>,
    pub(super) wall_height: f64,
}

/// What the bumper touched.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactWith {
    /// A wall, an obstacle or a table.
    Static,
    /// An obstacle below the laser plane.
    LowObstacle,
    /// A glass pane.
    Glass,
    /// A person.
    Person,
}

/// A bumper contact: the point of the footprint's outline that touches, map frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Contact {
    /// Where, metres, map frame.
    pub point: [f64; 2],
    /// What.
    pub what: ContactWith,
}

/// Where a person is at time `t` walking its polyline back and forth, standing `wait_s` at each
/// end.
pub fn person_at(p: &PersonSpec, t: f64) -> Point2 {
    let segs: Vec<f64> = p.path.windows(2).map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1])).collect();
    let total: f64 = segs.iter().sum();
    if total <= 0.0 || p.speed <= 0.0 {
        return Point2::new(p.path[0][0], p.path[0][1]);
    }
    let leg = total / p.speed;
    let wait = p.wait_s;
    // One cycle: out, wait at the far end, back, wait at the start.
    let c = t.rem_euclid(2.0 * (leg + wait));
    let mut s = if c < leg {
        c * p.speed
    } else if c < leg + wait {
        total
    } else if c < 2.0 * leg + wait {
        2.0 * total - (c - wait) * p.speed
    } else {
        0.0
    };
    s = s.clamp(0.0, total);
    for (i, &len) in segs.iter().enumerate() {
        if s <= len {
            let f = if len > 0.0 { s / len } else { 0.0 };
            let (a, b) = (p.path[i], p.path[i + 1]);
            return Point2::new(a[0] + (b[0] - a[0]) * f, a[1] + (b[1] - a[1]) * f);
        }
        s -= len;
    }
    let last = p.path[p.path.len() - 1];
    Point2::new(last[0], last[1])
}

impl Truth {
    /// The true world of `world` on its loaded map (occupied cells are solid; unknown is not).
    pub fn new(world: &World, map: &OccupancyGrid) -> Self {
        let (w, h) = (map.info.width as usize, map.info.height as usize);
        let res = map.info.resolution as f64;
        let (ox, oy) = (map.info.origin.x, map.info.origin.y);
        let mut solid: Vec<bool> = map.data.iter().map(|&v| v >= 65).collect();
        let polygons = world.obstacles.iter().map(|o| &o.polygon).chain(world.tables.iter().map(|t| &t.polygon));
        for polygon in polygons {
            let xs = polygon.iter().map(|p| p[0]);
            let ys = polygon.iter().map(|p| p[1]);
            let (x0, x1) = (xs.clone().fold(f64::MAX, f64::min), xs.fold(f64::MIN, f64::max));
            let (y0, y1) = (ys.clone().fold(f64::MAX, f64::min), ys.fold(f64::MIN, f64::max));
            let cx = |x: f64| (((x - ox) / res).floor().max(0.0) as usize).min(w.saturating_sub(1));
            let cy = |y: f64| (((y - oy) / res).floor().max(0.0) as usize).min(h.saturating_sub(1));
            for j in cy(y0)..=cy(y1) {
                for i in cx(x0)..=cx(x1) {
                    let c = Point2::new(ox + (i as f64 + 0.5) * res, oy + (j as f64 + 0.5) * res);
                    if point_in_polygon(polygon, c.x, c.y) {
                        solid[j * w + i] = true;
                    }
                }
            }
        }
        let hazard_bounds = world
            .hazards
            .iter()
            .map(|hz| {
                let o = hz.outline();
                o.iter().fold([f64::MAX, f64::MAX, f64::MIN, f64::MIN], |b, p| {
                    [b[0].min(p[0]), b[1].min(p[1]), b[2].max(p[0]), b[3].max(p[1])]
                })
            })
            .collect();
        Self {
            solid,
            w,
            h,
            res,
            ox,
            oy,
            people: world.people.clone(),
            hazards: world.hazards.clone(),
            hazard_bounds,
            floor: world.floor.material,
            floor_areas: world.floor_areas.clone(),
            tables: world.tables.clone(),
            obstacles: world.obstacles.iter().map(|o| o.polygon.clone()).collect(),
            wall_height: world.camera.wall_height,
        }
    }

    /// The world's hazards.
    pub fn hazards(&self) -> &[HazardSpec] {
        &self.hazards
    }

    fn near_hazard(&self, i: usize, x: f64, y: f64, margin: f64) -> bool {
        let b = self.hazard_bounds[i];
        x >= b[0] - margin && x <= b[2] + margin && y >= b[1] - margin && y <= b[3] + margin
    }

    /// How deep the floor falls at a point, metres (`None`: no drop there).
    pub fn drop_at(&self, x: f64, y: f64) -> Option<f64> {
        self.hazards.iter().enumerate().find_map(|(i, h)| match h {
            HazardSpec::Drop { polygon, depth }
                if self.near_hazard(i, x, y, 0.0) && point_in_polygon(polygon, x, y) =>
            {
                Some(*depth)
            }
            _ => None,
        })
    }

    /// The slow zone at a point: (its index in the hazards, material, safe speed m/s).
    pub fn slow_zone_at(&self, x: f64, y: f64) -> Option<(usize, SlowMaterial, f64)> {
        self.hazards.iter().enumerate().find_map(|(i, h)| match h {
            HazardSpec::SlowZone { polygon, material, safe_speed, .. }
                if self.near_hazard(i, x, y, 0.0) && point_in_polygon(polygon, x, y) =>
            {
                Some((i, *material, *safe_speed))
            }
            _ => None,
        })
    }

    /// What solid thing (not a person) a point of a footprint touches. A glass pane counts within
    /// 1 cm of its faces, so the outline's probes 2 cm apart cannot straddle it.
    fn touches(&self, p: Point2) -> Option<ContactWith> {
        if self.solid_at(p.x, p.y) {
            return Some(ContactWith::Static);
        }
        for (i, h) in self.hazards.iter().enumerate() {
            if !self.near_hazard(i, p.x, p.y, 0.05) {
                continue;
            }
            match h {
                HazardSpec::LowObstacle { polygon, .. } if point_in_polygon(polygon, p.x, p.y) => {
                    return Some(ContactWith::LowObstacle)
                }
                HazardSpec::Glass { from, to, thickness, .. }
                    if segment_distance(*from, *to, p.x, p.y) < thickness / 2.0 + 0.01 =>
                {
                    return Some(ContactWith::Glass)
                }
                _ => {}
            }
        }
        None
    }

    /// Adds a static obstacle (a polygon, map frame) to the true world, e.g. something put down
    /// after the robot planned.
    pub fn add_obstacle(&mut self, polygon: &[[f64; 2]]) {
        let (w, h, res, ox, oy) = (self.w, self.h, self.res, self.ox, self.oy);
        for j in 0..h {
            for i in 0..w {
                let c = Point2::new(ox + (i as f64 + 0.5) * res, oy + (j as f64 + 0.5) * res);
                if point_in_polygon(polygon, c.x, c.y) {
                    self.solid[j * w + i] = true;
                }
            }
        }
    }

    /// Whether the static world is solid at a point (off the map counts as solid).
    pub fn solid_at(&self, x: f64, y: f64) -> bool {
        let (fx, fy) = ((x - self.ox) / self.res, (y - self.oy) / self.res);
        if !(fx >= 0.0 && fy >= 0.0) || fx as usize >= self.w || fy as usize >= self.h {
            return true;
        }
        self.solid[fy as usize * self.w + fx as usize]
    }

    /// Positions and radii of the people at time `t`.
    pub fn people_at(&self, t: f64) -> Vec<(Point2, f64)> {
        self.people.iter().map(|p| (person_at(p, t), p.radius)).collect()
    }

    /// Range of a ray from `o` along `angle` to the first solid cell or person, up to `max`.
    pub fn cast(&self, o: Point2, angle: f64, max: f64, people: &[(Point2, f64)]) -> f64 {
        let (dx, dy) = (angle.cos(), angle.sin());
        // Grid traversal (Amanatides–Woo).
        let (mut cx, mut cy) =
            (((o.x - self.ox) / self.res).floor() as i64, ((o.y - self.oy) / self.res).floor() as i64);
        let step_x = if dx > 0.0 { 1 } else { -1 };
        let step_y = if dy > 0.0 { 1 } else { -1 };
        let next_boundary =
            |c: i64, step: i64, origin: f64, p: f64| origin + (c + if step > 0 { 1 } else { 0 }) as f64 * self.res - p;
        let mut t_max_x = if dx != 0.0 { next_boundary(cx, step_x, self.ox, o.x) / dx } else { f64::INFINITY };
        let mut t_max_y = if dy != 0.0 { next_boundary(cy, step_y, self.oy, o.y) / dy } else { f64::INFINITY };
        let t_dx = if dx != 0.0 { self.res / dx.abs() } else { f64::INFINITY };
        let t_dy = if dy != 0.0 { self.res / dy.abs() } else { f64::INFINITY };
        let mut hit = max;
        let mut t = 0.0;
        while t <= max {
            if cx < 0
                || cy < 0
                || cx as usize >= self.w
                || cy as usize >= self.h
                || self.solid[cy as usize * self.w + cx as usize]
            {
                hit = t;
                break;
            }
            if t_max_x < t_max_y {
                t = t_max_x;
                t_max_x += t_dx;
                cx += step_x;
            } else {
                t = t_max_y;
                t_max_y += t_dy;
                cy += step_y;
            }
        }
        for &(c, r) in people {
            // Ray–circle intersection.
            let (fx, fy) = (o.x - c.x, o.y - c.y);
            let b = fx * dx + fy * dy;
            let cc = fx * fx + fy * fy - r * r;
            let disc = b * b - cc;
            if disc >= 0.0 {
                let s = -b - disc.sqrt();
                if s >= 0.0 && s < hit {
                    hit = s;
                }
            }
        }
        hit.min(max)
    }

    /// Whether a footprint (polygon, robot frame) at `pose` touches the static world, a low
    /// obstacle, a glass pane or a person: points every 2 cm along its outline and a grid over its
    /// inside are tested.
    pub fn collides(&self, outline: &[Point2], pose: Pose2, people: &[(Point2, f64)]) -> bool {
        let (probes, poly) = footprint_probes(outline, pose);
        probes.iter().any(|p| self.touches(*p).is_some())
            || people.iter().any(|&(c, r)| {
                point_in_polygon(&poly, c.x, c.y) || probes.iter().any(|p| (p.x - c.x).hypot(p.y - c.y) < r)
            })
    }

    /// The bumper's contact of a footprint at `pose` moving along `heading` (map frame, any
    /// length): of the touching probe points, the one farthest along `heading` from the centre
    /// (the first to touch); `None` when [`collides`](Self::collides) is false.
    pub fn contact(
        &self,
        outline: &[Point2],
        pose: Pose2,
        people: &[(Point2, f64)],
        heading: (f64, f64),
    ) -> Option<Contact> {
        let (probes, poly) = footprint_probes(outline, pose);
        let mut hits: Vec<(Point2, ContactWith)> =
            probes.iter().filter_map(|p| self.touches(*p).map(|w| (*p, w))).collect();
        for &(c, r) in people {
            if point_in_polygon(&poly, c.x, c.y) {
                hits.push((c, ContactWith::Person));
            }
            hits.extend(probes.iter().filter(|p| (p.x - c.x).hypot(p.y - c.y) < r).map(|p| (*p, ContactWith::Person)));
        }
        let along = |p: &Point2| (p.x - pose.x) * heading.0 + (p.y - pose.y) * heading.1;
        hits.into_iter()
            .reduce(|a, b| if along(&b.0) > along(&a.0) + 1e-12 { b } else { a })
            .map(|(p, what)| Contact { point: [p.x, p.y], what })
    }

    /// [`cast`](Self::cast) for the laser: a ray that meets a glass pane passes it with the pane's
    /// `laser_pass` probability (one draw of `rng` per pane met) and returns at it otherwise.
    pub fn cast_laser(&self, o: Point2, angle: f64, max: f64, people: &[(Point2, f64)], rng: &mut impl Rng) -> f64 {
        let hit = self.cast(o, angle, max, people);
        if self.hazards.is_empty() {
            return hit;
        }
        let (dx, dy) = (angle.cos(), angle.sin());
        let mut panes: Vec<(f64, f64)> = self
            .hazards
            .iter()
            .filter_map(|h| match h {
                HazardSpec::Glass { from, to, laser_pass, .. } => {
                    ray_segment(o, dx, dy, *from, *to).filter(|&s| s < hit).map(|s| (s, *laser_pass))
                }
                _ => None,
            })
            .collect();
        panes.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (s, pass) in panes {
            if rng.gen::<f64>() >= pass {
                return s;
            }
        }
        hit
    }
}

/// Distance along the ray `o + s·(dx, dy)` to the segment a–b, if they cross.
fn ray_segment(o: Point2, dx: f64, dy: f64, a: [f64; 2], b: [f64; 2]) -> Option<f64> {
    let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
    let den = dx * ey - dy * ex;
    if den.abs() < 1e-12 {
        return None;
    }
    let (wx, wy) = (a[0] - o.x, a[1] - o.y);
    let s = (wx * ey - wy * ex) / den;
    let u = (wx * dy - wy * dx) / den;
    (s > 0.0 && (0.0..=1.0).contains(&u)).then_some(s)
}

/// The probe points of a footprint at `pose` (its centre, every 2 cm along its outline, and the
/// outline shrunk to 1/3 and 2/3) and the outline as a polygon.
fn footprint_probes(outline: &[Point2], pose: Pose2) -> (Vec<Point2>, Vec<[f64; 2]>) {
    let pts: Vec<Point2> = outline.iter().map(|p| pose.transform_point(*p)).collect();
    let mut probes = vec![Point2::new(pose.x, pose.y)];
    for i in 0..pts.len() {
        let (a, b) = (pts[i], pts[(i + 1) % pts.len()]);
        let n = ((a.x - b.x).hypot(a.y - b.y) / 0.02).ceil().max(1.0) as usize;
        for k in 0..n {
            let f = k as f64 / n as f64;
            probes.push(Point2::new(a.x + (b.x - a.x) * f, a.y + (b.y - a.y) * f));
        }
    }
    // Inside: the outline shrunk toward the centre.
    for shrink in [0.33, 0.66] {
        for p in &pts {
            probes.push(Point2::new(pose.x + (p.x - pose.x) * shrink, pose.y + (p.y - pose.y) * shrink));
        }
    }
    let poly: Vec<[f64; 2]> = pts.iter().map(|p| [p.x, p.y]).collect();
    (probes, poly)
}
