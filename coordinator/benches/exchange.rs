//! The cost of the coupling itself: wall time per coupling step of the solver dummies (which
//! compute almost nothing), coupled over iceoryx2 against monolithic, for several spin budgets
//! of the spin-then-block wait. One coupling step is two command/reply round trips (one per
//! participant), so half the difference to monolithic is the cost of one exchange round trip.
//!
//! `cargo bench -p coordinator --bench exchange` (add `-- quick` for a short run).

use std::time::Instant;

use coordinator::{Mode, RunOptions, Scene, run};

fn per_step_us(mode: Mode, scheme: &str, spin_us: f64, steps: u64) -> f64 {
    let dt = 1e-4;
    let sets = vec![
        format!("duration={}", steps as f64 * dt),
        format!("coupling.scheme=\"{scheme}\""),
        format!("coupling.spin_us={spin_us}"),
        "output.interval=0.01".to_string(),
    ];
    let scene = Scene::load("dummy-oscillator", &sets).expect("built-in scene");
    let out = std::env::temp_dir().join(format!("gleb-bench-exchange-{}", std::process::id()));
    let opts = RunOptions {
        mode,
        out: out.clone(),
        progress: false,
        restart: None,
    };
    let start = Instant::now();
    run(&scene, &opts).expect("run");
    let us = start.elapsed().as_secs_f64() * 1e6 / steps as f64;
    let _ = std::fs::remove_dir_all(out);
    us
}

fn main() {
    let quick = std::env::args().any(|a| a == "quick");
    let steps = if quick { 2_000 } else { 20_000 };
    println!("coupling step of the solver dummies, wall time per step (us), {steps} steps");
    println!(
        "{:<18} {:>9} {:>12} {:>16}",
        "scheme", "spin_us", "per step", "per round trip"
    );
    for scheme in ["serial-dem-first", "parallel"] {
        let mono = per_step_us(Mode::Monolithic, scheme, 0.0, steps);
        println!("{scheme:<18} {:>9} {mono:>12.2} {:>16}", "monolithic", "-");
        for spin in [0.0, 10.0, 30.0, 100.0, 300.0] {
            let coupled = per_step_us(Mode::Coupled, scheme, spin, steps);
            println!(
                "{scheme:<18} {spin:>9} {coupled:>12.2} {:>16.2}",
                (coupled - mono) / 2.0
            );
        }
    }
}
