//! Reading a path off the potential: gradient descent with an interpolated gradient and half-cell
//! steps (navfn / GlobalPlanner `GradientPath`), falling back to grid steps near obstacles, at
//! the edge of the expanded region and on oscillation; or the grid path alone (`use_grid_path`).
//! Points are in costmap cells (integer = cell centre).

use super::relax::value;
use super::wavefront::Layout;
use std::sync::atomic::{AtomicU32, Ordering::Relaxed};

/// The search state path extraction reads.
type Workspace<'a> = FieldView<'a>;

/// One field of the workspace, for path extraction, by row-major padded index.
pub(crate) struct FieldView<'a> {
    pub(crate) pw: usize,
    pub(crate) ph: usize,
    pub(crate) wx0: u32,
    pub(crate) wy0: u32,
    pub(crate) layout: Layout,
    pub(crate) row_magic: u64,
    pub(crate) pot: &'a [AtomicU32],
}

/// The kernel index of row-major padded index `i`.
#[inline]
pub(crate) fn kernel_index(layout: &Layout, row_magic: u64, i: usize) -> usize {
    let y = ((i as u128 * row_magic as u128) >> 64) as usize;
    layout.index(i - y * layout.pw, y)
}

impl FieldView<'_> {
    /// Potential of padded cell `i` (row-major; infinite where not reached).
    #[inline]
    pub(crate) fn p(&self, i: usize) -> f32 {
        value(self.pot[kernel_index(&self.layout, self.row_magic, i)].load(Relaxed))
    }

    /// Costmap cell of a padded index.
    #[inline]
    pub(crate) fn cell(&self, i: usize) -> (u32, u32) {
        // The row by one multiplication (`row_magic`), not a division: path extraction asks
        // this for every step.
        let y = ((i as u128 * self.row_magic as u128) >> 64) as usize;
        ((i - y * self.pw) as u32 - 1 + self.wx0, y as u32 - 1 + self.wy0)
    }
}

const STEP: f64 = 0.5;

fn point(ws: &Workspace, n: usize, dx: f64, dy: f64) -> (f64, f64) {
    let (x, y) = ws.cell(n);
    (x as f64 + dx, y as f64 + dy)
}

/// The grid path from `from` down to the seed `to` (inclusive), by [`grid_step`].
pub(crate) fn grid_path(
    ws: &Workspace,
    cost: &dyn Fn(usize) -> f32,
    from: usize,
    to: usize,
) -> Option<Vec<(f64, f64)>> {
    let mut n = from;
    let mut out = vec![point(ws, n, 0.0, 0.0)];
    let limit = ws.pw * ws.ph;
    while n != to {
        let m = grid_step(ws, cost, n);
        if m == n || out.len() > limit {
            return None;
        }
        n = m;
        out.push(point(ws, n, 0.0, 0.0));
    }
    Some(out)
}

/// The downhill neighbour `m` minimising `potential(m) + |n − m| · cost(n)`: the predecessor an
/// 8-connected search over the same costs would have chosen (a plain lowest-neighbour step
/// zig-zags and costs more). `n` itself when no neighbour is downhill.
fn grid_step(ws: &Workspace, cost: &dyn Fn(usize) -> f32, n: usize) -> usize {
    let pw = ws.pw;
    let c = cost(n).min(f32::MAX);
    let mut best = (f32::INFINITY, n);
    for (m, len) in [
        (n - 1, 1.0),
        (n + 1, 1.0),
        (n - pw, 1.0),
        (n + pw, 1.0),
        (n - pw - 1, std::f32::consts::SQRT_2),
        (n - pw + 1, std::f32::consts::SQRT_2),
        (n + pw - 1, std::f32::consts::SQRT_2),
        (n + pw + 1, std::f32::consts::SQRT_2),
    ] {
        let v = ws.p(m) + len * c;
        if ws.p(m) < ws.p(n) && v < best.0 {
            best = (v, m);
        }
    }
    best.1
}

/// Normalised gradient of the potential at cell `(r, c)` of a 4 × 4 block of potentials (`r`,
/// `c` in 1..=2; pointing downhill is its negative).
fn gradient(b: &[[f32; 4]; 4], r: usize, c: usize) -> (f64, f64) {
    let at = b[r][c];
    if !at.is_finite() {
        return (0.0, 0.0);
    }
    let cv = at as f64;
    let (mut dx, mut dy) = (0.0, 0.0);
    if b[r][c - 1].is_finite() {
        dx += b[r][c - 1] as f64 - cv;
    }
    if b[r][c + 1].is_finite() {
        dx += cv - b[r][c + 1] as f64;
    }
    if b[r - 1][c].is_finite() {
        dy += b[r - 1][c] as f64 - cv;
    }
    if b[r + 1][c].is_finite() {
        dy += cv - b[r + 1][c] as f64;
    }
    // (Not `hypot`: its overflow care costs more than the rest of the step, and these squares
    // stay far inside f64.)
    let norm = (dx * dx + dy * dy).sqrt();
    if norm > 0.0 {
        (dx / norm, dy / norm)
    } else {
        (0.0, 0.0)
    }
}

/// Gradient descent from `from` (offset `off` inside it) to the seed `to`.
pub(crate) fn gradient_path(
    ws: &Workspace,
    cost: &dyn Fn(usize) -> f32,
    from: usize,
    to: usize,
    to_off: (f64, f64),
    off: (f64, f64),
) -> Option<Vec<(f64, f64)>> {
    let pw = ws.pw;
    let (tx, ty) = {
        let (x, y) = ws.cell(to);
        (x as f64 + to_off.0, y as f64 + to_off.1)
    };
    let mut n = from;
    let (mut dx, mut dy) = off;
    let mut out: Vec<(f64, f64)> = Vec::new();
    let limit = ws.pw * ws.ph * 4;
    for _ in 0..limit {
        let (px, py) = point(ws, n, dx, dy);
        if n == to || ((px - tx).abs() < 0.5 && (py - ty).abs() < 0.5) {
            out.push(point(ws, to, 0.0, 0.0));
            return Some(out);
        }
        out.push((px, py));
        let k = out.len();
        let oscillating = k > 2 && out[k - 1] == out[k - 3];
        // The 4 × 4 block of potentials around the position: rows and columns −1 ..= 2 of
        // `base`, the lower left of the four cells the gradient is interpolated from. `n` is
        // block cell (nr, nc), and its 3 × 3 neighbourhood is read first: when all of it is
        // reached, none of it is padding, so the rest of the block lies in the window.
        let (ix, iy) = (if dx < 0.0 { -1 } else { 0 }, if dy < 0.0 { -1isize } else { 0 });
        let base = (n as isize + iy * pw as isize + ix) as usize;
        let (nr, nc) = ((1 - iy) as usize, (1 - ix) as usize);
        let at = |r: usize, c: usize| ws.p(base + r * pw + c - pw - 1);
        let mut block = [[f32::INFINITY; 4]; 4];
        let mut near_edge = false;
        for (r, row) in block.iter_mut().enumerate().skip(nr - 1).take(3) {
            for (c, v) in row.iter_mut().enumerate().skip(nc - 1).take(3) {
                *v = at(r, c);
                near_edge |= !v.is_finite();
            }
        }
        if near_edge || oscillating {
            let m = grid_step(ws, cost, n);
            if m == n || !ws.p(m).is_finite() {
                return None;
            }
            n = m;
            dx = 0.0;
            dy = 0.0;
            continue;
        }
        for (r, row) in block.iter_mut().enumerate() {
            for (c, v) in row.iter_mut().enumerate() {
                if r.abs_diff(nr) > 1 || c.abs_diff(nc) > 1 {
                    *v = at(r, c);
                }
            }
        }
        // Bilinear interpolation of the gradient from the four cells around the position.
        let (fx, fy) = (dx - ix as f64, dy - iy as f64);
        let g00 = gradient(&block, 1, 1);
        let g10 = gradient(&block, 1, 2);
        let g01 = gradient(&block, 2, 1);
        let g11 = gradient(&block, 2, 2);
        let gx = (1.0 - fy) * ((1.0 - fx) * g00.0 + fx * g10.0) + fy * ((1.0 - fx) * g01.0 + fx * g11.0);
        let gy = (1.0 - fy) * ((1.0 - fx) * g00.1 + fx * g10.1) + fy * ((1.0 - fx) * g01.1 + fx * g11.1);
        let norm = (gx * gx + gy * gy).sqrt();
        if norm == 0.0 {
            let m = grid_step(ws, cost, n);
            if m == n {
                return None;
            }
            n = m;
            dx = 0.0;
            dy = 0.0;
            continue;
        }
        dx += STEP * gx / norm;
        dy += STEP * gy / norm;
        // Move to the cell the position now lies in (offsets stay within ±0.5).
        while dx > 0.5 {
            n += 1;
            dx -= 1.0;
        }
        while dx < -0.5 {
            n -= 1;
            dx += 1.0;
        }
        while dy > 0.5 {
            n += pw;
            dy -= 1.0;
        }
        while dy < -0.5 {
            n -= pw;
            dy += 1.0;
        }
    }
    None
}
