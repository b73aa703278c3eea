//! Generated benchmark maps: random axis-aligned rectangles over free space, seeded.

use crate::geometry::Pose2;
use crate::map::{MapInfo, OccupancyGrid};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// An `n × n` map at `resolution` with rectangles (2–40 cells a side) placed until
/// `fill` of the cells are occupied; deterministic for `seed`.
pub fn random_rectangles_map(n: u32, resolution: f32, fill: f64, seed: u64) -> OccupancyGrid {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let nn = n as usize;
    let mut data = vec![0i8; nn * nn];
    let target = (fill * (nn * nn) as f64) as usize;
    let mut occupied = 0usize;
    let max_side = 40.min(n.max(2));
    while occupied < target {
        let w = rng.gen_range(2..=max_side);
        let h = rng.gen_range(2..=max_side);
        let x0 = rng.gen_range(0..n.saturating_sub(w).max(1));
        let y0 = rng.gen_range(0..n.saturating_sub(h).max(1));
        for y in y0..(y0 + h).min(n) {
            for x in x0..(x0 + w).min(n) {
                let c = &mut data[y as usize * nn + x as usize];
                if *c == 0 {
                    *c = 100;
                    occupied += 1;
                }
            }
        }
    }
    OccupancyGrid { info: MapInfo { width: n, height: n, resolution, origin: Pose2::default() }, data }
}
