//! The deformable boundary: vertex forces, impulse hand-over, joints, history across segments.

mod common;
use common::*;

const R: f64 = 1e-3;
const G: f64 = 9.81;
const KN: f64 = 1e4;

/// A flat polyline at height `y(x)` with vertices at `xs`.
fn line(xs: &[f64], y: impl Fn(f64) -> f64) -> Vec<[f64; 2]> {
    xs.iter().map(|&x| [x, y(x)]).collect()
}

/// Run `windows` windows of length `t` with a static boundary `b`.
fn hold(s: &mut dem_solver::Simulation, b: &[[f64; 2]], t: f64, dt: f64, windows: usize) {
    for _ in 0..windows {
        s.set_boundary_window(b, b, t).unwrap();
        s.advance((t / dt).round() as usize, dt);
    }
}

#[test]
fn averaged_vertex_forces_carry_a_resting_disk_on_a_flat_and_a_tilted_polyline() {
    let xs = [-4e-3, -2e-3, 0.0, 2e-3, 4e-3];
    for slope in [0.0, 0.1] {
        let b = line(&xs, |x| slope * x);
        let y0 = slope * 0.3e-3 + R / (1.0 + slope * slope).sqrt().recip();
        // Rolling resistance above the slope holds the disk (without it, it would roll off).
        let model = with_rolling(linear(KN, 0.3, 0.5, 0.8), 0.2);
        let mut s = sim(&[disk(0.3e-3, y0, R, 0.0, 0.0, 0.0)], model, &[], [0.0, -G]);
        let dt = s.step_limits().default_step;
        hold(&mut s, &b, 0.01, dt, 50);
        let f = s.vertex_forces_averaged();
        let sum = f.iter().fold([0.0, 0.0], |a, v| [a[0] + v[0], a[1] + v[1]]);
        let w = mass(R) * G;
        // At rest (damped for 0.5 s): the disk presses its weight down on the boundary, up to
        // the momentum change over the window, < 1e-9.
        assert!(
            (sum[1] + w).abs() < 1e-9 * w,
            "slope {slope}: {sum:?} vs {w}"
        );
        assert!(sum[0].abs() < 1e-9 * w, "slope {slope}: {sum:?}");
        // Split by linear weights: only the two vertices of the segment under the disk load.
        let loaded = f.iter().filter(|v| v[1].abs() > 1e-12).count();
        assert_eq!(loaded, 2, "{f:?}");
        // Contact point at x = 0.3 mm + slope offset: weights (0.85, 0.15) on vertices 2 and 3.
        let t = f[3][1] / (f[2][1] + f[3][1]);
        let (a, e) = (b[2], [b[3][0] - b[2][0], b[3][1] - b[2][1]]);
        let foot = ((s.disks.packed[0].x - a[0]) * e[0] + (s.disks.packed[0].y - a[1]) * e[1])
            / (e[0] * e[0] + e[1] * e[1]);
        assert!((t - foot).abs() < 1e-9, "split {t} vs foot {foot}");
    }
}

#[test]
fn the_impulse_handed_over_equals_the_momentum_change() {
    // A disk falls onto a boundary that moves up at 0.05 m/s; over every window the impulse the
    // disks gave the vertices equals minus the disk's momentum change less gravity's impulse.
    let xs = [-4e-3, -2e-3, 0.0, 2e-3, 4e-3];
    let mut s = sim(
        &[disk(0.5e-3, 3e-3, R, 0.0, -0.2, 0.0)],
        linear(KN, 0.5, 0.5, 0.8),
        &[],
        [0.0, -G],
    );
    let dt = s.step_limits().default_step;
    let (t, v) = (2e-3, 0.05);
    let mut y = 0.0;
    let mut hits = 0;
    for _ in 0..40 {
        let (a, b) = (line(&xs, |_| y), line(&xs, |_| y + v * t));
        s.set_boundary_window(&a, &b, t).unwrap();
        let p0 = [
            s.disks.mass[0] * s.disks.packed[0].vx,
            s.disks.mass[0] * s.disks.packed[0].vy,
        ];
        s.advance((t / dt).round() as usize, dt);
        let p1 = [
            s.disks.mass[0] * s.disks.packed[0].vx,
            s.disks.mass[0] * s.disks.packed[0].vy,
        ];
        let imp = s
            .vertex_impulses()
            .iter()
            .fold([0.0, 0.0], |a, v| [a[0] + v[0], a[1] + v[1]]);
        let gravity = -mass(R) * G * s.averaged_over;
        let expected = [-(p1[0] - p0[0]), -(p1[1] - p0[1] - gravity)];
        if imp[1].abs() > 0.0 {
            hits += 1;
        }
        // The trapezoidal impulse is exactly what the integrator applied: round-off only.
        let scale = p0[1].abs().max(p1[1].abs()).max(1e-12);
        assert!(
            (imp[0] - expected[0]).abs() < 1e-12 * scale,
            "{imp:?} vs {expected:?}"
        );
        assert!(
            (imp[1] - expected[1]).abs() < 1e-12 * scale,
            "{imp:?} vs {expected:?}"
        );
        y += v * t;
    }
    assert!(
        hits > 10,
        "the disk must have been carried: {hits} windows in contact"
    );
    // Carried along: it moves with the boundary now, and the boundary did positive work.
    assert!(
        (s.disks.packed[0].vy - v).abs() < 1e-3,
        "vy {}",
        s.disks.packed[0].vy
    );
    assert!(s.boundary_work > 0.0);
    // The energy balance includes the boundary's work: it closes to O(dt^2).
    let e = s.energy();
    assert!(
        e.balance_error.abs() < 1e-3 * e.boundary_work.abs().max(e.gravity_work.abs()),
        "{e:?}"
    );
}

/// Distance from `c` to the polyline `b`, m.
fn distance(b: &[[f64; 2]], c: [f64; 2]) -> f64 {
    b.windows(2)
        .map(|w| {
            let (a, e) = (w[0], [w[1][0] - w[0][0], w[1][1] - w[0][1]]);
            let t = (((c[0] - a[0]) * e[0] + (c[1] - a[1]) * e[1]) / (e[0] * e[0] + e[1] * e[1]))
                .clamp(0.0, 1.0);
            (c[0] - a[0] - t * e[0]).hypot(c[1] - a[1] - t * e[1])
        })
        .fold(f64::MAX, f64::min)
}

#[test]
fn a_disk_sliding_across_joints_is_pushed_once_and_keeps_its_history() {
    // Frictionless sliding across straight joints and across sagging (concave) ones: the
    // overlap stays the flat one, the support stays the weight, the contact never restarts.
    for sag in [0.0, 2e-3] {
        let xs: Vec<f64> = (0..9).map(|k| -4e-3 + 1e-3 * k as f64).collect();
        // Vertices on a parabola whose chords turn by `sag` rad at every vertex.
        let ground = |x: f64| 0.5 * sag * x * x / 1e-3;
        let b = line(&xs, ground);
        let overlap = mass(R) * G / KN;
        // On the chord between the first two vertices, at the flat overlap.
        let chord = 0.5 * (ground(-4e-3) + ground(-3e-3));
        let start = disk(-3.5e-3, chord + R - overlap, R, 0.02, 0.0, 0.0);
        let mut s = sim(&[start], linear(KN, 0.5, 0.0, 0.8), &[], [0.0, -G]);
        let dt = s.step_limits().default_step;
        let t = 1e-3;
        hold(&mut s, &b, t, dt, 10);
        let since = s.boundary_contacts[0].track.since;
        let (mut worst_force, mut worst_overlap, mut corners) = (0.0_f64, 0.0_f64, 0);
        while s.disks.packed[0].x < 3.0e-3 && s.time < 1.0 {
            hold(&mut s, &b, t, dt, 1);
            let f = s.vertex_forces().iter().map(|v| v[1]).sum::<f64>();
            worst_force = worst_force.max((f + mass(R) * G).abs() / (mass(R) * G));
            let d = R - distance(&b, [s.disks.packed[0].x, s.disks.packed[0].y]);
            worst_overlap = worst_overlap.max((d - overlap).abs() / overlap);
            corners += s
                .boundary_contacts
                .iter()
                .filter(|c| matches!(c.feature, dem_solver::boundary::Feature::Corner(_)))
                .count();
        }
        assert!(
            s.disks.packed[0].x >= 3.0e-3,
            "sag {sag}: did not cross, x = {}",
            s.disks.packed[0].x
        );
        assert!(
            s.completed.is_empty(),
            "the contact restarted: {:?}",
            s.completed
        );
        assert_eq!(s.boundary_contacts.len(), 1);
        assert_eq!(
            s.boundary_contacts[0].track.since, since,
            "history lost across segments"
        );
        if sag == 0.0 {
            assert_eq!(
                corners, 0,
                "a straight joint is a face contact on either side"
            );
        }
        // A second push at a joint would halve the overlap (and double the support while it
        // lasts). Flat: round-off. Sagging: each kink turns the velocity by 2e-3 rad, a normal
        // velocity jump of 4e-5 m/s that rings the contact spring by ~4 % of its overlap.
        let (ft, ot) = if sag == 0.0 { (1e-9, 1e-6) } else { (0.1, 0.1) };
        assert!(
            worst_force < ft,
            "sag {sag}: support off by {worst_force} of the weight"
        );
        assert!(
            worst_overlap < ot,
            "sag {sag}: overlap off by {worst_overlap}"
        );
    }
}

#[test]
fn rolling_history_carries_across_segments() {
    // A disk rolling with friction and rolling resistance over a 9-vertex polyline keeps one
    // contact from start to stop: it decelerates at 2/3 mu_r g as on a single segment.
    let xs: Vec<f64> = (0..9).map(|k| -4e-3 + 1e-3 * k as f64).collect();
    let b = line(&xs, |_| 0.0);
    let (mu_r, v0) = (0.05, 0.1);
    let overlap = mass(R) * G / KN;
    let model = with_rolling(linear(KN, 0.5, 0.5, 0.8), mu_r);
    let mut s = sim(
        &[disk(-3.5e-3, R - overlap, R, v0, 0.0, -v0 / R)],
        model,
        &[],
        [0.0, -G],
    );
    let dt = s.step_limits().default_step;
    let t = 1e-3;
    let a = 2.0 / 3.0 * mu_r * G;
    hold(&mut s, &b, t, dt, 50);
    let expected = v0 - a * s.time;
    assert!(
        s.disks.packed[0].x > 0.5e-3,
        "crossed vertices: x = {}",
        s.disks.packed[0].x
    );
    assert!(s.completed.is_empty(), "the contact restarted");
    // Same tolerance as the flat rolling test (< 0.5 % of v0).
    assert!(
        (s.disks.packed[0].vx - expected).abs() < 5e-3 * v0,
        "v {} vs {expected}",
        s.disks.packed[0].vx
    );
}
