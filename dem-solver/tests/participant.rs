//! Conformance of `DemParticipant` to the coupling contract, driven through the trait only.

use dem_solver::{DemParticipant, SceneConfig};
use interface::{Field, Participant, StepOutcome};

const R: f64 = 1e-3;
const KN: f64 = 1e4;
const G: f64 = 9.81;
const MASS: f64 = 2650.0 * std::f64::consts::PI * R * R * 0.01;

fn scene() -> SceneConfig {
    let overlap = MASS * G / KN;
    let text = format!(
        r#"
depth = 0.01
gravity = [0.0, -9.81]
[contact]
law = "linear"
normal_stiffness = {KN}
restitution = 0.3
friction = 0.5
rolling_friction = 0.1
[[particles]]
x = 0.0005
y = {}
radius = {R}
density = 2650.0
"#,
        R - overlap
    );
    interface::scene::parse_toml("conformance", &text).unwrap()
}

fn boundary(y: f64) -> Vec<[f64; 2]> {
    (0..5).map(|k| [-4e-3 + 2e-3 * k as f64, y]).collect()
}

/// One coupling step with the boundary moving from height `a` to `b`.
fn step(p: &mut DemParticipant, t: f64, dt: f64, a: f64, b: f64) -> StepOutcome {
    p.read(Field::WindowStart, &boundary(a)).unwrap();
    p.read(Field::WindowEnd, &boundary(b)).unwrap();
    p.do_step(t, dt).unwrap()
}

fn setup() -> (DemParticipant, f64) {
    let mut p = DemParticipant::new(&scene(), 10, None).unwrap();
    let d = p.declare();
    assert_eq!(d.vertices, None);
    assert!(d.provides.contains(Field::Force));
    assert!(d.needs.contains(Field::WindowStart) && d.needs.contains(Field::WindowEnd));
    let expected = [
        "kinetic_energy",
        "stored_energy",
        "dissipated_energy",
        "gravity_work",
        "boundary_work",
        "contacts",
        "max_overlap_ratio",
    ];
    assert_eq!(d.observables, expected);
    p.initialize(5).unwrap();
    // Ten substeps of a fifth of the critical step each.
    let dt = 10.0 * 0.2 * p.critical_step();
    (p, dt)
}

#[test]
fn a_resting_disk_weighs_on_the_boundary_and_a_rising_boundary_lifts_it() {
    let (mut p, dt) = setup();
    let mut t = 0.0;
    for _ in 0..(0.3 / dt) as usize {
        assert_eq!(step(&mut p, t, dt, 0.0, 0.0), StepOutcome::Ok);
        t += dt;
    }
    let mut f = vec![[0.0; 2]; 5];
    p.write(Field::Force, &mut f).unwrap();
    let sum: f64 = f.iter().map(|v| v[1]).sum();
    // At rest after 0.3 s: the window-averaged forces sum to the weight, up to the momentum
    // change over one window, < 1e-9.
    assert!(
        (sum + MASS * G).abs() < 1e-9 * MASS * G,
        "{sum} vs {}",
        MASS * G
    );
    let mut obs = vec![0.0; 7];
    p.observe(&mut obs);
    assert_eq!(obs[5], 1.0, "one contact");
    // At rest on a linear spring the overlap is m g / k_n (6e-6 m, 0.6 % of the radius); the
    // settled disk still rings a little, so 5 %.
    let static_overlap = MASS * G / KN / R;
    assert!(
        (obs[6] / static_overlap - 1.0).abs() < 0.05,
        "max_overlap_ratio {} vs {static_overlap}",
        obs[6]
    );
    // Lift the boundary at 5 mm/s for 0.1 s: the disk rides up with it.
    let v = 5e-3;
    let mut y = 0.0;
    for _ in 0..(0.1 / dt) as usize {
        assert_eq!(step(&mut p, t, dt, y, y + v * dt), StepOutcome::Ok);
        y += v * dt;
        t += dt;
    }
    p.observe(&mut obs);
    let lift = y;
    assert!(lift > 4.9e-4, "boundary rose {lift} m");
    // The boundary did the work of lifting the weight (m g h) plus the kinetic energy it gave;
    // the dissipation of the start-up takes a little: within 1 %.
    let work = obs[4];
    assert!(
        (work - MASS * G * lift).abs() < 1e-2 * MASS * G * lift,
        "work {work}"
    );
    p.write(Field::Force, &mut f).unwrap();
    let sum: f64 = f.iter().map(|v| v[1]).sum();
    assert!(
        (sum + MASS * G).abs() < 1e-3 * MASS * G,
        "moving at constant speed: {sum}"
    );
}

#[test]
fn save_restore_continues_bit_identically_and_discard_changes_nothing() {
    let (mut p, dt) = setup();
    let mut t = 0.0;
    for _ in 0..50 {
        step(&mut p, t, dt, 0.0, 1e-6);
        t += dt;
    }
    let saved = p.save_state();
    let run = |p: &mut DemParticipant| {
        let mut y = 1e-6;
        for k in 0..40 {
            step(p, t + k as f64 * dt, dt, y, y + 2e-6);
            y += 2e-6;
        }
        let mut f = vec![[0.0; 2]; 5];
        p.write(Field::Force, &mut f).unwrap();
        (p.save_state(), f)
    };
    let (a, fa) = run(&mut p);
    p.restore_state(&saved).unwrap();
    let (b, fb) = run(&mut p);
    assert!(a == b, "the continuation differs after restore");
    let bits = |f: &[[f64; 2]]| f.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&fa), bits(&fb));
    // A step above the stability limit is refused and leaves the state as it was.
    p.read(Field::WindowStart, &boundary(0.0)).unwrap();
    p.read(Field::WindowEnd, &boundary(0.0)).unwrap();
    let before = p.save_state();
    let outcome = p.do_step(t, 1e3 * dt).unwrap();
    assert!(
        matches!(outcome, StepOutcome::Discard(ref m) if m.contains("stability limit")),
        "{outcome:?}"
    );
    assert!(
        p.save_state() == before,
        "a discarded step changed the state"
    );
    assert!(p.restore_state(b"not a snapshot").is_err());
}

#[test]
fn frames_and_figures_are_written() {
    let dir = std::env::temp_dir().join(format!("dem-participant-{}", std::process::id()));
    let mut p = DemParticipant::new(&scene(), 10, Some(dir.clone())).unwrap();
    p.initialize(5).unwrap();
    let dt = 10.0 * 0.2 * p.critical_step();
    step(&mut p, 0.0, dt, 0.0, 0.0);
    p.write_frame(3).unwrap();
    p.terminate().unwrap();
    let particles = std::fs::read_to_string(dir.join("frames/dem_particles_000003.vtp")).unwrap();
    assert!(
        particles.contains("<VTKFile type=\"PolyData\"") && particles.contains("Name=\"radius\"")
    );
    let contacts = std::fs::read_to_string(dir.join("frames/dem_contacts_000003.vtp")).unwrap();
    assert!(contacts.contains("NumberOfLines=\"1\"") && contacts.contains("normal_force"));
    let figures: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("dem.json")).unwrap()).unwrap();
    assert_eq!(figures["particles"], 1);
    assert!((figures["total_mass"].as_f64().unwrap() - MASS).abs() < 1e-15);
    assert!(figures["critical_step"].as_f64().unwrap() > 0.0);
}
