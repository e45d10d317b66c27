//! Disk-disk forces over the Verlet half list, on one thread or several, with the same bits.
//!
//! The rows are cut into spans of whole blocks ([`span_rows`], fixed by the disk count, never
//! by the thread count). A disk's force is summed in one order: its weight, then the pairs
//! from earlier spans where it is the second disk (by increasing first disk), then the span's
//! own partial, which starts from zero and takes the pairs inside the span (in row order) and
//! the disk's own row sum. One thread keeps the partial of the current span in a small local
//! array and scatters the pairs that leave the span straight onto their second disk (Newton's
//! third law). Several threads own whole spans: they keep the partials in a per-disk buffer and
//! write only the pairs that leave their span (the list's crossings, numbered at each rebuild)
//! to a buffer of crossings, which every disk then gathers over their transpose
//! ([`PairList::below`]) before adding its partial.
//! Both paths therefore add the same numbers in the same order, and the threaded path buffers
//! only the few pairs that cross a span. The energy dissipated is summed per block of
//! [`BLOCK_ROWS`] rows and the blocks in order, and finished contacts are logged in row order,
//! so nothing depends on the thread count.

use crate::body::{DiskSet, Packed, Wrench};
use crate::broad_phase::BroadPhase;
use crate::contact::{Body, CompletedContact, Extra, History, PairList, PairState};
use crate::contact_law::NormalLaw;
use crate::energy::Dissipation;
use crate::narrow_phase::{Coefficients, Kinematics, book_separation, resolve};
use crate::parallel::{Parallel, split_rows};
use rayon::prelude::*;
use std::ops::Range;

/// Rows per block of the fixed partition: the unit of the dissipation sums.
pub const BLOCK_ROWS: usize = 64;

/// Spans the rows are cut into (fewer for small sets: a span has at least one block). Sixteen
/// keep two or three threads within a span of equal work, and a span long enough that few of
/// its pairs (those to the next cell rows, a cell row's disks ahead) leave it.
const SPANS: usize = 16;

/// Rows per span of `n` disks: whole blocks, the unit of the split between threads and of the
/// partial sums (the same for every thread count).
pub fn span_rows(n: usize) -> usize {
    BLOCK_ROWS * n.div_ceil(BLOCK_ROWS * SPANS).max(1)
}

/// The geometry of a listed pair and its effective mass.
#[derive(Clone, Copy)]
struct Geometry {
    j: usize,
    dx: f64,
    dy: f64,
    rsum: f64,
    r2: f64,
    r: f64,
    inv_r: f64,
    m_eff: f64,
}

impl Geometry {
    #[inline(always)]
    fn of(a: &Packed, packed: &[Packed], nj: &[u32], k: usize) -> Self {
        let j = nj[k] as usize;
        let b = &packed[j];
        let (dx, dy) = (a.x - b.x, a.y - b.y);
        let r2 = dx * dx + dy * dy;
        let rsum = a.radius + b.radius;
        // Only pairs in contact need the square root (a pair that just separated takes it in
        // the separation branch).
        let r = if r2 < rsum * rsum { r2.sqrt() } else { 0.0 };
        Geometry {
            j,
            dx,
            dy,
            rsum,
            r2,
            r,
            inv_r: 1.0 / r,
            m_eff: 1.0 / (a.inv_mass + b.inv_mass),
        }
    }
}

/// Where a sweep puts the pair forces it computes.
trait Sink {
    /// A span of rows `rows` begins: its partials start from zero.
    fn begin(&mut self, rows: Range<usize>);
    /// The next pair (first disk `i`, second `j`) is in contact: force `(fx, fy)` on `i`,
    /// torque `tj` on `j`.
    fn pair(&mut self, j: usize, fx: f64, fy: f64, tj: f64);
    /// The next pair (second disk `j`) is not in contact.
    fn idle(&mut self, j: usize);
    /// The sums of row `i` (a row with at least one pair): force and torque on `i`.
    fn row(&mut self, i: usize, sum: [f64; 3]);
    /// The span ends.
    fn end(&mut self);
}

/// Add a pair's reaction on its second disk to `f`.
#[inline(always)]
fn react(f: &mut [f64; 3], fx: f64, fy: f64, tj: f64) {
    f[0] -= fx;
    f[1] -= fy;
    f[2] += tj;
}

/// Add a row's sums to `f`.
#[inline(always)]
fn add(f: &mut [f64; 3], sum: [f64; 3]) {
    f[0] += sum[0];
    f[1] += sum[1];
    f[2] += sum[2];
}

/// One thread: the span's partials in a local array, the pairs that leave the span straight
/// onto the disks' forces; the partials are added when the span ends.
struct Scatter<'a> {
    force: &'a mut [Wrench],
    partial: &'a mut Vec<[f64; 3]>,
    rows: Range<usize>,
}

impl Sink for Scatter<'_> {
    #[inline(always)]
    fn begin(&mut self, rows: Range<usize>) {
        self.partial.clear();
        self.partial.resize(rows.len(), [0.0; 3]);
        self.rows = rows;
    }
    #[inline(always)]
    fn pair(&mut self, j: usize, fx: f64, fy: f64, tj: f64) {
        if j < self.rows.end {
            react(&mut self.partial[j - self.rows.start], fx, fy, tj);
        } else {
            react(&mut self.force[j].0, fx, fy, tj);
        }
    }
    #[inline(always)]
    fn idle(&mut self, _: usize) {}
    #[inline(always)]
    fn row(&mut self, i: usize, sum: [f64; 3]) {
        add(&mut self.partial[i - self.rows.start], sum);
    }
    #[inline(always)]
    fn end(&mut self) {
        for (f, p) in self.force[self.rows.clone()]
            .iter_mut()
            .zip(self.partial.iter())
        {
            add(&mut f.0, *p);
        }
    }
}

/// Several threads: the partials in this thread's rows of a per-disk buffer, the pairs that
/// leave the span (this thread's crossings, met in their numbering's order) in a buffer of
/// crossings.
struct Buffer<'a> {
    crossing: &'a mut [[f64; 3]],
    next: usize,
    partial: &'a mut [[f64; 3]],
    i0: usize,
    end: usize,
}

impl Buffer<'_> {
    #[inline(always)]
    fn cross(&mut self, value: [f64; 3]) {
        self.crossing[self.next] = value;
        self.next += 1;
    }
}

impl Sink for Buffer<'_> {
    #[inline(always)]
    fn begin(&mut self, rows: Range<usize>) {
        self.partial[rows.start - self.i0..rows.end - self.i0].fill([0.0; 3]);
        self.end = rows.end;
    }
    #[inline(always)]
    fn pair(&mut self, j: usize, fx: f64, fy: f64, tj: f64) {
        if j < self.end {
            react(&mut self.partial[j - self.i0], fx, fy, tj);
        } else {
            // The torque is stored negated and subtracted at the gather: `a - (-t)` is `a + t`
            // to the bit, and an idle pair's `+0.0` then leaves the sum as it is, signed zeros
            // too.
            self.cross([fx, fy, -tj]);
        }
    }
    #[inline(always)]
    fn idle(&mut self, j: usize) {
        if j >= self.end {
            self.cross([0.0; 3]);
        }
    }
    #[inline(always)]
    fn row(&mut self, i: usize, sum: [f64; 3]) {
        add(&mut self.partial[i - self.i0], sum);
    }
    #[inline(always)]
    fn end(&mut self) {}
}

/// The read-only inputs of a sweep.
struct Sweep<'a, L> {
    law: &'a L,
    c: &'a Coefficients,
    packed: &'a [Packed],
    id: &'a [u32],
    start: &'a [u32],
    nj: &'a [u32],
    dt: f64,
    time: f64,
}

/// This thread's share of the mutable pair state: pairs `k0..` of rows `rows`, the dissipation
/// of their blocks, the contacts that end.
struct Share<'a> {
    rows: Range<usize>,
    k0: usize,
    state: &'a mut [PairState],
    extra: &'a mut [Extra],
    dissipation: &'a mut [Dissipation],
    completed: Vec<CompletedContact>,
}

impl<L: NormalLaw> Sweep<'_, L> {
    /// Forces of the pairs of `share.rows` (whole spans of `span` rows) into `sink`.
    #[inline(always)]
    fn run<const ROLL: bool, const EXTRA: bool, S: Sink>(
        &self,
        share: &mut Share,
        span: usize,
        sink: &mut S,
    ) {
        for lo in share.rows.clone().step_by(span) {
            let rows = lo..(lo + span).min(share.rows.end);
            sink.begin(rows.clone());
            self.run_span::<ROLL, EXTRA, S>(share, rows, sink);
            sink.end();
        }
    }

    /// A listed pair's contact has just ended: book its last energies, log it, reset its
    /// state. Rare (a few pairs per thousand steps), so kept out of the sweep's loop, whose
    /// registers it would otherwise share.
    #[cold]
    #[inline(never)]
    #[allow(clippy::too_many_arguments)]
    fn separate<const ROLL: bool>(
        &self,
        (a, b): (&Packed, &Packed),
        [dx, dy, r2, rsum]: [f64; 4],
        m_eff: f64,
        (id_a, id_b): (u32, u32),
        st: &mut PairState,
        ex: &mut Extra,
        acc: &mut Dissipation,
        completed: &mut Vec<CompletedContact>,
    ) {
        let inv_r = 1.0 / r2.sqrt();
        let h = History {
            spring: st.spring,
            dashpot_n: st.dashpot,
            extra: *ex,
        };
        let (nx, ny) = (dx * inv_r, dy * inv_r);
        let (dvx, dvy) = (a.vx - b.vx, a.vy - b.vy);
        let vn = dvx * nx + dvy * ny;
        let vt = dvy * nx - dvx * ny - (a.radius * a.omega + b.radius * b.omega);
        let r_eff = a.radius * b.radius / rsum;
        let vel = [vn, vt, a.omega - b.omega];
        book_separation::<L, ROLL>(self.law, self.c, &h, m_eff, r_eff, vel, self.dt, acc);
        completed.push(CompletedContact::new(
            Body::Disk(id_a),
            Body::Disk(id_b),
            &st.track,
            self.time,
        ));
        *st = PairState::IDLE;
        *ex = Extra::default();
    }

    /// Forces of the pairs of `rows` (whole blocks of `share`) into `sink`.
    #[inline(always)]
    fn run_span<const ROLL: bool, const EXTRA: bool, S: Sink>(
        &self,
        share: &mut Share,
        rows: Range<usize>,
        sink: &mut S,
    ) {
        let (law, c, packed, nj) = (self.law, self.c, self.packed, self.nj);
        let (dt, time) = (self.dt, self.time);
        let extra_on = EXTRA || ROLL;
        debug_assert_eq!(extra_on, ROLL || c.ct_ratio > 0.0);
        let k0 = share.k0;
        let mut none = Extra::default();
        let first_block = share.rows.start / BLOCK_ROWS;
        for block in rows.clone().step_by(BLOCK_ROWS) {
            let b = block / BLOCK_ROWS - first_block;
            let mut acc = Dissipation::default();
            for i in block..(block + BLOCK_ROWS).min(rows.end) {
                let (lo, hi) = (self.start[i] as usize, self.start[i + 1] as usize);
                if lo == hi {
                    continue;
                }
                let a = packed[i];
                let (mut fxi, mut fyi, mut ti) = (0.0, 0.0, 0.0);
                // Software pipelining: the square root and divisions of the next pair are
                // issued before this pair's physics, which hides their latency.
                let mut next = Geometry::of(&a, packed, nj, lo);
                for k in lo..hi {
                    let g = next;
                    if k + 1 < hi {
                        next = Geometry::of(&a, packed, nj, k + 1);
                    }
                    let Geometry {
                        j,
                        dx,
                        dy,
                        rsum,
                        r2,
                        r,
                        inv_r,
                        m_eff,
                    } = g;
                    let b = &packed[j];
                    let st = &mut share.state[k - k0];
                    let ex = if extra_on {
                        &mut share.extra[k - k0]
                    } else {
                        &mut none
                    };
                    if r2 >= rsum * rsum {
                        sink.idle(j);
                        if st.active() {
                            let ended = (self.id[i], self.id[j]);
                            self.separate::<ROLL>(
                                (&a, b),
                                [dx, dy, r2, rsum],
                                m_eff,
                                ended,
                                st,
                                ex,
                                &mut acc,
                                &mut share.completed,
                            );
                        }
                        continue;
                    }
                    let (nx, ny) = (dx * inv_r, dy * inv_r);
                    let (dvx, dvy) = (a.vx - b.vx, a.vy - b.vy);
                    let kin = Kinematics {
                        overlap: rsum - r,
                        vn: dvx * nx + dvy * ny,
                        vt: dvy * nx - dvx * ny - (a.radius * a.omega + b.radius * b.omega),
                        wr: a.omega - b.omega,
                        m_eff,
                        r_eff: a.radius * b.radius / rsum,
                        roll_inertia: if ROLL {
                            1.0 / (a.inv_roll_inertia() + b.inv_roll_inertia())
                        } else {
                            0.0
                        },
                    };
                    let mut h = History {
                        spring: st.spring,
                        dashpot_n: st.dashpot,
                        extra: if extra_on { *ex } else { Extra::default() },
                    };
                    let (fnormal, ft, moment) =
                        resolve::<L, ROLL>(law, c, &kin, &mut h, dt, &mut acc);
                    st.spring = h.spring;
                    st.dashpot = h.dashpot_n;
                    if extra_on {
                        *ex = h.extra;
                    }
                    st.track.update(time, kin.overlap, fnormal);
                    let fxk = fnormal * nx - ft * ny;
                    let fyk = fnormal * ny + ft * nx;
                    fxi += fxk;
                    fyi += fyk;
                    ti += -a.radius * ft + moment;
                    sink.pair(j, fxk, fyk, -b.radius * ft - moment);
                }
                sink.row(i, [fxi, fyi, ti]);
            }
            share.dissipation[b] = acc;
        }
    }
}

/// Scratch of the sweeps: one thread's span partials; the threaded path's forces per crossing
/// (pair that leaves its span) and per disk; per-block dissipation.
#[derive(Debug, Clone, Default)]
pub struct PairScratch {
    partial: Vec<[f64; 3]>,
    crossing: Vec<[f64; 3]>,
    row: Vec<[f64; 3]>,
    dissipation: Vec<Dissipation>,
}

impl PairScratch {
    /// Heap bytes.
    pub fn bytes(&self) -> usize {
        24 * (self.partial.capacity() + self.crossing.capacity() + self.row.capacity())
            + std::mem::size_of::<Dissipation>() * self.dissipation.capacity()
    }
}

/// `v` at length `len`, grown to exactly that capacity if it must grow (the contents are
/// stale: the sweep writes every slot).
fn resize_exact(v: &mut Vec<[f64; 3]>, len: usize) {
    v.reserve_exact(len.saturating_sub(v.len()));
    v.resize(len, [0.0; 3]);
}

/// Threads the pair sweep of `n` disks uses on `par`: no more than there are spans.
pub fn threads_for(par: &Parallel, n: usize) -> usize {
    par.threads_for(n).min(n.div_ceil(span_rows(n)))
}

/// Disk-disk forces over the half list, added to `disks.force` (which holds the weights);
/// the dissipated energy is added to `d`, the contacts that end to `completed`. `EXTRA` must
/// be `ROLL || c.ct_ratio > 0`. The result is the same to the bit for every thread count of
/// `par`.
#[allow(clippy::too_many_arguments)]
pub fn pair_forces<L: NormalLaw, const ROLL: bool, const EXTRA: bool>(
    law: &L,
    c: &Coefficients,
    disks: &mut DiskSet,
    bp: &mut BroadPhase,
    par: &Parallel,
    scratch: &mut PairScratch,
    dt: f64,
    time: f64,
    d: &mut Dissipation,
    completed: &mut Vec<CompletedContact>,
) {
    let n = disks.len();
    let DiskSet {
        packed, force, id, ..
    } = disks;
    let PairList {
        start,
        j: nj,
        state,
        extra,
        below_start,
        cross_start,
        below,
    } = &mut bp.pairs;
    let sweep = Sweep {
        law,
        c,
        packed: &packed[..n],
        id,
        start: &start[..n + 1],
        nj,
        dt,
        time,
    };
    let blocks = n.div_ceil(BLOCK_ROWS);
    scratch.dissipation.clear();
    scratch.dissipation.resize(blocks, Dissipation::default());
    let span = span_rows(n);
    let threads = threads_for(par, n);
    if threads <= 1 {
        let mut share = Share {
            rows: 0..n,
            k0: 0,
            state,
            extra,
            dissipation: &mut scratch.dissipation,
            completed: std::mem::take(completed),
        };
        let mut sink = Scatter {
            force,
            partial: &mut scratch.partial,
            rows: 0..0,
        };
        sweep.run::<ROLL, EXTRA, _>(&mut share, span, &mut sink);
        *completed = share.completed;
    } else {
        let m = below.len();
        resize_exact(&mut scratch.crossing, m);
        resize_exact(&mut scratch.row, n);
        // Split every array at the same row boundaries (whole spans, balanced by pairs).
        let bounds = split_rows(sweep.start, span, threads);
        let mut shares = Vec::with_capacity(threads);
        let extra_on = !extra.is_empty();
        let (mut st, mut ex, mut ds) =
            (&mut state[..], &mut extra[..], &mut scratch.dissipation[..]);
        let (mut pf, mut rf) = (&mut scratch.crossing[..m], &mut scratch.row[..n]);
        for w in bounds.windows(2) {
            let (r0, r1) = (w[0], w[1]);
            let (k0, k1) = (sweep.start[r0] as usize, sweep.start[r1] as usize);
            let (a, rest) = std::mem::take(&mut st).split_at_mut(k1 - k0);
            st = rest;
            let (e, rest) = if !extra_on {
                (&mut [][..], std::mem::take(&mut ex))
            } else {
                std::mem::take(&mut ex).split_at_mut(k1 - k0)
            };
            ex = rest;
            let (dd, rest) = std::mem::take(&mut ds).split_at_mut((r1 - r0).div_ceil(BLOCK_ROWS));
            ds = rest;
            let crossings = (cross_start[r1.div_ceil(span)] - cross_start[r0 / span]) as usize;
            let (p, rest) = std::mem::take(&mut pf).split_at_mut(crossings);
            pf = rest;
            let (r, rest) = std::mem::take(&mut rf).split_at_mut(r1 - r0);
            rf = rest;
            shares.push((
                Share {
                    rows: r0..r1,
                    k0,
                    state: a,
                    extra: e,
                    dissipation: dd,
                    completed: Vec::new(),
                },
                Buffer {
                    crossing: p,
                    next: 0,
                    partial: r,
                    i0: r0,
                    end: r0,
                },
            ));
        }
        par.run(|| {
            shares
                .par_iter_mut()
                .for_each(|(share, sink)| sweep.run::<ROLL, EXTRA, _>(share, span, sink))
        });
        for (share, _) in &mut shares {
            completed.append(&mut share.completed);
        }
        drop(shares);
        // Gather: every disk sums what the one-thread sweep would have scattered onto it from
        // earlier spans (the crossings where it is second, in order), then its partial.
        let (pf, rf) = (&scratch.crossing[..], &scratch.row[..]);
        let (bs, bl) = (&below_start[..], &below[..]);
        let chunk = n.div_ceil(threads);
        par.run(|| {
            force[..n]
                .par_chunks_mut(chunk)
                .enumerate()
                .for_each(|(c, fs)| {
                    for (o, f) in fs.iter_mut().enumerate() {
                        let i = c * chunk + o;
                        let f = &mut f.0;
                        for &c in &bl[bs[i] as usize..bs[i + 1] as usize] {
                            let p = pf[c as usize];
                            f[0] -= p[0];
                            f[1] -= p[1];
                            f[2] -= p[2];
                        }
                        add(f, rf[i]);
                    }
                })
        });
    }
    for b in &scratch.dissipation {
        d.add(b);
    }
}
