//! The simulated RGB-D camera (a Kinect v2 by default): a colour image and a depth image, each
//! rendered on the CPU from its own camera pose by casting one ray per pixel against the world —
//! walls (the map's occupied cells extruded to `wall_height`, marched on the grid with a distance
//! field to skip free space), obstacles (1 m boxes), floor and ceiling, tables (prisms over their
//! outlines), people (cylinders) and objects (photo cut-outs as billboards facing the colour
//! camera, alpha-tested). Depth is the optical-frame `z` of the first hit with Kinect-like noise
//! (σ(z) = 0.0012 + 0.0019·(z − 0.4)² m), no reading outside `[min_depth, max_depth]`, holes or
//! the background through transparent objects, and sparse dropouts at depth edges. The hazards
//! (low obstacles, glass, drops, slow zones) and the floors' materials are drawn too
//! (`camera_hazards.rs`), and the colour image's per-pixel truth can come with it ([`LabelImage`]).

use super::camera_hazards::{glass_colour, low_colour, HazardGeometry, LabelImage};
use super::hazards::HazardSpec;
use super::world::{CameraSpec, World};
use crate::geometry::point_in_polygon;
use crate::geometry::{Point2, Pose2};
use crate::perception::projection::{map_from_base, CameraIntrinsics, CameraMount, DepthImage};
use crate::perception::RgbdCapture;
use image::{Rgb, RgbImage, RgbaImage};
use nalgebra::{Isometry3, Point3, Vector3};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// The colour and depth camera mounts and intrinsics of a camera spec.
pub fn camera_geometry(c: &CameraSpec) -> (CameraMount, CameraMount, CameraIntrinsics, CameraIntrinsics) {
    let m = c.mount;
    let color = CameraMount { x: m.x, y: m.y, z: m.z, yaw: m.yaw, pitch: m.pitch, roll: m.roll };
    // The offset is in the colour camera's body axes (x forward, y left, z up).
    let rot = nalgebra::Rotation3::from_euler_angles(m.roll, m.pitch, m.yaw);
    let o = rot * Vector3::new(c.depth_offset[0], c.depth_offset[1], c.depth_offset[2]);
    let depth = CameraMount { x: m.x + o.x, y: m.y + o.y, z: m.z + o.z, ..color };
    let ci = CameraIntrinsics::from_fov(c.colour_width, c.colour_height, c.hfov_deg, c.vfov_deg);
    let di = CameraIntrinsics::from_fov(c.depth_width, c.depth_height, c.depth_hfov_deg, c.depth_vfov_deg);
    (color, depth, ci, di)
}

/// An object's photo, ready to texture a billboard.
#[derive(Debug, Clone)]
pub struct Texture {
    /// The cut-out (alpha = the object).
    pub image: RgbaImage,
}

/// The static part of the scene: the wall grid with its distance field.
#[derive(Debug, Clone)]
pub struct SceneGrid {
    /// Cell height, metres (0 = free).
    height: Vec<f32>,
    /// Distance to the nearest non-free cell, in cells (chamfer, slightly over-estimated).
    dist: Vec<f32>,
    w: usize,
    h: usize,
    res: f64,
    ox: f64,
    oy: f64,
}

impl SceneGrid {
    /// The walls of a world: occupied map cells (outside every table) at `wall_height`, the
    /// world's extra obstacles at 1 m.
    pub fn new(world: &World, map: &crate::map::OccupancyGrid) -> Self {
        let (w, h) = (map.info.width as usize, map.info.height as usize);
        let res = map.info.resolution as f64;
        let (ox, oy) = (map.info.origin.x, map.info.origin.y);
        let wall = world.camera.wall_height as f32;
        let centre = |i: usize| Point2::new(ox + ((i % w) as f64 + 0.5) * res, oy + ((i / w) as f64 + 0.5) * res);
        let mut height: Vec<f32> = map
            .data
            .iter()
            .enumerate()
            .map(|(i, &v)| {
                if v >= 65
                    && !world.tables.iter().any(|t| {
                        let c = centre(i);
                        point_in_polygon(&t.polygon, c.x, c.y)
                    })
                {
                    wall
                } else {
                    0.0
                }
            })
            .collect();
        for o in &world.obstacles {
            for (i, hh) in height.iter_mut().enumerate() {
                if *hh == 0.0 && {
                    let c = centre(i);
                    point_in_polygon(&o.polygon, c.x, c.y)
                } {
                    *hh = 1.0f32.min(wall);
                }
            }
        }
        // Chamfer distance (1, √2), two passes.
        let big = (w + h) as f32;
        let mut dist: Vec<f32> = height.iter().map(|&v| if v > 0.0 { 0.0 } else { big }).collect();
        let d2 = std::f32::consts::SQRT_2;
        for y in 0..h {
            for x in 0..w {
                let i = y * w + x;
                let mut d = dist[i];
                if x > 0 {
                    d = d.min(dist[i - 1] + 1.0);
                }
                if y > 0 {
                    d = d.min(dist[i - w] + 1.0);
                    if x > 0 {
                        d = d.min(dist[i - w - 1] + d2);
                    }
                    if x + 1 < w {
                        d = d.min(dist[i - w + 1] + d2);
                    }
                }
                dist[i] = d;
            }
        }
        for y in (0..h).rev() {
            for x in (0..w).rev() {
                let i = y * w + x;
                let mut d = dist[i];
                if x + 1 < w {
                    d = d.min(dist[i + 1] + 1.0);
                }
                if y + 1 < h {
                    d = d.min(dist[i + w] + 1.0);
                    if x + 1 < w {
                        d = d.min(dist[i + w + 1] + d2);
                    }
                    if x > 0 {
                        d = d.min(dist[i + w - 1] + d2);
                    }
                }
                dist[i] = d;
            }
        }
        Self { height, dist, w, h, res, ox, oy }
    }

    /// First wall hit of the ray `o + t·d` with `t < t_max`: `(t, face normal x or y, cell height)`.
    fn march(&self, o: &Vector3<f64>, d: &Vector3<f64>, t_max: f64) -> Option<(f64, u8, f32)> {
        let hxy = d.x.hypot(d.y);
        if hxy < 1e-12 {
            return None;
        }
        let (fx, fy) = ((o.x - self.ox) / self.res, (o.y - self.oy) / self.res);
        let (dx, dy) = (d.x / self.res, d.y / self.res); // cells per unit t
        let speed = hxy / self.res; // cells per unit t
        let mut t = 0.0;
        // Skip free space with the distance field, then walk the grid (Amanatides–Woo).
        loop {
            if t >= t_max {
                return None;
            }
            let (px, py) = (fx + dx * t, fy + dy * t);
            if px < 0.0 || py < 0.0 || px >= self.w as f64 || py >= self.h as f64 {
                return None;
            }
            let i = py as usize * self.w + px as usize;
            let free = 0.92 * self.dist[i] as f64 - 1.5;
            if free < 1.0 {
                break;
            }
            t += free / speed;
        }
        let (mut cx, mut cy) = ((fx + dx * t).floor() as i64, (fy + dy * t).floor() as i64);
        let step_x: i64 = if dx > 0.0 { 1 } else { -1 };
        let step_y: i64 = if dy > 0.0 { 1 } else { -1 };
        let bx = |c: i64| (c + i64::from(step_x > 0)) as f64;
        let by = |c: i64| (c + i64::from(step_y > 0)) as f64;
        let mut tx = if dx != 0.0 { (bx(cx) - fx) / dx } else { f64::INFINITY };
        let mut ty = if dy != 0.0 { (by(cy) - fy) / dy } else { f64::INFINITY };
        let (tdx, tdy) = (
            if dx != 0.0 { 1.0 / dx.abs() } else { f64::INFINITY },
            if dy != 0.0 { 1.0 / dy.abs() } else { f64::INFINITY },
        );
        let mut face = 0u8;
        let mut t_enter = t;
        let mut steps = 0;
        loop {
            if t_enter >= t_max || cx < 0 || cy < 0 || cx as usize >= self.w || cy as usize >= self.h {
                return None;
            }
            let i = cy as usize * self.w + cx as usize;
            let hh = self.height[i];
            if hh > 0.0 {
                let z = o.z + d.z * t_enter;
                if z >= 0.0 && z <= hh as f64 {
                    return Some((t_enter, face, hh));
                }
                // Through the top of a low cell.
                if d.z < 0.0 && z > hh as f64 {
                    let t_top = (hh as f64 - o.z) / d.z;
                    let t_exit = tx.min(ty);
                    if t_top >= t_enter && t_top <= t_exit && t_top < t_max {
                        return Some((t_top, 2, hh));
                    }
                }
            } else if steps > 8 && self.dist[i] > 4.0 {
                // Back in open space: skip again.
                t = t_enter;
                loop {
                    if t >= t_max {
                        return None;
                    }
                    let (px, py) = (fx + dx * t, fy + dy * t);
                    if px < 0.0 || py < 0.0 || px >= self.w as f64 || py >= self.h as f64 {
                        return None;
                    }
                    let j = py as usize * self.w + px as usize;
                    let free = 0.92 * self.dist[j] as f64 - 1.5;
                    if free < 1.0 {
                        break;
                    }
                    t += free / speed;
                }
                cx = (fx + dx * t).floor() as i64;
                cy = (fy + dy * t).floor() as i64;
                tx = if dx != 0.0 { (bx(cx) - fx) / dx } else { f64::INFINITY };
                ty = if dy != 0.0 { (by(cy) - fy) / dy } else { f64::INFINITY };
                t_enter = t;
                steps = 0;
                continue;
            }
            steps += 1;
            if tx < ty {
                t_enter = tx;
                tx += tdx;
                cx += step_x;
                face = 0;
            } else {
                t_enter = ty;
                ty += tdy;
                cy += step_y;
                face = 1;
            }
        }
    }
}

/// What a ray hit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Surface {
    Floor,
    Ceiling,
    Wall {
        face: u8,
        low: bool,
    },
    Table {
        index: usize,
        top: bool,
    },
    Person,
    Object {
        index: usize,
        s: f64,
        v: f64,
    },
    /// A low obstacle (index in `world.hazards`).
    Low {
        index: usize,
        top: bool,
    },
    /// A glass pane, or its opaque frame.
    Glass {
        index: usize,
        frame: bool,
    },
    /// The lower floor of a drop.
    DropFloor {
        index: usize,
    },
    /// A drop's wall, below the floor.
    DropWall {
        index: usize,
    },
}

/// A billboard: a vertical rectangle facing the colour camera.
#[derive(Debug, Clone, Copy)]
struct Billboard {
    centre: Vector3<f64>, // base centre
    axis: Vector3<f64>,   // horizontal unit vector along the width
    normal: Vector3<f64>, // horizontal unit normal towards the camera
    half_w: f64,
    z0: f64,
    height: f64,
    transparent: bool,
}

/// A primitive of the scene.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Prim {
    Table(usize),
    Person(usize),
    Board(usize),
    /// A low obstacle or a glass pane (index in `world.hazards`).
    Hazard(usize),
}

const TILE: usize = 16;

/// Primitive lists per image tile.
struct Tiles {
    w: usize,
    lists: Vec<Vec<Prim>>,
}

impl Tiles {
    fn at(&self, u: usize, v: usize) -> &[Prim] {
        &self.lists[(v / TILE) * self.w + u / TILE]
    }
}

/// Everything a ray can hit at one instant.
struct Scene<'a> {
    grid: &'a SceneGrid,
    world: &'a World,
    people: Vec<(Point2, f64)>,
    boards: Vec<Billboard>,
    textures: &'a [Texture],
    geo: HazardGeometry,
}

const PERSON_HEIGHT: f64 = 1.7;

impl Scene<'_> {
    /// The nearest hit along `o + t·d` (t = optical depth for a z = 1 optical ray); `see_through`
    /// skips transparent objects.
    fn trace(
        &self,
        o: &Vector3<f64>,
        d: &Vector3<f64>,
        see_through: bool,
        cands: &[Prim],
        t_limit: f64,
    ) -> Option<(f64, Surface)> {
        let wall_h = self.world.camera.wall_height;
        let mut best: Option<(f64, Surface)> = None;
        let consider = |t: f64, s: Surface, best: &mut Option<(f64, Surface)>| {
            if t > 1e-6 && best.map_or(true, |b| t < b.0) {
                *best = Some((t, s));
            }
        };
        if d.z < 0.0 {
            let (t, s) = self.geo.floor_hit(self.world, o, d);
            consider(t, s, &mut best);
        } else if d.z > 0.0 {
            consider((wall_h - o.z) / d.z, Surface::Ceiling, &mut best);
        }
        for p in cands {
            match *p {
                Prim::Table(index) => {
                    let t = &self.world.tables[index];
                    if let Some((tt, top)) = prism_hit(o, d, &t.polygon, t.height) {
                        consider(tt, Surface::Table { index, top }, &mut best);
                    }
                }
                Prim::Person(i) => self.person_hit(o, d, i, &mut best),
                Prim::Board(i) => self.board_hit(o, d, i, see_through, &mut best),
                Prim::Hazard(index) => match &self.world.hazards[index] {
                    HazardSpec::LowObstacle { height, .. } => {
                        if let Some((tt, top)) = prism_hit(o, d, &self.geo.outlines[index], *height) {
                            consider(tt, Surface::Low { index, top }, &mut best);
                        }
                    }
                    HazardSpec::Glass { height, .. } => {
                        if let Some((tt, _)) = prism_hit(o, d, &self.geo.outlines[index], *height) {
                            let frame = self.geo.glass_frame(self.world, index, &(o + d * tt));
                            if frame || !see_through {
                                consider(tt, Surface::Glass { index, frame }, &mut best);
                            }
                        }
                    }
                    _ => {}
                },
            }
        }
        let t_max = best.map(|b| b.0).unwrap_or(t_limit).min(t_limit);
        if let Some((t, face, hh)) = self.grid.march(o, d, t_max) {
            consider(t, Surface::Wall { face, low: (hh as f64) < wall_h - 1e-6 }, &mut best);
        }
        best.filter(|b| b.0 <= t_limit)
    }

    fn person_hit(&self, o: &Vector3<f64>, d: &Vector3<f64>, i: usize, best: &mut Option<(f64, Surface)>) {
        {
            let (c, r) = self.people[i];
            let (fx, fy) = (o.x - c.x, o.y - c.y);
            let a = d.x * d.x + d.y * d.y;
            if a < 1e-12 {
                return;
            }
            let b = fx * d.x + fy * d.y;
            let cc = fx * fx + fy * fy - r * r;
            let disc = b * b - a * cc;
            if disc >= 0.0 {
                let tt = (-b - disc.sqrt()) / a;
                let z = o.z + d.z * tt;
                if tt > 0.0 && (0.0..=PERSON_HEIGHT).contains(&z) && best.map_or(true, |b| tt < b.0) {
                    *best = Some((tt, Surface::Person));
                }
            }
        }
    }

    fn board_hit(
        &self,
        o: &Vector3<f64>,
        d: &Vector3<f64>,
        index: usize,
        see_through: bool,
        best: &mut Option<(f64, Surface)>,
    ) {
        {
            let bb = &self.boards[index];
            if see_through && bb.transparent {
                return;
            }
            let denom = bb.normal.dot(d);
            if denom.abs() < 1e-12 {
                return;
            }
            let tt = bb.normal.dot(&(bb.centre - o)) / denom;
            if tt <= 0.0 || best.is_some_and(|b| tt >= b.0) {
                return;
            }
            let p = o + d * tt;
            let s = bb.axis.dot(&(p - bb.centre)) / (2.0 * bb.half_w) + 0.5;
            let v = 1.0 - (p.z - bb.z0) / bb.height;
            if !(0.0..1.0).contains(&s) || !(0.0..1.0).contains(&v) {
                return;
            }
            let tex = &self.textures[index].image;
            let (tw, th) = tex.dimensions();
            let px = tex.get_pixel(((s * tw as f64) as u32).min(tw - 1), ((v * th as f64) as u32).min(th - 1));
            if px.0[3] >= 128 {
                *best = Some((tt, Surface::Object { index, s, v }));
            }
        }
    }

    /// Per 16×16 tile of an image, the primitives whose projected bounds touch it.
    fn bin(&self, from_map: &Isometry3<f64>, k: &CameraIntrinsics) -> Tiles {
        let (tw, th) = (k.width.div_ceil(TILE), k.height.div_ceil(TILE));
        let mut lists = vec![Vec::new(); tw * th];
        let mut add = |p: Prim, corners: &[Vector3<f64>]| {
            let mut b = [f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY];
            let mut behind = 0;
            for c in corners {
                let q = from_map * Point3::from(*c);
                if q.z <= 0.05 {
                    behind += 1;
                    continue;
                }
                let (u, v) = (k.fx * q.x / q.z + k.cx, k.fy * q.y / q.z + k.cy);
                b = [b[0].min(u), b[1].min(v), b[2].max(u), b[3].max(v)];
            }
            if behind == corners.len() {
                return;
            }
            if behind > 0 {
                b = [f64::NEG_INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::INFINITY];
            }
            let tx = |u: f64| ((u + 1.0) / TILE as f64).floor().clamp(0.0, (tw - 1) as f64) as usize;
            let ty = |v: f64| ((v + 1.0) / TILE as f64).floor().clamp(0.0, (th - 1) as f64) as usize;
            if b[2] < -1.0 || b[3] < -1.0 || b[0] > k.width as f64 || b[1] > k.height as f64 {
                return;
            }
            for y in ty(b[1] - 1.0)..=ty(b[3] + 1.0) {
                for x in tx(b[0] - 1.0)..=tx(b[2] + 1.0) {
                    lists[y * tw + x].push(p);
                }
            }
        };
        let boxed = |x0: f64, x1: f64, y0: f64, y1: f64, z0: f64, z1: f64| {
            let mut v = Vec::with_capacity(8);
            for x in [x0, x1] {
                for y in [y0, y1] {
                    for z in [z0, z1] {
                        v.push(Vector3::new(x, y, z));
                    }
                }
            }
            v
        };
        for (i, t) in self.world.tables.iter().enumerate() {
            let xs = t.polygon.iter().map(|p| p[0]);
            let ys = t.polygon.iter().map(|p| p[1]);
            let (x0, x1) = (xs.clone().fold(f64::MAX, f64::min), xs.fold(f64::MIN, f64::max));
            let (y0, y1) = (ys.clone().fold(f64::MAX, f64::min), ys.fold(f64::MIN, f64::max));
            add(Prim::Table(i), &boxed(x0, x1, y0, y1, 0.0, t.height));
        }
        for (i, &(c, r)) in self.people.iter().enumerate() {
            add(Prim::Person(i), &boxed(c.x - r, c.x + r, c.y - r, c.y + r, 0.0, PERSON_HEIGHT));
        }
        for (i, (h, o)) in self.world.hazards.iter().zip(&self.geo.outlines).enumerate() {
            let top = match h {
                HazardSpec::LowObstacle { height, .. } | HazardSpec::Glass { height, .. } => *height,
                _ => continue,
            };
            let xs = o.iter().map(|p| p[0]);
            let ys = o.iter().map(|p| p[1]);
            let (x0, x1) = (xs.clone().fold(f64::MAX, f64::min), xs.fold(f64::MIN, f64::max));
            let (y0, y1) = (ys.clone().fold(f64::MAX, f64::min), ys.fold(f64::MIN, f64::max));
            add(Prim::Hazard(i), &boxed(x0, x1, y0, y1, 0.0, top));
        }
        for (i, b) in self.boards.iter().enumerate() {
            let (e, n) = (b.axis * b.half_w, b.normal * 0.01);
            let c = b.centre;
            let mut v = Vec::new();
            for s in [-1.0, 1.0] {
                for z in [0.0, b.height] {
                    for m in [-1.0, 1.0] {
                        v.push(c + e * s + n * m + Vector3::z() * z);
                    }
                }
            }
            add(Prim::Board(i), &v);
        }
        Tiles { w: tw, lists }
    }

    fn shade(&self, o: &Vector3<f64>, d: &Vector3<f64>, t: f64, s: Surface, cands: &[Prim]) -> [u8; 3] {
        let p = o + d * t;
        let range = t * d.norm();
        let fog = (1.0 - 0.035 * range).clamp(0.55, 1.0);
        let c: [f64; 3] = match s {
            Surface::Floor => self.geo.floor_colour(self.world, p.x, p.y),
            Surface::DropFloor { .. } => self.geo.floor_colour(self.world, p.x, p.y).map(|v| v * 0.45),
            Surface::DropWall { .. } => [85.0, 80.0, 75.0],
            Surface::Low { index, top } => match &self.world.hazards[index] {
                HazardSpec::LowObstacle { look, .. } => low_colour(look, &p, top),
                _ => [128.0; 3],
            },
            Surface::Glass { frame, .. } => {
                // What is behind, seen through the tint (no fog twice: it is already in `behind`).
                let behind = match (frame, self.trace(o, d, true, cands, 60.0)) {
                    (false, Some((tb, sb))) => self.shade(o, d, tb, sb, cands),
                    _ => [0, 0, 0],
                };
                let c = glass_colour(frame, behind, &p);
                let f = if frame { fog } else { 1.0 };
                return c.map(|v| (v * f).round().clamp(0.0, 255.0) as u8);
            }
            Surface::Ceiling => [232.0, 232.0, 228.0],
            Surface::Wall { face, low } => {
                let base = if low { [120.0, 125.0, 140.0] } else { [214.0, 206.0, 186.0] };
                let shade = match face {
                    0 => 0.92,
                    1 => 1.0,
                    _ => 1.05,
                };
                // A skirting board and faint vertical texture.
                let along = if face == 0 { p.y } else { p.x };
                let grain = 1.0 + 0.03 * ((along * 7.0).sin() * (along * 2.3).cos());
                if !low && p.z < 0.1 {
                    [90.0, 80.0, 70.0]
                } else {
                    base.map(|v| v * shade * grain)
                }
            }
            Surface::Table { index, top } => {
                let c = self.world.tables[index].colour.map(f64::from);
                if top {
                    let grain = 1.0 + 0.04 * ((p.x * 13.0).sin() + (p.y * 3.0).cos()) * 0.5;
                    c.map(|v| v * grain)
                } else {
                    c.map(|v| v * 0.7)
                }
            }
            Surface::Person => {
                if p.z > 1.5 {
                    [205.0, 160.0, 130.0]
                } else if p.z > 0.85 {
                    [60.0, 90.0, 160.0]
                } else {
                    [45.0, 45.0, 55.0]
                }
            }
            Surface::Object { index, s, v } => {
                // Bilinear texture lookup; objects keep their photo's colours (no fog).
                let tex = &self.textures[index].image;
                let (tw, th) = tex.dimensions();
                let (x, y) = ((s * tw as f64 - 0.5).max(0.0), (v * th as f64 - 0.5).max(0.0));
                let (x0, y0) = ((x as u32).min(tw - 1), (y as u32).min(th - 1));
                let (x1, y1) = ((x0 + 1).min(tw - 1), (y0 + 1).min(th - 1));
                let (ax, ay) = (x - x0 as f64, y - y0 as f64);
                let mut out = [0.0; 3];
                for (xx, yy, wgt) in [
                    (x0, y0, (1.0 - ax) * (1.0 - ay)),
                    (x1, y0, ax * (1.0 - ay)),
                    (x0, y1, (1.0 - ax) * ay),
                    (x1, y1, ax * ay),
                ] {
                    let px = tex.get_pixel(xx, yy);
                    // Transparent texels borrow the nearest opaque colour (the centre texel's).
                    let q = if px.0[3] >= 128 { px } else { tex.get_pixel(x0, y0) };
                    for (o, c) in out.iter_mut().zip(q.0) {
                        *o += wgt * c as f64;
                    }
                }
                return out.map(|v| v.round().clamp(0.0, 255.0) as u8);
            }
        };
        c.map(|v| (v * fog).round().clamp(0.0, 255.0) as u8)
    }
}

/// Ray vs. a vertical prism over `poly` from z = 0 to `height`: `(t, hit the top)`.
fn prism_hit(o: &Vector3<f64>, d: &Vector3<f64>, poly: &[[f64; 2]], height: f64) -> Option<(f64, bool)> {
    let mut best: Option<(f64, bool)> = None;
    if d.z < 0.0 && o.z > height {
        let t = (height - o.z) / d.z;
        let p = Point2::new(o.x + d.x * t, o.y + d.y * t);
        if point_in_polygon(poly, p.x, p.y) {
            best = Some((t, true));
        }
    }
    edge_crossings(o, d, poly, |t| {
        if t > 0.0 && best.map_or(true, |b| t < b.0) {
            let z = o.z + d.z * t;
            if (0.0..=height).contains(&z) {
                best = Some((t, false));
            }
        }
    });
    best
}

/// Calls `f` with the ray parameter `t` (any sign) of every crossing of the ray's plan-view line
/// with an edge of `poly` (the vertical walls of a prism over it).
pub(super) fn edge_crossings(o: &Vector3<f64>, d: &Vector3<f64>, poly: &[[f64; 2]], mut f: impl FnMut(f64)) {
    let n = poly.len();
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
        let den = d.x * ey - d.y * ex;
        if den.abs() < 1e-12 {
            continue;
        }
        let (wx, wy) = (a[0] - o.x, a[1] - o.y);
        let u = (wx * d.y - wy * d.x) / den;
        if (0.0..=1.0).contains(&u) {
            f((wx * ey - wy * ex) / den);
        }
    }
}

/// Standard normal sample (Box–Muller).
fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    crate::sampling::gaussian(rng)
}

/// Renders an RGB-D frame of `world` for a robot at `pose` at time `t`, and when `labels` the
/// colour image's per-pixel truth.
#[allow(clippy::too_many_arguments)]
pub fn render(
    world: &World,
    grid: &SceneGrid,
    textures: &[Texture],
    people: Vec<(Point2, f64)>,
    pose: Pose2,
    time: f64,
    rng: &mut ChaCha8Rng,
    labels: bool,
) -> (RgbdCapture, Option<LabelImage>) {
    let cam = &world.camera;
    let (color_mount, depth_mount, ci, di) = camera_geometry(cam);
    let base = map_from_base((pose.x, pose.y, pose.yaw));
    let map_from_color = base * color_mount.base_from_optical();
    let map_from_depth = base * depth_mount.base_from_optical();
    let eye = map_from_color.translation.vector;
    // Billboards face the colour camera (one physical board for both images).
    let boards: Vec<Billboard> = world
        .objects
        .iter()
        .zip(textures)
        .map(|(o, tex)| {
            let centre = Vector3::new(o.position[0], o.position[1], o.z);
            let to_cam = Vector3::new(eye.x - centre.x, eye.y - centre.y, 0.0);
            let normal = if to_cam.norm() > 1e-9 { to_cam.normalize() } else { Vector3::x() };
            let axis = Vector3::new(-normal.y, normal.x, 0.0); // to the camera's right
            let (tw, th) = tex.image.dimensions();
            let half_w = 0.5 * o.height * tw as f64 / th.max(1) as f64;
            Billboard { centre, axis, normal, half_w, z0: o.z, height: o.height, transparent: o.transparent }
        })
        .collect();
    let scene = Scene { grid, world, people, boards, textures, geo: HazardGeometry::new(world) };
    // Colour and depth traced in parallel (two threads); the depth noise is drawn afterwards.
    let r_c = map_from_color.rotation;
    let tiles_c = scene.bin(&map_from_color.inverse(), &ci);
    let r_d = map_from_depth.rotation;
    let o = map_from_depth.translation.vector;
    let tiles_d = scene.bin(&map_from_depth.inverse(), &di);
    let scene = &scene;
    // Nothing beyond the range (plus a margin far above the noise there) can give a reading.
    let depth_limit = 1.1 * cam.max_depth;
    let (color, label_image, traced) = std::thread::scope(|sc| {
        let depth_job = sc.spawn(|| {
            // Per pixel: first hit's t (NaN: none), and for a transparent object or glass what is
            // behind it and the probability of a hole (0: opaque).
            let mut out = vec![(f32::NAN, f32::NAN, 0.0f64); di.width * di.height];
            for v in 0..di.height {
                for u in 0..di.width {
                    let d = r_d * di.back_project(u as f64, v as f64, 1.0).coords;
                    let cands = tiles_d.at(u, v);
                    out[v * di.width + u] = match scene.trace(&o, &d, false, cands, depth_limit) {
                        Some((t, Surface::Object { index, .. })) if scene.boards[index].transparent => {
                            let behind =
                                scene.trace(&o, &d, true, cands, depth_limit).map(|h| h.0 as f32).unwrap_or(f32::NAN);
                            (t as f32, behind, 0.7)
                        }
                        Some((t, Surface::Glass { index, frame: false })) => {
                            let hole = match &scene.world.hazards[index] {
                                HazardSpec::Glass { depth_hole, .. } => *depth_hole,
                                _ => 0.0,
                            };
                            let behind =
                                scene.trace(&o, &d, true, cands, depth_limit).map(|h| h.0 as f32).unwrap_or(f32::NAN);
                            (t as f32, behind, hole)
                        }
                        Some((t, _)) => (t as f32, f32::NAN, 0.0),
                        None => (f32::NAN, f32::NAN, 0.0),
                    };
                }
            }
            out
        });
        let mut color = RgbImage::new(ci.width as u32, ci.height as u32);
        let mut label_image = labels.then(|| LabelImage::empty(ci.width, ci.height));
        for v in 0..ci.height {
            for u in 0..ci.width {
                let d = r_c * ci.back_project(u as f64, v as f64, 1.0).coords;
                let cands = tiles_c.at(u, v);
                let hit = scene.trace(&eye, &d, false, cands, 60.0);
                let c = match hit {
                    Some((t, s)) => scene.shade(&eye, &d, t, s, cands),
                    None => [0, 0, 0],
                };
                if let (Some(l), Some((t, s))) = (&mut label_image, hit) {
                    l.data[v * ci.width + u] = scene.geo.classify(world, s, &(eye + d * t)) as u8;
                }
                color.put_pixel(u as u32, v as u32, Rgb(c));
            }
        }
        (color, label_image, depth_job.join().unwrap_or_default())
    });
    // Transparent objects and glass: mostly no return, else what is behind them.
    let z: Vec<f32> = traced
        .iter()
        .map(|&(t, behind, hole)| {
            if hole <= 0.0 {
                t
            } else if rng.gen::<f64>() < hole {
                f32::NAN
            } else {
                behind
            }
        })
        .collect();
    // Dropouts at depth edges (flying pixels are removed by the sensor), then noise and range.
    let (w, h) = (di.width, di.height);
    let mut out = z.clone();
    for v in 1..h.saturating_sub(1) {
        for u in 1..w.saturating_sub(1) {
            let i = v * w + u;
            let c = z[i];
            if !c.is_finite() {
                continue;
            }
            let edge =
                [z[i - 1], z[i + 1], z[i - w], z[i + w]].iter().any(|&n| !n.is_finite() || (n - c).abs() > 0.05 * c);
            if edge && rng.gen::<f64>() < 0.35 {
                out[i] = f32::NAN;
            }
        }
    }
    for d in out.iter_mut() {
        if d.is_finite() {
            let zz = *d as f64;
            let sigma = 0.0012 + 0.0019 * (zz - 0.4).powi(2);
            let noisy = zz + sigma * gauss(rng);
            *d = if noisy >= cam.min_depth && noisy <= cam.max_depth { noisy as f32 } else { f32::NAN };
        }
    }
    let depth = DepthImage { width: w, height: h, data: out };
    let depth_to_color = map_from_color.inverse() * map_from_depth;
    let capture = RgbdCapture {
        color,
        color_intrinsics: ci,
        depth,
        depth_intrinsics: di,
        depth_to_color,
        depth_mount,
        color_mount,
        robot_pose: pose,
        stamp: time,
    };
    (capture, label_image)
}

/// The true box of an object in the colour image of a frame: its billboard's rectangle projected
/// (`[x0, y0, x1, y1]`, pixels; `None` if behind the camera).
pub fn object_box(world: &World, index: usize, tex: &Texture, frame: &RgbdCapture) -> Option<[f64; 4]> {
    let o = world.objects.get(index)?;
    let base = map_from_base((frame.robot_pose.x, frame.robot_pose.y, frame.robot_pose.yaw));
    let map_from_color = base * frame.color_mount.base_from_optical();
    let eye = map_from_color.translation.vector;
    let centre = Vector3::new(o.position[0], o.position[1], o.z);
    let to_cam = Vector3::new(eye.x - centre.x, eye.y - centre.y, 0.0);
    let normal = if to_cam.norm() > 1e-9 { to_cam.normalize() } else { Vector3::x() };
    let axis = Vector3::new(-normal.y, normal.x, 0.0);
    let (tw, th) = tex.image.dimensions();
    let half_w = 0.5 * o.height * tw as f64 / th.max(1) as f64;
    let inv = map_from_color.inverse();
    let mut b = [f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY];
    for (sa, sz) in [(-1.0, 0.0), (1.0, 0.0), (-1.0, 1.0), (1.0, 1.0)] {
        let p = centre + axis * (sa * half_w) + Vector3::z() * (sz * o.height);
        let (x, y) = frame.color_intrinsics.project(&(inv * Point3::from(p)))?;
        b = [b[0].min(x), b[1].min(y), b[2].max(x), b[3].max(y)];
    }
    Some(b)
}
