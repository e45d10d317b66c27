//! The arch measure of a frame's force network (docs/report.md, "Arches"): which way the arches
//! of the strong force chains bow, and where the load goes (walls' thrust, the beam's middle
//! against its ends).
//!
//! The arch index is the force-weighted first moment of the contact shear `sin 2 theta` across
//! the span: a vault carrying the layer to the side walls has chains rising towards the middle on
//! both halves (positive), arches leaning on the beam's middle have them falling towards it
//! (negative), vertical columns and horizontal rows give zero. It is the shear stress sigma_xy
//! of the network's contacts, antisymmetric about midspan, whose slope is what moves weight
//! sideways (d sigma_xy / dx + d sigma_yy / dy = rho g).

use std::fmt::Write as _;
use std::path::Path;

use crate::post::plot::{Contact, ContactKind};
use crate::post::report::{Frame, frame_index, read_frame};

/// The arch measure of one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arches {
    /// `sum f sin(2 theta) (x_mid - x) / (L/2) / sum f` over the strong disk-disk contacts, in
    /// [-1, 1]: positive, a vault onto the walls; negative, arches onto the beam's middle.
    pub arch_index: f64,
    /// Standard error of the index over the strong contacts, taken as independent (chains are
    /// correlated along their length, so this is a lower bound).
    pub arch_index_error: f64,
    /// How many contacts are strong (normal force above the mean of disk-disk contacts).
    pub strong_contacts: usize,
    /// Horizontal thrust on the side walls, N: the mean over walls of `sum f_n |n_x|`.
    pub wall_thrust_n: f64,
    /// Share of the beam's vertical contact load on its middle half (`|x - x_mid| < L/4`); 0.5
    /// for a uniform load, less when the layer arches onto the walls and the beam's ends.
    pub beam_middle_share: Option<f64>,
}

/// The span the index is measured across: `(x_mid, half_length)`.
pub type Span = (f64, f64);

/// The arch measure of `contacts` across `span`; `None` without a disk-disk contact under load.
pub fn measure(contacts: &[Contact], span: Span) -> Option<Arches> {
    let (x_mid, half) = span;
    let pairs: Vec<&Contact> = contacts
        .iter()
        .filter(|c| c.kind == ContactKind::Particle && c.normal_force > 0.0)
        .collect();
    if pairs.is_empty() || half <= 0.0 {
        return None;
    }
    // The strong network (Radjai et al. 1998): above the mean force, it carries the load; the
    // weak network props it sideways and would only blur the sign.
    let mean = pairs.iter().map(|c| c.normal_force).sum::<f64>() / pairs.len() as f64;
    let terms: Vec<(f64, f64)> = pairs
        .iter()
        .filter(|c| c.normal_force >= mean)
        .map(|c| {
            let (dx, dy) = (c.to.0 - c.from.0, c.to.1 - c.from.1);
            let l2 = dx * dx + dy * dy;
            // sin 2 theta = 2 n_x n_y: unchanged when the branch is reversed, so no orientation.
            let s2 = if l2 > 0.0 { 2.0 * dx * dy / l2 } else { 0.0 };
            let x = 0.5 * (c.from.0 + c.to.0);
            (c.normal_force, s2 * (x_mid - x) / half)
        })
        .collect();
    let sw: f64 = terms.iter().map(|t| t.0).sum();
    let index = terms.iter().map(|(w, a)| w * a).sum::<f64>() / sw;
    let var = terms
        .iter()
        .map(|(w, a)| (w * (a - index)).powi(2))
        .sum::<f64>()
        / (sw * sw);
    let (mut thrust_left, mut thrust_right, mut walls) = (0.0, 0.0, [false; 2]);
    let (mut beam_all, mut beam_middle) = (0.0, 0.0);
    for c in contacts {
        let (dx, dy) = (c.from.0 - c.to.0, c.from.1 - c.to.1);
        let l = dx.hypot(dy);
        if l == 0.0 {
            continue;
        }
        match c.kind {
            ContactKind::Wall => {
                let fx = c.normal_force * (dx / l).abs();
                if c.to.0 < x_mid {
                    thrust_left += fx;
                    walls[0] = true;
                } else {
                    thrust_right += fx;
                    walls[1] = true;
                }
            }
            ContactKind::Boundary => {
                let fy = c.normal_force * dy / l;
                beam_all += fy;
                if (c.to.0 - x_mid).abs() < 0.5 * half {
                    beam_middle += fy;
                }
            }
            ContactKind::Particle => {}
        }
    }
    let n_walls = walls.iter().filter(|w| **w).count().max(1) as f64;
    Some(Arches {
        arch_index: index,
        arch_index_error: var.sqrt(),
        strong_contacts: terms.len(),
        wall_thrust_n: (thrust_left + thrust_right) / n_walls,
        beam_middle_share: (beam_all > 0.0).then(|| beam_middle / beam_all),
    })
}

/// The span of a frame: the beam's surface samples, else the disks' extent.
pub fn span_of(frame: &Frame) -> Option<Span> {
    let xs: Vec<f64> = if frame.beam.len() >= 2 {
        frame.beam.iter().map(|p| p.0).collect()
    } else {
        frame.disks.iter().map(|d| d.x).collect()
    };
    let lo = xs.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (hi > lo).then_some((0.5 * (lo + hi), 0.5 * (hi - lo)))
}

/// The measure of every frame of the run in `dir`: `(frame, t, arches)`, frames without a
/// loaded disk-disk contact left out.
pub fn frames(dir: &Path) -> Vec<(u64, f64, Arches)> {
    let Ok(index) = frame_index(dir) else {
        return Vec::new();
    };
    let mut notes = Vec::new();
    index
        .into_iter()
        .filter_map(|(n, t)| {
            let frame = read_frame(dir, n, t, &mut notes);
            let a = measure(&frame.contacts, span_of(&frame)?)?;
            Some((n, t, a))
        })
        .collect()
}

/// Write `DIR/arches.csv`, one row per frame, if the run has frames; returns the rows.
pub fn write_csv(dir: &Path) -> std::io::Result<Vec<(u64, f64, Arches)>> {
    let rows = frames(dir);
    if rows.is_empty() {
        return Ok(rows);
    }
    let mut s = String::from(
        "frame,t,arch_index,arch_index_error,strong_contacts,wall_thrust_n,beam_middle_share\n",
    );
    for (n, t, a) in &rows {
        let share = a
            .beam_middle_share
            .map(|v| v.to_string())
            .unwrap_or_default();
        let _ = writeln!(
            s,
            "{n},{t},{},{},{},{},{share}",
            a.arch_index, a.arch_index_error, a.strong_contacts, a.wall_thrust_n
        );
    }
    std::fs::write(dir.join("arches.csv"), s)?;
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pair(a: (f64, f64), b: (f64, f64), f: f64) -> Contact {
        Contact {
            from: a,
            to: b,
            normal_force: f,
            kind: ContactKind::Particle,
        }
    }

    /// Disks of radius `r` touching along a circular arc through `(0, y_end)`, `(0.1, y_top)`
    /// and `(0.2, y_end)`: a vault when `y_top > y_end`, a sagging arch when below.
    fn arc(y_end: f64, y_top: f64, f: f64) -> Vec<Contact> {
        let (half, rise) = (0.1, y_top - y_end);
        let radius = (half * half + rise * rise) / (2.0 * rise);
        let centre = (0.1, y_top - radius);
        let a = (half / radius.abs()).asin();
        let n = 41;
        let points: Vec<(f64, f64)> = (0..n)
            .map(|k| {
                let phi = -a + 2.0 * a * k as f64 / (n - 1) as f64;
                let s = radius.signum();
                (
                    centre.0 + radius.abs() * phi.sin(),
                    centre.1 + s * radius.abs() * phi.cos(),
                )
            })
            .collect();
        points.windows(2).map(|w| pair(w[0], w[1], f)).collect()
    }

    #[test]
    fn a_vault_onto_the_walls_is_positive_and_arches_onto_the_middle_negative() {
        let span = (0.1, 0.1);
        let vault = measure(&arc(0.02, 0.06, 1.0), span).unwrap();
        assert!(vault.arch_index > 0.1, "{vault:?}");
        let sag = measure(&arc(0.06, 0.02, 1.0), span).unwrap();
        assert!(sag.arch_index < -0.1, "{sag:?}");
        // Mirror images of each other: the same magnitude.
        assert!((vault.arch_index + sag.arch_index).abs() < 1e-12);
        assert!(vault.arch_index_error > 0.0);
    }

    #[test]
    fn columns_and_rows_give_zero() {
        let mut columns = Vec::new();
        for k in 0..9 {
            let x = 0.01 + 0.0225 * k as f64;
            for j in 0..6 {
                let y = 0.001 + 0.002 * j as f64;
                columns.push(pair((x, y), (x, y + 0.002), 1.0 + j as f64));
                columns.push(pair((x, y), (x + 0.002, y), 1.0 + j as f64));
            }
        }
        let a = measure(&columns, (0.1, 0.1)).unwrap();
        assert!(a.arch_index.abs() < 1e-12, "{a:?}");
    }

    /// Weak contacts leaning the other way (below the mean force) do not flip the sign.
    #[test]
    fn the_weak_network_does_not_decide() {
        let mut net = arc(0.02, 0.06, 1.0);
        let weak: Vec<Contact> = arc(0.06, 0.02, 0.1);
        net.extend(weak.iter().chain(&weak).chain(&weak).copied());
        let a = measure(&net, (0.1, 0.1)).unwrap();
        let vault = measure(&arc(0.02, 0.06, 1.0), (0.1, 0.1)).unwrap();
        assert_eq!(a.strong_contacts, vault.strong_contacts);
        assert!((a.arch_index - vault.arch_index).abs() < 1e-12);
    }

    #[test]
    fn thrust_and_middle_share_follow_the_wall_and_beam_contacts() {
        let wall = |x_wall: f64, f: f64| Contact {
            from: (x_wall + if x_wall < 0.1 { 0.001 } else { -0.001 }, 0.01),
            to: (x_wall, 0.01),
            normal_force: f,
            kind: ContactKind::Wall,
        };
        let beam = |x: f64, f: f64| Contact {
            from: (x, 0.001),
            to: (x, 0.0),
            normal_force: f,
            kind: ContactKind::Boundary,
        };
        let mut net = arc(0.02, 0.06, 1.0);
        net.extend([wall(0.0, 2.0), wall(0.2, 4.0), wall(0.2, 0.0)]);
        // Uniform beam load: half of it on the middle half.
        net.extend((0..40).map(|k| beam(0.0025 + 0.005 * k as f64, 1.0)));
        let a = measure(&net, (0.1, 0.1)).unwrap();
        assert!((a.wall_thrust_n - 3.0).abs() < 1e-12, "{a:?}");
        assert!((a.beam_middle_share.unwrap() - 0.5).abs() < 1e-12, "{a:?}");
    }
}
