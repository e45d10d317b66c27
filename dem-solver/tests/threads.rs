//! The thread count changes the speed, never the bits: a falling layer with friction, rolling
//! resistance, a tangential dashpot, side walls and a moving boundary ends bit-identical on 1, 2
//! and 3 threads, with spans of one block and of several; and the scene's `threads` is
//! validated.

mod common;
use common::*;
use dem_solver::Simulation;
use dem_solver::boundary::Feature;
use dem_solver::contact::Body;
use dem_solver::contact_law::ContactModel;
use dem_solver::pairs::{BLOCK_ROWS, span_rows};

const WIDTH: f64 = 0.06;

/// The boundary at window `k`: a polyline under the layer, heaving and bending.
fn boundary(k: usize) -> Vec<[f64; 2]> {
    let t = k as f64 * 0.05;
    (0..13)
        .map(|v| {
            let x = -0.005 + v as f64 * (WIDTH + 0.01) / 12.0;
            let bend = (std::f64::consts::PI * x / WIDTH).sin();
            [
                x,
                1.5e-3 + 0.3e-3 * t.sin() * bend + 0.1e-3 * (2.0 * t).sin(),
            ]
        })
        .collect()
}

/// Everything a run computes, as bits: disks, energies, forces on walls and vertices, the
/// contacts that ended, the counters.
fn fingerprint(s: &Simulation) -> Vec<u64> {
    let mut v = Vec::new();
    for (p, (&th, &id)) in s
        .disks
        .packed
        .iter()
        .zip(s.disks.theta.iter().zip(&s.disks.id))
    {
        v.extend([p.x, p.y, p.vx, p.vy, p.omega, th].map(f64::to_bits));
        v.push(id as u64);
    }
    let e = s.energy();
    v.extend(
        [
            e.kinetic,
            e.stored,
            e.dissipated_parts.damping,
            e.dissipated_parts.sliding,
            e.dissipated_parts.rolling,
            e.gravity_work,
            e.boundary_work,
        ]
        .map(f64::to_bits),
    );
    for f in s
        .wall_forces_averaged()
        .iter()
        .chain(&s.vertex_forces_averaged())
    {
        v.extend(f.map(f64::to_bits));
    }
    for c in &s.completed {
        v.extend([c.start, c.end, c.max_overlap, c.max_normal_force].map(f64::to_bits));
    }
    v.extend([s.contact_count() as u64, s.broad.rebuilds, s.steps]);
    v
}

/// A dense layer of 28 disks by `rows`, spinning, pressed down (g = 50 m/s^2) onto the moving
/// boundary in a box, run for 80 windows with `threads` threads; returns it with the most
/// contacts seen at the end of a window.
fn run(model: ContactModel, threads: usize, rows: usize) -> (Simulation, usize) {
    // A hexagonal lattice of disks a little wider than its pitch: every disk touches its six
    // neighbours from the first step, so the sums over several contacts per disk are tested.
    let layer: Vec<_> = (0..28 * rows)
        .map(|k| {
            let (i, j, f) = (k % 28, k / 28, k as f64);
            let r = 1.0e-3 * (1.002 + 0.002 * (2.3 * f).sin());
            let x = 1.2e-3 + i as f64 * 2.0e-3 + (j % 2) as f64 * 1.0e-3;
            let y = 2.8e-3 + j as f64 * 3f64.sqrt() * 1.0e-3;
            disk(
                x,
                y,
                r,
                0.02 * (1.7 * f).cos(),
                -0.02 * f.sin(),
                10.0 * (0.3 * f).sin(),
            )
        })
        .collect();
    let walls = [([0.0, -0.01], [0.0, 0.1]), ([WIDTH, -0.01], [WIDTH, 0.1])];
    let mut s = sim(&layer, model, &walls, [0.0, -50.0]);
    s.set_threads(threads).unwrap();
    assert_eq!(s.threads(), threads);
    // A layer this small would stay on one thread by default; split it anyway.
    s.set_grain(BLOCK_ROWS);
    assert_eq!(s.threads_used(), threads);
    let dt = s.step_limits().default_step;
    let mut most = 0;
    for k in 0..80 {
        s.set_boundary_window(&boundary(k), &boundary(k + 1), 25.0 * dt)
            .unwrap();
        s.advance(25, dt);
        most = most.max(s.contact_count());
    }
    (s, most)
}

fn assert_thread_count_independent(model: ContactModel, rows: usize) {
    let (one, most) = run(model, 1, rows);
    // The layer spans several blocks per thread, so 2 and 3 threads really split the rows.
    let n = one.disks.len();
    assert!(n > 4 * BLOCK_ROWS, "{n} disks");
    assert!(
        n.div_ceil(span_rows(n)) >= 3,
        "{n} disks in spans of {}",
        span_rows(n)
    );
    // The run exercises what could differ: many contacts, on every kind of body, contacts that
    // end, rebuilds that reorder the disks.
    assert!(most > one.disks.len() / 2, "{most} contacts at most");
    for body in [Body::Wall(0), Body::Boundary(Feature::Face(0))] {
        let kind = std::mem::discriminant(&body);
        assert!(
            one.completed
                .iter()
                .any(|c| std::mem::discriminant(&c.b) == kind),
            "no {body} contact ended"
        );
    }
    assert!(
        one.completed.len() > 100,
        "{} contacts ended",
        one.completed.len()
    );
    assert!(one.broad.rebuilds > 3, "{} rebuilds", one.broad.rebuilds);
    let reference = fingerprint(&one);
    for threads in [2, 3] {
        let other = fingerprint(&run(model, threads, rows).0);
        assert!(other == reference, "{threads} threads differ from one");
    }
}

#[test]
fn linear_layer_with_friction_rolling_and_a_moving_boundary_is_identical_on_1_2_3_threads() {
    let mut model = with_rolling(linear(1e4, 0.4, 0.5, 2.0 / 7.0), 0.1);
    model.tangential_damping = 0.2;
    assert_thread_count_independent(model, 10);
}

#[test]
fn hertz_layer_with_friction_and_a_moving_boundary_is_identical_on_1_2_3_threads() {
    assert_thread_count_independent(hertz(1e8, 0.3, 0.5, 0.4), 10);
}

#[test]
fn a_layer_in_spans_of_several_blocks_is_identical_on_1_2_3_threads() {
    // 1120 disks: spans of two blocks, so pairs inside a span, pairs to the next span and the
    // blocks' dissipation sums within a span all take part.
    assert!(span_rows(28 * 40) > BLOCK_ROWS);
    let mut model = with_rolling(linear(1e4, 0.4, 0.5, 2.0 / 7.0), 0.1);
    model.tangential_damping = 0.2;
    assert_thread_count_independent(model, 40);
}

#[test]
fn threads_is_validated_and_named() {
    let scene = |threads: &str| {
        let text = format!(
            "depth = 0.01\nthreads = {threads}\n[contact]\nlaw = \"linear\"\n\
             normal_stiffness = 1e4\nrestitution = 0.5\n\
             [[particles]]\nx = 0.0\ny = 0.001\nradius = 0.001\ndensity = 2650.0\n"
        );
        interface::scene::parse_toml::<dem_solver::SceneConfig>("threads", &text)
    };
    for bad in ["0", "100000"] {
        let err = scene(bad).unwrap().validate().unwrap_err();
        assert!(err.to_string().contains("threads"), "{err}");
    }
    let two = scene("2").unwrap();
    two.validate().unwrap();
    let (sim, _) = two.build(std::path::Path::new(".")).unwrap();
    assert_eq!(sim.threads(), 2);
    let (sim, _) = scene("1")
        .unwrap()
        .build(std::path::Path::new("."))
        .unwrap();
    assert_eq!(sim.threads(), 1);
    // The grain: one disk, so the default keeps 2 threads to one; a grain of 1 splits it
    // (as far as whole blocks allow: one block, one thread); 0 is refused by name.
    assert_eq!(sim.grain(), dem_solver::parallel::DEFAULT_GRAIN);
    let grain = |g: &str| scene(&format!("2\nthread_grain = {g}")).unwrap();
    let err = grain("0").validate().unwrap_err();
    assert!(err.to_string().contains("thread_grain"), "{err}");
    let (sim, _) = grain("1").build(std::path::Path::new(".")).unwrap();
    assert_eq!((sim.grain(), sim.threads(), sim.threads_used()), (1, 2, 1));
}
