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
    let (x1, y1) = (cell(ox + range_max * c, f.origin_x), cell(oy + range_max * s, f.origin_y));
    let (w, h) = (f.width as i64, f.height as i64);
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
    if !((x0 as u64) < w as u64 && (y0 as u64) < h as u64 && f.free[(y0 * w + x0) as usize]) {
        return 0.0;
    }
    let (mut major, mut minor, mut error, mut idx) = (m0, n0, 0i64, y0 * w + x0);
    let end = m1 + mstep;
    while major != end {
        major += mstep;
        idx += mstride;
        error += dminor;
        if 2 * error >= dmajor {
            minor += nstep;
            idx += nstride;
            error -= dmajor;
            if minor as u64 >= nlen as u64 {
                return dist(major, minor);
            }
        }
        if major as u64 >= mlen as u64 || !f.free[idx as usize] {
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
