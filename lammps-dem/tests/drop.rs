//! A disk dropped on the boundary, on LAMMPS and on dem-solver, against the closed form of the
//! linear spring-dashpot. Needs the `lammps` feature (`cargo test -p lammps-dem --features
//! lammps`); without it this file is empty and `.ci/run` says the LAMMPS tests were skipped.
#![cfg(feature = "lammps")]

use dem_solver::contact_law::damping_ratio;
use interface::{Field, Participant, StepOutcome};

const R: f64 = 1.0e-3;
const KN: f64 = 2.0e4;
const DENSITY: f64 = 2650.0;
const DEPTH: f64 = 0.01;
const V: f64 = 0.2;
const GAP: f64 = 0.5e-3;

fn scene(e: f64, gravity: f64, vx: f64) -> toml::Table {
    format!(
        "depth = {DEPTH}\ngravity = [0.0, {gravity}]\n[dem]\nsubsteps = 20\n\
         [dem.contact]\nlaw = \"linear\"\nnormal_stiffness = {KN}\nrestitution = {e}\n\
         friction = 0.5\n\
         [[dem.particles]]\nx = 0.0\ny = {}\nradius = {R}\ndensity = {DENSITY}\nvy = {}\nvx = {vx}\n",
        R + GAP,
        -V
    )
    .parse()
    .unwrap()
}

/// 17 vertices 1.25 mm apart, a flat boundary at y = 0 (x = 0 is a vertex).
fn boundary() -> Vec<[f64; 2]> {
    (0..17).map(|k| [-0.01 + 1.25e-3 * k as f64, 0.0]).collect()
}

struct Drop {
    /// Rebound: vy after / speed before.
    rebound: f64,
    /// Contact duration, s, from the entry time and the straight path after the exit.
    duration: f64,
    /// Impulse handed to the boundary (sum of window forces times the window), N s.
    impulse: [f64; 2],
    /// The disk's momentum change, N s.
    momentum: [f64; 2],
}

fn run(p: &mut dyn Participant, windows: usize, dt: f64) -> (Vec<[f64; 2]>, f64) {
    let b = boundary();
    p.initialize(b.len()).unwrap();
    let mut impulse = vec![[0.0; 2]; b.len()];
    let mut out = vec![[0.0; 2]; b.len()];
    for k in 0..windows {
        p.read(Field::WindowStart, &b).unwrap();
        p.read(Field::WindowEnd, &b).unwrap();
        assert_eq!(p.do_step(k as f64 * dt, dt).unwrap(), StepOutcome::Ok);
        p.write(Field::Force, &mut out).unwrap();
        for (i, f) in impulse.iter_mut().zip(&out) {
            i[0] += f[0] * dt;
            i[1] += f[1] * dt;
        }
    }
    (impulse, windows as f64 * dt)
}

fn drop_on(lammps: bool, e: f64) -> Drop {
    let t = scene(e, 0.0, 0.0);
    let m = DENSITY * std::f64::consts::PI * R * R * DEPTH;
    let dt = 1e-5;
    // 2.5 ms of flight, 0.22 ms of contact, then 1 ms up.
    let windows = 380;
    let (impulse, time, state) = if lammps {
        let out = std::env::temp_dir().join(format!("lammps-dem-drop-{}", std::process::id()));
        let mut p = lammps_dem::from_scene_table("drop.toml", &t, Some(out.clone())).unwrap();
        let (i, time) = run(&mut p, windows, dt);
        let s = p.disks()[0];
        p.terminate().unwrap();
        // The script sent, LAMMPS's log and the figures are in the output folder.
        for f in ["lammps.in", "lammps.log", "dem.json"] {
            assert!(out.join(f).is_file(), "{f} missing in {}", out.display());
        }
        std::fs::remove_dir_all(&out).unwrap();
        (i, time, [s[1], s[2], s[3]])
    } else {
        let mut p = dem_solver::coupled_scene::from_scene_table("drop.toml", &t, None).unwrap();
        let (i, time) = run(&mut p, windows, dt);
        let d = &p.simulation().disks;
        (i, time, [d.packed[0].y, d.packed[0].vx, d.packed[0].vy])
    };
    let [y, vx, vy] = state;
    let total = impulse
        .iter()
        .fold([0.0; 2], |a, f| [a[0] + f[0], a[1] + f[1]]);
    let entry = GAP / V;
    let exit = time - (y - R) / vy;
    Drop {
        rebound: vy / V,
        duration: exit - entry,
        impulse: total,
        momentum: [m * vx, m * (vy + V)],
    }
}

#[test]
fn dropped_disk_rebounds_as_the_closed_form_on_both_dems() {
    let m = DENSITY * std::f64::consts::PI * R * R * DEPTH;
    for e in [0.3, 0.5, 0.9] {
        let zeta = damping_ratio(e);
        let w = (KN / m).sqrt();
        let tc = std::f64::consts::PI / (w * (1.0 - zeta * zeta).sqrt());
        let t0 = std::time::Instant::now();
        let l = drop_on(true, e);
        println!("LAMMPS drop: {:.2} s", t0.elapsed().as_secs_f64());
        let d = drop_on(false, e);
        println!(
            "e = {e}: rebound LAMMPS {:.12} dem-solver {:.12}; duration LAMMPS {:.6e} dem-solver \
             {:.6e} closed form {tc:.6e} s; impulse LAMMPS {:.9e} dem-solver {:.9e} closed form \
             {:.9e} N s (downward); LAMMPS momentum mismatch {:.2e} N s",
            l.rebound,
            d.rebound,
            l.duration,
            d.duration,
            -l.impulse[1],
            -d.impulse[1],
            m * V * (1.0 + e),
            (l.impulse[1] + l.momentum[1]).abs()
        );
        // The dashpot sees the half-step velocity: an error of order omega h = 7.7e-3 (430
        // steps per contact; dem-solver's own tests take 1000 for 2e-3).
        assert!(
            (l.rebound - e).abs() < 1e-2 * e,
            "LAMMPS rebound {} for e = {e}",
            l.rebound
        );
        // Same model, same integrator: the two DEMs agree far closer than either meets e.
        assert!(
            (l.rebound - d.rebound).abs() < 1e-9,
            "{} vs {}",
            l.rebound,
            d.rebound
        );
        // The exit is found to within a step (5e-7 s) of the linear path.
        assert!(
            (l.duration - tc).abs() < 1e-6,
            "duration {} vs {tc}",
            l.duration
        );
        assert!((l.duration - d.duration).abs() < 1e-9);
        // Momentum handed over exactly: what the boundary got is what the disk lost.
        assert!((l.impulse[1] + l.momentum[1]).abs() < 1e-12 * m * V);
        assert!((l.impulse[0] + l.momentum[0]).abs() < 1e-12 * m * V);
        assert!((-l.impulse[1] - m * V * (1.0 + e)).abs() < 1e-2 * e * m * V);
    }
}

/// A disk thrown at a side wall (`fix wall/gran xplane`) without gravity: the same rebound as on
/// dem-solver, and the wall's force probe hands over the disk's momentum change.
#[test]
fn disk_thrown_at_a_wall_rebounds_and_the_wall_force_is_its_momentum() {
    let m = DENSITY * std::f64::consts::PI * R * R * DEPTH;
    let e = 0.5;
    let wall = 0.01 + R + GAP;
    let mut t = scene(e, 0.0, V);
    // Well above the boundary, moving right at V towards a vertical wall.
    t["dem"]["particles"][0]["y"] = toml::Value::Float(0.02);
    t["dem"]["particles"][0]["vy"] = toml::Value::Float(0.0);
    t["dem"]["particles"][0]["x"] = toml::Value::Float(0.01);
    t["dem"].as_table_mut().unwrap().insert(
        "walls".into(),
        toml::Value::Array(vec![toml::Value::Table(
            format!("from = [{wall}, -0.01]\nto = [{wall}, 0.05]")
                .parse()
                .unwrap(),
        )]),
    );
    let dt = 1e-5;
    let windows = 380;
    let b = boundary();
    let mut l = lammps_dem::from_scene_table("wall.toml", &t, None).unwrap();
    let mut d = dem_solver::coupled_scene::from_scene_table("wall.toml", &t, None).unwrap();
    let mut wall_impulse = [0.0; 2];
    for p in [&mut l as &mut dyn Participant, &mut d] {
        p.initialize(b.len()).unwrap();
    }
    let mut obs = vec![0.0; l.declare().observables.len()];
    for k in 0..windows {
        for p in [&mut l as &mut dyn Participant, &mut d] {
            p.read(Field::WindowStart, &b).unwrap();
            p.read(Field::WindowEnd, &b).unwrap();
            assert_eq!(p.do_step(k as f64 * dt, dt).unwrap(), StepOutcome::Ok);
        }
        l.observe(&mut obs);
        let at = l
            .declare()
            .observables
            .iter()
            .position(|n| n == "wall0_fx")
            .unwrap();
        wall_impulse[0] += obs[at] * dt;
        wall_impulse[1] += obs[at + 1] * dt;
    }
    let ours = d.simulation().disks.packed[0].vx;
    let theirs = l.disks()[0][2];
    println!(
        "wall: rebound LAMMPS {:.12} dem-solver {:.12}; wall impulse {:e} N s, the disk's \
         momentum change {:e} N s",
        -theirs / V,
        -ours / V,
        wall_impulse[0],
        m * (V - theirs)
    );
    assert!((theirs - ours).abs() < 1e-9 * V, "{theirs} vs {ours}");
    assert!((-theirs / V - e).abs() < 1e-2 * e);
    assert!((wall_impulse[0] - m * (V - theirs)).abs() < 1e-12 * m * V);
    assert!(wall_impulse[1].abs() < 1e-12 * m * V);
}

/// A disk resting on the boundary under gravity: the normal spring holds its weight, so it
/// stores `(m g)^2 / (2 kn)` and overlaps by `m g / kn`, on both DEMs. The disk starts at that
/// equilibrium (on the vertex at x = 0, where LAMMPS's boundary particle's top is the vertex), so
/// only round-off moves it.
#[test]
fn a_resting_disk_stores_its_weight_in_the_normal_spring_on_both_dems() {
    let m = DENSITY * std::f64::consts::PI * R * R * DEPTH;
    let g = 9.81;
    let delta = m * g / KN;
    let mut t = scene(0.3, -g, 0.0);
    t["dem"]["particles"][0]["y"] = toml::Value::Float(R - delta);
    t["dem"]["particles"][0]["vy"] = toml::Value::Float(0.0);
    let b = boundary();
    let dt = 1e-5;
    let mut l = lammps_dem::from_scene_table("rest.toml", &t, None).unwrap();
    let mut d = dem_solver::coupled_scene::from_scene_table("rest.toml", &t, None).unwrap();
    let read = |p: &mut dyn Participant| {
        let names = p.declare().observables;
        let mut obs = vec![0.0; names.len()];
        p.observe(&mut obs);
        let at = |n: &str| obs[names.iter().position(|x| x == n).unwrap()];
        (at("stored_energy"), at("max_overlap_ratio"))
    };
    for p in [&mut l as &mut dyn Participant, &mut d] {
        p.initialize(b.len()).unwrap();
        for k in 0..50 {
            p.read(Field::WindowStart, &b).unwrap();
            p.read(Field::WindowEnd, &b).unwrap();
            assert_eq!(p.do_step(k as f64 * dt, dt).unwrap(), StepOutcome::Ok);
        }
    }
    let (stored_l, overlap_l) = read(&mut l);
    let (stored_d, overlap_d) = read(&mut d);
    let stored = (m * g).powi(2) / (2.0 * KN);
    println!(
        "at rest: stored LAMMPS {stored_l:.9e} dem-solver {stored_d:.9e} closed form \
         {stored:.9e} J; overlap / r LAMMPS {overlap_l:.9e} dem-solver {overlap_d:.9e} closed \
         form {:.9e}",
        delta / R
    );
    // The overlap is 4e-8 m of a 1e-3 m radius: placing the disk at R - delta rounds delta to
    // 1e-19 m (2e-12 of it), and round-off in the forces moves it by as little.
    for (s, o) in [(stored_l, overlap_l), (stored_d, overlap_d)] {
        assert!(
            (s - stored).abs() < 1e-9 * stored,
            "stored {s:e} vs {stored:e}"
        );
        assert!((o - delta / R).abs() < 1e-9 * delta / R, "overlap {o:e}");
    }
}

/// Windows of three lengths in turn (as step rejection hands them over: the window halved and
/// halved again) through the whole bounce, against dem-solver on the same windows. Had LAMMPS
/// kept the first step in its integrator, the disk would move by the old step per substep while
/// the window ends by the new one (it did: 0.27 mm off after 650 windows).
///
/// With and without a dashpot the two DEMs agree as on windows of one length (measured: rebound
/// 1.000007095728 and 0.499577869318 on both, the height to 1.3e-18 and 1.1e-18 m), bounded at
/// 1e-9 as the other drops: the setup after each change of step keeps the last step's forces,
/// as a continued run and dem-solver do. With the forces the setup evaluates (the dashpot at the
/// full-step velocity, not the half-step one) the rebound at e = 0.5 was 0.499588716, 2e-5 off.
#[test]
fn windows_of_other_lengths_bounce_as_on_dem_solver() {
    let m = DENSITY * std::f64::consts::PI * R * R * DEPTH;
    for e in [1.0, 0.5] {
        let t = scene(e, 0.0, 0.0);
        let b = boundary();
        let lengths = [1e-5, 0.5e-5, 0.25e-5];
        let mut l = lammps_dem::from_scene_table("lengths.toml", &t, None).unwrap();
        let mut d = dem_solver::coupled_scene::from_scene_table("lengths.toml", &t, None).unwrap();
        let mut impulse = [0.0; 2];
        let mut out = vec![[0.0; 2]; b.len()];
        for p in [&mut l as &mut dyn Participant, &mut d] {
            p.initialize(b.len()).unwrap();
        }
        // 2.5 ms of flight, the contact, and 1 ms up: 3.8 ms in windows of 1.75e-5 s per three.
        let mut time = 0.0;
        for k in 0..650 {
            let dt = lengths[k % 3];
            for p in [&mut l as &mut dyn Participant, &mut d] {
                p.read(Field::WindowStart, &b).unwrap();
                p.read(Field::WindowEnd, &b).unwrap();
                assert_eq!(p.do_step(time, dt).unwrap(), StepOutcome::Ok);
            }
            l.write(Field::Force, &mut out).unwrap();
            for f in &out {
                impulse[0] += f[0] * dt;
                impulse[1] += f[1] * dt;
            }
            time += dt;
        }
        let theirs = l.disks()[0];
        let ours = &d.simulation().disks.packed[0];
        println!(
            "windows of three lengths, e = {e}: rebound LAMMPS {:.12} dem-solver {:.12}; y {:e} \
             vs {:e} m; momentum mismatch {:.2e} N s",
            theirs[3] / V,
            ours.vy / V,
            theirs[1],
            ours.y,
            (impulse[1] + m * (theirs[3] + V)).abs()
        );
        assert!(
            theirs[3] > 0.5 * e * V,
            "the disk did not bounce: {theirs:?}"
        );
        assert!(
            (theirs[3] - ours.vy).abs() < 1e-9 * V,
            "e = {e}: {theirs:?} vs {}",
            ours.vy
        );
        assert!((theirs[1] - ours.y).abs() < 1e-9 * R, "e = {e}: {theirs:?}");
        // Momentum handed over exactly: the trapezoid's first term is the force the first half
        // kick used.
        assert!((impulse[1] + m * (theirs[3] + V)).abs() < 1e-12 * m * V);
    }
}

/// A disk thrown at a side wall at an angle (0.2 m/s at the wall, 0.1 m/s along it: it slides
/// and spins), through windows of three lengths in turn, against dem-solver: `fix wall/gran`'s
/// tangential history and damping survive the setups a change of step needs when the damping is
/// `normal_damping_rate` (measured: vx -0.163194809262, vy 0.036522592603, omega -126.954814794
/// on both; bounded at 1e-9 as the other drops). With `restitution` and walls, LAMMPS 2022's
/// wall would turn its Tsuji coefficient again at every setup (it rebounded at 0.45 for e =
/// 0.5, 0.43 for e = 0.9), so lammps-dem discards the first window of another length, naming the
/// fields, and goes on at its step.
#[test]
fn windows_of_other_lengths_at_a_wall_as_on_dem_solver() {
    let text = |damping: &str| -> toml::Table {
        format!(
            "depth = {DEPTH}\ngravity = [0.0, 0.0]\n[dem]\nsubsteps = 20\n[dem.contact]\n\
             law = \"linear\"\nnormal_stiffness = {KN}\n{damping}\nfriction = 0.5\n\
             tangential_stiffness_ratio = 0.2857\n[[dem.particles]]\nx = 0.01\ny = 0.02\n\
             radius = {R}\ndensity = {DENSITY}\nvx = {V}\nvy = 0.1\n[[dem.walls]]\n\
             from = [{wall}, -0.01]\nto = [{wall}, 0.05]\n",
            wall = 0.01 + R + GAP
        )
        .parse()
        .unwrap()
    };
    let b = boundary();
    let lengths = [1e-5, 0.5e-5, 0.25e-5];
    let t = text("normal_damping_rate = 2000.0");
    let mut l = lammps_dem::from_scene_table("wall.toml", &t, None).unwrap();
    let mut d = dem_solver::coupled_scene::from_scene_table("wall.toml", &t, None).unwrap();
    for p in [&mut l as &mut dyn Participant, &mut d] {
        p.initialize(b.len()).unwrap();
    }
    // 2.5 ms to the wall, the contact, and back: 500 windows of 1.75e-5 s per three.
    let mut time = 0.0;
    for k in 0..500 {
        let dt = lengths[k % 3];
        for p in [&mut l as &mut dyn Participant, &mut d] {
            p.read(Field::WindowStart, &b).unwrap();
            p.read(Field::WindowEnd, &b).unwrap();
            assert_eq!(p.do_step(time, dt).unwrap(), StepOutcome::Ok);
        }
        time += dt;
    }
    let theirs = l.disks()[0];
    let ours = &d.simulation().disks.packed[0];
    println!(
        "at a wall, windows of three lengths: vx {:.12} {:.12}, vy {:.12} {:.12}, omega {:.9} \
         {:.9}",
        theirs[2], ours.vx, theirs[3], ours.vy, theirs[4], ours.omega
    );
    assert!(theirs[2] < -0.5 * V, "the disk did not rebound: {theirs:?}");
    assert!(
        ours.omega.abs() > 10.0,
        "the disk does not spin: {}",
        ours.omega
    );
    for (a, b, scale) in [
        (theirs[2], ours.vx, V),
        (theirs[3], ours.vy, V),
        (theirs[4], ours.omega, V / R),
    ] {
        assert!((a - b).abs() < 1e-9 * scale, "{theirs:?} vs {ours:?}");
    }
    drop(l);

    let t = text("restitution = 0.5");
    let mut l = lammps_dem::from_scene_table("wall.toml", &t, None).unwrap();
    l.initialize(b.len()).unwrap();
    for (k, dt) in [1e-5, 0.5e-5, 1e-5].into_iter().enumerate() {
        l.read(Field::WindowStart, &b).unwrap();
        l.read(Field::WindowEnd, &b).unwrap();
        match l.do_step(k as f64 * 1e-5, dt).unwrap() {
            StepOutcome::Discard(why) => {
                assert_eq!(k, 1, "{why}");
                for part in ["walls", "dem.contact.restitution", "normal_damping_rate"] {
                    assert!(why.contains(part), "{part}: {why}");
                }
            }
            StepOutcome::Ok => assert_ne!(k, 1, "a window of another length was taken"),
        }
    }
}
