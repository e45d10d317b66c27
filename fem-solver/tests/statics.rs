//! Static deflections against Euler-Bernoulli closed forms and the CalculiX reference.

mod common;

use common::*;
use fem_solver::config::{BeamConfig, Support};
use fem_solver::{Beam, analysis};

fn deflect(config: &BeamConfig) -> (Beam, Vec<f64>) {
    let beam = Beam::new(config).expect("valid beam");
    let d = analysis::static_deflection(&beam).expect("solvable");
    (beam, d)
}

/// Closed-form w(x) for a point load P at a (+y up) on the three support cases.
fn point_curve(ends: [Support; 2], p: f64, a: f64, x: f64) -> f64 {
    let b = L - a;
    match ends {
        CC => {
            // Mirror so the formula for x <= a applies.
            let (a, b, x) = if x <= a { (a, b, x) } else { (b, a, L - x) };
            p * b * b * x * x * (3.0 * a * L - (3.0 * a + b) * x) / (6.0 * L.powi(3) * EI)
        }
        SS => {
            let (b, x) = if x <= a { (b, x) } else { (a, L - x) };
            p * b * x * (L * L - b * b - x * x) / (6.0 * L * EI)
        }
        CANTILEVER => {
            if x <= a {
                p * x * x * (3.0 * a - x) / (6.0 * EI)
            } else {
                p * a * a * (3.0 * x - a) / (6.0 * EI)
            }
        }
        _ => unreachable!(),
    }
}

/// Closed-form w(x) under a uniform load q.
fn uniform_curve(ends: [Support; 2], q: f64, x: f64) -> f64 {
    match ends {
        CC => q * x * x * (L - x).powi(2) / (24.0 * EI),
        SS => q * x * (L.powi(3) - 2.0 * L * x * x + x.powi(3)) / (24.0 * EI),
        CANTILEVER => q * x * x * (6.0 * L * L - 4.0 * L * x + x * x) / (24.0 * EI),
        _ => unreachable!(),
    }
}

/// The textbook peak values: PL^3/192EI, PL^3/48EI, PL^3/3EI (midspan, midspan, tip),
/// qL^4/384EI, 5qL^4/384EI, qL^4/8EI. Hermite elements reproduce the exact solution at the
/// nodes for any work-equivalent load, so only round-off remains: tolerance 1e-9 relative.
#[test]
fn textbook_peaks_are_nodally_exact() {
    let (p, q) = (10.0, -50.0);
    for (ends, x, w_point, w_udl) in [
        (
            CC,
            L / 2.0,
            p * L.powi(3) / (192.0 * EI),
            q * L.powi(4) / (384.0 * EI),
        ),
        (
            SS,
            L / 2.0,
            p * L.powi(3) / (48.0 * EI),
            5.0 * q * L.powi(4) / (384.0 * EI),
        ),
        (
            CANTILEVER,
            L,
            p * L.powi(3) / (3.0 * EI),
            q * L.powi(4) / (8.0 * EI),
        ),
    ] {
        for elements in [2, 8, 40] {
            let mut c = strip(ends, elements);
            let at = if ends == CANTILEVER { L } else { L / 2.0 };
            c.loads = vec![point(at, p)];
            let (beam, d) = deflect(&c);
            let w = beam.centreline(x, &d)[1];
            assert!(
                rel(w, w_point) < 1e-9,
                "{ends:?} n={elements}: {w} vs {w_point}"
            );
            c.loads = vec![uniform(q)];
            let (beam, d) = deflect(&c);
            let w = beam.centreline(x, &d)[1];
            assert!(
                rel(w, w_udl) < 1e-9,
                "{ends:?} n={elements}: {w} vs {w_udl}"
            );
        }
    }
}

/// A point load between nodes, mapped with the shape functions: at every node the deflection
/// and rotation are still exact (round-off, 1e-9 of the peak); inside the loaded element the
/// cubic cannot follow the exact curve's kink in w''', and the error over the whole beam
/// shrinks as h^4 (measured at 10 elements: 0.12 % of the peak for clamped-clamped, 0.03 %
/// pinned, 0.01 % cantilever; 16-19 times less at 20 elements). Tolerance 0.2 %.
#[test]
fn point_load_between_nodes_follows_the_closed_form_curve() {
    let (p, a) = (10.0, 0.17); // 0.17 m is inside an element for 10 and 20 elements
    for ends in [CC, SS, CANTILEVER] {
        let mut previous = f64::NAN;
        for elements in [10, 20] {
            let mut c = strip(ends, elements);
            c.loads = vec![point(a, p)];
            let (beam, d) = deflect(&c);
            let peak = (0..=1000)
                .map(|k| point_curve(ends, p, a, L * k as f64 / 1000.0).abs())
                .fold(0.0, f64::max);
            for i in 0..beam.nodes() {
                let x = beam.node_x(i);
                let w = d[3 * i + 1];
                assert!(
                    (w - point_curve(ends, p, a, x)).abs() < 1e-9 * peak,
                    "{ends:?} node {i}"
                );
            }
            let err = (0..=1000)
                .map(|k| {
                    let x = L * k as f64 / 1000.0;
                    (beam.centreline(x, &d)[1] - point_curve(ends, p, a, x)).abs()
                })
                .fold(0.0, f64::max)
                / peak;
            eprintln!("{ends:?} n={elements}: max curve error / peak = {err:.3e}");
            assert!(err < 2e-3, "{ends:?} n={elements}: curve error {err}");
            if elements == 20 {
                // Doubling the mesh cuts the in-element error by 2^4 = 16 (accept >= 10).
                assert!(previous / err > 10.0, "{ends:?}: ratio {}", previous / err);
            }
            previous = err;
        }
    }
}

/// A uniform load: the FE curve between nodes differs from the quartic closed form by O(h^4)
/// (the element interpolates with cubics); at 40 elements the error is below 1e-5 of the peak.
#[test]
fn uniform_load_follows_the_closed_form_curve() {
    let q = -50.0;
    for ends in [CC, SS, CANTILEVER] {
        let mut c = strip(ends, 40);
        c.loads = vec![uniform(q)];
        let (beam, d) = deflect(&c);
        let peak = (0..=400)
            .map(|k| uniform_curve(ends, q, L * k as f64 / 400.0).abs())
            .fold(0.0, f64::max);
        for k in 0..=400 {
            let x = L * k as f64 / 400.0;
            let err = (beam.centreline(x, &d)[1] - uniform_curve(ends, q, x)).abs() / peak;
            assert!(err < 1e-5, "{ends:?} x={x}: {err}");
        }
    }
}

/// Against CalculiX (`data/static.csv`): the plane-stress continuum CPS8thin and the beam B32R
/// with nu = 0 agree with Euler-Bernoulli to 0.01 % and 0.15 %, so this model (which is exact
/// Euler-Bernoulli at the nodes) must match them within 0.02 % and 0.2 %. B32R with nu = 0.33 is
/// 2-4 % stiff for the clamped cases because CalculiX expands the beam into bricks whose
/// clamped section cannot contract sideways (an anticlastic constraint that does not vanish with
/// refinement): we assert that the difference is real, as the lesson, not as a target.
#[test]
fn agrees_with_calculix_statics() {
    let (h, rows) = csv("static.csv");
    let model = column(&h, &rows, "w_mid_ccx_m");
    for (r, w_ccx) in rows.iter().zip(model) {
        let (deck, bc, load, name) = (&r[0], &r[1], &r[2], &r[3]);
        let ends = if bc == "cc" { CC } else { SS };
        let mut c = strip(ends, 40);
        c.loads = vec![if load == "point" {
            point(L / 2.0, 10.0)
        } else {
            uniform(-50.0)
        }];
        let (beam, d) = deflect(&c);
        let w = beam.centreline(L / 2.0, &d)[1];
        let e = rel(w, w_ccx);
        eprintln!("{deck}: w_mid = {w:.7e}, ccx {w_ccx:.7e}, relative difference {e:.2e}");
        match name.as_str() {
            "CPS8thin" => assert!(e < 2e-4, "{deck}: {e}"),
            n if n.ends_with("_nu0") && !n.contains("nlgeom") => assert!(e < 2e-3, "{deck}: {e}"),
            n if n.starts_with("B32R_N") && bc == "cc" && !n.contains("nu0") => {
                assert!(
                    (0.015..0.05).contains(&e),
                    "{deck}: the B32R lesson changed: {e}"
                )
            }
            _ => {} // CPE8 (plane strain), CPS8wide, B31, U1, nlgeom: other physics.
        }
    }
}

/// The whole deflection curve against CalculiX's CPS8thin continuum (1001 points) and the
/// closed form in the same file. The continuum adds shear and local deformation under the load
/// and at the clamps (0.05 % of the static deflection by the README); measured 8e-5 (point) and
/// 3e-5 (uniform) of the peak, tolerance 5e-4. Against the closed form: 6e-9 and 4e-7, tolerance
/// 1e-5 (the uniform-load curve is quartic, the elements cubic: O(h^4)).
#[test]
fn agrees_with_calculix_curves() {
    for (file, load) in [
        ("curve_c1_cc_point_CPS8thin.csv", point(L / 2.0, 10.0)),
        ("curve_c2_cc_udl_CPS8thin.csv", uniform(-50.0)),
    ] {
        let (h, rows) = csv(file);
        let x = column(&h, &rows, "x_m");
        let w_ccx = column(&h, &rows, "w_ccx_m");
        let w_eb = column(&h, &rows, "w_EB_m");
        let mut c = strip(CC, 40);
        c.loads = vec![load];
        let (beam, d) = deflect(&c);
        let peak = w_eb.iter().fold(0.0_f64, |m, w| m.max(w.abs()));
        let (mut e_eb, mut e_ccx) = (0.0_f64, 0.0_f64);
        for i in 0..x.len() {
            let w = beam.centreline(x[i], &d)[1];
            e_eb = e_eb.max((w - w_eb[i]).abs() / peak);
            e_ccx = e_ccx.max((w - w_ccx[i]).abs() / peak);
            assert!((w - w_eb[i]).abs() < 1e-5 * peak, "{file} x={}: EB", x[i]);
            assert!((w - w_ccx[i]).abs() < 5e-4 * peak, "{file} x={}: ccx", x[i]);
        }
        eprintln!(
            "{file}: max |w - w_EB| / peak = {e_eb:.2e}, max |w - w_ccx| / peak = {e_ccx:.2e}"
        );
    }
}

/// A prescribed displacement: a clamped-free beam whose free end is held at w = 1 mm deflects
/// as a cantilever under the tip force P = 3 EI w / L^3 (the reaction), nodally exact.
#[test]
fn prescribed_tip_displacement_is_a_cantilever_tip_load() {
    let mut c = strip(CANTILEVER, 20);
    c.prescribed = vec![fem_solver::config::PrescribedConfig {
        x: L,
        dof: fem_solver::config::Dof::W,
        value: 1e-3,
    }];
    let (beam, d) = deflect(&c);
    let p = 3.0 * EI * 1e-3 / L.powi(3);
    for i in 0..beam.nodes() {
        let x = beam.node_x(i);
        assert!(
            (d[3 * i + 1] - point_curve(CANTILEVER, p, L, x)).abs() < 1e-12,
            "node {i}"
        );
    }
}
