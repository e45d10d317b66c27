//! Rolling resistance (Ai et al. 2011 type C) against the rigid-body predictions.
//!
//! A disk rolling without slip on a flat surface under a rolling moment `mu_r r N` decelerates at
//! `a = 2/3 mu_r g` (the moment and friction force share the deceleration through I = m r^2/2).
//! On a slope of angle `alpha` it stays at rest iff `tan(alpha) <= mu_r`; above, it rolls down
//! at `a = 2/3 g (sin(alpha) - mu_r cos(alpha))`.

mod common;
use common::*;

const R: f64 = 1e-3;
const KN: f64 = 1e4;
const G: f64 = 9.81;

/// A disk resting on the floor (at its equilibrium overlap) with gravity tilted by `alpha`,
/// i.e. on a slope of angle `alpha` running along +x downhill.
fn on_slope(alpha: f64, mu_r: f64, v0: f64, ct: f64) -> dem_solver::Simulation {
    let mut model = with_rolling(linear(KN, 0.5, 0.5, 0.8), mu_r);
    model.tangential_damping = ct;
    let g = [G * alpha.sin(), -G * alpha.cos()];
    let overlap = mass(R) * G * alpha.cos() / KN;
    sim(
        &[disk(0.0, R - overlap, R, v0, 0.0, -v0 / R)],
        model,
        &FLOOR,
        g,
    )
}

#[test]
fn a_rolling_disk_stops_where_the_model_predicts_and_stays() {
    let (mu_r, v0) = (0.05, 0.1);
    let mut s = on_slope(0.0, mu_r, v0, 0.0);
    let dt = s.step_limits().default_step;
    let a = 2.0 / 3.0 * mu_r * G;
    let (t_stop, x_stop) = (v0 / a, v0 * v0 / (2.0 * a));
    // Midway the speed is v0 - a t.
    let half = (0.5 * t_stop / dt) as usize;
    s.advance(half, dt);
    let v_mid = v0 - a * s.time;
    // The rolling spring loads for ~1e-3 rad before the moment reaches its limit: < 0.5 %.
    assert!(
        (s.disks.packed[0].vx - v_mid).abs() < 5e-3 * v0,
        "v {} vs {v_mid}",
        s.disks.packed[0].vx
    );
    s.advance((1.2 * t_stop / dt) as usize - half, dt);
    eprintln!(
        "rolling stop: x {:.6e} vs {x_stop:.6e} (rel err {:.1e})",
        s.disks.packed[0].x,
        (s.disks.packed[0].x - x_stop) / x_stop
    );
    assert!(
        (s.disks.packed[0].x - x_stop).abs() < 5e-3 * x_stop,
        "x {} vs {x_stop}",
        s.disks.packed[0].x
    );
    // At rest: neither creeping nor oscillating over the next 1 s.
    let x1 = s.disks.packed[0].x;
    s.advance((1.0 / dt) as usize, dt);
    assert!(
        (s.disks.packed[0].x - x1).abs() < 1e-9,
        "crept {} m",
        s.disks.packed[0].x - x1
    );
    assert!(s.disks.packed[0].vx.abs() < 1e-9 && (s.disks.packed[0].omega * R).abs() < 1e-9);
}

#[test]
fn a_disk_rests_below_the_critical_slope_and_rolls_above_it() {
    let mu_r: f64 = 0.1;
    let critical = mu_r.atan();
    // Below: after the springs load (a few 1e-8 m), no creep, no oscillation.
    let mut s = on_slope(0.8 * critical, mu_r, 0.0, 0.0);
    let dt = s.step_limits().default_step;
    s.advance((0.2 / dt) as usize, dt);
    let x1 = s.disks.packed[0].x;
    s.advance((2.0 / dt) as usize, dt);
    assert!(
        (s.disks.packed[0].x - x1).abs() < 1e-10,
        "crept {} m",
        s.disks.packed[0].x - x1
    );
    assert!(
        s.disks.packed[0].vx.abs() < 1e-9,
        "still moving at {} m/s",
        s.disks.packed[0].vx
    );
    assert!(x1.abs() < 1e-6, "moved {x1} m while loading the springs");
    // Above: rolls down at 2/3 g (sin - mu_r cos).
    for alpha in [1.3 * critical, 2.0 * critical] {
        let mut s = on_slope(alpha, mu_r, 0.0, 0.0);
        // The rolling spring is elastic for its first ~4e-4 rad, which lets the disk gain
        // ~2e-4 m/s before the moment reaches its limit; after that the acceleration is
        // constant, so measure it by second differences of x at 0.1, 0.2 and 0.3 s.
        let h = 0.1;
        let mut x = [0.0; 3];
        for xk in x.iter_mut() {
            s.advance((h / dt).round() as usize, dt);
            *xk = s.disks.packed[0].x;
        }
        let a = 2.0 / 3.0 * G * (alpha.sin() - mu_r * alpha.cos());
        let a_measured = (x[2] - 2.0 * x[1] + x[0]) / (h * h);
        eprintln!(
            "slope {alpha:.4} rad: a {a_measured:.6} vs {a:.6} (rel err {:.1e})",
            (a_measured - a) / a
        );
        // The undamped tangential spring's oscillation moves x by ~1e-8 m: < 1e-4 relative.
        assert!(
            (a_measured - a).abs() < 1e-3 * a,
            "{alpha}: a {a_measured} vs {a}"
        );
        // Rolling, not sliding: the slip velocity stays ~0.
        let slip = s.disks.packed[0].vx + s.disks.packed[0].omega * R;
        // The undamped tangential spring oscillates about its loaded stretch: ~1e-4 m/s.
        assert!(slip.abs() < 5e-3 * s.disks.packed[0].vx, "slip {slip}");
    }
}
