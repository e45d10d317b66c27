//! Persistent contact state: what a contact remembers from one step to the next (springs, last
//! dashpot forces, bookkeeping), for disk pairs ([`PairList`], parallel to the Verlet list) and
//! for disk-boundary contacts ([`BoundaryContact`]), and the record of a contact that ended.
//!
//! Both phases use it and neither owns it: the broad phase rebuilds the list and carries every
//! contact's state over by its scene-index key ([`PairList::carry_over`]); the narrow phase
//! updates the state each step.

use crate::boundary::Feature;
use serde::{Deserialize, Serialize};

/// Bookkeeping of a contact, for reports: when it began and its peaks (single precision: a
/// report, not state the motion uses).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Track {
    /// Time the contact began, s; NaN while there is no contact.
    pub since: f64,
    /// Largest overlap so far, m.
    pub max_overlap: f32,
    /// Largest normal force so far, N.
    pub max_force: f32,
}

impl Track {
    /// No contact.
    pub const IDLE: Track = Track {
        since: f64::NAN,
        max_overlap: 0.0,
        max_force: 0.0,
    };

    /// Whether there is a contact.
    #[inline]
    pub fn active(&self) -> bool {
        !self.since.is_nan()
    }

    /// Update with this step's overlap and normal force (a contact begins at `time` if there
    /// was none).
    #[inline(always)]
    pub fn update(&mut self, time: f64, overlap: f64, force: f64) {
        if self.active() {
            self.max_overlap = self.max_overlap.max(overlap as f32);
            self.max_force = self.max_force.max(force as f32);
        } else {
            *self = Track {
                since: time,
                max_overlap: overlap as f32,
                max_force: force as f32,
            };
        }
    }
}

/// A listed pair's history and bookkeeping, together in 32 bytes so one cache line serves two
/// pairs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PairState {
    /// Tangential spring displacement `s` (contact history), m.
    pub spring: f64,
    /// Normal dashpot force at the last step, N (for the trapezoidal energy booking).
    pub dashpot: f64,
    /// Bookkeeping.
    pub track: Track,
}

impl PairState {
    /// A pair not in contact.
    pub const IDLE: PairState = PairState {
        spring: 0.0,
        dashpot: 0.0,
        track: Track::IDLE,
    };

    /// Whether the pair is in contact.
    #[inline]
    pub fn active(&self) -> bool {
        self.track.active()
    }
}

/// History a contact keeps besides the tangential spring when rolling resistance or the
/// tangential dashpot is on.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Extra {
    /// Rolling spring angle, rad.
    pub roll: f64,
    /// Tangential dashpot force at the last step, N.
    pub dashpot_t: f64,
    /// Rolling dashpot moment at the last step, N m.
    pub dashpot_r: f64,
}

/// The history of one contact, as the contact law reads and updates it.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct History {
    /// Tangential spring displacement, m.
    pub spring: f64,
    /// Normal dashpot force at the last step, N.
    pub dashpot_n: f64,
    /// Rolling spring and the other dashpots.
    pub extra: Extra,
}

/// The Verlet half list in CSR form with each pair's state: the neighbours `j > i` of slot `i`
/// are `j[start[i]..start[i + 1]]`; the state arrays run parallel to `j`. The rows are cut
/// into spans (see `crate::pairs`); the pairs whose second disk lies past their first's span
/// (its *crossings*) are numbered in list order, and `below` is their transpose: the numbers
/// of the crossings in which slot `j` is the second disk are
/// `below[below_start[j]..below_start[j + 1]]`, increasing (so by increasing first disk),
/// which lets a disk gather its forces in the order a sequential sweep would scatter them.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct PairList {
    /// Row offsets, one more than the number of disks.
    pub start: Vec<u32>,
    /// Neighbour slot.
    pub j: Vec<u32>,
    /// History and bookkeeping.
    pub state: Vec<PairState>,
    /// Rolling spring and the tangential and rolling dashpots at the last step; empty unless
    /// rolling resistance or the tangential dashpot is on.
    pub extra: Vec<Extra>,
    /// Offsets into `below`, one more than the number of disks.
    pub below_start: Vec<u32>,
    /// Number of the first crossing of each span, one more than the number of spans.
    pub cross_start: Vec<u32>,
    /// Crossing numbers by second disk.
    pub below: Vec<u32>,
}

/// A contact's state keyed by the scene indices of its disks, while the list is rebuilt.
#[derive(Debug, Clone, Copy)]
pub struct Carried {
    key: u64,
    state: PairState,
    extra: Extra,
}

/// `v` cleared and refilled with `len` copies of `value`, its capacity exactly `len`.
fn fit<T: Clone>(v: &mut Vec<T>, len: usize, value: T) {
    v.clear();
    v.shrink_to(len);
    v.reserve_exact(len);
    v.resize(len, value);
}

#[inline]
fn pair_key(a: u32, b: u32) -> u64 {
    let (lo, hi) = if a < b { (a, b) } else { (b, a) };
    ((lo as u64) << 32) | hi as u64
}

impl PairList {
    /// Number of listed pairs (in contact or within the skin).
    pub fn len(&self) -> usize {
        self.j.len()
    }

    /// Number of listed pairs that cross their span (the threaded sweep buffers these).
    pub fn crossings(&self) -> usize {
        self.below.len()
    }

    /// Whether the list is empty.
    pub fn is_empty(&self) -> bool {
        self.j.is_empty()
    }

    /// Number of disks the list was built for.
    pub fn rows(&self) -> usize {
        self.start.len().saturating_sub(1)
    }

    /// The state of every pair in contact, keyed by the scene indices `id` of the slots the
    /// list was built with, sorted by key. `extra`: whether pairs keep [`Extra`]. A fresh
    /// vector each rebuild: kept as scratch it would hold a contact's worth of bytes per disk
    /// between rebuilds, for one allocation saved per rebuild.
    pub fn save_active(&self, id: &[u32], extra: bool) -> Vec<Carried> {
        let mut out = Vec::new();
        for i in 0..self.rows() {
            for k in self.start[i] as usize..self.start[i + 1] as usize {
                let state = self.state[k];
                if state.active() {
                    out.push(Carried {
                        key: pair_key(id[i], id[self.j[k] as usize]),
                        state,
                        extra: if extra {
                            self.extra[k]
                        } else {
                            Extra::default()
                        },
                    });
                }
            }
        }
        out.sort_unstable_by_key(|c| c.key);
        out
    }

    /// After `start` and `j` were rebuilt (slots now named by `id`): every pair idle except
    /// those in `carried` (from [`PairList::save_active`]), which get their state back; and the
    /// crossings of spans of `span` rows (`below`, `cross_start`).
    pub fn carry_over(&mut self, id: &[u32], extra: bool, carried: &[Carried], span: usize) {
        let m = self.j.len();
        // Exactly `m` slots: a list that grows between rebuilds would otherwise double its
        // capacity, and the state is most of a disk's memory.
        fit(&mut self.state, m, PairState::IDLE);
        fit(&mut self.extra, if extra { m } else { 0 }, Extra::default());
        if !carried.is_empty() {
            for i in 0..self.rows() {
                for k in self.start[i] as usize..self.start[i + 1] as usize {
                    let key = pair_key(id[i], id[self.j[k] as usize]);
                    if let Ok(at) = carried.binary_search_by_key(&key, |c| c.key) {
                        self.state[k] = carried[at].state;
                        if extra {
                            self.extra[k] = carried[at].extra;
                        }
                    }
                }
            }
        }
        self.transpose_crossings(span);
    }

    /// Number the pairs that cross their span in list order (`cross_start`) and transpose
    /// them by second disk (`below_start`, `below`; a counting sort, stable in `k`).
    fn transpose_crossings(&mut self, span: usize) {
        let n = self.rows();
        let span = span.max(1);
        let (start, j) = (&self.start, &self.j);
        self.below_start.clear();
        self.below_start.resize(n + 1, 0);
        self.cross_start.clear();
        self.cross_start.push(0);
        let mut crossings = 0u32;
        for i in 0..n {
            for k in crossing(start, j, i, span) {
                self.below_start[j[k] as usize + 1] += 1;
                crossings += 1;
            }
            if (i + 1) % span == 0 || i + 1 == n {
                self.cross_start.push(crossings);
            }
        }
        for c in 0..n {
            self.below_start[c + 1] += self.below_start[c];
        }
        fit(&mut self.below, crossings as usize, 0);
        let mut fill = self.below_start.clone();
        let mut number = 0u32;
        for i in 0..n {
            for k in crossing(start, j, i, span) {
                let second = j[k] as usize;
                self.below[fill[second] as usize] = number;
                fill[second] += 1;
                number += 1;
            }
        }
    }
}

/// The pairs `k` of row `i` of the list (`start`, `j`) that cross the row's span of `span`
/// rows (their second disk lies past the span's last row), in list order.
fn crossing<'a>(
    start: &'a [u32],
    j: &'a [u32],
    i: usize,
    span: usize,
) -> impl Iterator<Item = usize> + 'a {
    let end = (i / span + 1) * span;
    (start[i] as usize..start[i + 1] as usize).filter(move |&k| j[k] as usize >= end)
}

/// One of the two bodies of a contact, for reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Body {
    /// Disk with this scene index.
    Disk(u32),
    /// Rigid wall with this scene index.
    Wall(u32),
    /// The deformable boundary (at this vertex or segment feature).
    Boundary(Feature),
}

impl std::fmt::Display for Body {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Body::Disk(k) => write!(f, "disk:{k}"),
            Body::Wall(k) => write!(f, "wall:{k}"),
            Body::Boundary(Feature::Face(k)) => write!(f, "boundary:segment:{k}"),
            Body::Boundary(Feature::Corner(k)) => write!(f, "boundary:vertex:{k}"),
        }
    }
}

/// A contact that has ended.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CompletedContact {
    /// First body (always a disk).
    pub a: Body,
    /// Second body.
    pub b: Body,
    /// Time the contact began, s (first step with overlap).
    pub start: f64,
    /// Time it ended, s (first step without overlap).
    pub end: f64,
    /// Largest overlap, m.
    pub max_overlap: f64,
    /// Largest normal force, N.
    pub max_normal_force: f64,
}

impl CompletedContact {
    /// The record of a contact between `a` and `b` with bookkeeping `track` that ended at `end`.
    pub fn new(a: Body, b: Body, track: &Track, end: f64) -> Self {
        CompletedContact {
            a,
            b,
            start: track.since,
            end,
            max_overlap: track.max_overlap as f64,
            max_normal_force: track.max_force as f64,
        }
    }
}

/// A disk's contact with a boundary feature, with its history.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BoundaryContact {
    /// Disk slot.
    pub disk: u32,
    /// Segment set (0 rigid walls, 1 deformable boundary).
    pub set: u8,
    /// Feature touched at the last step.
    pub feature: Feature,
    /// Springs and dashpots.
    pub history: History,
    /// Bookkeeping.
    pub track: Track,
    /// Closest point at the last step, m.
    pub point: [f64; 2],
    /// Normal force at the last step, N.
    pub normal_force: f64,
    /// Tangential force at the last step, N.
    pub tangential_force: f64,
}
