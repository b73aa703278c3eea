//! The wavefront kernel: navfn's potential propagation over a padded terrain window, ordered by a
//! ring of FIFO buckets, from one seed. It runs alone (to a target cell or to exhaustion) or as one
//! side of a bidirectional search, where a second thread grows a field from the other end.
//!
//! The two sides run in lock step of epochs of equal work: each expands the same number of
//! cells ([`QUANTUM`]; then finishes its bucket), both wait for each other, then each checks the
//! cells it expanded in that epoch against the other's (now still) field for the best meeting
//! sum `potential + other potential`, they wait again, and both stop once their key bounds add up to the best sum (with
//! balanced A* potentials the two keys of a cell add up to its meeting sum, so a cheaper meeting
//! lies below one side's bound: that side has expanded it). Equal work per epoch keeps the sides
//! from waiting for each other where one front is longer than the other (with a fixed key range
//! per epoch the faster side spun; docs/decisions/0001). Every
//! decision is taken on a state that does not depend on thread timing (counts of expansions, not
//! clocks), so the result is deterministic.
//!
//! Potentials are `f32` bit patterns in `AtomicU32`s so the other side may read them while this
//! side writes (relaxed loads and stores are plain moves on x86-64 and AArch64); the sign bit
//! marks an expanded (closed) cell. A queue entry carries the potential it was pushed with, so an
//! entry whose cell has since been lowered or expanded no longer matches and is skipped: no
//! separate closed set. In Dijkstra order a cell is expanded once; A* reopens a cell that a later
//! candidate undercuts by more than a tenth of its cost ([`REOPEN_TOL`]) and expands it again. An
//! expansion updates its four neighbours at once ([`relax4`]: no branch per neighbour) and pushes
//! only those it lowered.

use super::relax::{dist4, relax4, value, Stencil, CLOSED};
use super::{CancelToken, PlanError};
use std::sync::atomic::{
    AtomicBool, AtomicU32, AtomicU64, AtomicU8, Ordering::Acquire, Ordering::Relaxed, Ordering::Release,
};

/// `f32::INFINITY`'s bits: not reached.
pub(crate) const UNREACHED: u32 = 0x7f80_0000;
/// Cells per "touched" flag: a run of the index, so the flag of cell `i` is `i >> TOUCH_SHIFT`.
const TOUCH_SHIFT: usize = 8;

/// Where the kernel keeps cell `(x, y)` of the padded window: in 8-wide column strips, each
/// strip's rows one after another, so index `(x / 8) · stride + 8 · y + x % 8` with `stride =
/// 8 · ph`. An expansion's 3 × 3 neighbourhood then lies in 96 consecutive bytes of potentials
/// (not three rows a window's width apart): on the 2000² bench map ~25 % less CPU time per
/// expanded cell than row-major order (the same expansions; smaller windows gain less).
/// Neighbours along a strip are `± 8`; across the strip edge `± (stride − 7)`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct Layout {
    /// Padded window size (the window plus a lethal border cell on each side).
    pub pw: usize,
    pub ph: usize,
    /// Cells per strip, `8 · ph`.
    pub stride: usize,
    /// Cells in all, `stride` times the strips; the strips cover two columns beyond `pw` (never
    /// expanded: they only give the far reads of the border's neighbours somewhere to land).
    pub len: usize,
}

impl Layout {
    pub(crate) fn new(pw: usize, ph: usize) -> Self {
        let stride = 8 * ph;
        Self { pw, ph, stride, len: (pw + 2).div_ceil(8) * stride }
    }

    /// Index of padded cell `(x, y)`.
    #[inline]
    pub(crate) fn index(&self, x: usize, y: usize) -> usize {
        (x >> 3) * self.stride + (y << 3) + (x & 7)
    }

    /// Padded cell of an index.
    #[inline]
    pub(crate) fn xy(&self, i: usize) -> (usize, usize) {
        let strip = i / self.stride;
        (strip * 8 + (i & 7), (i - strip * self.stride) >> 3)
    }

    /// Row-major padded index `y · pw + x` of an index.
    #[inline]
    pub(crate) fn row_major(&self, i: usize) -> usize {
        let (x, y) = self.xy(i);
        y * self.pw + x
    }
}

/// One potential field over the padded window, and the queue that grows it. Buffers only grow;
/// a reset rewrites only the runs of cells the previous search flagged as touched.
#[derive(Default)]
pub(crate) struct Field {
    pub(crate) pot: Vec<AtomicU32>,
    /// One flag per `1 << TOUCH_SHIFT` cells: some cell of the run has a potential (set by every
    /// search, also one cancelled half way).
    touched: Vec<AtomicU8>,
    pub(crate) queue: Queue,
}

/// The bucket ring of a [`Field`].
#[derive(Default)]
pub(crate) struct Queue {
    buckets: Vec<Vec<u64>>,
    /// Bidirectional: cells expanded in the current epoch.
    closed: Vec<u32>,
}

impl Field {
    /// All cells unreached, for a window of `n` padded cells.
    pub(crate) fn reset(&mut self, n: usize) {
        let flags = (n >> TOUCH_SHIFT) + 1;
        if self.pot.len() != n {
            self.pot.clear();
            self.pot.resize_with(n, || AtomicU32::new(UNREACHED));
            self.touched.clear();
            self.touched.resize_with(flags, || AtomicU8::new(0));
        } else {
            for (run, flag) in self.pot.chunks_mut(1 << TOUCH_SHIFT).zip(&mut self.touched) {
                if std::mem::take(flag.get_mut()) != 0 {
                    run.iter_mut().for_each(|p| *p.get_mut() = UNREACHED);
                }
            }
        }
    }

    /// Potential of padded cell `i`.
    #[inline]
    pub(crate) fn get(&self, i: usize) -> f32 {
        value(self.pot[i].load(Relaxed))
    }
}

/// What the kernel searches over: the padded terrain (costmap costs, border lethal), the planner
/// cost of each costmap value and the update rule.
pub(crate) struct Terrain<'a> {
    /// Costmap costs in [`Layout`] order.
    pub cells: &'a [u8],
    pub layout: Layout,
    pub lut: [f32; 256],
    pub inv_lut: [f32; 256],
    pub quadratic: bool,
    /// Bucket width, planner units.
    pub width: f32,
    /// Largest finite step cost (ring sizing).
    pub max_step: f32,
}

/// The queue key's heuristic term (padded cell coordinates).
#[derive(Clone, Copy)]
pub(crate) enum Heuristic {
    /// Dijkstra order.
    None,
    /// A*: `scale · |x − to|`.
    Toward { to: (f32, f32), scale: f32 },
    /// One side of balanced bidirectional A*: `scale/2 · (|x − to| − |x − from|)`, the same
    /// consistent potential with opposite signs on the two sides.
    Balanced { to: (f32, f32), from: (f32, f32), scale: f32 },
}

/// A* reopens an expanded cell when a candidate undercuts its potential by more than this
/// fraction of its cost, and expands it again. Out of potential order a cell is often expanded
/// before its lower neighbour on one axis is final; its potential (and all downstream of it)
/// then comes from one axis alone, up to ~30 % of a step too high, which widens the band of cells
/// below the goal's key. Only large errors are reopened: small ones would cascade through
/// everything downstream. Dijkstra order needs none: its cells are final when expanded. (The
/// measurements that chose 0.1: docs/decisions/0001-planner-kernel-measurements.md.)
const REOPEN_TOL: f32 = 0.1;

/// Expansions per side and lock-step epoch of a bidirectional search: a 64th of the window's
/// cells, within `QUANTUM_MIN ..= QUANTUM`. The stop rule is checked at epoch ends, so a side
/// overshoots by half an epoch on average; at 2000² epochs below 8192 cost more in barriers than
/// they save. At 400² (2563 per epoch instead of 8192), over the bench maps of seeds 1–8:
/// bidirectional navfn 4.7 % and A* 11 % fewer expansions; at 1000² and above it is 8192.
const QUANTUM: usize = 8192;
const QUANTUM_MIN: usize = 1024;

/// Packs a meeting: sum bits (non-negative floats order like their bits) over the cell's
/// row-major index, so the smallest packed value is the best sum, ties to the lower row-major
/// index (whatever order the kernel keeps cells in).
fn pack(sum: f32, cell: usize) -> u64 {
    ((sum.to_bits() as u64) << 32) | cell as u64
}

/// What one side publishes to the other.
#[derive(Default)]
struct Side {
    /// Barriers passed.
    barrier: AtomicU64,
    /// Best meeting this side found (packed).
    best: AtomicU64,
    /// The queue ran dry: this side's field covers its whole component.
    exhausted: AtomicBool,
    /// This side's key bound at the last epoch end (f32 bits).
    bound: AtomicU32,
}

/// The state two sides share.
pub(crate) struct Meeting {
    sides: [Side; 2],
    /// A side failed (cancelled, timed out): the other stops.
    failed: AtomicBool,
}

impl Meeting {
    pub(crate) fn new() -> Self {
        let side = || Side { best: AtomicU64::new(u64::MAX), ..Side::default() };
        Self { sides: [side(), side()], failed: AtomicBool::new(false) }
    }

    /// Best meeting sum and cell, a row-major padded index (infinite sum: none).
    pub(crate) fn get(&self) -> (f32, usize) {
        let b = self.sides[0].best.load(Acquire).min(self.sides[1].best.load(Acquire));
        if b == u64::MAX {
            return (f32::INFINITY, 0);
        }
        (f32::from_bits((b >> 32) as u32), (b & 0xffff_ffff) as usize)
    }

    /// Passes barrier `k` as side `me`; false when the other side failed.
    fn barrier(&self, me: usize, k: u64) -> bool {
        self.sides[me].barrier.store(k, Release);
        let other = &self.sides[1 - me];
        let mut spins = 0u32;
        while other.barrier.load(Acquire) < k {
            if self.failed.load(Relaxed) {
                return false;
            }
            spins += 1;
            if spins < 2000 {
                std::hint::spin_loop();
            } else {
                std::thread::yield_now();
            }
        }
        true
    }
}

/// The other side of a bidirectional search: which side this is, the other's field (read only),
/// its seed, and the shared state.
pub(crate) struct Other<'a> {
    pub me: usize,
    pub pot: &'a [AtomicU32],
    pub touched: &'a [AtomicU8],
    pub seed: usize,
    pub meeting: &'a Meeting,
}

impl Other<'_> {
    /// The end of an epoch at key bound `bound`: wait, check this epoch's expanded cells against
    /// the other field, wait, and decide (identically on both sides) whether to stop.
    #[allow(clippy::too_many_arguments)]
    fn sync(
        &self,
        k: u64,
        lay: &Layout,
        pot: &[AtomicU32],
        closed: &mut Vec<u32>,
        exhausted: bool,
        bound: f32,
    ) -> bool {
        let m = self.meeting;
        let mine = &m.sides[self.me];
        if !m.barrier(self.me, 2 * k + 1) {
            return true;
        }
        // The other side waits at the next barrier: its field is still.
        let mut best = mine.best.load(Relaxed);
        for &x in closed.iter() {
            let x = x as usize;
            if self.touched[x >> TOUCH_SHIFT].load(Relaxed) != 0 {
                let o = value(self.pot[x].load(Relaxed));
                if o.is_finite() {
                    best = best.min(pack(value(pot[x].load(Relaxed)) + o, lay.row_major(x)));
                }
            }
        }
        closed.clear();
        if exhausted {
            // The whole component is expanded: the other seed's potential is exact.
            let at = value(pot[self.seed].load(Relaxed));
            if at.is_finite() {
                best = best.min(pack(at, lay.row_major(self.seed)));
            }
        }
        // Written between the barriers, read after the second: the other side cannot write them
        // again before this side has decided and reached the next epoch's first barrier.
        mine.best.store(best, Relaxed);
        mine.exhausted.store(exhausted, Relaxed);
        mine.bound.store(bound.to_bits(), Relaxed);
        if !m.barrier(self.me, 2 * k + 2) {
            return true;
        }
        // The same decision on both sides.
        let other = &m.sides[1 - self.me];
        let bounds = f32::from_bits(mine.bound.load(Relaxed)) + f32::from_bits(other.bound.load(Relaxed));
        exhausted || other.exhausted.load(Relaxed) || bounds >= m.get().0
    }
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum End {
    /// The target was expanded (single-sided).
    Reached,
    /// The queue ran dry.
    Exhausted,
    /// Bidirectional: the two key bounds add up to the best meeting sum, a side ran dry, or the
    /// other side failed.
    Met,
}

/// Splits a field into the shared parts and the queue, for one side of a search.
pub(crate) fn split(f: &mut Field) -> (&[AtomicU32], &[AtomicU8], &mut Queue) {
    (&f.pot, &f.touched, &mut f.queue)
}

/// Grows the field from `seed` (potential 0) until `target` is expanded (`usize::MAX`: none),
/// the queue is dry, or — with `other` — the meeting rule stops it. Returns how it ended and the
/// number of expansions.
#[allow(clippy::too_many_arguments)]
pub(crate) fn run(
    t: &Terrain,
    pot: &[AtomicU32],
    touched: &[AtomicU8],
    q: &mut Queue,
    seed: usize,
    target: usize,
    heur: Heuristic,
    other: Option<&Other>,
    cancel: &CancelToken,
) -> Result<(End, usize), PlanError> {
    /// Marks the search failed if this side panics, so the other side leaves its barrier (and
    /// the panic reaches the caller) instead of waiting for this side for ever.
    struct FailOnPanic<'a>(Option<&'a Meeting>);
    impl Drop for FailOnPanic<'_> {
        fn drop(&mut self) {
            if let Some(m) = self.0.filter(|_| std::thread::panicking()) {
                m.failed.store(true, Relaxed);
            }
        }
    }
    let _guard = FailOnPanic(other.map(|o| o.meeting));
    let r = match (heur, other.is_some(), t.quadratic) {
        (Heuristic::None, false, true) => {
            kernel::<0, false, true>(t, pot, touched, q, seed, target, heur, other, cancel)
        }
        (Heuristic::None, false, false) => {
            kernel::<0, false, false>(t, pot, touched, q, seed, target, heur, other, cancel)
        }
        (Heuristic::None, true, true) => kernel::<0, true, true>(t, pot, touched, q, seed, target, heur, other, cancel),
        (Heuristic::None, true, false) => {
            kernel::<0, true, false>(t, pot, touched, q, seed, target, heur, other, cancel)
        }
        (Heuristic::Toward { .. }, b, true) => {
            if b {
                kernel::<1, true, true>(t, pot, touched, q, seed, target, heur, other, cancel)
            } else {
                kernel::<1, false, true>(t, pot, touched, q, seed, target, heur, other, cancel)
            }
        }
        (Heuristic::Toward { .. }, b, false) => {
            if b {
                kernel::<1, true, false>(t, pot, touched, q, seed, target, heur, other, cancel)
            } else {
                kernel::<1, false, false>(t, pot, touched, q, seed, target, heur, other, cancel)
            }
        }
        (Heuristic::Balanced { .. }, b, true) => {
            if b {
                kernel::<2, true, true>(t, pot, touched, q, seed, target, heur, other, cancel)
            } else {
                kernel::<2, false, true>(t, pot, touched, q, seed, target, heur, other, cancel)
            }
        }
        (Heuristic::Balanced { .. }, b, false) => {
            if b {
                kernel::<2, true, false>(t, pot, touched, q, seed, target, heur, other, cancel)
            } else {
                kernel::<2, false, false>(t, pot, touched, q, seed, target, heur, other, cancel)
            }
        }
    };
    if r.is_err() {
        if let Some(o) = other {
            o.meeting.failed.store(true, Relaxed);
        }
    }
    r
}

/// `at` for an index of an interior cell or of a cell next to one.
macro_rules! unsafe_at {
    ($s:expr, $i:expr) => {
        // SAFETY: the kernel only indexes interior cells (the seed, or cells whose terrain is
        // passable: the padded border is asserted blocked, and the seed interior, at its start)
        // and the cells around them (reads two cells away are clamped into the buffers), all
        // inside the padded grid whose buffers are asserted to be the layout's length.
        unsafe { at($s, $i) }
    };
}

/// Unchecked element access for the kernel's neighbour reads: ~7 % less CPU time per expansion
/// than checked indexing (2000² bench map).
///
/// # Safety
/// `i < s.len()`.
#[inline(always)]
unsafe fn at<T>(s: &[T], i: usize) -> &T {
    debug_assert!(i < s.len());
    // SAFETY: the caller guarantees the bound.
    unsafe { s.get_unchecked(i) }
}

/// `a.map(f)`, unrolled (`array::map` leaves a loop here).
#[inline(always)]
fn map4<T: Copy, U>(a: [T; 4], f: impl Fn(T) -> U) -> [U; 4] {
    [f(a[0]), f(a[1]), f(a[2]), f(a[3])]
}

#[inline(always)]
fn dist(x: f32, y: f32, p: (f32, f32)) -> f32 {
    ((x - p.0) * (x - p.0) + (y - p.1) * (y - p.1)).sqrt()
}

#[allow(clippy::too_many_arguments)]
#[inline(never)]
fn kernel<const H: u8, const BI: bool, const QUAD: bool>(
    t: &Terrain,
    pot: &[AtomicU32],
    touched: &[AtomicU8],
    q: &mut Queue,
    seed: usize,
    target: usize,
    heur: Heuristic,
    other: Option<&Other>,
    cancel: &CancelToken,
) -> Result<(End, usize), PlanError> {
    let lay = t.layout;
    let inv_width = 1.0 / t.width;
    let (to, from, scale) = match heur {
        Heuristic::None => ((0.0, 0.0), (0.0, 0.0), 0.0),
        Heuristic::Toward { to, scale } => (to, (0.0, 0.0), scale),
        Heuristic::Balanced { to, from, scale } => (to, from, 0.5 * scale),
    };
    let h_of = |x: f32, y: f32| -> f32 {
        match H {
            1 => scale * dist(x, y, to),
            2 => scale * (dist(x, y, to) - dist(x, y, from)),
            _ => 0.0,
        }
    };
    // Strip of index i as the high half of i · ⌈2⁶⁴ / stride⌉: exact for i and stride below 2³²
    // (the error i · (⌈2⁶⁴ / stride⌉ · stride − 2⁶⁴) / 2⁶⁴ stays under one stride-th), and one
    // multiplication.
    let stride = lay.stride;
    let strip_magic = (u64::MAX / stride as u64).wrapping_add(1);
    let xy = |i: usize| -> (f32, f32) {
        let strip = ((i as u128 * strip_magic as u128) >> 64) as usize;
        ((strip * 8 + (i & 7)) as f32, ((i - strip * stride) >> 3) as f32)
    };
    // Crossing a strip edge sideways: the same row of the next strip is `stride − 7` on.
    let jump = stride - 8;
    let heur_range = if H == 0 { 0.0 } else { 2.0 * scale.abs() };
    let ring = (((t.max_step + heur_range) * inv_width).ceil() as usize + 4).next_power_of_two();
    let mask = ring - 1;
    if q.buckets.len() < ring {
        q.buckets.resize_with(ring, Vec::new);
    }
    q.buckets.iter_mut().for_each(Vec::clear);
    let cells = t.cells;
    // (cost, 1 / cost) of each terrain value: one load per neighbour.
    let costs: [[f32; 2]; 256] = std::array::from_fn(|c| [t.lut[c], t.inv_lut[c]]);
    let lut = &t.lut;
    q.closed.clear();
    let quantum = (lay.len / 64).clamp(QUANTUM_MIN, QUANTUM);
    let mut epochs = 0u64;

    // Every index the loop touches is within a cell of an interior cell (the seed, or one whose
    // terrain is passable: the border is lethal), so within the padded grid; the far cells two
    // away are clamped into the buffers.
    assert!(cells.len() <= u32::MAX as usize, "queue entries and xy hold 32-bit cell indices");
    let (pw, ph) = (lay.pw, lay.ph);
    let (x0, y0) = lay.xy(seed);
    assert!(cells.len() == lay.len && pot.len() == lay.len && pw >= 3 && ph >= 3, "wavefront buffers out of shape");
    assert!(x0 >= 1 && y0 >= 1 && x0 < pw - 1 && y0 < ph - 1, "seed on the padding");
    assert!(touched.len() > (lay.len - 1) >> TOUCH_SHIFT, "touched flags short of the grid");
    let blocked = |x: usize, y: usize| lut[cells[lay.index(x, y)] as usize] == f32::INFINITY;
    assert!(
        (0..pw).all(|x| blocked(x, 0) && blocked(x, ph - 1)) && (0..ph).all(|y| blocked(0, y) && blocked(pw - 1, y)),
        "the padded border must be impassable"
    );
    pot[seed].store(0, Relaxed);
    touched[seed >> TOUCH_SHIFT].store(1, Relaxed);
    let seed_key = if H == 0 {
        0.0
    } else {
        let (x, y) = xy(seed);
        h_of(x, y)
    };
    let mut cur = (seed_key.max(0.0) * inv_width) as usize;
    q.buckets[cur & mask].push(seed as u64);
    let mut queued = 1usize;
    let mut expanded = 0usize;
    // Expansions since the last epoch end.
    let mut since = 0usize;
    let mut head = 0usize;
    let end = loop {
        let bucket = &mut q.buckets[cur & mask];
        let Some(&e) = bucket.get(head) else {
            bucket.clear();
            head = 0;
            if queued == 0 && !BI {
                break End::Exhausted;
            }
            cur += 1;
            if let Some(o) = other.filter(|_| queued == 0 || since >= quantum) {
                // A dry side keeps passing the barriers until the other agrees to stop. Every
                // bucket below `cur` is expanded: keys below `cur · width` are final.
                since = 0;
                epochs += 1;
                if o.sync(epochs, &lay, pot, &mut q.closed, queued == 0, cur as f32 * t.width) {
                    break if queued == 0 { End::Exhausted } else { End::Met };
                }
            }
            continue;
        };
        head += 1;
        queued -= 1;
        let n = (e & 0xffff_ffff) as usize;
        let pb = (e >> 32) as u32;
        if unsafe_at!(pot, n).load(Relaxed) != pb {
            continue; // lowered since it was pushed
        }
        let p = f32::from_bits(pb);
        unsafe_at!(pot, n).store(pb | CLOSED, Relaxed);
        expanded += 1;
        since += 1;
        if expanded & 8191 == 0 {
            // The touched flags already say what the next reset must clear.
            cancel.check()?;
        }
        if !BI && n == target {
            break End::Reached;
        }
        if BI {
            q.closed.push(n as u32);
        }
        let (x, y) = if H == 0 { (0.0, 0.0) } else { xy(n) };
        // The neighbours (west, east, north, south) and the diagonals ([`Layout`]: across a strip
        // edge sideways the step is `jump + 1`).
        let lx = n & 7;
        let edge = |at: bool| (at as usize).wrapping_neg() & jump;
        let (w, e) = (1 + edge(lx == 0), 1 + edge(lx == 7));
        let ms = [n - w, n + e, n - 8, n + 8];
        let diag = [n - 8 - w, n - 8 + e, n + 8 - w, n + 8 + e];
        let ld = |i: usize| unsafe_at!(pot, i).load(Relaxed);
        // The far cell of each neighbour's pair on n's axis. In Dijkstra order (no heuristic)
        // it is not needed: a far cell below n was expanded before n and updated the neighbour
        // with the pair's minimum then, the perpendicular pair being final by the time the later
        // of the two axes' minima is expanded; so n's own potential stands in (navfn's update of
        // a cell from the last of its lower neighbours; ~13 % less CPU time per expansion, the
        // potentials equal up to the rounding of the polynomial's step at d = 1). With a
        // heuristic, cells are expanded out of potential order and the pair's minimum is read
        // (clamped into the buffers: a far cell off the grid is read only for a neighbour on the
        // padding, whose candidate is infinite whatever it holds).
        let far = if H == 0 {
            [pb; 4]
        } else {
            let (w2, e2) = (2 + edge(lx < 2), 2 + edge(lx > 5));
            map4([n.saturating_sub(w2), (n + e2).min(lay.len - 1), n.saturating_sub(16), (n + 16).min(lay.len - 1)], ld)
        };
        let st = &Stencil {
            tol: REOPEN_TOL,
            p,
            pm: map4(ms, ld),
            far,
            diag: map4(diag, ld),
            h: map4(ms, |m| costs[*unsafe_at!(cells, m) as usize]),
        };
        let r = if H == 0 { relax4::<QUAD, false>(st) } else { relax4::<QUAD, true>(st) };
        // Unchanged where not lowered (closed — in A*, not by REOPEN_TOL —, blocked, or not
        // better): no branch per neighbour. A lowered closed cell is stored open: reopened.
        for (&m, &b) in ms.iter().zip(&r.store) {
            unsafe_at!(pot, m).store(b, Relaxed);
        }
        let (d_to, d_from) = match H {
            0 => ([0.0; 4], [0.0; 4]),
            1 => (dist4(x, y, to), [0.0; 4]),
            _ => (dist4(x, y, to), dist4(x, y, from)),
        };
        let mut lowered = r.lowered;
        while lowered != 0 {
            // (A lane of four: `& 3` lets the lane reads go unchecked.)
            let j = lowered.trailing_zeros() as usize & 3;
            lowered &= lowered - 1;
            let (m, np) = (ms[j], r.np[j]);
            // Every search flags what it lowers: the next reset clears those runs only. (Neighbours
            // not lowered were written back unchanged.)
            // SAFETY: m is a cell of the grid, and the flags cover every cell's run (asserted).
            unsafe { touched.get_unchecked(m >> TOUCH_SHIFT) }.store(1, Relaxed);
            let key = match H {
                0 => np,
                1 => np + scale * d_to[j],
                _ => np + scale * (d_to[j] - d_from[j]),
            };
            // A lowered candidate is finite, and potentials stay far below 2⁶³ bucket widths.
            let k = (key * inv_width).clamp(-1e18, 1e18);
            // SAFETY: k is finite and within i64 (clamped above).
            let k = (unsafe { k.to_int_unchecked::<i64>() }).max(cur as i64) as usize;
            // SAFETY: the ring has `mask + 1` buckets (resized above).
            unsafe { q.buckets.get_unchecked_mut(k & mask) }.push(((np.to_bits() as u64) << 32) | m as u64);
            queued += 1;
        }
    };
    Ok((end, expanded))
}
