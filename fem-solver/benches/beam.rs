//! Cost of the beam against the mesh size: assembly plus factorization, and one transient
//! step with a reused factorization. Both should grow linearly with the number of elements
//! (banded matrices, no fill). Run: `cargo bench -p fem-solver --bench beam`.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use fem_solver::config::{BeamConfig, Strip, Support};
use fem_solver::{Beam, Integrator, Scheme};
use std::hint::black_box;

fn strip(elements: usize) -> BeamConfig {
    BeamConfig::strip(
        Strip::REFERENCE,
        elements,
        [Support::Clamped, Support::Clamped],
    )
}

const SIZES: [usize; 4] = [10, 100, 1_000, 10_000];

fn assembly_and_factorization(c: &mut Criterion) {
    let mut group = c.benchmark_group("assemble_factorize");
    for n in SIZES {
        let config = strip(n);
        group.bench_with_input(BenchmarkId::from_parameter(n), &config, |b, config| {
            b.iter(|| {
                let beam = Beam::new(black_box(config)).expect("valid beam");
                // Newmark's effective matrix for dt = 1e-5 s.
                black_box(beam.factorize(1.0, 4e10, 2e5).expect("positive definite"))
            });
        });
    }
    group.finish();
}

fn transient_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("newmark_step");
    for n in SIZES {
        let beam = Beam::new(&strip(n)).expect("valid beam");
        let dofs = beam.dof_count();
        let mut f = vec![0.0; dofs];
        f[3 * (n / 2) + 1] = 10.0;
        let mut integrator = Integrator::new(
            beam,
            Scheme::Newmark,
            0.0,
            vec![0.0; dofs],
            vec![0.0; dofs],
            &f,
        )
        .expect("integrator");
        // The first step factorizes; the measured ones reuse it.
        integrator.step(1e-5, &f, &f).expect("step");
        group.bench_function(BenchmarkId::from_parameter(n), |b| {
            b.iter(|| black_box(integrator.step(1e-5, &f, &f).expect("step")));
        });
    }
    group.finish();
}

criterion_group!(benches, assembly_and_factorization, transient_step);
criterion_main!(benches);
