//! The granular-side conformance suite (`coordinator::conform::dem`), instantiated for
//! dem-solver and the dummy layer in process and over iceoryx2 (routed and, for a layer without
//! the routes capability, unrouted), and against deliberately broken layers: each physics check
//! has one that trips it, and only it.

use coordinator::Scene;
use coordinator::conform::dem::{self, DemCase};
use coordinator::conform::{Report, Status};
use coordinator::registry::{self, Role};
use dem_solver::DemParticipant;
use gleb_tests::temp_dir;
use interface::dummy::DummyLayer;
use interface::{
    Client, Declaration, Field, LocalLink, Participant, ParticipantError, StepOutcome, snapshot,
};

fn dummy_scene(sets: &[&str]) -> Scene {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Scene::load("dummy-oscillator", &sets).unwrap()
}

fn dem_scene() -> Scene {
    Scene::from_text("dem-conformance", dem_solver::CONFORMANCE_SCENE, &[]).unwrap()
}

fn status(report: &Report, check: &str) -> Option<Status> {
    report.get(check).map(|c| c.status)
}

/// The suite in process on the scene's registered DEM: every check passes, routing is skipped.
fn passes_in_process(scene: &Scene, name: &str) -> Report {
    let case = dem::case_for(scene, None).expect("case");
    let p = registry::build(Role::Dem, scene, None).unwrap();
    let mut c = Client::new("dem", LocalLink::new(p));
    let report = dem::dem_side(&mut c, &temp_dir(name), &case, None);
    println!("{report}");
    assert!(report.passed(), "{name}:\n{report}");
    assert_eq!(
        status(&report, "protocol.routed-equals-unrouted"),
        Some(Status::Skip),
        "in process nothing is routed"
    );
    report
}

fn over_iceoryx2(solver: &str, scene: &Scene, name: &str) -> Report {
    let case = dem::case_for(scene, None).expect("case");
    let report = dem::dem_process(solver, scene, &temp_dir(name), &case).expect("runs");
    println!("{report}");
    assert!(report.passed(), "{solver} over iceoryx2:\n{report}");
    assert_eq!(status(&report, "protocol.clean-exit"), Some(Status::Pass));
    report
}

#[test]
fn dummy_layer_in_process() {
    let r = passes_in_process(&dummy_scene(&[]), "dconf-dummy-local");
    // Every physics check ran: the registry knows the dummy's mass.
    for c in &r.checks {
        assert!(
            c.status == Status::Pass || c.name.starts_with("protocol."),
            "{}: {:?}",
            c.name,
            c.status
        );
    }
}

#[test]
fn dummy_layer_over_iceoryx2_routed_and_unrouted() {
    let routed = over_iceoryx2("dummy-layer", &dummy_scene(&[]), "dconf-dummy-ipc");
    assert_eq!(
        status(&routed, "protocol.routed-equals-unrouted"),
        Some(Status::Pass),
        "{routed}"
    );
    // Without the routes capability the coordinator routes through itself: the check says so.
    let unrouted = over_iceoryx2(
        "dummy-layer",
        &dummy_scene(&["dummy.routes=false"]),
        "dconf-dummy-ipc-unrouted",
    );
    let check = unrouted.get("protocol.routed-equals-unrouted").unwrap();
    assert_eq!(check.status, Status::Skip, "{unrouted}");
    assert!(check.detail.contains("no routes capability"), "{unrouted}");
}

#[test]
fn dem_solver_in_process() {
    passes_in_process(&dem_scene(), "dconf-dem-local");
}

#[test]
fn dem_solver_over_iceoryx2() {
    let r = over_iceoryx2("dem-solver", &dem_scene(), "dconf-dem-ipc");
    assert_eq!(
        status(&r, "protocol.routed-equals-unrouted"),
        Some(Status::Pass),
        "{r}"
    );
}

#[test]
fn an_outside_dem_without_a_mass_skips_the_momentum_checks_and_says_why() {
    let scene = dummy_scene(&[]);
    let case = DemCase {
        mass: None,
        ..dem::case_for(&scene, None).unwrap()
    };
    let p = registry::build(Role::Dem, &scene, None).unwrap();
    let mut c = Client::new("dem", LocalLink::new(p));
    let r = dem::dem_side(&mut c, &temp_dir("dconf-no-mass"), &case, None);
    assert!(r.passed(), "{r}");
    for check in [
        "physics.rest-force-balances-weight",
        "physics.force-window-averaged",
    ] {
        let c = r.get(check).unwrap();
        assert_eq!(c.status, Status::Skip, "{r}");
        assert!(c.detail.contains("--layer-mass"), "{r}");
    }
}

/// How a [`Broken`] layer departs from the contract. Each keeps its declared `boundary_work`
/// equal to the work of the forces it reports (unless that is its flaw), so it trips one check.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Flaw {
    /// Hands over half of every force: the boundary carries half the weight.
    HalfWeight,
    /// Reports 1 mN down on every vertex when nothing touches the boundary.
    Phantom,
    /// While the boundary moves into the layer, it pulls the boundary up with twice the
    /// contact stiffness times how far it rose since it last rested (an adhesive sign error).
    Attracts,
    /// Declares half the boundary work it did.
    HalfWork,
    /// Hands over the force at the window's end instead of its average over the substeps.
    Sampled,
}

/// A granular participant with one flaw.
struct Broken<P: Participant> {
    inner: P,
    flaw: Flaw,
    /// The force at the window's end, for [`Flaw::Sampled`].
    instant: fn(&P) -> Vec<[f64; 2]>,
    /// The contact stiffness [`Flaw::Attracts`] pulls with, N/m.
    stiffness: f64,
    boundary_work: usize,
    start: Vec<[f64; 2]>,
    end: Vec<[f64; 2]>,
    state: Extra,
}

/// What the flaw adds to the state (saved with the inner one).
#[derive(Clone, Default)]
struct Extra {
    force: Vec<[f64; 2]>,
    /// The boundary's mean height in the last window at rest, m.
    rest_height: f64,
    /// Declared boundary work minus the inner one: the work of the reported forces.
    work_offset: f64,
}

impl<P: Participant> Broken<P> {
    fn new(inner: P, flaw: Flaw, instant: fn(&P) -> Vec<[f64; 2]>, stiffness: f64) -> Self {
        let boundary_work = inner
            .declare()
            .observables
            .iter()
            .position(|n| n == "boundary_work")
            .expect("declares boundary_work");
        Broken {
            inner,
            flaw,
            instant,
            stiffness,
            boundary_work,
            start: Vec::new(),
            end: Vec::new(),
            state: Extra::default(),
        }
    }
}

impl<P: Participant> Participant for Broken<P> {
    fn name(&self) -> &str {
        "broken-layer"
    }
    fn declare(&self) -> Declaration {
        self.inner.declare()
    }
    fn initialize(&mut self, vertices: usize) -> Result<(), ParticipantError> {
        self.state.force = vec![[0.0; 2]; vertices];
        self.inner.initialize(vertices)
    }
    fn read(&mut self, field: Field, data: &[[f64; 2]]) -> Result<(), ParticipantError> {
        match field {
            Field::WindowStart => self.start = data.to_vec(),
            Field::WindowEnd => self.end = data.to_vec(),
            _ => {}
        }
        self.inner.read(field, data)
    }
    fn do_step(&mut self, t: f64, dt: f64) -> Result<StepOutcome, ParticipantError> {
        let out = self.inner.do_step(t, dt)?;
        if out != StepOutcome::Ok {
            return Ok(out);
        }
        let mut f = vec![[0.0; 2]; self.start.len()];
        self.inner.write(Field::Force, &mut f)?;
        let rise: f64 = self
            .start
            .iter()
            .zip(&self.end)
            .map(|(a, b)| b[1] - a[1])
            .sum();
        let height = self.end.iter().map(|p| p[1]).sum::<f64>() / self.end.len() as f64;
        let s = &mut self.state;
        let reported: Vec<[f64; 2]> = match self.flaw {
            Flaw::HalfWeight => f.iter().map(|v| [0.5 * v[0], 0.5 * v[1]]).collect(),
            Flaw::Phantom if f.iter().flatten().all(|v| *v == 0.0) => {
                vec![[0.0, -1e-3]; f.len()]
            }
            Flaw::Attracts if rise > 0.0 => {
                let pull = 2.0 * self.stiffness * (height - s.rest_height) / f.len() as f64;
                f.iter().map(|v| [v[0], v[1] + pull]).collect()
            }
            Flaw::Sampled => (self.instant)(&self.inner),
            _ => f.clone(),
        };
        if rise == 0.0 {
            s.rest_height = height;
        }
        for ((fi, fr), (a, b)) in f
            .iter()
            .zip(&reported)
            .zip(self.start.iter().zip(&self.end))
        {
            s.work_offset += (fi[0] - fr[0]) * (b[0] - a[0]) + (fi[1] - fr[1]) * (b[1] - a[1]);
        }
        s.force = reported;
        Ok(out)
    }
    fn write(&self, field: Field, out: &mut [[f64; 2]]) -> Result<(), ParticipantError> {
        if field != Field::Force {
            return self.inner.write(field, out);
        }
        out.copy_from_slice(&self.state.force);
        Ok(())
    }
    fn observe(&self, out: &mut [f64]) {
        self.inner.observe(out);
        out[self.boundary_work] += self.state.work_offset;
        if self.flaw == Flaw::HalfWork {
            out[self.boundary_work] *= 0.5;
        }
    }
    fn save_state(&self) -> Vec<u8> {
        let s = &self.state;
        snapshot::encode(&(
            self.inner.save_state(),
            &s.force,
            s.rest_height,
            s.work_offset,
        ))
    }
    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), ParticipantError> {
        type Saved = (Vec<u8>, Vec<[f64; 2]>, f64, f64);
        let (inner, force, rest_height, work_offset): Saved =
            snapshot::decode(bytes).map_err(|e| ParticipantError::new(e.to_string()))?;
        self.inner.restore_state(&inner)?;
        self.state = Extra {
            force,
            rest_height,
            work_offset,
        };
        Ok(())
    }
    fn write_frame(&mut self, index: u64) -> Result<(), ParticipantError> {
        self.inner.write_frame(index)
    }
    fn terminate(&mut self) -> Result<(), ParticipantError> {
        self.inner.terminate()
    }
}

fn run_broken<P: Participant>(layer: Broken<P>, case: &DemCase) -> Report {
    let flaw = layer.flaw;
    let mut c = Client::new("dem", LocalLink::new(layer));
    let dir = temp_dir(&format!("dconf-broken-{flaw:?}"));
    let report = dem::dem_side(&mut c, &dir, case, None);
    println!("{flaw:?}:\n{report}");
    report
}

fn trips_only(report: &Report, flaw: Flaw, check: &str, says: &str) {
    let failed: Vec<&str> = report.failures().iter().map(|c| c.name).collect();
    assert_eq!(failed, [check], "{flaw:?}:\n{report}");
    let detail = &report.get(check).unwrap().detail;
    assert!(detail.contains(says), "{flaw:?}: `{detail}` lacks `{says}`");
}

#[test]
fn each_physics_check_fails_its_broken_dummy_layer_and_says_by_how_much() {
    let scene = dummy_scene(&[]);
    let case = dem::case_for(&scene, None).unwrap();
    let d = registry::DummyConfig::from_scene(&scene).unwrap();
    let cases = [
        (
            Flaw::HalfWeight,
            "physics.rest-force-balances-weight",
            "off by 2.429e0 N (49.5164 %)",
        ),
        (
            Flaw::Phantom,
            "physics.no-contact-zero-force",
            "window 1 after the pull has a force of 1.000e-3 N",
        ),
        (
            Flaw::Attracts,
            "physics.pushed-boundary-opposed",
            "at rest by 5.8246e-1 N along the push",
        ),
        (
            Flaw::HalfWork,
            "physics.work-matches-boundary-work",
            "off by 1.013e-5 J, 1.206e-1",
        ),
    ];
    for (flaw, check, says) in cases {
        // The scene's dummy layer (the registry's is boxed; a broken one wraps a concrete one).
        let inner = DummyLayer::new(
            d.layer_mass,
            d.contact_stiffness,
            d.gravity,
            case.substeps.unwrap(),
            d.height,
        );
        let report = run_broken(
            Broken::new(inner, flaw, |_| Vec::new(), d.contact_stiffness),
            &case,
        );
        trips_only(&report, flaw, check, says);
    }
}

#[test]
fn a_layer_handing_over_sampled_forces_fails_the_averaging_check() {
    // Impacts shorter than a window (dem-solver's contact duration 1.2e-4 s against windows of
    // 1.5e-4 s) are missed by a force sampled at the window's end: the landing's impulse is lost.
    let scene = dem_scene();
    let case = dem::case_for(&scene, None).unwrap();
    let inner = dem_solver::coupled_scene::from_scene_table(&scene.source, &scene.table, None)
        .expect("the conformance scene builds");
    let instant: fn(&DemParticipant) -> Vec<[f64; 2]> = |d| d.simulation().vertex_forces().to_vec();
    let report = run_broken(Broken::new(inner, Flaw::Sampled, instant, 0.0), &case);
    trips_only(
        &report,
        Flaw::Sampled,
        "physics.force-window-averaged",
        "off the rest force times the time by 3.627e-5 N s, allowed 1.089e-5 N s",
    );
}

/// `coordinator conform --dem`: exit status 0 when every check passes, 2 for bad options.
#[test]
fn the_command_passes_the_dummy_layer_and_refuses_bad_options() {
    use std::process::Command;
    let exe = coordinator::launch::find_executable("coordinator").expect("coordinator executable");
    let dir = temp_dir("dconf-cli");
    let out = Command::new(&exe)
        .args(["conform", "--dem", "dummy-layer", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}");
    assert!(text.contains("17 passed, 0 failed, 1 skipped"), "{text}");
    for bad in [
        ["--gap", "-1"],
        ["--layer-mass", "0"],
        ["--beam", "fem-solver"],
    ] {
        let out = Command::new(&exe)
            .args(["conform", "--dem", "dummy-layer"])
            .args(bad)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{bad:?}: {out:?}");
    }
    // A small gap: the layer could fall it within a window, and the check says so.
    let out = Command::new(&exe)
        .args(["conform", "--dem", "dummy-layer", "--gap", "1e-9"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{text}");
    assert!(text.contains("raise --gap"), "{text}");
}
