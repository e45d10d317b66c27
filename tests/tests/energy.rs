//! The energy balance of the coupled system closes: each solver's own ledger closes, and the
//! energy the interface creates (work of the boundary on the disks plus work of the disks on the
//! beam) vanishes as the coupling step shrinks.

use coordinator::Mode;
use gleb_tests::{Series, run_scene, temp_dir};

const SCENE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/small-layer.toml");

struct Balance {
    interface_error: f64,
    boundary_work: f64,
    dem_residual: f64,
    dem_dissipated: f64,
    beam_residual: f64,
}

fn balance(dt: f64, substeps: u32) -> Balance {
    let out = temp_dir(&format!("energy-{dt:e}"));
    let sets: Vec<String> = vec![
        "duration=0.06".into(),
        format!("coupling.dt={dt:e}"),
        format!("dem.substeps={substeps}"),
        "output.frame_interval=0.0".into(),
        "dem.contact.rolling_friction=0.0".into(),
    ];
    run_scene(SCENE, Mode::Monolithic, &out, &sets, None);
    let s = Series::read(&out);
    let last = |c: &str| *s.col(c).last().unwrap();
    let first = |c: &str| s.col(c)[0];
    let dem = |at: &dyn Fn(&str) -> f64| {
        at("dem.kinetic_energy") + at("dem.stored_energy") + at("dem.dissipated_energy")
            - at("dem.gravity_work")
            - at("dem.boundary_work")
    };
    let beam = |at: &dyn Fn(&str) -> f64| {
        at("beam.kinetic_energy") + at("beam.elastic_energy") + at("beam.damping_dissipation")
            - at("beam.interface_work")
            - at("beam.external_work")
    };
    Balance {
        interface_error: last("dem.boundary_work") + last("beam.interface_work"),
        boundary_work: last("dem.boundary_work"),
        dem_residual: dem(&last) - dem(&first),
        dem_dissipated: last("dem.dissipated_energy"),
        beam_residual: beam(&last) - beam(&first),
    }
}

#[test]
fn the_coupled_energy_balance_closes_as_the_coupling_step_shrinks() {
    // The DEM step stays 3 us; the coupling step halves from 3e-4 s to 3.75e-5 s.
    let runs: Vec<Balance> = [(3e-4, 100), (1.5e-4, 50), (7.5e-5, 25), (3.75e-5, 12)]
        .into_iter()
        .map(|(dt, n)| balance(dt, n))
        .collect();
    for (k, b) in runs.iter().enumerate() {
        eprintln!(
            "run {k}: interface energy error {:.3e} J of {:.3e} J boundary work; DEM ledger \
             residual {:.3e} J ({:.3e} J dissipated); beam ledger residual {:.3e} J",
            b.interface_error, b.boundary_work, b.dem_residual, b.dem_dissipated, b.beam_residual
        );
        // Each solver's own ledger: the DEM's closes to round-off (trapezoidal bookkeeping of
        // every force it applies); the beam's residual is generalized-alpha's numerical
        // dissipation, which may only remove energy.
        assert!(
            b.dem_residual.abs() < 1e-3 * b.dem_dissipated,
            "DEM ledger open"
        );
        assert!(
            b.beam_residual <= 1e-15,
            "the beam created energy: {:e}",
            b.beam_residual
        );
    }
    // The interface: the beam takes the previous window's force (serial beam-first), so the
    // work mismatch is a first-order coupling error that must fall with the step. Each run
    // settles its own packing (the coupling step changes the trajectory), so one halving's
    // factor scatters about 2 (observed 4.7, 2.0, 4.1 with the DEM's earlier summation order,
    // 2.9, 1.46, 4.1 with its span partials): required, every halving lowers the error and the
    // least-squares order over the four steps is at least 0.8 (observed 1.68 and 1.29), which a
    // coupling error that does not converge (order 0) cannot pass.
    for w in runs.windows(2) {
        let gain = w[0].interface_error.abs() / w[1].interface_error.abs();
        assert!(
            gain > 1.0,
            "interface energy error grew when the step halved ({gain:.2})"
        );
    }
    let points: Vec<(f64, f64)> = [3e-4_f64, 1.5e-4, 7.5e-5, 3.75e-5]
        .iter()
        .zip(&runs)
        .map(|(dt, b)| (dt.ln(), b.interface_error.abs().ln()))
        .collect();
    let order = gleb_tests::slope(&points);
    assert!(
        order >= 0.8,
        "interface energy error converges at order {order:.2} in the coupling step"
    );
    let finest = runs.last().unwrap();
    assert!(
        finest.interface_error.abs() < 0.01 * finest.boundary_work.abs(),
        "the interface creates {:.2} % of the work it transmits",
        100.0 * finest.interface_error / finest.boundary_work
    );
}
