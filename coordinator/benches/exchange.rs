//! The cost of the coupling itself: wall time per coupling step of the solver dummies (which
//! compute almost nothing), coupled over iceoryx2 against monolithic, for several spin budgets
//! of the spin-then-block wait. One coupling step is two command/reply round trips (one per
//! participant), so half the difference to monolithic is the cost of one exchange round trip.
//!
//! Then the same comparison on a scene of the paper's size (`gleb-free-vibration`: about 500
//! disks, a 40-element beam, 50 DEM substeps per coupling step): monolithic, coupled with the
//! default CPU placement and direct routing, coupled with every value through the coordinator,
//! coupled unplaced, and the parallel scheme, interleaved over several rounds, with the solvers'
//! compute times from `summary.json`.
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
    let (_, seconds) = run_scratch("dummy-oscillator", mode, &sets);
    seconds * 1e6 / steps as f64
}

/// Run the built-in `scene` with `sets` into a scratch folder (removed afterwards); returns the
/// summary and the wall time of the call.
fn run_scratch(scene: &str, mode: Mode, sets: &[String]) -> (serde_json::Value, f64) {
    let scene = Scene::load(scene, sets).expect("built-in scene");
    let out = std::env::temp_dir().join(format!("gleb-bench-{}", std::process::id()));
    let opts = RunOptions {
        mode,
        out: out.clone(),
        progress: false,
        restart: None,
    };
    let start = Instant::now();
    let summary = run(&scene, &opts).expect("run").summary;
    let seconds = start.elapsed().as_secs_f64();
    let _ = std::fs::remove_dir_all(out);
    (summary, seconds)
}

/// Run the paper-size scene for `duration` s of simulated time with extra `sets`; returns the
/// summary.
fn paper(mode: Mode, duration: f64, sets: &[&str]) -> serde_json::Value {
    let mut all = vec![
        format!("duration={duration}"),
        format!("study.release_time={}", duration - 0.05),
        "output.frame_interval=0.0".to_string(),
    ];
    all.extend(sets.iter().map(|s| s.to_string()));
    run_scratch("gleb-free-vibration", mode, &all).0
}

/// One measured run: wall time, the solvers' compute times, and what is left (the coupling's
/// cost plus the coordinator's own work: the same measure in both modes).
#[derive(Debug, Clone, Copy)]
struct Sample {
    wall: f64,
    dem_compute: f64,
    other: f64,
}

fn sample(s: &serde_json::Value) -> Sample {
    let p = &s["participants"];
    let f = |v: &serde_json::Value| v.as_f64().unwrap_or(f64::NAN);
    let wall = f(&s["wall_time_s"]);
    let dem_compute = f(&p["dem"]["compute_time_s"]);
    Sample {
        wall,
        dem_compute,
        other: wall - dem_compute - f(&p["beam"]["compute_time_s"]),
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// The paper-size comparison. Wall times on these virtual machines drift by tens of percent
/// over seconds (the host's load), far more than the effect measured, so the variants run
/// interleaved, round after round, and each coupled run is compared with the monolithic run of
/// its own round (the median of those ratios), besides the fastest run of each variant (noise
/// only ever adds time).
fn paper_part(quick: bool) {
    let duration = 0.45;
    let rounds = if quick { 2 } else { 7 };
    let steps = (duration / 1.5e-4_f64).ceil();
    println!(
        "\npaper-size scene gleb-free-vibration, {duration} s simulated ({steps} coupling steps, \
         time loop only), {rounds} interleaved rounds"
    );
    let serial = "coupling.scheme=\"serial-beam-first\"";
    let parallel = "coupling.scheme=\"parallel\"";
    let off = "coupling.placement=\"off\"";
    let via = "coupling.routing=\"coordinator\"";
    // (label, mode, sets, index of the monolithic variant it is compared with)
    let variants: [(&str, Mode, Vec<&str>, usize); 7] = [
        ("monolithic", Mode::Monolithic, vec![serial], 0),
        ("coupled", Mode::Coupled, vec![serial], 0),
        ("coupled, via coord.", Mode::Coupled, vec![serial, via], 0),
        ("coupled, unplaced", Mode::Coupled, vec![serial, off], 0),
        ("monolithic parallel", Mode::Monolithic, vec![parallel], 4),
        ("coupled parallel", Mode::Coupled, vec![parallel], 4),
        (
            "parallel, via coord.",
            Mode::Coupled,
            vec![parallel, via],
            4,
        ),
    ];
    let mut samples: Vec<Vec<Sample>> = vec![Vec::new(); variants.len()];
    for _ in 0..rounds {
        for (i, (_, mode, sets, _)) in variants.iter().enumerate() {
            samples[i].push(sample(&paper(*mode, duration, sets)));
        }
    }
    println!(
        "{:<20} {:>9} {:>9} {:>13} {:>13} {:>10} {:>10} {:>9}",
        "variant",
        "wall min",
        "wall med",
        "vs mono min",
        "vs mono med",
        "dem comp",
        "other",
        "coupling"
    );
    for (i, (label, _, _, base)) in variants.iter().enumerate() {
        let s = &samples[i];
        let b = &samples[*base];
        let min = |v: &[Sample]| v.iter().map(|x| x.wall).fold(f64::INFINITY, f64::min);
        let paired = median(s.iter().zip(b).map(|(x, y)| x.wall / y.wall).collect());
        let dem = median(
            s.iter()
                .zip(b)
                .map(|(x, y)| x.dem_compute / y.dem_compute)
                .collect(),
        );
        // What the coupling adds to the monolithic run of the same round, apart from the
        // solvers computing at another speed.
        let coupling = median(
            s.iter()
                .zip(b)
                .map(|(x, y)| (x.other - y.other) / y.wall)
                .collect(),
        );
        println!(
            "{label:<20} {:>8.3}s {:>8.3}s {:>+12.1}% {:>+12.1}% {:>9.3}x {:>9.3}s {:>+8.1}%",
            min(s),
            median(s.iter().map(|x| x.wall).collect()),
            100.0 * (min(s) / min(b) - 1.0),
            100.0 * (paired - 1.0),
            dem,
            median(s.iter().map(|x| x.other).collect()),
            100.0 * coupling,
        );
    }
    println!(
        "(dem comp: the DEM's compute time against the monolithic run of the same round, median; \
         other: wall time less both solvers' compute, median: the coupling's cost and the \
         coordinator's own work; coupling: other less the monolithic run's other, over its wall \
         time, median over rounds: what the coupling itself adds, whatever the host does to the \
         solvers' speed)"
    );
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
        for spin in [0.0, 30.0, 1000.0] {
            let coupled = per_step_us(Mode::Coupled, scheme, spin, steps);
            println!(
                "{scheme:<18} {spin:>9} {coupled:>12.2} {:>16.2}",
                (coupled - mono) / 2.0
            );
        }
    }
    paper_part(quick);
}
