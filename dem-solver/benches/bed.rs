//! Throughput on the LAMMPS peer's settled 2D beds (`benches/data/`, see its README) with the
//! peer's exact model: particle-steps per second and per CPU-second, memory per disk, for 1k,
//! 10k and 100k disks. The 100k bed is ten copies of the settled 10k bed side by side in one box
//! (walls at its ends only), settled again here (with a drag on every disk, as LAMMPS's `fix
//! viscous` settles a bed) until the kinetic energy per disk is below 1e-6 as the peer's beds
//! were, and cached as a LAMMPS data file,
//! `target/dem-beds/settled_100k.data`, so LAMMPS runs the very same bed (`in.bench -var tag
//! 100k` in a folder with that file); `100k-tiles` is the former stand-in, ten copies of the
//! settled 10k bed in ten boxes side by side.
//!
//! `cargo bench -p dem-solver --bench bed` (add `-- 1k 10k` to choose beds, `threads=1,2` for
//! the thread counts, `rounds=5` for the repetitions). The thread counts are measured in
//! alternating rounds on the same state, so a busy moment of the shared machine falls on all of
//! them; every round is printed, and the median. `peer` runs LAMMPS in every round too, right
//! after our runs, on the same bed and with as many MPI ranks as we have threads
//! (`OMP_NUM_THREADS=1 lmp -in in.bench -var tag 10k -var nsteps 2000` in a copy of
//! `benches/data/`, `mpirun -np 2 lmp ...` for two ranks; `lmp` and `mpirun` from the path),
//! and prints our rate over the peer's per round: the ratio of two runs seconds apart, which
//! a noisy machine disturbs less than either rate.

use dem_solver::Simulation;
use dem_solver::body::DiskInit;
use dem_solver::cli::{LammpsBed, parse_lammps};
use dem_solver::contact_law::{ContactModel, Linear, LinearDamping, NormalModel};
use dem_solver::packing::snapshot;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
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
/// at the peer's box edges): the stand-in for a 100k bed before one was settled.
fn bed_100k_tiles() -> (Vec<DiskInit>, Vec<f64>, f64) {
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

/// Most steps (of twice the bench's step) the 100k bed is settled for.
const SETTLE_100K_STEPS: u64 = 60_000;

/// Viscous drag on every disk while the 100k bed settles (velocities and spins decay at this
/// rate, 1/time unit; none in the bench itself), as LAMMPS's `fix viscous` settles a bed. The
/// bed's slowest elastic mode, its height breathing on the floor (period about 2.5), is hardly
/// damped by the peer's contact dashpot (0.2 % of critical), so without drag it swings at 1e-2
/// to 0.2 per disk for as long as we waited; this drag gives it 0.4 of critical, and leaves the
/// contacts' own dynamics (rate 350) to the dashpot.
const SETTLE_100K_DRAG: f64 = 2.0;

/// First line of the cached bed: a cache written by another settling procedure is remade.
const BED_100K_TITLE: &str =
    "LAMMPS data file: a 2D bed settled by dem-solver's bench (drag 2 until 1e-6 per disk)";

/// Where the settled 100k bed is cached.
fn bed_100k_path() -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../target"));
    target.join("dem-beds").join("settled_100k.data")
}

/// A bed as a LAMMPS `atom_style sphere` data file (`density` = mass over the sphere volume,
/// so mass = pi r^2 for our areal density 1), with its velocities and spins; numbers in
/// shortest round-trip form, so both codes read the same values.
fn lammps_data(disks: &[DiskInit], xhi: f64, yhi: f64) -> String {
    let mut t = format!(
        "{BED_100K_TITLE}\n\n{} atoms\n1 atom types\n\n0 {xhi} xlo xhi\n0 {yhi} ylo yhi\n-0.5 0.5 \
         zlo zhi\n\nAtoms # sphere\n\n",
        disks.len()
    );
    for (k, d) in disks.iter().enumerate() {
        let rho = d.density * std::f64::consts::PI * d.radius * d.radius
            / (4.0 / 3.0 * std::f64::consts::PI * d.radius.powi(3));
        let _ = writeln!(
            t,
            "{} 1 {} {rho} {} {} 0 0 0 0",
            k + 1,
            2.0 * d.radius,
            d.x,
            d.y
        );
    }
    t += "\nVelocities\n\n";
    for (k, d) in disks.iter().enumerate() {
        let _ = writeln!(t, "{} {} {} 0 0 0 {}", k + 1, d.vx, d.vy, d.omega);
    }
    t
}

/// The settled 100k bed: from the cache, else ten copies of the settled 10k bed side by side
/// in one box 1771 wide (walls at its ends only, floor at 0), settled again with the peer's
/// model and a drag ([`SETTLE_100K_DRAG`]) on `threads` threads at twice the bench's step (1/25
/// of the shortest contact, a third of the stable limit) until the kinetic energy per disk is
/// below 1e-6, as the peer's beds were; then cached. (A pour of 100k disks from a lattice at rest in a box of the 10k bed's
/// aspect did not come to rest in reasonable time: see docs/dem-solver.md.)
fn bed_100k(threads: usize) -> LammpsBed {
    let path = bed_100k_path();
    if let Ok(text) = std::fs::read_to_string(&path)
        && text.lines().next() == Some(BED_100K_TITLE)
    {
        return parse_lammps(&text).expect("cached 100k bed");
    }
    let b = load("settled_10k.data");
    let width = 10.0 * b.xhi;
    let disks: Vec<DiskInit> = (0..10)
        .flat_map(|k| {
            b.disks.iter().map(move |d| DiskInit {
                x: d.x + k as f64 * b.xhi,
                ..*d
            })
        })
        .collect();
    let count = disks.len();
    let mut sim = bed(&disks, &[0.0, width], b.yhi);
    sim.set_threads(threads).expect("threads");
    let (clock, dt, n) = (Instant::now(), 2.0 * DT, count as f64);
    eprintln!(
        "100k: settling {count} disks in one box {width} wide (cached at {})",
        path.display()
    );
    // The drag, applied every 10 steps as the exact decay over them.
    let decay = (-SETTLE_100K_DRAG * 10.0 * dt).exp();
    loop {
        for _ in 0..100 {
            sim.advance(10, dt);
            for p in &mut sim.disks.packed {
                p.vx *= decay;
                p.vy *= decay;
                p.omega *= decay;
            }
        }
        sim.completed = Vec::new();
        let (t, r) = sim.disks.kinetic_energy();
        let ke = (t + r) / n;
        eprintln!(
            "100k: t = {:.2}, kinetic energy per disk {ke:.2e}, {} contacts, {:.0} s",
            sim.time,
            sim.contact_count(),
            clock.elapsed().as_secs_f64()
        );
        assert!(sim.disks.is_finite(), "settling blew up");
        if ke < 1e-6 {
            break;
        }
        assert!(
            sim.steps < SETTLE_100K_STEPS,
            "the 100k bed did not settle below 1e-6 per disk in {SETTLE_100K_STEPS} steps"
        );
    }
    let settled = snapshot(&sim);
    let text = lammps_data(&settled, width, b.yhi);
    std::fs::create_dir_all(path.parent().unwrap()).expect("cache folder");
    std::fs::write(&path, &text).expect("cache the bed");
    parse_lammps(&text).expect("the written bed")
}

/// The LAMMPS peer, run beside our rounds (`peer`): `lmp` on one rank, `mpirun -np N lmp` on
/// N, in a scratch folder holding the deck and the beds.
struct Peer {
    dir: PathBuf,
}

impl Peer {
    /// The peer if `lmp` runs here, its folder filled with the deck and the beds we have.
    fn find() -> Result<Peer, String> {
        let ok = std::process::Command::new("lmp")
            .arg("-h")
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .status()
            .map_err(|e| {
                format!("cannot run `lmp` ({e}); install LAMMPS, e.g. apt-get install lammps")
            })?;
        if !ok.success() {
            return Err(format!("`lmp -h` failed ({ok})"));
        }
        let dir = bed_100k_path().with_file_name("peer");
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/data");
        let peer = Peer { dir };
        for f in [
            "in.bench",
            "model.inc",
            "settled_1k.data",
            "settled_10k.data",
        ] {
            peer.add(&data.join(f))?;
        }
        Ok(peer)
    }

    /// Put `file` (a deck or a bed) in the peer's folder.
    fn add(&self, file: &Path) -> Result<(), String> {
        let to = self.dir.join(file.file_name().expect("a file"));
        std::fs::copy(file, &to)
            .map(|_| ())
            .map_err(|e| format!("{} -> {}: {e}", file.display(), to.display()))
    }

    /// Particle-steps per second (wall clock) of `steps` steps of bed `tag` on `ranks` ranks:
    /// steps times atoms over LAMMPS's loop time.
    fn rate(&self, tag: &str, steps: usize, ranks: usize) -> Result<f64, String> {
        let mut cmd = if ranks > 1 {
            let mut c = std::process::Command::new("mpirun");
            c.args(["-np", &ranks.to_string(), "lmp"]);
            c
        } else {
            std::process::Command::new("lmp")
        };
        // Open MPI refuses to run as root without these (other MPIs ignore them).
        cmd.env("OMPI_ALLOW_RUN_AS_ROOT", "1")
            .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1");
        cmd.args(["-in", "in.bench", "-var", "tag", tag, "-var", "nsteps"])
            .arg(steps.to_string())
            .args(["-log", "none"])
            .env("OMP_NUM_THREADS", "1")
            .current_dir(&self.dir);
        let out = cmd
            .output()
            .map_err(|e| format!("cannot run the peer: {e}"))?;
        let text = String::from_utf8_lossy(&out.stdout);
        // "Loop time of 0.159681 on 1 procs for 1000 steps with 1000 atoms"
        let line = text
            .lines()
            .find(|l| l.starts_with("Loop time of"))
            .ok_or_else(|| {
                // LAMMPS prints its errors on stdout, MPI on stderr.
                let err = String::from_utf8_lossy(&out.stderr);
                let mut tail: Vec<&str> = text.lines().chain(err.lines()).rev().take(3).collect();
                tail.reverse();
                format!(
                    "no loop time in the peer's output ({}): {}",
                    out.status,
                    tail.join(" | ")
                )
            })?;
        let w: Vec<&str> = line.split_whitespace().collect();
        let num = |k: usize| w.get(k).and_then(|v| v.parse::<f64>().ok());
        match (num(3), num(8), num(11)) {
            (Some(t), Some(n), Some(atoms)) if t > 0.0 => Ok(n * atoms / t),
            _ => Err(format!("cannot read the peer's line `{line}`")),
        }
    }
}

/// CPU time of this process (all its threads), s, from `/proc/self/stat` (clock ticks): the
/// machine is shared, so wall time alone would count other processes' time slices.
fn cpu_time() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // Fields after the command name (which is in parentheses): utime and stime are 14 and 15.
    let rest = stat.rsplit(')').next().unwrap_or("");
    let f: Vec<f64> = rest
        .split_whitespace()
        .skip(11)
        .take(2)
        .filter_map(|v| v.parse().ok())
        .collect();
    if f.len() == 2 {
        (f[0] + f[1]) / 100.0
    } else {
        f64::NAN
    }
}

fn peak_rss_kib() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Run `steps` steps of the bed with every thread count, `rounds` times in turn; print each
/// round's wall-clock rate and the CPU time, then the medians.
fn measure(
    name: &str,
    disks: &[DiskInit],
    (sides, top): (&[f64], f64),
    steps: usize,
    threads: &[usize],
    rounds: usize,
    peer: Option<&Peer>,
) {
    let mut sims: Vec<Simulation> = threads
        .iter()
        .map(|&t| {
            let mut s = bed(disks, sides, top);
            s.set_threads(t).expect("threads");
            // Warm up: the first steps build the list and let the history reload (the data
            // files hold none).
            s.advance(200, DT);
            // Finished contacts are a log the driver drains (the CLI into its report, the
            // participant each window); drain it here too so it does not count as memory.
            s.completed = Vec::new();
            s
        })
        .collect();
    let n = disks.len();
    let work = (steps * n) as f64;
    let mut wall = vec![Vec::new(); threads.len()];
    let mut cpu = vec![Vec::new(); threads.len()];
    let mut per_cpu = vec![Vec::new(); threads.len()];
    let mut ratio = vec![Vec::new(); threads.len()];
    for round in 0..rounds {
        let mut line = format!("{name:>5} round {round}:");
        for (k, s) in sims.iter_mut().enumerate() {
            let (clock, c0) = (Instant::now(), cpu_time());
            s.advance(steps, DT);
            let (w, c) = (clock.elapsed().as_secs_f64(), cpu_time() - c0);
            s.completed = Vec::new();
            wall[k].push(work / w);
            cpu[k].push(c / w);
            per_cpu[k].push(work / c);
            line += &format!(
                "  {}t {:.3e}/s ({:.2} cores busy)",
                threads[k],
                work / w,
                c / w
            );
        }
        if let Some(peer) = peer {
            for (k, &t) in threads.iter().enumerate() {
                match peer.rate(name, steps, t) {
                    Ok(rate) => {
                        let ours = wall[k][round];
                        ratio[k].push(ours / rate);
                        line += &format!("  LAMMPS {t}r {rate:.3e}/s (ours {:.2}x)", ours / rate);
                    }
                    Err(e) => line += &format!("  LAMMPS {t}r: {e}"),
                }
            }
        }
        println!("{line}");
    }
    for (k, s) in sims.iter().enumerate() {
        let (mut lo, mut hi) = (f64::MAX, 0.0_f64);
        for r in &wall[k] {
            lo = lo.min(*r);
            hi = hi.max(*r);
        }
        let rate = median(&mut wall[k]);
        let mem = s.memory();
        println!(
            "{name:>5}: {n:>6} disks, {steps} steps, {} thread(s): median {rate:.3e} particle-steps/s \
             wall-clock ({lo:.3e} to {hi:.3e}), {:.1} ns per particle-step, {:.2} cores busy \
             ({:.3e} per CPU-second), \
             {:.0} B/disk (disks {:.0}, pairs {:.0}, sweep scratch {:.0}, other {:.0}), {:.2} listed pairs ({:.0} % leave their span) and {:.2} contacts per \
             disk, {} rebuilds",
            threads[k],
            1e9 / rate,
            median(&mut cpu[k]),
            median(&mut per_cpu[k]),
            mem.total() as f64 / n as f64,
            mem.disks as f64 / n as f64,
            mem.pairs as f64 / n as f64,
            mem.sweep_scratch as f64 / n as f64,
            mem.other as f64 / n as f64,
            s.broad.pairs.len() as f64 / n as f64,
            100.0 * s.broad.pairs.crossings() as f64 / s.broad.pairs.len().max(1) as f64,
            s.contact_count() as f64 / n as f64,
            s.broad.rebuilds
        );
    }
    for (k, r) in ratio.iter_mut().enumerate().filter(|(_, r)| !r.is_empty()) {
        let each: Vec<String> = r.iter().map(|x| format!("{x:.2}")).collect();
        println!(
            "{name:>5}: ours on {} thread(s) over LAMMPS on as many ranks, per round {each:?}, median \
             {:.2}",
            threads[k],
            median(r)
        );
    }
    if threads.len() > 1 {
        // Speed-up per round against the first thread count: the pairs share the machine's
        // state of the moment.
        let mut r: Vec<f64> = (0..rounds).map(|k| wall[1][k] / wall[0][k]).collect();
        let each: Vec<String> = r.iter().map(|x| format!("{x:.2}")).collect();
        println!(
            "{name:>5}: speed-up {}t / {}t per round {each:?}, median {:.2}",
            threads[1],
            threads[0],
            median(&mut r)
        );
    }
}

fn main() {
    let all: Vec<String> = std::env::args().skip(1).collect();
    let opt = |key: &str| {
        all.iter()
            .find_map(|a| a.strip_prefix(&format!("{key}=")).map(str::to_string))
    };
    let threads: Vec<usize> = opt("threads")
        .unwrap_or_else(|| "1,2".into())
        .split(',')
        .map(|t| t.parse().expect("threads=1,2"))
        .collect();
    let rounds: usize = opt("rounds").map_or(3, |r| r.parse().expect("rounds=N"));
    let args: Vec<&String> = all
        .iter()
        .filter(|a| !a.starts_with('-') && !a.contains('='))
        .collect();
    let beds = ["1k", "10k", "100k", "100k-tiles"];
    if let Some(a) = args
        .iter()
        .find(|a| !beds.contains(&a.as_str()) && a.as_str() != "peer")
    {
        eprintln!("unknown argument `{a}`: beds are {beds:?}, options peer, threads=, rounds=");
        std::process::exit(2);
    }
    let want =
        |k: &str| !args.iter().any(|a| beds.contains(&a.as_str())) || args.iter().any(|a| *a == k);
    let peer = if args.iter().any(|a| *a == "peer") {
        match Peer::find() {
            Ok(p) => Some(p),
            Err(e) => {
                eprintln!("peer: {e}; measuring ours alone");
                None
            }
        }
    } else {
        None
    };
    if want("1k") {
        let b = load("settled_1k.data");
        measure(
            "1k",
            &b.disks,
            (&[0.0, b.xhi], b.yhi),
            10_000,
            &threads,
            rounds,
            peer.as_ref(),
        );
    }
    if want("10k") {
        let b = load("settled_10k.data");
        measure(
            "10k",
            &b.disks,
            (&[0.0, b.xhi], b.yhi),
            2_000,
            &threads,
            rounds,
            peer.as_ref(),
        );
    }
    if want("100k") {
        let b = bed_100k(*threads.iter().max().unwrap_or(&1));
        // The peer reads the bed we wrote (or read from the cache).
        let peer = peer.as_ref().filter(|p| {
            p.add(&bed_100k_path())
                .map_err(|e| eprintln!("peer: {e}; measuring ours alone"))
                .is_ok()
        });
        measure(
            "100k",
            &b.disks,
            (&[0.0, b.xhi], b.yhi),
            400,
            &threads,
            rounds,
            peer,
        );
    }
    if args.iter().any(|a| *a == "100k-tiles") {
        let (d, sides, top) = bed_100k_tiles();
        // No data file of the tiles for the peer.
        measure("100kt", &d, (&sides, top), 400, &threads, rounds, None);
    }
    if let Some(kib) = peak_rss_kib() {
        println!(
            "peak resident memory of the process: {:.1} MiB",
            kib as f64 / 1024.0
        );
    }
}
