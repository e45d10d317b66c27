//! Broad phase: a cell grid, spatial sorting of the disks in cell order, the Verlet half list
//! with a skin (whose per-pair state, [`crate::contact`], it carries over), and the disk-segment
//! candidates of the boundaries.
//!
//! The list is rebuilt only when some disk (plus the fastest boundary vertex) has moved more than
//! half the skin since the last build. At a rebuild the disks are reordered by cell so neighbours
//! sit close in memory; the history of every pair in contact is carried over by its scene-index
//! key, so a rebuild never resets a tangential or rolling spring.

use crate::body::DiskSet;
use crate::boundary::SegmentSet;
use crate::contact::{BoundaryContact, PairList};
use serde::{Deserialize, Serialize};

/// Disks near one boundary's segments: `segments[lo..hi]` are the candidates of `disk` in `set`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CandidateGroup {
    /// Disk slot.
    pub disk: u32,
    /// Segment set (0 rigid walls, 1 deformable boundary).
    pub set: u8,
    /// Range into [`BroadPhase::segments`].
    pub lo: u32,
    /// End of the range.
    pub hi: u32,
}

/// Neighbour structures and the reference positions that decide when to rebuild them.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct BroadPhase {
    /// Skin added to every interaction range, m.
    pub skin: f64,
    /// Whether pairs keep [`PairList::extra`].
    pub extra: bool,
    /// Disk pairs.
    pub pairs: PairList,
    /// Disk-boundary candidate groups, sorted by disk then set.
    pub groups: Vec<CandidateGroup>,
    /// Candidate segments of the groups.
    pub segments: Vec<u32>,
    /// Number of rebuilds so far.
    pub rebuilds: u64,
    /// Disk positions at the last rebuild.
    pub ref_x: Vec<f64>,
    /// Disk positions at the last rebuild.
    pub ref_y: Vec<f64>,
    /// Deformable boundary vertices at the last rebuild.
    pub ref_vertices: Vec<[f64; 2]>,
    /// Whether a rebuild is due regardless of displacements (after set-up or a boundary change).
    pub stale: bool,
    #[serde(skip)]
    scratch: Scratch,
}

#[derive(Debug, Clone, Default)]
struct Scratch {
    cell_of: Vec<u32>,
    order: Vec<u32>,
    inverse: Vec<u32>,
    cell_start: Vec<u32>,
    cand: Vec<(u32, u8, u32)>,
}

/// A uniform grid over the disks' bounding box.
struct Grid {
    x0: f64,
    y0: f64,
    inv_cell: f64,
    nx: usize,
    ny: usize,
}

impl Grid {
    fn new(disks: &DiskSet, cell: f64) -> Self {
        let n = disks.len();
        let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for k in 0..n {
            x0 = x0.min(disks.packed[k].x);
            x1 = x1.max(disks.packed[k].x);
            y0 = y0.min(disks.packed[k].y);
            y1 = y1.max(disks.packed[k].y);
        }
        // Few cells per disk at most: a disk far from the rest enlarges the cells, not the grid.
        let mut cell = cell;
        loop {
            let nx = ((x1 - x0) / cell) as usize + 1;
            let ny = ((y1 - y0) / cell) as usize + 1;
            if nx.saturating_mul(ny) <= 4 * n + 64 {
                return Grid {
                    x0,
                    y0,
                    inv_cell: 1.0 / cell,
                    nx,
                    ny,
                };
            }
            cell *= 1.5;
        }
    }

    #[inline]
    fn coords(&self, x: f64, y: f64) -> (usize, usize) {
        let cx = (((x - self.x0) * self.inv_cell) as usize).min(self.nx - 1);
        let cy = (((y - self.y0) * self.inv_cell) as usize).min(self.ny - 1);
        (cx, cy)
    }

    /// Cell range covering `[lo, hi]`, clipped to the grid (None if outside).
    fn range(&self, lo: [f64; 2], hi: [f64; 2]) -> Option<(usize, usize, usize, usize)> {
        let fx0 = ((lo[0] - self.x0) * self.inv_cell).floor();
        let fy0 = ((lo[1] - self.y0) * self.inv_cell).floor();
        let fx1 = ((hi[0] - self.x0) * self.inv_cell).floor();
        let fy1 = ((hi[1] - self.y0) * self.inv_cell).floor();
        if fx1 < 0.0 || fy1 < 0.0 || fx0 >= self.nx as f64 || fy0 >= self.ny as f64 {
            return None;
        }
        let c = |v: f64, n: usize| (v.max(0.0) as usize).min(n - 1);
        Some((
            c(fx0, self.nx),
            c(fy0, self.ny),
            c(fx1, self.nx),
            c(fy1, self.ny),
        ))
    }
}

impl BroadPhase {
    /// An empty broad phase with the given skin (m); pairs keep [`PairList::extra`] if `extra`.
    /// The first step builds it.
    pub fn new(skin: f64, extra: bool) -> Self {
        Self {
            skin,
            extra,
            stale: true,
            ..Default::default()
        }
    }

    /// Heap bytes of the rebuild's scratch arrays.
    pub fn scratch_bytes(&self) -> usize {
        let s = &self.scratch;
        4 * (s.cell_of.capacity()
            + s.order.capacity()
            + s.inverse.capacity()
            + s.cell_start.capacity())
            + std::mem::size_of::<(u32, u8, u32)>() * s.cand.capacity()
    }

    /// Whether the list must be rebuilt: a disk moved more than half the skin since the last
    /// build, or a disk and a boundary vertex together closed more than the skin.
    pub fn due(&self, max_disk_d2: f64, deformable: &SegmentSet) -> bool {
        if self.stale {
            return true;
        }
        let half = 0.5 * self.skin;
        if max_disk_d2 > half * half {
            return true;
        }
        let mut vmax2 = 0.0_f64;
        for (p, q) in deformable.vertices.iter().zip(&self.ref_vertices) {
            vmax2 = vmax2.max((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2));
        }
        vmax2 > 0.0 && max_disk_d2.sqrt() + vmax2.sqrt() > half
    }

    /// Reorder the disks by cell, rebuild the pair list and boundary candidates, carry every
    /// contact's history over.
    pub fn rebuild(
        &mut self,
        disks: &mut DiskSet,
        sets: [&SegmentSet; 2],
        contacts: &mut [BoundaryContact],
    ) {
        let n = disks.len();
        let s = &mut self.scratch;
        // 1. History of the pairs in contact, by scene indices.
        let carried = self.pairs.save_active(&disks.id, self.extra);

        // 2. Sort the disks by cell (counting sort, stable).
        let rmax = disks.packed.iter().map(|p| p.radius).fold(0.0, f64::max);
        let reach = 2.0 * rmax + self.skin;
        let grid = Grid::new(disks, reach);
        let ncell = grid.nx * grid.ny;
        s.cell_of.clear();
        s.cell_of.extend((0..n).map(|k| {
            let (cx, cy) = grid.coords(disks.packed[k].x, disks.packed[k].y);
            (cy * grid.nx + cx) as u32
        }));
        s.cell_start.clear();
        s.cell_start.resize(ncell + 1, 0);
        for &c in &s.cell_of {
            s.cell_start[c as usize + 1] += 1;
        }
        for c in 0..ncell {
            s.cell_start[c + 1] += s.cell_start[c];
        }
        s.order.clear();
        s.order.resize(n, 0);
        {
            let mut fill = s.cell_start.clone();
            for (k, &c) in s.cell_of.iter().enumerate() {
                s.order[fill[c as usize] as usize] = k as u32;
                fill[c as usize] += 1;
            }
        }
        disks.permute(&s.order);
        s.inverse.clear();
        s.inverse.resize(n, 0);
        for (new, &old) in s.order.iter().enumerate() {
            s.inverse[old as usize] = new as u32;
        }
        for c in contacts.iter_mut() {
            c.disk = s.inverse[c.disk as usize];
        }
        contacts.sort_by_key(|c| (c.disk, c.set));

        // 3. Half list over the cell stencil: own cell (j > i) and four forward cells.
        let p = &mut self.pairs;
        p.start.clear();
        p.j.clear();
        p.start.push(0);
        let pk = &disks.packed;
        for i in 0..n {
            let (xi, yi, ri) = (pk[i].x, pk[i].y, pk[i].radius);
            let (cx, cy) = grid.coords(xi, yi);
            let scan = |lo: usize, hi: usize, p: &mut PairList| {
                for (j, b) in pk.iter().enumerate().take(hi).skip(lo) {
                    let reach = ri + b.radius + self.skin;
                    let (dx, dy) = (xi - b.x, yi - b.y);
                    if dx * dx + dy * dy < reach * reach {
                        p.j.push(j as u32);
                    }
                }
            };
            let own = cy * grid.nx + cx;
            scan(i + 1, s.cell_start[own + 1] as usize, p);
            let forward = [(1isize, 0isize), (-1, 1), (0, 1), (1, 1)];
            for (ox, oy) in forward {
                let (qx, qy) = (cx as isize + ox, cy as isize + oy);
                if qx < 0 || qx >= grid.nx as isize || qy >= grid.ny as isize {
                    continue;
                }
                let c = qy as usize * grid.nx + qx as usize;
                scan(s.cell_start[c] as usize, s.cell_start[c + 1] as usize, p);
            }
            p.start.push(p.j.len() as u32);
        }

        // 4. Carry the history over by key.
        p.j.shrink_to_fit();
        p.carry_over(&disks.id, self.extra, &carried, crate::pairs::span_rows(n));

        // 5. Boundary candidates: disks within radius + skin of a segment.
        s.cand.clear();
        for (set_index, set) in sets.iter().enumerate() {
            for seg in 0..set.segments.len() {
                let (lo, hi) = set.bounds(seg);
                let pad = rmax + self.skin;
                let Some((x0, y0, x1, y1)) =
                    grid.range([lo[0] - pad, lo[1] - pad], [hi[0] + pad, hi[1] + pad])
                else {
                    continue;
                };
                for cy in y0..=y1 {
                    let row = cy * grid.nx;
                    let (lo, hi) = (
                        s.cell_start[row + x0] as usize,
                        s.cell_start[row + x1 + 1] as usize,
                    );
                    for (k, b) in pk.iter().enumerate().take(hi).skip(lo) {
                        if set.distance(seg, [b.x, b.y]) < b.radius + self.skin {
                            s.cand.push((k as u32, set_index as u8, seg as u32));
                        }
                    }
                }
            }
        }
        s.cand.sort_unstable();
        self.groups.clear();
        self.segments.clear();
        for &(disk, set, seg) in &s.cand {
            match self.groups.last_mut() {
                Some(g) if g.disk == disk && g.set == set => g.hi += 1,
                _ => {
                    let at = self.segments.len() as u32;
                    self.groups.push(CandidateGroup {
                        disk,
                        set,
                        lo: at,
                        hi: at + 1,
                    });
                }
            }
            self.segments.push(seg);
        }

        // 6. Reference positions.
        self.ref_x.clear();
        self.ref_x.extend(disks.packed.iter().map(|p| p.x));
        self.ref_y.clear();
        self.ref_y.extend(disks.packed.iter().map(|p| p.y));
        self.ref_vertices.clear();
        self.ref_vertices.extend_from_slice(&sets[1].vertices);
        self.rebuilds += 1;
        self.stale = false;
    }
}
