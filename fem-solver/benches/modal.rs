//! Modal analysis time against the element count: five bending modes of a clamped-clamped
//! strip by the dense solver and by subspace iteration, and the highest frequency (the explicit
//! step). Run: `cargo bench -p fem-solver --bench modal`.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use fem_solver::Beam;
use fem_solver::config::{BeamConfig, Strip, Support};
use fem_solver::modal::{self, Method};
use std::hint::black_box;

fn strip(elements: usize) -> Beam {
    Beam::new(&BeamConfig::strip(
        Strip::STEEL,
        elements,
        [Support::Clamped, Support::Clamped],
    ))
    .expect("valid beam")
}

fn lowest_modes(c: &mut Criterion) {
    let mut group = c.benchmark_group("modal_5_modes");
    group.sample_size(10);
    for n in [10, 30, 100, 300, 450, 1000] {
        let beam = strip(n);
        for method in [Method::Dense, Method::SubspaceIteration] {
            if method == Method::Dense && 2 * n > modal::DENSE_LIMIT {
                continue;
            }
            group.bench_with_input(BenchmarkId::new(method.name(), n), &beam, |b, beam| {
                b.iter(|| black_box(modal::solve_by(beam, 5, method).expect("modes")))
            });
        }
    }
    group.finish();
}

fn highest_frequency(c: &mut Criterion) {
    let mut group = c.benchmark_group("modal_max_frequency");
    group.sample_size(10);
    for n in [10, 100, 300, 1000] {
        let beam = strip(n);
        group.bench_with_input(BenchmarkId::from_parameter(n), &beam, |b, beam| {
            b.iter(|| black_box(modal::max_frequency(beam)))
        });
    }
    group.finish();
}

criterion_group!(benches, lowest_modes, highest_frequency);
criterion_main!(benches);
