//! The beam-side conformance suite (`coordinator::conform`), instantiated for every beam
//! participant and every transport, and against deliberately broken beams: each physics check
//! has one that trips it (the energy check one on each side of its band).

use coordinator::Scene;
use coordinator::conform::{self, BeamCase, Report, Status};
use coordinator::registry::{self, Role};
use gleb_tests::conformance::beam_side;
use gleb_tests::temp_dir;
use interface::dummy::DummyBeam;
use interface::{
    Client, Declaration, Field, LocalLink, Participant, ParticipantError, StepOutcome,
};

fn dummy_case() -> BeamCase {
    BeamCase {
        steps: 500,
        force_per_sample: 1.0,
        ..BeamCase::new(1e-4)
    }
}

fn passes_over_iceoryx2(solver: &str, scene: &Scene, name: &str, case: &BeamCase) -> Report {
    let report = conform::beam_process(solver, scene, &temp_dir(name), case).expect("runs");
    assert!(report.passed(), "{solver} over iceoryx2:\n{report}");
    for check in ["protocol.routed-equals-unrouted", "protocol.clean-exit"] {
        assert_eq!(
            report.get(check).map(|c| c.status),
            Some(Status::Pass),
            "{check} must run and pass:\n{report}"
        );
    }
    report
}

#[test]
fn dummy_beam_in_process() {
    let scene = Scene::load("dummy-oscillator", &[]).unwrap();
    let p = registry::build(Role::Beam, &scene, None).unwrap();
    let mut c = Client::new("beam", LocalLink::new(p));
    beam_side(&mut c, &temp_dir("conf-dummy-local"), &dummy_case());
}

#[test]
fn dummy_beam_over_iceoryx2() {
    let scene = Scene::load("dummy-oscillator", &[]).unwrap();
    passes_over_iceoryx2("dummy-beam", &scene, "conf-dummy-ipc", &dummy_case());
}

fn fem_scene(sets: &[String]) -> Scene {
    Scene::from_text("fem-conformance", conform::DEFAULT_BEAM_SCENE, sets).unwrap()
}

#[test]
fn fem_solver_in_process() {
    let p = registry::build(Role::Beam, &fem_scene(&[]), None).unwrap();
    let mut c = Client::new("beam", LocalLink::new(p));
    let r = beam_side(&mut c, &temp_dir("conf-fem-local"), &BeamCase::new(1e-4));
    assert_eq!(
        r.get("protocol.routed-equals-unrouted").map(|c| c.status),
        Some(Status::Skip),
        "in process nothing is routed"
    );
}

#[test]
fn fem_solver_over_iceoryx2() {
    passes_over_iceoryx2(
        "fem-solver",
        &fem_scene(&[]),
        "conf-fem-ipc",
        &BeamCase::new(1e-4),
    );
}

#[test]
fn fem_solver_with_generalized_alpha_conforms() {
    // Numerical dissipation only removes energy: measured 1.29 % of the interface work over the
    // suite's run with rho_inf = 0 (the most dissipative setting), so 2 % is allowed here.
    let scene = fem_scene(&[
        "beam.scheme=\"generalized-alpha\"".into(),
        "beam.rho_inf=0.0".into(),
    ]);
    let p = registry::build(Role::Beam, &scene, None).unwrap();
    let mut c = Client::new("beam", LocalLink::new(p));
    let case = BeamCase {
        energy_tolerance: 0.02,
        ..BeamCase::new(1e-4)
    };
    beam_side(&mut c, &temp_dir("conf-fem-ga"), &case);
}

/// How a [`Broken`] beam departs from the contract.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Flaw {
    /// Moves against the load (reads the force with the wrong sign).
    AgainstLoad,
    /// Reports velocities twice too large.
    FastVelocity,
    /// Reports half the interface work it received (energy from nowhere).
    CreatesEnergy,
    /// Creeps up by 1 nm a step while unloaded.
    Creeps,
    /// Reports 90 % of its elastic energy (energy lost beyond the tolerance).
    LosesEnergy,
    /// Honours a state only the first time it is restored (a solver that consumes its backup):
    /// a checkpoint restart works, a step retried twice from one mark does not.
    RestoresOnce,
}

/// A dummy beam with one flaw.
struct Broken {
    inner: DummyBeam,
    flaw: Flaw,
    unloaded: bool,
    creep: f64,
    restored: Vec<Vec<u8>>,
}

impl Participant for Broken {
    fn name(&self) -> &str {
        "broken-beam"
    }
    fn declare(&self) -> Declaration {
        self.inner.declare()
    }
    fn initialize(&mut self, vertices: usize) -> Result<(), ParticipantError> {
        self.inner.initialize(vertices)
    }
    fn read(&mut self, field: Field, data: &[[f64; 2]]) -> Result<(), ParticipantError> {
        self.unloaded = data.iter().all(|f| f[1] == 0.0);
        if self.flaw == Flaw::AgainstLoad {
            let flipped: Vec<[f64; 2]> = data.iter().map(|f| [-f[0], -f[1]]).collect();
            return self.inner.read(field, &flipped);
        }
        self.inner.read(field, data)
    }
    fn do_step(&mut self, t: f64, dt: f64) -> Result<StepOutcome, ParticipantError> {
        let out = self.inner.do_step(t, dt)?;
        if self.flaw == Flaw::Creeps && self.unloaded && out == StepOutcome::Ok {
            self.creep += 1e-9;
        }
        Ok(out)
    }
    fn write(&self, field: Field, out: &mut [[f64; 2]]) -> Result<(), ParticipantError> {
        self.inner.write(field, out)?;
        for p in out.iter_mut() {
            match (self.flaw, field) {
                (Flaw::FastVelocity, Field::Velocity) => p[1] *= 2.0,
                (Flaw::Creeps, Field::Position) => p[1] += self.creep,
                _ => {}
            }
        }
        Ok(())
    }
    fn observe(&self, out: &mut [f64]) {
        self.inner.observe(out);
        match self.flaw {
            Flaw::CreatesEnergy => out[2] *= 0.5, // interface_work
            Flaw::LosesEnergy => out[1] *= 0.9,   // elastic_energy
            _ => {}
        }
    }
    fn save_state(&self) -> Vec<u8> {
        self.inner.save_state()
    }
    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), ParticipantError> {
        if self.flaw == Flaw::RestoresOnce {
            if self.restored.iter().any(|b| b == bytes) {
                return Ok(());
            }
            self.restored.push(bytes.to_vec());
        }
        self.inner.restore_state(bytes)
    }
    fn write_frame(&mut self, index: u64) -> Result<(), ParticipantError> {
        self.inner.write_frame(index)
    }
    fn terminate(&mut self) -> Result<(), ParticipantError> {
        self.inner.terminate()
    }
}

#[test]
fn each_physics_check_fails_its_broken_beam_and_says_by_how_much() {
    let cases = [
        (
            Flaw::AgainstLoad,
            "physics.moves-with-load",
            "moved 1.320e-4 m on average",
        ),
        (
            Flaw::FastVelocity,
            "physics.velocity-matches-positions",
            "49.998 % of the largest speed",
        ),
        (
            Flaw::CreatesEnergy,
            "physics.work-matches-energy",
            "-100.0000 % lost (negative: created",
        ),
        (
            Flaw::Creeps,
            "physics.at-rest-stays-at-rest",
            "largest displacement 1.000e-8 m",
        ),
        (
            Flaw::LosesEnergy,
            "physics.work-matches-energy",
            "9.1963 % lost",
        ),
        (
            Flaw::RestoresOnce,
            "protocol.mark-rollback-bit-identical",
            "of 960 values differ",
        ),
    ];
    for (flaw, check, says) in cases {
        let beam = Broken {
            inner: DummyBeam::new(1.0, 4.0e4, 1.0, 5),
            flaw,
            unloaded: true,
            creep: 0.0,
            restored: Vec::new(),
        };
        let mut c = Client::new("beam", LocalLink::new(beam));
        let dir = temp_dir(&format!("conf-broken-{flaw:?}"));
        let report = conform::beam_side(&mut c, &dir, &dummy_case(), None);
        let failed: Vec<&str> = report.failures().iter().map(|c| c.name).collect();
        println!("{flaw:?}:\n{report}");
        // A beam moving against the load also reports work the load did not do; every other
        // flaw trips its own check alone.
        let expected: &[&str] = match flaw {
            Flaw::AgainstLoad => &[check, "physics.work-matches-energy"],
            _ => &[check],
        };
        assert_eq!(failed, expected, "{flaw:?}:\n{report}");
        let detail = &report.get(check).unwrap().detail;
        assert!(detail.contains(says), "{flaw:?}: `{detail}` lacks `{says}`");
    }
}
