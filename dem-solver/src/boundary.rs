//! Boundaries as segment sets: the rigid walls, and the deformable polyline through which the
//! beam is seen.
//!
//! A segment set has vertices (shared between segments, so a joint is one vertex) and two kinds
//! of contact feature: a segment's face (the closest point is inside the segment) and a corner
//! (the closest point is a vertex for every segment meeting there). A disk over a joint thus sees
//! one corner, never two segment ends. Where a disk overlaps several features whose parts inside
//! the disk are connected through vertices inside the disk (a slightly concave joint), they are
//! one contact, at the deepest feature: otherwise a sagging beam would push a disk twice.
//! Contacts are two-sided: the normal points from the closest point to the disk centre.

use serde::{Deserialize, Serialize};

/// Which feature of a segment set a contact touches.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Feature {
    /// The interior of segment `k`.
    Face(u32),
    /// Vertex `k`.
    Corner(u32),
}

/// Segments with shared vertices, each vertex with a position and a velocity.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct SegmentSet {
    /// Vertex positions, m.
    pub vertices: Vec<[f64; 2]>,
    /// Vertex velocities, m/s.
    pub velocities: Vec<[f64; 2]>,
    /// Segment end vertices.
    pub segments: Vec<[u32; 2]>,
    /// Per segment, the index it is reported under (the wall index for rigid walls).
    pub owner: Vec<u32>,
    /// Per owner, its own Coulomb coefficient (a wall's `friction`); `None`, or an owner past
    /// the end, takes the contact model's.
    #[serde(default)]
    pub friction: Vec<Option<f64>>,
    /// CSR offsets of the segments meeting at each vertex.
    incident_start: Vec<u32>,
    incident: Vec<u32>,
}

/// A feature a disk overlaps, before grouping.
#[derive(Debug, Clone, Copy)]
pub struct Touch {
    /// The feature.
    pub feature: Feature,
    /// Closest point, m.
    pub point: [f64; 2],
    /// Distance from the disk centre to the closest point, m.
    pub distance: f64,
    /// Position of the closest point along the segment, 0..1 (faces; 0 for corners).
    pub t: f64,
}

/// At most this many features per disk and segment set are kept per step.
pub const MAX_TOUCHES: usize = 16;

impl SegmentSet {
    /// Rigid walls from `(from, to)` pairs; endpoints that coincide (within `tol`, m) become one
    /// vertex, so walls meeting end to end form a joint.
    pub fn walls(walls: &[([f64; 2], [f64; 2])], tol: f64) -> Self {
        let mut s = SegmentSet::default();
        let vertex = |p: [f64; 2], s: &mut SegmentSet| -> u32 {
            if let Some(k) = s
                .vertices
                .iter()
                .position(|q| (q[0] - p[0]).hypot(q[1] - p[1]) <= tol)
            {
                return k as u32;
            }
            s.vertices.push(p);
            s.velocities.push([0.0; 2]);
            (s.vertices.len() - 1) as u32
        };
        for (k, &(a, b)) in walls.iter().enumerate() {
            let ia = vertex(a, &mut s);
            let ib = vertex(b, &mut s);
            s.segments.push([ia, ib]);
            s.owner.push(k as u32);
        }
        s.index_incidence();
        s
    }

    /// An open polyline through `points`, segment `k` from point `k` to `k + 1`.
    pub fn polyline(points: &[[f64; 2]]) -> Self {
        let n = points.len();
        let mut s = SegmentSet {
            vertices: points.to_vec(),
            velocities: vec![[0.0; 2]; n],
            segments: (0..n.saturating_sub(1))
                .map(|k| [k as u32, k as u32 + 1])
                .collect(),
            ..Default::default()
        };
        s.owner = (0..s.segments.len() as u32).collect();
        s.index_incidence();
        s
    }

    fn index_incidence(&mut self) {
        let nv = self.vertices.len();
        let mut count = vec![0u32; nv + 1];
        for seg in &self.segments {
            count[seg[0] as usize + 1] += 1;
            count[seg[1] as usize + 1] += 1;
        }
        for k in 0..nv {
            count[k + 1] += count[k];
        }
        let mut fill = count.clone();
        self.incident = vec![0; count[nv] as usize];
        for (k, seg) in self.segments.iter().enumerate() {
            for &v in seg {
                self.incident[fill[v as usize] as usize] = k as u32;
                fill[v as usize] += 1;
            }
        }
        self.incident_start = count;
    }

    /// Whether the set has no segments.
    pub fn is_empty(&self) -> bool {
        self.segments.is_empty()
    }

    /// Segments meeting at vertex `v`.
    #[inline]
    pub fn incident(&self, v: u32) -> &[u32] {
        let v = v as usize;
        &self.incident[self.incident_start[v] as usize..self.incident_start[v + 1] as usize]
    }

    /// Distance from `c` to segment `k`, m.
    pub fn distance(&self, k: usize, c: [f64; 2]) -> f64 {
        let (p, _) = self.closest(k, c);
        (c[0] - p[0]).hypot(c[1] - p[1])
    }

    /// Closest point of segment `k` to `c`, with its unclamped position along the segment.
    #[inline]
    fn closest(&self, k: usize, c: [f64; 2]) -> ([f64; 2], f64) {
        let [a, b] = self.segments[k];
        let a = self.vertices[a as usize];
        let b = self.vertices[b as usize];
        let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
        let l2 = ex * ex + ey * ey;
        let t = if l2 > 0.0 {
            ((c[0] - a[0]) * ex + (c[1] - a[1]) * ey) / l2
        } else {
            0.0
        };
        let tc = t.clamp(0.0, 1.0);
        ([a[0] + tc * ex, a[1] + tc * ey], t)
    }

    /// The features a disk of centre `c` and radius `r` overlaps, among `segments` (the
    /// candidates near it), grouped and reduced to the deepest feature per group. Returns the
    /// number written to `out`.
    pub fn touches(
        &self,
        c: [f64; 2],
        r: f64,
        segments: &[u32],
        out: &mut [Touch; MAX_TOUCHES],
    ) -> usize {
        let mut n = 0;
        let mut seen_corner = [u32::MAX; MAX_TOUCHES];
        let mut n_seen = 0;
        for &k in segments {
            let (p, t) = self.closest(k as usize, c);
            if t > 0.0 && t < 1.0 {
                let d = (c[0] - p[0]).hypot(c[1] - p[1]);
                if d < r && n < MAX_TOUCHES {
                    out[n] = Touch {
                        feature: Feature::Face(k),
                        point: p,
                        distance: d,
                        t,
                    };
                    n += 1;
                }
                continue;
            }
            let v = self.segments[k as usize][if t <= 0.0 { 0 } else { 1 }];
            if seen_corner[..n_seen].contains(&v) || n_seen == MAX_TOUCHES {
                continue;
            }
            seen_corner[n_seen] = v;
            n_seen += 1;
            let q = self.vertices[v as usize];
            let d = (c[0] - q[0]).hypot(c[1] - q[1]);
            if d >= r || n == MAX_TOUCHES {
                continue;
            }
            // A corner only if every segment meeting here has its closest point at this vertex.
            let at_vertex = self.incident(v).iter().all(|&s| {
                let (_, t) = self.closest(s as usize, c);
                let start = self.segments[s as usize][0] == v;
                if start { t <= 0.0 } else { t >= 1.0 }
            });
            if at_vertex {
                out[n] = Touch {
                    feature: Feature::Corner(v),
                    point: q,
                    distance: d,
                    t: 0.0,
                };
                n += 1;
            }
        }
        if n > 1 {
            n = self.merge_connected(c, r, segments, out, n);
        }
        n
    }

    /// Keep the deepest touch of each group connected through vertices inside the disk.
    fn merge_connected(
        &self,
        c: [f64; 2],
        r: f64,
        segments: &[u32],
        out: &mut [Touch; MAX_TOUCHES],
        n: usize,
    ) -> usize {
        let inside = |v: u32| {
            let q = self.vertices[v as usize];
            (c[0] - q[0]).hypot(c[1] - q[1]) < r
        };
        // Group label per touch: the smallest inside vertex reachable through segments whose
        // ends are both inside, found by relaxing labels over the few candidate segments.
        let verts = |f: Feature| -> [u32; 2] {
            match f {
                Feature::Face(k) => self.segments[k as usize],
                Feature::Corner(v) => [v, v],
            }
        };
        let mut label = [u32::MAX; MAX_TOUCHES];
        let mut nodes = [0u32; 2 * MAX_TOUCHES];
        let mut root = [0u32; 2 * MAX_TOUCHES];
        let mut nn = 0;
        for t in out[..n].iter() {
            for v in verts(t.feature) {
                if inside(v) && !nodes[..nn].contains(&v) && nn < nodes.len() {
                    nodes[nn] = v;
                    root[nn] = v;
                    nn += 1;
                }
            }
        }
        if nn == 0 {
            return n;
        }
        loop {
            let mut changed = false;
            for &k in segments {
                let [a, b] = self.segments[k as usize];
                let (Some(ia), Some(ib)) = (
                    nodes[..nn].iter().position(|&v| v == a),
                    nodes[..nn].iter().position(|&v| v == b),
                ) else {
                    continue;
                };
                let m = root[ia].min(root[ib]);
                if root[ia] != m || root[ib] != m {
                    root[ia] = m;
                    root[ib] = m;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        for (k, t) in out[..n].iter().enumerate() {
            for v in verts(t.feature) {
                if let Some(i) = nodes[..nn].iter().position(|&u| u == v) {
                    label[k] = label[k].min(root[i]);
                }
            }
        }
        let mut kept = 0;
        for k in 0..n {
            let deepest = (0..n)
                .filter(|&m| label[m] != u32::MAX && label[m] == label[k])
                .min_by(|&a, &b| out[a].distance.total_cmp(&out[b].distance).then(a.cmp(&b)));
            if label[k] == u32::MAX || deepest == Some(k) {
                out[kept] = out[k];
                kept += 1;
            }
        }
        kept
    }

    /// Velocity of the boundary material at a touch, m/s, and its rotation rate, rad/s.
    #[inline]
    pub fn touch_velocity(&self, t: &Touch) -> ([f64; 2], f64) {
        match t.feature {
            Feature::Face(k) => {
                let [a, b] = self.segments[k as usize];
                let (va, vb) = (self.velocities[a as usize], self.velocities[b as usize]);
                let (pa, pb) = (self.vertices[a as usize], self.vertices[b as usize]);
                let (ex, ey) = (pb[0] - pa[0], pb[1] - pa[1]);
                let (dvx, dvy) = (vb[0] - va[0], vb[1] - va[1]);
                let spin = (ex * dvy - ey * dvx) / (ex * ex + ey * ey);
                ([va[0] + t.t * dvx, va[1] + t.t * dvy], spin)
            }
            Feature::Corner(v) => (self.velocities[v as usize], 0.0),
        }
    }

    /// Whether two features share a vertex (so a contact may move from one to the other and keep
    /// its history).
    pub fn adjacent(&self, f: Feature, g: Feature) -> bool {
        let vs = |f: Feature| match f {
            Feature::Face(k) => self.segments[k as usize],
            Feature::Corner(v) => [v, v],
        };
        let (a, b) = (vs(f), vs(g));
        a.iter().any(|v| b.contains(v))
    }

    /// The vertices a touch's reaction goes to, with linear weights.
    #[inline]
    pub fn split(&self, t: &Touch) -> [(u32, f64); 2] {
        match t.feature {
            Feature::Face(k) => {
                let [a, b] = self.segments[k as usize];
                [(a, 1.0 - t.t), (b, t.t)]
            }
            Feature::Corner(v) => [(v, 1.0), (v, 0.0)],
        }
    }

    /// The owner index a touch's reaction is reported under.
    #[inline]
    pub fn owner_of(&self, f: Feature) -> u32 {
        match f {
            Feature::Face(k) => self.owner[k as usize],
            Feature::Corner(v) => self.owner[self.incident(v)[0] as usize],
        }
    }

    /// The own Coulomb coefficient of the owner of `f`, if it has one.
    pub fn friction_of(&self, f: Feature) -> Option<f64> {
        self.friction
            .get(self.owner_of(f) as usize)
            .copied()
            .flatten()
    }

    /// Axis-aligned bounds of segment `k`.
    pub fn bounds(&self, k: usize) -> ([f64; 2], [f64; 2]) {
        let [a, b] = self.segments[k];
        let (a, b) = (self.vertices[a as usize], self.vertices[b as usize]);
        (
            [a[0].min(b[0]), a[1].min(b[1])],
            [a[0].max(b[0]), a[1].max(b[1])],
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn touches(s: &SegmentSet, c: [f64; 2], r: f64) -> Vec<Touch> {
        let all: Vec<u32> = (0..s.segments.len() as u32).collect();
        let mut out = [Touch {
            feature: Feature::Corner(0),
            point: [0.0; 2],
            distance: 0.0,
            t: 0.0,
        }; MAX_TOUCHES];
        let n = s.touches(c, r, &all, &mut out);
        out[..n].to_vec()
    }

    #[test]
    fn a_disk_over_a_straight_joint_touches_once() {
        let s = SegmentSet::polyline(&[[-1.0, 0.0], [0.0, 0.0], [1.0, 0.0]]);
        for x in [-0.01, -1e-9, 0.0, 1e-9, 0.01] {
            let t = touches(&s, [x, 0.09], 0.1);
            assert_eq!(t.len(), 1, "x = {x}: {t:?}");
        }
    }

    #[test]
    fn a_sagging_joint_is_one_contact_and_a_corner_two() {
        // A concave kink of 0.01 rad: the disk over it overlaps both faces, one contact remains.
        let s = SegmentSet::polyline(&[[-1.0, 0.01], [0.0, 0.0], [1.0, 0.01]]);
        assert_eq!(touches(&s, [0.0, 0.099], 0.1).len(), 1);
        // A 90 degree corner of two walls: a disk in it is held by both.
        let w = SegmentSet::walls(&[([0.0, 0.0], [1.0, 0.0]), ([0.0, 0.0], [0.0, 1.0])], 1e-12);
        assert_eq!(w.vertices.len(), 3, "the shared corner is one vertex");
        assert_eq!(touches(&w, [0.099, 0.099], 0.1).len(), 2);
    }
}
