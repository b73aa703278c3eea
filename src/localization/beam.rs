//! amcl's beam laser model (`laser_model_type: beam`, `AMCLLaser::BeamModel`): every used beam is
//! compared with the range expected by ray casting on the map from the particle's laser pose
//! (`map_calc_range`, a Bresenham walk over the cells).
//!
//! As amcl: the walk starts at the laser's cell and stops at the first cell that is not free —
//! occupied *or unknown* (amcl's `occ_state > -1`) — or off the map, returning the distance
//! between the two cells' indices times the resolution (so a laser inside an occupied cell, or
//! off the map, sees 0). Deviations: cells are indexed as map_server and the likelihood field
//! index them (`floor((x − origin) / resolution)`; amcl's `MAP_GXWX` rounds, a half-cell shift),
//! and the result is capped at `range_max` (amcl returns the distance to an obstacle in the walk's
//! last cell even when it lies up to a cell beyond `range_max`).

use super::field::LikelihoodField;

/// amcl's `map_calc_range`: the range seen from `(x, y)` along `angle` (map frame), at most
/// `range_max` — the distance to the first cell on the Bresenham line that is occupied, unknown or
/// off the map, measured between cell indices (see the module documentation).
pub fn map_range(field: &LikelihoodField, x: f64, y: f64, angle: f64, range_max: f64) -> f64 {
    let (s, c) = angle.sin_cos();
    cast(field, x, y, c, s, range_max)
}

/// [`map_range`] with the ray's direction as its cosine and sine.
#[inline]
pub(super) fn cast(f: &LikelihoodField, ox: f64, oy: f64, c: f64, s: f64, range_max: f64) -> f64 {
    let cell = |v: f64, origin: f64| ((v - origin) / f.resolution).floor() as i64;
    let (x0, y0) = (cell(ox, f.origin_x), cell(oy, f.origin_y));
    let (w, h) = (f.width as i64, f.height as i64);
    if !((x0 as u64) < w as u64 && (y0 as u64) < h as u64 && f.free[(y0 * w + x0) as usize]) {
        return 0.0;
    }
    // (the walk leaves any map long before 1000 km; the bound keeps the integers small)
    let reach = range_max.min(1e6);
    let (x1, y1) = (cell(ox + reach * c, f.origin_x), cell(oy + reach * s, f.origin_y));
    // amcl's Bresenham walk along the major axis (x and y swapped for steep lines): `major` and
    // `minor` are the walk's coordinates; `idx` is the map cell's index, stepped along with them.
    let steep = (y1 - y0).abs() > (x1 - x0).abs();
    let (m0, m1, n0, n1) = if steep { (y0, y1, x0, x1) } else { (x0, x1, y0, y1) };
    let (dmajor, dminor) = ((m1 - m0).abs(), (n1 - n0).abs());
    let mstep = if m0 < m1 { 1 } else { -1 };
    let nstep = if n0 < n1 { 1 } else { -1 };
    let (mlen, nlen) = if steep { (h, w) } else { (w, h) };
    let (mstride, nstride) = if steep { (mstep * w, nstep) } else { (mstep, nstep * w) };
    let dist = |major: i64, minor: i64| {
        let (dm, dn) = ((major - m0) as f64, (minor - n0) as f64);
        ((dm * dm + dn * dn).sqrt() * f.resolution).min(range_max)
    };
    let (mut major, mut minor, mut err2, mut idx) = (m0, n0, 0i64, y0 * w + x0);
    let end = m1 + mstep;
    while major != end {
        major += mstep;
        // amcl's `error += deltaerr; if 2 * error >= deltax { …; error -= deltax }`, on twice the
        // error and without a branch (the pattern of minor steps is hard to predict)
        err2 += 2 * dminor;
        let t = err2 >= dmajor;
        err2 = if t { err2 - 2 * dmajor } else { err2 };
        minor += if t { nstep } else { 0 };
        idx += if t { mstride + nstride } else { mstride };
        if (major as u64 >= mlen as u64) | (minor as u64 >= nlen as u64) || !f.free[idx as usize] {
            return dist(major, minor);
        }
    }
    range_max
}

/// The beam model's parameters.
#[derive(Debug, Clone, Copy)]
pub(super) struct BeamParams {
    pub z_hit: f64,
    pub z_short: f64,
    pub z_max: f64,
    pub z_rand: f64,
    pub sigma_hit: f64,
    pub lambda_short: f64,
}

/// amcl's `BeamModel` weight factor for one laser pose `(lx, ly)` with heading `(lc, ls)`:
/// 1 + Σ pz³ over `beams` (range, cos and sin of the bearing), where
/// pz = z_hit·exp(−(r − r*)² / 2σ²) + z_short·λ·e^{−λr} if r < r* + z_max if r = range_max
/// + z_rand / range_max if r < range_max.
#[allow(clippy::too_many_arguments)]
pub(super) fn weight(
    f: &LikelihoodField,
    m: &BeamParams,
    lx: f64,
    ly: f64,
    lc: f64,
    ls: f64,
    beams: &[(f64, f64, f64)],
    range_max: f64,
) -> f64 {
    let denom = 2.0 * m.sigma_hit * m.sigma_hit;
    let rand = m.z_rand / range_max;
    let mut p = 1.0;
    for &(r, bc, bs) in beams {
        let (dc, ds) = (lc * bc - ls * bs, ls * bc + lc * bs);
        let expected = cast(f, lx, ly, dc, ds, range_max);
        let z = r - expected;
        let mut pz = m.z_hit * (-(z * z) / denom).exp();
        if z < 0.0 {
            pz += m.z_short * m.lambda_short * (-m.lambda_short * r).exp();
        }
        if r == range_max {
            pz += m.z_max;
        }
        if r < range_max {
            pz += rand;
        }
        p += pz * pz * pz;
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Pose2;
    use crate::map::{MapInfo, OccupancyGrid};
    use rand::{Rng, SeedableRng};

    /// amcl's map_calc_range step by step (coordinates swapped for steep lines), on this crate's
    /// cell indexing and with the cap.
    fn literal(f: &LikelihoodField, ox: f64, oy: f64, oa: f64, max_range: f64) -> f64 {
        let gx = |x: f64| ((x - f.origin_x) / f.resolution).floor() as i64;
        let gy = |y: f64| ((y - f.origin_y) / f.resolution).floor() as i64;
        let (mut x0, mut y0) = (gx(ox), gy(oy));
        let (mut x1, mut y1) = (gx(ox + max_range * oa.cos()), gy(oy + max_range * oa.sin()));
        let steep = (y1 - y0).abs() > (x1 - x0).abs();
        if steep {
            std::mem::swap(&mut x0, &mut y0);
            std::mem::swap(&mut x1, &mut y1);
        }
        let (deltax, deltay) = ((x1 - x0).abs(), (y1 - y0).abs());
        let (mut x, mut y, mut error) = (x0, y0, 0);
        let xstep = if x0 < x1 { 1 } else { -1 };
        let ystep = if y0 < y1 { 1 } else { -1 };
        let occupied = |x: i64, y: i64| {
            let (i, j) = if steep { (y, x) } else { (x, y) };
            i < 0 || j < 0 || i >= f.width as i64 || j >= f.height as i64 || !f.free[(j * f.width as i64 + i) as usize]
        };
        let range =
            |x: i64, y: i64| ((((x - x0).pow(2) + (y - y0).pow(2)) as f64).sqrt() * f.resolution).min(max_range);
        if occupied(x, y) {
            return range(x, y);
        }
        while x != x1 + xstep {
            x += xstep;
            error += deltay;
            if 2 * error >= deltax {
                y += ystep;
                error -= deltax;
            }
            if occupied(x, y) {
                return range(x, y);
            }
        }
        max_range
    }

    #[test]
    fn the_ray_cast_is_amcls_bresenham_walk() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let (w, h) = (70u32, 45u32);
        let data = (0..w * h)
            .map(|_| match rng.gen_range(0..40) {
                0 => 100,
                1 => -1,
                _ => 0,
            })
            .collect();
        let map = OccupancyGrid {
            info: MapInfo { width: w, height: h, resolution: 0.05, origin: Pose2::new(-1.0, 0.5, 0.0) },
            data,
        };
        let f = LikelihoodField::new(&map, 1.0);
        for _ in 0..20_000 {
            let (x, y) = (rng.gen_range(-1.2..2.7), rng.gen_range(0.3..3.0));
            let a = rng.gen_range(-4.0..4.0);
            let max = [0.0, 0.01, 0.3, 1.0, 8.0][rng.gen_range(0..5)];
            assert_eq!(map_range(&f, x, y, a, max), literal(&f, x, y, a, max), "{x} {y} {a} {max}");
        }
        // axis-aligned and diagonal rays exactly
        for a in [0.0f64, 45.0, 90.0, 135.0, 180.0, -45.0, -90.0, -135.0] {
            let a = a.to_radians();
            assert_eq!(map_range(&f, 0.5, 1.5, a, 3.0), literal(&f, 0.5, 1.5, a, 3.0));
        }
    }
}
