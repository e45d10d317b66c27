//! Random beams: the dense and the large-mesh solvers agree, an independent dense solver
//! (nalgebra's symmetric QR) agrees with both, and the explicit step is never above the exact
//! critical step.

mod common;

use fem_solver::config::{BeamConfig, MassKind, RayleighDamping, Support};
use fem_solver::modal::{self, Method};
use fem_solver::{Beam, transient};
use nalgebra::DMatrix;
use proptest::prelude::*;

fn ends() -> impl Strategy<Value = [Support; 2]> {
    let support = prop_oneof![
        Just(Support::Clamped),
        Just(Support::Pinned),
        Just(Support::Free)
    ];
    [support.clone(), support]
}

prop_compose! {
    fn beam()(
        length in 0.05..3.0_f64,
        width in 0.005..0.2_f64,
        thickness in 0.0003..0.02_f64,
        youngs_modulus in 1e9..4e11_f64,
        density in 800.0..12000.0_f64,
        elements in 2..160_usize,
        ends in ends(),
        added in 0.0..5.0_f64,
        lumped in any::<bool>(),
    ) -> BeamConfig {
        BeamConfig {
            length,
            width,
            thickness,
            youngs_modulus,
            density,
            elements,
            ends,
            added_mass_per_length: added * density * width * thickness,
            origin: [0.0, 0.0],
            mass: if lumped { MassKind::Lumped } else { MassKind::Consistent },
            damping: RayleighDamping::default(),
            loads: Vec::new(),
            prescribed: Vec::new(),
        }
    }
}

/// All eigenvalues of the whole frame (axial and bending together) by nalgebra: Cholesky of M,
/// then its symmetric QR, increasing.
fn nalgebra_spectrum(beam: &Beam) -> Vec<f64> {
    let dense = |m: faer::Mat<f64>| DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)]);
    let k = dense(beam.stiffness_free().to_dense());
    let m = dense(beam.mass_free().to_dense());
    let l = m.cholesky().expect("positive definite mass").l();
    let l_inv = l.clone().try_inverse().expect("invertible factor");
    let a = &l_inv * k * l_inv.transpose();
    let a = (&a + a.transpose()) * 0.5;
    let mut ev: Vec<f64> = a.symmetric_eigenvalues().iter().copied().collect();
    ev.sort_by(f64::total_cmp);
    ev
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    /// Tolerances: frequencies to 1e-6 between solvers (each eigenvalue is proved to 1e-6 on
    /// omega^2 by its Sturm bracket, so two correct answers differ by at most that); nalgebra's
    /// eigenvalues of the whole frame carry eps lambda_max absolute, so the comparison is
    /// relative to the highest mode there; rigid-body modes (free ends) are compared as zero
    /// to 1e-3 of the first elastic frequency.
    #[test]
    fn solvers_agree_and_the_explicit_step_is_safe(config in beam()) {
        let beam = Beam::new(&config).expect("valid beam");
        let dense = modal::solve_by(&beam, 6, Method::Dense).expect("dense modes");
        let subspace = modal::solve_by(&beam, 6, Method::SubspaceIteration).expect("subspace modes");
        let (fd, fs) = (dense.frequencies_hz(), subspace.frequencies_hz());
        prop_assert_eq!(fd.len(), fs.len());
        let elastic = fd.iter().copied().find(|&f| f > 1e-3 * fd[fd.len() - 1]).unwrap_or(1.0);
        for (a, b) in fd.iter().zip(&fs) {
            if *a < 1e-3 * elastic {
                prop_assert!(*b < 1e-3 * elastic, "rigid: dense {:?} subspace {:?}", fd, fs);
            } else {
                prop_assert!((a - b).abs() <= 1e-6 * a, "dense {:?} subspace {:?}", fd, fs);
            }
        }
        // The order of the rigid-body modes (all at zero) is round-off; elastic ones must match.
        let families = |m: &modal::Modes| {
            let mut rigid: Vec<_> = (0..fd.len()).filter(|&i| fd[i] < 1e-3 * elastic).map(|i| m.families[i].name()).collect();
            rigid.sort_unstable();
            let elastic: Vec<_> = (0..fd.len()).filter(|&i| fd[i] >= 1e-3 * elastic).map(|i| m.families[i]).collect();
            (rigid, elastic)
        };
        prop_assert_eq!(families(&dense), families(&subspace));

        let spectrum = nalgebra_spectrum(&beam);
        let top = spectrum[spectrum.len() - 1];
        for (i, &f) in fd.iter().enumerate().filter(|(_, f)| **f >= 1e-3 * elastic) {
            let omega2 = (2.0 * std::f64::consts::PI * f).powi(2);
            prop_assert!(
                (omega2 - spectrum[i].max(0.0)).abs() <= 1e-9 * top + 1e-6 * omega2,
                "mode {}: {} against nalgebra's {}", i + 1, omega2, spectrum[i]
            );
        }
        let (omega_max, exact) = modal::max_frequency(&beam);
        prop_assert!(exact);
        prop_assert!((omega_max.powi(2) - top).abs() <= 1e-9 * top, "{} vs {}", omega_max.powi(2), top);
        // The patch bound is what larger meshes use: never below the exact value.
        let bound = modal::patch_bound(&beam, modal::PATCH_ELEMENTS);
        prop_assert!(bound >= omega_max * (1.0 - 1e-12), "bound {} exact {}", bound, omega_max);
        prop_assert!(transient::critical_step(&beam) <= 2.0 / top.sqrt() * (1.0 + 1e-9));
    }
}
