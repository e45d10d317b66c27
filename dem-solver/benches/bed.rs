//! Throughput on the LAMMPS peer's settled 2D bed (`benches/data/`, see its README) with the
//! peer's exact model: particle-steps per CPU-second on one core, memory per disk, for 1k, 10k
//! and a 100k bed of ten copies of the settled 10k bed in ten boxes side by side.
//!
//! `cargo bench -p dem-solver --bench bed` (add `-- 1k 10k` to choose beds). Run LAMMPS beside
//! it on the same machine: `OMP_NUM_THREADS=1 lmp -in in.bench -var tag 10k -var nsteps 2000`
//! in a copy of `benches/data/`.

use dem_solver::Simulation;
use dem_solver::body::DiskInit;
use dem_solver::cli::{LammpsBed, parse_lammps};
use dem_solver::contact_law::{ContactModel, Linear, LinearDamping, NormalModel};
use std::path::Path;
use std::time::Instant;

const DT: f64 = 2.25e-4;

/// The peer's model.inc: kn = 1e5, kt = 2/7 kn, gamma_n = 100 (mass-proportional), mu = 0.5.
fn model() -> ContactModel {
    ContactModel {
        normal: NormalModel::Linear(Linear {
            kn: 1e5,
            kt: 2.0 / 7.0 * 1e5,
            damping: LinearDamping::MassProportional { gamma_n: 100.0 },
        }),
        friction: 0.5,
        tangential_damping: 0.0,
        rolling: None,
    }
}

/// The peer's box: side walls at the given x (0 and the width for one bed), floor at y = 0
/// (unit depth, g = 1).
fn bed(disks: &[DiskInit], sides: &[f64], top: f64) -> Simulation {
    let width = sides.iter().cloned().fold(0.0, f64::max);
    let mut walls = vec![([0.0, 0.0], [width, 0.0])];
    walls.extend(sides.iter().map(|&x| ([x, 0.0], [x, 2.0 * top])));
    Simulation::new(disks, 1.0, [0.0, -1.0], model(), &walls, 0.2)
}

fn load(name: &str) -> LammpsBed {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("benches/data")
        .join(name);
    parse_lammps(&std::fs::read_to_string(&p).expect("bed file")).expect("bed")
}

/// Ten copies of the settled 10k bed in ten boxes side by side (a wall between neighbours, as
/// at the peer's box edges), so the 100k bed is as settled as the 10k one.
fn bed_100k() -> (Vec<DiskInit>, Vec<f64>, f64) {
    let b = load("settled_10k.data");
    let mut disks = Vec::new();
    for k in 0..10 {
        disks.extend(b.disks.iter().map(|d| DiskInit {
            x: d.x + k as f64 * b.xhi,
            ..*d
        }));
    }
    let sides = (0..=10).map(|k| k as f64 * b.xhi).collect();
    (disks, sides, b.yhi)
}

/// CPU time of this thread, s (`/proc/thread-self/schedstat`, ns resolution): the machine is
/// shared, so wall time alone would count other processes' time slices.
fn cpu_time() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(f64::NAN, |ns| ns * 1e-9)
}

fn peak_rss_kib() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

fn measure(name: &str, disks: &[DiskInit], sides: &[f64], top: f64, steps: usize) {
    let mut s = bed(disks, sides, top);
    // Warm up: the first steps build the list and let the history reload (the data files hold
    // none).
    s.advance(200, DT);
    let rebuilds = s.broad.rebuilds;
    // Finished contacts are a log the driver drains (the CLI into its report, the participant
    // each window); drain it here too so it does not count as the solver's memory.
    let mut finished = s.completed.len();
    s.completed = Vec::new();
    let (mut best, mut best_cpu) = (f64::MAX, f64::MAX);
    for _ in 0..3 {
        let (clock, cpu) = (Instant::now(), cpu_time());
        s.advance(steps, DT);
        best = best.min(clock.elapsed().as_secs_f64());
        best_cpu = best_cpu.min(cpu_time() - cpu);
        finished += s.completed.len();
        s.completed = Vec::new();
    }
    let n = s.disks.len();
    let rate = (steps * n) as f64 / best_cpu;
    let wall_rate = (steps * n) as f64 / best;
    let contacts = s.contact_count() as f64 / n as f64;
    let pairs = s.broad.pairs.len() as f64 / n as f64;
    println!(
        "{name:>5}: {n:>6} disks, {steps} steps in {best_cpu:.3} s CPU (best of 3): {rate:.3e} \
         particle-steps per CPU-second, {:.1} ns per particle-step (wall {best:.3} s: {wall_rate:.3e}/s), \
         {:.0} B/disk, {pairs:.2} listed pairs and {contacts:.2} contacts per disk, {} rebuilds in the \
         timed steps, {finished} contacts ended",
        1e9 / rate,
        s.memory_bytes() as f64 / n as f64,
        s.broad.rebuilds - rebuilds
    );
}

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with('-'))
        .collect();
    let want = |k: &str| args.is_empty() || args.iter().any(|a| a == k);
    if want("1k") {
        let b = load("settled_1k.data");
        measure("1k", &b.disks, &[0.0, b.xhi], b.yhi, 10_000);
    }
    if want("10k") {
        let b = load("settled_10k.data");
        measure("10k", &b.disks, &[0.0, b.xhi], b.yhi, 2_000);
    }
    if want("100k") {
        let (d, sides, top) = bed_100k();
        measure("100k", &d, &sides, top, 400);
    }
    if let Some(kib) = peak_rss_kib() {
        println!(
            "peak resident memory of the process: {:.1} MiB",
            kib as f64 / 1024.0
        );
    }
}
