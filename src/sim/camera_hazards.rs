//! The camera's view of the hazards and floors: ray tests for drops (the lower floor at
//! z = −depth and the pit's walls), glass panes (a thin prism: an opaque frame — mullions at the
//! ends and a bottom rail — around a pane the depth camera mostly sees through), low obstacles
//! (prisms, in `camera.rs`), the colours of floors (procedural per material, or a shipped
//! photograph from `data/textures/` tinted and tiled), slow zones (rug, cable, wet), low obstacles,
//! glass (a faint tint over what is behind, with highlights) and drops (a darker lower floor and a
//! light nosing along the edge), and the per-pixel ground truth ([`LabelImage`]).

use super::camera::Surface;
use super::hazards::{FloorMaterial, FloorSpec, HazardSpec, Look, SlowMaterial, TextureName};
use super::world::World;
use crate::geometry::point_in_polygon;
use image::GrayImage;
use nalgebra::Vector3;
use std::sync::OnceLock;

/// The privileged class of a colour pixel (what its ray hit first).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[repr(u8)]
pub enum PixelClass {
    /// Free floor.
    Floor = 0,
    /// An obstacle below the laser plane.
    LowObstacle = 1,
    /// A glass pane or its frame.
    Glass = 2,
    /// A drop: its lower floor or its walls.
    Drop = 3,
    /// A rug.
    Rug = 4,
    /// A cable.
    Cable = 5,
    /// A wet floor.
    Wet = 6,
    /// The map's walls and the world's obstacles.
    Wall = 7,
    /// Tables, people, objects, the ceiling.
    Other = 8,
    /// Nothing within range.
    Nothing = 255,
}

impl PixelClass {
    const ALL: [PixelClass; 10] = [
        PixelClass::Floor,
        PixelClass::LowObstacle,
        PixelClass::Glass,
        PixelClass::Drop,
        PixelClass::Rug,
        PixelClass::Cable,
        PixelClass::Wet,
        PixelClass::Wall,
        PixelClass::Other,
        PixelClass::Nothing,
    ];

    /// The class of a stored byte.
    pub fn from_u8(v: u8) -> Option<Self> {
        Self::ALL.into_iter().find(|c| *c as u8 == v)
    }

    /// A hazard the robot must not drive into (low obstacle, glass, drop).
    pub fn is_lethal_hazard(self) -> bool {
        matches!(self, PixelClass::LowObstacle | PixelClass::Glass | PixelClass::Drop)
    }
}

/// Per colour pixel, its [`PixelClass`] as a byte (row-major, the colour image's size).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LabelImage {
    /// Pixels per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// `PixelClass as u8`, row-major.
    pub data: Vec<u8>,
}

impl LabelImage {
    /// An image of `Nothing`.
    pub fn empty(width: usize, height: usize) -> Self {
        Self { width, height, data: vec![PixelClass::Nothing as u8; width * height] }
    }

    /// The class at pixel (u, v).
    pub fn at(&self, u: usize, v: usize) -> Option<PixelClass> {
        if u >= self.width || v >= self.height {
            return None;
        }
        PixelClass::from_u8(self.data[v * self.width + u])
    }

    /// How many pixels have class `c`.
    pub fn count(&self, c: PixelClass) -> usize {
        self.data.iter().filter(|&&v| v == c as u8).count()
    }
}

static TEXTURES: OnceLock<Vec<GrayImage>> = OnceLock::new();

/// The shipped photographs, decoded once (in `TextureName::ALL` order; a 1×1 grey image stands
/// in for one that does not decode, which the tests rule out).
fn textures() -> &'static [GrayImage] {
    TEXTURES.get_or_init(|| {
        let bytes: [&[u8]; 3] = [
            include_bytes!("../../data/textures/brick.png"),
            include_bytes!("../../data/textures/grass.png"),
            include_bytes!("../../data/textures/gravel.png"),
        ];
        bytes
            .iter()
            .map(|b| {
                image::load_from_memory(b)
                    .map(|i| i.to_luma8())
                    .unwrap_or_else(|_| GrayImage::from_pixel(1, 1, image::Luma([128])))
            })
            .collect()
    })
}

/// Grey value 0–1 of a texture at map point (x, y), the photo covering `scale_m` metres.
fn texel(t: TextureName, x: f64, y: f64, scale_m: f64) -> f64 {
    let i = TextureName::ALL.iter().position(|n| *n == t).unwrap_or(0);
    let Some(img) = textures().get(i) else { return 0.5 };
    let (w, h) = img.dimensions();
    let u = ((x / scale_m).rem_euclid(1.0) * w as f64) as u32;
    let v = ((1.0 - (y / scale_m).rem_euclid(1.0)) * h as f64) as u32;
    img.get_pixel(u.min(w - 1), v.min(h - 1)).0[0] as f64 / 255.0
}

/// A repeatable pseudo-random value in [0, 1) of a cell.
fn hash2(i: i64, j: i64, salt: u64) -> f64 {
    let mut h = (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (j as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F) ^ salt;
    h ^= h >> 31;
    h = h.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    h ^= h >> 29;
    (h >> 11) as f64 / (1u64 << 53) as f64
}

fn cell_noise(x: f64, y: f64, size: f64, salt: u64) -> f64 {
    hash2((x / size).floor() as i64, (y / size).floor() as i64, salt)
}

/// A textured look: the photograph's grey times the tint.
fn textured(look: &Look, t: TextureName, x: f64, y: f64) -> [f64; 3] {
    let g = texel(t, x, y, look.scale_m);
    let tint = look.colour.unwrap_or(t.default_tint()).map(f64::from);
    tint.map(|c| c * (0.35 + 0.8 * g))
}

/// The colour of a material's floor at (x, y) before fog.
fn floor_material_colour(f: &FloorSpec, x: f64, y: f64) -> [f64; 3] {
    if let Some(t) = f.look.texture {
        return textured(&f.look, t, x, y);
    }
    let base = f.look.colour.map(|c| c.map(f64::from));
    match f.material {
        FloorMaterial::Tile => {
            // 0.5 m tiles, two greys, and thin grout lines.
            let (i, j) = ((x / 0.5).floor() as i64, (y / 0.5).floor() as i64);
            let (fx, fy) = ((x / 0.5).rem_euclid(1.0), (y / 0.5).rem_euclid(1.0));
            let c = if fx < 0.03 || fy < 0.03 {
                [110.0, 105.0, 100.0]
            } else if (i + j).rem_euclid(2) == 0 {
                [168.0, 160.0, 148.0]
            } else {
                [150.0, 143.0, 133.0]
            };
            match base {
                Some(b) => [c[0] * b[0] / 168.0, c[1] * b[1] / 160.0, c[2] * b[2] / 148.0],
                None => c,
            }
        }
        FloorMaterial::Wood => {
            // Planks 0.18 m wide along x, 1.2 m long, staggered per row.
            let row = (y / 0.18).floor() as i64;
            let along = x + 0.4 * row as f64;
            let plank = (along / 1.2).floor() as i64;
            let seam = (y / 0.18).rem_euclid(1.0) < 0.04 || (along / 1.2).rem_euclid(1.0) < 0.01;
            let b = base.unwrap_or([150.0, 105.0, 65.0]);
            let k = if seam { 0.6 } else { 0.85 + 0.3 * hash2(plank, row, 7) + 0.05 * (along * 40.0).sin() };
            b.map(|c| c * k)
        }
        FloorMaterial::Carpet => {
            let b = base.unwrap_or([95.0, 100.0, 120.0]);
            let k = 0.88 + 0.2 * cell_noise(x, y, 0.015, 11) + 0.06 * cell_noise(x, y, 0.3, 12);
            b.map(|c| c * k)
        }
        FloorMaterial::Concrete => {
            let b = base.unwrap_or([160.0, 160.0, 155.0]);
            let k = 0.9 + 0.1 * cell_noise(x, y, 0.02, 13) + 0.1 * cell_noise(x, y, 0.7, 14);
            b.map(|c| c * k)
        }
    }
}

/// Distance from (x, y) to a polygon's outline.
fn edge_distance(poly: &[[f64; 2]], x: f64, y: f64) -> f64 {
    (0..poly.len())
        .map(|i| super::ground::segment_distance(poly[i], poly[(i + 1) % poly.len()], x, y))
        .fold(f64::INFINITY, f64::min)
}

/// Hazard outlines and their bounds, computed once per frame.
pub(super) struct HazardGeometry {
    pub(super) outlines: Vec<Vec<[f64; 2]>>,
    bounds: Vec<[f64; 4]>,
}

impl HazardGeometry {
    pub(super) fn new(world: &World) -> Self {
        let outlines: Vec<Vec<[f64; 2]>> = world.hazards.iter().map(|h| h.outline()).collect();
        let bounds = outlines
            .iter()
            .map(|o| {
                o.iter().fold([f64::MAX, f64::MAX, f64::MIN, f64::MIN], |b, p| {
                    [b[0].min(p[0]), b[1].min(p[1]), b[2].max(p[0]), b[3].max(p[1])]
                })
            })
            .collect();
        Self { outlines, bounds }
    }

    fn near(&self, i: usize, x: f64, y: f64, margin: f64) -> bool {
        let b = self.bounds[i];
        x >= b[0] - margin && x <= b[2] + margin && y >= b[1] - margin && y <= b[3] + margin
    }

    /// The floor under a downward ray: the floor at z = 0, or inside a drop its lower floor or,
    /// where the ray leaves the drop's outline first, the pit's wall.
    pub(super) fn floor_hit(&self, world: &World, o: &Vector3<f64>, d: &Vector3<f64>) -> (f64, Surface) {
        let t0 = -o.z / d.z;
        let (x, y) = (o.x + d.x * t0, o.y + d.y * t0);
        for (i, h) in world.hazards.iter().enumerate() {
            let HazardSpec::Drop { polygon, depth } = h else { continue };
            if !self.near(i, x, y, 0.0) || !point_in_polygon(polygon, x, y) {
                continue;
            }
            let t1 = (-depth - o.z) / d.z;
            let mut best = (t1, Surface::DropFloor { index: i });
            super::camera::edge_crossings(o, d, polygon, |t| {
                if t > t0 + 1e-9 && t < best.0 {
                    best = (t, Surface::DropWall { index: i });
                }
            });
            return best;
        }
        (t0, Surface::Floor)
    }

    /// Whether a hit on glass pane `index` at `p` is on its opaque frame (4 cm mullions at the ends,
    /// a 6 cm bottom rail, a 3 cm top rail).
    pub(super) fn glass_frame(&self, world: &World, index: usize, p: &Vector3<f64>) -> bool {
        let Some(HazardSpec::Glass { from, to, height, .. }) = world.hazards.get(index) else { return false };
        let (dx, dy) = (to[0] - from[0], to[1] - from[1]);
        let len = dx.hypot(dy).max(1e-9);
        let along = ((p.x - from[0]) * dx + (p.y - from[1]) * dy) / len;
        along < 0.04 || along > len - 0.04 || p.z < 0.06 || p.z > height - 0.03
    }

    /// The floor's colour at (x, y) before fog: slow zones, then floor areas, then the world's floor;
    /// a light nosing along the edge of a drop.
    pub(super) fn floor_colour(&self, world: &World, x: f64, y: f64) -> [f64; 3] {
        let base = || {
            let area = (world.floor_areas.iter().rev())
                .find(|f| f.polygon.as_ref().is_some_and(|p| point_in_polygon(p, x, y)));
            floor_material_colour(area.unwrap_or(&world.floor), x, y)
        };
        for (i, h) in world.hazards.iter().enumerate() {
            match h {
                HazardSpec::SlowZone { polygon, material, look, .. }
                    if self.near(i, x, y, 0.0) && point_in_polygon(polygon, x, y) =>
                {
                    return slow_colour(*material, look, polygon, x, y, base);
                }
                HazardSpec::Drop { polygon, .. } if self.near(i, x, y, 0.04) && edge_distance(polygon, x, y) < 0.04 => {
                    return [215.0, 205.0, 180.0];
                }
                _ => {}
            }
        }
        base()
    }

    /// The class of what a colour ray hit at `p`.
    pub(super) fn classify(&self, world: &World, s: Surface, p: &Vector3<f64>) -> PixelClass {
        match s {
            Surface::Floor => {
                let slow = world.hazards.iter().enumerate().find_map(|(i, h)| match h {
                    HazardSpec::SlowZone { polygon, material, .. }
                        if self.near(i, p.x, p.y, 0.0) && point_in_polygon(polygon, p.x, p.y) =>
                    {
                        Some(*material)
                    }
                    _ => None,
                });
                match slow {
                    Some(SlowMaterial::Rug) => PixelClass::Rug,
                    Some(SlowMaterial::Cable) => PixelClass::Cable,
                    Some(SlowMaterial::Wet) => PixelClass::Wet,
                    None => PixelClass::Floor,
                }
            }
            Surface::Low { .. } => PixelClass::LowObstacle,
            Surface::Glass { .. } => PixelClass::Glass,
            Surface::DropFloor { .. } | Surface::DropWall { .. } => PixelClass::Drop,
            Surface::Wall { .. } => PixelClass::Wall,
            Surface::Ceiling | Surface::Table { .. } | Surface::Person | Surface::Object { .. } => PixelClass::Other,
        }
    }
}

/// A slow zone's colour before fog.
fn slow_colour(
    material: SlowMaterial,
    look: &Look,
    polygon: &[[f64; 2]],
    x: f64,
    y: f64,
    floor: impl Fn() -> [f64; 3],
) -> [f64; 3] {
    if let Some(t) = look.texture {
        return textured(look, t, x, y);
    }
    let colour = look.colour.map(|c| c.map(f64::from));
    match material {
        SlowMaterial::Rug => {
            // A field with a pile, a light border band and a darker pattern of diamonds.
            let field = colour.unwrap_or([140.0, 40.0, 45.0]);
            let border = edge_distance(polygon, x, y);
            let pile = 0.9 + 0.15 * cell_noise(x, y, 0.01, 21);
            if border < 0.08 {
                [200.0, 165.0, 95.0].map(|c| c * pile)
            } else if ((x * 4.0).rem_euclid(1.0) - 0.5).abs() + ((y * 4.0).rem_euclid(1.0) - 0.5).abs() < 0.2 {
                field.map(|c| c * 0.6 * pile)
            } else {
                field.map(|c| c * pile)
            }
        }
        SlowMaterial::Cable => {
            // A dark, round cable: brighter along its middle.
            let c = colour.unwrap_or([28.0, 28.0, 32.0]);
            let k = (edge_distance(polygon, x, y) / 0.02).min(1.0);
            c.map(|v| v + 45.0 * k)
        }
        SlowMaterial::Wet => {
            // The floor, darker and bluish, with glints.
            let f = floor();
            let tint = colour.unwrap_or([0.72, 0.78, 0.92].map(|v| v * 255.0)).map(|v| v / 255.0);
            let glint = if cell_noise(x, y, 0.04, 31) > 0.93 { 70.0 } else { 0.0 };
            [f[0] * tint[0] + glint, f[1] * tint[1] + glint, f[2] * tint[2] + glint]
        }
    }
}

/// A low obstacle's colour before fog (tops lighter than sides).
pub(super) fn low_colour(look: &Look, p: &Vector3<f64>, top: bool) -> [f64; 3] {
    let c = match look.texture {
        Some(t) if top => textured(look, t, p.x, p.y),
        Some(t) => textured(look, t, p.x + p.y, p.z),
        None => look.colour.unwrap_or([200, 70, 40]).map(f64::from),
    };
    if top {
        c
    } else {
        c.map(|v| v * 0.72)
    }
}

/// A glass pane's colour over `behind`: a faint tint and diagonal highlights; the frame is grey.
pub(super) fn glass_colour(frame: bool, behind: [u8; 3], p: &Vector3<f64>) -> [f64; 3] {
    if frame {
        return [85.0, 88.0, 92.0];
    }
    let b = behind.map(f64::from);
    let streak = ((p.x + p.y + 0.8 * p.z) * 2.5).rem_euclid(1.0);
    let highlight = if streak < 0.06 { 60.0 } else { 0.0 };
    let tint = [150.0, 200.0, 205.0];
    [0, 1, 2].map(|i| 0.85 * b[i] + 0.15 * tint[i] + highlight)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_shipped_texture_decodes_and_differs() {
        let t = textures();
        assert_eq!(t.len(), TextureName::ALL.len());
        assert!(t.iter().all(|i| i.width() >= 256 && i.height() >= 256));
        let mean = |i: &GrayImage| i.pixels().map(|p| p.0[0] as f64).sum::<f64>() / (i.width() * i.height()) as f64;
        let spread = |i: &GrayImage| {
            let m = mean(i);
            (i.pixels().map(|p| (p.0[0] as f64 - m).powi(2)).sum::<f64>() / (i.width() * i.height()) as f64).sqrt()
        };
        assert!(t.iter().all(|i| spread(i) > 10.0), "photographs, not flat grey");
        assert!(
            (texel(TextureName::Brick, 0.3, 0.3, 1.0) - texel(TextureName::Brick, 1.3, 2.3, 1.0)).abs() < 1e-12,
            "tiled"
        );
    }

    #[test]
    fn labels_round_trip() {
        for c in PixelClass::ALL {
            assert_eq!(PixelClass::from_u8(c as u8), Some(c));
        }
        let mut l = LabelImage::empty(3, 2);
        l.data[4] = PixelClass::Rug as u8;
        assert_eq!(l.at(1, 1), Some(PixelClass::Rug));
        assert_eq!(l.count(PixelClass::Nothing), 5);
        assert_eq!(l.at(3, 0), None);
    }
}
