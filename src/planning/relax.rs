//! The update of one expansion: navfn's rule for the four neighbours of an expanded cell at once,
//! without a branch per neighbour. SSE2 on x86-64 (four lanes, ~25 % less CPU time per expansion
//! than a branch per neighbour on the 2000² bench map), the same arithmetic lane by lane
//! elsewhere; both give bit-identical potentials.
//!
//! Closed and blocked neighbours need no test: a closed cell's stored pattern has the sign bit set,
//! so it reads as a negative potential that no candidate undercuts, and a blocked cell costs
//! `f32::INFINITY`, so its candidate is infinite and undercuts nothing. With `REOPEN` (A*), a
//! closed neighbour is compared with its potential less `tol` times its cost instead, and a
//! candidate below that is stored without the sign bit: the cell is open again.

/// The sign bit of a stored potential: expanded.
pub(crate) const CLOSED: u32 = 0x8000_0000;

/// What one expansion reads: its potential `p`; for its neighbours west, east, north (`−pw`) and
/// south, in that order, the stored patterns `pm`, the far cell of each one's pair on the
/// expansion's axis `far`, and their planner costs and the costs' inverses `h`; and the four
/// diagonal cells `[nw, ne, sw, se]`.
pub(crate) struct Stencil {
    pub p: f32,
    pub pm: [u32; 4],
    pub far: [u32; 4],
    pub diag: [u32; 4],
    pub h: [[f32; 2]; 4],
    /// With `REOPEN`: a closed neighbour is lowered (and reopened) by a candidate below its
    /// potential less `tol` times its cost.
    pub tol: f32,
}

/// The candidates of a [`Stencil`], which of them lower their neighbour (bit `j` for lane `j`),
/// and the pattern to store back for each neighbour (the candidate where it lowers, else
/// unchanged).
pub(crate) struct Relaxed {
    pub np: [f32; 4],
    pub lowered: u32,
    pub store: [u32; 4],
}

/// navfn's rule for a cell of cost `h` whose lower neighbour pair minimum is `tc` on one axis and
/// `ta` on the other: `lo + h` when they differ by `h` or more, else
/// `lo + h · (−0.2301 d² + 0.5307 d + 0.7040)` with `d` their difference over `h`.
#[cfg(any(test, not(target_arch = "x86_64")))]
#[inline(always)]
fn update<const QUAD: bool>(ta: f32, tc: f32, h: f32, inv_h: f32) -> f32 {
    let (lo, hi) = if ta < tc { (ta, tc) } else { (tc, ta) };
    if !QUAD {
        return lo + h;
    }
    let d = (hi - lo) * inv_h;
    // d is infinite (or NaN, for a blocked cell) when one pair is unreached; the comparison then
    // picks lo + h.
    let f = if d < 1.0 { (-0.2301 * d + 0.5307) * d + 0.7040 } else { 1.0 };
    lo + h * f
}

/// `min` for values that are never NaN (one instruction, unlike `f32::min`).
#[cfg(any(test, not(target_arch = "x86_64")))]
#[inline(always)]
fn fmin(a: f32, b: f32) -> f32 {
    if a < b {
        a
    } else {
        b
    }
}

/// The potential a stored pattern holds.
#[inline(always)]
pub(crate) fn value(bits: u32) -> f32 {
    f32::from_bits(bits & !CLOSED)
}

/// The four neighbours' updates, lane by lane (the reference for the SIMD version).
#[cfg(any(test, not(target_arch = "x86_64")))]
#[inline(always)]
fn relax4_scalar<const QUAD: bool, const REOPEN: bool>(s: &Stencil) -> Relaxed {
    let [nw, ne, sw, se] = s.diag.map(value);
    // The other axis's pair of each neighbour: west (nw, sw), east (ne, se), north (nw, ne),
    // south (sw, se).
    let a = [nw, ne, nw, sw];
    let b = [sw, se, ne, se];
    let mut r = Relaxed { np: [0.0; 4], lowered: 0, store: s.pm };
    for j in 0..4 {
        let tc = fmin(s.p, value(s.far[j]));
        let ta = fmin(a[j], b[j]);
        let np = update::<QUAD>(ta, tc, s.h[j][0], s.h[j][1]);
        r.np[j] = np;
        let closed = s.pm[j] & CLOSED != 0;
        let thr = if REOPEN && closed { value(s.pm[j]) - s.tol * s.h[j][0] } else { f32::from_bits(s.pm[j]) };
        if np < thr {
            r.lowered |= 1 << j;
            r.store[j] = np.to_bits();
        }
    }
    r
}

/// The four neighbours' updates.
#[inline(always)]
pub(crate) fn relax4<const QUAD: bool, const REOPEN: bool>(s: &Stencil) -> Relaxed {
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: SSE2 is part of the x86-64 baseline.
        unsafe { relax4_sse2::<QUAD, REOPEN>(s) }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        relax4_scalar::<QUAD, REOPEN>(s)
    }
}

/// [`relax4_scalar`] in four SSE2 lanes, operation for operation (so bit for bit: `minps` and
/// `maxps` pick as the scalar comparisons do, and nothing is fused).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn relax4_sse2<const QUAD: bool, const REOPEN: bool>(s: &Stencil) -> Relaxed {
    use std::arch::x86_64::*;
    let ld = |v: &[u32; 4]| _mm_loadu_si128(v.as_ptr().cast());
    let abs = _mm_set1_epi32(!CLOSED as i32);
    let pm = _mm_castsi128_ps(ld(&s.pm));
    let far = _mm_castsi128_ps(_mm_and_si128(ld(&s.far), abs));
    let diag = _mm_castsi128_ps(_mm_and_si128(ld(&s.diag), abs));
    // a = [nw, ne, nw, sw], b = [sw, se, ne, se]
    let a = _mm_shuffle_ps::<0b10_00_01_00>(diag, diag);
    let b = _mm_shuffle_ps::<0b11_01_11_10>(diag, diag);
    // (h, 1/h) pairs: [h0 h1 i0 i1] and [h2 h3 i2 i3], then h and 1/h.
    let pair = |j: usize| _mm_castpd_ps(_mm_load_sd(s.h[j].as_ptr().cast()));
    let (h01, h23) = (_mm_unpacklo_ps(pair(0), pair(1)), _mm_unpacklo_ps(pair(2), pair(3)));
    let h = _mm_movelh_ps(h01, h23);
    let tc = _mm_min_ps(_mm_set1_ps(s.p), far);
    let ta = _mm_min_ps(a, b);
    let lo = _mm_min_ps(ta, tc);
    let np = if QUAD {
        let hi = _mm_max_ps(tc, ta);
        let d = _mm_mul_ps(_mm_sub_ps(hi, lo), _mm_movehl_ps(h23, h01));
        let poly = _mm_add_ps(
            _mm_mul_ps(_mm_add_ps(_mm_mul_ps(_mm_set1_ps(-0.2301), d), _mm_set1_ps(0.5307)), d),
            _mm_set1_ps(0.7040),
        );
        let one = _mm_set1_ps(1.0);
        let near = _mm_cmplt_ps(d, one);
        let f = _mm_or_ps(_mm_and_ps(near, poly), _mm_andnot_ps(near, one));
        _mm_add_ps(lo, _mm_mul_ps(h, f))
    } else {
        _mm_add_ps(lo, h)
    };
    let low = if REOPEN {
        // Closed lanes (sign set): compare with |pm| − tol · h.
        let closed = _mm_castsi128_ps(_mm_srai_epi32::<31>(ld(&s.pm)));
        let pm_abs = _mm_castsi128_ps(_mm_and_si128(ld(&s.pm), abs));
        let thr = _mm_sub_ps(pm_abs, _mm_and_ps(closed, _mm_mul_ps(h, _mm_set1_ps(s.tol))));
        _mm_cmplt_ps(np, thr)
    } else {
        _mm_cmplt_ps(np, pm)
    };
    let store = _mm_or_ps(_mm_and_ps(low, np), _mm_andnot_ps(low, pm));
    let mut r = Relaxed { np: [0.0; 4], lowered: _mm_movemask_ps(low) as u32, store: [0; 4] };
    _mm_storeu_ps(r.np.as_mut_ptr(), np);
    _mm_storeu_si128(r.store.as_mut_ptr().cast(), _mm_castps_si128(store));
    r
}

/// Neighbour offsets in x and y, in the order of [`Stencil`].
pub(crate) const DX: [f32; 4] = [-1.0, 1.0, 0.0, 0.0];
pub(crate) const DY: [f32; 4] = [0.0, 0.0, -1.0, 1.0];

/// Euclidean distances from the four neighbours of `(x, y)` to `p`, in the order of [`Stencil`]
/// (for A* keys: computed alongside the update, the square roots stay off the path to the push).
#[inline(always)]
pub(crate) fn dist4(x: f32, y: f32, p: (f32, f32)) -> [f32; 4] {
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: SSE2 is part of the x86-64 baseline.
        unsafe { dist4_sse2(x, y, p) }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        dist4_scalar(x, y, p)
    }
}

#[cfg(any(test, not(target_arch = "x86_64")))]
#[inline(always)]
fn dist4_scalar(x: f32, y: f32, p: (f32, f32)) -> [f32; 4] {
    std::array::from_fn(|j| {
        let (dx, dy) = (x + DX[j] - p.0, y + DY[j] - p.1);
        (dx * dx + dy * dy).sqrt()
    })
}

/// [`dist4_scalar`] in four SSE2 lanes (`sqrtps` rounds as `f32::sqrt` does).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn dist4_sse2(x: f32, y: f32, p: (f32, f32)) -> [f32; 4] {
    use std::arch::x86_64::*;
    let dx = _mm_sub_ps(_mm_add_ps(_mm_set1_ps(x), _mm_loadu_ps(DX.as_ptr())), _mm_set1_ps(p.0));
    let dy = _mm_sub_ps(_mm_add_ps(_mm_set1_ps(y), _mm_loadu_ps(DY.as_ptr())), _mm_set1_ps(p.1));
    let mut d = [0.0; 4];
    _mm_storeu_ps(d.as_mut_ptr(), _mm_sqrt_ps(_mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy))));
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dist4_matches_the_scalar_distances() {
        for (x, y, p) in [(5.0, 7.0, (1999.0, 3.0)), (1.0, 1.0, (1.0, 2.0)), (1234.0, 17.0, (0.5, 4000.25))] {
            assert_eq!(dist4(x, y, p).map(f32::to_bits), dist4_scalar(x, y, p).map(f32::to_bits));
        }
    }

    /// The SIMD update agrees bit for bit with the scalar one, on unreached, closed and blocked
    /// neighbours, equal pairs and pairs an `h` or more apart.
    #[test]
    fn relax4_matches_the_scalar_rule() {
        fn next(state: &mut u64) -> u64 {
            *state ^= *state << 13;
            *state ^= *state >> 7;
            *state ^= *state << 17;
            *state
        }
        fn pattern(state: &mut u64, p: f32) -> u32 {
            match next(state) % 6 {
                0 => f32::INFINITY.to_bits(),
                1 => (p + (next(state) % 100) as f32).to_bits() | CLOSED,
                2 => p.to_bits(),
                _ => (p + (next(state) % 4000) as f32 * 0.1 - 100.0).max(0.0).to_bits(),
            }
        }
        let r = &mut 0x2545_f491_4f6c_dd1du64;
        for _ in 0..20_000 {
            let p = (next(r) % 100_000) as f32 * 0.25;
            let costs = [50.0, 53.0, 806.0, 0.5, f32::INFINITY];
            let h: [[f32; 2]; 4] = std::array::from_fn(|_| {
                let c = costs[(next(r) % 5) as usize];
                [c, 1.0 / c]
            });
            let s = Stencil {
                tol: 0.02,
                p,
                pm: std::array::from_fn(|_| pattern(r, p + 60.0)),
                far: std::array::from_fn(|_| pattern(r, p)),
                diag: std::array::from_fn(|_| pattern(r, p)),
                h,
            };
            let pairs = [
                (relax4::<true, false>(&s), relax4_scalar::<true, false>(&s)),
                (relax4::<false, false>(&s), relax4_scalar::<false, false>(&s)),
                (relax4::<true, true>(&s), relax4_scalar::<true, true>(&s)),
                (relax4::<false, true>(&s), relax4_scalar::<false, true>(&s)),
            ];
            for (a, b) in pairs {
                assert_eq!(a.np.map(f32::to_bits), b.np.map(f32::to_bits));
                assert_eq!((a.lowered, a.store), (b.lowered, b.store));
            }
        }
    }
}
