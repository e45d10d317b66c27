//! Step rejection end to end on lammps-dem: a coupled run with `coupling.adaptive = true` whose
//! steps are really rejected, rolled back and retried as two windows of half the step, against
//! the same run on dem-solver. Needs the `lammps` feature and the coordinator executable beside
//! this test (`cargo build -p coordinator`).
#![cfg(feature = "lammps")]

mod common;

use std::path::Path;
use std::process::Command;

/// A disk (r = 1 mm, 0.2 m/s down, e = 0.5, gravity) dropped on the solver dummies' rigid plate
/// (1 g on 100 N/m, 17 vertices 1.25 mm apart, the disk over the middle one), 200 steps of
/// 1e-4 s with the DEM first. From t = 1 ms the plate discards every step longer than 6e-5 s
/// (the dummy's planted fault, as a solver with its own step limit would): so the rejections
/// are set by time and window length alone, the same on either DEM, and with the DEM first
/// each one rolls back a window lammps-dem has taken (a replay of its window log). The
/// retries at 5e-5 s change the LAMMPS step, and after four calm steps the whole step is
/// tried again: the windows alternate in length through the flight, the bounces on the
/// moving plate and the rest.
const SCENE: &str = r#"
duration = 0.02
depth = 0.01
gravity = [0.0, -9.81]

[dem]
substeps = 20

[dem.contact]
law = "linear"
normal_stiffness = 2.0e4
restitution = 0.5
friction = 0.5

[[dem.particles]]
x = 0.01
y = 0.0015
radius = 0.001
density = 2650.0
vy = -0.2

[beam]
solver = "dummy-beam"

[dummy]
plate_mass = 1.0e-3
plate_stiffness = 100.0
width = 0.02
vertices = 17
layer_mass = 1.0          # unused: no dummy layer runs
contact_stiffness = 1.0   # unused
fault = { in = "beam", at = 1.0e-3, outcome = "discard", longer_than = 6.0e-5 }

[coupling]
dt = 1.0e-4
scheme = "serial-dem-first"
adaptive = true

[output]
interval = 1.0e-4
"#;

/// Run the scene with `sets` on `dem` into `out` (`mode`: dem-solver runs monolithic, in the
/// coordinator's process, which is bit-identical to coupled; lammps-dem runs coupled only); the
/// summary.
fn run(scene: &Path, dem: &str, mode: &str, out: &Path, sets: &[&str]) -> serde_json::Value {
    let mut cmd = Command::new(common::coordinator_exe());
    cmd.arg("run")
        .arg(scene)
        .args(["--quiet", "--mode", mode, "--out"])
        .arg(out)
        .args(["--set", &format!("dem.solver=\"{dem}\"")]);
    for s in sets {
        cmd.args(["--set", s]);
    }
    let o = cmd.output().unwrap();
    assert!(
        o.status.success(),
        "{dem}: {}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

/// The columns of `timeseries.csv` in `out`, by name.
fn series(out: &Path) -> Vec<(String, Vec<f64>)> {
    let text = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let mut cols = vec![Vec::new(); head.len()];
    for l in lines {
        for (c, v) in cols.iter_mut().zip(l.split(',')) {
            c.push(v.parse().unwrap());
        }
    }
    head.into_iter().zip(cols).collect()
}

/// The largest difference between the two runs' series `names`, over the largest value of each.
fn worst(a: &Path, b: &Path, names: &[&str]) -> Vec<(String, f64)> {
    let (a, b) = (series(a), series(b));
    let col =
        |s: &[(String, Vec<f64>)], name: &str| s.iter().find(|(n, _)| n == name).unwrap().1.clone();
    names
        .iter()
        .map(|&name| {
            let (x, y) = (col(&a, name), col(&b, name));
            assert_eq!(x.len(), y.len(), "{name}");
            let scale = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(scale > 0.0, "{name} is zero throughout");
            let d = x
                .iter()
                .zip(&y)
                .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
            (name.to_string(), d / scale)
        })
        .collect()
}

const SERIES: [&str; 6] = [
    "beam.w_mid",
    "beam.interface_work",
    "dem.kinetic_energy",
    "dem.gravity_work",
    "dem.boundary_work",
    "impulse_from_dem_y",
];

/// The windows lammps-dem replayed in the run in `out` (its `dem.json`).
fn replayed(out: &Path) -> u64 {
    let text = std::fs::read_to_string(out.join("dem.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["windows_replayed"].as_u64().unwrap()
}

/// DEM first, measured (22 Dec 2026): 48 rejections (all discarded by the plate), 190 steps
/// taken as two windows, on both DEMs; every compared series within 1e-12 of its largest value
/// (the plate's midspan deflection 6.5e-14, the impulse handed over 9.0e-13, the disk's kinetic
/// energy 5.0e-13); lammps-dem replayed 9504 windows. Bounded at 1e-9: both DEMs integrate the
/// same disk against the same straight boundary with the same arithmetic but sum the forces in
/// another order (LAMMPS's), as the drop tests, which agree to 12 digits. What the bound
/// catches: a rollback that is not exact, a retried window taken at the wrong step (2.7e-4 m
/// off within 650 windows, drop.rs), or a window that starts where the last one did not end
/// (with the DEM first every window does: the plate's motion is predicted, then corrected)
/// taken without the forces evaluated again at its start, as lammps-dem did before: the impulse
/// 6.4e-2 off, the kinetic energy 1.9e-2.
///
/// Implicit (the beam steps under a guessed force, both are rolled back while the guess is not
/// converged, and the rejections on top), measured: 408 iterations for the 200 steps and the
/// same 48 rejections on both DEMs, every series within 2.2e-12 (the boundary work), lammps-dem
/// replaying 3278 windows in all (a rollback of a step the beam discarded first replays none);
/// the same bound and reasons.
///
/// Beam first, the plate discards each step before the DEM takes it, so lammps-dem's rollbacks
/// restore the state it holds and replay nothing (measured: 0 windows), and the run is the run
/// of half windows throughout on lammps-dem (`coupling.dt = 5e-5` without rejection) to the
/// bit but for the flight before the fault, where whole windows round otherwise (measured:
/// gravity's work 9.3e-15 of its largest, the rest 0; bounded at 1e-12). Against dem-solver the
/// beam-first runs differ by 1e-4 (the impulse 9.6e-5, the kinetic energy 1.2e-4), as much with
/// windows of 5e-5 s without rejection, from the window where the first contact ends: not the
/// rejections' doing. Fed the same plate the two DEMs agree in that window to 6e-14; each with
/// its own, the plates differ by 1e-19 m there (the forces' round-off), and a contact's end is
/// discontinuous in the positions (docs/lammps-dem.md, Limits), so not compared here.
#[test]
fn rejected_steps_are_retried_at_half_windows_as_on_dem_solver() {
    let dir = std::env::temp_dir().join(format!("lammps-dem-adaptive-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("plate-drop.toml");
    std::fs::write(&scene, SCENE).unwrap();

    let ours = dir.join("dem");
    for scheme in ["serial-dem-first", "implicit"] {
        let set = format!("coupling.scheme=\"{scheme}\"");
        let theirs = dir.join(format!("lammps-{scheme}"));
        let summary = run(&scene, "lammps-dem", "coupled", &theirs, &[&set]);
        let reference = run(&scene, "dem-solver", "monolithic", &ours, &[&set]);
        let adaptive = &summary["adaptive"];
        println!("lammps-dem, {scheme}: adaptive {adaptive}");
        assert_eq!(summary["steps_done"], 200, "{summary:#}");
        assert_eq!(summary["stability"]["verdict"], "stable", "{summary:#}");
        assert!(adaptive["rejections"].as_u64().unwrap() > 10, "{adaptive}");
        assert_eq!(adaptive["smallest_dt_s"], 5e-5, "{adaptive}");
        assert_eq!(*adaptive, reference["adaptive"], "{scheme}");
        // The iterations alike (their worst residual is round-off: 2.3e-12 against 1.5e-12).
        assert_eq!(
            summary["implicit"]["iterations"], reference["implicit"]["iterations"],
            "{scheme}"
        );
        let windows = &series(&theirs)
            .into_iter()
            .find(|(n, _)| n == "coupling.windows")
            .unwrap()
            .1;
        assert_eq!(windows[5], 1.0, "before the fault");
        assert!(windows[20..].iter().all(|&w| w <= 2.0) && windows[20..].contains(&2.0));
        assert!(replayed(&theirs) > 0, "{scheme}: the rollbacks replay");
        for (name, d) in worst(&theirs, &ours, &SERIES) {
            println!("{scheme}, {name}: largest difference {d:.2e} of its largest value");
            assert!(d <= 1e-9, "{scheme}, {name}: {d:e}");
        }
    }

    let beam_first = "coupling.scheme=\"serial-beam-first\"";
    let (theirs, halves) = (dir.join("lammps-bf"), dir.join("lammps-halves"));
    let summary = run(&scene, "lammps-dem", "coupled", &theirs, &[beam_first]);
    let reference = run(&scene, "dem-solver", "monolithic", &ours, &[beam_first]);
    println!("lammps-dem, beam first: adaptive {}", summary["adaptive"]);
    assert_eq!(summary["steps_done"], 200, "{summary:#}");
    assert_eq!(summary["adaptive"], reference["adaptive"]);
    assert_eq!(replayed(&theirs), 0, "beam first: nothing to replay");
    let no_fault = "dummy.fault={in=\"beam\",at=1.0,outcome=\"discard\"}";
    let fixed = [
        beam_first,
        "coupling.adaptive=false",
        "coupling.dt=5e-5",
        no_fault,
    ];
    run(&scene, "lammps-dem", "coupled", &halves, &fixed);
    for (name, d) in worst(&theirs, &halves, &SERIES) {
        println!("beam first against half windows throughout, {name}: {d:.2e}");
        assert!(d <= 1e-12, "{name}: {d:e}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// The same run on two MPI ranks (`mpirun -np 2` through a two-line script, as a scene would
/// name it; skipped, saying so, without `mpirun`), DEM first and beam first: the rollbacks
/// replay on both ranks, the kept forces of a change of step are gathered by atom id over the
/// ranks, and the disk falls where the ranks meet (LAMMPS cuts the box across its longer side,
/// x, in the middle: x = 0.01 m, the disk's centre). Measured
/// (22 Dec 2026): every series the same bits as on one rank, both schemes (one disk: each sum
/// over the ranks has one term that is not zero). Bounded at 1e-12 of each series' largest
/// value, the ranks' sums being free to add in another order.
#[test]
fn two_ranks_take_the_rejections_as_one() {
    let Some(mpirun) = common::mpirun() else {
        println!(
            "two-rank step rejection skipped: no mpirun on PATH (apt-get install openmpi-bin)"
        );
        return;
    };
    let dir = std::env::temp_dir().join(format!("lammps-dem-adaptive-np2-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("plate-drop.toml");
    std::fs::write(&scene, SCENE).unwrap();
    let script = common::two_rank_script(&dir, &mpirun);
    let two_ranks = script.to_str().unwrap();
    for scheme in ["serial-dem-first", "serial-beam-first"] {
        let set = format!("coupling.scheme=\"{scheme}\"");
        let (one, two) = (
            dir.join(format!("{scheme}-1")),
            dir.join(format!("{scheme}-2")),
        );
        let a = run(&scene, "lammps-dem", "coupled", &one, &[&set]);
        let b = run(&scene, two_ranks, "coupled", &two, &[&set]);
        assert_eq!(a["adaptive"], b["adaptive"], "{scheme}");
        assert_eq!(replayed(&one), replayed(&two), "{scheme}");
        for (name, d) in worst(&two, &one, &SERIES) {
            println!("{scheme}, 2 ranks against 1, {name}: {d:.2e}");
            assert!(d <= 1e-12, "{scheme}, {name}: {d:e}");
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}
