//! What the implicit scheme and step rejection cost the granular side besides its steps: one
//! `Mark` (a copy of its whole state into memory) and one `Rollback` (back to it), against one
//! coupling step of the same layer at rest, per scene. The implicit scheme sends one mark per
//! step and one rollback per iteration after the first; step rejection one mark per step.
//!
//! `cargo bench -p coordinator --bench rollback` (add `-- SCENE...` for other scenes). Builds and
//! settles each scene's layer first (seconds to a minute).

use std::time::Instant;

use coordinator::Scene;
use coordinator::registry::{self, Role};
use interface::{Client, Field, FieldSet, LocalLink};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with('-'))
        .collect();
    let scenes = if args.is_empty() {
        vec![
            "gleb-free-vibration".to_string(),
            "hard-heavy-layer".to_string(),
        ]
    } else {
        args
    };
    println!(
        "| scene | disks | step (ms) | mark (ms) | rollback (ms) | mark / step | rollback / step |"
    );
    println!("|---|---|---|---|---|---|---|");
    for name in scenes {
        let scene = Scene::load(&name, &[]).expect("scene");
        let dt = scene.coupling.dt;
        let beam = registry::build(Role::Beam, &scene, None).expect("beam");
        let dem = registry::build(Role::Dem, &scene, None).expect("layer");
        let disks = registry::facts(Role::Dem, &scene).disks;
        let mut b = Client::new("beam", LocalLink::new(beam));
        let mut d = Client::new("dem", LocalLink::new(dem));
        let n = b
            .handshake()
            .expect("handshake")
            .declaration
            .vertices
            .expect("beam vertices");
        d.handshake().expect("handshake");
        b.initialize(n).expect("initialize");
        d.initialize(n).expect("initialize");
        b.start(
            false,
            0.0,
            0.0,
            &[],
            FieldSet::of(&[Field::Position, Field::Velocity]),
        )
        .and_then(|()| b.finish())
        .expect("sample");
        let rest = b.field(Field::Position).expect("positions").to_vec();
        let force = FieldSet::of(&[Field::Force]);
        let rounds = 30;
        let (mut step, mut mark, mut rollback) = (Vec::new(), Vec::new(), Vec::new());
        for k in 0..rounds {
            let t = k as f64 * dt;
            let s = Instant::now();
            d.start(
                true,
                t,
                dt,
                &[(Field::WindowStart, &rest), (Field::WindowEnd, &rest)],
                force,
            )
            .and_then(|()| d.finish())
            .expect("step");
            step.push(s.elapsed().as_secs_f64());
            let s = Instant::now();
            d.mark(0).expect("mark");
            mark.push(s.elapsed().as_secs_f64());
            let s = Instant::now();
            d.rollback(0).expect("rollback");
            rollback.push(s.elapsed().as_secs_f64());
        }
        let (st, m, r) = (median(step), median(mark), median(rollback));
        println!(
            "| {name} | {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} |",
            disks.map_or("-".to_string(), |(n, _)| format!("{n:.0}")),
            1e3 * st,
            1e3 * m,
            1e3 * r,
            m / st,
            r / st
        );
    }
}
