//! One coupling step of the default scene's strip (40 elements x 4 samples: 161 interface
//! vertices) as the coordinator drives it: read the force, step, write positions and velocities,
//! observe. `cargo bench -p modal-beam --bench step`.

use criterion::{Criterion, criterion_group, criterion_main};
use interface::{Field, Participant};

fn strip(modes: usize) -> modal_beam::ModalBeam {
    let text = format!(
        "[beam]\nlength = 0.2\nwidth = 0.01\nthickness = 0.001\nyoungs_modulus = 70e9\n\
         density = 2700.0\nelements = 40\nends = [\"clamped\", \"clamped\"]\n\
         samples_per_element = 4\nmodes = {modes}\n"
    );
    let table: toml::Table = text.parse().expect("bench scene");
    modal_beam::from_scene_table("bench", &table, None).expect("valid")
}

fn coupling_step(c: &mut Criterion) {
    for modes in [4, 20, 100] {
        let mut b = strip(modes);
        let n = b.vertex_count();
        b.initialize(n).unwrap();
        let force: Vec<[f64; 2]> = (0..n).map(|i| [1e-4 * i as f64, -2e-3]).collect();
        let (mut x, mut v) = (vec![[0.0; 2]; n], vec![[0.0; 2]; n]);
        let mut obs = vec![0.0; b.declare().observables.len()];
        let dt = 1.5e-4;
        c.bench_function(
            &format!("coupling_step/{modes}_modes_161_vertices"),
            |bench| {
                bench.iter(|| {
                    b.read(Field::Force, &force).unwrap();
                    let t = b.time();
                    b.do_step(t, dt).unwrap();
                    b.write(Field::Position, &mut x).unwrap();
                    b.write(Field::Velocity, &mut v).unwrap();
                    b.observe(&mut obs);
                })
            },
        );
    }
}

criterion_group!(benches, coupling_step);
criterion_main!(benches);
