//! A wall's own friction (`[[walls]] friction`) against the rigid-body prediction.
//!
//! A disk launched along a wall at `v0` without spin slides: Coulomb friction `mu_w N` with the
//! wall's coefficient decelerates it at `mu_w g` and spins it up at `2 mu_w g / r` (I = m r^2/2)
//! until it rolls, at `t* = v0 / (3 mu_w g)` with `v = 2/3 v0` whatever `mu_w`. The scene is
//! built from its TOML, so the key, its default (the contact's friction) and its validation are
//! what is tested.

use dem_solver::{SceneConfig, Simulation};

const R: f64 = 1e-3;
const KN: f64 = 1e4;
const G: f64 = 9.81;
const RHO: f64 = 2650.0;
const DEPTH: f64 = 0.01;
const V0: f64 = 0.5;
/// The friction between disks, which a wall without its own key takes.
const MU_CONTACT: f64 = 0.5;

/// A disk resting on the floor wall y = 0 (at its equilibrium overlap, so the normal force is
/// its weight from the first step), moving at `V0` along it; `wall` is the wall's extra keys.
fn scene(wall: &str) -> SceneConfig {
    let m = RHO * std::f64::consts::PI * R * R * DEPTH;
    let y = R - m * G / KN;
    let text = format!(
        "depth = {DEPTH}\ngravity = [0.0, -{G}]\n\
         [contact]\nlaw = \"linear\"\nnormal_stiffness = {KN:e}\nrestitution = 0.5\n\
         friction = {MU_CONTACT}\n\
         [[particles]]\nx = 0.0\ny = {y:e}\nradius = {R:e}\ndensity = {RHO}\nvx = {V0}\n\
         [[walls]]\nfrom = [-1.0, 0.0]\nto = [1.0, 0.0]\n{wall}"
    );
    interface::scene::parse_toml("wall-friction", &text).unwrap()
}

fn build(wall: &str) -> (Simulation, f64) {
    scene(wall).build(std::path::Path::new(".")).unwrap()
}

/// The deceleration while sliding, the ratio of the wall's tangential to its normal reaction
/// then, and the speed once rolling.
fn slide(wall: &str) -> (f64, f64, f64) {
    let (mut s, dt) = build(wall);
    let (t1, t2) = (1e-3, 8e-3);
    s.advance((t1 / dt).round() as usize, dt);
    let (ta, va) = (s.time, s.disks.packed[0].vx);
    let f = s.wall_forces()[0];
    let ratio = f[0].abs() / f[1].abs();
    s.advance(((t2 - t1) / dt).round() as usize, dt);
    let decel = (va - s.disks.packed[0].vx) / (s.time - ta);
    // Rolling: the mean speed over 0.02 s (some 30 periods of the stuck tangential spring,
    // which rings undamped about it).
    s.advance((0.15 / dt).round() as usize, dt);
    let n = (0.02 / dt).round() as usize;
    let mut v_sum = 0.0;
    for _ in 0..n {
        s.step(dt);
        v_sum += s.disks.packed[0].vx;
    }
    (decel, ratio, v_sum / n as f64)
}

#[test]
fn a_disk_slides_along_a_wall_at_the_walls_own_friction() {
    for mu_w in [0.0, 0.2, 0.8] {
        let (decel, ratio, v_end) = slide(&format!("friction = {mu_w}\n"));
        // The slip's force is the Coulomb cap on a normal force that is the weight: only the
        // rounding of the integration is left.
        assert!(
            (decel - mu_w * G).abs() < 1e-6 * G,
            "mu_w {mu_w}: deceleration {decel} against {}",
            mu_w * G
        );
        assert!(
            (ratio - mu_w).abs() < 1e-9,
            "mu_w {mu_w}: F_t / F_n = {ratio}"
        );
        // Rolling at 2/3 v0 (frictionless: sliding on at v0).
        let expected = if mu_w > 0.0 { 2.0 / 3.0 * V0 } else { V0 };
        assert!(
            (v_end - expected).abs() < 1e-3 * V0,
            "mu_w {mu_w}: rolling at {v_end} against {expected}"
        );
    }
}

/// Without the key a wall takes the contact's friction: the same bits as a wall that names it.
#[test]
fn a_wall_without_its_own_friction_takes_the_contacts() {
    let (decel, ratio, _) = slide("");
    assert!((ratio - MU_CONTACT).abs() < 1e-9, "{ratio}");
    assert!((decel - MU_CONTACT * G).abs() < 1e-6 * G, "{decel}");
    let (mut a, dt) = build("");
    let (mut b, _) = build(&format!("friction = {MU_CONTACT}\n"));
    let n = (5e-3 / dt) as usize;
    a.advance(n, dt);
    b.advance(n, dt);
    let (p, q) = (&a.disks.packed[0], &b.disks.packed[0]);
    assert_eq!(
        [p.x, p.y, p.vx, p.vy, p.omega].map(f64::to_bits),
        [q.x, q.y, q.vx, q.vy, q.omega].map(f64::to_bits)
    );
    assert_eq!(
        a.wall_forces()[0].map(f64::to_bits),
        b.wall_forces()[0].map(f64::to_bits)
    );
}

#[test]
fn a_negative_or_unreadable_wall_friction_is_refused_by_name() {
    for bad in ["-0.1", "nan", "inf"] {
        let e = scene(&format!("friction = {bad}\n"))
            .validate()
            .unwrap_err();
        let text = e.to_string();
        assert!(text.contains("walls[0].friction"), "{bad}: {text}");
    }
}
