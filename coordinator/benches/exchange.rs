//! The cost of the coupling itself: wall time per coupling step of the solver dummies (which
//! compute almost nothing), coupled over iceoryx2 against monolithic, for several spin budgets
//! of the spin-then-block wait. One coupling step is two command/reply round trips (one per
//! participant), so half the difference to monolithic is the cost of one exchange round trip.
//!
//! Then the same comparison on a scene of the paper's size (`gleb-free-vibration`: about 500
//! disks, a 40-element beam, 50 DEM substeps per coupling step), with the spin budgets, and the
//! per-participant compute and waiting times from `summary.json`.
//!
//! `cargo bench -p coordinator --bench exchange` (add `-- quick` for a short run, `-- paper` for
//! the paper-size part only). Needs the release binaries: `cargo build --release --workspace`.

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

/// Run the paper-size scene for `duration` s of simulated time; returns the summary.
fn paper(mode: Mode, spin_us: f64, duration: f64) -> serde_json::Value {
    let sets = vec![
        format!("duration={duration}"),
        format!("study.release_time={}", duration - 0.05),
        format!("coupling.spin_us={spin_us}"),
        "output.frame_interval=0.0".to_string(),
    ];
    let scene = Scene::load("gleb-free-vibration", &sets).expect("built-in scene");
    let out = std::env::temp_dir().join(format!("gleb-bench-paper-{}", std::process::id()));
    let opts = RunOptions {
        mode,
        out: out.clone(),
        progress: false,
        restart: None,
    };
    let summary = run(&scene, &opts).expect("run").summary;
    let _ = std::fs::remove_dir_all(out);
    summary
}

fn paper_part(quick: bool) {
    let duration = if quick { 0.35 } else { 0.45 };
    let steps = ((duration - 0.0) / 1.5e-4_f64).ceil();
    println!(
        "\npaper-size scene gleb-free-vibration, {duration} s simulated ({steps} coupling steps; wall time of the time loop)"
    );
    println!(
        "{:<12} {:>8} {:>9} {:>11} {:>11} {:>11} {:>11} {:>9}",
        "mode",
        "spin_us",
        "wall s",
        "dem comp s",
        "dem wait s",
        "fem comp s",
        "fem wait s",
        "overhead"
    );
    let row = |label: &str, spin: f64, s: &serde_json::Value, base: f64| {
        let p = &s["participants"];
        let wall = s["wall_time_s"].as_f64().unwrap_or(f64::NAN);
        println!(
            "{label:<12} {spin:>8} {wall:>9.3} {:>11.3} {:>11.3} {:>11.3} {:>11.3} {:>8.1}%",
            p["dem"]["compute_time_s"].as_f64().unwrap_or(f64::NAN),
            p["dem"]["wait_time_s"].as_f64().unwrap_or(f64::NAN),
            p["beam"]["compute_time_s"].as_f64().unwrap_or(f64::NAN),
            p["beam"]["wait_time_s"].as_f64().unwrap_or(f64::NAN),
            100.0 * (wall / base - 1.0)
        );
        wall
    };
    let mono = paper(Mode::Monolithic, 0.0, duration);
    let base = mono["wall_time_s"].as_f64().unwrap_or(f64::NAN);
    row("monolithic", 0.0, &mono, base);
    for spin in [0.0, 30.0, 300.0, 3000.0] {
        let s = paper(Mode::Coupled, spin, duration);
        row("coupled", spin, &s, base);
    }
}

fn main() {
    let quick = std::env::args().any(|a| a == "quick");
    if std::env::args().any(|a| a == "paper") {
        paper_part(quick);
        return;
    }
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
    paper_part(quick);
}
